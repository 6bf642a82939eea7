"""Parameter sweeps on Dask distributed (``biouuv sweep``): grids and Monte Carlo runs of one scenario.

- **Grid**: ``--param INSTANCE.VAR=LO:HI:N`` takes N evenly spaced values from LO to HI (both included); the
  runs are the Cartesian product of all ``--param`` ranges, in the order the options are given (the last
  one varies fastest).
- **Monte Carlo**: with ``--samples N --seed S`` each run draws every parameter independently and uniformly
  from [LO, HI] (``:N`` may be left out), from ``numpy.random.default_rng(S)``: the same seed gives the same
  runs. LO and HI written as integers (``noise.seed=0:99``) draw integers, both ends included.

Every run is one ``python -m biouuv run SCENARIO --set INSTANCE.VAR=VALUE ...`` subprocess started from a
Dask task, so a run whose FMU crashes (segfault, abort, hang until ``--timeout``) is marked ``failed`` and
the sweep goes on. The tasks go to a local ``dask.distributed`` cluster by default — ``--workers`` worker
processes of one thread each, every server bound to 127.0.0.1 and no dashboard — or to the cluster whose
scheduler ``--scheduler ADDRESS`` names (its workers need biouuv installed and must see the scenario, its
FMUs and the output folder at the same paths: a shared file system).

Output in ``--out DIR``: ``runs/run_NNNN/`` (each run's ``results.csv`` and ``summary.json``),
``sweep.csv`` (one row per run: run number, parameter values, exit code, status, wall time, each check's
verdict and value, steps, simulated time reached, init/stepping seconds, error), ``sweep.json`` (the
sweep's definition and counts) and ``sweep.png`` (each check's value against the first parameter, pass/fail
coloured, failed runs marked).
"""

from __future__ import annotations

import csv
import itertools
import json
import math
import os
import re
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from biouuv.scalars import NumberError, number_problem, parse_number

_PARAM = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*\.[^=\s]+)\s*=\s*([^:]+):([^:]+)(?::([^:]+))?\s*$")


class SweepError(ValueError):
    """A bad sweep definition (exit 2)."""


@dataclass(frozen=True)
class ParamRange:
    """``INSTANCE.VAR=LO:HI[:N]``."""

    target: str
    lo: float
    hi: float
    n: int | None
    integer: bool = False

    def grid(self) -> list[float | int]:
        if self.n is None:
            raise SweepError(f"--param {self.target}: a grid needs the number of values, LO:HI:N")
        values = [self.lo] if self.n == 1 else [self.lo + (self.hi - self.lo) * i / (self.n - 1) for i in range(self.n)]
        if self.integer:
            return list(dict.fromkeys(round(v) for v in values))
        return [float(v) for v in values]


def parse_param(text: str) -> ParamRange:
    """Parse ``INSTANCE.VAR=LO:HI[:N]`` (raises :class:`SweepError` with what is wrong)."""
    m = _PARAM.match(text)
    if not m:
        raise SweepError(f"--param expects INSTANCE.VAR=LO:HI:N (or LO:HI with --samples), found '{text}'")
    target, lo_text, hi_text, n_text = m.groups()
    try:  # the scenario loader's number rules (biouuv.scalars)
        lo_value, hi_value = parse_number(lo_text.strip()), parse_number(hi_text.strip())
    except NumberError as exc:
        raise SweepError(f"--param {target}: {exc}") from None
    if lo_value is None or hi_value is None:
        raise SweepError(f"--param {target}: LO and HI must be numbers, found '{lo_text}:{hi_text}'")
    if number_problem(lo_value) or number_problem(hi_value) or hi_value < lo_value:
        raise SweepError(f"--param {target}: need finite LO ≤ HI, found {lo_text}:{hi_text}")
    n = None
    if n_text is not None:
        try:
            n = int(n_text)
        except ValueError:
            raise SweepError(f"--param {target}: N must be a whole number, found '{n_text}'") from None
        if n < 1:
            raise SweepError(f"--param {target}: N must be at least 1, found {n}")
    integer = isinstance(lo_value, int) and isinstance(hi_value, int)
    return ParamRange(target, float(lo_value), float(hi_value), n, integer)


def grid_runs(params: Sequence[ParamRange]) -> list[dict[str, float | int]]:
    """The Cartesian product of the ranges (last parameter fastest)."""
    if not params:
        raise SweepError("a sweep needs at least one --param")
    targets = [p.target for p in params]
    if len(set(targets)) != len(targets):
        raise SweepError(f"--param names a variable twice: {targets}")
    return [dict(zip(targets, combo, strict=True)) for combo in itertools.product(*(p.grid() for p in params))]


def monte_carlo_runs(params: Sequence[ParamRange], samples: int, seed: int | None) -> list[dict[str, float | int]]:
    """``samples`` runs, each parameter uniform in [LO, HI] (integers: both ends included), seeded."""
    import numpy as np

    if not params:
        raise SweepError("a sweep needs at least one --param")
    if samples < 1:
        raise SweepError(f"--samples must be at least 1, found {samples}")
    targets = [p.target for p in params]
    if len(set(targets)) != len(targets):
        raise SweepError(f"--param names a variable twice: {targets}")
    rng = np.random.default_rng(seed)
    draws = []
    for p in params:
        if p.integer:
            draws.append([int(v) for v in rng.integers(int(p.lo), int(p.hi), size=samples, endpoint=True)])
        else:
            draws.append([float(v) for v in rng.uniform(p.lo, p.hi, size=samples)])
    return [{t: draws[j][i] for j, t in enumerate(targets)} for i in range(samples)]


def _value_text(value: float | int) -> str:
    return str(value) if isinstance(value, int) else repr(float(value))


# ---- one run (executed on a Dask worker) -------------------------------------------------------------
def run_one(task: dict[str, Any]) -> dict[str, Any]:
    """Run one scenario in a subprocess; never raises (a crash or timeout is a ``failed`` row)."""
    out = Path(task["out"])
    out.mkdir(parents=True, exist_ok=True)
    cmd = [
        task.get("python") or sys.executable,
        "-m",
        "biouuv",
        "run",
        task["scenario"],
        "--out",
        str(out),
        "--no-plot",
        "--no-progress",
    ]
    cmd += task.get("extra_args", [])  # the user's fixed --set first: the swept values win
    for target, value in task["values"].items():
        cmd += ["--set", f"{target}={_value_text(value)}"]
    started = time.perf_counter()
    row: dict[str, Any] = {"run": task["run"], "values": task["values"], "out": str(out)}
    cwd = task.get("cwd")
    try:
        proc = subprocess.run(
            cmd,
            capture_output=True,
            text=True,
            timeout=task.get("timeout"),
            check=False,
            cwd=cwd if cwd and Path(cwd).is_dir() else None,  # a remote worker may not have our folder
            env={**os.environ, **task.get("env", {})},
        )
        row["exit_code"] = proc.returncode
        tail = (proc.stderr or "").strip().splitlines()[-6:]
        row["stderr"] = "\n".join(tail)
    except subprocess.TimeoutExpired:
        row["exit_code"] = None
        row["stderr"] = f"timed out after {task.get('timeout')} s (killed)"
    except OSError as exc:  # the worker cannot start Python at all
        row["exit_code"] = None
        row["stderr"] = f"could not start the run: {exc}"
    row["wall_s"] = time.perf_counter() - started
    summary_path = out / "summary.json"
    summary = None
    if summary_path.is_file():
        try:
            summary = json.loads(summary_path.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError):
            summary = None
    code = row["exit_code"]
    if code == 0:
        status = "ok"
    elif code == 1:
        status = "check_failed"
    else:
        status = "failed"
    row["status"] = status
    if summary is not None and code in (0, 1, 2, 3):
        row["summary_status"] = summary.get("status")
        row["steps"] = summary.get("steps")
        row["time_reached"] = summary.get("time_reached")
        row["init_s"] = summary.get("timing", {}).get("init_s")
        row["step_s"] = summary.get("timing", {}).get("step_s")
        row["checks"] = summary.get("checks", [])
        row["error"] = summary.get("error")
    else:
        row["checks"] = []
        if code is None:
            row["error"] = row["stderr"]
        elif code < 0:
            row["error"] = f"the run crashed (signal {-code}); {row['stderr']}".strip()
        else:
            row["error"] = row["stderr"] or f"exit code {code}"
    return row


# ---- the sweep -----------------------------------------------------------------------------------------
@dataclass
class SweepResult:
    rows: list[dict[str, Any]]
    table: Path
    plot: Path | None
    wall_s: float
    scheduler: str
    counts: dict[str, int] = field(default_factory=dict)


def local_cluster(workers: int) -> Any:
    """A local dask.distributed cluster: ``workers`` processes of one thread, every server bound to 127.0.0.1
    on a free port, no dashboard. (Scheduler and workers still run a small HTTP server for health and metrics
    routes; it listens on 127.0.0.1 too.)"""
    import logging

    from dask.distributed import LocalCluster

    return LocalCluster(
        n_workers=workers,
        silence_logs=logging.CRITICAL,  # workers' shutdown chatter; failed runs are reported in the table
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        scheduler_port=0,
        dashboard_address=None,
        worker_dashboard_address=None,
        scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
    )


def run_sweep(
    scenario: Path | str,
    runs: list[dict[str, float | int]],
    out_dir: Path | str,
    scheduler: str | None = None,
    workers: int = 2,
    extra_args: Sequence[str] = (),
    timeout: float | None = None,
    progress: bool | None = None,
    plot: bool = True,
    definition: dict | None = None,
    log: Callable[[str], None] | None = None,
) -> SweepResult:
    """Run ``runs`` (each a dict of ``INSTANCE.VAR`` → value) of ``scenario`` on Dask; write the table/plot."""
    from dask.distributed import Client

    scenario = Path(scenario).resolve()
    out_dir = Path(out_dir).resolve()
    (out_dir / "runs").mkdir(parents=True, exist_ok=True)
    width = max(4, len(str(len(runs) - 1)))
    tasks = [
        {
            "run": i,
            "scenario": str(scenario),
            "values": values,
            "out": str(out_dir / "runs" / f"run_{i:0{width}d}"),
            "extra_args": list(extra_args),
            "timeout": timeout,
            "cwd": str(Path.cwd()),
        }
        for i, values in enumerate(runs)
    ]
    say = log or (lambda m: print(m, file=sys.stderr))
    started = time.perf_counter()
    cluster = None
    if scheduler is None:
        cluster = local_cluster(workers)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    address = client.scheduler.address
    try:
        say(
            f"sweep: {len(tasks)} run(s) on {address} "
            f"({'local cluster, ' + str(workers) + ' worker(s)' if cluster is not None else 'user cluster'})"
        )
        rows = _collect(client, tasks, progress)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    wall = time.perf_counter() - started
    rows.sort(key=lambda r: r["run"])
    table = write_table(rows, out_dir / "sweep.csv", list(runs[0]) if runs else [])
    counts = {s: sum(r["status"] == s for r in rows) for s in ("ok", "check_failed", "failed")}
    info = {
        "scenario": str(scenario),
        "runs": len(rows),
        "counts": counts,
        "wall_s": wall,
        "scheduler": address,
        **(definition or {}),
    }
    (out_dir / "sweep.json").write_text(json.dumps(info, indent=2) + "\n", encoding="utf-8")
    png = None
    if plot and rows:
        try:
            png = plot_sweep(rows, list(runs[0]), out_dir / "sweep.png", scenario.stem)
        except Exception as exc:  # a plot is a convenience: never fail the sweep for it
            say(f"sweep: plotting failed: {exc}")
    return SweepResult(rows, table, png, wall, address, counts)


def _collect(client: Any, tasks: list[dict[str, Any]], progress: bool | None) -> list[dict[str, Any]]:
    """Submit every task and gather the rows as they complete (a task whose worker died is a failed run)."""
    from dask.distributed import as_completed

    futures = [
        client.submit(run_one, t, key=f"biouuv-run-{i}-{os.getpid()}-{time.time_ns()}", pure=False)
        for i, t in enumerate(tasks)
    ]
    rows: list[dict[str, Any]] = []
    bar = _progress(len(futures), progress)
    for future in as_completed(futures):
        try:
            row = future.result()
        except Exception as exc:  # a worker died under the task: the run failed, the sweep goes on
            task = tasks[futures.index(future)]
            row = {
                "run": task["run"],
                "values": task["values"],
                "out": task["out"],
                "exit_code": None,
                "status": "failed",
                "checks": [],
                "error": f"the Dask task failed: {exc}",
                "wall_s": None,
            }
        rows.append(row)
        if bar is not None:
            bar.update(1)
            bar.set_postfix_str(_counts_text(rows))
    if bar is not None:
        bar.close()
    return rows


def _counts_text(rows: list[dict]) -> str:
    return ", ".join(f"{s} {sum(r['status'] == s for r in rows)}" for s in ("ok", "check_failed", "failed"))


def _progress(total: int, enabled: bool | None) -> Any:
    if enabled is False or (enabled is None and not sys.stderr.isatty()):
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc="sweep", unit="run", file=sys.stderr)


def write_table(rows: list[dict], path: Path, params: list[str]) -> Path:
    """``sweep.csv``: one row per run (see the module docstring)."""
    check_names: list[str] = []
    for r in rows:
        for c in r.get("checks", []):
            if c["name"] not in check_names:
                check_names.append(c["name"])
    header = ["run", *params, "exit_code", "status", "wall_s"]
    for name in check_names:
        header += [f"check:{name}", f"value:{name}"]
    header += ["steps", "time_reached", "init_s", "step_s", "error", "out"]
    with open(path, "w", encoding="utf-8", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(header)
        for r in rows:
            checks = {c["name"]: c for c in r.get("checks", [])}
            line = [
                r["run"],
                *[_value_text(r["values"][p]) for p in params],
                "" if r.get("exit_code") is None else r["exit_code"],
                r["status"],
                _fmt(r.get("wall_s")),
            ]
            for name in check_names:
                c = checks.get(name)
                line += [
                    "" if c is None else ("pass" if c["passed"] else "fail"),
                    "" if c is None else _fmt(c["value"]),
                ]
            line += [
                _fmt(r.get("steps")),
                _fmt(r.get("time_reached")),
                _fmt(r.get("init_s")),
                _fmt(r.get("step_s")),
                (r.get("error") or "").replace("\n", " | ")[:500],
                r.get("out", ""),
            ]
            w.writerow(line)
    return path


def _fmt(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def plot_sweep(rows: list[dict], params: list[str], path: Path, title: str) -> Path:
    """``sweep.png``: each check's value against the first parameter (pass green, fail red, failed runs as
    grey crosses on the axis)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names: list[str] = []
    for r in rows:
        for c in r.get("checks", []):
            if c["name"] not in names and c.get("value") is not None:
                names.append(c["name"])
    panels = names or ["wall time"]
    cols = min(3, len(panels))
    nrows = math.ceil(len(panels) / cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(4.2 * cols, 3.2 * nrows), squeeze=False)
    x_name = params[0] if params else "run"
    for ax, name in zip(axes.flat, panels, strict=False):
        for r in rows:
            x = r["values"].get(x_name, r["run"]) if params else r["run"]
            if r["status"] == "failed":
                ax.plot([x], [0.0], "x", color="0.5", ms=7)
                continue
            if name == "wall time":
                ax.plot([x], [r.get("wall_s") or 0.0], "o", color="C0", ms=4)
                continue
            c = next((c for c in r.get("checks", []) if c["name"] == name), None)
            if c is None or c.get("value") is None:
                continue
            ax.plot([x], [c["value"]], "o", color="tab:green" if c["passed"] else "tab:red", ms=4)
        limit = next((c.get("limit") for r in rows for c in r.get("checks", []) if c["name"] == name), None)
        if isinstance(limit, (int, float)):
            ax.axhline(limit, color="0.3", lw=0.8, ls="--")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel(x_name, fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    counts = _counts_text(rows)
    fig.suptitle(f"{title}: {len(rows)} runs — {counts}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
