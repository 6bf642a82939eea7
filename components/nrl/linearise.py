"""Trim, linearisation and dive-plane stability of the NRL vehicle (paper sections 5-6; REFERENCE B3).

- :func:`nominal_point`, :func:`find_trim`, :func:`linearise_dive_plane`, :func:`hover_bias`,
  :func:`numerical_jacobian` (in :mod:`trim`, re-exported here): the operating points — hover bias δ0
  (F̄_L(δ0) = W - B), steady level flight — and the central-difference Jacobians A, B of the nonlinear
  dive-plane model (paper eq. 5.2-5.4), state [x, z, θ, u, w, q], inputs δ, pair forces or body load.
- :func:`depth_transfer_function`: paper eq. 6.2 — the pitch-rate loop closed through the lift slope
  (A' = A - 0.2742 K_q B_L C_q, B' = 0.2742 B_L: δ = δ_c - K_q q, the sign that damps when the lift
  has a pitch arm, as with the default fin roots 3 cm ahead of the CB; with the fins at the CB it changes
  the damping by < 0.1 %), output depth,
  zero-order hold at Ts = 1 s (x is dropped: it feeds nothing back).
- :func:`implemented_depth_plant`: the loop as :mod:`depth_control` runs it — depth and pitch rate
  averaged over the last sample (two whole strokes), K_q applied at the sample instant, δ held (ZOH).
- :func:`margins` (from the frequency response), :func:`design_depth_pid`; :mod:`report` puts it all beside the
  paper (``stability_analysis``, plots).

Sign convention of the transfer functions: more δ → more lift → shallower, so depth/δ has a negative
gain; the printed plants P(z) are depth per unit *reduction* of δ (positive gain like eq. 6.3).
"""

from __future__ import annotations

import math

import control
import numpy as np

from biouuv.step_response import step_metrics

from .depth_control import KQ_DEFAULT, SAMPLINGS, TS_DEFAULT
from .paper_plant import PAPER_LOOP, PAPER_MARGINS, PAPER_TS, paper_polynomials  # noqa: F401 - re-exported
from .parameters import NRLParameters, parameter_set
from .trim import (  # noqa: F401 - re-exported: the analysis API of this module
    REDUCED_STATES,
    STATE_NAMES,
    find_trim,
    hover_bias,
    linearise_dive_plane,
    nominal_point,
    numerical_jacobian,
    pitch_rate_loop,
    reduced_dive_plane,
    zoh_delayed,
)

PAPER_LOOP_TOLERANCES = {"gm_db": 0.3, "wg": 0.03, "pm_deg": 1.0, "wp": 0.03}  # dB, relative, degrees, relative


def depth_transfer_function(lin: dict, kq: float = KQ_DEFAULT, ts: float = TS_DEFAULT, sign: float = -1.0):
    """Paper eq. 6.2-6.3: discrete P(z) = depth / (-δ) with the K_q loop closed (continuous), ZOH at ts
    (:func:`trim.pitch_rate_loop`). Returns (continuous ss, discrete tf)."""
    Ak, Bk, Cz = pitch_rate_loop(lin, kq, sign)
    sysc = control.ss(Ak, Bk, Cz, 0.0)
    sysd = control.sample_system(sysc, ts, method="zoh")
    return sysc, control.minreal(control.ss2tf(sysd), tol=1e-9, verbose=False)


def implemented_discrete_model(lin: dict, ts: float = TS_DEFAULT, sampling: str = "mean", lag: float = 0.0) -> dict:
    """Exact discrete model of the plant as depth_control sees it (no K_q loop): F, G, C_z, C_q.

    The controller's sampling (``depth_control.SampleSchedule``): augment [z, θ, u, w, q] with s = ∫z dt and
    discretise with ZOH (δ held over the sample); with ``sampling`` "mean" the controller sees the averages
    over the last sample z̄_k = (s_k - s_{k-1})/ts and q̄_k = (θ_k - θ_{k-1})/ts (delay states s_{k-1},
    θ_{k-1}), with "instant" the values z_k, q_k at the sample. The fins' actuation lag τ = ``lag`` applies
    δ_{k-1} for the first τ of each sample (trim.zoh_delayed; a delay state keeps δ_{k-1}). State deviations
    from the operating point; input δ - δ0.
    """
    A, _ = reduced_dive_plane(lin)
    B = lin["B_delta"][list(REDUCED_STATES), :]
    n = A.shape[0]
    Aa = np.zeros((n + 1, n + 1))
    Aa[:n, :n] = A
    Aa[n, 0] = 1.0
    Ba = np.vstack([B, [[0.0]]])
    Phi, Gamma0, Gamma1 = zoh_delayed(Aa, Ba, ts, lag)
    N = n + 4
    F = np.zeros((N, N))
    G = np.zeros((N, 1))
    F[: n + 1, : n + 1] = Phi
    F[: n + 1, [n + 3]] = Gamma1  # δ_{k-1} during the lag
    G[: n + 1] = Gamma0
    F[n + 1, n] = 1.0  # s_{k-1}
    F[n + 2, 1] = 1.0  # θ_{k-1}
    G[n + 3, 0] = 1.0  # δ_k, kept for the next sample
    Cz = np.zeros((1, N))
    Cq = np.zeros((1, N))
    if sampling == "mean":
        Cz[0, n], Cz[0, n + 1] = 1.0 / ts, -1.0 / ts
        Cq[0, 1], Cq[0, n + 2] = 1.0 / ts, -1.0 / ts
    elif sampling == "instant":
        Cz[0, 0] = 1.0
        Cq[0, 4] = 1.0
    else:
        raise ValueError(f"unknown sampling {sampling!r}; choose one of {SAMPLINGS}")
    return {"F": F, "G": G, "Cz": Cz, "Cq": Cq, "ts": ts}


def implemented_depth_plant(
    lin: dict,
    kq: float = KQ_DEFAULT,
    ts: float = TS_DEFAULT,
    sign: float = -1.0,
    sampling: str = "mean",
    lag: float = 0.0,
):
    """Discrete plant as depth_control runs it: the sampled depth per unit δ_c reduction, with the sampled
    pitch-rate loop δ_k = δ_c,k - K_q q_k closed (see implemented_discrete_model)."""
    d = implemented_discrete_model(lin, ts, sampling, lag)
    Fk = d["F"] - kq * d["G"] @ d["Cq"]
    sys = control.ss(Fk, sign * d["G"], d["Cz"], 0.0, ts)
    return control.minreal(control.ss2tf(sys), tol=1e-6, verbose=False)


def simulate_discrete_depth_step(
    lin: dict, config, step: float = 1.0, n: int = 100, band: float | None = None, lag: float = 0.0
) -> dict:
    """A ``step`` [m] depth change on the exact discrete linear model with the real DepthController
    (saturation, anti-windup, K_q, its sampling), started bumpless at the operating point, the fins'
    actuation lag ``lag``. Depth in m from trim; settling band ±``band`` m (default 5 % of the step)."""
    from .depth_control import DepthController

    d = implemented_discrete_model(lin, config.ts, config.sampling, lag)
    F, G, Cz, Cq = d["F"], d["G"], d["Cz"], d["Cq"]
    d0 = lin["delta0"]
    ctrl = DepthController(config)
    ctrl.initialise(0.0, d0)
    X = np.zeros(F.shape[0])
    delta = d0
    zbar, deltas = [0.0], [delta]
    for _k in range(1, n + 1):
        X = F @ X + G[:, 0] * (delta - d0)
        z_avg, q_avg = float(Cz[0] @ X), float(Cq[0] @ X)
        delta = ctrl.step(z_avg, q_avg, step)
        zbar.append(z_avg)
        deltas.append(delta)
    t = np.arange(n + 1) * config.ts
    z = np.array(zbar)
    band = 0.05 * abs(step) if band is None else band
    return {"t": t, "z_avg": z, "delta": np.array(deltas), **step_summary(t, z, step, band)}


def step_summary(t: np.ndarray, y: np.ndarray, step: float, band: float = 0.05) -> dict:
    """Overshoot [%] and settling time [s from t[0]] of the response y to a ``step`` from 0 at t[0], settling
    band ±``band`` (:func:`biouuv.step_response.step_metrics`, the scenario checks' definitions: the time of
    the last sample outside the band, inf if the last sample is)."""
    m = step_metrics(t, y, step, band, initial=0.0)
    return {"overshoot_pct": 100.0 * m["overshoot"], "settling_s": m["settling_time"]}


def design_depth_pid(
    params: NRLParameters | None = None,
    kq: float = KQ_DEFAULT,
    ts: float = TS_DEFAULT,
    max_overshoot_pct: float = 20.0,
    min_gm_db: float = 10.0,
    min_pm_deg: float = 45.0,
    kp_grid=None,
    ki_grid=None,
    kd_grid=None,
    step: float = 0.02,
) -> dict:
    """Grid search of (Kp, Ki, Kd) on the linearised, implemented loop (not on the nonlinear model).

    Feasible: the ``step`` depth change on the exact discrete linear model with the controller's
    saturation and anti-windup (simulate_discrete_depth_step) overshoots ≤ max_overshoot_pct and settles
    (±5 % of the step), the linear closed loop is stable and its margins are ≥ (min_gm_db, min_pm_deg).
    Among those the shortest settling time wins, ties broken by the largest phase margin.

    Defaults (chosen for the fins at the CB, fin_x = 0, z_G = 5 mm; unchanged and re-run for the default
    vehicle, fin_x = +0.03 m, z_G = 10 mm, numbers for it):
    - ``step`` = 2 cm, a small-signal step (|Δδ| ≤ Kp·step ≤ 0.24 < the 0.34 from the trim δ to the 0
      limit): a 1 m step saturates δ at 0 for most of its course on the linear model (steady depth rate
      0.061 m/s per unit δ, 0.021 m/s at δ = 0, so ≥ 46 s for the 0.95 m to the 5 cm band) and 1408 of the
      1783 feasible gains tie on its settling (50 s); the small step shapes the loop instead (the paper's
      root-locus/Bode design), and the 1 m step is verified on the nonlinear model.
    - ``min_gm_db`` = 10 dB: room for the loop gain the linear model misses when δ saturates. With the
      fins at the CB the nonlinear depth rate at δ = 0 was 1.86× the linear prediction (5.4 dB); for the
      default vehicle it is 1.16× (0.0224 against 0.0193 m/s in the 1 m step, 1.3 dB).
    - Kp up to 12 m⁻¹ (the fin_x = 0 plant's small gain needed 9.5 for a ≈ 0.2 rad/s crossover; the
      default vehicle's design, Kp 5, lies inside the grid), Kd up to 16 s/m.
    """
    from .depth_control import DepthControllerConfig

    params = params or parameter_set()
    lin = linearise_dive_plane(params)
    P = implemented_depth_plant(lin, kq, ts)
    kp_grid = np.round(np.arange(0.5, 12.01, 0.5), 3) if kp_grid is None else kp_grid
    ki_grid = np.array([0.0, 0.02, 0.05, 0.1, 0.2]) if ki_grid is None else ki_grid
    kd_grid = np.round(np.arange(0.0, 16.01, 1.0), 3) if kd_grid is None else kd_grid
    candidates = []
    for kp in kp_grid:
        for ki in ki_grid:
            for kd in kd_grid:
                cfg = DepthControllerConfig.for_vehicle(params, kp=float(kp), ki=float(ki), kd=float(kd), kq=kq, ts=ts)
                sim = simulate_discrete_depth_step(lin, cfg, step=step)
                if sim["overshoot_pct"] <= max_overshoot_pct and np.isfinite(sim["settling_s"]):
                    candidates.append((sim["settling_s"], (float(kp), float(ki), float(kd)), sim))
    candidates.sort(key=lambda c: c[0])
    best = None
    for settle, gains, sim in candidates:
        if best is not None and settle > best["step"]["settling_s"]:
            break
        L = pid_transfer_function(*gains, ts) * P
        if not np.all(np.abs(control.poles(control.feedback(L, 1))) < 1.0):
            continue
        m = margins(L)
        if m["gm_db"] < min_gm_db or m["pm_deg"] < min_pm_deg:
            continue
        if best is None or m["pm_deg"] > best["margins"]["pm_deg"]:
            best = {"gains": gains, "margins": m, "step": sim}
    if best is None:
        raise RuntimeError("no PID gains on the grid meet the margins and the overshoot limit")
    best["n_candidates"] = len(candidates)
    return best


def paper_transfer_function(ts: float = PAPER_TS):
    """The paper's eq. 6.3 as a python-control discrete TF (:mod:`paper_plant`)."""
    num, den = paper_polynomials()
    return control.tf(num, den, ts)


def lag_factor(lag: float, ts: float = PAPER_TS):
    """(1 - f) + f z⁻¹, f = lag/ts: a lag τ < Ts in a sampled loop whose plant sees the sample mean of its input
    (the input δ_{k-1} for τ, δ_k for the rest: paper_plant.PaperPlant)."""
    f = lag / ts
    return control.tf([1.0 - f, f], [1.0, 0.0], ts)


def paper_loop(kp: float, ki: float, lag: float, ts: float = PAPER_TS):
    """L(z) = C_PI(z) · ((1 - f) + f z⁻¹) · P_6.3(z): the paper's loop with a PI and a loop lag."""
    return pid_transfer_function(kp, ki, 0.0, ts) * lag_factor(lag, ts) * paper_transfer_function(ts)


def paper_loop_errors(m: dict) -> dict:
    """The margins' errors against the paper in units of PAPER_LOOP_TOLERANCES (|e| ≤ 1 is within tolerance)."""
    p, tol = PAPER_MARGINS, PAPER_LOOP_TOLERANCES
    return {
        "gm_db": (m["gm_db"] - p["gm_db"]) / tol["gm_db"],
        "wg": (m["wg"] / p["wg"] - 1.0) / tol["wg"],
        "pm_deg": (m["pm_deg"] - p["pm_deg"]) / tol["pm_deg"],
        "wp": (m["wp"] / p["wp"] - 1.0) / tol["wp"],
    }


def fit_paper_loop(ki: float | None = None, start=(0.5, 0.0, 0.16)) -> dict:
    """Least squares of (Kp, Ki, τ) on the four reported margins in tolerance units (Ki fixed if given);
    Kp in [0.05, 2] 1/m, Ki in [0, 0.5] 1/(m·s), τ in [0, Ts)."""
    from scipy.optimize import least_squares

    def errors(x):
        kp, k_i, lag = (x[0], x[1], x[2]) if ki is None else (x[0], ki, x[1])
        return np.array(list(paper_loop_errors(margins(paper_loop(kp, k_i, lag), points=4000)).values()))

    x0 = np.array(start) if ki is None else np.array([start[0], start[2]])
    lo = [0.05, 0.0, 0.0] if ki is None else [0.05, 0.0]
    hi = [2.0, 0.5, 0.99 * PAPER_TS] if ki is None else [2.0, 0.99 * PAPER_TS]
    sol = least_squares(errors, x0, bounds=(lo, hi), diff_step=1e-4)
    kp, k_i, lag = (sol.x[0], sol.x[1], sol.x[2]) if ki is None else (sol.x[0], ki, sol.x[1])
    m = margins(paper_loop(kp, k_i, lag))
    return {"kp": float(kp), "ki": float(k_i), "lag": float(lag), "margins": m, "errors": paper_loop_errors(m)}


def paper_loop_ki_max(tolerance: float = 1.0, hi: float = 0.2) -> float:
    """The largest Ki for which a refit of (Kp, τ) still keeps all four margins within the tolerances."""
    lo = 0.0
    for _ in range(14):
        mid = 0.5 * (lo + hi)
        e = fit_paper_loop(ki=mid)["errors"]
        lo, hi = (mid, hi) if max(abs(v) for v in e.values()) <= tolerance else (lo, mid)
    return lo


def pid_transfer_function(kp: float, ki: float, kd: float, ts: float = TS_DEFAULT):
    """Discrete PID C(z) = Kp + Ki ts z/(z - 1) + Kd (z - 1)/(ts z) (backward Euler, as depth_control)."""
    z = control.tf([1, 0], [1], ts)
    return kp + ki * ts * z / (z - 1) + kd * (z - 1) / (ts * z)


def margins(loop, w_min: float = 1e-5, points: int = 20000) -> dict:
    """Gain margin (dB) at the phase crossover wg, phase margin (deg) at the gain crossover wp (rad/s) of a
    discrete loop L(z), from its frequency response on the unit circle z = exp(jωTs), 0 < ω < π/Ts.

    Crossings are bracketed on a log grid of ``points`` frequencies from ``w_min`` to the Nyquist frequency
    and refined with Brent's method: the phase crossover where Im L = 0 with Re L < 0 (GM = 1/|L|), the gain
    crossover where |L| = 1 (PM = arg L + 180°, wrapped to (-180°, 180°]). Of several crossings the one closest
    to instability is reported (GM nearest 0 dB, the smallest |PM|), as python-control's ``stability_margins``
    does. The response is evaluated, never the polynomials' roots, so an uncancelled pole/zero pair (or
    python-control switching between its 'poly' and 'frd' methods) cannot change the result.
    """
    from scipy.optimize import brentq

    ts = float(loop.dt)

    def response(w):
        return np.asarray(loop(np.exp(1j * np.asarray(w) * ts)), dtype=complex)

    w = np.geomspace(w_min, np.pi / ts * (1 - 1e-9), points)
    L = response(w)

    def refine(f, values):
        s = np.sign(values)
        return [brentq(f, w[i], w[i + 1], xtol=1e-14, rtol=1e-13) for i in np.flatnonzero(s[:-1] * s[1:] < 0)]

    w180 = [x for x in refine(lambda x: float(response(x).imag), L.imag) if response(x).real < 0]
    wc = refine(lambda x: float(abs(response(x))) - 1.0, np.abs(L) - 1.0)
    gm_db, wg = math.inf, math.nan
    if w180:
        gains = [-20 * np.log10(abs(response(x))) for x in w180]
        i = int(np.argmin(np.abs(gains)))
        gm_db, wg = float(gains[i]), float(w180[i])
    pm, wp = math.inf, math.nan
    if wc:
        phases = [(np.degrees(np.angle(response(x))) % 360.0) - 180.0 for x in wc]
        i = int(np.argmin(np.abs(phases)))
        pm, wp = float(phases[i]), float(wc[i])
    return {"gm_db": gm_db, "wg": wg, "pm_deg": pm, "wp": wp}


def steady_depth_rate(A: np.ndarray, B: np.ndarray) -> float:
    """Steady depth rate per unit input [m/s] of a linear dive plane ẋ = A x + B u with states
    [z, θ, u, w, q] (:func:`trim.reduced_dive_plane`): after a unit input step θ, u, w and q settle
    (x_r = -A_rr⁻¹ B_r) while z, which nothing depends on, integrates at ż = A_zr x_r + B_z. Closed form
    from the state space, no transfer-function algebra; a pitch-rate loop does not change it (q = 0 there)."""
    A, B = np.asarray(A, dtype=float), np.asarray(B, dtype=float).reshape(-1)
    if np.any(A[:, 0] != 0.0):
        raise ValueError("depth must be a pure integrator: column z of A is not zero")
    steady = -np.linalg.solve(A[1:, 1:], B[1:])
    return float(A[0, 1:] @ steady + B[0])


def depth_rate_per_delta(lin: dict) -> float:
    """:func:`steady_depth_rate` of the linearised vehicle per unit δ (lift and thrust, no K_q loop) [m/s]."""
    return steady_depth_rate(reduced_dive_plane(lin)[0], lin["B_delta"][list(REDUCED_STATES), 0])


def zpk(tf) -> dict:
    """Zeros, poles and the leading gain of a (SISO) TF (gain as in eq. 6.3: num/den leading ratio)."""
    num = np.atleast_1d(np.squeeze(tf.num[0][0]))
    den = np.atleast_1d(np.squeeze(tf.den[0][0]))
    nz = np.flatnonzero(np.abs(num) > 1e-14)
    num = num[nz[0] :] if nz.size else num
    return {"gain": float(num[0] / den[0]), "zeros": np.roots(num), "poles": np.roots(den)}


def closed_loop_step(loop_plant, controller, n: int = 120) -> dict:
    """Unit step of the unity-feedback loop controller·plant (discrete): overshoot [%] and settling (5 %)."""
    T = control.feedback(controller * loop_plant, 1)
    k = np.arange(n + 1)
    resp = control.step_response(T, T=k * loop_plant.dt)
    y = np.squeeze(resp.outputs)
    return {"t": k * loop_plant.dt, "y": y, **step_summary(k * loop_plant.dt, y, 1.0)}
