"""Bad scenarios exit 2 with one clear message naming the file, line and problem — never a traceback."""

from __future__ import annotations

import textwrap

import pytest

from biouuv.cli import main

GOOD = """\
name: demo
experiment: {start: 0.0, stop: 1.0, step: 0.001}
components:
  plant: {fmu: MassSpringDamper, parameters: {m: 1.0, k: 4.0}}
  ctrl:  {fmu: PidController, parameters: {kp: 20.0}}
connections:
  - plant.x -> ctrl.y
  - ctrl.u -> plant.F
checks:
  - {name: small, signal: plant.x, max_abs: 1.0}
"""

# (case id, text replacement applied to GOOD, substrings the message must contain)
CASES = [
    ("yaml_syntax", ("components:\n", "components: [\n"), ["YAML syntax error", "demo.yaml:"]),
    ("unknown_top_key", ("checks:", "chekcs:"), ["unknown key 'chekcs'", "did you mean 'checks'", ":9:"]),
    (
        "missing_experiment",
        ("experiment: {start: 0.0, stop: 1.0, step: 0.001}\n", ""),
        ["missing required key 'experiment'"],
    ),
    ("missing_step", ("step: 0.001", "stepp: 0.001"), ["unknown key 'stepp'", "did you mean 'step'"]),
    ("negative_step", ("step: 0.001", "step: -0.001"), ["experiment.step", "must be positive"]),
    ("stop_before_start", ("stop: 1.0", "stop: -1.0"), ["stop (-1.0) must be after start"]),
    ("wrong_type", ("stop: 1.0", "stop: soon"), ["experiment.stop", "expected a number", "'soon'"]),
    (
        "unknown_fmu",
        ("fmu: MassSpringDamper", "fmu: MassSpringDampr"),
        ["unknown FMU 'MassSpringDampr'", "did you mean 'MassSpringDamper'", ":4:"],
    ),
    ("missing_fmu_file", ("fmu: PidController", "fmu: ./nowhere/Pid.fmu"), ["FMU file not found", "Pid.fmu"]),
    (
        "unknown_component_in_connection",
        ("plant.x -> ctrl.y", "plnt.x -> ctrl.y"),
        ["unknown component 'plnt'", "did you mean 'plant'", ":7:"],
    ),
    (
        "unknown_variable",
        ("plant.x -> ctrl.y", "plant.xx -> ctrl.y"),
        ["has no variable 'xx'", "did you mean 'x'"],
    ),
    ("unknown_parameter", ("kp: 20.0", "kpp: 20.0"), ["has no parameter 'kpp'", "did you mean 'kp'"]),
    ("parameter_below_min", ("m: 1.0", "m: -2.0"), ["m = -2.0 is below its minimum"]),
    (
        "output_to_output",
        ("plant.x -> ctrl.y", "plant.x -> ctrl.u"),
        ["ctrl.u is not an input but an output", "connections run from an output to an input"],
    ),
    ("input_to_input", ("plant.x -> ctrl.y", "ctrl.setpoint -> plant.F"), ["is not an output but an input"]),
    (
        "unit_mismatch",
        ("plant.x -> ctrl.y", "plant.v -> ctrl.y"),
        ["unit mismatch", "plant.v is in 'm/s'", "ctrl.y is in 'm'"],
    ),
    (
        "input_fed_twice",
        ("  - ctrl.u -> plant.F\n", "  - ctrl.u -> plant.F\n  - ctrl.u -> plant.F\n"),
        ["fed twice"],
    ),
    ("check_unknown_signal", ("signal: plant.x,", "signal: plant.y,"), ["has no variable 'y'", "checks[0]"]),
    ("check_two_metrics", ("max_abs: 1.0}", "max_abs: 1.0, mean_abs: 1.0}"), ["exactly one metric"]),
    (
        "duplicate_instance",
        ("  ctrl:  {fmu: PidController", "  plant: {fmu: PidController"),
        ["duplicate key 'plant'"],
    ),
    (
        "component_step_not_multiple",
        ("parameters: {kp: 20.0}}", "parameters: {kp: 20.0}, step: 0.0015}"),
        ["whole multiple of the base step"],
    ),
]


def _run(tmp_path, text, capsys, *extra):
    path = tmp_path / "demo.yaml"
    path.write_text(text)
    code = main(["run", str(path), "--out", str(tmp_path / "out"), "--no-plot", *extra])
    err = capsys.readouterr().err
    return code, err


def test_the_good_scenario_runs(fmu_dir, tmp_path, capsys):
    code, err = _run(tmp_path, GOOD, capsys)
    assert code == 0, err


@pytest.mark.parametrize(("case", "edit", "expected"), CASES, ids=[c[0] for c in CASES])
def test_bad_scenario_exits_2_with_a_clear_message(case, edit, expected, fmu_dir, tmp_path, capsys):
    old, new = edit
    assert old in GOOD, f"test case {case} edits text that is not in the scenario"
    code, err = _run(tmp_path, GOOD.replace(old, new, 1), capsys)
    assert code == 2, err
    assert "Traceback" not in err
    assert err.startswith("error: ") and err.count("\n") <= 12
    for text in expected:
        assert text in err, f"{case}: {text!r} not in {err!r}"


def test_bad_override_on_the_command_line(fmu_dir, tmp_path, capsys):
    code, err = _run(tmp_path, GOOD, capsys, "--set", "ctrl.kp")
    assert code == 2 and "INSTANCE.VAR=VALUE" in err
    code, err = _run(tmp_path, GOOD, capsys, "--set", "ctl.kp=3")
    assert code == 2 and "did you mean 'ctrl'" in err


def test_empty_file(tmp_path, capsys):
    code, err = _run(tmp_path, "", capsys)
    assert code == 2 and "empty" in err


def test_not_a_mapping(tmp_path, capsys):
    code, err = _run(tmp_path, textwrap.dedent("- a\n- b\n"), capsys)
    assert code == 2 and "expected a mapping" in err
