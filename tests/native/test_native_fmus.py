"""Native FMUs (issue 18, first slice): the tail components compiled from their Python physics (biouuv.native).

Independent references: the pythonfmu FMUs of the same components (the numpy code the C was traced from, run by
Python) and, for the LQR gains, python-control's Riccati solver. The C is produced by CasADi from the traced
expression graph and evaluated by gcc-compiled code, the numbers by numpy and CPython: two implementations of
the same operations, which must give the same bits (components/backend.py says why that is possible), and at
the least the issue's criterion, 1e-10 relative to max(|value|, 1e-3 of the signal's range).
"""

from __future__ import annotations

import math
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu
from support import (
    SCENARIOS,
    columns_differing,
    native_disagreements,
    read_results_table,
    run_cli,
)

from biouuv.cosim.engine import RunOptions, run_scenario
from biouuv.native.build import NATIVE_COMPONENTS
from biouuv.scenario import load_scenario


def run_both_flavours(path: Path, stop: float, fmu_dir: Path, tmp: Path) -> tuple[list[str], np.ndarray, np.ndarray]:
    """Run the scenario file ``path`` to ``stop`` with the pythonfmu FMUs, then with the native twins; both runs
    must reach ``stop`` without error (a shortened run's own checks may fail: that is not the point here).
    Returns (header, pythonfmu rows, native rows), the two with the same header and shape."""
    scenario = load_scenario(path)
    results = {}
    for flavour, native in (("pythonfmu", False), ("native", True)):
        out = tmp / flavour
        options = RunOptions(out_dir=out, plot=False, progress=False, stop=stop, native=native, fmu_dir=fmu_dir)
        result = run_scenario(scenario, options)
        assert result.summary["time_reached"] == pytest.approx(stop), result.summary.get("error")
        assert not result.summary.get("error"), result.summary["error"]
        results[flavour] = read_results_table(out / "results.csv")
    (header, a), (header_native, b) = results["pythonfmu"], results["native"]
    assert header == header_native and a.shape == b.shape
    return header, a, b


def refused_at_initialisation(
    fmu_path: Path, tmp: Path, name: str, strings: dict[str, str], reals: dict[str, float]
) -> None:
    """Instantiate the FMU ``name`` (logging on), set ``strings`` and ``reals`` in initialisation mode and require
    ``fmi2ExitInitializationMode`` to fail (its log, on stdout, says why: the callers read it with capsys)."""
    md = read_model_description(str(fmu_path))
    refs = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(
        guid=md.guid, unzipDirectory=extract(str(fmu_path), str(tmp)), modelIdentifier=name, instanceName="x"
    )
    fmu.instantiate(loggingOn=True)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    for var, text in strings.items():
        fmu.setString([refs[var]], [text])
    for var, value in reals.items():
        fmu.setReal([refs[var]], [value])
    with pytest.raises(FMICallException):
        fmu.exitInitializationMode()
    fmu.freeInstance()


class Slave:
    """One FMU instance driven directly through fmpy (no master)."""

    def __init__(self, path: Path, tmp: Path, start: dict[str, float] | None = None) -> None:
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=extract(str(path), str(tmp)),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName="test",
        )
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        for name, value in (start or {}).items():
            self.set(name, value)
        self.fmu.exitInitializationMode()
        self.outputs = [v for v in self.md.modelVariables if v.causality == "output" and v.type == "Real"]

    def set(self, name: str, value: float) -> None:
        kind = self.types[name]
        if kind == "Real":
            self.fmu.setReal([self.vr[name]], [float(value)])
        elif kind == "Integer":
            self.fmu.setInteger([self.vr[name]], [int(value)])
        else:
            self.fmu.setBoolean([self.vr[name]], [bool(value)])

    def read(self) -> list[float]:
        return self.fmu.getReal([v.valueReference for v in self.outputs])

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()


def drive_plant(path: Path, tmp: Path, start: dict[str, float], steps: int) -> np.ndarray:
    """TailPlant alone, its inputs a fixed function of time (actuator torques, added mass, a moving base)."""
    from biouuv.components.tail.lighthill import DiscreteLighthill
    from biouuv.components.tail.parameters import DEFAULT_TAIL

    lam = DiscreteLighthill(DEFAULT_TAIL).Lambda
    plant = Slave(path, tmp, start)
    rows, t, h = [], 0.0, 1e-3
    for _ in range(steps):
        for i in range(4):
            plant.set(f"tau[{i + 1}]", 20.0 * math.sin(2 * math.pi * t + i))
            plant.set(f"tau_hydro[{i + 1}]", -3.0 * math.cos(2 * math.pi * t - i))
            for j in range(4):
                plant.set(f"Lambda[{i + 1},{j + 1}]", lam[i, j])
        plant.set("base_rate", 0.1 * math.sin(t))
        plant.set("base_alpha", 0.1 * math.cos(t))
        plant.set("base_acc[1]", 0.05)
        rows.append(plant.read())
        plant.fmu.doStep(t, h)
        t += h
    rows.append(plant.read())
    plant.close()
    return np.array(rows)


#: the scenarios whose components all have native twins, and the stop time of the comparison [s]
NATIVE_SCENARIOS = [
    ("vcuuv_tracking", 2.0),  # the nominal tail
    ("vcuuv_linear_controller", 0.5),  # linear = true in the controller's model (a traced branch)
    ("vcuuv_linear_vs_nonlinear", 0.5),  # linear plant and controller
    ("vcuuv_model_minus25", 0.5),  # model_error = 0.75: parameters scaled inside the generated init
    ("vcuuv_model_plus25", 0.5),
    ("vcuuv_loose_gains_minus25", 0.5),  # other Bryson limits
    ("vcuuv_speed_sweep", 0.5),  # another forward speed
]


@pytest.mark.parametrize(("name", "stop"), NATIVE_SCENARIOS, ids=[n for n, _ in NATIVE_SCENARIOS])
def test_scenario_native_equals_pythonfmu(
    name: str, stop: float, fmu_dir: Path, native_fmus: dict[str, Path], tmp_path: Path
) -> None:
    """The scenario in both flavours: every recorded signal agrees (to the bit; at least to 1e-10)."""
    head_py, py, c = run_both_flavours(SCENARIOS / f"{name}.yaml", stop, fmu_dir, tmp_path)
    assert py.shape[0] == round(stop / 1e-3) + 1
    assert not native_disagreements(head_py, py, c)
    assert not columns_differing(head_py, py, c), "native and pythonfmu differ in the last bits"


def test_plant_alone_native_equals_pythonfmu(fmu_dir: Path, native_fmus: dict[str, Path], tmp_path: Path) -> None:
    """TailPlant driven by the same inputs (torques, added mass, a turning and accelerating base) in both
    flavours, with parameters changed from their defaults (they are arguments of the C, not constants)."""
    start = {"link_mass[4]": 3.5, "link_length[2]": 0.31, "com_fraction[1]": 0.5, "q0[2]": 0.1, "qd0[3]": -0.4}
    py = drive_plant(fmu_dir / "TailPlant.fmu", tmp_path / "py", start, 500)
    c = drive_plant(native_fmus["TailPlant"], tmp_path / "c", start, 500)
    default = drive_plant(native_fmus["TailPlant"], tmp_path / "c0", {}, 50)
    assert np.array_equal(py, c)
    assert not np.allclose(default, c[:51])  # the changed parameters did change the native plant


def test_hydrodynamics_window_and_parameters(fmu_dir: Path, native_fmus: dict[str, Path], tmp_path: Path) -> None:
    """TailHydrodynamics: the running means and amplitudes (the C window) and changed strip parameters agree."""
    start = {"averaging_time": 0.0375, "section_depth[5]": 0.5, "density": 1000.0, "U": 1.7}
    rows = {}
    for flavour, path in (("py", fmu_dir / "TailHydrodynamics.fmu"), ("c", native_fmus["TailHydrodynamics"])):
        hydro = Slave(path, tmp_path / flavour, start)
        out, t = [], 0.0
        for _ in range(300):
            for i in range(4):
                hydro.set(f"q[{i + 1}]", 0.2 * math.sin(6 * t + i))
                hydro.set(f"qd[{i + 1}]", 1.2 * math.cos(6 * t + i))
                hydro.set(f"qdd[{i + 1}]", -7.2 * math.sin(6 * t + i))
            out.append(hydro.read())
            hydro.fmu.doStep(t, 1e-3)
            t += 1e-3
        hydro.close()
        rows[flavour] = np.array(out)
    assert np.array_equal(rows["py"], rows["c"])


def test_structural_parameter_refused(
    native_fmus: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A parameter the native twin was generated for one value of (substeps) is refused at initialisation, with
    a message naming it (fmpy's default logger prints the FMU's log)."""
    md = read_model_description(str(native_fmus["TailPlant"]))
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(str(native_fmus["TailPlant"]), str(tmp_path)),
        modelIdentifier="TailPlant",
        instanceName="plant",
    )
    fmu.instantiate(loggingOn=True)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    substeps = next(v for v in md.modelVariables if v.name == "substeps")
    fmu.setInteger([substeps.valueReference], [2])
    with pytest.raises(FMICallException):
        fmu.exitInitializationMode()
    fmu.freeInstance()
    assert "parameter substeps = 2: the native FMU was generated for substeps = 1 only" in capsys.readouterr().out


@pytest.mark.parametrize("name", NATIVE_COMPONENTS)
def test_native_fmu_is_clean_and_needs_no_python(
    name: str, fmu_dir: Path, native_fmus: dict[str, Path], tmp_path: Path
) -> None:
    """fmpy validate is clean; the binary links libc and libm only (no libpython) and exports only fmi2*; the
    variables equal the pythonfmu FMU's; the C sources listed in both descriptions rebuild the binary."""
    path = native_fmus[name]
    assert validate_fmu(str(path)) == []
    with zipfile.ZipFile(path) as archive:
        archive.extractall(tmp_path)
    binary = tmp_path / "binaries" / "linux64" / f"{name}.so"
    ldd = subprocess.run(["ldd", str(binary)], capture_output=True, text=True, check=True).stdout
    libraries = {line.split()[0] for line in ldd.splitlines() if line.strip()}
    assert not any("python" in lib for lib in libraries), ldd
    assert {lib.split(".so")[0].rsplit("/", 1)[-1] for lib in libraries} <= {
        "linux-vdso",
        "libm",
        "libc",
        "ld-linux-x86-64",
    }
    symbols = subprocess.run(["nm", "-D", "--defined-only", str(binary)], capture_output=True, text=True, check=True)
    exported = {line.split()[-1] for line in symbols.stdout.splitlines() if line.split()[1] in "TtDdBb"}
    assert exported and all(s.startswith("fmi2") for s in exported), sorted(exported)

    native_md = read_model_description(str(path))
    python_md = read_model_description(str(fmu_dir / f"{name}.fmu"))

    def table(md) -> list[tuple]:
        return [
            (
                v.name,
                v.valueReference,
                v.causality,
                v.variability,
                v.initial,
                v.type,
                v.unit,
                v.start,
                v.min,
                v.max,
                v.description,
            )
            for v in md.modelVariables
        ]

    assert table(native_md) == table(python_md)
    assert [(u.variable.name, [d.name for d in u.dependencies]) for u in native_md.outputs] == [
        (u.variable.name, [d.name for d in u.dependencies]) for u in python_md.outputs
    ]
    assert native_md.coSimulation.needsExecutionTool is False

    root = ET.parse(tmp_path / "modelDescription.xml").getroot()
    listed = [f.get("name") for f in root.findall("CoSimulation/SourceFiles/File")]
    build = ET.parse(tmp_path / "sources" / "buildDescription.xml").getroot()
    assert [f.get("name") for f in build.findall("BuildConfiguration/SourceFileSet/SourceFile")] == listed
    assert build.find("BuildConfiguration").get("modelIdentifier") == name
    import fmpy

    rebuilt = tmp_path / "rebuilt.so"
    sources = tmp_path / "sources"
    cmd = ["gcc", "-std=c99", "-shared", "-fPIC", "-O1", f"-I{sources}", f"-I{Path(fmpy.__file__).parent / 'c-code'}"]
    subprocess.run([*cmd, *(str(sources / f) for f in listed), "-o", str(rebuilt), "-lm"], check=True)
    assert rebuilt.stat().st_size > 0


def test_bryson_gains_closed_form_equal_python_control() -> None:
    """K_P = √(q₁/r), K_D = √(q₂/r + 2 K_P) (what both flavours evaluate) solves the LQR Riccati equation:
    python-control's lqr gives the same gains (measured ≤ 1e-14 relative)."""
    control = pytest.importorskip("control")
    from biouuv.components.tail.control import bryson_lqr_gains

    a, b = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])
    for e_max, ed_max, v_max in ((0.003, 0.019, 10.0), (0.01, 0.1, 10.0), (1e-4, 1e-2, 3.0), (0.1, 0.5, 100.0)):
        kp, kd = bryson_lqr_gains(e_max, ed_max, v_max)
        k, _, _ = control.lqr(a, b, np.diag([1 / e_max**2, 1 / ed_max**2]), np.array([[1 / v_max**2]]))
        assert kp == pytest.approx(k[0, 0], rel=1e-13)
        assert kd == pytest.approx(k[0, 1], rel=1e-13)


def test_run_native_names_component_without_twin(fmu_dir: Path, native_fmus: dict[str, Path]) -> None:
    """biouuv run --native on a scenario with a component that has no native twin: exit 2, naming it."""
    scenario = SCENARIOS / "spring_pid.yaml"  # the demo's MassSpringDamper (no vehicle component: no twin)
    result = run_cli("run", "--native", "--no-plot", "--stop-time", "0.01", str(scenario))
    assert result.returncode == 2, result.stderr
    assert "MassSpringDamper" in result.stderr and "no native twin" in result.stderr


def test_fmu_state_round_trip(native_fmus: dict[str, Path], tmp_path: Path) -> None:
    """Get/set and serialise/deserialise the FMU state (values, state, derived quantities, the running window):
    stepping on from a restored state repeats the same outputs, to the bit."""
    hydro = Slave(native_fmus["TailHydrodynamics"], tmp_path, {"averaging_time": 0.01})

    def run(steps: int, t0: float) -> np.ndarray:
        out, t = [], t0
        for _ in range(steps):
            for i in range(4):
                hydro.set(f"q[{i + 1}]", 0.2 * math.sin(6 * t + i))
                hydro.set(f"qd[{i + 1}]", 1.2 * math.cos(6 * t + i))
            hydro.fmu.doStep(t, 1e-3)
            t += 1e-3
            out.append(hydro.read())
        return np.array(out)

    run(25, 0.0)  # the window (10 samples) is full and has turned over
    state = hydro.fmu.getFMUstate()
    first = run(20, 0.025)
    hydro.fmu.setFMUstate(state)
    again = run(20, 0.025)
    serialised = hydro.fmu.serializeFMUstate(state)
    hydro.fmu.freeFMUstate(state)
    run(7, 0.045)
    restored = hydro.fmu.deSerializeFMUstate(serialised)
    hydro.fmu.setFMUstate(restored)
    third = run(20, 0.025)
    hydro.fmu.freeFMUstate(restored)
    hydro.close()
    assert np.array_equal(first, again) and np.array_equal(first, third)
    assert not np.array_equal(first[0], first[-1])  # the outputs do move over the 20 steps
