"""System identification of the NRL vehicle against the paper's eq. 6.3 (the paper lists it as future work).

**Like with like.** Eq. 6.3 is the discrete (Ts = 1 s, zero-order hold) transfer function from the command δ to
depth with the pitch-rate loop K_q = 0.2 closed through the lift slope (eq. 6.2). Ours is discretised the same
way (:func:`model_plant`: trim.pitch_rate_loop, trim.zoh) before any comparison. Two of eq. 6.3's zeros
(−1.153 and −0.0119) are sampling zeros (a ZOH of a relative-degree-3 plant makes them; ours has its own),
and its pole at 0.761 cancels a zero at 0.761: that mode is invisible from δ to depth and cannot be
identified. The comparison is therefore the frequency response over 0.01-3 rad/s (below the Nyquist frequency
π rad/s), which contains all of that without having to pair roots:

    r(ω) = ln(P_model(e^{jωTs}) / P_6.3(e^{jωTs}))  (real part: log magnitude ratio, imaginary: phase error)

**What may move** (:data:`FREE_PARAMETERS`, each within a physical bound with its source): the thrust scale k_T
(it sets the trim speed u0, which the paper does not state), the hull's and the tails' lift slopes, the hull's
centre of pressure, the downwash at the tail, and the heave and pitch added-mass factors (within what strip
theory and its three-dimensional correction allow). The fin lift slope (0.2742 N, eq. 6.2) is printed and stays
fixed. Not identifiable here, and fixed: the cross-flow drag (quadratic in w and q, no slope at level trim), the
profile drag c (u0 depends on k_T / c only). The ballast position within the budget is pinned by the paper
itself: its x by the level trim (θ0 = 0, section 5), its height by the stable open loop (section 6.2, Fig. 6):
the trim lead on the bottom skin; raised by 7 mm, where a fit with it free goes, the open-loop glide at δ = 1
loses its equilibrium (:func:`glide_stability`).

**How.** Bounded, regularised least squares (scipy ``least_squares``, trust-region reflective):
minimise Σ|r(ω_i)|²/N + λ² Σ((p − p_est)/s)², s the half-width of each bound, from several starts.
:func:`identifiability` reports the Jacobian's singular values, the parameters at their bounds, the
correlations, and how the summary numbers (gain, poles) depend on each parameter.

**Summary numbers** (:func:`plant_summary`): the steady depth rate per unit δ (eq. 6.3: 0.467 m/s, its
integrator residue), the first Markov parameter (the depth one sample after a unit δ step: eq. 6.3's leading
coefficient 0.0595 m), and the poles. The first Markov parameter is fixed by the heave inertia the lift has to
accelerate, not by the damping (y₁ ≈ k Ts² / (2 m_heave) for k = 0.2742 N): eq. 6.3's implies about 2.3 kg,
against the flooded vehicle's moving mass plus external heave added mass (8.7-11.2 kg within the bounds): the reason
the fit cannot reach eq. 6.3's gain within the physical bounds (:func:`heave_inertia_evidence`).

This module runs in the tool (``python tools/nrl_identify.py``), never in the test suite; the identified values
are stored in :data:`parameters.IDENTIFIED_VALUES`.
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from .depth_control import KQ_DEFAULT, TS_DEFAULT
from .mass_budget import trim_lead
from .paper_plant import (
    PAPER_IDENTIFIABLE_POLES,
    PAPER_TF_GAIN,
    PAPER_TF_POLES,
    paper_frequency_response,
    paper_polynomials,
)
from .parameters import IDENTIFIED_VALUES, NRLParameters, with_values
from .trim import fin_tau3, linearise_dive_plane, numerical_jacobian, pitch_rate_loop, zoh

FREQUENCIES = np.geomspace(0.01, 3.0, 40)  # rad/s, below the Nyquist frequency π/Ts
REGULARISATION = 0.1  # λ
IDENTIFIED = IDENTIFIED_VALUES  # the stored result (parameters.py), which the fit reproduces


@dataclass(frozen=True)
class FreeParameter:
    """A parameter the identification may move: its field path in NRLParameters, its bounds and their source."""

    path: str
    symbol: str
    lower: float
    upper: float
    bound_source: str

    def estimate(self, params: NRLParameters) -> float:
        """The value in ``params`` (the trim lead's position by the budget's rule when the field is None)."""
        value = params
        for name in self.path.split("."):
            value = getattr(value, name)
        if value is None and self.path in ("budget.lead_x", "budget.lead_z"):
            return float(trim_lead(params).position["xz".index(self.path[-1]) * 2])
        return float(value)


FREE_PARAMETERS: tuple[FreeParameter, ...] = (
    FreeParameter(
        "fins.thrust_scale",
        "k_T",
        0.1,
        4.0,
        "F̄_T(1) from 0.024 to 0.96 N: between a twentieth of and twice the printed lift at δ = 1 (0.47 N, "
        "eq. 6.2); flapping fins make thrust and lift of one order",
    ),
    FreeParameter(
        "coefficients.lift_slope_factor",
        "f_L",
        0.5,
        1.2,
        "× slender-plate π AR/2 = 0.846/rad; Helmbold gives 0.92×; a 5:1 thick box with blunt edges loses "
        "lift (half as the lower bound), its thickness may add up to 20 %",
    ),
    FreeParameter(
        "coefficients.tail_lift_slope_factor",
        "f_T",
        0.5,
        1.2,
        "× Helmbold's slope of the tail plates (AR 3 and 1), in the hull's wake: the same margins as f_L",
    ),
    FreeParameter(
        "coefficients.centre_of_pressure_from_nose",
        "x_cp/L",
        0.10,
        0.30,
        "thin-plate quarter chord; low-aspect-ratio plates measure 0.15-0.25 c; widened by 0.05 each way",
    ),
    FreeParameter(
        "coefficients.downwash_gradient",
        "dε/dα",
        0.0,
        1.0,
        "none (0) to the lifting line's far-field value 2 C_Lα/(π AR) = 1.0",
    ),
    FreeParameter(
        "added_mass.heave",
        "f_Zẇ",
        0.70,
        1.0,
        "strip theory (1) to Lamb's exact elliptic disk of the hull's planform (0.81) lowered 0.9× for a "
        "rectangle's corners",
    ),
    FreeParameter(
        "added_mass.pitch",
        "f_Mq̇",
        0.55,
        1.0,
        "strip theory (1) to Lamb's exact elliptic disk (0.63) lowered 0.9× for the corners",
    ),
)

NOT_IDENTIFIED = (
    ("coefficients.crossflow_cd", "quadratic in w and q: zero slope at level trim, no trace in eq. 6.3"),
    ("coefficients.drag_c", "u0 depends on k_T / c only: k_T stands for both"),
    ("budget.lead_x", "kept on the level-hover rule, so the trim has the paper's θ0 = 0 (section 5)"),
    (
        "budget.lead_z",
        "on the bottom skin: raised by 7 mm (where the free fit goes) the open-loop glide at δ = 1 has no "
        "equilibrium and the vehicle loops, against section 6.2 (stable open loop, Fig. 6): glide_stability",
    ),
    ("fins.lift_mean", "printed (eq. 6.2: 0.1914 + 0.2742 δ)"),
)


@dataclass(frozen=True)
class DiscretePlant:
    """x_{k+1} = Φ x_k + Γ u_k, y_k = C x_k: our eq. 6.2-6.3 plant (states [z, θ, u, w, q], u = −Δδ)."""

    Phi: np.ndarray
    Gamma: np.ndarray
    C: np.ndarray
    ts: float
    lin: dict

    def frequency_response(self, w: np.ndarray = FREQUENCIES) -> np.ndarray:
        n = self.Phi.shape[0]
        out = []
        for z in np.exp(1j * np.asarray(w) * self.ts):
            out.append((self.C @ np.linalg.solve(z * np.eye(n) - self.Phi, self.Gamma))[0, 0])
        return np.array(out)


def model_plant(params: NRLParameters, kq: float = KQ_DEFAULT, ts: float = TS_DEFAULT) -> DiscretePlant:
    """Our plant the way eq. 6.3 is made: linearised at the level-flight trim, K_q loop closed (eq. 6.2), ZOH."""
    lin = linearise_dive_plane(params)
    Ak, Bk, Cz = pitch_rate_loop(lin, kq)
    Phi, Gamma = zoh(Ak, Bk, ts)
    return DiscretePlant(Phi, Gamma, Cz, ts, lin)


def plant_summary(plant: DiscretePlant) -> dict:
    """Steady depth rate per unit δ [m/s], first Markov parameter [m], and the poles: the integrator, the
    surge mode (its eigenvector is mostly u: decoupled from a lift input at level trim, like eq. 6.3's
    cancelled 0.761) and the heave-pitch poles (eq. 6.3's identifiable 0.768, 0.368, 0.121)."""
    Phi, Gamma, C = plant.Phi, plant.Gamma, plant.C
    n = Phi.shape[0]
    # depth (index 0) is the integrator, nothing depends on it: after a unit step the other states settle at
    # x_r = (1 - Φ_rr)⁻¹ Γ_r and depth grows by Φ_0r x_r + Γ_0 per sample
    steady = np.linalg.solve(np.eye(n - 1) - Phi[1:, 1:], Gamma[1:, 0])
    rate = float(Phi[0, 1:] @ steady + Gamma[0, 0]) / plant.ts
    values, vectors = np.linalg.eig(Phi)
    integrator = int(np.argmin(np.abs(values - 1.0)))
    others = [i for i in range(n) if i != integrator]
    surge = max(others, key=lambda i: abs(vectors[2, i]) / np.linalg.norm(vectors[1:, i]))
    heave_pitch = sorted((values[i] for i in others if i != surge), key=lambda v: -abs(v))
    return {
        "depth_rate": rate,
        "first_markov": float((C @ Gamma)[0, 0]),
        "surge_pole": complex(values[surge]),
        "heave_pitch_poles": [complex(v) for v in heave_pitch],
    }


def paper_summary(ts: float = TS_DEFAULT) -> dict:
    """The same numbers for eq. 6.3: the integrator's residue / Ts, the leading coefficient, the poles."""
    others = [p for p in PAPER_TF_POLES if p != 1.0]
    num, _ = paper_polynomials()
    rate = float(np.polyval(num, 1.0) / np.polyval(np.poly(others), 1.0)) / ts
    return {
        "depth_rate": rate,
        "first_markov": PAPER_TF_GAIN,
        "surge_pole": complex(0.761),
        "heave_pitch_poles": [complex(p) for p in PAPER_IDENTIFIABLE_POLES],
    }


def pole_distance(ours: list[complex], paper: list[complex]) -> tuple[float, list[tuple[complex, complex]]]:
    """Largest z-plane distance between the heave-pitch poles under their best pairing (of all orders)."""
    best = None
    for perm in itertools.permutations(ours):
        pairs = list(zip(perm, paper, strict=True))
        d = max(abs(a - b) for a, b in pairs)
        if best is None or d < best[0]:
            best = (d, pairs)
    return best


def frequency_response_error(plant: DiscretePlant, w: np.ndarray = FREQUENCIES) -> dict:
    """r(ω) and its RMS in dB (magnitude) and degrees (phase) against eq. 6.3."""
    r = np.log(plant.frequency_response(w) / paper_frequency_response(w, plant.ts))
    return {
        "r": r,
        "rms_db": float(np.sqrt(np.mean((20.0 / np.log(10.0) * r.real) ** 2))),
        "rms_deg": float(np.sqrt(np.mean(np.degrees(r.imag) ** 2))),
        "max_db": float(np.max(np.abs(20.0 / np.log(10.0) * r.real))),
        "max_deg": float(np.max(np.abs(np.degrees(r.imag)))),
    }


def _vector(params: NRLParameters, free=FREE_PARAMETERS) -> np.ndarray:
    return np.array([p.estimate(params) for p in free])


def _params(values: np.ndarray, base: NRLParameters, free=FREE_PARAMETERS) -> NRLParameters:
    return with_values(base, {p.path: float(v) for p, v in zip(free, values, strict=True)})


def residuals(values: np.ndarray, base: NRLParameters, lam: float = REGULARISATION, free=FREE_PARAMETERS) -> np.ndarray:
    """[Re r(ω_i), Im r(ω_i)]/√N, then λ (p − p_est)/s: the vector whose squared norm the fit minimises."""
    estimate = _vector(base, free)
    half = np.array([0.5 * (p.upper - p.lower) for p in free])
    prior = lam * (np.asarray(values) - estimate) / half
    try:
        r = frequency_response_error(model_plant(_params(values, base, free)))["r"]
    except (RuntimeError, ValueError, np.linalg.LinAlgError):
        r = np.full(FREQUENCIES.size, 10.0 + 10.0j)  # no trim: far from everything
    return (
        np.concatenate([r.real, r.imag]) / np.sqrt(r.size)
        if lam == 0
        else np.concatenate([r.real / np.sqrt(r.size), r.imag / np.sqrt(r.size), prior])
    )


def fit(
    base: NRLParameters | None = None,
    lam: float = REGULARISATION,
    free=FREE_PARAMETERS,
    thrust_starts=(0.3, 1.0, 3.0, 4.0),
) -> dict:
    """The bounded, regularised fit from several starts (k_T varied: the strongest lever); the best of them."""
    base = base or NRLParameters()
    lo = np.array([p.lower for p in free])
    hi = np.array([p.upper for p in free])
    x_est = np.clip(_vector(base, free), lo, hi)
    runs = []
    for k in thrust_starts:
        x0 = x_est.copy()
        x0[[p.path for p in free].index("fins.thrust_scale")] = k
        sol = least_squares(
            residuals, x0, bounds=(lo, hi), args=(base, lam, free), x_scale=0.5 * (hi - lo), diff_step=1e-3
        )
        runs.append(sol)
    best = min(runs, key=lambda s: s.cost)
    return {
        "values": {p.path: float(v) for p, v in zip(free, best.x, strict=True)},
        "cost": float(best.cost),
        "starts": [(float(k), float(s.cost), int(s.nfev)) for k, s in zip(thrust_starts, runs, strict=True)],
        "lam": lam,
    }


def identifiability(values: dict[str, float], base: NRLParameters | None = None, free=FREE_PARAMETERS) -> dict:
    """Local identifiability at ``values``: the frequency-response residual's Jacobian with respect to the
    parameters scaled by their half-bounds (central differences, 1 % of the half-bound), its singular values
    and the direction of the smallest, the parameters at a bound (within 0.5 %), the correlation matrix of the
    interior parameters ((JᵀJ)⁻¹ normalised), and each parameter's effect on the depth rate and the first
    Markov parameter (relative change per half-bound)."""
    base = base or NRLParameters()
    x = np.array([values[p.path] for p in free])
    half = np.array([0.5 * (p.upper - p.lower) for p in free])
    J = np.zeros((2 * FREQUENCIES.size, len(free)))
    effect = {}
    for i, p in enumerate(free):
        h = 0.01 * half[i]
        lo_x, hi_x = x.copy(), x.copy()
        lo_x[i] = max(p.lower, x[i] - h)
        hi_x[i] = min(p.upper, x[i] + h)
        span = (hi_x[i] - lo_x[i]) / half[i]
        J[:, i] = (residuals(hi_x, base, 0.0, free) - residuals(lo_x, base, 0.0, free)) / span
        s_hi = plant_summary(model_plant(_params(hi_x, base, free)))
        s_lo = plant_summary(model_plant(_params(lo_x, base, free)))
        s0 = plant_summary(model_plant(_params(x, base, free)))
        effect[p.path] = {
            "depth_rate": (s_hi["depth_rate"] - s_lo["depth_rate"]) / span / s0["depth_rate"],
            "first_markov": (s_hi["first_markov"] - s_lo["first_markov"]) / span / s0["first_markov"],
        }
    _U, sv, Vt = np.linalg.svd(J, full_matrices=False)
    at_bound = {p.path: bool(min(x[i] - p.lower, p.upper - x[i]) <= 0.005 * 2 * half[i]) for i, p in enumerate(free)}
    interior = [i for i, p in enumerate(free) if not at_bound[p.path]]
    corr = None
    if interior:
        Ji = J[:, interior]
        cov = np.linalg.pinv(Ji.T @ Ji)
        d = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
        corr = cov / np.outer(d, d)
    return {
        "singular_values": sv,
        "weakest_direction": {p.path: float(v) for p, v in zip(free, Vt[-1], strict=True)},
        "at_bound": at_bound,
        "interior": [free[i].path for i in interior],
        "correlation": corr,
        "effect": effect,
    }


def glide_stability(params: NRLParameters, delta: float, guess=(0.0, 0.4, 0.0)) -> dict:
    """The open-loop steady glide at a fixed rib deflection δ (paper section 6.2, Fig. 6: rigid δ = 0 and fully
    flexible δ = 1 ribs): u̇ = ẇ = q̇ = 0 solved for (θ, u, w), depth free to change; its dive-plane eigenvalues
    (states θ, u, w, q). ``exists`` False when no equilibrium is found (the vehicle loops)."""
    from scipy.optimize import fsolve

    from .vehicle import VehicleModel

    vm = VehicleModel(params)
    tau = fin_tau3(delta, params)

    def f(y):
        return vm.dive_plane_derivative(np.array([0.0, 0.0, y[0], y[1], y[2], 0.0]), tau)[[3, 4, 5]]

    y, _, ier, _ = fsolve(f, guess, full_output=True, xtol=1e-12)
    x0 = np.array([0.0, 0.0, y[0], y[1], y[2], 0.0])
    eig = np.linalg.eigvals(numerical_jacobian(lambda x: vm.dive_plane_derivative(x, tau), x0)[2:, 2:])
    return {
        "exists": ier == 1 and float(np.max(np.abs(f(y)))) < 1e-9,
        "theta": float(y[0]),
        "u": float(y[1]),
        "w": float(y[2]),
        "eigenvalues": eig,
        "slowest": float(np.max(eig.real)),
    }


def lead_height_evidence(params: NRLParameters, heights=(0.0134, 0.010, 0.008, 0.0065)) -> list[dict]:
    """The open-loop glides at δ = 0 and δ = 1 with the trim lead at several heights (m below O)."""
    rows = []
    for z in heights:
        q = with_values(params, {"budget.lead_z": float(z)})
        rows.append(
            {
                "lead_z": float(z),
                "z_G": q.z_G,
                "rigid": glide_stability(q, 0.0, (-0.3, 0.35, 0.0)),
                "flexible": glide_stability(q, 1.0, (0.4, 0.53, 0.0)),
            }
        )
    return rows


def heave_inertia_evidence(params: NRLParameters, ts: float = TS_DEFAULT) -> dict:
    """The heave inertia a first Markov parameter implies, m ≈ k Ts² / (2 y₁) for the lift slope k: eq. 6.3's
    against ours (whose moving mass + external heave added mass, m + A33, it should recover)."""
    from .added_mass import added_mass_matrix

    k = float(params.fins.lift_mean[1])
    heave = next(p for p in FREE_PARAMETERS if p.path == "added_mass.heave")
    lowest = dataclasses.replace(params, added_mass=dataclasses.replace(params.added_mass, heave=heave.lower))
    ours = plant_summary(model_plant(params, ts=ts))["first_markov"]
    return {
        "paper_implied_kg": k * ts * ts / (2.0 * PAPER_TF_GAIN),
        "ours_implied_kg": k * ts * ts / (2.0 * ours),
        "ours_m_plus_A33_kg": params.mass + float(added_mass_matrix(params)[2, 2]),
        "lowest_m_plus_A33_kg": params.mass + float(added_mass_matrix(lowest)[2, 2]),
    }


def parameter_table(identified: NRLParameters, estimated: NRLParameters | None = None) -> list[dict]:
    """Per free parameter: symbol, path, estimate, identified value, bounds, at a bound, the bound's source."""
    estimated = estimated or NRLParameters()
    rows = []
    for p in FREE_PARAMETERS:
        value = p.estimate(identified)
        half = 0.5 * (p.upper - p.lower)
        rows.append(
            {
                "symbol": p.symbol,
                "path": p.path,
                "estimate": p.estimate(estimated),
                "identified": value,
                "lower": p.lower,
                "upper": p.upper,
                "at_bound": min(value - p.lower, p.upper - value) <= 0.005 * 2 * half,
                "bound_source": p.bound_source,
            }
        )
    return rows


def residual_summary(params: NRLParameters) -> dict:
    """The residuals of one parameter set against eq. 6.3: frequency response (RMS and max, dB and degrees),
    steady depth rate, first Markov parameter, the heave-pitch poles' largest distance, the trim speed u0."""
    plant = model_plant(params)
    ours, paper = plant_summary(plant), paper_summary()
    fr = frequency_response_error(plant)
    dist, pairs = pole_distance(ours["heave_pitch_poles"], paper["heave_pitch_poles"])
    return {
        "rms_db": fr["rms_db"],
        "rms_deg": fr["rms_deg"],
        "max_db": fr["max_db"],
        "max_deg": fr["max_deg"],
        "depth_rate": ours["depth_rate"],
        "depth_rate_paper": paper["depth_rate"],
        "first_markov": ours["first_markov"],
        "first_markov_paper": paper["first_markov"],
        "heave_pitch_poles": ours["heave_pitch_poles"],
        "surge_pole": ours["surge_pole"],
        "pole_distance": dist,
        "pole_pairs": pairs,
        "u0": float(plant.lin["x0"][3]),
        "cost": 0.5 * float(np.sum(residuals(_vector(params), NRLParameters()) ** 2)),
    }


def _fmt_poles(poles) -> str:
    return ", ".join(f"{v.real:.3f}{v.imag:+.3f}j" if abs(v.imag) > 1e-9 else f"{v.real:.3f}" for v in poles)


def format_identification(result: dict) -> str:
    """Text of :func:`identification_run`'s result."""
    lines = ["Free parameters (estimate → identified, bounds; * = at a bound)"]
    for r in result["table"]:
        lines.append(
            f"  {r['symbol']:<8s} {r['path']:<44s} {r['estimate']:9.4g} → {r['identified']:9.4g}"
            f"{'*' if r['at_bound'] else ' '}  [{r['lower']:.4g}, {r['upper']:.4g}]"
        )
    for path, why in NOT_IDENTIFIED:
        lines.append(f"  fixed    {path:<44s} {why}")
    lines.append("Residuals against eq. 6.3 (frequency response over 0.01-3 rad/s; gain; poles)")
    for name in ("estimated", "identified", "fit"):
        if name not in result["residuals"]:
            continue
        s = result["residuals"][name]
        lines.append(
            f"  {name:<10s} FR RMS {s['rms_db']:6.2f} dB {s['rms_deg']:6.2f}°, max {s['max_db']:6.2f} dB "
            f"{s['max_deg']:6.2f}°; depth rate/δ {s['depth_rate']:.4f} m/s (eq. 6.3 {s['depth_rate_paper']:.4f}); "
            f"first Markov {s['first_markov']:.4f} m (eq. 6.3 {s['first_markov_paper']:.4f}); heave-pitch poles "
            f"{_fmt_poles(s['heave_pitch_poles'])} (eq. 6.3 0.768, 0.368, 0.121; largest distance "
            f"{s['pole_distance']:.3f}); surge pole {s['surge_pole'].real:.3f} (eq. 6.3's cancelled 0.761); "
            f"u0 {s['u0']:.3f} m/s; cost {s['cost']:.4f}"
        )
    if "fit" in result:
        f = result["fit"]
        lines.append(
            f"Fit (λ = {f['lam']}): cost {f['cost']:.5f}; starts (k_T, cost, evaluations): "
            + "; ".join(f"{k:g}: {c:.5f}, {n}" for k, c, n in f["starts"])
        )
        worst = max(abs(f["values"][p.path] - IDENTIFIED[p.path]) / (p.upper - p.lower) for p in FREE_PARAMETERS)
        lines.append(f"  largest difference to the stored IDENTIFIED_VALUES: {worst:.2e} of a bound's width")
    if "identifiability" in result:
        i = result["identifiability"]
        lines.append("Identifiability at the identified set (parameters scaled by their half-bounds)")
        lines.append("  singular values of the FR Jacobian: " + ", ".join(f"{v:.3g}" for v in i["singular_values"]))
        lines.append(
            "  weakest direction: "
            + ", ".join(f"{k.split('.')[-1]} {v:+.2f}" for k, v in i["weakest_direction"].items() if abs(v) > 0.1)
        )
        lines.append("  at a bound: " + ", ".join(k.split(".")[-1] for k, v in i["at_bound"].items() if v))
        names = [k.split(".")[-1] for k in i["interior"]]
        if len(names) == 1:
            lines.append(f"  inside its bounds: {names[0]} only (no correlations to report)")
        elif i["correlation"] is not None:
            lines.append(
                "  correlations of the interior parameters: "
                + ", ".join(
                    f"{names[a]}/{names[b]} {i['correlation'][a, b]:+.2f}"
                    for a in range(len(names))
                    for b in range(a + 1, len(names))
                )
            )
        lines.append("  effect per half-bound on the depth rate / first Markov parameter (relative):")
        for k, v in i["effect"].items():
            lines.append(f"    {k:<44s} {v['depth_rate']:+.3f} / {v['first_markov']:+.3f}")
    if "relaxed" in result:
        r = result["relaxed"]
        lines.append("Outside the physical bounds (evidence only, not a parameter set): the fit with wide bounds")
        lines.append("  " + ", ".join(f"{k.split('.')[-1]} {v:.4g}" for k, v in r["values"].items()))
        s = r["residuals"]
        lines.append(
            f"  FR RMS {s['rms_db']:.2f} dB {s['rms_deg']:.2f}°; depth rate/δ {s['depth_rate']:.4f} m/s; first Markov "
            f"{s['first_markov']:.4f} m; heave-pitch poles {_fmt_poles(s['heave_pitch_poles'])}; u0 {s['u0']:.3f} m/s"
        )
    lines.append("The trim lead's height against the open loop (section 6.2: stable at fixed δ; glides at δ = 0 and 1)")
    for row in result["lead_heights"]:
        cells = []
        for key in ("rigid", "flexible"):
            g = row[key]
            cells.append(
                f"{key}: θ {np.degrees(g['theta']):6.2f}°, slowest mode {g['slowest']:+.3f} 1/s"
                if g["exists"]
                else f"{key}: no equilibrium"
            )
        lines.append(
            f"  lead at z = {1e3 * row['lead_z']:5.1f} mm (z_G {1e3 * row['z_G']:5.2f} mm): " + "; ".join(cells)
        )
    h = result["heave_inertia"]
    lines.append(
        f"Heave inertia behind the first Markov parameter (k Ts²/(2 y₁), k = 0.2742 N): eq. 6.3 "
        f"{h['paper_implied_kg']:.2f} kg; ours {h['ours_implied_kg']:.2f} kg (its m + A33 = "
        f"{h['ours_m_plus_A33_kg']:.2f} kg); the lowest m + A33 within the bounds {h['lowest_m_plus_A33_kg']:.2f} kg"
    )
    return "\n".join(lines)


WIDE_BOUNDS = {
    "fins.thrust_scale": (0.01, 30.0),
    "coefficients.lift_slope_factor": (0.05, 2.0),
    "coefficients.tail_lift_slope_factor": (0.05, 3.0),
    "coefficients.centre_of_pressure_from_nose": (0.0, 0.5),
    "coefficients.downwash_gradient": (0.0, 1.5),
    "added_mass.heave": (0.05, 1.5),
    "added_mass.pitch": (0.05, 1.5),
}


def identification_run(refit: bool = True, relaxed: bool = False) -> dict:
    """The identification report: the table, the residuals of both sets (and of a fresh fit), identifiability,
    the heave-inertia evidence and, with ``relaxed``, the fit outside the physical bounds."""
    from .parameters import parameter_set

    estimated, identified = parameter_set("estimated"), parameter_set("identified")
    result: dict = {
        "table": parameter_table(identified, estimated),
        "residuals": {"estimated": residual_summary(estimated), "identified": residual_summary(identified)},
        "heave_inertia": heave_inertia_evidence(identified),
        "lead_heights": lead_height_evidence(identified),
    }
    if refit:
        result["fit"] = fit(estimated)
        fitted = np.array([result["fit"]["values"][p.path] for p in FREE_PARAMETERS])
        result["residuals"]["fit"] = residual_summary(_params(fitted, estimated))
        result["identifiability"] = identifiability(IDENTIFIED, estimated)
    if relaxed:
        wide = tuple(
            dataclasses.replace(p, lower=WIDE_BOUNDS[p.path][0], upper=WIDE_BOUNDS[p.path][1])
            if p.path in WIDE_BOUNDS
            else p
            for p in FREE_PARAMETERS
        )
        r = fit(estimated, free=wide, thrust_starts=(3.0, 10.0))
        q = _params(np.array([r["values"][p.path] for p in wide]), estimated, wide)
        result["relaxed"] = {"values": r["values"], "residuals": residual_summary(q)}
    return result


def save_bode_plot(path, dpi: int = 70):
    """Bode plot of eq. 6.3 beside our estimated and identified plants (ZOH, K_q closed), 0.01-3 rad/s."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .parameters import parameter_set
    from .report import finish_bode_figure  # imported here: report imports from this module inside a function

    w = np.geomspace(0.01, 3.0, 300)
    fig, (am, ap) = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5))
    curves = {"paper eq. 6.3": paper_frequency_response(w)}
    for name in ("estimated", "identified"):
        curves[f"ours, {name}"] = model_plant(parameter_set(name)).frequency_response(w)
    for label, resp in curves.items():
        am.semilogx(w, 20 * np.log10(np.abs(resp)), label=label)
        ap.semilogx(w, np.degrees(np.unwrap(np.angle(resp))), label=label)
    return finish_bode_figure(fig, am, ap, ("|P| [dB, m per unit δ]", "arg P [deg]"), path, dpi)


def main(argv: list[str] | None = None) -> int:
    import argparse
    import json

    ap = argparse.ArgumentParser(description="NRL identification against the paper's eq. 6.3")
    ap.add_argument("--no-fit", action="store_true", help="only the stored sets' residuals (no fit, a few seconds)")
    ap.add_argument("--relaxed", action="store_true", help="also the fit outside the physical bounds (evidence)")
    ap.add_argument("--plot", default=None, help="PNG file: Bode of eq. 6.3 beside our two sets")
    ap.add_argument("--json", default=None, help="write the residuals and the fit as JSON")
    a = ap.parse_args(argv)
    result = identification_run(refit=not a.no_fit, relaxed=a.relaxed)
    print(format_identification(result))
    if a.plot:
        print("plot:", save_bode_plot(a.plot))
    if a.json:

        def plain(o):
            if isinstance(o, complex):
                return [o.real, o.imag]
            if isinstance(o, np.ndarray):
                return o.tolist()
            if isinstance(o, np.generic):
                return o.item()
            raise TypeError(type(o))

        with open(a.json, "w") as fh:
            json.dump(result, fh, default=plain, indent=1)
    return 0
