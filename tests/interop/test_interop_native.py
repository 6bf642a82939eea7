"""The native FMUs in an SSP (``biouuv export-ssp --native``) and in another engine, OSP libcosim.

Independent reference: libcosim (libcosimpy 0.0.6, its own master in C++) runs the exported archive; our master
runs the same archive with ``--algorithm jacobi`` (libcosim's stepping). The libcosim process gets a clean
environment (no ``LD_PRELOAD``, no ``PYTHONPATH``) and an import blocker that refuses ``biouuv``, ``pythonfmu``,
numpy and scipy: an FMU that needed Python would fail there — the pythonfmu archive does, which shows the blocker
bites.
"""

from __future__ import annotations

import csv
import hashlib
import io
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from interop_helpers import LIBCOSIM_RUN, compare, finish, start_libcosim
from support import SCENARIOS, native_disagreements, run_cli

from biouuv.cosim.recorder import read_results

#: measured 2026-12-23: 6.8e-9 (on ctrl.ed[2]); the residue is time — libcosim hands the FMUs t = n·h_ns/1e9,
#: we hand them t0 + n·h (README, "The same system in OSP libcosim")
TOLERANCE = 2e-8

#: run tools/libcosim_run.py with the Python packages an FMU could need made unimportable
BLOCKED_RUN = """
import runpy, sys
BLOCKED = {"biouuv", "pythonfmu", "numpy", "scipy", "components"}
class Blocker:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ImportError(f"blocked in this test: {name}")
        return None
sys.meta_path.insert(0, Blocker())
sys.argv = sys.argv[1:]
runpy.run_path(sys.argv[0], run_name="__main__")
"""


def clean_env(home: Path) -> dict[str, str]:
    """A minimal environment: no LD_PRELOAD, no PYTHONPATH, nothing of the caller's."""
    return {"PATH": "/usr/bin:/bin", "HOME": str(home), "LANG": "C.UTF-8"}


def libcosim_blocked(ssp: Path, out: Path, record: list[str], cwd: Path) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-c", BLOCKED_RUN, str(LIBCOSIM_RUN), str(ssp), "--out", str(out)]
    cmd += ["--json", str(out.with_suffix(".json")), "--record", *record]
    return subprocess.run(cmd, cwd=cwd, env=clean_env(cwd), capture_output=True, text=True, timeout=600, check=False)


def test_export_ssp_native_carries_the_native_fmus(native_fmus: dict[str, Path], tmp_path: Path) -> None:
    """Every FMU in the archive is, byte for byte, the native twin in fmus/native/ (no Python file inside)."""
    ssp = tmp_path / "native.ssp"
    r = run_cli("export-ssp", "--native", str(SCENARIOS / "vcuuv_tracking.yaml"), "-o", str(ssp))
    assert r.returncode == 0, r.stdout + r.stderr
    with zipfile.ZipFile(ssp) as zf:
        members = [m for m in zf.namelist() if m.endswith(".fmu")]
        assert sorted(Path(m).stem for m in members) == sorted(
            ["TailTrajectory", "TailPlant", "TailHydrodynamics", "TailController"]
        )
        for member in members:
            data = zf.read(member)
            native = native_fmus[Path(member).stem].read_bytes()
            assert hashlib.sha256(data).digest() == hashlib.sha256(native).digest(), member
            with zipfile.ZipFile(zf.open(member)) as fmu:
                assert not [n for n in fmu.namelist() if n.endswith(".py")], member


def test_export_ssp_native_names_component_without_twin(native_fmus: dict[str, Path], tmp_path: Path) -> None:
    """A scenario with a component that has no native twin: exit 2, naming it, and no archive written."""
    ssp = tmp_path / "spring_pid.ssp"  # the demo's MassSpringDamper (no vehicle component: no twin)
    r = run_cli("export-ssp", "--native", str(SCENARIOS / "spring_pid.yaml"), "-o", str(ssp))
    assert r.returncode == 2, r.stdout + r.stderr
    assert "MassSpringDamper" in r.stderr and "no native twin" in r.stderr and "Traceback" not in r.stderr
    assert not ssp.exists()


@pytest.mark.parametrize(
    ("name", "stop", "signals", "bitwise"), [("vcuuv_tracking", "1", 49, True), ("nrl_depth_step", "10", 18, False)]
)
def test_libcosim_runs_native_ssp_without_python(
    name: str, stop: str, signals: int, bitwise: bool, fmu_dir: Path, native_fmus: dict[str, Path], tmp_path: Path
) -> None:
    """The scenario (shortened) exported with --native: libcosim, with no Python package importable and no
    LD_PRELOAD, runs it and agrees with our master's Jacobi run of the same archive on every recorded signal,
    and gives the same bits as libcosim running the pythonfmu archive (with its packages); the pythonfmu
    archive fails under the native run's conditions. nrl_depth_step: libcosim counts time in integer
    nanoseconds, so LinearDivePlane sees h = 0.01 s + 1 ulp: the pythonfmu FMU discretises for that h, the
    native one takes its Φ, Γ of 0.01 s (the same step to 1e-9): within issue 18's criterion, not the bits."""
    native_ssp, python_ssp = tmp_path / "native.ssp", tmp_path / "pythonfmu.ssp"
    for ssp, flags in ((native_ssp, ["--native"]), (python_ssp, [])):
        scenario = str(SCENARIOS / f"{name}.yaml")
        r = run_cli("export-ssp", *flags, scenario, "-o", str(ssp), "--stop-time", stop)
        assert r.returncode == 0, r.stdout + r.stderr
    ours = tmp_path / "ours"
    r = run_cli("run", str(native_ssp), "--algorithm", "jacobi", "--out", str(ours), "--no-plot", "--no-progress")
    assert r.returncode in (0, 1), r.stdout + r.stderr  # 1: a check whose window lies beyond the shortened stop
    header = next(csv.reader(io.StringIO((ours / "results.csv").read_text())))
    record = [c for c in header if c != "time"]
    assert len(record) == signals

    theirs = tmp_path / "libcosim.csv"
    lc = libcosim_blocked(native_ssp, theirs, record, tmp_path)
    assert lc.returncode == 0, lc.stdout[-2000:] + lc.stderr[-3000:]
    errors = compare(ours / "results.csv", theirs)
    assert sorted(errors) == sorted(record)
    worst = max(errors, key=errors.get)
    print(f"native SSP in libcosim vs our master: {len(errors)} signals, largest {errors[worst]:.3g} ({worst})")
    assert errors[worst] <= TOLERANCE, {k: v for k, v in errors.items() if v > TOLERANCE}

    python_run = tmp_path / "libcosim_pythonfmu.csv"
    finish(start_libcosim(python_ssp, python_run, record))
    a, b = read_results(theirs), read_results(python_run)
    assert sorted(a) == sorted(b)
    if bitwise:
        assert not [k for k in a if not np.array_equal(a[k], b[k])], "native and pythonfmu differ in libcosim"
    else:
        columns = sorted(k for k in a if k != "time")
        stack = lambda d: np.column_stack([d[k] for k in columns])  # noqa: E731
        assert not native_disagreements(columns, stack(b), stack(a)), "native and pythonfmu differ in libcosim"

    failed = libcosim_blocked(python_ssp, tmp_path / "py.csv", record, tmp_path)
    assert failed.returncode != 0, "the pythonfmu archive ran with its Python packages blocked"
    assert not (tmp_path / "py.csv").exists()
    assert "blocked in this test: numpy" in failed.stdout + failed.stderr  # it failed for want of Python packages


def test_sweep_native_runs_the_native_fmus(native_fmus: dict[str, Path], tmp_path: Path) -> None:
    """biouuv sweep --native: every run's summary names the native FMUs' SHA-256, and the swept parameter
    reached the native controller (the two runs end differently)."""
    import json

    out = tmp_path / "sweep"
    r = run_cli(
        "sweep", str(SCENARIOS / "vcuuv_tracking.yaml"), "--native", "--param", "ctrl.model_error=0.75:1.25",
        "--samples", "2", "--seed", "1", "--stop-time", "0.05", "--workers", "1", "--out", str(out), "--no-plot",
        "--no-progress",
    )  # fmt: skip
    assert r.returncode in (0, 1), r.stdout + r.stderr  # 1: the mean-thrust check (from 3 s) has no sample
    assert "0 failed" in r.stdout, r.stdout
    digests = {name: hashlib.sha256(path.read_bytes()).hexdigest() for name, path in native_fmus.items()}
    fmu_of = {"traj": "TailTrajectory", "plant": "TailPlant", "hydro": "TailHydrodynamics", "ctrl": "TailController"}
    last_rows = []
    for run in sorted((out / "runs").iterdir()):
        summary = json.loads((run / "summary.json").read_text())
        assert summary["sha256"]["fmus"] == {inst: digests[name] for inst, name in fmu_of.items()}
        last_rows.append((run / "results.csv").read_text().splitlines()[-1])
    assert len(last_rows) == 2 and last_rows[0] != last_rows[1]
    assert json.loads((out / "sweep.json").read_text())["native"] is True
