"""The NRL vehicle's numbers beside the paper: the mass budget, the dive-plane stability analysis (trim, A/B, our
eq. 6.2-6.3 plant beside the paper's, margins, root locus and Bode plots), the paper's loop reproduced (its
margins from eq. 6.3 with a PI and a loop lag), the 1 m depth step nonlinear vs linearised (Fig. 10), and the
sensitivity map (margins and speed ratio against z_G, W − B and the fin position).

:func:`stability_analysis` computes (a dict, for tests and reports), :func:`format_report` prints it;
:func:`paper_loop_report`, :func:`depth_step_report`, :func:`budget_report` print the rest; :func:`sensitivity_map`
and :func:`save_sensitivity_plots` make the map; ``tools/nrl_stability.py`` and ``tools/nrl_sensitivity.py`` are
the command lines (:func:`main`, :func:`sensitivity_main`). The mathematics is in :mod:`linearise`, the
monolithic runs in :mod:`reference`, the identification in :mod:`identification`.

Command line (``python tools/nrl_stability.py --help``):

    python tools/nrl_stability.py [OUT_DIR] [--parameter-set identified|estimated] [--kp K --ki K --kd K]
                                  [--paper-loop [--json FILE] [--ki-max]] [--depth-step] [--budget] [--design]
                                  [--fin-x X]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import warnings
from pathlib import Path

import control
import numpy as np

from .depth_control import DEFAULT_GAINS, KQ_DEFAULT, TS_DEFAULT, DepthControllerConfig
from .linearise import (
    PAPER_LOOP,
    PAPER_MARGINS,
    closed_loop_step,
    depth_rate_per_delta,
    depth_transfer_function,
    design_depth_pid,
    find_trim,
    fit_paper_loop,
    implemented_depth_plant,
    lag_factor,
    linearise_dive_plane,
    margins,
    nominal_point,
    paper_loop,
    paper_loop_ki_max,
    paper_transfer_function,
    pid_transfer_function,
    reduced_dive_plane,
    step_summary,
    zpk,
)
from .mass_budget import budget_table, lead_height_range, mass_properties
from .parameters import PARAMETER_SETS, NRLParameters, parameter_set, with_values
from .reference import depth_step, open_loop_speed
from .vehicle import VehicleModel


def _fmt_roots(r) -> str:
    return ", ".join(
        f"{complex(v).real:+.4f}{complex(v).imag:+.4f}j" if abs(complex(v).imag) > 1e-9 else f"{complex(v).real:+.4f}"
        for v in sorted(np.atleast_1d(r), key=lambda c: -abs(c))
    )


def vehicle_loop(params: NRLParameters, gains=DEFAULT_GAINS, kq: float = KQ_DEFAULT, ts: float = TS_DEFAULT):
    """The depth loop as the FMUs run it on ``params``: the controller's PID × the implemented plant (instant
    samples, K_q closed at the samples, the fins' actuation lag exactly: linearise.implemented_depth_plant)."""
    lin = linearise_dive_plane(params)
    P = implemented_depth_plant(lin, kq, ts, sampling="instant", lag=params.fins.actuation_lag)
    return pid_transfer_function(*gains, ts) * P


def stability_analysis(
    params: NRLParameters | None = None,
    gains=None,
    out_dir: str | Path | None = None,
    kq: float = KQ_DEFAULT,
    ts: float = TS_DEFAULT,
) -> dict:
    """Trim, A/B, our plant beside eq. 6.3, margins (plants alone, the paper's loop, the controller on ours), plots.

    gains: (Kp, Ki, Kd); default depth_control.DEFAULT_GAINS (the paper's loop). Plots (root locus, Bode) to
    out_dir. "implemented" is the loop as DepthController runs it (instant samples, the fins' actuation lag).
    """
    params = params or parameter_set()
    gains = gains or DEFAULT_GAINS
    model = VehicleModel(params)
    nom = nominal_point(params, model)
    trim = find_trim(params, model)
    lin = linearise_dive_plane(params, trim)
    lag = params.fins.actuation_lag
    _, P = depth_transfer_function(lin, kq, ts)
    P_impl = implemented_depth_plant(lin, kq, ts, sampling="instant", lag=lag)
    P_paper = paper_transfer_function(ts)
    C = pid_transfer_function(*gains, ts)
    L_paper = paper_loop(PAPER_LOOP["kp"], PAPER_LOOP["ki"], PAPER_LOOP["lag"], ts)
    out = {
        "params": params,
        "nominal": nom,
        "trim": trim,
        "linear": lin,
        "plant": P,
        "plant_implemented": P_impl,
        "plant_paper": P_paper,
        "loop_paper": L_paper,
        "loop_ours": C * P_impl,
        "zpk": zpk(P),
        "zpk_implemented": zpk(P_impl),
        "zpk_paper": zpk(P_paper),
        "margins_plant": margins(P),
        "margins_paper_plant": margins(P_paper),
        "margins_paper_half_gain": margins(0.5 * P_paper),
        "margins_paper_loop": margins(L_paper),
        "margins_pid": margins(C * lag_factor(lag, ts) * P),
        "margins_pid_implemented": margins(C * P_impl),
        "margins_pid_paper_plant": margins(C * lag_factor(lag, ts) * P_paper),
        "step_pid": closed_loop_step(P, C * lag_factor(lag, ts)),
        "step_pid_implemented": closed_loop_step(P_impl, C),
        "step_paper_loop": closed_loop_step(
            lag_factor(PAPER_LOOP["lag"], ts) * P_paper,
            pid_transfer_function(PAPER_LOOP["kp"], PAPER_LOOP["ki"], 0.0, ts),
        ),
        "depth_rate_per_delta": depth_rate_per_delta(lin),
        "gains": tuple(gains),
        "kq": kq,
        "ts": ts,
        "continuous_poles": np.linalg.eigvals(reduced_dive_plane(lin)[0]),
    }
    if out_dir is not None:
        out["plots"] = save_plots(out, out_dir)
    return out


def save_plots(result: dict, out_dir: str | Path) -> list[str]:
    """Root locus and Bode plots (matplotlib Agg) of the plants and loops → PNG files; and the Bode of the
    paper's loop beside ours with the paper's margins marked (bode_loops.png)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for name, sys in (
        ("plant", result["plant"]),
        ("paper_plant", result["plant_paper"]),
        ("paper_loop", result["loop_paper"]),
        ("loop_implemented", result["loop_ours"]),
    ):
        plt.figure()
        control.root_locus_plot(sys, grid=True)
        plt.title(f"root locus: {name}")
        f = out / f"root_locus_{name}.png"
        plt.savefig(f, dpi=100)
        plt.close("all")
        files.append(str(f))
    files.append(str(bode_loops_plot(result, out / "bode_loops.png")))
    return files


def bode_loops_plot(result: dict, path: str | Path, dpi: int = 80) -> Path:
    """One Bode figure: the paper's loop (eq. 6.3 × PI × lag) and ours (the same controller on our implemented
    plant), with the paper's reported GM and PM marked at their frequencies."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ts = result["ts"]
    w = np.geomspace(0.01, np.pi / ts * 0.999, 600)
    fig, (ax_m, ax_p) = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5))
    for key, label in (("loop_paper", "paper: eq. 6.3 × PI × lag"), ("loop_ours", "ours: identified vehicle")):
        sys = result[key]
        resp = np.asarray(sys(np.exp(1j * w * ts)), dtype=complex)
        ax_m.semilogx(w, 20 * np.log10(np.abs(resp)), label=label)
        ax_p.semilogx(w, np.degrees(np.unwrap(np.angle(resp))) % 360 - 360, label=label)
    p = PAPER_MARGINS
    ax_m.axhline(0.0, color="0.6", lw=0.8)
    ax_p.axhline(-180.0, color="0.6", lw=0.8)
    ax_m.plot([p["wg"], p["wg"]], [0, -p["gm_db"]], "k-", lw=2, label=f"paper GM {p['gm_db']} dB @ {p['wg']}")
    ax_p.plot([p["wp"], p["wp"]], [-180, -180 + p["pm_deg"]], "k-", lw=2, label=f"paper PM {p['pm_deg']}° @ {p['wp']}")
    ax_p.legend(fontsize=8)
    return finish_bode_figure(fig, ax_m, ax_p, ("|L| [dB]", "arg L [deg]"), path, dpi)


def finish_bode_figure(fig, ax_m, ax_p, ylabels: tuple[str, str], path: str | Path, dpi: int) -> Path:
    """Label, grid and save a two-panel Bode figure (magnitude, phase against ω), legend on the magnitude."""
    import matplotlib.pyplot as plt

    ax_m.set_ylabel(ylabels[0])
    ax_p.set_ylabel(ylabels[1])
    ax_p.set_xlabel("ω [rad/s]")
    ax_m.legend(fontsize=8)
    ax_m.grid(True, which="both", lw=0.3)
    ax_p.grid(True, which="both", lw=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return Path(path)


def _fmt_margins(m: dict) -> str:
    return f"GM {m['gm_db']:.2f} dB at {m['wg']:.3f} rad/s, PM {m['pm_deg']:.2f} deg at {m['wp']:.3f} rad/s"


def format_report(r: dict) -> str:
    """Human-readable summary of stability_analysis (used by tools/nrl_stability.py)."""
    lin = r["linear"]
    t = r["trim"]
    n = r["nominal"]
    p = r["params"]
    np_opts = dict(precision=4, suppress_small=True, max_line_width=120)
    lines = [
        f"W = {p.weight:.4f} N, B = {p.buoyancy:.4f} N, W - B = {p.net_weight:.4f} N; moving mass {p.mass:.4f} kg;"
        f" r_G = {np.round(1e3 * p.r_G, 3)} mm, r_B = {np.round(1e3 * p.r_B, 3)} mm,"
        f" r_M = {np.round(1e3 * p.r_M, 3)} mm",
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
        f"steady depth rate per unit δ (lift and thrust) = {r['depth_rate_per_delta']:.4f} m/s",
    ]
    for key, label in (
        ("zpk", "ours (eq. 6.2 form)"),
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
        ("margins_paper_loop", "paper's loop reproduced (eq. 6.3 × PI × lag, PAPER_LOOP)"),
        ("margins_pid", "controller × lag × our plant (eq. 6.2 form)"),
        ("margins_pid_implemented", "controller × our implemented plant"),
        ("margins_pid_paper_plant", "controller × lag × paper plant"),
    ):
        lines.append(f"margins {label}: {_fmt_margins(r[key])}")
    lines.append(f"margins paper's loop (reported): {_fmt_margins(PAPER_MARGINS)}")
    kp, ki, kd = r["gains"]
    for key, label in (
        ("step_pid", "eq. 6.2 plant"),
        ("step_pid_implemented", "implemented plant"),
        ("step_paper_loop", "the paper's loop"),
    ):
        s = r[key]
        lines.append(
            f"linear unit step, Kp={kp:g} Ki={ki:g} Kd={kd:g}, {label}: overshoot {s['overshoot_pct']:.1f} %,"
            f" 5 % settling {s['settling_s']:.0f} s"
        )
    return "\n".join(lines)


PI_KP_GRID = np.arange(0.30, 0.701, 0.02)
PI_KI_GRID = np.arange(0.0, 0.1001, 0.005)


def pi_without_lag(
    kp_values=PI_KP_GRID, ki_values=PI_KI_GRID, pm_range=(49.0, 51.5)
) -> tuple[float, float, dict] | None:
    """Of the PIs on the grid whose loop with eq. 6.3 alone has a PM in ``pm_range``, the one with the lowest
    phase crossover: (Kp, Ki, margins). Without a lag none reaches the paper's 0.681 rad/s."""
    best = None
    for kp in kp_values:
        for ki in ki_values:
            mm = margins(pid_transfer_function(float(kp), float(ki), 0.0) * paper_transfer_function(), points=2000)
            if pm_range[0] <= mm["pm_deg"] <= pm_range[1] and (best is None or mm["wg"] < best[2]["wg"]):
                best = (float(kp), float(ki), mm)
    return best


def paper_loop_report(ki_max: bool = False) -> tuple[str, dict]:
    """The paper's loop: the fit of (Kp, Ki, τ) to its four margins beside the stored PAPER_LOOP, the margins of
    the stored loop (the JSON of ``--paper-loop --json``), the best PI without a lag, and with ``ki_max`` the
    largest Ki the margins tolerate (a bisection of refits, about half a minute)."""
    fitted = fit_paper_loop()
    m = margins(paper_loop(PAPER_LOOP["kp"], PAPER_LOOP["ki"], PAPER_LOOP["lag"]))
    p = PAPER_MARGINS
    lines = [
        "The paper's loop: eq. 6.3 × PI (backward Euler, as depth_control) × loop lag (1 - τ/Ts) + (τ/Ts) z⁻¹",
        f"  fit to the four reported margins: Kp = {fitted['kp']:.4f} 1/m, Ki = {fitted['ki']:.2e} 1/(m s), "
        f"τ = {fitted['lag']:.4f} s; errors in tolerance units (0.3 dB, 3 %, 1°, 3 %): "
        + ", ".join(f"{k} {v:+.3f}" for k, v in fitted["errors"].items()),
        f"  stored PAPER_LOOP: Kp = {PAPER_LOOP['kp']}, Ki = {PAPER_LOOP['ki']}, τ = {PAPER_LOOP['lag']} s",
        f"  margins of the stored loop: {_fmt_margins(m)}",
        f"  paper (Fig. 9):             {_fmt_margins(p)}",
        f"  differences: GM {m['gm_db'] - p['gm_db']:+.3f} dB, wg {100 * (m['wg'] / p['wg'] - 1):+.2f} %, "
        f"PM {m['pm_deg'] - p['pm_deg']:+.3f} deg, wp {100 * (m['wp'] / p['wp'] - 1):+.2f} %",
    ]
    if ki_max:
        k = paper_loop_ki_max()
        lines.append(f"  largest Ki still within all four tolerances (Kp, τ refitted): {k:.4f} 1/(m s)")
    best = pi_without_lag()
    if best is not None:
        lines.append(
            f"  without a lag: of the PIs (Kp 0.30-0.70, Ki 0-0.10) with PM 49-51.5°, the lowest phase crossover is"
            f" {best[2]['wg']:.3f} rad/s (Kp {best[0]:.2f}, Ki {best[1]:.3f}; {_fmt_margins(best[2])}),"
            f" against the paper's {p['wg']} rad/s"
        )
    return "\n".join(lines), {"gm_db": m["gm_db"], "gm_freq": m["wg"], "pm_deg": m["pm_deg"], "pm_freq": m["wp"]}


def lag_scan_report(lags=(0.0, 0.1, PAPER_LOOP["lag"], 0.25, 0.5)) -> str:
    """The lag's candidates against the margins: for each τ, the Kp (Ki = 0) that gives eq. 6.3's loop the paper's
    GM of 17.2 dB, and the other three margin numbers it then has. Only τ near 0.166 s also puts the phase
    crossover at 0.681 rad/s: a lag of a whole stroke's mean (0.25 s) or of a whole sample's (0.5 s) does not."""
    from scipy.optimize import brentq

    lines = ["the lag against the margins (Kp set for GM 17.2 dB, Ki = 0):"]
    for lag in lags:
        kp = brentq(lambda k, t=lag: margins(paper_loop(k, 0.0, t))["gm_db"] - PAPER_MARGINS["gm_db"], 0.1, 2.0)
        m = margins(paper_loop(kp, 0.0, lag))
        dwg, dwp = 100 * (m["wg"] / PAPER_MARGINS["wg"] - 1), 100 * (m["wp"] / PAPER_MARGINS["wp"] - 1)
        lines.append(
            f"  τ = {lag:.4f} s: Kp {kp:.4f}, GM at {m['wg']:.3f} rad/s ({dwg:+.1f} %),"
            f" PM {m['pm_deg']:.2f} deg at {m['wp']:.3f} rad/s ({dwp:+.1f} %)"
        )
    return "\n".join(lines)


def lag_shape_report(params: NRLParameters, lag: float = PAPER_LOOP["lag"]) -> str:
    """The margins fix the lag's mean, not its shape: on our identified plant, the controller's loop with an exact
    input delay τ (modified z-transform) beside the first-order approximation (1 - f) + f z⁻¹."""
    lin = linearise_dive_plane(params)
    C = pid_transfer_function(PAPER_LOOP["kp"], PAPER_LOOP["ki"], 0.0)
    exact = margins(C * implemented_depth_plant(lin, sampling="instant", lag=lag))
    approx = margins(C * lag_factor(lag) * implemented_depth_plant(lin, sampling="instant", lag=0.0))
    return (
        f"lag τ = {lag:.4f} s on our plant: exact delay {_fmt_margins(exact)}; (1 - f) + f z⁻¹ {_fmt_margins(approx)}"
    )


def depth_step_report(
    gains: tuple[float, float, float] = DEFAULT_GAINS,
    step: float = 1.0,
    t_final: float = 80.0,
    params: NRLParameters | None = None,
) -> str:
    """Overshoot and 5 cm settling of the ``step`` depth change, nonlinear vs linearised (mean fin forces), with
    the δ history, then the same for a 2 cm small-signal step; and the paper's loop on eq. 6.3 for comparison."""
    params = params or parameter_set()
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
            at_limit = r["control_t"][(r["control_delta"] == 0.0) | (r["control_delta"] == 1.0)]
            limit = f"δ at a limit at {at_limit.size} samples" if at_limit.size else "δ never at a limit"
            lines.append(
                f"{size:g} m depth step, {label}: overshoot {m['overshoot_pct']:.2f} %, settling (±5 %) "
                f"{m['settling_s']:.1f} s, depth at 60 s {z60:.4f} m; {limit}; δ in [{r['control_delta'].min():.3f}, "
                f"{r['control_delta'].max():.3f}]; u at 20 s {np.interp(20.0, t, r['x'][:, 3]):.4f} m/s"
            )
        diff = float(np.max(np.abs(runs["dive"]["z"] - runs["linear"]["z"])))
        lines.append(
            f"max |nonlinear - linearised| depth over {t_end:g} s: {diff:.4f} m ({diff / size:.1%} of the step)"
        )
    s = closed_loop_step(
        lag_factor(PAPER_LOOP["lag"]) * paper_transfer_function(),
        pid_transfer_function(PAPER_LOOP["kp"], PAPER_LOOP["ki"], 0.0),
    )
    lines.append(
        f"the paper's loop on eq. 6.3 (python-control): overshoot {s['overshoot_pct']:.2f} %, settling (±5 %) "
        f"{s['settling_s']:.0f} s"
    )
    return "\n".join(lines)


def budget_report(params: NRLParameters) -> str:
    """The mass budget's table and the three centres."""
    mp = mass_properties(params)
    lines = [
        f"{'part':<64s} {'n':>2s} {'mass g':>8s} {'vol cm3':>8s} {'x mm':>7s} {'y mm':>7s} {'z mm':>7s}",
    ]
    for row in budget_table(params):
        lines.append(
            f"{row['part']:<64s} {row['count']:>2d} {row['mass_g']:8.1f} {row['volume_cm3']:8.1f} {row['x_mm']:7.1f}"
            f" {row['y_mm']:7.1f} {row['z_mm']:7.2f}"
        )
    lines += [
        f"solids: {1e3 * mp.solid_mass:.1f} g (2.2 lb = 997.9 g), displaced {1e6 * mp.displaced_volume:.1f} cm³:"
        f" W = {mp.weight:.4f} N, B = {mp.buoyancy:.4f} N, W - B = {mp.net_weight:.4f} N",
        f"entrained water {1e6 * mp.flooded_volume:.1f} cm³; moving mass (M_RB) {mp.moving_mass:.4f} kg",
        f"centre of gravity r_G = {np.round(1e3 * mp.r_G, 3)} mm, centre of buoyancy r_B = {np.round(1e3 * mp.r_B, 3)}"
        f" mm, moving body's centre of mass r_M = {np.round(1e3 * mp.r_M, 3)} mm; BG = "
        f"{1e3 * (mp.r_G[2] - mp.r_B[2]):.3f} mm",
        f"I_O (moving body about O) diag = {np.round(np.diag(mp.inertia_origin), 6)} kg m², I_xz = "
        f"{mp.inertia_origin[0, 2]:.6f}",
    ]
    return "\n".join(lines)


# ---- the sensitivity map -------------------------------------------------------------------------------


def sensitivity_cases(params: NRLParameters, n: int = 7) -> dict[str, list[tuple[float, NRLParameters]]]:
    """The three unknowns swept about ``params`` within their physical ranges: z_G (the trim lead from the top
    skin to the bottom skin), W - B (the hover rib deflection of the budget's closing rule from 0.1 to 0.9: the
    fins' lift range) and the fin root x (-0.06 to +0.09 m, the lead re-trimmed for level hover)."""
    cases: dict[str, list[tuple[float, NRLParameters]]] = {"z_G": [], "W - B": [], "fin_x": []}
    for z in np.linspace(*lead_height_range(params), n):
        q = with_values(params, {"budget.lead_z": float(z)})
        cases["z_G"].append((q.z_G, q))
    for d in np.linspace(0.1, 0.9, n):
        q = with_values(params, {"budget.hover_delta": float(d)})
        cases["W - B"].append((q.net_weight, q))
    for x in np.linspace(-0.06, 0.09, n):
        q = dataclasses.replace(params, fin_x=float(x))
        cases["fin_x"].append((x, q))
    return cases


def sensitivity_map(params: NRLParameters | None = None, n: int = 7, speed_ratio: bool = True) -> dict:
    """Per swept unknown: the margins of the paper's controller on our implemented loop, the margins of our plant
    alone, the steady depth rate per unit δ, and the rigid/flexible open-loop speed ratio (60 s runs, mean
    forces, from rest)."""
    params = params or parameter_set()
    out: dict[str, list[dict]] = {}
    for name, cases in sensitivity_cases(params, n).items():
        rows = []
        for value, q in cases:
            row = {"value": float(value)}
            try:
                m = margins(vehicle_loop(q))
                lin = linearise_dive_plane(q)
                row.update(
                    gm_db=m["gm_db"],
                    pm_deg=m["pm_deg"],
                    wg=m["wg"],
                    wp=m["wp"],
                    depth_rate=depth_rate_per_delta(lin),
                    trim_theta_deg=float(np.degrees(lin["x0"][2])),
                    u0=float(lin["x0"][3]),
                )
            except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
                row["error"] = str(exc)
            if speed_ratio:
                runs = [open_loop_speed(q, d) for d in (0.0, 1.0)]
                row["speed_ratio"] = runs[1]["u"] / runs[0]["u"]
                # a ratio of steady speeds only where both runs end in a stable steady glide (else the vehicle
                # loops or still drifts, and the ratio is of 60 s runs)
                row["steady"] = all(
                    _ends_in_steady_glide(q, d, r["run"]) for d, r in zip((0.0, 1.0), runs, strict=True)
                )
            rows.append(row)
        out[name] = rows
    return out


def _ends_in_steady_glide(params: NRLParameters, delta: float, run: dict) -> bool:
    """Whether the open-loop run at ``delta`` ends within 1 % (speed) and 0.01 rad (pitch) of a stable steady
    glide (identification.glide_stability, from the run's end)."""
    from .identification import glide_stability

    x = run["x"][-1]
    g = glide_stability(params, delta, (x[2], x[3], x[4]))
    return bool(g["exists"] and g["slowest"] < 0 and abs(x[2] - g["theta"]) < 0.01 and abs(x[3] / g["u"] - 1) < 0.01)


def format_sensitivity(result: dict) -> str:
    units = {"z_G": ("z_G [mm]", 1e3), "W - B": ("W - B [N]", 1.0), "fin_x": ("fin x [mm]", 1e3)}
    lines = []
    for name, rows in result.items():
        label, scale = units[name]
        lines.append(f"{label:>12s}  GM [dB]  PM [deg]  wg [rad/s]  wp [rad/s]  depth rate/δ  trim θ [deg]  ratio")
        for r in rows:
            if "error" in r:
                lines.append(f"{r['value'] * scale:12.3f}  {r['error']}")
                continue
            lines.append(
                f"{r['value'] * scale:12.3f}  {r['gm_db']:7.2f}  {r['pm_deg']:8.2f}  {r['wg']:10.3f}  {r['wp']:10.3f}"
                f"  {r['depth_rate']:12.4f}  {r['trim_theta_deg']:12.2f}  {r.get('speed_ratio', float('nan')):5.3f}"
                + ("" if r.get("steady", True) else " (not in a steady glide at 60 s)")
            )
    return "\n".join(lines)


def save_sensitivity_plots(result: dict, path: str | Path, marks: dict | None = None, dpi: int = 70) -> Path:
    """One figure, a column per unknown: GM and PM (top), the speed ratio with the paper's ≈ 2 (bottom);
    ``marks`` = {name: value} draws the parameter set's own value."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    units = {"z_G": ("z_G [mm]", 1e3), "W - B": ("W − B [N]", 1.0), "fin_x": ("fin root x [mm]", 1e3)}
    fig, axes = plt.subplots(2, 3, figsize=(10, 5.2), sharey="row")
    for col, (name, rows) in enumerate(result.items()):
        label, scale = units[name]
        ok = [r for r in rows if "error" not in r]
        x = np.array([r["value"] for r in ok]) * scale
        ax = axes[0, col]
        ax.plot(x, [r["gm_db"] for r in ok], "o-", label="GM [dB]")
        ax.plot(x, [r["pm_deg"] / 5.0 for r in ok], "s-", label="PM [deg] / 5")
        ax.axhline(PAPER_MARGINS["gm_db"], color="C0", ls=":", lw=1, label="paper GM 17.2")
        ax.axhline(PAPER_MARGINS["pm_deg"] / 5.0, color="C1", ls=":", lw=1, label="paper PM 50.3 / 5")
        ax.grid(True, lw=0.3)
        ax2 = axes[1, col]
        xs = np.array([r["value"] for r in rows]) * scale
        ratio = np.array([r.get("speed_ratio", np.nan) for r in rows])
        steady = np.array([r.get("steady", True) for r in rows])
        ax2.plot(xs, ratio, "-", color="C0")
        ax2.plot(xs[steady], ratio[steady], "o", color="C0", label="steady glides")
        ax2.plot(xs[~steady], ratio[~steady], "o", mfc="none", color="C0", label="not in a steady glide at 60 s")
        ax2.axhline(2.0, color="k", ls=":", lw=1, label="paper ≈ 2 (Fig. 6)")
        ax2.set_xlabel(label)
        ax2.grid(True, lw=0.3)
        if marks and name in marks:
            for a in (ax, ax2):
                a.axvline(marks[name] * scale, color="0.5", lw=1)
    axes[0, 0].set_ylabel("margins, paper's controller")
    axes[1, 0].set_ylabel("speed ratio flexible/rigid")
    axes[0, 0].legend(fontsize=7)
    axes[1, 0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return Path(path)


def sensitivity_main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="NRL sensitivity map: margins and speed ratio against z_G, W - B, fin x")
    ap.add_argument("--parameter-set", choices=PARAMETER_SETS, default="identified")
    ap.add_argument("--points", type=int, default=7)
    ap.add_argument("--plot", type=Path, default=None, help="PNG file for the figure")
    ap.add_argument("--json", type=Path, default=None)
    a = ap.parse_args(argv)
    warnings.filterwarnings("ignore", module="control")
    params = parameter_set(a.parameter_set)
    result = sensitivity_map(params, a.points)
    print(
        f"parameter set {a.parameter_set}: z_G = {1e3 * params.z_G:.3f} mm, W - B = {params.net_weight:.4f} N, "
        f"fin x = {1e3 * params.fin_x:.1f} mm"
    )
    print(format_sensitivity(result))
    if a.plot is not None:
        marks = {"z_G": params.z_G, "W - B": params.net_weight, "fin_x": params.fin_x}
        print("plot:", save_sensitivity_plots(result, a.plot, marks))
    if a.json is not None:
        a.json.write_text(json.dumps(result, indent=1))
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="NRL dive-plane stability analysis (paper eq. 5.2-6.3)")
    ap.add_argument("out_dir", nargs="?", default=None, help="folder for the PNG plots (none if omitted)")
    ap.add_argument("--parameter-set", choices=PARAMETER_SETS, default="identified")
    ap.add_argument("--kp", type=float, default=DEFAULT_GAINS[0])
    ap.add_argument("--ki", type=float, default=DEFAULT_GAINS[1])
    ap.add_argument("--kd", type=float, default=DEFAULT_GAINS[2])
    ap.add_argument("--paper-loop", action="store_true", help="fit and check the paper's loop (eq. 6.3, PI, lag)")
    ap.add_argument("--json", type=Path, default=None, help="with --paper-loop: write its margins as JSON")
    ap.add_argument("--ki-max", action="store_true", help="with --paper-loop: the largest Ki within tolerance")
    ap.add_argument("--design", action="store_true", help="run our PID grid search on this vehicle first")
    ap.add_argument("--depth-step", action="store_true", help="also the 1 m depth step, nonlinear vs linear")
    ap.add_argument("--budget", action="store_true", help="also the mass budget and the three centres")
    ap.add_argument("--fin-x", type=float, default=None, help="fin root x [m] instead of the set's (+0.03)")
    a = ap.parse_args(argv)
    warnings.filterwarnings("ignore", module="control")
    if (a.json is not None or a.ki_max) and not a.paper_loop:
        ap.error("--json and --ki-max need --paper-loop")
    gains = (a.kp, a.ki, a.kd)
    params = parameter_set(a.parameter_set)
    if a.fin_x is not None:
        params = dataclasses.replace(params, fin_x=a.fin_x)
    if a.paper_loop:
        text, result = paper_loop_report(ki_max=a.ki_max)
        print(text)
        print(lag_scan_report())
        print(lag_shape_report(params))
        if a.json is not None:
            a.json.write_text(json.dumps(result, indent=1) + "\n")
            print("wrote", a.json)
        return 0
    print(f"vehicle: parameter set {a.parameter_set}, fin_x = {params.fin_x} m; gains Kp, Ki, Kd = {gains}")
    if a.budget:
        print(budget_report(params))
    if a.design:
        d = design_depth_pid(params)
        m, s = d["margins"], d["step"]
        gains = d["gains"]
        print(
            f"design: Kp, Ki, Kd = {gains} of {d['n_candidates']} candidates; linear small-signal step "
            f"overshoot {s['overshoot_pct']:.2f} %, settling (±5 %) {s['settling_s']:.0f} s; {_fmt_margins(m)}"
        )
    r = stability_analysis(params, gains=gains, out_dir=a.out_dir)
    print(format_report(r))
    if a.depth_step:
        print(depth_step_report(gains, params=params))
    for f in r.get("plots", []):
        print("plot:", f)
    return 0
