"""Discrete depth controller: signs, anti-windup, averaging, explicit state (REFERENCE B3)."""

import numpy as np
import pytest

from biouuv.components.nrl.depth_control import (
    DepthController,
    DepthControllerConfig,
    SampleAverager,
    SampleSchedule,
)
from biouuv.components.nrl.fins import mean_lift
from biouuv.components.nrl.parameters import parameter_set
from biouuv.components.nrl.trim import find_trim

P = parameter_set("identified")


def test_hover_bias_balances_net_weight():
    cfg = DepthControllerConfig.for_vehicle(P)
    assert float(mean_lift(cfg.delta0, P.fins)) == pytest.approx(P.net_weight, rel=1e-12)
    assert 0.45 < cfg.delta0 < 0.55


def test_signs_and_bumpless_start():
    # with an integral, the start is bumpless at any δ (the integral is preset to it)
    cfg = DepthControllerConfig.for_vehicle(P, kp=0.5, ki=0.02, kd=0.0)
    c = DepthController(cfg)
    c.initialise(2.0, 0.3)
    assert c.step(2.0, 0.0, 2.0) == pytest.approx(0.3)  # steady: no bump
    c2 = c.copy()
    assert c2.step(2.0, 0.0, 2.5) < 0.3  # too shallow → less lift
    c3 = c.copy()
    assert c3.step(2.0, 0.05, 2.0) < 0.3  # nose-up pitch rate → less lift (damps)
    assert c.step(2.0, 0.0, 2.0) == pytest.approx(0.3)  # copies are independent


def test_default_controller_starts_without_a_bump_at_the_trim():
    """The paper's loop has no integral (DEFAULT_GAINS): bumpless only because the budget trims the vehicle level
    at the hover bias, so the trim δ is δ0."""
    cfg = DepthControllerConfig.for_vehicle(P)
    assert cfg.ki == 0.0 and cfg.sampling == "instant"
    c = DepthController(cfg)
    delta = find_trim(P)["delta"]
    c.initialise(1.0, delta)
    assert c.step(1.0, 0.0, 1.0) == pytest.approx(delta, abs=1e-12)


def test_anti_windup_freezes_integral_in_saturation():
    cfg = DepthControllerConfig.for_vehicle(P, kp=2.0, ki=0.02, kd=0.0)
    c = DepthController(cfg)
    c.initialise(0.0, cfg.delta0)
    for _ in range(50):
        d = c.step(0.0, 0.0, 5.0)  # 5 m too shallow for 50 s
    assert d == 0.0
    assert c.state.integral == pytest.approx(0.0, abs=1e-12)  # never integrated while saturated
    # error reverses: output leaves the limit at once (no wound-up integral to unwind)
    assert c.step(5.2, 0.0, 5.0) > 0.0


def test_stroke_averaging_removes_the_fin_ripple():
    dt, f = 0.01, 2.0
    avg = SampleAverager()
    for k in range(100):  # one 1 s sample = two strokes
        t = k * dt
        avg = avg.add(3.0 + 0.2 * np.sin(2 * np.pi * f * t + 0.4) + 0.1 * np.sin(4 * np.pi * f * t), dt)
    assert avg.mean() == pytest.approx(3.0, abs=1e-12)
    # a point sample of the same signal at the 1 s rate aliases the ripple to a constant offset
    assert abs(3.0 + 0.2 * np.sin(0.4) - 3.0) > 0.05


def test_sample_schedule_whole_strokes_and_due_times():
    s = SampleSchedule(1.0, 0.5)
    assert s.strokes_per_sample == 2
    assert [k for k in range(7) if s.due_at_stroke(k)] == [2, 4, 6]  # never at the start
    h = 0.01  # base steps: a sample at every whole second, also after accumulated round-off
    t, window, samples = 0.0, 0.0, []
    for n in range(300):
        t = (n + 1) * h
        if s.due(window, t):
            samples.append(round(t, 9))
            window = t
    assert samples == [1.0, 2.0, 3.0]
    for bad in ((0.75, 0.5), (0.25, 0.5)):
        with pytest.raises(ValueError, match="not a whole number of strokes"):
            SampleSchedule(*bad)
