"""Interrupted runs (SIGINT/SIGTERM while a long run goes) and the atomic summary.

The signalled runs are subprocesses: results.csv must be complete up to the last recorded step (no
half-written row, every communication point up to the one the summary reports), the summary must say
``interrupted``, and the exit code must be 130 / 143. A run whose main thread is stuck inside an FMU
(hang without a timeout) must still answer the signal, within the grace time.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from reliability_support import assert_rows_until, summary_of
from support import ROOT

from biouuv.cosim.engine import RunOptions, Simulation, write_json_atomic
from biouuv.scenario import load_scenario

LONG = """\
name: long
experiment: {start: 0.0, stop: 100000.0, step: 0.001}
components:
  plant: {fmu: MassSpringDamper, parameters: {x0: 0.1}}
  ctrl:  {fmu: PidController, parameters: {kp: 20.0}}
connections:
  - plant.x -> ctrl.y
  - ctrl.u -> plant.F
"""

HANG = """\
name: hang
experiment: {start: 0.0, stop: 1.0, step: 0.01}
components:
  plant: {fmu: MassSpringDamper, parameters: {x0: 0.1}}
  f: {fmu: FaultInjector, parameters: {fault: hang, fail_time: 0.5}, start: {u: 1.0}}
"""


def _start(tmp_path: Path, text: str) -> tuple[subprocess.Popen, Path]:
    path = tmp_path / "s.yaml"
    path.write_text(text)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "biouuv", "run", str(path), "--out", str(out), "--no-plot", "--no-build"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return proc, out


def _wait_for_rows(proc: subprocess.Popen, out: Path, rows: int, limit: float = 120.0) -> None:
    """Until results.csv has more than ``rows`` lines on disk (the run is well into stepping)."""
    deadline = time.monotonic() + limit
    csv = out / "results.csv"
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        if csv.exists() and csv.read_bytes().count(b"\n") > rows:
            return
        time.sleep(0.05)
    proc.kill()
    pytest.fail("the run did not get going")


@pytest.mark.parametrize(("signum", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_during_a_long_run(signum, code, fmu_dir, tmp_path):
    proc, out = _start(tmp_path, LONG)
    _wait_for_rows(proc, out, 1500)  # beyond the first 512-row block
    proc.send_signal(signum)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr
    summary = summary_of(out)
    name = signal.Signals(signum).name
    assert summary["status"] == "interrupted" and f"interrupted by {name}" in summary["error"]
    assert f"error: interrupted by {name}" in stderr
    reached = summary["time_reached"]
    assert reached > 1.0 and summary["steps"] == round(reached / 0.001)
    assert_rows_until(out, reached, 0.001)  # complete up to the last recorded step


def test_signal_while_an_fmu_hangs_is_answered(fmu_dir, tmp_path):
    """No timeout: the main thread is stuck inside the FMU's do_step for good. The watchdog sees the
    signal, waits the grace time, saves results and summary, and exits 143."""
    proc, out = _start(tmp_path, HANG)
    deadline = time.monotonic() + 30
    while not (out / "results.csv").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)  # well inside the hang at t = 0.49 s
    sent = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=120)
    assert time.monotonic() - sent < 10
    assert proc.returncode == 143, stderr
    summary = summary_of(out)
    assert summary["status"] == "interrupted"
    assert "inside an FMU call that did not return" in summary["error"]
    assert "at t = 0.49 s" in summary["error"]
    assert_rows_until(out, 0.49, 0.01)


@pytest.mark.parametrize(("signum", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_while_an_isolated_fmu_hangs(signum, code, fmu_dir, tmp_path):
    """Issue 14 defect 7: the same with the hanging component isolated. The watchdog writes the summary
    (interrupted) and kills the worker; the main thread, woken by the dead worker, must not overwrite it
    with 'crashed … killed by SIGKILL … the master is unharmed'."""
    proc, out = _start(tmp_path, HANG.replace("fail_time: 0.5}", "fail_time: 0.5}, isolate: true"))
    deadline = time.monotonic() + 30
    while not (out / "results.csv").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.5)  # well inside the hang at t = 0.49 s
    proc.send_signal(signum)
    _, stderr = proc.communicate(timeout=30)
    assert proc.returncode == code, stderr
    summary = summary_of(out)
    assert summary["status"] == "interrupted", summary
    assert summary["failure"] is None
    assert "SIGKILL" not in json.dumps(summary)
    assert "interrupted by" in stderr
    assert_rows_until(out, 0.49, 0.01)


def test_a_reader_never_sees_a_half_written_summary(fmu_dir, tmp_path):
    """The run rewrites summary.json (status "running") at every progress tick here; a reader polling it
    all along only ever parses complete JSON."""
    path = tmp_path / "s.yaml"
    path.write_text(LONG.replace("stop: 100000.0", "stop: 3.0"))
    sim = Simulation(
        load_scenario(path),
        RunOptions(out_dir=tmp_path / "out", plot=False, progress=False, status_interval=0.0),
    )
    sim.prepare()
    summary_path = tmp_path / "out" / "summary.json"
    runner = threading.Thread(target=sim.run)
    runner.start()
    reads, statuses = 0, set()
    while runner.is_alive():
        try:
            text = summary_path.read_text()
        except FileNotFoundError:
            continue
        data = json.loads(text)  # never a partial file
        statuses.add(data["status"])
        reads += 1
    runner.join()
    statuses.add(json.loads(summary_path.read_text())["status"])
    assert reads > 20
    assert "running" in statuses and "ok" in statuses
    assert not list(summary_path.parent.glob(".summary.json.*.tmp"))  # no temporary file left


def test_atomic_json_under_a_concurrent_reader(tmp_path):
    path = tmp_path / "summary.json"
    big = {"rows": list(range(20000))}  # ~0.2 MB: many write() calls per file
    stop = threading.Event()

    def writer():
        for i in range(30):
            write_json_atomic(path, {**big, "i": i})
        stop.set()

    thread = threading.Thread(target=writer)
    thread.start()
    seen = 0
    while not stop.is_set():
        if path.exists():
            assert len(json.loads(path.read_text())["rows"]) == 20000
            seen += 1
    thread.join()
    assert seen > 0 and json.loads(path.read_text())["i"] == 29


def _workers_of(master_pid: int) -> list[int]:
    """Worker processes (``python -m biouuv.cosim.worker FD MASTER_PID``) started by ``master_pid``."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            argv = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if b"biouuv.cosim.worker" in argv and str(master_pid).encode() in argv:
            found.append(int(entry.name))
    return found


def _wait_until(condition, limit: float = 10.0) -> bool:
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline:
        if condition():
            return True
        time.sleep(0.05)
    return False


ISOLATED = LONG.replace("parameters: {kp: 20.0}}", "parameters: {kp: 20.0}, isolate: true}")


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_sigint_with_an_isolated_component_ends_the_worker_too(fmu_dir, tmp_path):
    """Ctrl-C reaches the whole process group: the worker ignores it, the master finishes in order
    (interrupted, exit 130) and shuts the worker down."""
    proc, out = _start(tmp_path, ISOLATED)
    _wait_for_rows(proc, out, 600)
    assert _workers_of(proc.pid)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    summary = summary_of(out)
    assert summary["status"] == "interrupted" and summary["failure"] is None
    assert_rows_until(out, summary["time_reached"], 0.001)
    assert _wait_until(lambda: not _workers_of(proc.pid))


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_a_killed_master_takes_its_workers_along(fmu_dir, tmp_path):
    proc, out = _start(tmp_path, ISOLATED)
    _wait_for_rows(proc, out, 1)  # stepping has begun
    workers = _workers_of(proc.pid)
    assert workers
    proc.kill()  # SIGKILL: no handler runs in the master
    proc.communicate(timeout=120)
    assert _wait_until(lambda: not any(Path(f"/proc/{pid}").exists() for pid in workers))
