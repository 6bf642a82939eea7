"""Dive-plane stability analysis of the NRL vehicle: trim, A/B, depth TF beside the paper's eq. 6.3,
margins, root locus and Bode plots (thin CLI over biouuv.components.nrl.linearise.stability_analysis).

Run: python tools/nrl_stability.py [OUT_DIR] [--kp 9.5 --ki 0.1 --kd 3] [--design] [--depth-step] [--fin-x-sweep]

--design      the PID grid search of linearise.design_depth_pid (about 30 s) first, then the report with
              the designed gains (the default gains are depth_control.DEFAULT_GAINS)
--depth-step  also the 1 m depth step (paper Fig. 10) with these gains on the nonlinear dive-plane model
              and on its linearisation (simulate.depth_step, monolithic reference): overshoot, settling
--fin-x-sweep the evidence for the fin position (parameters.NRLParameters.fin_x): open-loop speed ratio,
              trim δ and the linear depth authority for fin roots at x = 0 … +0.03 m (about 15 s)
"""

from __future__ import annotations

import argparse
import dataclasses
import warnings

import numpy as np

from biouuv.components.nrl.depth_control import DEFAULT_GAINS, DepthControllerConfig
from biouuv.components.nrl.linearise import design_depth_pid, format_report, linearise_dive_plane, stability_analysis
from biouuv.components.nrl.parameters import NRLParameters
from biouuv.components.nrl.simulate import depth_step, open_loop_speed


def depth_step_report(gains: tuple[float, float, float], step: float = 1.0, t_final: float = 120.0) -> str:
    """Overshoot and 5 cm settling of the ``step`` depth change, nonlinear vs linearised (mean fin forces)."""
    params = NRLParameters()
    lin = linearise_dive_plane(params)
    config = DepthControllerConfig.for_vehicle(params, kp=gains[0], ki=gains[1], kd=gains[2])
    runs = {
        plant: depth_step(params, step=step, plant=plant, t_final=t_final, config=config, lin=lin)
        for plant in ("dive", "linear")
    }
    lines = []
    for plant, label in (("dive", "nonlinear dive plane"), ("linear", "linearised (eq. 5.2)")):
        r = runs[plant]
        z60 = float(np.interp(60.0, r["t"], r["z"]))
        lines.append(
            f"{step:g} m depth step, {label}: overshoot {r['overshoot_pct']:.2f} %, settling (5 cm) "
            f"{r['settling_s']:.1f} s, depth at 60 s {z60:.3f} m"
        )
    diff = float(np.max(np.abs(runs["dive"]["z"] - runs["linear"]["z"])))
    lines.append(f"max |nonlinear - linearised| depth over {t_final:g} s: {diff:.3f} m")
    return "\n".join(lines)


def fin_x_sweep_report(positions=(0.0, 0.01, 0.02, 0.03)) -> str:
    """Per fin root x: rigid/flexible open-loop speed ratio (60 s runs, mean forces), level-flight trim δ,
    the linearised steady depth rate per unit δ, and the linear descent rate at δ = 0 (from the trim)."""
    lines = ["fin_x [m]  speed ratio  trim delta  depth rate per delta [m/s]  linear descent at delta = 0 [m/s]"]
    for fin_x in positions:
        params = dataclasses.replace(NRLParameters(), fin_x=fin_x)
        ratio = open_loop_speed(params, 1.0)["u"] / open_loop_speed(params, 0.0)["u"]
        lin = linearise_dive_plane(params)
        keep = [2, 3, 4, 5]  # θ, u, w, q: the steady state of the dive plane for a δ step (z, x integrate)
        steady = -np.linalg.solve(lin["A"][np.ix_(keep, keep)], lin["B_delta"][keep, 0])
        rate = float(lin["A"][1, keep] @ steady)
        lines.append(f"{fin_x:9.3f}  {ratio:11.3f}  {lin['delta0']:10.3f}  {rate:26.4f}  {-rate * lin['delta0']:33.4f}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="NRL dive-plane stability analysis (paper eq. 5.2-6.3)")
    ap.add_argument("out_dir", nargs="?", default=None, help="folder for the PNG plots (none if omitted)")
    ap.add_argument("--kp", type=float, default=DEFAULT_GAINS[0])
    ap.add_argument("--ki", type=float, default=DEFAULT_GAINS[1])
    ap.add_argument("--kd", type=float, default=DEFAULT_GAINS[2])
    ap.add_argument("--design", action="store_true", help="run the PID grid search (about 30 s) first")
    ap.add_argument("--depth-step", action="store_true", help="also the 1 m depth step, nonlinear vs linear")
    ap.add_argument("--fin-x-sweep", action="store_true", help="also the fin position evidence table")
    a = ap.parse_args(argv)
    warnings.filterwarnings("ignore", module="control")
    gains = (a.kp, a.ki, a.kd)
    if a.design:
        d = design_depth_pid()
        m, s = d["margins"], d["step"]
        gains = d["gains"]
        print(
            f"design: Kp, Ki, Kd = {gains} of {d['n_candidates']} candidates; linear small-signal step "
            f"(design_depth_pid default, with saturation) overshoot {s['overshoot_pct']:.2f} %, settling "
            f"(±5 %) {s['settling_s']:.0f} s; GM {m['gm_db']:.2f} dB at {m['wg']:.3f} rad/s, "
            f"PM {m['pm_deg']:.2f} deg at {m['wp']:.3f} rad/s"
        )
    r = stability_analysis(gains=gains, out_dir=a.out_dir)
    print(format_report(r))
    if a.depth_step:
        print(depth_step_report(gains))
    if a.fin_x_sweep:
        print(fin_x_sweep_report())
    for f in r.get("plots", []):
        print("plot:", f)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
