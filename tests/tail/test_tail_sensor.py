"""Joint sensor (REFERENCE A3): quantisation step, noise bound, saturation, determinism, state restore."""

from __future__ import annotations

import numpy as np
import pytest

from biouuv.components.tail.sensor import ANGLE_CONVERTER, RATE_CONVERTER, Converter, JointSensor


def test_angle_converter_levels():
    assert ANGLE_CONVERTER.step == pytest.approx(0.6 / 4096)
    assert ANGLE_CONVERTER.noise_levels * ANGLE_CONVERTER.step == pytest.approx(0.00293, abs=1e-5)
    assert ANGLE_CONVERTER.code_range == (-2048, 2047)


def test_readings_are_on_the_grid_and_within_the_noise_bound():
    s = JointSensor(seed=3)
    rng = np.random.default_rng(0)
    d_q, d_r = ANGLE_CONVERTER.step, RATE_CONVERTER.step
    err_q, err_r = [], []
    for _ in range(2000):
        q = rng.uniform(-0.25, 0.25, 4)
        qd = rng.uniform(-3.0, 3.0, 4)
        qm, qdm = s.measure(0.0, q, qd)
        assert np.allclose(qm / d_q, np.rint(qm / d_q), atol=1e-9)
        assert np.allclose(qdm / d_r, np.rint(qdm / d_r), atol=1e-9)
        err_q.append(qm - q)
        err_r.append(qdm - qd)
    err_q, err_r = np.array(err_q), np.array(err_r)
    assert np.abs(err_q).max() <= (20 + 0.5) * d_q + 1e-15
    assert np.abs(err_r).max() <= (10 + 0.5) * d_r + 1e-15
    assert np.abs(err_q).max() > 19 * d_q  # the noise really spans ±20 levels
    assert abs(err_q.mean()) < 0.5 * d_q and err_q.std() == pytest.approx(20 * d_q / np.sqrt(3), rel=0.05)


def test_noiseless_converter_is_a_pure_quantiser_and_saturates():
    c = Converter(bits=12, full_scale=0.3, noise_levels=0.0)
    x = np.array([0.0, 1e-5, 0.1, -0.1, 0.5, -0.5])
    y = c.quantise(x, np.zeros_like(x))
    assert np.all(np.abs(y[:4] - x[:4]) <= 0.5 * c.step + 1e-15)
    assert y[4] == pytest.approx(0.3 - c.step) and y[5] == pytest.approx(-0.3)


def test_rate_is_measured_not_differenced():
    s = JointSensor(seed=1)
    q = np.full(4, 0.1)
    _, qd = s.measure(0.0, q, np.array([1.0, -1.0, 0.5, 0.0]))
    assert np.allclose(qd, [1.0, -1.0, 0.5, 0.0], atol=(10 + 0.5) * RATE_CONVERTER.step)


def test_deterministic_and_state_restores_exactly():
    a, b = JointSensor(seed=7), JointSensor(seed=7)
    q, qd = np.full(4, 0.05), np.full(4, 0.3)
    for _ in range(5):
        assert all(np.array_equal(x, y) for x, y in zip(a.measure(0, q, qd), b.measure(0, q, qd), strict=True))
    state = a.get_state()
    first = [a.measure(0, q, qd) for _ in range(4)]
    a.measure(0, q, qd)
    a.set_state(state)
    again = [a.measure(0, q, qd) for _ in range(4)]
    assert all(np.array_equal(x[0], y[0]) and np.array_equal(x[1], y[1]) for x, y in zip(first, again, strict=True))
    c = JointSensor(seed=8)
    assert not np.array_equal(c.measure(0, q, qd)[0], JointSensor(seed=7).measure(0, q, qd)[0])
    a.reset()
    assert np.array_equal(a.measure(0, q, qd)[0], JointSensor(seed=7).measure(0, q, qd)[0])
