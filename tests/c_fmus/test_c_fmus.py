"""Tests of the hand-written C FMUs in ``tools/c_fmus/`` and of their build script.

FirstOrderLag (FMI 2.0) and FirstOrderLag3 (FMI 3.0) solve T*dy/dt = K*u - y exactly over each
step, so they must match the closed-form solution to round-off.  Crasher injects failures; its
segfault and hang modes are only ever run in a child process.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import zipfile
from collections.abc import Callable, Iterator
from ctypes import c_void_p
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest
from fmpy import calloc, extract, free, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2Discard,
    fmi2Error,
    fmi2Fatal,
    fmi2LastSuccessfulTime,
    fmi2Terminated,
    fmi2Warning,
)
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

#: PositionPid: tests/interop/test_interop_third_party.py; HeldGain3: tests/interop/test_event_mode_fmu.py
FMUS = ["FirstOrderLag", "FirstOrderLag3", "Crasher", "PositionPid", "HeldGain3"]
FMI3 = ("FirstOrderLag3", "HeldGain3")
LAG_PARAMS = {"T": 0.05, "K": 1.5, "y0": 0.5}


# ---- helpers ------------------------------------------------------------------------------------


class LogCapture:
    """Logger callbacks (FMI 2 struct, FMI 3 function) that record ``(status, category, message)``.

    fmpy's ``addLoggerProxy`` is deliberately not used: it keeps the Python logger in one global
    of its native library, so proxying a second callbacks struct re-routes every FMU's log.  Our
    FMUs pass a pre-formatted message (``%`` escaped), so the raw message needs no formatting.
    """

    def __init__(self) -> None:
        self.records: list[tuple[int, str, str]] = []
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)

    def _log(self, env: c_void_p, name: bytes, status: int, category: bytes, message: bytes) -> None:
        self.records.append((status, category.decode(), message.decode()))

    def log3(self, env: c_void_p, status: int, category: bytes, message: bytes) -> None:
        """The FMI 3 logMessage callback."""
        self.records.append((status, category.decode(), message.decode()))


OpenFMU = Callable[..., FMU2Slave | FMU3Slave]


@pytest.fixture
def open_fmu(c_fmus: dict[str, Path], tmp_path: Path) -> Iterator[OpenFMU]:
    """Factory: extract an FMU, instantiate it, set start values and initialize it.

    ``open_fmu(name, start={...}, log=None, logging_on=False, initialize=True)`` returns an
    fmpy ``FMU2Slave``/``FMU3Slave`` with an ``vr`` dict attribute (name -> value reference).
    Every instance is freed at teardown.
    """
    opened: list[FMU2Slave | FMU3Slave] = []

    def _open(
        name: str,
        start: dict[str, float] | None = None,
        log: LogCapture | None = None,
        logging_on: bool = False,
        initialize: bool = True,
    ) -> FMU2Slave | FMU3Slave:
        fmu = c_fmus[name]
        md = read_model_description(str(fmu))
        unzipdir = extract(str(fmu), unzipdir=str(tmp_path / f"{name}-{len(opened)}"))
        kwargs = {
            "guid": md.guid,
            "unzipDirectory": unzipdir,
            "modelIdentifier": md.coSimulation.modelIdentifier,
        }
        variables = {v.name: v for v in md.modelVariables}
        start = start or {}
        if md.fmiVersion == "2.0":
            slave: FMU2Slave | FMU3Slave = FMU2Slave(instanceName=f"{name}{len(opened)}", **kwargs)
            slave.instantiate(callbacks=log.callbacks if log else None, loggingOn=logging_on)
            opened.append(slave)
            if initialize:
                slave.setupExperiment(startTime=0.0)
                for key, value in start.items():
                    if variables[key].type == "Integer":
                        slave.setInteger([variables[key].valueReference], [int(value)])
                    else:
                        slave.setReal([variables[key].valueReference], [value])
                slave.enterInitializationMode()
                slave.exitInitializationMode()
        else:
            slave = FMU3Slave(instanceName=f"{name}{len(opened)}", **kwargs)
            slave.instantiate(loggingOn=logging_on, logMessage=log.log3 if log else None)
            opened.append(slave)
            if initialize:
                slave.enterInitializationMode(startTime=0.0)
                for key, value in start.items():
                    slave.setFloat64([variables[key].valueReference], [value])
                slave.exitInitializationMode()
        slave.vr = {key: v.valueReference for key, v in variables.items()}
        return slave

    yield _open
    for slave in opened:
        slave.freeInstance()


def get_y(slave: FMU2Slave | FMU3Slave) -> float:
    """Read the output y."""
    vr = [slave.vr["y"]]
    return (slave.getReal(vr) if isinstance(slave, FMU2Slave) else slave.getFloat64(vr))[0]


def set_real(slave: FMU2Slave | FMU3Slave, name: str, value: float) -> None:
    """Set one Real/Float64 variable."""
    if isinstance(slave, FMU2Slave):
        slave.setReal([slave.vr[name]], [value])
    else:
        slave.setFloat64([slave.vr[name]], [value])


def run(slave: FMU2Slave | FMU3Slave, t: float, steps: list[tuple[float, float]]) -> list[float]:
    """Do ``(h, u)`` steps from time t; change K half-way; return y after each step."""
    ys = []
    for i, (h, u) in enumerate(steps):
        if i == len(steps) // 2:
            set_real(slave, "K", 3.0)  # tunable parameter: part of the state too
        set_real(slave, "u", u)
        slave.doStep(t, h)
        t += h
        ys.append(get_y(slave))
    return ys


def random_steps(n: int, seed: int = 1) -> list[tuple[float, float]]:
    """n random (step size, input) pairs."""
    rng = np.random.default_rng(seed)
    return [(float(h), float(u)) for h, u in zip(rng.uniform(1e-4, 0.03, n), rng.uniform(-2, 2, n), strict=True)]


# ---- build script ---------------------------------------------------------------------------------


def test_build_layout_and_exports(c_fmus: dict[str, Path]) -> None:
    """Each .fmu holds modelDescription.xml and the .so in the FMI 2/3 platform folder, and the
    library exports exactly the functions of fmi2Functions.h / fmi3Functions.h."""
    import fmpy

    assert sorted(c_fmus) == sorted(FMUS)
    headers = Path(fmpy.__file__).parent / "c-code"
    for name, fmu in c_fmus.items():
        fmi3 = name in FMI3
        so = f"binaries/{'x86_64-linux' if fmi3 else 'linux64'}/{name}.so"
        with zipfile.ZipFile(fmu) as zf:
            assert sorted(zf.namelist()) == sorted(["modelDescription.xml", so])
            if shutil.which("nm") is None:
                continue
            lib = Path(zf.extract(so, fmu.parent / f"{name}-nm"))
        header = (headers / ("fmi3Functions.h" if fmi3 else "fmi2Functions.h")).read_text()
        expected = set(re.findall(r"_Export\s+\w+TYPE\s+(\w+);", header))
        nm = subprocess.run(["nm", "-D", "--defined-only", str(lib)], capture_output=True, text=True, check=True)
        exported = {line.split()[-1] for line in nm.stdout.splitlines() if line.split()[1:2] == ["T"]}
        assert exported == expected, name


def test_build_skips_up_to_date(build_module: ModuleType, tmp_path: Path) -> None:
    """A second build keeps the .fmu files; an .fmu older than its sources is rebuilt."""
    first = build_module.build_c_fmus(tmp_path, ["FirstOrderLag", "Crasher"])
    mtimes = {n: p.stat().st_mtime_ns for n, p in first.items()}
    again = build_module.build_c_fmus(tmp_path, ["FirstOrderLag", "Crasher"])
    assert again == first
    assert {n: p.stat().st_mtime_ns for n, p in again.items()} == mtimes
    old = first["Crasher"]
    os.utime(old, (0, 0))  # older than the sources
    build_module.build_c_fmus(tmp_path, ["FirstOrderLag", "Crasher"])
    assert old.stat().st_mtime_ns > mtimes["Crasher"]
    assert first["FirstOrderLag"].stat().st_mtime_ns == mtimes["FirstOrderLag"]


def test_build_cli_errors(
    build_module: ModuleType,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    """Unknown names, a missing gcc and a failing gcc give one error line and exit code 1."""
    assert build_module.main(["--out", str(tmp_path / "ok"), "FirstOrderLag"]) == 0
    assert capsys.readouterr().out.strip() == str(tmp_path / "ok" / "FirstOrderLag.fmu")

    assert build_module.main(["--out", str(tmp_path), "NoSuchFMU"]) == 1
    err = capsys.readouterr().err
    assert err.startswith("build_c_fmus: error: unknown FMU(s) NoSuchFMU") and err.count("\n") == 1

    monkeypatch.setattr(build_module, "CFLAGS", [*build_module.CFLAGS, "-fno-such-option-xyz"])
    assert build_module.main(["--out", str(tmp_path / "bad"), "Crasher"]) == 1
    assert capsys.readouterr().err.startswith("build_c_fmus: error: gcc failed for Crasher")
    assert not (tmp_path / "bad" / "Crasher.fmu").exists()

    monkeypatch.setattr(build_module.shutil, "which", lambda _: None)
    assert build_module.main(["--out", str(tmp_path / "nogcc")]) == 1
    err = capsys.readouterr().err
    assert err == "build_c_fmus: error: gcc not found on PATH: install gcc to build the C FMUs\n"
    with pytest.raises(build_module.BuildError, match="gcc not found"):
        build_module.build_c_fmus(tmp_path / "nogcc")


# ---- standards ----------------------------------------------------------------------------------


@pytest.mark.parametrize("name", FMUS)
def test_validate_fmu(c_fmus: dict[str, Path], name: str) -> None:
    """fmpy's validator (schema, ModelStructure, units, start values) finds no problem."""
    assert validate_fmu(str(c_fmus[name])) == []


# ---- FirstOrderLag / FirstOrderLag3 ------------------------------------------------------------------


@pytest.mark.parametrize("name", ["FirstOrderLag", "FirstOrderLag3"])
def test_simulate_step_input_matches_closed_form(c_fmus: dict[str, Path], name: str) -> None:
    """fmpy.simulate_fmu with u stepping 0 -> 2 at t = 0.1 reproduces the closed-form response."""
    T, K, y0, ts, u1 = LAG_PARAMS["T"], LAG_PARAMS["K"], LAG_PARAMS["y0"], 0.1, 2.0
    signal_ = np.array([(0.0, 0.0), (ts, 0.0), (ts, u1), (1.0, u1)], dtype=[("time", float), ("u", float)])
    result = simulate_fmu(
        str(c_fmus[name]), stop_time=0.4, output_interval=0.01, input=signal_, start_values=dict(LAG_PARAMS)
    )
    t, y = result["time"], result["y"]
    assert len(t) == 41 and np.isclose(t[-1], 0.4)
    ys = y0 * math.exp(-ts / T)
    expected = np.where(t <= ts, y0 * np.exp(-t / T), K * u1 + (ys - K * u1) * np.exp(-(t - ts) / T))
    assert np.max(np.abs(y - expected)) < 1e-12


@pytest.mark.parametrize("name", ["FirstOrderLag", "FirstOrderLag3"])
def test_variable_steps_match_closed_form(open_fmu: OpenFMU, name: str) -> None:
    """With u held at 2 from t = 0, any sequence of step sizes lands on the closed form."""
    T, K, y0, u = LAG_PARAMS["T"], LAG_PARAMS["K"], LAG_PARAMS["y0"], 2.0
    slave = open_fmu(name, start={**LAG_PARAMS, "u": u})
    assert get_y(slave) == y0
    t = 0.0
    for h, _ in random_steps(60):
        slave.doStep(t, h)
        t += h
        assert abs(get_y(slave) - (K * u + (y0 - K * u) * math.exp(-t / T))) < 1e-12


@pytest.mark.parametrize("name", ["FirstOrderLag", "FirstOrderLag3"])
def test_fmu_state_round_trip(open_fmu: OpenFMU, name: str) -> None:
    """get/set FMU state and serialize/deserialize reproduce a trajectory bit for bit,
    including in a second instance; foreign bytes are rejected with fmi2Error/fmi3Error."""
    slave = open_fmu(name, start=dict(LAG_PARAMS))
    steps = random_steps(40, seed=7)
    t1 = sum(h for h, _ in steps[:10])
    run(slave, 0.0, steps[:10])
    state = slave.getFMUState()
    reference = run(slave, t1, steps[10:])

    slave.setFMUState(state)
    assert run(slave, t1, steps[10:]) == reference

    blob = slave.serializeFMUState(state)
    slave.freeFMUState(state)
    restored = slave.deserializeFMUState(blob)
    slave.setFMUState(restored)
    slave.freeFMUState(restored)
    assert run(slave, t1, steps[10:]) == reference

    other = open_fmu(name, initialize=False)  # fresh instance, only instantiated
    restored = other.deserializeFMUState(blob)
    other.setFMUState(restored)
    other.freeFMUState(restored)
    assert run(other, t1, steps[10:]) == reference

    for bad in (b"\0" + blob[1:], blob[:-1]):
        with pytest.raises(FMICallException) as e:
            other.deserializeFMUState(bad)
        assert e.value.status == fmi2Error


def test_fmu_state_restores_parameters(open_fmu: OpenFMU) -> None:
    """The FMU state includes tunable parameters: K changed after the snapshot comes back."""
    slave = open_fmu("FirstOrderLag", start=dict(LAG_PARAMS))
    state = slave.getFMUstate()
    slave.setReal([slave.vr["K"]], [7.0])
    slave.setFMUstate(state)
    slave.freeFMUstate(state)
    assert slave.getReal([slave.vr["K"]]) == [LAG_PARAMS["K"]]


def test_reset_reproduces_first_run(open_fmu: OpenFMU) -> None:
    """fmi2Reset returns to the start values: the same experiment gives the same trajectory."""
    slave = open_fmu("FirstOrderLag", start=dict(LAG_PARAMS))
    steps = random_steps(20, seed=3)
    first = run(slave, 0.0, steps)
    slave.reset()
    assert slave.getReal([slave.vr["K"], slave.vr["T"], slave.vr["y0"]]) == [1.0, 0.02, 0.0]  # defaults
    slave.setupExperiment(startTime=0.0)
    slave.setReal([slave.vr[k] for k in LAG_PARAMS], list(LAG_PARAMS.values()))
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    assert run(slave, 0.0, steps) == first


@pytest.mark.parametrize("name", ["FirstOrderLag", "FirstOrderLag3"])
def test_rejects_bad_calls(open_fmu: OpenFMU, name: str) -> None:
    """T <= 0, a wrong communication point and a non-positive step size give fmi2Error/fmi3Error."""
    slave = open_fmu(name)
    for bad in (
        lambda: set_real(slave, "T", 0.0),
        lambda: set_real(slave, "T", math.nan),
        lambda: set_real(slave, "y0", 1.0),  # fixed after initialization
        lambda: slave.doStep(0.5, 0.01),
        lambda: slave.doStep(0.0, 0.0),
    ):
        with pytest.raises(FMICallException) as e:
            bad()
        assert e.value.status == fmi2Error
    slave.doStep(0.0, 0.01)  # still usable: these errors do not kill the lag FMUs


@pytest.mark.parametrize("name", ["FirstOrderLag", "FirstOrderLag3"])
def test_logging_through_callback(open_fmu: OpenFMU, name: str) -> None:
    """With logging on, events and errors reach the logger callback; with logging off nothing does;
    fmi2SetDebugLogging / fmi3SetDebugLogging switch categories."""
    log = LogCapture()
    slave = open_fmu(name, start=dict(LAG_PARAMS), log=log, logging_on=True)
    with pytest.raises(FMICallException):
        set_real(slave, "T", -1.0)
    assert log.records[0][:2] == (0, "logEvents") and "instantiated" in log.records[0][2]
    assert log.records[-1][:2] == (fmi2Error, "logStatusError") and "T must be" in log.records[-1][2]

    slave.setDebugLogging(False, ["logStatusError"])
    n = len(log.records)
    with pytest.raises(FMICallException):
        set_real(slave, "T", -1.0)
    assert len(log.records) == n
    with pytest.raises(FMICallException):
        slave.setDebugLogging(True, ["noSuchCategory"])

    quiet = LogCapture()
    slave = open_fmu(name, log=quiet, logging_on=False)
    with pytest.raises(FMICallException):
        set_real(slave, "T", -1.0)
    assert quiet.records == []


# ---- Crasher --------------------------------------------------------------------------------------

CRASH_TIME = 0.055  # steps of 0.01 from 0: the step 0.05 -> 0.06 is the first to end after it


def crasher(open_fmu: OpenFMU, mode: int, log: LogCapture | None = None) -> tuple[FMU2Slave, float]:
    """An initialized Crasher with u = 1, stepped (h = 0.01) up to the last step before the failure."""
    slave = open_fmu(
        "Crasher",
        start={"crash_time": CRASH_TIME, "mode": mode, "u": 1.0},
        log=log,
        logging_on=log is not None,
    )
    t = 0.0
    for _ in range(5):
        slave.doStep(t, 0.01)
        t = round(t + 0.01, 12)
    assert abs(get_y(slave) - (1.0 - math.exp(-t / 0.02))) < 1e-12  # a plain lag before crash_time
    return slave, t


def assert_failure_logged(log: LogCapture, status: int, category: str) -> None:
    """The Crasher logged its failure line with the given status and category."""
    assert (status, category, f"Crasher: failing at t=0.05 (step end 0.06 > crash_time {CRASH_TIME}),") == (
        log.records[-1][0],
        log.records[-1][1],
        log.records[-1][2].split(" mode")[0],
    )


def test_crasher_discard(open_fmu: OpenFMU) -> None:
    """Mode 2: fmi2Discard, the step is not taken, lastSuccessfulTime = t, terminated = true;
    a retry with a step that ends by crash_time succeeds, and so does a rollback."""
    log = LogCapture()
    slave, t = crasher(open_fmu, 2, log)
    y = get_y(slave)
    state = slave.getFMUstate()
    with pytest.raises(FMICallException) as e:
        slave.doStep(t, 0.01)
    assert (e.value.function, e.value.status) == ("fmi2DoStep", fmi2Discard)
    assert_failure_logged(log, fmi2Discard, "logStatusDiscard")
    assert get_y(slave) == y
    assert slave.getRealStatus(fmi2LastSuccessfulTime) == t
    assert slave.getBooleanStatus(fmi2Terminated) is True
    slave.doStep(t, 0.005)  # ends at crash_time: allowed
    assert slave.getBooleanStatus(fmi2Terminated) is False
    with pytest.raises(FMICallException) as e:
        slave.doStep(t + 0.005, 0.005)
    assert e.value.status == fmi2Discard
    slave.setFMUstate(state)
    slave.freeFMUstate(state)
    assert (get_y(slave), slave.getRealStatus(fmi2LastSuccessfulTime)) == (y, t)
    slave.doStep(t, 0.002)


def test_crasher_error_then_reset(open_fmu: OpenFMU) -> None:
    """Mode 3: fmi2Error; the instance then refuses to step or roll back, but can be read and reset."""
    log = LogCapture()
    slave, t = crasher(open_fmu, 3, log)
    state = slave.getFMUstate()
    with pytest.raises(FMICallException) as e:
        slave.doStep(t, 0.01)
    assert e.value.status == fmi2Error
    assert_failure_logged(log, fmi2Error, "logStatusError")
    for call in (lambda: slave.doStep(t, 0.001), lambda: slave.setFMUstate(state)):
        with pytest.raises(FMICallException) as e:
            call()
        assert e.value.status == fmi2Error
    slave.freeFMUstate(state)
    assert not math.isnan(get_y(slave))
    slave.reset()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.doStep(0.0, 0.5)  # crash_time is back to its default 1.0


def test_crasher_fatal(open_fmu: OpenFMU) -> None:
    """Mode 4: fmi2Fatal, and every later call of the instance answers fmi2Fatal."""
    log = LogCapture()
    slave, t = crasher(open_fmu, 4, log)
    with pytest.raises(FMICallException) as e:
        slave.doStep(t, 0.01)
    assert e.value.status == fmi2Fatal
    assert_failure_logged(log, fmi2Fatal, "logStatusFatal")
    for call in (lambda: slave.getReal([slave.vr["y"]]), slave.reset, lambda: slave.doStep(t, 0.001)):
        with pytest.raises(FMICallException) as e:
            call()
        assert e.value.status == fmi2Fatal


def test_crasher_nan(open_fmu: OpenFMU) -> None:
    """Mode 5: the step returns fmi2OK but y is NaN from then on."""
    log = LogCapture()
    slave, t = crasher(open_fmu, 5, log)
    slave.doStep(t, 0.01)
    assert math.isnan(get_y(slave))
    assert_failure_logged(log, fmi2Warning, "logStatusWarning")
    slave.doStep(t + 0.01, 0.01)
    assert math.isnan(get_y(slave))


def test_crasher_silent_without_logging(open_fmu: OpenFMU) -> None:
    """With logging off the Crasher fails without calling the logger."""
    log = LogCapture()
    slave = open_fmu("Crasher", start={"crash_time": 0.0, "mode": 3}, log=log, logging_on=False)
    with pytest.raises(FMICallException):
        slave.doStep(0.0, 0.01)
    assert log.records == []


def test_crasher_discard_under_simulate_fmu(c_fmus: dict[str, Path]) -> None:
    """fmpy.simulate_fmu treats the discard + terminated as a request to stop at crash_time."""
    result = simulate_fmu(
        str(c_fmus["Crasher"]),
        stop_time=2.0,
        output_interval=0.1,
        start_values={"mode": 2, "crash_time": 1.0},
    )
    assert result["time"][-1] == pytest.approx(1.0)


CHILD = r"""
import sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

fmu, mode, unzipdir = sys.argv[1], int(sys.argv[2]), sys.argv[3]
md = read_model_description(fmu)
vr = {v.name: v.valueReference for v in md.modelVariables}
slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu, unzipdir),
                  modelIdentifier=md.coSimulation.modelIdentifier)
slave.instantiate(loggingOn=True)  # fmpy's default logger prints to stdout
slave.setupExperiment(startTime=0.0)
slave.setReal([vr["crash_time"]], [0.05])
slave.setInteger([vr["mode"]], [mode])
slave.enterInitializationMode()
slave.exitInitializationMode()
t = 0.0
for _ in range(100):
    slave.doStep(t, 0.01)
    t += 0.01
print("survived")
"""


def child_command(c_fmus: dict[str, Path], mode: int, tmp_path: Path) -> list[str]:
    """Command line of a child Python that steps the Crasher in ``mode`` past crash_time 0.05."""
    return [sys.executable, "-u", "-c", CHILD, str(c_fmus["Crasher"]), str(mode), str(tmp_path / "unzip")]


def test_crasher_segfault_kills_child(c_fmus: dict[str, Path], tmp_path: Path) -> None:
    """Mode 0, in a child process: it logs its line, then dies with SIGSEGV."""
    proc = subprocess.run(child_command(c_fmus, 0, tmp_path), capture_output=True, text=True, timeout=120)
    assert proc.returncode == -signal.SIGSEGV, proc.stderr
    assert "[FATAL] Crasher: failing at t=0.05" in proc.stdout
    assert "survived" not in proc.stdout


def test_crasher_hang_blocks_child(c_fmus: dict[str, Path], tmp_path: Path) -> None:
    """Mode 1, in a child process: it logs its line, then never returns from fmi2DoStep."""
    proc = subprocess.Popen(
        child_command(c_fmus, 1, tmp_path), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    watchdog = threading.Timer(120, proc.kill)  # never let a broken test hang the suite
    watchdog.start()
    try:
        assert proc.stdout is not None
        lines: list[str] = []
        while not lines or ("Crasher: failing at t=0.05" not in lines[-1] and lines[-1]):
            lines.append(proc.stdout.readline())  # the FMU's log, up to its failure line (or EOF)
        assert "[FATAL] Crasher: failing at t=0.05" in lines[-1], "".join(lines)
        with pytest.raises(subprocess.TimeoutExpired):
            proc.wait(timeout=1.0)
    finally:
        watchdog.cancel()
        proc.kill()
        proc.wait()
        for stream in (proc.stdout, proc.stderr):
            if stream:
                stream.close()
    assert proc.returncode == -signal.SIGKILL


# ---- HeldGain3 ---------------------------------------------------------------------------------------


def test_held_gain3_holds_its_output_in_step_mode_and_recomputes_it_in_event_mode(
    c_fmus: dict[str, Path], tmp_path: Path
) -> None:
    """y = K·u: in Initialization and Event Mode at once; in Step Mode the value of the last step (or of
    leaving Event Mode) whatever was set since, as FMI 3.0 co-simulation allows. Its FMU state holds it."""
    from fmpy import extract, read_model_description

    md = read_model_description(str(c_fmus["HeldGain3"]))
    slave = FMU3Slave(
        guid=md.guid,
        unzipDirectory=extract(str(c_fmus["HeldGain3"]), unzipdir=str(tmp_path / "held")),
        modelIdentifier="HeldGain3",
        instanceName="held",
    )
    slave.instantiate(eventModeUsed=True)
    try:
        slave.enterInitializationMode(startTime=0.0)
        slave.setFloat64([3], [2.0])  # K
        slave.setFloat64([1], [1.5])
        assert slave.getFloat64([2]) == [3.0]  # initialisation: recomputed
        slave.exitInitializationMode()  # eventModeUsed: now in Event Mode
        slave.setFloat64([1], [2.0])
        assert slave.getFloat64([2]) == [4.0]
        assert slave.updateDiscreteStates()[0] is False
        slave.enterStepMode()
        slave.setFloat64([1], [5.0])
        assert slave.getFloat64([2]) == [4.0]  # Step Mode: held
        state = slave.getFMUState()
        slave.doStep(0.0, 0.1)
        assert slave.getFloat64([2]) == [10.0]  # u = 5 held over the step
        slave.setFMUState(state)
        assert slave.getFloat64([2]) == [4.0]
        slave.freeFMUState(state)
        slave.enterEventMode()
        slave.setFloat64([1], [-1.0])
        assert slave.getFloat64([2]) == [-2.0]
        slave.updateDiscreteStates()
        slave.enterStepMode()
        slave.setFloat64([1], [7.0])
        assert slave.getFloat64([2]) == [-2.0]
    finally:
        slave.terminate()
        slave.freeInstance()
