"""Numbers and values from every source — scenario files, ``--set``, sweep values — read by one parser
(:mod:`biouuv.scalars`, YAML 1.2 core rules), and values an FMU variable cannot hold refused before stepping.

Issue 14 defects 3 (``--set`` with exponents, sweep values), 4 (integers too large for a float), 6 (Integer
range, NUL in a String), 14 (sexagesimal numbers, nonsense limits) and 16 (``--set`` on an input's start value).
"""

from __future__ import annotations

import json

import pytest
from reliability_support import assert_refused, edit_model_description

from biouuv.cli import main

GOOD = """\
name: demo
experiment: {start: 0.0, stop: 0.1, step: 0.01}
components:
  plant: {fmu: MassSpringDamper, parameters: {m: 1.0, k: 4.0}}
  ctrl:  {fmu: PidController, parameters: {kp: 20.0}, timeout: 30}
  inj:   {fmu: FaultInjector, start: {u: 1.0}}
connections:
  - plant.x -> ctrl.y
  - ctrl.u -> plant.F
record: [plant.x, ctrl.u]
events:
  - {time: 0.05, set: {ctrl.setpoint: 0.1}}
  - {time: 0.05, bias: {plant.F: 0.0}}
checks:
  - {name: small, signal: plant.x, max_abs: 1.0}
  - {name: mean, signal: plant.x, mean_between: [-1, 1]}
"""
HUGE = "1" + "0" * 400  # no float can hold it (> 1.8e308)


def _run(tmp_path, text, capsys, *extra):
    path = tmp_path / "demo.yaml"
    path.write_text(text)
    out = tmp_path / "out"
    code = main(["run", str(path), "--out", str(out), "--no-plot", "--no-build", "--no-progress", *extra])
    captured = capsys.readouterr()
    return code, captured.err, out


def _summary(out):
    return json.loads((out / "summary.json").read_text())


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("1e-3", 1e-3),
        ("1.0E+16", 1e16),
        ("-2.5e-07", -2.5e-7),
        (".5", 0.5),
        ("010", 10),  # decimal under YAML 1.2 (YAML 1.1: octal 8)
        ("0o10", 8),
        ("0x1F", 31),
        ("1:30", None),  # no sexagesimal 90 (YAML 1.1)
        ("1_000", None),
        ("12abc", None),
    ],
)
def test_one_number_parser(text, value):
    from biouuv.scalars import parse_number

    assert parse_number(text) == value


@pytest.mark.parametrize("value", ["1e-3", "2.5E-5", "1e16", "1.0e+17", repr(3.3e-5)])
def test_set_accepts_exponents(value, fmu_dir, tmp_path, capsys):
    """Defect 3: ``--set`` reads numbers like the scenario loader (the sweep passes ``repr(value)``)."""
    code, err, out = _run(tmp_path, GOOD, capsys, "--set", f"ctrl.kp={value}")
    assert code in (0, 1), err  # accepted: a huge gain may fail the check
    assert _summary(out)["error"] is None
    from biouuv.cosim.engine import bind_scenario
    from biouuv.scenario import load_scenario

    system = bind_scenario(load_scenario(tmp_path / "demo.yaml", [f"ctrl.kp={value}"]))
    try:
        assert system.components["ctrl"].values["kp"] == float(value)
    finally:
        system.close()


def test_swept_values_reach_the_run_unchanged(fmu_dir, tmp_path, capsys):
    """Defect 3: every value a sweep can pass (tiny and huge floats, as ``repr``) is accepted by ``--set``."""
    from biouuv.cosim.engine import bind_scenario
    from biouuv.scenario import load_scenario
    from biouuv.sweep import _value_text

    path = tmp_path / "demo.yaml"
    path.write_text(GOOD)
    for value in (1e-5, 1.234e-9, 1e16, 3.5e20, 7):
        system = bind_scenario(load_scenario(path, [f"ctrl.kp={_value_text(value)}"]))
        try:
            assert system.components["ctrl"].values["kp"] == value
        finally:
            system.close()


def test_set_overrides_an_input_start_value(fmu_dir, tmp_path, capsys):
    """Defect 16: ``--set`` on an input without a ``start:`` in the file sets its start value."""
    from biouuv.cosim.engine import bind_scenario
    from biouuv.scenario import load_scenario

    path = tmp_path / "demo.yaml"
    path.write_text(GOOD)
    system = bind_scenario(load_scenario(path, ["ctrl.setpoint=0.5", "inj.u=2"]))
    try:
        assert system.components["ctrl"].values["setpoint"] == 0.5
        assert system.components["inj"].values["u"] == 2.0
    finally:
        system.close()
    code, err, _ = _run(tmp_path, GOOD, capsys, "--set", "ctrl.setpoint=0.5")
    assert code == 0, err


def test_set_errors_name_the_command_line(fmu_dir, tmp_path, capsys):
    """A bad ``--set`` value is blamed on ``--set``, not on a line of the scenario file."""
    code, err, _ = _run(tmp_path, GOOD, capsys, "--set", "plant.m=oops")
    assert_refused(code, err, "--set: plant.m:", "'oops'")
    assert "demo.yaml" not in err
    code, err, _ = _run(tmp_path, GOOD, capsys, "--set", "plant.x=1")
    assert_refused(code, err, "--set: plant.x:", "only inputs and parameters take start values")


HUGE_PLACES = [
    ("stop", ("stop: 0.1", f"stop: {HUGE}"), "experiment.stop"),
    ("start", ("start: 0.0", f"start: -{HUGE}"), "experiment.start"),
    ("step", ("step: 0.01}", f"step: {HUGE}}}"), "experiment.step"),
    ("tolerance", ("step: 0.01}", f"step: 0.01, tolerance: {HUGE}}}"), "experiment.tolerance"),
    ("record_interval", ("step: 0.01}", f"step: 0.01, record_interval: {HUGE}}}"), "experiment.record_interval"),
    ("timeout", ("timeout: 30", f"timeout: {HUGE}"), "components.ctrl.timeout"),
    ("component_step", ("timeout: 30", f"step: {HUGE}"), "components.ctrl.step"),
    ("parameter", ("kp: 20.0", f"kp: {HUGE}"), "components.ctrl.parameters.kp"),
    ("parameter_list", ("kp: 20.0", f"kp: [1, {HUGE}]"), "components.ctrl.parameters.kp"),
    ("parameter_unit", ("m: 1.0", f"m: {{value: {HUGE}, unit: kg}}"), "components.plant.parameters.m"),
    ("start_value", ("u: 1.0", f"u: {HUGE}"), "components.inj.start.u"),
    ("event_time", ("{time: 0.05, set", f"{{time: {HUGE}, set"), "events[0].time"),
    ("event_set", ("setpoint: 0.1", f"setpoint: {HUGE}"), "events[0].set.ctrl.setpoint"),
    ("event_bias", ("plant.F: 0.0", f"plant.F: {HUGE}"), "events[1].bias.plant.F"),
    ("check_limit", ("max_abs: 1.0", f"max_abs: {HUGE}"), "checks[0].max_abs"),
    ("check_pair", ("[-1, 1]", f"[-1, {HUGE}]"), "checks[1].mean_between"),
    ("check_reference", ("max_abs: 1.0", f"max_abs: 1.0, reference: {HUGE}"), "checks[0].reference"),
    ("check_after", ("max_abs: 1.0", f"max_abs: 1.0, after: {HUGE}"), "checks[0].after"),
]


@pytest.mark.parametrize(("case", "edit", "key"), HUGE_PLACES, ids=[c[0] for c in HUGE_PLACES])
def test_integers_too_large_for_a_float_are_refused(case, edit, key, fmu_dir, tmp_path, capsys):
    """Defect 4: an integer no float can hold is refused at load time with its key (was OverflowError)."""
    old, new = edit
    assert old in GOOD
    code, err, out = _run(tmp_path, GOOD.replace(old, new, 1), capsys)
    assert_refused(code, err, key, "too large", "demo.yaml:")
    assert not out.exists()


def test_integers_too_large_on_the_command_line(fmu_dir, tmp_path, capsys):
    code, err, _ = _run(tmp_path, GOOD, capsys, "--set", f"ctrl.kp={HUGE}")
    assert_refused(code, err, "--set", "too large")
    code, err, _ = _run(tmp_path, GOOD, capsys, "--set", f"ctrl.kp={'9' * 5000}")  # beyond Python's int() limit
    assert_refused(code, err, "--set", "5000 digits")
    code, err, _ = _run(tmp_path, GOOD.replace("kp: 20.0", f"kp: {'9' * 5000}"), capsys)
    assert_refused(code, err, "demo.yaml:5:", "5000 digits")


def test_max_iterations_and_lo_hi_limits(fmu_dir, tmp_path, capsys):
    """Defect 14: nonsense the loader accepted."""
    code, err, _ = _run(tmp_path, GOOD.replace("step: 0.01}", f"step: 0.01, max_iterations: 1{'0' * 400}}}"), capsys)
    assert_refused(code, err, "experiment.max_iterations", "must be 1 to")
    code, err, _ = _run(tmp_path, GOOD.replace("[-1, 1]", "[1, -1]"), capsys)
    assert_refused(code, err, "checks[1].mean_between", "lo ≤ hi", "could never pass")


def test_sexagesimal_is_no_number(fmu_dir, tmp_path, capsys):
    """Defect 14: ``m: 1:30`` is the string '1:30' (YAML 1.2), not 90 (YAML 1.1): refused for a Real."""
    code, err, _ = _run(tmp_path, GOOD.replace("m: 1.0", "m: 1:30"), capsys)
    assert_refused(code, err, "components.plant.parameters.m", "'1:30' (str) is not a valid value")
    code, err, _ = _run(tmp_path, GOOD, capsys, "--set", "plant.m=1:30")
    assert_refused(code, err, "--set", "'1:30' (str)")


def test_integer_range_and_nul_in_strings(crasher, fmu_dir, tmp_path, capsys):
    """Defect 6: an Integer beyond 32 bits (it wrapped to 1 in the FMU) and a string with a NUL (the FMU saw
    the text before it) are refused before anything runs."""
    wide = edit_model_description(crasher, tmp_path / "Wide.fmu", lambda xml: xml.replace(' max="5"', ""))
    head = "name: m\nexperiment: {stop: 1, step: 0.1}\ncomponents:\n"
    for value in (2**32 + 1, 2**31, -(2**31) - 1):
        code, err, _ = _run(tmp_path, head + f"  c: {{fmu: {wide}, parameters: {{mode: {value}}}}}\n", capsys)
        assert_refused(code, err, "components.c.parameters.mode", "outside the range of Integer", "demo.yaml:4:")
    code, err, _ = _run(
        tmp_path, GOOD.replace("start: {u: 1.0}", 'start: {u: 1.0}, parameters: {fault: "none\\0raise"}'), capsys
    )
    assert_refused(code, err, "components.inj.parameters.fault", "NUL")


def test_sweep_ranges_use_the_same_parser():
    """Defect 3: ``--param`` LO/HI are read by the one parser (exponents, YAML 1.2 integers); a value no float
    holds is refused by name."""
    from biouuv.sweep import SweepError, parse_param

    p = parse_param("plant.m=1e-6:2.5E-5:3")
    assert (p.lo, p.hi, p.integer) == (1e-6, 2.5e-5, False)
    assert parse_param("ctrl.mode=0x0:0o7:8").integer is True
    with pytest.raises(SweepError, match="LO ≤ HI"):
        parse_param(f"ctrl.kp=0:{HUGE}:2")
    with pytest.raises(SweepError, match="must be numbers"):
        parse_param("ctrl.kp=1_0:20:2")


@pytest.mark.parametrize(
    ("fmi_type", "c_type"),
    [
        ("Integer", "c_int32"),
        ("Int32", "c_int32"),
        ("Int8", "c_int8"),
        ("UInt8", "c_uint8"),
        ("Int16", "c_int16"),
        ("UInt16", "c_uint16"),
        ("UInt32", "c_uint32"),
        ("Int64", "c_int64"),
        ("UInt64", "c_uint64"),
    ],
)
def test_integer_ranges_are_those_of_the_c_types(fmi_type, c_type):
    """A value passes the range check exactly when the FMI type's C type holds it unchanged (ctypes wraps)."""
    import ctypes

    from biouuv.scalars import check_integer_range

    bits = 8 * ctypes.sizeof(getattr(ctypes, c_type))
    for edge in (2 ** (bits - 1), 2**bits):
        for value in (-edge - 1, -edge, -edge + 1, edge - 1, edge, edge + 1, 0):
            held = getattr(ctypes, c_type)(value).value == value
            assert (check_integer_range(value, fmi_type) is None) == held, (fmi_type, value)
