"""The free-swimming VCUUV through the master: the new FMUs, momentum conservation of hull + tail in a vacuum,
recoil, the co-simulation against the monolithic model (components/tail/swimming.py), and why the tail's
controller must model the free hull."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy.validation import validate_fmu
from support import SCENARIOS, state_round_trip

from biouuv.components.tail.control import bryson_lqr_gains, computed_torque
from biouuv.components.tail.hull import HullModel
from biouuv.components.tail.lighthill import BaseMotion
from biouuv.components.tail.model import TailModel
from biouuv.components.tail.parameters import DEFAULT_TAIL
from biouuv.components.tail.reference import simulate_free_swimming
from biouuv.components.tail.report import tail_report
from biouuv.components.tail.swimming import FreeSwimmingModel, recoil_inertia
from biouuv.components.tail.trajectory import DEFAULT_TRAJECTORY
from biouuv.cosim.engine import RunOptions, run_scenario
from biouuv.cosim.recorder import read_results
from biouuv.scenario import load_scenario

FREE = SCENARIOS / "vcuuv_free_swimming.yaml"


@pytest.mark.parametrize("name", ["VcuuvHull", "HeadingController", "TurnMonitor"])
def test_swimming_fmu_is_clean_and_its_state_round_trips(name, fmu_dir):
    path = fmu_dir / f"{name}.fmu"
    assert validate_fmu(str(path)) == []
    first, again = state_round_trip(path)
    assert first == again


def _variant(tmp_path, name: str, replacements: list[tuple[str, str]], record_interval: bool = False):
    text = FREE.read_text()
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new)
    if not record_interval:
        text = text.replace(", record_interval: 0.01", "")
    path = tmp_path / f"{name}.yaml"
    path.write_text(text.replace("name: vcuuv_free_swimming", f"name: {name}"))
    return load_scenario(path)


def _run(scenario, tmp_path, stop: float, step: float | None = None):
    """Run ``scenario`` to ``stop`` at ``step`` (default: the scenario's, 2 ms)."""
    out = tmp_path / f"{scenario.name}_{step}"
    result = run_scenario(scenario, RunOptions(out_dir=out, plot=False, progress=False, stop=stop, step=step))
    assert result.status in ("ok", "check_failed"), result.summary["error"]
    return read_results(out / "results.csv")


def test_hull_and_tail_conserve_momentum_in_a_vacuum(fmu_dir, tmp_path):
    """Hydrodynamics off (the hull's water off, the tail's water density 1e-9): only the actuators act, and they are
    internal. From rest, the total momentum and angular momentum (hull outputs) stay zero and the centre of mass
    of hull + links (from the recorded pose and the chain's first moment) stays put to a few micrometres, while
    the tail beats and the hull recoils by centimetres and degrees."""
    scenario = _variant(
        tmp_path,
        "vacuum",
        [
            ("  hull:  {fmu: VcuuvHull}", "  hull:  {fmu: VcuuvHull, parameters: {hydrodynamics: false}}"),
            ("  hydro: {fmu: TailHydrodynamics}", "  hydro: {fmu: TailHydrodynamics, parameters: {density: 1.0e-9}}"),
            ("parameters: {free_swimming: true}", "parameters: {density: 1.0e-9}"),
            (
                "  - hull.drag\n",
                "  - hull.drag\n  - hull.momentum[*]\n  - hull.angular_momentum\n  - plant.first_moment[*]\n",
            ),
        ],
    )
    data = _run(scenario, tmp_path, stop=3.0)
    hull = HullModel(hydrodynamics=False)
    m_t = sum(DEFAULT_TAIL.masses)
    # the links' centre of mass in body axes, then the whole vehicle's, in earth axes
    tail_x = hull.bridge_x - data["plant.first_moment[1]"] / m_t
    tail_y = data["plant.first_moment[2]"] / m_t
    body_x = (hull.mass * hull.cg_x + m_t * tail_x) / (hull.mass + m_t)
    body_y = m_t * tail_y / (hull.mass + m_t)
    c, s = np.cos(data["hull.psi"]), np.sin(data["hull.psi"])
    com_n = data["hull.x"] + c * body_x - s * body_y
    com_e = data["hull.y"] + s * body_x + c * body_y
    links_speed = np.max(np.abs(data["plant.qd[4]"])) * 0.25  # scale of the links' own velocity
    momentum_scale = m_t * links_speed
    print(
        f"vacuum: |P| ≤ {np.max(np.abs(data['hull.momentum[1]'])):.2e}, {np.max(np.abs(data['hull.momentum[2]'])):.2e}"
        f" kg m/s, |L| ≤ {np.max(np.abs(data['hull.angular_momentum'])):.2e} kg m²/s (scale {momentum_scale:.1f});"
        f" centre of mass moves {max(np.ptp(com_n), np.ptp(com_e)):.2e} m;"
        f" hull sways ±{np.ptp(data['hull.y']) / 2:.3f} m, yaws ±{np.degrees(np.ptp(data['hull.psi'])) / 2:.2f}°"
    )
    assert np.max(np.abs(data["hull.momentum[1]"])) < 1e-9 * momentum_scale
    assert np.max(np.abs(data["hull.momentum[2]"])) < 1e-9 * momentum_scale
    assert np.max(np.abs(data["hull.angular_momentum"])) < 1e-9 * momentum_scale
    # second order in the step (the tail's values extrapolated over the hull's step): 1.5e-6 m at 2 ms, 3.7e-7 at 1 ms
    assert np.ptp(com_n) < 5e-6 and np.ptp(com_e) < 5e-6
    assert np.ptp(data["hull.y"]) > 0.01 and np.ptp(data["hull.psi"]) > math.radians(2)  # the hull does recoil


def test_an_immovable_hull_gives_the_towing_tank_thrust(fmu_dir, tmp_path):
    """Recoil off in the limit: a hull a million times heavier, started at 8 ft/s, neither slows nor recoils, and
    the tail's period-mean thrust is the towing tank's (tail_report, 27.29 N) — so the lower thrust of the real
    vehicle at the same speed is the recoil's doing."""
    heavy = "{fmu: VcuuvHull, parameters: {mass: 1.0e8, yaw_inertia: 1.0e8, u0: 2.4384}}"
    real = "{fmu: VcuuvHull, parameters: {u0: 2.4384}}"
    towed = tail_report(speeds=())["thrust"]
    means = {}
    for name, hull in (("heavy", heavy), ("real", real)):
        controller = "parameters: {free_swimming: true}" if name == "real" else "parameters: {free_swimming: false}"
        scenario = _variant(
            tmp_path,
            name,
            [("  hull:  {fmu: VcuuvHull}", f"  hull:  {hull}"), ("parameters: {free_swimming: true}", controller)],
        )
        data = _run(scenario, tmp_path, stop=3.0)
        t = data["time"]
        means[name] = float(np.mean(data["hydro.thrust"][(t >= 2.0) & (t < 3.0)]))
        if name == "heavy":
            assert np.ptp(data["hull.u"]) < 1e-5 and np.max(np.abs(data["hull.psi"])) < 1e-5
    print(f"thrust at 8 ft/s: towing tank {towed:.3f} N, immovable {means['heavy']:.3f} N, real {means['real']:.3f} N")
    assert means["heavy"] == pytest.approx(towed, rel=2e-3)
    assert means["real"] < 0.5 * towed  # measured 0.20 of it at 8 ft/s


def _monolithic_controller():
    """The co-simulation's controller as a function: computed torque with the free-swimming model (recoil
    inertia, the hull's velocities at the bridge), U = u, sampled at the communication points."""
    model = TailModel(recoil=recoil_inertia())
    kp, kd = bryson_lqr_gains(0.003, 0.019, 10.0)
    hull = HullModel()

    def controller(t, q, qd, nu):
        q_ref, qd_ref, qdd_ref = DEFAULT_TRAJECTORY(t)
        bridge = hull.bridge_motion(nu, (0.0, 0.0, 0.0)).base
        base = BaseMotion(bridge.velocity, bridge.rate)
        return computed_torque(model, q, qd, q_ref, qd_ref, qdd_ref, nu[0], kp, kd, base=base)[0]

    return controller


def test_cosimulation_matches_the_monolithic_vehicle(fmu_dir, tmp_path):
    """Five FMUs (hull, plant, hydrodynamics, trajectory, controller) through the master against Kane's equations of
    the whole vehicle integrated by scipy with the controller held per step, 1 s from rest. The difference is
    the partition's (the tail's values extrapolated over the hull's step, the loads held): small, and smaller at
    the finer step."""
    scenario = _variant(tmp_path, "cosim", [])
    worst = {}
    for step in (2e-3, 1e-3):
        data = _run(scenario, tmp_path, stop=1.0, step=step)
        mono = simulate_free_swimming(1.0, step, _monolithic_controller(), FreeSwimmingModel())
        diffs = {
            "u": np.max(np.abs(data["hull.u"] - mono.nu[:, 0])) / np.ptp(mono.nu[:, 0]),
            "r": np.max(np.abs(data["hull.r"] - mono.nu[:, 2])) / np.ptp(mono.nu[:, 2]),
            "psi": np.max(np.abs(data["hull.psi"] - mono.pose[:, 2])) / np.ptp(mono.pose[:, 2]),
            "q4": np.max(np.abs(data["plant.q[4]"] - mono.q[:, 3])) / np.ptp(mono.q[:, 3]),
        }
        worst[step] = max(diffs.values())
        print(f"co-simulation vs monolithic at {step * 1e3:g} ms, relative to each signal's range: {diffs}")
    assert worst[1e-3] < 6e-4  # relative to each signal's range; measured 4.2e-4 (r) at 1 ms, 9.4e-4 at 2 ms
    assert worst[1e-3] < 0.7 * worst[2e-3]


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the divergence overflows, as it should
def test_the_fixed_base_controller_is_unstable_on_the_free_vehicle_at_1_ms():
    """The documents' computed torque models the tail on a fixed bridge, M̂ = H + Λ. On the free vehicle the
    actuators accelerate the joints through H + Λ − C M_b⁻¹ Cᵀ, whose swing mode (tail one way, hull yawing back)
    is 4.7× lighter: the sampled loop's K_D·h = 0.53 becomes 2.5 > 2 and diverges within a fraction of a second
    (monolithic model, no co-simulation involved). With the recoil in the controller's model it does not."""
    model = FreeSwimmingModel()
    mass, _ = model.rigid_terms(np.zeros(4), np.zeros(7))
    mass = mass + model.added_mass
    effective = mass[3:, 3:] - mass[3:, :3] @ np.linalg.solve(mass[:3, :3], mass[:3, 3:])
    ratio = np.max(np.linalg.eigvals(np.linalg.solve(effective, TailModel().mass_matrix(np.zeros(4)))).real)
    kp, kd = bryson_lqr_gains(0.003, 0.019, 10.0)
    assert ratio == pytest.approx(4.68, abs=0.01)
    assert kd * 1e-3 < 2.0 < kd * 1e-3 * ratio
    fixed = TailModel()

    def documents(t, q, qd, nu):
        q_ref, qd_ref, qdd_ref = DEFAULT_TRAJECTORY(t)
        return computed_torque(fixed, q, qd, q_ref, qd_ref, qdd_ref, nu[0], kp, kd)[0]

    with pytest.raises(RuntimeError):
        result = simulate_free_swimming(0.3, 1e-3, documents, model)
        if np.max(np.abs(result.q)) > 1.0:  # diverged without the integrator giving up
            raise RuntimeError("diverged")
    ours = simulate_free_swimming(0.3, 1e-3, _monolithic_controller(), model)
    assert np.max(np.abs(ours.q - np.array(DEFAULT_TRAJECTORY(ours.t)[0]))) < 1e-3
