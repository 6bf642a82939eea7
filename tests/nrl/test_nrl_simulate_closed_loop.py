"""Fin modes and closed-loop runs of the NRL vehicle with the fin model (paper Fig. 6, 8, 10)."""

import warnings

import numpy as np
import pytest

from biouuv.components.nrl.parameters import NRLParameters
from biouuv.components.nrl.simulate import depth_step, simulate

warnings.filterwarnings("ignore", module="control")
P = NRLParameters()


def test_fin_force_modes_give_nearly_the_same_response():
    # paper Fig. 8: the 0.5 s stroke is much faster than the vehicle
    runs = {
        m: simulate(P, t_final=30, delta=0.6, fin_mode=m, rtol=1e-5) for m in ("mean", "mean_sinusoid", "time_history")
    }
    ref = runs["mean"]["x"][-1]
    for m in ("mean_sinusoid", "time_history"):
        x = runs[m]["x"]
        last = runs[m]["t"] >= 25
        assert x[last, 3].mean() == pytest.approx(ref[3], rel=0.03)  # forward speed
        assert x[-1, 1] == pytest.approx(ref[1], abs=0.05)  # depth after 30 s


def _slope(run, t0, t1):
    t, z = run["t"], run["z"]
    i0, i1 = np.searchsorted(t, t0), np.searchsorted(t, t1)
    return (z[i1] - z[i0]) / (t[i1] - t[i0])


def test_closed_loop_one_metre_depth_step_nonlinear_and_linear():
    nl = depth_step(P, plant="dive", t_final=120)
    li = depth_step(P, plant="linear", t_final=120)
    # the spec on the nonlinear model (measured: overshoot 1.4 %, settling 44.8 s)
    assert nl["overshoot_pct"] <= 30 and nl["settling_s"] <= 60
    # the linearised model overshoots as little but settles only at 78 s: with the fins at the CB (default)
    # the 1 m step is authority-limited — δ sits at 0 from 1 s to 45 s (nonlinear), 79 s (linear) — and at
    # δ = 0 the linear model descends at 0.0124 m/s against the nonlinear 0.023 m/s (the speed drops from
    # 0.205 to 0.126 m/s, which shrinks the u·w pitch moment that turns heave into climb)
    assert li["overshoot_pct"] <= 30 and 60 < li["settling_s"] < 90
    assert np.min(nl["control_delta"][:30]) == 0.0 and np.min(li["control_delta"][:30]) == 0.0
    assert _slope(li, 15, 30) == pytest.approx(0.0124, abs=5e-4)
    assert _slope(nl, 15, 30) / _slope(li, 15, 30) == pytest.approx(1.86, abs=0.1)
    for r in (nl, li):  # both end at the target
        assert abs(r["z"][-1] - 1.0) < 0.01
        assert np.all((r["control_delta"] >= 0) & (r["control_delta"] <= 1))


def test_small_depth_step_linear_and_nonlinear_agree():
    # paper Fig. 10 (linear and nonlinear responses nearly coincide) holds in the linear regime: a 2 cm
    # step keeps δ inside its limits (Kp·2 cm = 0.19); measured max |Δz| 8.5 % of the step, overshoot
    # 5.5 % (nonlinear) and 4.7 % (linear)
    step = 0.02
    nl = depth_step(P, plant="dive", t_final=60, step=step)
    li = depth_step(P, plant="linear", t_final=60, step=step)
    assert np.all((nl["control_delta"] > 0) & (nl["control_delta"] < 1))
    assert np.max(np.abs(nl["z"] - li["z"])) < 0.1 * step
    assert abs(nl["overshoot_pct"] - li["overshoot_pct"]) < 2.0


def test_closed_loop_step_with_fin_ripple_and_in_6dof():
    r = depth_step(P, plant="6dof", fin_mode="mean_sinusoid", t_final=70, rtol=1e-5)
    assert r["overshoot_pct"] <= 30 and r["settling_s"] <= 60
    # δ changes only at sample instants (two strokes), and is held over each stroke
    d = r["stroke_delta"]
    assert np.array_equal(d[0::2], d[1::2])
