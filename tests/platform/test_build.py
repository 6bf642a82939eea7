"""The FMU builder: standards-clean model descriptions, skip of unchanged sources, module names unique
to each FMU, and FMUs that run without this repository."""

from __future__ import annotations

import subprocess
import sys
import textwrap
import zipfile

from fmpy.validation import validate_fmu

from biouuv.build import build, discover_components, import_closure, read_stamp, source_hash
from biouuv.cli import main
from biouuv.validate import validate


def test_every_component_fmu_is_clean(fmu_dir):
    names = discover_components()
    assert {"MassSpringDamper", "PidController", "FaultInjector"} <= set(names)
    for name in names:
        path = fmu_dir / f"{name}.fmu"
        assert validate_fmu(str(path)) == [], name
        problems, _ = validate(path)
        assert problems == [], (name, problems)


def test_validate_command_exit_codes(fmu_dir, tmp_path, capsys):
    assert main(["validate", str(fmu_dir / "PidController.fmu")]) == 0
    broken = tmp_path / "Broken.fmu"
    with zipfile.ZipFile(fmu_dir / "PidController.fmu") as src, zipfile.ZipFile(broken, "w") as dst:
        for info in src.infolist():
            data = src.read(info.filename)
            if info.filename == "modelDescription.xml":
                data = data.replace(b' unit="N"', b"", 1)  # drop one unit
            dst.writestr(info, data)
    assert main(["validate", str(broken)]) == 1
    assert "has no unit" in capsys.readouterr().out


def test_model_description_declares_units_dependencies_and_initial_unknowns(fmu_dir):
    with zipfile.ZipFile(fmu_dir / "MassSpringDamper.fmu") as archive:
        xml = archive.read("modelDescription.xml").decode()
    assert '<Unit name="N/m">' in xml and 'kg="1" s="-2"' in xml
    assert '<Real unit="m/s2" />' in xml  # every Real has a unit
    # x and v are state outputs (no feedthrough), a depends on F (variable 6)
    assert '<Unknown index="7" dependencies="" />' in xml
    assert '<Unknown index="9" dependencies="6" />' in xml
    assert "<InitialUnknowns>" in xml and "<DefaultExperiment" in xml


def test_unchanged_sources_are_not_rebuilt(fmu_dir):
    before = (fmu_dir / "PidController.fmu").stat().st_mtime_ns
    [(_, path, rebuilt)] = build(["PidController"], fmu_dir)
    assert not rebuilt and path.stat().st_mtime_ns == before
    assert read_stamp(path)["source_hash"] == source_hash(discover_components()["PidController"])


def test_changed_source_changes_the_hash(tmp_path, monkeypatch):
    component = discover_components()["PidController"]
    original = source_hash(component)
    closure = import_closure(component.module)
    assert "biouuv.slave" in closure and "biouuv.components.demo.pid" in closure
    pid_file = closure["biouuv.components.demo.pid"]
    text = pid_file.read_text()
    try:
        pid_file.write_text(text + "\n# touched\n")
        assert source_hash(component) != original
    finally:
        pid_file.write_text(text)
    assert source_hash(component) == original


def test_bundled_modules_have_names_unique_to_each_fmu(fmu_dir):
    packages = {}
    for name in ("MassSpringDamper", "PidController", "FaultInjector"):
        with zipfile.ZipFile(fmu_dir / f"{name}.fmu") as archive:
            slaves = [n for n in archive.namelist() if n.endswith("/slave.py") and "_biouuv_" in n]
            assert len(slaves) == 1
            packages[name] = slaves[0].split("/")[1]
            entry = archive.read("resources/slavemodule.txt").decode().strip()
            assert entry.startswith(packages[name])  # the entry module is unique too
    assert len(set(packages.values())) == 3


def test_fmus_run_without_the_repository(fmu_dir, tmp_path):
    """In a subprocess where importing `biouuv` is impossible, the FMUs still simulate: everything they
    need is bundled under their own module names. One FMU per process: fmpy.simulate_fmu on two different
    pythonfmu FMUs in one `python -c` process sometimes corrupts the heap at exit inside pythonfmu 0.7.0's
    native library (seen in about a third of runs; our master, which keeps its instances, does not) —
    see README, "Using our FMUs in other tools"."""
    blocker = textwrap.dedent(
        """
        import sys, importlib.abc
        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name == "biouuv" or name.startswith("biouuv."):
                    raise ImportError("biouuv must not be imported by an FMU")
        sys.meta_path.insert(0, Block())
        from fmpy import simulate_fmu
        """
    )
    runs = {
        "MassSpringDamper": ('{"x0": 1.0}', "x"),
        "PidController": ('{"kp": 2.0, "setpoint": 1.0}', "u"),
    }
    finals = {}
    for name, (start, signal) in runs.items():
        script = blocker + (
            f"r = simulate_fmu({str(fmu_dir / (name + '.fmu'))!r}, stop_time=1.0, output_interval=0.1, "
            f"start_values={start})\nprint(r[{signal!r}][-1])\n"
        )
        out = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, capture_output=True, text=True, check=False)
        assert out.returncode == 0, out.stderr
        finals[name] = float(out.stdout.split()[-1])
    assert -1.0 < finals["MassSpringDamper"] < 1.0 and finals["PidController"] == 2.0
