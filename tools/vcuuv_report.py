"""VCUUV robustness report: the documents' seven control cases, true tracking errors against the specs.

For each case (scenarios/vcuuv_*.yaml: nominal, noise, disturbance, both, ±25 % model error, linear
controller, and the loose-gain design that misses the spec) this reads results/<case>/results.csv (running
the scenario first when it is missing or ``--run`` is given) and computes, per joint, from t = 2 s:

- max |q_plant − q_traj| (spec ±0.01 rad; design spec 0.003 rad)
- mean |q̇_plant − q̇_traj| (spec 0.1 rad/s; design spec 0.019 rad/s)

It writes ``OUT/report.md`` (the table) and ``OUT/<case>.png`` (position and velocity error per joint,
proportional and derivative effort — the slides' robustness figures).

    python tools/vcuuv_report.py [--run] [--out results/vcuuv_report]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CASES = [
    ("vcuuv_tracking", "nominal"),
    ("vcuuv_noise", "sensor noise (20 levels)"),
    ("vcuuv_disturbance", "15 % caudal disturbance"),
    ("vcuuv_noise_disturbance", "noise + disturbance"),
    ("vcuuv_model_plus25", "+25 % model error"),
    ("vcuuv_model_minus25", "−25 % model error"),
    ("vcuuv_linear_controller", "linear model in the controller"),
    ("vcuuv_loose_gains_minus25", "loose gains (K_P 1000), −25 % model (the design that misses)"),
]
SPEC = (0.01, 0.1)
DESIGN_SPEC = (0.003, 0.019)
AFTER = 2.0
N = 4


def load(case: str, run: bool) -> dict[str, np.ndarray]:
    from biouuv.cosim.recorder import read_results

    path = ROOT / "results" / case / "results.csv"
    if run or not path.is_file():
        print(f"running {case} ...", file=sys.stderr)
        subprocess.run(
            [sys.executable, "-m", "biouuv", "run", str(ROOT / "scenarios" / f"{case}.yaml"), "--no-progress"],
            check=False,
            cwd=ROOT,
        )
    return read_results(path)


def errors(data: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per-joint true errors after AFTER seconds: max |e| and mean |ė|."""
    keep = data["time"] >= AFTER - 1e-9
    e = np.column_stack([data[f"plant.q[{i}]"] - data[f"traj.q[{i}]"] for i in range(1, N + 1)])[keep]
    ed = np.column_stack([data[f"plant.qd[{i}]"] - data[f"traj.qd[{i}]"] for i in range(1, N + 1)])[keep]
    return {"max_e": np.abs(e).max(axis=0), "mean_ed": np.abs(ed).mean(axis=0)}


def figure(case: str, label: str, data: dict[str, np.ndarray], out: Path) -> Path:
    t = data["time"]
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    for i in range(1, N + 1):
        axes[0, 0].plot(t, data[f"plant.q[{i}]"] - data[f"traj.q[{i}]"], lw=0.8, label=f"joint {i}")
        axes[0, 1].plot(t, data[f"plant.qd[{i}]"] - data[f"traj.qd[{i}]"], lw=0.8, label=f"joint {i}")
        axes[1, 0].plot(t, data[f"ctrl.tau_p[{i}]"], lw=0.8, label=f"joint {i}")
        axes[1, 1].plot(t, data[f"ctrl.tau_d[{i}]"], lw=0.8, label=f"joint {i}")
    for ax, title, unit in zip(
        axes.ravel(),
        (
            "position error q − q_ref",
            "velocity error q̇ − q̇_ref",
            "proportional effort M̂ K_P e",
            "derivative effort M̂ K_D ė",
        ),
        ("rad", "rad/s", "N·m", "N·m"),
        strict=True,
    ):
        ax.set_title(title, fontsize=9)
        ax.set_ylabel(unit)
        ax.grid(alpha=0.3)
    axes[0, 0].axhline(SPEC[0], color="k", ls="--", lw=0.7)
    axes[0, 0].axhline(-SPEC[0], color="k", ls="--", lw=0.7)
    axes[0, 0].legend(fontsize=7, ncol=4)
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    fig.suptitle(f"VCUUV tail — {label}")
    fig.tight_layout()
    path = out / f"{case}.png"
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def report(run: bool, out: Path) -> str:
    out.mkdir(parents=True, exist_ok=True)
    lines = [
        "# VCUUV tail: tracking errors of the documents' robustness cases",
        "",
        f"True errors (plant − trajectory) from t = {AFTER:g} s, 1 ms step, 10 s runs "
        "(`python tools/vcuuv_report.py --run`). Spec: |e| ≤ 0.01 rad, mean |ė| ≤ 0.1 rad/s; design spec: "
        "0.003 rad, 0.019 rad/s.",
        "",
        "| case | max \\|e\\| per joint [rad] | mean \\|ė\\| per joint [rad/s] | spec | design spec |",
        "|---|---|---|---|---|",
    ]
    for case, label in CASES:
        data = load(case, run)
        err = errors(data)
        spec_ok = bool(np.all(err["max_e"] <= SPEC[0]) and np.all(err["mean_ed"] <= SPEC[1]))
        design_ok = bool(np.all(err["max_e"] <= DESIGN_SPEC[0]) and np.all(err["mean_ed"] <= DESIGN_SPEC[1]))
        fmt = lambda v: ", ".join(f"{x:.2g}" for x in v)  # noqa: E731
        lines.append(
            f"| {label} | {fmt(err['max_e'])} | {fmt(err['mean_ed'])} | {'met' if spec_ok else '**missed**'} | "
            f"{'met' if design_ok else 'missed'} |"
        )
        figure(case, label, data, out)
    text = "\n".join(lines) + "\n"
    (out / "report.md").write_text(text, encoding="utf-8")
    return text


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", action="store_true", help="re-run every scenario first")
    parser.add_argument("--out", default=str(ROOT / "results" / "vcuuv_report"))
    args = parser.parse_args(argv)
    print(report(args.run, Path(args.out)))
    print(f"figures and report.md in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
