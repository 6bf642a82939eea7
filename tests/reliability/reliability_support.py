"""Helpers of the reliability tests: run a scenario as a user does, read what is on disk, craft FMUs."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
from support import ROOT

from biouuv.cosim.recorder import read_results

FMUS = ROOT / "fmus"


def cli(*args: str, timeout: float = 60, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    """``biouuv ARGS`` in a subprocess (a crashing or hanging FMU never runs in the pytest process)."""
    return subprocess.run(
        [sys.executable, "-m", "biouuv", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def run_scenario_text(tmp_path: Path, text: str, *extra: str, timeout: float = 60) -> tuple:
    """Write ``text`` as a scenario and ``biouuv run`` it; returns (completed process, output folder)."""
    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    out = tmp_path / "out"
    result = cli(
        "run", str(path), "--out", str(out), "--no-plot", "--no-progress", "--no-build", *extra, timeout=timeout
    )
    return result, out


def summary_of(out: Path) -> dict:
    return json.loads((out / "summary.json").read_text())


def assert_rows_until(out: Path, t_last: float, step: float, start: float = 0.0) -> dict:
    """results.csv holds exactly the rows t = start, start + h, …, t_last — every communication point up
    to the last good one and nothing after — each complete (no half-written line)."""
    raw = (out / "results.csv").read_text()
    assert raw.endswith("\n"), "the last row is incomplete"
    lines = raw.splitlines()
    width = len(lines[0].split(","))
    assert all(len(line.split(",")) == width for line in lines), "a row has the wrong number of columns"
    data = read_results(out / "results.csv")
    t = data["time"]
    n = round((t_last - start) / step)
    assert len(t) == n + 1, f"expected {n + 1} rows up to t = {t_last}, found {len(t)} (last t = {t[-1]})"
    assert np.allclose(t, start + step * np.arange(n + 1), rtol=0, atol=1e-9)
    summary = summary_of(out)
    assert summary["rows"] == n + 1
    assert abs(summary["time_reached"] - t_last) < 1e-9
    return data


def assert_clean_error(result: subprocess.CompletedProcess, code: int, *needles: str) -> None:
    """Exit ``code``, no traceback of the master, an ``error:`` paragraph naming every needle."""
    assert result.returncode == code, f"exit {result.returncode}\nstdout:\n{result.stdout}\nstderr:\n{result.stderr}"
    for stream in (result.stderr, result.stdout):  # the master's own traceback (an FMU's log may quote one)
        assert not any(line.startswith("Traceback") for line in stream.splitlines()), stream
    assert "internal error" not in result.stderr
    assert "error: " in result.stderr
    for needle in needles:
        assert needle in result.stderr, f"{needle!r} not in stderr:\n{result.stderr}"


def assert_refused(code: int, err: str, *needles: str) -> None:
    """An in-process ``main()`` ended with exit 2 and one clean ``error:`` paragraph naming every needle."""
    assert code == 2, err
    assert "Traceback" not in err and "internal error" not in err, err
    assert err.startswith("error: "), err
    for needle in needles:
        assert needle in err, f"{needle!r} not in {err!r}"


def edit_model_description(source: Path, target: Path, edit) -> Path:
    """Copy an FMU with ``edit(xml_text) -> xml_text`` applied to its modelDescription.xml (the binary is
    untouched): a stand-in for third-party FMUs that declare other things."""
    with zipfile.ZipFile(source) as src, zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            data = src.read(info.filename)
            if info.filename == "modelDescription.xml":
                new = edit(data.decode("utf-8"))
                assert new != data.decode("utf-8"), "the edit changed nothing"
                data = new.encode("utf-8")
            dst.writestr(info, data)
    return target


def without_input_start(source: Path, target: Path, variable: str) -> Path:
    """The FMU with the start value of input ``variable`` removed (illegal in FMI 2.0, seen in the wild)."""

    def edit(xml: str) -> str:
        pattern = re.compile(rf'(<ScalarVariable name="{re.escape(variable)}"[^>]*>\s*<Real[^>]*?)\s+start="[^"]*"')
        new, n = pattern.subn(r"\g<1>", xml)
        assert n == 1
        return new

    return edit_model_description(source, target, edit)


RAW_PYTHONFMU_SOURCE = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class RawRaiser(Fmi2Slave):
    """A bare pythonfmu FMU (not our base class): do_step raises from fail_time on, which pythonfmu
    turns into fmi2Fatal. It cannot get or set its state."""

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.fail_time = 0.5
        self.y = 0.0
        self.register_variable(
            Real("fail_time", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed)
        )
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        if current_time + step_size > self.fail_time + 1e-12:
            raise RuntimeError(f"raw pythonfmu exception at t={current_time + step_size:g}")
        self.y = current_time + step_size
        return True
'''


def build_raw_pythonfmu(folder: Path) -> Path:
    """Build ``RawRaiser.fmu`` (a plain pythonfmu FMU) into ``folder``."""
    from pythonfmu.builder import FmuBuilder

    folder.mkdir(parents=True, exist_ok=True)
    script = folder / "RawRaiser.py"
    script.write_text(RAW_PYTHONFMU_SOURCE)
    return Path(FmuBuilder.build_FMU(script, dest=folder))
