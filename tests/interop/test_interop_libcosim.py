"""The same system in OSP libcosim and in our master: an exported SSP runs in libcosim (libcosimpy, in a
subprocess: a crash in the foreign engine must not take the test runner down) and in ``biouuv run FILE.ssp
--algorithm jacobi`` at the same step; the results agree to 1e-6 relative to max(|value|, 1e-3 × range).

SSP has no timed events, so the comparisons run event-free variants (each scenario event applied from the
start, :func:`interop_helpers.event_free`); ``test_event_semantics_differ`` shows what an event does
differently in each engine. Stop times are shortened to keep the suite fast; the step is the scenario's.
"""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest
from interop_helpers import compare, event_free, finish, round_off_signals, shipped_scenario, start_libcosim
from support import run_cli

from biouuv.cosim.engine import RunOptions, run_scenario
from biouuv.cosim.recorder import read_results
from biouuv.ssp import export_ssp, load_ssp

TOLERANCE = 1e-6

#: (scenario, stop time for the comparison)
CROSS_RUNS = [
    ("spring_pid", 10.0),  # two pythonfmu FMUs, a feedthrough controller
    ("spring_pid_actuator", 2.0),  # plus a C FMU (FirstOrderLag) at a 0.2 ms step
    ("spring_pid_third_party", 5.0),  # the C controller without FMU state support, unit conversion m -> mm
    ("vcuuv_tracking", 1.0),  # the nominal VCUUV tail: trajectory, plant, Lighthill hydrodynamics, controller
    ("vcuuv_model_minus25", 1.0),  # the -25 % model-error case of the robustness study
    ("vcuuv_noise_disturbance", 1.0),  # seeded sensor noise and a torque disturbance: 6 FMUs
    ("nrl_open_loop_ribs", 10.0),  # NRL: two 6-DOF bodies with their pectoral fins
    ("nrl_fin_force_modes", 10.0),  # NRL: three dive-plane bodies, three fin-force modes
    ("nrl_depth_step", 10.0),  # NRL closed loop: depth controllers, nonlinear and linearised dive plane
    ("nrl_depth_step_6dof", 10.0),  # NRL closed loop, 6-DOF body
]


@pytest.mark.parametrize(("name", "stop"), CROSS_RUNS, ids=[n for n, _ in CROSS_RUNS])
def test_libcosim_matches_our_jacobi(name, stop, fmu_dir, c_fixtures, tmp_path):
    scenario = event_free(shipped_scenario(name))
    ssp = tmp_path / f"{name}.ssp"
    exported = export_ssp(scenario, ssp, RunOptions(stop=stop, plot=False, progress=False))
    theirs = tmp_path / "libcosim.csv"
    proc = start_libcosim(ssp, theirs, exported.record)  # the two engines run side by side
    # ours as a user runs it, in a process of its own too (pythonfmu caches FMU modules per process)
    r = run_cli("run", str(ssp), "--algorithm", "jacobi", "--out", str(tmp_path / "ours"), "--no-plot", "--no-progress")
    assert r.returncode in (0, 1), r.stdout + r.stderr  # 1: a check meant for the full run failed on the short one
    finish(proc)
    errors = compare(tmp_path / "ours" / "results.csv", theirs)
    worst = max(errors, key=errors.get)
    info = json.loads((tmp_path / "libcosim.json").read_text())
    print(
        f"{name}: {len(errors)} signals, {info['steps']} steps of {info['step_ns']} ns (libcosim {info['libcosim']}); "
        f"largest relative difference {errors[worst]:.3g} ({worst}); round-off signals (|x| < 1e-12): "
        f"{round_off_signals(tmp_path / 'ours' / 'results.csv') or 'none'}"
    )
    assert errors[worst] <= TOLERANCE, {k: v for k, v in errors.items() if v > TOLERANCE}


def test_event_semantics_differ(fmu_dir, tmp_path):
    """spring_pid *with* its event (set point 0 → 0.5 m at t = 1 s), applied in libcosim through its override
    manipulator: identical before the event; libcosim passes the new set point to the controller at the start
    of the step from t = 1 s, but the plant receives the controller's answer one step later than in our master,
    which refreshes the changed FMU's outputs at the event point (see the README, "Interoperability")."""
    scenario = shipped_scenario("spring_pid")
    ssp = tmp_path / "spring_pid.ssp"
    exported = export_ssp(scenario, ssp)
    theirs = tmp_path / "libcosim.csv"
    proc = start_libcosim(ssp, theirs, exported.record, events=["1.0:ctrl.setpoint=0.5"])
    run_scenario(load_ssp(ssp), RunOptions(out_dir=tmp_path / "ours", algorithm="jacobi", plot=False, progress=False))
    finish(proc)
    a, b = read_results(tmp_path / "ours" / "results.csv"), read_results(theirs)
    t = a["time"]
    before = t < 1.0 - 1e-9
    for k in ("plant.x", "plant.v", "ctrl.u", "ctrl.setpoint"):
        assert np.array_equal(a[k][before], b[k][before]), k
    i = int(np.argmin(np.abs(t - 1.0)))
    assert a["ctrl.setpoint"][i] == 0.5 and b["ctrl.setpoint"][i] == 0.0  # recorded at t_e: after / before
    assert b["ctrl.setpoint"][i + 1] == 0.5
    # both controllers stepped from t_e with the new set point and the same measurement
    assert a["ctrl.u"][i + 1] == pytest.approx(b["ctrl.u"][i + 1], rel=1e-12)
    assert a["plant.x"][i + 1] > 0.0 and b["plant.x"][i + 1] == 0.0  # libcosim's plant still had the old force
    errors = compare(tmp_path / "ours" / "results.csv", theirs)
    assert errors["plant.x"] > 0.1  # a one-step shift of the response: far beyond the 1e-6 agreement above


def test_multi_rate_matches_libcosim(fmu_dir, tmp_path):
    scenario = event_free(shipped_scenario("spring_pid"))
    scenario.components["ctrl"].step = 0.01  # 10 base steps
    ssp = tmp_path / "multi_rate.ssp"
    exported = export_ssp(scenario, ssp, RunOptions(stop=1.0, plot=False, progress=False))
    assert "StepSizeHint" in zipfile.ZipFile(ssp).read("SystemStructure.ssd").decode()
    proc = start_libcosim(ssp, tmp_path / "libcosim.csv", exported.record)
    r = run_cli("run", str(ssp), "--algorithm", "jacobi", "--out", str(tmp_path / "ours"), "--no-plot", "--no-progress")
    assert r.returncode in (0, 1), r.stderr
    finish(proc)
    errors = compare(tmp_path / "ours" / "results.csv", tmp_path / "libcosim.csv")
    assert max(errors.values()) <= TOLERANCE, errors


def test_exported_start_event_is_a_start_value_libcosim_takes_the_depth_step(fmu_dir, tmp_path):
    """nrl_depth_step sets its depth reference to 1 m by an event at t = 0: the export writes it as the
    controllers' start value (no warning about events), so libcosim — which knows no events — runs the same
    1 m step (before: it never left the surface, 0.0001 m). Its depths agree with our own run of the
    archive to the cross-run tolerance, and by 40 s both bodies have gone most of the way (the scenario
    measures 0.815 m there for the nonlinear one; it settles between 40 and 60 s)."""
    ssp = tmp_path / "nrl_depth_step.ssp"
    warnings: list[str] = []
    exported = export_ssp(
        shipped_scenario("nrl_depth_step"), ssp, RunOptions(stop=40.0, plot=False, progress=False), warnings.append
    )
    assert not [w for w in warnings if "event" in w], warnings
    with zipfile.ZipFile(ssp) as zf:
        assert '<ssv:Parameter name="depth_ref">' in zf.read("resources/nl_ctrl.ssv").decode()
        ssd = zf.read("SystemStructure.ssd").decode()
    payload = json.loads(ssd.split("<biouuv:Scenario", 1)[1].split(">", 1)[1].split("</biouuv:Scenario>", 1)[0])
    assert payload.get("events", []) == []  # the event is not applied a second time by our own import
    theirs = tmp_path / "libcosim.csv"
    proc = start_libcosim(ssp, theirs, exported.record)
    r = run_cli("run", str(ssp), "--algorithm", "jacobi", "--out", str(tmp_path / "ours"), "--no-plot", "--no-progress")
    assert r.returncode in (0, 1), r.stdout + r.stderr  # 1: a check meant for the 100 s run fails at 40 s
    finish(proc)
    errors = compare(tmp_path / "ours" / "results.csv", theirs)
    assert max(errors.values()) <= TOLERANCE, {k: v for k, v in errors.items() if v > TOLERANCE}
    data = read_results(theirs)
    np.testing.assert_array_equal(data["nl_ctrl.depth_ref"], 1.0)
    for depth in ("nl.depth", "lin.depth"):
        assert 0.7 < data[depth][-1] < 1.0, (depth, data[depth][-1])
