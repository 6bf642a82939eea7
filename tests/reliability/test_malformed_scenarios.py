"""Malformed scenarios (beyond tests/platform/test_scenario_errors.py): every problem found before stepping
exits 2 with one clear message naming the file, the line where there is one, the key path and what was
expected — never a traceback, never an internal error.

Together with test_scenario_errors.py this covers every kind the reliability issue lists: YAML syntax,
unknown/missing keys, wrong types, unknown component/FMU/variable/parameter, values outside min/max,
input→input and output→output connections, type and unit mismatches, an input fed twice, an unconnected
input without a start value, stop ≤ start, step ≤ 0, a component step that is no multiple of the base step,
events and checks naming unknown signals, duplicate instance names — and unsafe YAML.
"""

from __future__ import annotations

import pytest
from reliability_support import edit_model_description, without_input_start

from biouuv.cli import main

GOOD = """\
name: demo
experiment: {start: 0.0, stop: 0.1, step: 0.01}
components:
  plant: {fmu: MassSpringDamper, parameters: {m: 1.0, k: 4.0}}
  ctrl:  {fmu: PidController, parameters: {kp: 20.0}}
  inj:   {fmu: FaultInjector, start: {u: 1.0}}
connections:
  - plant.x -> ctrl.y
  - ctrl.u -> plant.F
record: [plant.x, ctrl.u]
events:
  - {time: 0.05, set: {ctrl.setpoint: 0.1}}
checks:
  - {name: small, signal: plant.x, max_abs: 1.0}
"""

# (case id, (old, new) applied to GOOD, substrings the message must contain)
CASES = [
    # YAML
    ("yaml_tab_indent", ("  ctrl:  {fmu", "\tctrl:  {fmu"), ["YAML syntax error", "demo.yaml:5:"]),
    ("yaml_unclosed_quote", ("name: demo", 'name: "demo'), ["YAML syntax error"]),
    (
        "yaml_python_tag",
        ("name: demo", "name: !!python/object/apply:os.system ['touch /tmp/biouuv_pwned']"),
        ["the YAML tag '!!python/object/apply:os.system' is not allowed", "nothing in it is constructed or executed"],
    ),
    ("yaml_python_name_tag", ("kp: 20.0", 'kp: !!python/name:os.system ""'), ["YAML tag '!!python/name:os.system'"]),
    # unknown and missing keys
    (
        "unknown_component_key",
        ("parameters: {kp: 20.0}", "parmeters: {kp: 20.0}"),
        ["components.ctrl.parmeters", "unknown key 'parmeters'", "did you mean 'parameters'", ":5:"],
    ),
    (
        "unknown_check_key",
        ("signal: plant.x,", "sigal: plant.x,"),
        ["checks[0].sigal", "did you mean 'signal'"],
    ),
    ("unknown_event_key", ("{time: 0.05,", "{tme: 0.05,"), ["events[0].tme", "did you mean 'time'"]),
    ("missing_fmu", ("inj:   {fmu: FaultInjector, ", "inj:   {"), ["components.inj", "missing required key 'fmu'"]),
    ("missing_stop", ("stop: 0.1, ", ""), ["experiment", "missing required key 'stop'"]),
    ("missing_check_signal", ("signal: plant.x, ", ""), ["checks[0]", "missing required key 'signal'"]),
    # wrong types
    ("isolate_not_bool", ("start: {u: 1.0}}", "start: {u: 1.0}, isolate: yes please}"), ["expected true or false"]),
    (
        "timeout_not_number",
        ("start: {u: 1.0}}", "start: {u: 1.0}, timeout: fast}"),
        ["components.inj.timeout", "expected a number, found a string ('fast')"],
    ),
    ("components_a_list", ("components:\n", "components: []\nx:\n"), ["unknown key 'x'"]),
    (
        "connections_not_a_list",
        ("connections:\n  - plant.x -> ctrl.y\n", "connections: plant.x\n"),
        ["expected a list"],
    ),
    (
        "parameter_a_mapping",
        ("m: 1.0,", "m: {val: 1},"),
        ["components.plant.parameters.m", "{value: NUMBER, unit: UNIT}"],
    ),
    ("parameter_wrong_type", ("kp: 20.0", "kp: strong"), ["kp is Real", "'strong'", "not a valid value"]),
    ("parameter_list_for_scalar", ("kp: 20.0", "kp: [1, 2]"), ["kp is a scalar; a list sets the elements of a vector"]),
    ("parameter_nan", ("kp: 20.0", "kp: .nan"), ["expected a finite number"]),
    ("string_fault_to_bool", ("start: {u: 1.0}}", "start: {u: true}}"), ["u is Real", "True"]),
    # values against the FMU
    (
        "start_on_output",
        ("start: {u: 1.0}", "start: {u: 1.0, y: 2.0}"),
        ["'y' is an output", "only inputs and parameters"],
    ),
    ("input_as_parameter", ("parameters: {kp: 20.0}", "parameters: {kp: 20.0, y: 1.0}"), ["'y' is not a parameter"]),
    ("unknown_start_input", ("start: {u: 1.0}", "start: {uu: 1.0}"), ["has no input 'uu'", "did you mean 'u'"]),
    (
        "fault_not_a_choice",
        ("start: {u: 1.0}}", "start: {u: 1.0}, parameters: {hang_seconds: -1}}"),
        ["below its minimum"],
    ),
    ("value_with_wrong_unit", ("m: 1.0,", "m: {value: 1.0, unit: m/s},"), ["unit mismatch", "'m/s'", "'kg'"]),
    ("value_with_unknown_unit", ("m: 1.0,", "m: {value: 1.0, unit: furlong},"), ["furlong"]),
    # connections
    (
        "type_mismatch",
        ("  - ctrl.u -> plant.F\n", "  - inj.steps -> plant.F\n"),
        ["type mismatch", "inj.steps is Integer", "plant.F is Real", "connections[1]"],
    ),
    ("connection_malformed", ("plant.x -> ctrl.y", "plant.x => ctrl.y"), ["expected 'source.output -> target.input'"]),
    ("connection_no_dot", ("plant.x -> ctrl.y", "plant -> ctrl.y"), ["expected 'instance.variable'"]),
    # experiment
    ("zero_step", ("step: 0.01", "step: 0"), ["experiment.step", "the step must be positive"]),
    ("step_longer_than_run", ("step: 0.01", "step: 5.0"), ["the step 5 s is longer than the experiment"]),
    ("too_many_steps", ("step: 0.01", "step: 1.0e-12"), ["more than the 1e+10 a run may take"]),
    ("stop_equals_start", ("stop: 0.1", "stop: 0.0"), ["stop (0.0) must be after start (0.0)"]),
    ("unknown_algorithm", ("step: 0.01}", "step: 0.01, algorithm: jakobi}"), ["did you mean 'jacobi'"]),
    ("record_interval_not_multiple", ("step: 0.01}", "step: 0.01, record_interval: 0.015}"), ["whole multiple"]),
    ("negative_component_step", ("parameters: {kp: 20.0}}", "parameters: {kp: 20.0}, step: -0.01}"), ["positive"]),
    # events
    (
        "event_unknown_component",
        ("set: {ctrl.setpoint: 0.1}", "set: {ctlr.setpoint: 0.1}"),
        ["unknown component 'ctlr'", "did you mean 'ctrl'", "events[0].set"],
    ),
    (
        "event_unknown_variable",
        ("set: {ctrl.setpoint: 0.1}", "set: {ctrl.setpont: 0.1}"),
        ["has no variable 'setpont'", "did you mean 'setpoint'", ":12:"],
    ),
    (
        "event_on_output",
        ("set: {ctrl.setpoint: 0.1}", "set: {ctrl.u: 0.1}"),
        ["ctrl.u is an output", "events set inputs"],
    ),
    ("event_on_fixed_parameter", ("set: {ctrl.setpoint: 0.1}", "set: {ctrl.kp: 1.0}"), ["fixed parameter"]),
    ("event_after_stop", ("{time: 0.05,", "{time: 5.0,"), ["events[0].time", "outside the experiment"]),
    ("event_bias_a_string", ("set: {ctrl.setpoint: 0.1}", "bias: {ctrl.setpoint: up}"), ["a bias must be a number"]),
    # checks, records, plots
    ("check_unknown_reference", ("max_abs: 1.0}", "max_abs_error: 1.0, reference: ctrl.uu}"), ["no variable 'uu'"]),
    (
        "check_unknown_component",
        ("signal: plant.x,", "signal: plnt.x,"),
        ["unknown component 'plnt'", "checks[0].signal"],
    ),
    (
        "duplicate_check_name",
        ("max_abs: 1.0}\n", "max_abs: 1.0}\n  - {name: small, signal: plant.v, max: 1}\n"),
        ["duplicate check name 'small'"],
    ),
    (
        "record_unknown_variable",
        ("record: [plant.x, ctrl.u]", "record: [plant.x, ctrl.uu]"),
        ["no variable 'uu'", "record"],
    ),
    (
        "record_wildcard_matches_nothing",
        ("record: [plant.x, ctrl.u]", "record: ['plant.q[*]']"),
        ["matches no variable"],
    ),
    ("retry_zero", ("start: {u: 1.0}}", "start: {u: 1.0}, retry_on_discard: 0}"), ["must be 1 to 30, found 0"]),
    ("timeout_negative", ("start: {u: 1.0}}", "start: {u: 1.0}, timeout: -1}"), ["the timeout must be positive"]),
]


HEAD = "name: m\nexperiment: {stop: 1, step: 0.1}\ncomponents:\n"  # + one component line (line 4)


def _run(tmp_path, text, capsys, *extra):
    path = tmp_path / "demo.yaml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    code = main(["run", str(path), "--out", str(tmp_path / "out"), "--no-plot", "--no-build", *extra])
    err = capsys.readouterr().err
    return code, err


def _assert_clean(code, err, expected, case=""):
    assert code == 2, err
    assert "Traceback" not in err and "internal error" not in err
    assert err.startswith("error: ") and err.count("\n") <= 12, err
    for text in expected:
        assert text in err, f"{case}: {text!r} not in {err!r}"


def test_the_good_scenario_runs(fmu_dir, tmp_path, capsys):
    code, err = _run(tmp_path, GOOD, capsys)
    assert code == 0, err


@pytest.mark.parametrize(("case", "edit", "expected"), CASES, ids=[c[0] for c in CASES])
def test_malformed_scenario(case, edit, expected, fmu_dir, tmp_path, capsys):
    old, new = edit
    assert old in GOOD, f"test case {case} edits text that is not in the scenario"
    code, err = _run(tmp_path, GOOD.replace(old, new, 1), capsys)
    _assert_clean(code, err, expected, case)
    assert "demo.yaml" in err


def test_yaml_tag_is_not_executed(fmu_dir, tmp_path, capsys):
    marker = tmp_path / "pwned"
    text = GOOD.replace("name: demo", f"name: !!python/object/apply:os.system ['touch {marker}']")
    code, err = _run(tmp_path, text, capsys)
    _assert_clean(code, err, ["is not allowed", "demo.yaml:1:"])
    assert not marker.exists()


def test_yaml_alias_bomb_is_cheap_and_refused(fmu_dir, tmp_path, capsys):
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]" for i in range(1, 10)]
    text = GOOD.replace("checks:", "\n".join(lines) + "\nchecks:")
    code, err = _run(tmp_path, text, capsys)
    _assert_clean(code, err, ["unknown key 'a0'"])


def test_deeply_nested_yaml(fmu_dir, tmp_path, capsys):
    code, err = _run(tmp_path, GOOD + "deep: " + "[" * 5000 + "]" * 5000 + "\n", capsys)
    _assert_clean(code, err, ["demo.yaml"])


def test_not_utf8(tmp_path, capsys):
    code, err = _run(tmp_path, GOOD.encode() + b"\xff\xfe\n", capsys)
    _assert_clean(code, err, ["not UTF-8"])


def test_scenario_file_missing_or_a_folder(tmp_path, capsys):
    code = main(["run", str(tmp_path / "nope.yaml")])
    _assert_clean(code, capsys.readouterr().err, ["cannot read the scenario file"])
    code = main(["run", str(tmp_path)])
    _assert_clean(code, capsys.readouterr().err, ["cannot read the scenario file"])


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--step", "0"], ["step must be positive"]),
        (["--step", "-1"], ["step must be positive"]),
        (["--stop-time", "-1"], ["--stop-time: stop (-1.0) must be after start (0.0)"]),  # the loader's words
        (["--step", "0.015"], ["components.ctrl.step", "not a whole multiple of the base step 0.015"]),
        (["--set", "inj.u=[1, 2]"], ["a list sets the elements of a vector"]),
        (["--set", "plant.m=oops"], ["m is Real", "'oops'"]),
    ],
)
def test_bad_command_line_values(args, expected, fmu_dir, tmp_path, capsys):
    text = GOOD.replace("parameters: {kp: 20.0}}", "parameters: {kp: 20.0}, step: 0.02}")
    code, err = _run(tmp_path, text, capsys, *args)
    _assert_clean(code, err, expected)


def test_parameter_above_its_maximum(crasher, tmp_path, capsys):
    text = (
        f"name: m\nexperiment: {{stop: 1, step: 0.1}}\ncomponents:\n  c: {{fmu: {crasher}, parameters: {{mode: 7}}}}\n"
    )
    code, err = _run(tmp_path, text, capsys)
    _assert_clean(code, err, ["components.c.parameters.mode", "mode = 7 is above its maximum 5", "demo.yaml:4:"])


def test_unconnected_input_without_a_start_value(fmu_dir, tmp_path, capsys):
    fmu = without_input_start(fmu_dir / "FaultInjector.fmu", tmp_path / "NoStart.fmu", "u")
    text = f"name: m\nexperiment: {{stop: 1, step: 0.1}}\ncomponents:\n  inj: {{fmu: {fmu}}}\n"
    code, err = _run(tmp_path, text, capsys)
    _assert_clean(code, err, ["input inj.u is not connected and has no start value", "components.inj.start"])
    code, err = _run(tmp_path, text.replace(f"{fmu}}}", f"{fmu}, start: {{u: 0.5}}}}"), capsys)
    assert code == 0, err  # a start value fixes it


def test_retry_on_discard_needs_fmu_state(raw_pythonfmu, tmp_path, capsys):
    text = f"{HEAD}  r: {{fmu: {raw_pythonfmu}, retry_on_discard: 3}}\n"
    code, err = _run(tmp_path, text, capsys)
    _assert_clean(code, err, ["components.r.retry_on_discard", "cannot get and set its FMU state", "demo.yaml:4:"])


def test_retry_on_discard_needs_variable_steps(fmu_dir, tmp_path, capsys):
    fixed = edit_model_description(
        fmu_dir / "FaultInjector.fmu",
        tmp_path / "Fixed.fmu",
        lambda xml: xml.replace(
            'canHandleVariableCommunicationStepSize="true"', 'canHandleVariableCommunicationStepSize="false"'
        ),
    )
    text = f"{HEAD}  f: {{fmu: {fixed}, retry_on_discard: 2, start: {{u: 1}}}}\n"
    code, err = _run(tmp_path, text, capsys)
    _assert_clean(code, err, ["cannot handle a variable communication step"])


def test_a_folder_named_like_an_fmu(tmp_path, capsys):
    (tmp_path / "Dir.fmu").mkdir()
    text = f"name: m\nexperiment: {{stop: 1, step: 0.1}}\ncomponents:\n  d: {{fmu: {tmp_path / 'Dir.fmu'}}}\n"
    code, err = _run(tmp_path, text, capsys)
    _assert_clean(code, err, ["Dir.fmu is not a regular file"])  # not "FMU file not found" (issue 14, defect 13)
