"""Paths and helpers shared by the tests (importable as ``support``: pytest puts tests/ on sys.path)."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
FIXTURES = ROOT / "build" / "fixtures"
#: FMUs and SSPs written by other tools, beside the project (test data; never copied into it);
#: ``BIOUUV_THIRDPARTY`` points elsewhere (a worktree that does not lie beside ``shared/``)
THIRDPARTY = Path(os.environ.get("BIOUUV_THIRDPARTY") or ROOT.parent / "shared" / "thirdparty")


def load_tool(name: str) -> ModuleType:
    """Import ``tools/<name>.py`` by path (``tools/`` is not a package)."""
    module_name = f"biouuv_tools_{name}"
    if module_name not in sys.modules:
        spec = importlib.util.spec_from_file_location(module_name, ROOT / "tools" / f"{name}.py")
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[module_name] = module
        spec.loader.exec_module(module)
    return sys.modules[module_name]


def run_cli(*args: str, cwd: Path | None = None, timeout: float = 600) -> subprocess.CompletedProcess:
    """``biouuv ARGS`` in a subprocess (as a user runs it)."""
    return subprocess.run(
        [sys.executable, "-m", "biouuv", *args],
        cwd=cwd or ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def retarget_units(source: Path, target: Path, new_units: dict[str, str]) -> Path:
    """Copy an FMU with some variables' units changed in its model description (a stand-in for a
    third-party FMU that declares other units). The binary is untouched: the numbers stay the same."""
    import re
    import zipfile

    import biouuv.units as units

    with zipfile.ZipFile(source) as src, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            data = src.read(info.filename)
            if info.filename == "modelDescription.xml":
                xml = data.decode()
                for name, unit in new_units.items():
                    pattern = re.compile(rf'(<ScalarVariable name="{re.escape(name)}"[^>]*>\s*<Real unit=")[^"]*"')
                    xml, n = pattern.subn(rf'\g<1>{unit}"', xml)
                    assert n == 1, name
                    if f'<Unit name="{unit}">' not in xml:
                        exps, factor = units.parse_unit(unit)
                        attrs = " ".join(f'{b}="{e}"' for b, e in zip(units.BASE_UNITS, exps, strict=True) if e)
                        attrs += f' factor="{factor!r}"' if factor != 1.0 else ""
                        xml = xml.replace(
                            "<UnitDefinitions>",
                            f'<UnitDefinitions><Unit name="{unit}"><BaseUnit {attrs}/></Unit>',
                            1,
                        )
                data = xml.encode()
            dst.writestr(info, data)
    return target


def state_round_trip(fmu_path: Path, steps: int = 40, h: float = 1e-3, seed: int = 0) -> tuple[list, list]:
    """Drive an FMU with random Real inputs, save its state, run on, restore, run the same again.

    Returns (outputs after the first continuation, outputs after the replay): equal if the FMU state
    captures everything (the builder's promise)."""
    import numpy as np
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu_path))
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(str(fmu_path)),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="roundtrip",
    )
    inputs = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    rng = np.random.default_rng(seed)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()

    def drive(n0: int, n: int) -> list:
        out = []
        local = np.random.default_rng(n0)
        for k in range(n0, n0 + n):
            values = []
            for var in inputs:
                start = float(var.start or 0.0)
                scale = 10.0 if var.name.startswith("Lambda") else 0.01
                diagonal = var.name.startswith("Lambda") and var.name[7] == var.name[9]
                values.append(start + (scale if diagonal else scale * 0.1) * local.uniform(-1, 1))
            if inputs:
                fmu.setReal([v.valueReference for v in inputs], values)
            fmu.doStep(k * h, h)
            out.append(tuple(fmu.getReal(outputs)))
        return out

    rng.uniform()
    drive(0, steps)
    state = fmu.getFMUstate()
    first = drive(steps, steps)
    fmu.setFMUstate(state)
    again = drive(steps, steps)
    fmu.freeFMUstate(state)
    fmu.terminate()
    fmu.freeInstance()
    return first, again


#: the issue-18 agreement criterion between the pythonfmu and native flavours (see :func:`relative_errors`)
NATIVE_CRITERION = 1e-10
#: absolute, for a signal that is zero to round-off in both flavours (the NRL vehicle's lateral states under
#: symmetric flapping, ~1e-19, whose range is round-off too: their relative error compares two residues)
ROUND_OFF_FLOOR = 1e-12


def relative_errors(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a − b| / max(|a|, |b|, 1e-3 × the signal's range), per column (issue 18's criterion); 0 where equal."""
    span = np.max(a, axis=0) - np.min(a, axis=0)
    scale = np.maximum(np.maximum(np.abs(a), np.abs(b)), 1e-3 * span)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(a == b, 0.0, np.abs(a - b) / scale)


def read_results_table(path: Path) -> tuple[list[str], np.ndarray]:
    """``results.csv`` as (header, rows × columns of floats)."""
    import csv

    with open(path, newline="") as handle:
        rows = list(csv.reader(handle))
    return rows[0], np.array([[float(x) for x in row] for row in rows[1:]])


def native_disagreements(header: list[str], a: np.ndarray, b: np.ndarray) -> list[str]:
    """The columns where the native rows ``b`` differ from the pythonfmu rows ``a`` beyond NATIVE_CRITERION
    (relative, :func:`relative_errors`) or, for a signal below ROUND_OFF_FLOOR in both, beyond that floor
    (absolute): ``"column: worst error"`` each; empty when they agree."""
    rel = relative_errors(a, b)
    failures = []
    for i, column in enumerate(header):
        if np.abs(a[:, i]).max() < ROUND_OFF_FLOOR and np.abs(b[:, i]).max() < ROUND_OFF_FLOOR:
            error, limit = float(np.abs(a[:, i] - b[:, i]).max()), ROUND_OFF_FLOOR
        else:
            error, limit = float(rel[:, i].max()), NATIVE_CRITERION
        if not error <= limit:
            failures.append(f"{column}: {error:.3g}")
    return failures


def columns_differing(header: list[str], a: np.ndarray, b: np.ndarray) -> list[str]:
    """The columns where the rows ``a`` and ``b`` are not equal as numbers (the twins' "same bits" check; a zero's
    sign is not compared)."""
    return [name for name, column in zip(header, (a != b).T, strict=True) if column.any()]
