"""Fin modes and closed-loop runs of the NRL vehicle with the fin model (paper Fig. 6, 8, 10)."""

import dataclasses
import warnings

import numpy as np
import pytest

from biouuv.components.nrl.depth_control import DepthControllerConfig
from biouuv.components.nrl.parameters import NRLParameters
from biouuv.components.nrl.reference import depth_step, simulate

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
    # paper Fig. 10 on the default vehicle (fin roots 3 cm ahead of the CB, z_G = 10 mm) with the designed
    # gains: both meet the spec and agree. Measured: nonlinear overshoot 0.51 %, settling 45.9 s; linearised
    # 0.23 %, 52.1 s; max |Δz| 0.12 m. The step is still authority-limited — δ sits at 0 from 1 s to 44 s
    # (nonlinear), 50 s (linear) — but with the fin lift's pitch moment the linear model's descent at δ = 0
    # stays close to the nonlinear one: 0.0193 against 0.0224 m/s (1.16×; 1.86× with the fins at the CB,
    # below)
    nl = depth_step(P, plant="dive", t_final=120)
    li = depth_step(P, plant="linear", t_final=120)
    for r in (nl, li):
        assert r["overshoot_pct"] <= 30 and r["settling_s"] <= 60  # the spec
        assert abs(np.interp(60.0, r["t"], r["z"]) - 1.0) < 0.05
        assert abs(r["z"][-1] - 1.0) < 0.01  # both end at the target
        assert np.all((r["control_delta"] >= 0) & (r["control_delta"] <= 1))
        assert np.min(r["control_delta"][:30]) == 0.0
    assert nl["overshoot_pct"] == pytest.approx(0.51, abs=0.05) and li["overshoot_pct"] == pytest.approx(0.23, abs=0.05)
    assert nl["settling_s"] == pytest.approx(45.9, abs=0.5) and li["settling_s"] == pytest.approx(52.1, abs=0.5)
    assert abs(nl["settling_s"] - li["settling_s"]) < 10.0  # Fig. 10: similar settling
    assert np.max(np.abs(nl["z"] - li["z"])) < 0.15
    assert _slope(li, 15, 30) == pytest.approx(0.0193, abs=5e-4)
    assert _slope(nl, 15, 30) / _slope(li, 15, 30) == pytest.approx(1.16, abs=0.05)


def test_one_metre_depth_step_with_the_fins_at_the_cb_misses_fig_10():
    """Evidence against the previous default (fin roots at the CB, z_G = 5 mm, its gains 9.5/0.1/3.0 by
    the same design procedure): the nonlinear vehicle meets the spec (1.4 %, 44.8 s) but the linearised
    model settles only at 78 s (0.73 m at 60 s). With no lift moment, δ sits at 0 from 1 s to 44 s
    (nonlinear), 77 s (linear), and at δ = 0 the linear model descends at 0.0124 m/s against the nonlinear
    0.023 m/s (the speed drops from 0.205 to 0.126 m/s, which shrinks the u·w pitch moment that turns heave
    into climb; the linearisation keeps u0 in it)."""
    p = dataclasses.replace(P, fin_x=0.0, z_G=0.005)
    config = DepthControllerConfig.for_vehicle(p, kp=9.5, ki=0.1, kd=3.0)
    nl = depth_step(p, plant="dive", t_final=120, config=config)
    li = depth_step(p, plant="linear", t_final=120, config=config)
    assert nl["overshoot_pct"] <= 30 and nl["settling_s"] <= 60
    assert nl["settling_s"] == pytest.approx(44.8, abs=0.5)
    assert li["overshoot_pct"] <= 30 and li["settling_s"] == pytest.approx(78.2, abs=0.5)
    assert np.min(nl["control_delta"][:30]) == 0.0 and np.min(li["control_delta"][:30]) == 0.0
    assert _slope(li, 15, 30) == pytest.approx(0.0124, abs=5e-4)
    assert _slope(nl, 15, 30) / _slope(li, 15, 30) == pytest.approx(1.86, abs=0.1)


def test_small_depth_step_linear_and_nonlinear_agree():
    # a 2 cm step keeps δ inside its limits (Kp·2 cm = 0.1 from the trim δ 0.342); measured max |Δz| 1.2 %
    # of the step, overshoot 3.7 % (nonlinear) and 3.2 % (linear)
    step = 0.02
    nl = depth_step(P, plant="dive", t_final=60, step=step)
    li = depth_step(P, plant="linear", t_final=60, step=step)
    assert np.all((nl["control_delta"] > 0) & (nl["control_delta"] < 1))
    assert np.max(np.abs(nl["z"] - li["z"])) < 0.03 * step
    assert abs(nl["overshoot_pct"] - li["overshoot_pct"]) < 1.0


def test_closed_loop_step_with_fin_ripple_and_in_6dof():
    r = depth_step(P, plant="6dof", fin_mode="mean_sinusoid", t_final=70, rtol=1e-5)
    assert r["overshoot_pct"] <= 30 and r["settling_s"] <= 60
    # δ changes only at sample instants (two strokes), and is held over each stroke
    d = r["stroke_delta"]
    assert np.array_equal(d[0::2], d[1::2])
