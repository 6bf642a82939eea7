"""VCUUV robustness report: the documents' seven control cases, true tracking errors against the specs.

For each case (scenarios/vcuuv_*.yaml: nominal, noise, disturbance, both, ±25 % model error, linear
controller, and the loose-gain design that misses the spec), the same cases with the JointKalmanFilter in
the loop (vcuuv_kalman_*, sensor noise on in all four), and the nominal tracking through the hydraulic
actuators (vcuuv_hydraulic), this reads results/<case>/results.csv (running the scenario first when it is
missing or ``--run`` is given) and computes, per joint, from t = 2 s:

- max |q_plant − q_traj| (spec ±0.01 rad; design spec 0.003 rad)
- mean |q̇_plant − q̇_traj| (spec 0.1 rad/s; design spec 0.019 rad/s)

It writes ``OUT/report.md`` (the table) and ``OUT/<case>.png`` (position and velocity error per joint,
proportional and derivative effort — the slides' robustness figures); for the Kalman cases
``OUT/<case>_estimate.png`` (the caudal joint's true, measured and estimated angle and rate, a whole run and
a 40 ms zoom in which the quantisation levels show, and the load estimate), for the hydraulic case
``OUT/vcuuv_hydraulic_actuators.png`` (chamber and supply pressures, valve flows against their limits,
commanded against delivered torque, input against mechanical power).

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
KALMAN = {  # robustness case → the same case with the Kalman filter in the loop (sensor noise on)
    "vcuuv_noise": "vcuuv_kalman_noise",
    "vcuuv_noise_disturbance": "vcuuv_kalman_noise_disturbance",
    "vcuuv_model_plus25": "vcuuv_kalman_model_plus25",
    "vcuuv_model_minus25": "vcuuv_kalman_model_minus25",
}
HYDRAULIC = ("vcuuv_hydraulic", "through hydraulics (nominal; 370 Hz servovalves)")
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


def _finish(fig, bottom_axes, title: str, path: Path) -> Path:
    """Label the bottom row's time axes, title, save at 90 dpi and close."""
    for ax in bottom_axes:
        ax.set_xlabel("time [s]")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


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
    return _finish(fig, axes[1], f"VCUUV tail — {label}", out / f"{case}.png")


def estimate_figure(case: str, data: dict[str, np.ndarray], out: Path, zoom: float = 4.5) -> Path:
    """True, measured and estimated caudal angle and rate (whole run; 40 ms from ``zoom`` s), and the load."""
    t = data["time"]
    window = (t >= zoom) & (t <= zoom + 0.04)
    fig, axes = plt.subplots(2, 3, figsize=(14, 6.5))
    for row, (var, unit) in enumerate((("q", "rad"), ("qd", "rad/s"))):
        for col, keep in enumerate((slice(None), window)):
            ax = axes[row, col]
            ax.plot(t[keep], data[f"sensor.{var}[4]"][keep], ".", ms=2, color="0.6", label="measured")
            ax.plot(t[keep], data[f"plant.{var}[4]"][keep], lw=1.0, color="k", label="true")
            ax.plot(t[keep], data[f"kf.{var}[4]"][keep], lw=1.0, color="tab:red", label="estimated")
            ax.set_ylabel(f"caudal {'angle' if var == 'q' else 'rate'} [{unit}]")
            ax.grid(alpha=0.3)
            title = "whole run" if col == 0 else f"{zoom:g}–{zoom + 0.04:g} s: the quantisation levels"
            ax.set_title(title, fontsize=9)
        axes[row, 0].legend(fontsize=7)
    for i in range(1, N + 1):
        axes[0, 2].plot(t, data[f"kf.tau_dist[{i}]"], lw=0.8, label=f"estimated, joint {i}")
        if f"dist.tau_ext[{i}]" in data:
            axes[0, 2].plot(t, data[f"dist.tau_ext[{i}]"], "--", lw=0.8, color="k")
    axes[0, 2].set_title("load estimate tau_dist (dashed: applied disturbance)", fontsize=9)
    axes[0, 2].set_ylabel("N·m")
    axes[0, 2].legend(fontsize=7)
    axes[0, 2].grid(alpha=0.3)
    axes[1, 2].plot(t, data["kf.nis"], lw=0.5, color="0.5")
    axes[1, 2].axhline(8.0, color="k", ls="--", lw=0.8, label="8 (its mean if consistent)")
    axes[1, 2].set_title("normalised innovation squared", fontsize=9)
    axes[1, 2].set_ylim(0, 40)
    axes[1, 2].legend(fontsize=7)
    return _finish(fig, axes[1], f"VCUUV tail — {case}: JointKalmanFilter", out / f"{case}_estimate.png")


def actuator_figure(data: dict[str, np.ndarray], out: Path) -> Path:
    """Pressures, flows, torques and power of the hydraulic case."""
    t = data["time"]
    fig, axes = plt.subplots(2, 2, figsize=(12, 6.5), sharex=True)
    for i in range(1, N + 1):
        axes[0, 0].plot(t, data[f"act.p_a[{i}]"] / 1e6, lw=0.8, label=f"chamber 1, joint {i}")
        axes[0, 0].plot(t, data[f"act.p_b[{i}]"] / 1e6, lw=0.8, ls="--")
        line = axes[0, 1].plot(t, data[f"act.flow[{i}]"] * 6e4, lw=0.8, label=f"joint {i}")[0]
        limit = data[f"act.flow_limit[{i}]"][0] * 6e4
        axes[0, 1].axhline(limit, color=line.get_color(), ls=":", lw=0.8)
        axes[1, 0].plot(t, data[f"ctrl.tau[{i}]"], lw=0.8, color=line.get_color(), label=f"command, joint {i}")
        axes[1, 0].plot(t, data[f"act.tau[{i}]"], lw=0.8, ls="--", color="k")
    axes[0, 0].plot(t, data["act.p_supply"] / 1e6, lw=1.2, color="k", label="supply")
    axes[0, 0].set_title("chamber pressures (solid: 1, dashed: 2) and supply [MPa]", fontsize=9)
    axes[0, 1].set_title("load flow per valve [L/min] (dotted: its no-load flow at P_s)", fontsize=9)
    axes[1, 0].set_title("torque command (solid) and delivered (dashed) [N·m]", fontsize=9)
    axes[1, 1].plot(t, data["act.power"], lw=0.8, label="hydraulic input P_sup × pump flow")
    axes[1, 1].plot(t, data["plant.actuator_power"], lw=0.8, label="mechanical at the joints q̇ᵀτ")
    axes[1, 1].set_title("power [W]", fontsize=9)
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6)
    return _finish(fig, axes[1], "VCUUV tail through HydraulicActuator", out / "vcuuv_hydraulic_actuators.png")


def _verdicts(err: dict[str, np.ndarray]) -> tuple[bool, bool]:
    spec_ok = bool(np.all(err["max_e"] <= SPEC[0]) and np.all(err["mean_ed"] <= SPEC[1]))
    design_ok = bool(np.all(err["max_e"] <= DESIGN_SPEC[0]) and np.all(err["mean_ed"] <= DESIGN_SPEC[1]))
    return spec_ok, design_ok


def report(run: bool, out: Path) -> str:
    out.mkdir(parents=True, exist_ok=True)
    fmt = lambda v: ", ".join(f"{x:.2g}" for x in v)  # noqa: E731
    lines = [
        "# VCUUV tail: tracking errors of the documents' robustness cases",
        "",
        f"True errors (plant − trajectory) from t = {AFTER:g} s, 1 ms step (`python tools/vcuuv_report.py --run`); "
        "runs of 10 s, those with the Kalman filter of 5 s, through hydraulics of 4 s. Spec: |e| ≤ 0.01 rad, "
        "mean |ė| ≤ 0.1 rad/s; design spec: 0.003 rad, 0.019 rad/s. The Kalman column keeps the sensor noise on "
        "in every case (the ±25 % rows without the filter have none).",
        "",
        "| case | max \\|e\\| per joint [rad] | mean \\|ė\\| per joint [rad/s] | spec | design spec "
        "| with Kalman filter: max \\|e\\| [rad]; mean \\|ė\\| [rad/s] | design spec |",
        "|---|---|---|---|---|---|---|",
    ]
    consistency = [
        "",
        "The filter's own standard deviations against its actual estimation errors from 2 s: mean \\|estimate − "
        "true\\| / mean σ per joint (√(2/π) = 0.80 for Gaussian errors of that σ), and the mean normalised "
        "innovation squared (8 if consistent: 4 angles, 4 rates).",
        "",
        "| case with the Kalman filter | angles | rates | mean NIS |",
        "|---|---|---|---|",
    ]
    for case, label in [*CASES, HYDRAULIC]:
        data = load(case, run)
        err = errors(data)
        spec_ok, design_ok = _verdicts(err)
        kalman, kalman_ok = "", ""
        if case in KALMAN:
            kdata = load(KALMAN[case], run)
            kerr = errors(kdata)
            kalman = f"{fmt(kerr['max_e'])}; {fmt(kerr['mean_ed'])}"
            kalman_ok = "met" if _verdicts(kerr)[1] else "missed"
            estimate_figure(KALMAN[case], kdata, out)
            keep = kdata["time"] >= AFTER - 1e-9
            ratios = []
            for var in ("q", "qd"):
                ratio = [
                    np.abs(kdata[f"kf.{var}[{i}]"] - kdata[f"plant.{var}[{i}]"])[keep].mean()
                    / kdata[f"kf.sigma_{var}[{i}]"][keep].mean()
                    for i in range(1, N + 1)
                ]
                ratios.append(fmt(ratio))
            consistency.append(f"| {label} | {ratios[0]} | {ratios[1]} | {kdata['kf.nis'][keep].mean():.2f} |")
        lines.append(
            f"| {label} | {fmt(err['max_e'])} | {fmt(err['mean_ed'])} | {'met' if spec_ok else '**missed**'} | "
            f"{'met' if design_ok else 'missed'} | {kalman} | {kalman_ok} |"
        )
        figure(case, label, data, out)
        if case == HYDRAULIC[0]:
            actuator_figure(data, out)
    text = "\n".join(lines + consistency) + "\n"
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
