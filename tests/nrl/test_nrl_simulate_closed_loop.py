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
        m: simulate(P, t_final=30, delta=0.6, fin_mode=m, rtol=1e-5)
        for m in ("mean", "mean_sinusoid", "time_history")
    }
    ref = runs["mean"]["x"][-1]
    for m in ("mean_sinusoid", "time_history"):
        x = runs[m]["x"]
        last = runs[m]["t"] >= 25
        assert x[last, 3].mean() == pytest.approx(ref[3], rel=0.03)  # forward speed
        assert x[-1, 1] == pytest.approx(ref[1], abs=0.05)  # depth after 30 s


def test_closed_loop_one_metre_depth_step_nonlinear_and_linear():
    nl = depth_step(P, plant="dive", t_final=100)
    li = depth_step(P, plant="linear", t_final=100)
    assert nl["overshoot_pct"] <= 30 and nl["settling_s"] <= 60
    assert li["overshoot_pct"] <= 30 and li["settling_s"] <= 60
    # paper Fig. 10: linear and nonlinear responses nearly coincide
    assert abs(nl["settling_s"] - li["settling_s"]) < 10
    assert abs(nl["overshoot_pct"] - li["overshoot_pct"]) < 5
    assert np.max(np.abs(nl["z"] - li["z"])) < 0.15
    assert np.all((nl["control_delta"] >= 0) & (nl["control_delta"] <= 1))


def test_closed_loop_step_with_fin_ripple_and_in_6dof():
    r = depth_step(P, plant="6dof", fin_mode="mean_sinusoid", t_final=70, rtol=1e-5)
    assert r["overshoot_pct"] <= 30 and r["settling_s"] <= 60
    # δ changes only at sample instants (two strokes), and is held over each stroke
    d = r["stroke_delta"]
    assert np.array_equal(d[0::2], d[1::2])
