"""Determinism: the same scenario gives byte-identical results.csv — run twice in one process, in two
separate processes, and with a component isolated in a worker process instead of in-process."""

from __future__ import annotations

import pytest
from reliability_support import cli
from support import retarget_units

from biouuv.cosim.engine import RunOptions, run_scenario
from biouuv.scenario import load_scenario

SCENARIO = """\
name: determinism
experiment: {{start: 0.0, stop: 2.0, step: 0.001, algorithm: {algorithm}}}
components:
  plant: {{fmu: MassSpringDamper, parameters: {{x0: 0.1, c: 0.3}}}}
  ctrl:  {{fmu: PidController, parameters: {{kp: 30.0, ki: 2.0, kd: 1.0}}, step: 0.005{ctrl_options}}}
  gain:  {{fmu: {force}, parameters: {{gain: 0.5}}{gain_options}}}
  lag:   {{fmu: {lag}, parameters: {{T: 0.02}}}}
connections:
  - plant.x -> ctrl.y
  - ctrl.u -> lag.u
  - lag.y -> gain.u
  - gain.y -> plant.F
events:
  - {{time: 0.3, set: {{ctrl.setpoint: 0.2}}}}
  - {{time: 0.9, bias: {{plant.F: 1.5}}}}
  - {{time: 1.2, set: {{gain.gain: 0.8}}}}
  - {{time: 1.7, set: {{ctrl.setpoint: -0.1}}}}
"""


@pytest.fixture
def scenario_text(fmu_dir, c_fixtures, tmp_path):
    force = retarget_units(fmu_dir / "FaultInjector.fmu", tmp_path / "Force.fmu", {"u": "N", "y": "N"})
    lag = retarget_units(c_fixtures["FirstOrderLag"], tmp_path / "Lag.fmu", {"u": "N", "y": "N"})

    def text(algorithm="gauss-seidel", ctrl_options="", gain_options=""):
        return SCENARIO.format(
            algorithm=algorithm, force=force, lag=lag, ctrl_options=ctrl_options, gain_options=gain_options
        )

    return text


def _run_in_process(tmp_path, text, name):
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    out = tmp_path / name
    result = run_scenario(load_scenario(path), RunOptions(out_dir=out, plot=False, progress=False))
    assert result.status == "ok", result.summary["error"]
    return (out / "results.csv").read_bytes()


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_events_multirate_and_four_fmus_repeat_exactly(algorithm, scenario_text, tmp_path):
    first = _run_in_process(tmp_path, scenario_text(algorithm), "a")
    second = _run_in_process(tmp_path, scenario_text(algorithm), "b")
    assert first == second
    assert first.count(b"\n") == 1 + 2001  # header, t = 0 … 2 s
    assert len(set(first.splitlines()[1:])) > 1000  # the signals do move


def test_separate_processes_give_the_same_bytes(scenario_text, tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(scenario_text())
    outputs = []
    for i in range(2):
        out = tmp_path / f"p{i}"
        result = cli("run", str(path), "--out", str(out), "--no-plot", "--no-progress", "--no-build")
        assert result.returncode == 0, result.stderr
        outputs.append((out / "results.csv").read_bytes())
    assert outputs[0] == outputs[1]
    assert outputs[0] == _run_in_process(tmp_path, scenario_text(), "in_process")


def test_an_isolated_component_gives_the_same_bytes(scenario_text, tmp_path):
    plain = _run_in_process(tmp_path, scenario_text(), "plain")
    isolated = _run_in_process(
        tmp_path, scenario_text(ctrl_options=", isolate: true", gain_options=", isolate: true"), "isolated"
    )
    assert plain == isolated


def test_guards_do_not_change_the_results(scenario_text, tmp_path):
    """A timeout (watchdog) and retry_on_discard (state saved before every step) change nothing when
    nothing fails."""
    plain = _run_in_process(tmp_path, scenario_text(), "plain")
    guarded = _run_in_process(
        tmp_path,
        scenario_text(ctrl_options=", timeout: 30, retry_on_discard: 3", gain_options=", timeout: 30"),
        "guarded",
    )
    assert plain == guarded
