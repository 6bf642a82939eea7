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
centre of pressure, the downwash at the tail, the heave and pitch added-mass factors (within what strip theory
and its three-dimensional correction allow), and the trim lead's height (the ballast position within the
budget; its x stays on the level-hover rule, so the trim keeps the paper's θ0 = 0). The fin lift slope
(0.2742 N, eq. 6.2) is printed and stays fixed. Not identifiable here, and fixed: the cross-flow drag (quadratic
in w and q, no slope at level trim), the profile drag c (u0 depends on k_T / c only), the lead's x.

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
from .mass_budget import SHELL_THICKNESS, BudgetSpec, trim_lead
from .paper_plant import (
    PAPER_IDENTIFIABLE_POLES,
    PAPER_TF_GAIN,
    PAPER_TF_POLES,
    paper_frequency_response,
    paper_polynomials,
)
from .parameters import HULL_HEIGHT, NRLParameters, with_values
from .trim import linearise_dive_plane, pitch_rate_loop, zoh

FREQUENCIES = np.geomspace(0.01, 3.0, 40)  # rad/s, below the Nyquist frequency π/Ts
REGULARISATION = 0.1  # λ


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


# the trim lead sheet's centre at the inside of a skin
_INNER_HALF_HEIGHT = 0.5 * HULL_HEIGHT - SHELL_THICKNESS - 0.5 * BudgetSpec().lead_thickness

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
    FreeParameter(
        "budget.lead_z",
        "z_lead",
        -_INNER_HALF_HEIGHT,
        _INNER_HALF_HEIGHT,
        "the trim lead anywhere between the inside of the top skin and the bottom skin (the hull is 33 mm high)",
    ),
)

NOT_IDENTIFIED = (
    ("coefficients.crossflow_cd", "quadratic in w and q: zero slope at level trim, no trace in eq. 6.3"),
    ("coefficients.drag_c", "u0 depends on k_T / c only: k_T stands for both"),
    ("budget.lead_x", "kept on the level-hover rule, so the trim has the paper's θ0 = 0 (section 5)"),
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
    thrust_starts=(0.3, 1.0, 3.0),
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
