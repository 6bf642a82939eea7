"""Inputs refused before anything runs (exit 2), each with a message that names what is wrong.

Issue 14 defects 8 (steps below float resolution), 9 (``validate`` of an FMI 1.0 FMU), 10 (size and count
limits), 11 (``name: ..``), 13 (a non-regular FMU file, duplicate variable names, a missing GUID, a newline in a
variable name, ``stop: 1e300`` blamed on the step) and 14 (a ModelStructure index 0).
"""

from __future__ import annotations

import time

import pytest
from reliability_support import assert_refused, edit_model_description

from biouuv.cli import main
from biouuv.scenario import MAX_ENTRIES, MAX_SCENARIO_BYTES

GOOD = """\
name: demo
experiment: {start: 0.0, stop: 0.1, step: 0.01}
components:
  plant: {fmu: MassSpringDamper, parameters: {m: 1.0, k: 4.0}}
  ctrl:  {fmu: PidController, parameters: {kp: 20.0}}
connections:
  - plant.x -> ctrl.y
  - ctrl.u -> plant.F
"""


def _run(tmp_path, text, capsys, *extra):
    path = tmp_path / "demo.yaml"
    path.write_text(text)
    out = tmp_path / "out"
    code = main(["run", str(path), "--out", str(out), "--no-plot", "--no-build", "--no-progress", *extra])
    return code, capsys.readouterr().err, out


@pytest.mark.parametrize(
    ("experiment", "needles"),
    [
        ("{start: 1.0e15, stop: 1000000000000000.2, step: 0.001}", ["experiment.step", "below the time resolution"]),
        ("{start: 1.0e12, stop: 1000000000001.0, step: 1.0e-4}", ["experiment.step", "below the time resolution"]),
        ("{start: 0.0, stop: 1e300, step: 0.01}", ["demo.yaml:2: experiment:", "more than the 1e+10"]),
    ],
)
def test_time_grids_the_run_cannot_hold(experiment, needles, fmu_dir, tmp_path, capsys):
    """Defect 8: a step below float resolution (3 distinct times in 251 rows) is refused; defect 13: a stop
    time too far away is not blamed on ``experiment.step``."""
    code, err, out = _run(tmp_path, GOOD.replace("{start: 0.0, stop: 0.1, step: 0.01}", experiment), capsys)
    assert_refused(code, err, *needles)
    assert "experiment.step" not in err or "resolution" in err
    assert not out.exists()


def test_a_fine_step_far_from_zero_is_still_accepted(fmu_dir, tmp_path, capsys):
    code, err, _ = _run(tmp_path, GOOD.replace("start: 0.0, stop: 0.1", "start: 1.0e6, stop: 1000000.05"), capsys)
    assert code == 0, err


@pytest.mark.parametrize("name", ["..", ".", ".hidden", "-rf"])
def test_scenario_names_that_are_no_folder_name(name, fmu_dir, tmp_path, capsys):
    """Defect 11: ``name: ..`` made the default results folder ``results/..``."""
    code, err, _ = _run(tmp_path, GOOD.replace("name: demo", f"name: '{name}'"), capsys)
    assert_refused(code, err, "demo.yaml:1: name:", "names the results folder")


def test_a_scenario_file_too_large(tmp_path, capsys):
    """Defect 10: a 49 MB scenario loaded for minutes; files beyond the limit are refused unread."""
    big = GOOD + "description: '" + "x" * MAX_SCENARIO_BYTES + "'\n"
    started = time.perf_counter()
    code, err, _ = _run(tmp_path, big, capsys)
    assert_refused(code, err, "demo.yaml", f"more than the {MAX_SCENARIO_BYTES}")
    assert time.perf_counter() - started < 5  # refused before parsing (parsing it takes tens of seconds)


def test_too_many_events(fmu_dir, tmp_path, capsys):
    events = "".join(f"  - {{time: 0.05, set: {{ctrl.setpoint: {i}}}}}\n" for i in range(MAX_ENTRIES + 1))
    code, err, _ = _run(tmp_path, GOOD + "events:\n" + events, capsys)
    assert_refused(code, err, "events:", f"{MAX_ENTRIES + 1} entries", f"more than the {MAX_ENTRIES}")


def test_an_fmu_path_that_is_no_regular_file(fmu_dir, tmp_path, capsys):
    """Defect 13: a folder (or a device) named as the FMU was reported as 'FMU file not found'."""
    (tmp_path / "Folder.fmu").mkdir()
    for target in (tmp_path / "Folder.fmu", "/dev/null"):
        code, err, _ = _run(tmp_path, GOOD.replace("fmu: MassSpringDamper", f"fmu: {target}"), capsys)
        assert_refused(code, err, "components.plant.fmu", f"{target} is not a regular file")
    code, err, _ = _run(tmp_path, GOOD.replace("fmu: MassSpringDamper", f"fmu: {tmp_path / 'None.fmu'}"), capsys)
    assert_refused(code, err, "FMU file not found")


def _edited(fmu_dir, tmp_path, name, old, new):
    return edit_model_description(
        fmu_dir / "MassSpringDamper.fmu", tmp_path / name, lambda xml: xml.replace(old, new, 1)
    )


def _md(fmu_dir):
    import zipfile

    with zipfile.ZipFile(fmu_dir / "MassSpringDamper.fmu") as z:
        return z.read("modelDescription.xml").decode()


@pytest.mark.parametrize(
    ("case", "edit", "needles"),
    [
        ("no_guid", ("guid=", "gxid="), ["has no guid attribute"]),
        ("newline_in_name", ('name="v"', 'name="v&#10;w"'), ["'v\\nw' contains a control character"]),
        (
            "index_0",
            ('<Unknown index="9" dependencies="6" />', '<Unknown index="0" dependencies="6" />'),
            ["ModelStructure index '0'"],
        ),
    ],
)
def test_model_descriptions_fmpy_reads_without_complaint(case, edit, needles, fmu_dir, tmp_path, capsys):
    """Defect 13 (missing GUID: an AttributeError; a newline in a name broke read_results) and 14 (index 0,
    which fmpy takes for the last variable)."""
    old, new = edit
    assert old in _md(fmu_dir)
    fmu = _edited(fmu_dir, tmp_path, f"{case}.fmu", old, new)
    code, err, _ = _run(tmp_path, GOOD.replace("fmu: MassSpringDamper", f"fmu: {fmu}"), capsys)
    assert_refused(code, err, "components.plant.fmu", *needles)
    assert main(["info", str(fmu)]) == 2
    assert needles[0] in capsys.readouterr().err


def test_duplicate_variable_names(fmu_dir, tmp_path, capsys):
    """Defect 13: two variables of one name were reported as a 'unit mismatch'."""
    md = _md(fmu_dir)
    start = md.index('<ScalarVariable name="v"')
    end = md.index("</ScalarVariable>", start) + len("</ScalarVariable>")
    twin = md[start:end].replace('valueReference="', 'valueReference="9', 1)
    fmu = _edited(fmu_dir, tmp_path, "Twin.fmu", md[start:end], md[start:end] + twin)
    code, err, _ = _run(tmp_path, GOOD.replace("fmu: MassSpringDamper", f"fmu: {fmu}"), capsys)
    assert_refused(code, err, "declares the variable 'v' twice")
    assert "unit mismatch" not in err


def test_validate_refuses_fmi_1(fmu_dir, tmp_path, capsys):
    """Defect 9: ``validate`` called an FMI 1.0 FMU clean (exit 0) while ``run`` and ``info`` refuse it."""
    fmu = _edited(fmu_dir, tmp_path, "Old.fmu", 'fmiVersion="2.0"', 'fmiVersion="1.0"')
    assert main(["validate", str(fmu)]) == 1
    out = capsys.readouterr().out
    assert "FMI 1.0 is not supported" in out and "clean" not in out
    assert main(["info", str(fmu)]) == 2
    assert "FMI 1.0 is not supported" in capsys.readouterr().err


def test_a_check_without_samples_says_so(fmu_dir, tmp_path, capsys):
    """Defect 13: a check whose window holds no row printed ``nan``; it now fails saying why."""
    text = GOOD + "checks:\n  - {name: late, signal: plant.x, after: 5.0, max_abs: 1.0}\n"
    path = tmp_path / "demo.yaml"
    path.write_text(text)
    code = main(["run", str(path), "--out", str(tmp_path / "out"), "--no-plot", "--no-build", "--no-progress"])
    out = capsys.readouterr().out
    assert code == 1
    assert "FAIL  late: max_abs not evaluated: no recorded sample in its window" in out
    assert "nan" not in out


def test_the_readme_does_not_call_isolation_a_guard_for_untrusted_fmus():
    """Defect 15: the README warned that isolation is no sandbox, then advised it for untrusted FMUs."""
    import re

    from support import ROOT

    text = (ROOT / "README.md").read_text()
    assert not re.search(r"isolate: true`? for untrusted", text)
    assert "it is not a sandbox" in text


def test_validate_of_a_folder_says_what_it_is(tmp_path, capsys):
    """Found in the adversarial pass: ``validate`` reported a folder as 'file not found' (defect 13's kin)."""
    assert main(["validate", str(tmp_path)]) == 1
    assert f"{tmp_path} is not a regular file" in capsys.readouterr().out
