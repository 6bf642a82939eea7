"""Valve-bandwidth study of the tail through hydraulics: where the tracking spec is lost.

Runs ``biouuv sweep scenarios/vcuuv_hydraulic.yaml --param act.valve_bandwidth=LO:HI:N`` (Dask, local cluster)
over each grid given (default: 50–400 Hz in 50 Hz steps, and 500, 750, 1000 Hz: the README's figure), then reads every
``sweep.csv`` and writes into OUT (default ``results/vcuuv_hydraulic_sweep/``):

- ``bandwidth.png``: per joint, max |q − q_ref| and mean |q̇ − q̇_ref| from t = 2 s against the valve's 90°
  phase frequency, with the documents' spec (0.01 rad, 0.1 rad/s) and the design spec (0.003, 0.019);
  runs that failed (diverged: NaN, or exit 3) are marked on the axis;
- ``bandwidth.md``: the same as a table, and the lowest bandwidth from which every faster valve meets each
  spec.

    python tools/vcuuv_hydraulic_sweep.py [--grid 50:400:8 --grid 500:1000:3] [--workers 2] [--no-run] [--out DIR]
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "vcuuv_hydraulic.yaml"
PARAM = "act.valve_bandwidth"
SPEC, DESIGN_SPEC = (0.01, 0.1), (0.003, 0.019)
N = 4


def run_sweeps(grids: list[str], out: Path, workers: int) -> list[Path]:
    tables = []
    for k, grid in enumerate(grids):
        sweep_out = out / f"sweep_{k + 1}"
        cmd = [sys.executable, "-m", "biouuv", "sweep", str(SCENARIO), "--param", f"{PARAM}={grid}"]
        cmd += ["--workers", str(workers), "--out", str(sweep_out), "--no-progress"]
        print("running", " ".join(cmd[2:]), file=sys.stderr)
        subprocess.run(cmd, check=False, cwd=ROOT)  # exit 1 when some run misses a check: expected here
        tables.append(sweep_out / "sweep.csv")
    return tables


def read_rows(tables: list[Path]) -> list[dict]:
    rows = []
    for table in tables:
        with open(table, encoding="utf-8", newline="") as fh:
            for r in csv.DictReader(fh):
                value = lambda name, r=r: float(r[f"value:{name}"]) if r.get(f"value:{name}") else None  # noqa: E731
                rows.append(
                    {
                        "bandwidth": float(r[PARAM]),
                        "status": r["status"],
                        "max_e": [value(f"position_error[{i}]") for i in range(1, N + 1)],
                        "mean_ed": [value(f"velocity_error[{i}]") for i in range(1, N + 1)],
                        "error": r.get("error", ""),
                    }
                )
    return sorted(rows, key=lambda r: r["bandwidth"])


def meets(row: dict, spec: tuple[float, float]) -> bool:
    if row["status"] == "failed" or None in row["max_e"] or None in row["mean_ed"]:
        return False
    return max(row["max_e"]) <= spec[0] and max(row["mean_ed"]) <= spec[1]


def lowest_from_which(rows: list[dict], spec: tuple[float, float]) -> float | None:
    """The lowest bandwidth of the grid from which every faster valve meets ``spec``."""
    best = None
    for row in reversed(rows):
        if not meets(row, spec):
            break
        best = row["bandwidth"]
    return best


def plot(rows: list[dict], path: Path) -> Path:
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharex=True)
    good = [r for r in rows if r["status"] != "failed" and None not in r["max_e"]]
    bw = [r["bandwidth"] for r in good]
    for i in range(N):
        axes[0].plot(bw, [r["max_e"][i] for r in good], "o-", ms=3, lw=1, label=f"joint {i + 1}")
        axes[1].plot(bw, [r["mean_ed"][i] for r in good], "o-", ms=3, lw=1, label=f"joint {i + 1}")
    for ax, k, unit in ((axes[0], 0, "rad"), (axes[1], 1, "rad/s")):
        ax.axhline(SPEC[k], color="k", ls="--", lw=0.8, label="spec")
        ax.axhline(DESIGN_SPEC[k], color="k", ls=":", lw=0.8, label="design spec")
        for r in rows:
            if r not in good:
                ax.plot([r["bandwidth"]], [DESIGN_SPEC[k] / 3], "x", color="grey")
        ax.set_yscale("log")
        ax.set_xscale("log")
        ax.set_xlabel("servovalve 90° phase frequency [Hz]")
        ax.set_ylabel(unit)
        ax.grid(alpha=0.3, which="both")
    axes[0].set_title("max |q − q_ref| from 2 s (× on the axis: run failed)", fontsize=9)
    axes[1].set_title("mean |q̇ − q̇_ref| from 2 s", fontsize=9)
    axes[0].legend(fontsize=7)
    fig.suptitle("VCUUV tail through hydraulics: tracking error against the valve bandwidth")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def table(rows: list[dict]) -> str:
    lines = [
        "| valve 90° phase [Hz] | max \\|e\\| per joint [rad] | mean \\|ė\\| per joint [rad/s] | spec | design spec |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        if r["status"] == "failed" or None in r["max_e"]:
            lines.append(f"| {r['bandwidth']:g} | failed: {r['error'][:80]} | | missed | missed |")
            continue
        fmt = lambda v: ", ".join(f"{x:.2g}" for x in v)  # noqa: E731
        lines.append(
            f"| {r['bandwidth']:g} | {fmt(r['max_e'])} | {fmt(r['mean_ed'])} | "
            f"{'met' if meets(r, SPEC) else 'missed'} | {'met' if meets(r, DESIGN_SPEC) else 'missed'} |"
        )
    spec_from, design_from = lowest_from_which(rows, SPEC), lowest_from_which(rows, DESIGN_SPEC)
    lines += [
        "",
        f"Spec (0.01 rad, 0.1 rad/s) met from {spec_from} Hz on; design spec (0.003 rad, 0.019 rad/s) met from "
        f"{design_from} Hz on (every faster valve of the grid meets it too).",
    ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--grid", action="append", help="LO:HI:N of act.valve_bandwidth [Hz] (repeatable)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--no-run", action="store_true", help="only read the sweeps already in OUT")
    parser.add_argument("--out", default=str(ROOT / "results" / "vcuuv_hydraulic_sweep"))
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    grids = args.grid or ["50:400:8", "500:1000:3"]
    tables = sorted(out.glob("sweep_*/sweep.csv")) if args.no_run else run_sweeps(grids, out, args.workers)
    rows = read_rows(tables)
    text = table(rows)
    (out / "bandwidth.md").write_text(text, encoding="utf-8")
    print(text)
    print(f"plot: {plot(rows, out / 'bandwidth.png')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
