"""The VCUUV tail FMUs: clean model descriptions, exact state round trips, the co-simulation against the
monolithic reference, the stable added-mass partition vs the naive one, and the gain design."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy.validation import validate_fmu
from support import SCENARIOS, state_round_trip

from biouuv.components.tail.control import ComputedTorqueController, bryson_lqr_gains
from biouuv.components.tail.lighthill import DiscreteLighthill, added_mass_ratio
from biouuv.components.tail.model import TailModel
from biouuv.components.tail.parameters import DEFAULT_SPEED, DEFAULT_TAIL
from biouuv.components.tail.reference import simulate_monolithic
from biouuv.components.tail.rigid import inertia_and_coriolis
from biouuv.components.tail.trajectory import DEFAULT_TRAJECTORY
from biouuv.cosim.engine import RunOptions, Simulation, run_scenario
from biouuv.cosim.recorder import read_results
from biouuv.scenario import load_scenario

TAIL_FMUS = [
    "TailPlant",
    "TailHydrodynamics",
    "TailTrajectory",
    "TailController",
    "JointSensor",
    "TorqueDisturbance",
    "SpineWaveLoads",
    "JointKalmanFilter",
    "HydraulicActuator",
]


@pytest.mark.parametrize("name", TAIL_FMUS)
def test_tail_fmu_is_clean_and_its_state_round_trips(name, fmu_dir):
    path = fmu_dir / f"{name}.fmu"
    assert validate_fmu(str(path)) == []
    first, again = state_round_trip(path)
    assert first == again


def _cosim_vs_monolithic(step: float, tmp_path) -> float:
    out = tmp_path / f"tail_{step}"
    result = run_scenario(
        load_scenario(SCENARIOS / "vcuuv_tracking.yaml"),
        RunOptions(out_dir=out, plot=False, progress=False, step=step),
    )
    assert result.status == "ok", result.summary["error"]
    data = read_results(out / "results.csv", [f"plant.q[{i}]" for i in range(1, 5)])
    model = TailModel()
    kp, kd = bryson_lqr_gains(0.003, 0.019, 10.0)
    controller = ComputedTorqueController(model, DEFAULT_TRAJECTORY, DEFAULT_SPEED, kp, kd)
    mono = simulate_monolithic(10.0, step, controller, model, DEFAULT_SPEED, np.zeros(4), np.zeros(4))
    q = np.column_stack([data[f"plant.q[{i}]"] for i in range(1, 5)])
    assert q.shape == mono.q.shape
    return float(np.max(np.abs(q - mono.q)))


def test_cosimulated_tail_matches_the_monolithic_reference(fmu_dir, tmp_path):
    """Separate TailPlant, TailHydrodynamics and controller FMUs through the master vs the combined model
    integrated by scipy with the controller held over each step: ≤ 1e-4 rad over 10 s at 1 ms, and the
    difference (the hydrodynamic loads held over a step) shrinks with the step."""
    fine = _cosim_vs_monolithic(1e-3, tmp_path)
    coarse = _cosim_vs_monolithic(2e-3, tmp_path)
    assert fine <= 1e-4
    assert fine < 0.7 * coarse


def _added_mass_partition_run(h: float, n_steps: int, lagged: bool) -> np.ndarray:
    """Max |q̈| per step of the tail under a constant actuator torque, integrated with
    - the naive partition (``lagged``): the plant solves H q̈ = τ + f with the added-mass force f = −Λ q̈
      computed from the previous step's acceleration (exchanging the full hydrodynamic load as an input);
    - ours: the plant solves (H + Λ) q̈ = τ (Λ travels with the inertia)."""
    hydro = DiscreteLighthill(DEFAULT_TAIL)
    tau = np.array([40.0, 20.0, 10.0, 5.0])
    q, qd, qdd = np.zeros(4), np.zeros(4), np.zeros(4)
    history = []
    for _ in range(n_steps):
        h_mat, c = inertia_and_coriolis(q, qd, DEFAULT_TAIL)
        if lagged:
            qdd = np.linalg.solve(h_mat, tau - hydro.Lambda @ qdd - c)
        else:
            qdd = np.linalg.solve(h_mat + hydro.Lambda, tau - c)
        qd = qd + h * qdd
        q = q + h * qd
        history.append(float(np.max(np.abs(qdd))))
    return np.array(history)


@pytest.mark.parametrize("h", [1e-3, 1e-4, 1e-5])
def test_naive_lagged_added_mass_partition_diverges_at_any_step(h):
    """q̈_n = H⁻¹(τ − Λ q̈_{n−1}): the error is multiplied by −H⁻¹Λ (spectral radius ≈ 34) every step, whatever
    the step size; with Λ carried by the plant the same torque gives a bounded, smooth acceleration."""
    assert added_mass_ratio(DEFAULT_TAIL) > 30
    naive = _added_mass_partition_run(h, 5, lagged=True)
    ours = _added_mass_partition_run(h, 5, lagged=False)
    assert naive[-1] > 1e5 * ours[-1]
    growth = naive[1:] / naive[:-1]
    assert np.all((growth > 20) & (growth < 50)), growth
    assert np.ptp(ours) < 0.01 * ours[0]


def test_the_master_refuses_the_naive_wiring(fmu_dir, tmp_path):
    """Feeding the full hydrodynamic load (with −Λ q̈) back to a plant without Λ is a real algebraic loop
    through the plant's q̈; the master finds it and its iteration diverges — it stops with the loop named,
    while our partition (vcuuv_tracking) runs."""
    text = (SCENARIOS / "vcuuv_tracking.yaml").read_text()
    text = text.replace(
        "  - hydro.tau_hydro[*] -> plant.tau_hydro[*]\n", "  - hydro.tau_total[*] -> plant.tau_hydro[*]\n"
    )
    text = text.replace("  - hydro.Lambda[*] -> plant.Lambda[*]\n", "")
    path = tmp_path / "naive.yaml"
    path.write_text(text)
    sim = Simulation(load_scenario(path), RunOptions(out_dir=tmp_path / "naive", plot=False, progress=False))
    plan = sim.prepare()
    assert any("plant.qdd[4]" in loop and "hydro.tau_total[4]" in loop for loop in plan.loops)
    result = sim.run()
    assert result.status == "error" and "did not converge" in result.summary["error"]


def test_loose_gains_miss_the_spec_and_the_design_gains_meet_it(fmu_dir, tmp_path):
    """The design choice the README describes: with the looser Bryson limits (K_P = 1000) the caudal joint
    misses the 0.01 rad spec at −25 % model error; the design-spec limits (K_P = 3333) meet it."""
    loose = run_scenario(
        load_scenario(SCENARIOS / "vcuuv_loose_gains_minus25.yaml"),
        RunOptions(out_dir=tmp_path / "loose", plot=False, progress=False, stop=4.0),
    )
    checks = {c["name"]: c for c in loose.summary["checks"]}
    assert not checks["position_spec[4]"]["passed"] and checks["position_spec[4]"]["value"] > 0.012
    tight = run_scenario(
        load_scenario(SCENARIOS / "vcuuv_model_minus25.yaml"),
        RunOptions(out_dir=tmp_path / "tight", plot=False, progress=False, stop=4.0),
    )
    assert tight.status == "ok"
    assert {c["name"]: c for c in tight.summary["checks"]}["position_error[4]"]["value"] < 0.006


def test_unknown_shape_stops_at_initialisation_with_the_parameter_named(fmu_dir, tmp_path):
    text = (SCENARIOS / "vcuuv_disturbance.yaml").read_text().replace("shape: step", "shape: stepp")
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    result = run_scenario(load_scenario(path), RunOptions(out_dir=tmp_path / "bad", plot=False, progress=False))
    assert result.exit_code == 2 and result.status == "error"
    assert "shape" in result.summary["error"] and "stepp" in result.summary["error"]
