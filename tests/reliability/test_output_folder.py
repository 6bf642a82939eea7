"""What a run writes, and where: nothing outside ``--out``, one run per folder, whole rows on a full disk.

Issue 14 defects 1 (a plot file outside ``--out``), 2 (a full disk, a read-only ``--out``), 5 (two runs on
one folder), 13 (``file: noext``; the results line after an initialisation failure).
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from reliability_support import assert_clean_error, cli, edit_model_description, summary_of
from support import ROOT

from biouuv.cli import main

SCENARIO = """\
name: demo
experiment: {start: 0.0, stop: STOP, step: 0.001}
components:
  plant: {fmu: MassSpringDamper, parameters: {m: 1.0, k: 4.0}}
  ctrl:  {fmu: PidController, parameters: {kp: 20.0}}
connections:
  - plant.x -> ctrl.y
  - ctrl.u -> plant.F
record: [plant.x, plant.v, ctrl.u, ctrl.setpoint]
checks:
  - {name: small, signal: plant.x, max_abs: 1.0}
"""


def _scenario(tmp_path: Path, stop: float = 0.1, extra: str = "") -> Path:
    path = tmp_path / "demo.yaml"
    path.write_text(SCENARIO.replace("STOP", str(stop)) + extra)
    return path


def _whole_rows(results: Path) -> int:
    """The number of data rows, asserting that each is whole (the file ends in a newline, every row has
    every column, every field is a number)."""
    raw = results.read_text()
    assert raw.endswith("\n"), f"the last row is torn: {raw[-40:]!r}"
    lines = raw.splitlines()
    width = len(lines[0].split(","))
    for line in lines[1:]:
        fields = line.split(",")
        assert len(fields) == width, f"a torn row: {line!r}"
        [float(f) for f in fields]
    return len(lines) - 1


# ---- defect 1: nothing written outside --out ------------------------------------------------------------
@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("../../../victim.pdf", "must be a plain file name"),
        ("/tmp/victim.png", "must be a plain file name"),
        ("sub/x.png", "must be a plain file name"),
        ("..", "must be a plain file name"),
        (".hidden.png", "must be a plain file name"),
        ("noext", "must end in one of .png, .pdf, .svg"),  # defect 13: was listed as plots/noext, written noext.png
        ("x.exe", "must end in one of"),
    ],
)
def test_plot_file_names_are_refused_at_load(name, expected, fmu_dir, tmp_path, capsys):
    victim = tmp_path.parent / "victim.pdf"
    path = _scenario(tmp_path, extra=f"plots:\n  - {{title: T, signals: [plant.x], file: {json.dumps(name)}}}\n")
    code = main(["run", str(path), "--out", str(tmp_path / "a" / "b" / "out"), "--no-build", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "demo.yaml:13: plots[0].file:" in err and expected in err, err
    assert not victim.exists()
    assert not (tmp_path / "a").exists()


def test_a_symbolic_link_out_of_the_folder_is_not_followed(fmu_dir, tmp_path, capsys):
    """An existing ``results.csv`` or ``plots`` that links outside ``--out`` is refused, not written through."""
    out = tmp_path / "out"
    out.mkdir()
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me")
    (out / "results.csv").symlink_to(victim)
    code = main(["run", str(_scenario(tmp_path)), "--out", str(out), "--no-build", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "lies outside the results folder" in err, err
    assert victim.read_text() == "keep me"
    (out / "results.csv").unlink()
    (out / "plots").symlink_to(tmp_path)
    code = main(["run", str(_scenario(tmp_path)), "--out", str(out), "--no-build", "--no-progress"])
    assert code == 0
    assert "plotting failed" in json.dumps(summary_of(out)["warnings"])
    assert not list(tmp_path.glob("*.png"))


def test_plots_are_written_where_they_are_listed(fmu_dir, tmp_path):
    path = _scenario(tmp_path, extra="plots:\n  - {title: T, signals: [plant.x], file: mine.svg}\n")
    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out), "--no-build", "--no-progress"]) == 0
    listed = summary_of(out)["plots"]
    assert str(out / "plots" / "mine.svg") in listed
    assert all(Path(p).is_file() for p in listed)


# ---- defect 5: one run per output folder ---------------------------------------------------------------
def _blocking_scenario(tmp_path: Path) -> Path:
    """The demo with a component whose step blocks from t = 0.05 s until the run is signalled or killed
    (FaultInjector ``hang``): a run that cannot end by itself, however fast the master steps."""
    ctrl = "  ctrl:  {fmu: PidController, parameters: {kp: 20.0}}\n"
    block = "  block: {fmu: FaultInjector, parameters: {fault: hang, fail_time: 0.05}, start: {u: 1.0}}\n"
    assert ctrl in SCENARIO
    path = tmp_path / "blocking.yaml"
    path.write_text(SCENARIO.replace("STOP", "1.0").replace(ctrl, ctrl + block))
    return path


def _start_blocked_run(path: Path, out: Path) -> subprocess.Popen:
    """``biouuv run`` in the background, returned once it has begun writing ``out/results.csv``."""
    run = subprocess.Popen(
        [sys.executable, "-m", "biouuv", "run", str(path), "--out", str(out), "--no-plot", "--no-build"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while not (out / "results.csv").exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    return run


def test_a_second_run_on_a_locked_folder_is_refused(fmu_dir, tmp_path):
    """A run holds its folder until it ends: a second run on it is refused naming the first's pid (exit 2),
    and leaves the first run's results and summary alone; once the first run is gone the folder is free.
    The first run blocks inside a step, so it is certainly still going when the second one starts."""
    out = tmp_path / "out"
    first = _start_blocked_run(_blocking_scenario(tmp_path), out)
    try:
        second = cli("run", str(_scenario(tmp_path)), "--out", str(out), "--no-plot", "--no-build", "--no-progress")
        assert_clean_error(second, 2, "is in use by another run", f"pid {first.pid}")
        assert first.poll() is None, first.communicate()
    finally:
        first.send_signal(signal.SIGINT)
        _, stderr = first.communicate(timeout=60)
    assert first.returncode == 130, stderr  # interrupted inside the blocked step
    summary = summary_of(out)
    assert summary["status"] == "interrupted"  # the first run's own outcome, untouched by the second
    rows = _whole_rows(out / "results.csv")
    assert rows == summary["rows"]
    assert (out / "results.csv").read_bytes().count(b"\0") == 0
    # the lock went with the first run: the folder is free again
    again = cli("run", str(_scenario(tmp_path)), "--out", str(out), "--no-plot", "--no-build", "--no-progress")
    assert again.returncode == 0, again.stderr


def test_the_lock_of_a_killed_run_does_not_block(fmu_dir, tmp_path):
    """A run killed (SIGKILL: no clean-up at all) while it holds its folder does not lock it for good."""
    out = tmp_path / "out"
    first = _start_blocked_run(_blocking_scenario(tmp_path), out)
    assert first.poll() is None, first.communicate()
    first.kill()
    first.communicate()
    assert first.returncode == -signal.SIGKILL  # killed while holding the folder, not ended by itself
    again = cli("run", str(_scenario(tmp_path)), "--out", str(out), "--no-plot", "--no-build", "--no-progress")
    assert again.returncode == 0, again.stderr


# ---- defect 2: full disk, read-only folder ---------------------------------------------------------------
@contextlib.contextmanager
def _tmpfs(where: Path, size: str, *options: str):
    """A small tmpfs at ``where`` (needs root); skips the test where it cannot be mounted."""
    where.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a tmpfs needs root")
    mounted = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", ",".join([f"size={size}", *options]), "tmpfs", str(where)],
        capture_output=True,
        check=False,
    )
    if mounted.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {mounted.stderr.decode().strip()}")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], check=False)


def test_a_disk_that_fills_while_stepping(fmu_dir, tmp_path):
    """A 24 kB tmpfs as ``--out``: exit 3, every row whole, the summary honest (status error, rows on disk,
    the time of the last row), no temporary file left (it was exit 4 with a torn row and a stale summary)."""
    with _tmpfs(tmp_path / "disk", "24k") as disk:
        out = disk / "out"
        result = cli("run", str(_scenario(tmp_path, stop=5.0)), "--out", str(out), "--no-build", "--no-progress")
        assert_clean_error(result, 3, "No space left on device", "the rows written before are kept whole")
        summary = summary_of(out)
        rows = _whole_rows(out / "results.csv")
        assert 0 < rows < 5001
        assert summary["status"] == "error" and summary["failure"]["status"] == "write"
        assert summary["rows"] == rows
        last = float((out / "results.csv").read_text().splitlines()[-1].split(",")[0])
        assert summary["time_reached"] == last == summary["failure"]["time"]
        assert not [p.name for p in out.iterdir() if p.name.endswith((".tmp", ".partial"))]


def test_a_read_only_output_folder(fmu_dir, tmp_path):
    with _tmpfs(tmp_path / "ro", "1m", "ro") as ro:
        result = cli("run", str(_scenario(tmp_path)), "--out", str(ro), "--no-build", "--no-progress")
        assert_clean_error(result, 2, "cannot write in the results folder", "Read-only file system")


def test_a_disk_too_small_for_the_summary_reserve(fmu_dir, tmp_path):
    with _tmpfs(tmp_path / "disk", "4k") as disk:
        result = cli("run", str(_scenario(tmp_path)), "--out", str(disk), "--no-build", "--no-progress")
        assert_clean_error(result, 2, "No space left on device", "kB free")


class _FillingDisk:
    """``os`` for the recorder, whose ``write`` accepts ``capacity`` bytes in all and then fails like a full
    disk, after writing part of the buffer it was given (as a real disk does)."""

    def __init__(self, capacity: int):
        self.left = capacity

    def write(self, fd: int, data) -> int:
        if self.left <= 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        n = os.write(fd, bytes(data[: self.left]))
        self.left -= n
        return n

    def __getattr__(self, name: str):
        return getattr(os, name)


def test_a_write_that_fails_part_way_leaves_whole_rows(fmu_dir, tmp_path, capsys, monkeypatch):
    """The same without a tmpfs: the recorder's writes fail part way through a row after 1000 bytes."""
    import biouuv.cosim.recorder as recorder

    monkeypatch.setattr(recorder, "os", _FillingDisk(1000))
    out = tmp_path / "out"
    code = main(["run", str(_scenario(tmp_path)), "--out", str(out), "--no-build", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 3, err
    rows = _whole_rows(out / "results.csv")
    assert (out / "results.csv").stat().st_size <= 1000
    summary = summary_of(out)
    assert summary["rows"] == rows and summary["failure"]["status"] == "write"


def test_no_results_line_for_files_that_do_not_exist(crasher, tmp_path, capsys):
    """Defect 13: after an initialisation failure, only the summary is named (there is no results.csv). The
    Crasher refuses T <= 0 in fmi2SetReal once its declared minimum is removed."""
    lax = edit_model_description(crasher, tmp_path / "Lax.fmu", lambda xml: xml.replace(' min="1e-9"', ""))
    path = tmp_path / "init.yaml"
    path.write_text(
        f"name: m\nexperiment: {{stop: 1, step: 0.1}}\ncomponents:\n  c: {{fmu: {lax}, parameters: {{T: 0.0}}}}\n"
    )
    out = tmp_path / "out"
    code = main(["run", str(path), "--out", str(out), "--no-build", "--no-progress"])
    captured = capsys.readouterr()
    assert code == 2, captured.err
    assert "initialisation failed" in captured.err
    assert "results.csv" not in captured.out and not (out / "results.csv").exists()
    assert f"summary: {out / 'summary.json'}" in captured.out


def test_a_fifo_in_the_output_folder_does_not_block_the_run(fmu_dir, tmp_path, capsys):
    """Found in the adversarial pass: a FIFO named results.csv made the run block in open() forever."""
    out = tmp_path / "out"
    out.mkdir()
    os.mkfifo(out / "results.csv")
    code = main(["run", str(_scenario(tmp_path)), "--out", str(out), "--no-build", "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "exists and is not a regular file" in err, err
