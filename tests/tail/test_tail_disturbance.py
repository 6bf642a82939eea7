"""Caudal-fin disturbance (REFERENCE A3): 150 in-lbf about the caudal joint, τ_ext = J_finᵀ F, shapes."""

from __future__ import annotations

import numpy as np
import pytest

from biouuv.components.tail import rigid
from biouuv.components.tail.disturbance import DISTURBANCE_MOMENT, FinDisturbance, fin_centre_of_pressure
from biouuv.components.tail.parameters import DEFAULT_TAIL
from biouuv.units import INCH

P = DEFAULT_TAIL


def test_moment_about_caudal_joint_is_150_inlbf_at_any_pose():
    assert pytest.approx(16.95, abs=0.01) == DISTURBANCE_MOMENT
    d = FinDisturbance(P, shape="step")
    rng = np.random.default_rng(2)
    for _ in range(20):
        q = rng.uniform(-0.4, 0.4, 4)
        tau = d.torques(1.0, q)
        # r × F about joint 4, from the geometry
        pts = rigid.link_points(q, P)
        r = rigid.point_position(q, P, 4, d.distance) - pts[3]
        th = q.sum()
        f = d.force(1.0) * np.array([-np.sin(th), np.cos(th)])
        assert tau[3] == pytest.approx(r[0] * f[1] - r[1] * f[0], rel=1e-12)
        assert tau[3] == pytest.approx(16.95, abs=0.01)
        # every joint k: the moment of the same force about joint k
        for k in range(4):
            rk = rigid.point_position(q, P, 4, d.distance) - pts[k]
            assert tau[k] == pytest.approx(rk[0] * f[1] - rk[1] * f[0], rel=1e-12)


def test_virtual_work():
    d = FinDisturbance(P, shape="step")
    q = np.array([0.1, -0.2, 0.15, 0.3])
    dq = 1e-7 * np.array([1.0, -2.0, 0.5, 3.0])
    dr = rigid.point_position(q + dq, P, 4, d.distance) - rigid.point_position(q - dq, P, 4, d.distance)
    th = q.sum()
    f = d.force(0.0) * np.array([-np.sin(th), np.cos(th)])
    assert d.torques(0.0, q) @ (2 * dq) == pytest.approx(f @ dr, rel=1e-6)


def test_point_of_application_is_the_fin_planform_centroid():
    d = fin_centre_of_pressure(P)
    assert d / INCH == pytest.approx(10 * (2.3 + 2 * 24) / (3 * (2.3 + 24)), rel=1e-12)  # 6.375 in
    x = np.linspace(0, P.link_lengths[3], 100001)
    s = np.interp(x, [0, P.link_lengths[3]], P.section_depths[3:])
    assert d == pytest.approx(np.trapezoid(s * x, x) / np.trapezoid(s, x), rel=1e-8)
    assert FinDisturbance(P).force_amplitude == pytest.approx(DISTURBANCE_MOMENT / d)


def test_shapes():
    step = FinDisturbance(P, shape="step", start_time=0.5)
    assert step.force(0.49) == 0.0 and step.force(0.5) == step.force_amplitude
    assert np.allclose(step.torques(0.2), 0.0)
    sine = FinDisturbance(P, shape="sine", frequency=2.0, phase=0.3, start_time=1.0)
    assert sine.caudal_moment(1.1) == pytest.approx(DISTURBANCE_MOMENT * np.sin(2 * np.pi * 2.0 * 0.1 + 0.3))
    rnd = FinDisturbance(P, shape="random", seed=4, hold=0.05)
    t = np.linspace(0, 2, 801)
    f = np.array([rnd.force(x) for x in t])
    assert np.abs(f).max() <= rnd.force_amplitude and np.abs(f).max() > 0.8 * rnd.force_amplitude
    assert np.unique(f).size == pytest.approx(2 / 0.05, abs=2)  # piecewise constant on the hold grid
    assert [rnd.force(x) for x in t[::-1]] == list(f[::-1])  # order-independent
    assert FinDisturbance(P, shape="random", seed=4, hold=0.05).force(0.33) == rnd.force(0.33)
    assert FinDisturbance(P, shape="random", seed=5, hold=0.05).force(0.33) != rnd.force(0.33)
    assert FinDisturbance(P, shape="none").force(3.0) == 0.0
    with pytest.raises(ValueError):
        FinDisturbance(P, shape="square")
    with pytest.raises(ValueError):
        FinDisturbance(P, distance=1.0)
