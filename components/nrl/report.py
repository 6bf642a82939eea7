"""The NRL vehicle's numbers beside the paper: dive-plane stability analysis (trim, A/B, the depth transfer
function beside eq. 6.3, margins, root locus and Bode plots), the 1 m depth step nonlinear vs linearised
(Fig. 10), and the fin-position / CG-height evidence table.

:func:`stability_analysis` computes (a dict, for tests and reports), :func:`format_report` prints it,
:func:`depth_step_report` and :func:`fin_x_sweep_report` print the step and the sweep; ``tools/nrl_stability.py``
is the command-line wrapper (:func:`main`). The mathematics is in :mod:`linearise`, the monolithic runs in
:mod:`reference`.

Command line (``python tools/nrl_stability.py --help``):

    Run: python tools/nrl_stability.py [OUT_DIR] [--kp 5 --ki 0.02 --kd 6] [--design] [--depth-step] [--fin-x-sweep]
                                       [--fin-x X --z-g Z]

    --design      the PID grid search of linearise.design_depth_pid (about 30 s) first, then the report with
                  the designed gains (the default gains are depth_control.DEFAULT_GAINS)
    --depth-step  also the 1 m depth step (paper Fig. 10) with these gains on the nonlinear dive-plane model
                  and on its linearisation (reference.depth_step, monolithic reference), then a 2 cm step:
                  overshoot, settling, the δ samples at the 0 limit, descent rate and speed from 15 s to 30 s
    --fin-x, --z-g another vehicle than the default for the report, --design and --depth-step (e.g. the
                  previous default: --fin-x 0 --z-g 0.005 --kp 9.5 --ki 0.1 --kd 3)
    --fin-x-sweep the evidence for the fin position and the CG height (parameters.NRLParameters.fin_x, z_G):
                  per (fin_x, z_G) the open-loop speed ratio, the trim δ and θ, the linear depth authority, and
                  the 1 m step with these gains, nonlinear and linearised (about 1 min)
"""

from __future__ import annotations

import argparse
import dataclasses
import warnings
from pathlib import Path

import control
import numpy as np

from .depth_control import DEFAULT_GAINS, KQ_DEFAULT, TS_DEFAULT, DepthControllerConfig
from .linearise import (
    PAPER_MARGINS,
    closed_loop_step,
    depth_rate_per_delta,
    depth_transfer_function,
    design_depth_pid,
    find_trim,
    implemented_depth_plant,
    linearise_dive_plane,
    margins,
    nominal_point,
    paper_transfer_function,
    pid_transfer_function,
    reduced_dive_plane,
    step_summary,
    zpk,
)
from .parameters import NRLParameters
from .reference import depth_step, open_loop_speed
from .vehicle import VehicleModel


def _fmt_roots(r) -> str:
    return ", ".join(
        f"{complex(v).real:+.4f}{complex(v).imag:+.4f}j" if abs(complex(v).imag) > 1e-9 else f"{complex(v).real:+.4f}"
        for v in sorted(np.atleast_1d(r), key=lambda c: -abs(c))
    )


def stability_analysis(
    params: NRLParameters | None = None,
    gains=None,
    out_dir: str | Path | None = None,
    kq: float = KQ_DEFAULT,
    ts: float = TS_DEFAULT,
) -> dict:
    """Trim, A/B, transfer functions beside eq. 6.3, margins (plant alone and with the PID), plots.

    gains: (Kp, Ki, Kd); default depth_control.DEFAULT_GAINS. Plots (root locus, Bode) to out_dir.
    """
    from .depth_control import DEFAULT_GAINS

    params = params or NRLParameters()
    gains = gains or DEFAULT_GAINS
    model = VehicleModel(params)
    nom = nominal_point(params, model)
    trim = find_trim(params, model)
    lin = linearise_dive_plane(params, trim)
    lin_nom = linearise_dive_plane(params, nom)
    _, P = depth_transfer_function(lin, kq, ts)
    _, P_nom = depth_transfer_function(lin_nom, kq, ts)
    P_impl = implemented_depth_plant(lin, kq, ts)
    P_paper = paper_transfer_function(ts)
    C = pid_transfer_function(*gains, ts)
    out = {
        "nominal": nom,
        "trim": trim,
        "linear": lin,
        "plant": P,
        "plant_nominal_point": P_nom,
        "plant_implemented": P_impl,
        "plant_paper": P_paper,
        "zpk": zpk(P),
        "zpk_nominal_point": zpk(P_nom),
        "zpk_implemented": zpk(P_impl),
        "zpk_paper": zpk(P_paper),
        "margins_plant": margins(P),
        "margins_paper_plant": margins(P_paper),
        "margins_paper_half_gain": margins(0.5 * P_paper),
        "margins_pid": margins(C * P),
        "margins_pid_implemented": margins(C * P_impl),
        "margins_pid_paper_plant": margins(C * P_paper),
        "step_pid": closed_loop_step(P, C),
        "step_pid_implemented": closed_loop_step(P_impl, C),
        "gains": tuple(gains),
        "kq": kq,
        "ts": ts,
        "continuous_poles": np.linalg.eigvals(reduced_dive_plane(lin)[0]),
    }
    if out_dir is not None:
        out["plots"] = save_plots(out, out_dir)
    return out


def save_plots(result: dict, out_dir: str | Path) -> list[str]:
    """Root locus and Bode plots (matplotlib Agg) of the plant and the PID loop → PNG files."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    C = pid_transfer_function(*result["gains"], result["ts"])
    files = []
    for name, sys in (
        ("plant", result["plant"]),
        ("pid_loop", C * result["plant"]),
        ("paper_plant", result["plant_paper"]),
        ("pid_loop_implemented", C * result["plant_implemented"]),
    ):
        plt.figure()
        control.root_locus_plot(sys, grid=True)
        plt.title(f"root locus: {name}")
        f = out / f"root_locus_{name}.png"
        plt.savefig(f, dpi=100)
        plt.close("all")
        files.append(str(f))
        plt.figure()
        control.bode_plot(sys, dB=True, display_margins=True)
        f = out / f"bode_{name}.png"
        plt.savefig(f, dpi=100)
        plt.close("all")
        files.append(str(f))
    return files


def format_report(r: dict) -> str:
    """Human-readable summary of stability_analysis (used by tools/nrl_stability.py)."""
    lin = r["linear"]
    t = r["trim"]
    n = r["nominal"]
    np_opts = dict(precision=4, suppress_small=True, max_line_width=120)
    lines = [
        f"hover bias δ0 = {n['delta']:.4f} (F̄_L(δ0) = W - B); u0(δ0, w=θ=0) = {n['u']:.4f} m/s;"
        f" residual E there = {np.array2string(n['E'], **np_opts)}",
        f"level-flight trim: δ = {t['delta']:.4f}, u = {t['u']:.4f} m/s, w = {t['w']:.5f} m/s,"
        f" θ = {np.degrees(t['theta']):.3f} deg, thrust {t['thrust']:.4f} N, lift {t['lift']:.4f} N"
        f" (residual {t['residual']:.1e})",
        "A (state x, z, θ, u, w, q) =",
        np.array2string(lin["A"], **np_opts),
        f"B_delta = {np.array2string(lin['B_delta'].ravel(), **np_opts)}",
        "B_forces (thrust, lift of the pair) =",
        np.array2string(lin["B_forces"], **np_opts),
        f"continuous poles (z, θ, u, w, q) = {_fmt_roots(r['continuous_poles'])}",
    ]
    for key, label in (
        ("zpk", "ours (trim, eq. 6.2 form)"),
        ("zpk_nominal_point", "ours (nominal w=θ=0)"),
        ("zpk_implemented", "ours (as implemented)"),
        ("zpk_paper", "paper eq. 6.3"),
    ):
        z = r[key]
        lines.append(
            f"P(z) {label}: gain {z['gain']:.4f}; zeros {_fmt_roots(z['zeros'])}; poles {_fmt_roots(z['poles'])}"
        )
    for key, label in (
        ("margins_plant", "ours, plant alone"),
        ("margins_paper_plant", "paper eq. 6.3 alone"),
        ("margins_paper_half_gain", "paper eq. 6.3 × 0.5"),
        ("margins_pid", "ours, PID × plant"),
        ("margins_pid_implemented", "ours, PID × implemented plant"),
        ("margins_pid_paper_plant", "our PID × paper plant"),
    ):
        m = r[key]
        lines.append(
            f"margins {label}: GM {m['gm_db']:.2f} dB at {m['wg']:.3f} rad/s, "
            f"PM {m['pm_deg']:.2f} deg at {m['wp']:.3f} rad/s"
        )
    p = PAPER_MARGINS
    lines.append(
        f"margins paper's loop (reported): GM {p['gm_db']} dB at {p['wg']} rad/s, "
        f"PM {p['pm_deg']} deg at {p['wp']} rad/s"
    )
    kp, ki, kd = r["gains"]
    for key, label in (("step_pid", "eq. 6.2 plant"), ("step_pid_implemented", "implemented plant")):
        s = r[key]
        lines.append(
            f"linear unit step, PID Kp={kp} Ki={ki} Kd={kd}, {label}: overshoot "
            f"{s['overshoot_pct']:.1f} %, 5 % settling {s['settling_s']:.0f} s"
        )
    return "\n".join(lines)


def depth_step_report(
    gains: tuple[float, float, float], step: float = 1.0, t_final: float = 120.0, params: NRLParameters | None = None
) -> str:
    """Overshoot and 5 cm settling of the ``step`` depth change, nonlinear vs linearised (mean fin forces),
    with the δ history (the samples at the 0 limit) and the descent rate and speed between 15 s and 30 s
    (where a 1 m step holds δ at 0); then the same for a 2 cm small-signal step (δ inside its limits)."""
    params = params or NRLParameters()
    lin = linearise_dive_plane(params)
    config = DepthControllerConfig.for_vehicle(params, kp=gains[0], ki=gains[1], kd=gains[2])
    lines = []
    for size, t_end in ((step, t_final), (0.02, 60.0)):
        runs = {
            plant: depth_step(params, step=size, plant=plant, t_final=t_end, config=config, lin=lin)
            for plant in ("dive", "linear")
        }
        for plant, label in (("dive", "nonlinear dive plane"), ("linear", "linearised (eq. 5.2)")):
            r = runs[plant]
            t, z = r["t"], r["z"]
            m = step_summary(t, z, size, 0.05 * abs(size))
            z60 = float(np.interp(60.0, t, z))
            at_zero = r["control_t"][r["control_delta"] == 0.0]
            limit = (
                f"δ at 0 at {at_zero.size} samples, {at_zero.min():g}-{at_zero.max():g} s"
                if at_zero.size
                else "δ never at 0"
            )
            rate = (np.interp(30.0, t, z) - np.interp(15.0, t, z)) / 15.0
            u = np.interp(30.0, t, r["x"][:, 3])
            lines.append(
                f"{size:g} m depth step, {label}: overshoot {m['overshoot_pct']:.2f} %, settling (±5 %) "
                f"{m['settling_s']:.1f} s, depth at 60 s {z60:.4f} m; {limit}; δ in [{r['control_delta'].min():.3f}, "
                f"{r['control_delta'].max():.3f}]; descent 15-30 s {rate:.4f} m/s, u at 30 s {u:.4f} m/s"
            )
        diff = float(np.max(np.abs(runs["dive"]["z"] - runs["linear"]["z"])))
        lines.append(
            f"max |nonlinear - linearised| depth over {t_end:g} s: {diff:.4f} m ({diff / size:.1%} of the step)"
        )
    return "\n".join(lines)


# (fin_x [m], z_G [m]): B5's fin position at B5's z_G and at lower CGs, the fins at the CB, and between
SWEEP_CASES = (
    (0.0, 0.005),
    (0.01, 0.005),
    (0.02, 0.005),
    (0.03, 0.005),
    (0.0, 0.010),
    (0.015, 0.010),
    (0.03, 0.010),
    (0.03, 0.015),
)


def fin_x_sweep_report(cases=SWEEP_CASES, gains: tuple[float, float, float] = DEFAULT_GAINS) -> str:
    """Per fin root x and CG height z_G: rigid/flexible open-loop speed ratio (60 s runs, mean forces),
    level-flight trim δ and θ, the linearised steady depth rate per unit δ, the linear descent rate at
    δ = 0 (from the trim), and the 1 m depth step with ``gains``, nonlinear and linearised (overshoot,
    5 cm settling)."""
    lines = [
        f"1 m step with Kp, Ki, Kd = {gains}; spec: ratio 1.6-2.4, settling <= 60 s, overshoot <= 30 %",
        "fin_x [m]  z_G [m]  speed ratio  trim delta  trim theta [deg]  depth rate per delta [m/s]"
        "  linear descent at delta = 0 [m/s]  nonlinear os [%] / settling [s]  linear os [%] / settling [s]",
    ]
    for fin_x, z_g in cases:
        params = dataclasses.replace(NRLParameters(), fin_x=fin_x, z_G=z_g)
        ratio = open_loop_speed(params, 1.0)["u"] / open_loop_speed(params, 0.0)["u"]
        trim = find_trim(params)
        lin = linearise_dive_plane(params, trim)
        rate = depth_rate_per_delta(lin)
        config = DepthControllerConfig.for_vehicle(params, kp=gains[0], ki=gains[1], kd=gains[2])
        nl = depth_step(params, plant="dive", config=config, lin=lin)
        li = depth_step(params, plant="linear", config=config, lin=lin)
        lines.append(
            f"{fin_x:9.3f}  {z_g:7.3f}  {ratio:11.3f}  {trim['delta']:10.3f}  {np.degrees(trim['theta']):16.2f}"
            f"  {rate:26.4f}  {-rate * trim['delta']:33.4f}"
            f"  {nl['overshoot_pct']:16.2f} / {nl['settling_s']:12.1f}"
            f"  {li['overshoot_pct']:13.2f} / {li['settling_s']:12.1f}"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="NRL dive-plane stability analysis (paper eq. 5.2-6.3)")
    ap.add_argument("out_dir", nargs="?", default=None, help="folder for the PNG plots (none if omitted)")
    ap.add_argument("--kp", type=float, default=DEFAULT_GAINS[0])
    ap.add_argument("--ki", type=float, default=DEFAULT_GAINS[1])
    ap.add_argument("--kd", type=float, default=DEFAULT_GAINS[2])
    ap.add_argument("--design", action="store_true", help="run the PID grid search (about 30 s) first")
    ap.add_argument("--depth-step", action="store_true", help="also the 1 m depth step, nonlinear vs linear")
    ap.add_argument("--fin-x-sweep", action="store_true", help="also the fin position / CG height evidence table")
    ap.add_argument("--fin-x", type=float, default=None, help="fin root x [m] instead of the default (+0.03)")
    ap.add_argument("--z-g", type=float, default=None, help="CG below the CB [m] instead of the default (0.010)")
    a = ap.parse_args(argv)
    warnings.filterwarnings("ignore", module="control")
    gains = (a.kp, a.ki, a.kd)
    params = NRLParameters()
    if a.fin_x is not None:
        params = dataclasses.replace(params, fin_x=a.fin_x)
    if a.z_g is not None:
        params = dataclasses.replace(params, z_G=a.z_g)
    print(f"vehicle: fin_x = {params.fin_x} m, z_G = {params.z_G} m; gains Kp, Ki, Kd = {gains}")
    if a.design:
        d = design_depth_pid(params)
        m, s = d["margins"], d["step"]
        gains = d["gains"]
        print(
            f"design: Kp, Ki, Kd = {gains} of {d['n_candidates']} candidates; linear small-signal step "
            f"(design_depth_pid default, with saturation) overshoot {s['overshoot_pct']:.2f} %, settling "
            f"(±5 %) {s['settling_s']:.0f} s; GM {m['gm_db']:.2f} dB at {m['wg']:.3f} rad/s, "
            f"PM {m['pm_deg']:.2f} deg at {m['wp']:.3f} rad/s"
        )
    r = stability_analysis(params, gains=gains, out_dir=a.out_dir)
    print(format_report(r))
    if a.depth_step:
        print(depth_step_report(gains, params=params))
    if a.fin_x_sweep:
        print(fin_x_sweep_report(gains=gains))
    for f in r.get("plots", []):
        print("plot:", f)
    return 0
