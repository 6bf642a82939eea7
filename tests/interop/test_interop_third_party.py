"""Replacing one of our components by an FMU of another origin (the README's "Interoperability" example):
``scenarios/spring_pid_third_party.yaml`` swaps the demo's PidController (pythonfmu) for PositionPid, a C
FMU (``tools/c_fmus/PositionPid``) that works in millimetres, names its variables differently and has no
FMU state support."""

from __future__ import annotations

import numpy as np
from support import SCENARIOS, run_cli

from biouuv.cosim.engine import RunOptions, Simulation, run_scenario
from biouuv.cosim.recorder import read_results
from biouuv.scenario import load_scenario


def test_third_party_controller_replaces_ours_exactly(fmu_dir, c_fixtures, tmp_path):
    """Same algorithm, other units: the loop's results match spring_pid to round-off, because the master
    converts m → mm on the connection and the scenario's gains N/m → N/mm from the FMUs' unit definitions."""
    ours = run_scenario(load_scenario(SCENARIOS / "spring_pid.yaml"), RunOptions(out_dir=tmp_path / "a", plot=False))
    theirs = run_scenario(
        load_scenario(SCENARIOS / "spring_pid_third_party.yaml"), RunOptions(out_dir=tmp_path / "b", plot=False)
    )
    assert ours.status == theirs.status == "ok"
    a, b = read_results(tmp_path / "a" / "results.csv"), read_results(tmp_path / "b" / "results.csv")
    assert np.max(np.abs(a["plant.x"] - b["plant.x"])) < 1e-12 * np.ptp(a["plant.x"])
    assert np.max(np.abs(a["ctrl.u"] - b["ctrl.force"])) < 1e-9 * np.ptp(a["ctrl.u"])
    assert np.array_equal(b["ctrl.reference"], 1000.0 * a["ctrl.setpoint"])  # the event's 0.5 m is 500 mm
    sim = Simulation(load_scenario(SCENARIOS / "spring_pid_third_party.yaml"), RunOptions())
    plan = sim.prepare()
    conv = next(c for c in plan.connections if c.target.name == "measurement")
    assert conv.factor == 1000.0 and "[unit m → mm, ×1000]" in plan.describe(sim.base_step)
    assert sim.parameter_values["ctrl"]["Kp"] == 0.04  # 40 N/m given, 0.04 N/mm set


def test_no_state_support_is_reported_not_fatal(fmu_dir, c_fixtures, tmp_path):
    """Without FMU state the FMU runs normally; what needs state (retrying a discarded step) is refused
    before the run, naming the component."""
    fmu = c_fixtures["PositionPid"]
    r = run_cli("validate", str(fmu))
    assert r.returncode == 0 and "note: no FMU state support" in r.stdout
    text = (SCENARIOS / "spring_pid_third_party.yaml").read_text()
    text = text.replace("    fmu: ../build/fixtures/PositionPid.fmu", f"    fmu: {fmu}\n    retry_on_discard: 3")
    path = tmp_path / "retry.yaml"
    path.write_text(text)
    r = run_cli("run", str(path), "--out", str(tmp_path / "out"), "--no-plot")
    assert r.returncode == 2
    assert "components.ctrl.retry_on_discard" in r.stderr and "cannot get and set its FMU state" in r.stderr
