"""Benchmark: a Monte Carlo sweep on a local Dask cluster beside the same runs executed one after the other.

Default: the ±25 % model-error robustness study of the VCUUV tail — 32 runs of
``scenarios/vcuuv_tracking.yaml`` with ``ctrl.model_error`` drawn uniformly from [0.75, 1.25] (seed 1) — on
a local cluster with 2 workers, then the same 32 runs serially (the same ``python -m biouuv run``
subprocess per run, started one at a time from this process). Prints the machine, both wall times and
their ratio, checks that both modes gave the same verdicts and metrics, and writes JSON.

Not a test: nothing asserts a time. Run it on an otherwise idle machine::

    python tools/bench_sweep.py [--scenario FILE] [--param INST.VAR=LO:HI] [--samples 32] [--seed 1]
        [--workers 2] [--stop-time T] [--out DIR] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time
from datetime import datetime
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def machine() -> dict:
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    return {
        "nproc": os.cpu_count(),
        "cpu": cpu,
        "python": platform.python_version(),
        "platform": platform.platform(),
        "date": datetime.now().astimezone().isoformat(timespec="seconds"),
        "loadavg_before": [round(x, 2) for x in load],
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", type=Path, default=ROOT / "scenarios" / "vcuuv_tracking.yaml")
    parser.add_argument("--param", action="append", default=None, metavar="INST.VAR=LO:HI")
    parser.add_argument("--samples", type=int, default=32)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--stop-time", type=float)
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "bench_sweep")
    parser.add_argument("--json", type=Path, help="default: OUT/bench_sweep.json")
    args = parser.parse_args(argv)

    from biouuv.sweep import monte_carlo_runs, parse_param, run_one, run_sweep, write_table

    params = [parse_param(p) for p in (args.param or ["ctrl.model_error=0.75:1.25"])]
    runs = monte_carlo_runs(params, args.samples, args.seed)
    extra = ["--stop-time", str(args.stop_time)] if args.stop_time is not None else []
    info = machine()
    print(
        f"machine: {info['nproc']} CPU(s), {info['cpu']}, Python {info['python']}, {info['date']}, "
        f"load {info['loadavg_before']}"
    )
    print(
        f"sweep: {args.scenario.name}, {len(runs)} Monte Carlo runs of {[p.target for p in params]} (seed {args.seed})"
    )

    # 1. Dask: local cluster, cluster start-up included in the wall time
    dask_out = args.out / "dask"
    t0 = time.perf_counter()
    result = run_sweep(
        args.scenario,
        runs,
        dask_out,
        workers=args.workers,
        extra_args=extra,
        progress=None,
        plot=True,
        definition={"kind": "monte-carlo", "benchmark": True},
    )
    dask_wall = time.perf_counter() - t0

    # 2. serial: the same tasks, one subprocess at a time from this process
    serial_out = args.out / "serial"
    width = max(4, len(str(len(runs) - 1)))
    t0 = time.perf_counter()
    rows = []
    for i, values in enumerate(runs):
        rows.append(
            run_one(
                {
                    "run": i,
                    "scenario": str(args.scenario.resolve()),
                    "values": values,
                    "out": str((serial_out / "runs" / f"run_{i:0{width}d}").resolve()),
                    "extra_args": extra,
                    "cwd": str(Path.cwd()),
                }
            )
        )
        print(f"  serial run {i + 1}/{len(runs)}: {rows[-1]['status']} ({rows[-1]['wall_s']:.1f} s)", file=sys.stderr)
    serial_wall = time.perf_counter() - t0
    write_table(rows, serial_out / "sweep.csv", [p.target for p in params])

    def verdicts(rs: list[dict]) -> list:
        return [(r["status"], [(c["name"], c["passed"]) for c in r.get("checks", [])]) for r in rs]

    def values(rs: list[dict]) -> list[float]:
        return [c["value"] or 0.0 for r in rs for c in r.get("checks", [])]

    dask_rows = sorted(result.rows, key=lambda r: r["run"])
    same = verdicts(dask_rows) == verdicts(rows) and all(
        math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-300) for a, b in zip(values(dask_rows), values(rows), strict=True)
    )
    same_bytes = all(
        (Path(a["out"]) / "results.csv").read_bytes() == (Path(b["out"]) / "results.csv").read_bytes()
        for a, b in zip(dask_rows, rows, strict=True)
    )
    counts = {s: sum(r["status"] == s for r in rows) for s in ("ok", "check_failed", "failed")}
    info["loadavg_after"] = [round(x, 2) for x in os.getloadavg()]
    print()
    print(f"{'mode':<30} {'runs':>5} {'wall [s]':>10} {'s/run':>8}")
    dask_label = f"Dask local, {args.workers} workers"
    print(f"{dask_label:<30} {len(runs):>5} {dask_wall:>10.1f} {dask_wall / len(runs):>8.2f}")
    print(f"{'serial (one at a time)':<30} {len(runs):>5} {serial_wall:>10.1f} {serial_wall / len(runs):>8.2f}")
    print(f"speed-up serial/Dask: {serial_wall / dask_wall:.2f}×   Dask counts {result.counts}, serial counts {counts}")
    print(f"same results.csv bytes in both modes: {same_bytes}; same verdicts, check values within 1e-12: {same}")
    report = {
        "machine": info,
        "scenario": str(args.scenario),
        "params": [p.target for p in params],
        "samples": len(runs),
        "seed": args.seed,
        "workers": args.workers,
        "stop_time": args.stop_time,
        "dask_wall_s": dask_wall,
        "serial_wall_s": serial_wall,
        "speedup": serial_wall / dask_wall,
        "dask_counts": result.counts,
        "serial_counts": counts,
        "identical_results": same_bytes,
        "same_checks": same,
    }
    path = args.json or args.out / "bench_sweep.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(report, indent=2) + "\n")
    print(f"json: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
