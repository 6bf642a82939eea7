"""Fin modes and closed-loop runs of the NRL vehicle with the fin model (paper Fig. 8, 10), on the identified
vehicle under the paper's controller (the PI and loop lag that reproduce its margins)."""

import warnings

import numpy as np
import pytest

from biouuv.components.nrl.depth_control import DepthControllerConfig
from biouuv.components.nrl.linearise import linearise_dive_plane, simulate_discrete_depth_step
from biouuv.components.nrl.parameters import parameter_set
from biouuv.components.nrl.reference import depth_step, simulate

warnings.filterwarnings("ignore", module="control")
P = parameter_set("identified")
LIN = linearise_dive_plane(P)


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


def test_linear_reference_equals_the_exact_discrete_model():
    """Two routes to the same sampled loop: the monolithic reference (solve_ivp stroke by stroke, the fins'
    actuation lag splitting each stroke, the controller sampling the state at the instant) on the linearised plant,
    and the exact discrete model (zero-order hold with the delayed input, linearise.implemented_discrete_model).
    A 2 cm step keeps δ off its limits; the depths agree at the samples to the integration tolerance."""
    config = DepthControllerConfig.for_vehicle(P)
    ref = depth_step(P, step=0.02, plant="linear", t_final=30, lin=LIN, rtol=1e-10)
    disc = simulate_discrete_depth_step(LIN, config, step=0.02, n=30, lag=P.fins.actuation_lag)
    z_ref = np.interp(disc["t"], ref["t"], ref["z"])
    assert np.all((ref["control_delta"] > 0) & (ref["control_delta"] < 1))
    assert np.max(np.abs(z_ref - disc["z_avg"])) < 1e-7 * 0.02 / 1e-3
    assert np.max(np.abs(ref["control_delta"] - disc["delta"][1:30])) < 1e-6


def test_linearisation_error_grows_with_the_step():
    """Fig. 10's "linear ≈ nonlinear" is a small-signal statement: the nonlinear-minus-linear depth difference,
    relative to the step, is far smaller for a 2 cm step than for the 1 m step (second order in the amplitude);
    and for the 1 m step the two still agree within 15 % of the step and end at the same depth."""
    rel = {}
    for step in (0.02, 1.0):
        nl = depth_step(P, plant="dive", t_final=70, step=step, lin=LIN)
        li = depth_step(P, plant="linear", t_final=70, step=step, lin=LIN)
        rel[step] = np.max(np.abs(nl["z"] - li["z"])) / step
        assert abs(nl["z"][-1] - li["z"][-1]) < 0.02 * step
    assert rel[0.02] < 0.1 * rel[1.0]
    assert rel[1.0] < 0.15


def test_closed_loop_step_with_fin_ripple_and_in_6dof():
    """Both fins commanded alike: the 6-DOF vehicle dives exactly as the dive-plane model (the x-z symmetric hull
    couples nothing into the lateral plane; measured |Δz| ≤ 8.5e-6 m at rtol 1e-5, the integration tolerance)."""
    r = depth_step(P, plant="6dof", fin_mode="mean_sinusoid", t_final=70, rtol=1e-5)
    dive = depth_step(P, plant="dive", fin_mode="mean_sinusoid", t_final=70, rtol=1e-5)
    assert np.max(np.abs(r["z"] - dive["z"])) < 3e-5
    assert r["overshoot_pct"] == pytest.approx(dive["overshoot_pct"], abs=0.01)
    # the project's spec for the 1 m step (a requirement, not a measurement: 10.4 %, 30.35 s)
    assert r["overshoot_pct"] <= 30 and r["settling_s"] <= 60
    # δ changes only at sample instants (two strokes), and is held over each stroke
    d = r["stroke_delta"]
    assert np.array_equal(d[0::2], d[1::2])
