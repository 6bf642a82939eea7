"""The master algorithm: plans and algebraic loops, unit conversion, FMI 3.0, multi-rate, events, checks,
summaries, determinism."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from support import retarget_units

from biouuv.cli import main
from biouuv.cosim.engine import RunOptions, Simulation, run_scenario
from biouuv.cosim.recorder import read_results
from biouuv.scenario import ScenarioError, load_scenario
from biouuv.ssp import scenario_extras

LOOP = """\
name: loop
experiment: {{start: 0.0, stop: 0.5, step: 0.001, max_iterations: 200}}
components:
  plant: {{fmu: MassSpringDamper}}
  ctrl:  {{fmu: PidController, parameters: {{kp: 40.0}}, start: {{setpoint: 1.0}}}}
  accel: {{fmu: {accel}, parameters: {{gain: {gain}}}}}
connections:
  - ctrl.u -> plant.F
  - plant.a -> accel.u
  - accel.y -> ctrl.y
"""


def _scenario(tmp_path, text, name="s.yaml"):
    path = tmp_path / name
    path.write_text(text)
    return load_scenario(path)


def _run(tmp_path, text, **options):
    scenario = _scenario(tmp_path, text)
    return run_scenario(scenario, RunOptions(out_dir=tmp_path / "out", plot=False, progress=False, **options))


@pytest.fixture
def accel_fmu(fmu_dir, tmp_path):
    """FaultInjector declared with u in m/s2 and y in m: closes an algebraic loop through the PID."""
    return retarget_units(fmu_dir / "FaultInjector.fmu", tmp_path / "Accel.fmu", {"u": "m/s2", "y": "m"})


def test_false_loop_is_not_reported(fmu_dir):
    sim = Simulation(load_scenario(_path("spring_pid")), RunOptions())
    plan = sim.prepare()
    assert plan.loops == []
    assert plan.order == ["plant", "ctrl"]
    text = plan.describe(0.001)
    assert "real algebraic loops: none" in text


def _path(name):
    from support import SCENARIOS

    return SCENARIOS / f"{name}.yaml"


def test_real_loop_is_found_and_iterated(accel_fmu, tmp_path):
    result = _run(tmp_path, LOOP.format(accel=accel_fmu, gain=0.01))
    assert result.status == "ok", result.summary["error"]
    loops = result.summary["plan"]["loops"]
    assert len(loops) == 1 and {"ctrl.u", "plant.F", "plant.a", "accel.u", "accel.y", "ctrl.y"} == set(loops[0])
    data = read_results(tmp_path / "out" / "results.csv")
    # the loop is solved at every point: u = kp·(1 − 0.01·a) and a = (u − c v − k x)/m hold together
    u, a, x, v = data["ctrl.u"], data["plant.a"], data["plant.x"], data["plant.v"]
    assert np.allclose(u, 40.0 * (1.0 - 0.01 * a), atol=1e-8)
    assert np.allclose(a, u - 0.5 * v - 4.0 * x, atol=1e-8)


def test_diverging_loop_names_its_variables(accel_fmu, tmp_path, capsys):
    path = tmp_path / "diverge.yaml"
    path.write_text(LOOP.format(accel=accel_fmu, gain=0.1))  # contraction factor kp·g/m = 4
    code = main(["run", str(path), "--out", str(tmp_path / "o"), "--no-plot"])
    err = capsys.readouterr().err
    assert code == 2
    assert "did not converge" in err and "ctrl.u" in err and "accel.y" in err


def test_units_are_converted_across_a_connection(fmu_dir, tmp_path):
    pid_mm = retarget_units(
        fmu_dir / "PidController.fmu", tmp_path / "PidMm.fmu", {"y": "mm", "setpoint": "mm", "error": "mm"}
    )
    text = f"""\
name: mm
experiment: {{start: 0.0, stop: 1.0, step: 0.001}}
components:
  plant: {{fmu: MassSpringDamper, parameters: {{x0: 0.25}}}}
  ctrl:  {{fmu: {pid_mm}, parameters: {{kp: 0.01}}, start: {{setpoint: {{value: 0.3, unit: m}}}}}}
connections:
  - plant.x -> ctrl.y
  - ctrl.u -> plant.F
record: [plant.x, ctrl.y, ctrl.error, ctrl.setpoint]
"""
    result = _run(tmp_path, text)
    assert result.status == "ok", result.summary["error"]
    data = read_results(tmp_path / "out" / "results.csv")
    assert np.allclose(data["ctrl.y"], 1000.0 * data["plant.x"], rtol=1e-14)
    assert np.allclose(data["ctrl.setpoint"], 300.0)  # 0.3 m given with its unit, stored in mm
    assert np.allclose(data["ctrl.error"], 300.0 - 1000.0 * data["plant.x"], atol=1e-9)
    assert "×1000" in Simulation(_scenario(tmp_path, text), RunOptions()).prepare().describe(0.001)


def test_fmi3_fmu_in_a_scenario(c_fixtures, fmu_dir, tmp_path):
    text = f"""\
name: fmi3
experiment: {{start: 0.0, stop: 0.2, step: 0.001}}
components:
  lag: {{fmu: {c_fixtures["FirstOrderLag3"]}, parameters: {{T: 0.05, K: 2.0}}, start: {{u: 1.5}}}}
record: [lag.y]
checks:
  - {{name: final, signal: lag.y, final: {2 * 1.5 * (1 - math.exp(-0.2 / 0.05))}, tolerance: 1e-9}}
"""
    result = _run(tmp_path, text)
    assert result.status == "ok", result.summary
    data = read_results(tmp_path / "out" / "results.csv")
    assert np.allclose(data["lag.y"], 3.0 * (1 - np.exp(-data["time"] / 0.05)), atol=1e-12)


def test_multi_rate_component_holds_its_output(fmu_dir, tmp_path):
    text = """\
name: multirate
experiment: {start: 0.0, stop: 0.5, step: 0.001}
components:
  plant: {fmu: MassSpringDamper, parameters: {x0: 0.1}}
  ctrl:  {fmu: PidController, parameters: {kp: 20.0}, step: 0.01}
connections:
  - plant.x -> ctrl.y
  - ctrl.u -> plant.F
record: [plant.x, ctrl.u]
"""
    result = _run(tmp_path, text)
    assert result.status == "ok"
    assert result.summary["plan"]["order"] == ["plant", "ctrl"]
    u = read_results(tmp_path / "out" / "results.csv")["ctrl.u"]
    changes = np.nonzero(np.diff(u))[0] + 1  # rows where u changed
    # the controller samples y at t = 0.01 k and its new output appears at t = 0.01 (k + 1): sample and hold,
    # visible at the end of its own step (OSP libcosim's semantics)
    assert len(changes) > 10 and np.all(changes % 10 == 0)


def test_events_set_and_bias(fmu_dir, tmp_path):
    force = retarget_units(fmu_dir / "FaultInjector.fmu", tmp_path / "Force.fmu", {"u": "N", "y": "N"})
    text = f"""\
name: events
experiment: {{start: 0.0, stop: 1.0, step: 0.01}}
components:
  plant: {{fmu: MassSpringDamper}}
  gain:  {{fmu: {force}, parameters: {{gain: 1.0}}}}
connections:
  - gain.y -> plant.F
record: [gain.u, gain.y, plant.x]
events:
  - {{time: 0.2, set: {{gain.u: 2.0}}}}
  - {{time: 0.5, bias: {{gain.u: -0.5}}}}
  - {{time: 0.7, set: {{gain.gain: 3.0}}}}
"""
    result = _run(tmp_path, text)
    assert result.status == "ok", result.summary["error"]
    data = read_results(tmp_path / "out" / "results.csv")
    t, y = data["time"], data["gain.y"]
    assert np.all(y[t < 0.2 - 1e-9] == 0.0)
    assert np.allclose(y[(t >= 0.2 - 1e-9) & (t < 0.5 - 1e-9)], 2.0)
    assert np.allclose(y[(t >= 0.5 - 1e-9) & (t < 0.7 - 1e-9)], 1.5)
    assert np.allclose(y[t >= 0.7 - 1e-9], 4.5)
    assert [e["target"] for e in result.summary["events"]] == ["gain.u", "gain.u", "gain.gain"]


def test_summary_and_exit_code_of_a_failing_check(fmu_dir, tmp_path, capsys):
    text = """\
name: failing
experiment: {start: 0.0, stop: 1.0, step: 0.001}
components:
  plant: {fmu: MassSpringDamper, parameters: {x0: 1.0}}
checks:
  - {name: impossible, signal: plant.x, max_abs: 0.5}
  - {name: reported, signal: plant.x, max_abs: 0.1, required: false}
  - {name: holds, signal: plant.x, max_abs: 1.01}
"""
    path = tmp_path / "failing.yaml"
    path.write_text(text)
    code = main(["run", str(path), "--out", str(tmp_path / "out")])
    assert code == 1
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "check_failed" and summary["error"] is None
    checks = {c["name"]: c for c in summary["checks"]}
    assert not checks["impossible"]["passed"] and checks["holds"]["passed"]
    assert checks["impossible"]["value"] == pytest.approx(1.0)
    assert summary["steps"] == 1000 and summary["timing"]["step_s"] > 0 and summary["timing"]["init_s"] > 0
    assert len(summary["sha256"]["scenario"]) == 64 and len(summary["sha256"]["fmus"]["plant"]) == 64
    assert summary["versions"]["fmpy"] == "0.3.32"
    assert (tmp_path / "out" / "plots" / "plant.png").is_file()
    out = capsys.readouterr().out
    assert "FAIL  impossible" in out and "miss  reported" in out and "PASS  holds" in out


def test_a_plot_against_another_signal(fmu_dir, tmp_path):
    """``x:`` draws a signal against another (a phase portrait here, a path in a plane in the swimming
    scenarios): the x signal is recorded although ``record`` leaves it out; an unknown one names its key."""
    text = """\
name: phase
experiment: {start: 0.0, stop: 1.0, step: 0.01}
components:
  plant: {fmu: MassSpringDamper, parameters: {x0: 1.0}}
record: [plant.v]
plots:
  - {title: Phase portrait, signals: [plant.v], x: plant.x, xlabel: "x [m]", file: phase.png}
"""
    scenario = _scenario(tmp_path, text)
    result = run_scenario(scenario, RunOptions(out_dir=tmp_path / "out", progress=False))
    assert result.status == "ok", result.summary["error"]
    data = read_results(tmp_path / "out" / "results.csv")
    assert data["plant.x"][0] == pytest.approx(1.0) and "plant.v" in data
    assert (tmp_path / "out" / "plots" / "phase.png").is_file()
    exported = scenario_extras(scenario, "gauss-seidel")["plots"][0]  # an SSP export keeps the keys
    assert exported["x"] == "plant.x" and exported["xlabel"] == "x [m]"
    bad = _scenario(tmp_path, text.replace("x: plant.x", "x: plant.xx"))
    with pytest.raises(ScenarioError, match=r"plots\[0\]\.x.*has no variable 'xx'"):
        run_scenario(bad, RunOptions(out_dir=tmp_path / "bad", progress=False))


def test_same_scenario_gives_byte_identical_results(fmu_dir, tmp_path):
    from support import SCENARIOS

    outputs = []
    for i in range(2):
        out = tmp_path / f"run{i}"
        run_scenario(load_scenario(SCENARIOS / "spring_pid.yaml"), RunOptions(out_dir=out, plot=False, progress=False))
        outputs.append((out / "results.csv").read_bytes())
    assert outputs[0] == outputs[1]


def test_set_override_and_stop_time(fmu_dir, tmp_path, capsys):
    from support import SCENARIOS

    code = main(
        [
            "run",
            str(SCENARIOS / "spring_pid.yaml"),
            "--out",
            str(tmp_path / "o"),
            "--no-plot",
            "--set",
            "ctrl.kp=80",
            "--stop-time",
            "2.0",
        ]
    )
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["steps"] == 2000 and summary["stop"] == 2.0
    # the verdict: 'settles' looks at t ≥ 8 s, which a 2 s run never records, so it fails for want of samples
    # (exit 1), while the overshoot (from the step at 1 s) and the effort are evaluated
    assert code == 1 and summary["status"] == "check_failed"
    checks = {c["name"]: c for c in summary["checks"]}
    assert not checks["settles"]["passed"] and checks["settles"]["samples"] == 0
    assert checks["overshoot"]["samples"] == 1001 and checks["effort"]["samples"] == 2001
    assert "FAIL  settles: max_abs_error not evaluated: no recorded sample in its window" in capsys.readouterr().out


def test_check_values_do_not_depend_on_when_results_are_flushed(tmp_path):
    """The recorder gives its listeners (the checks) fixed-size chunks, whatever the flushes were."""
    from biouuv.cosim.recorder import CsvRecorder

    rng = np.random.default_rng(0)
    rows = rng.normal(size=(3000, 2)) * 1e3
    sums = []
    for flush_every in (None, 7, 333):
        seen = []
        rec = CsvRecorder(tmp_path / f"r{flush_every}.csv", ["a", "b"], block_rows=100)
        rec.listeners.append(lambda t, b, seen=seen: seen.append(float(b[:, 0].sum())))
        for k, row in enumerate(rows):
            rec.append(k * 1e-3, row)
            if flush_every and k % flush_every == 0:
                rec.flush()
        rec.close()
        sums.append(seen)
        assert [len(x) for x in [seen]] == [30]
    assert sums[0] == sums[1] == sums[2]
    assert (tmp_path / "rNone.csv").read_bytes() == (tmp_path / "r7.csv").read_bytes()
