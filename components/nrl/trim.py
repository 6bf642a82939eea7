"""Operating points and Jacobians of the NRL dive plane (paper section 5, eq. 5.2-5.4; REFERENCE B3).

Split from :mod:`linearise` so that the FMUs that need a trim or a linearisation (VehicleBody's trim
start, LinearDivePlane, DepthController's hover bias) bundle only numpy/scipy code: :mod:`linearise`
adds the python-control analysis on top and re-exports everything here.

- :func:`hover_bias`: δ0 with F̄_L(δ0) = W - B.
- :func:`nominal_point`: hover bias δ0, u0 from F̄_T(δ0) = hull drag, w = q = θ = 0; the model's
  residual there is the paper's constant vector E.
- :func:`find_trim`: exact steady level flight (u̇ = ẇ = q̇ = 0, ż = 0) solving for (u, w, θ, δ). With the
  lift ahead of the CB (the default, REFERENCE B5's x = +0.03 m) the vehicle trims nose-up and flies at
  w = u tanθ (δ = 0.342, θ = 2.87° with z_G = 10 mm); with the fins at the CB (fin_x = 0) it is the
  nominal point (δ = δ0, θ = 0).
- :func:`reduced_dive_plane`, :func:`pitch_rate_loop` (paper eq. 6.2), :func:`zoh`: the state-space pieces the
  transfer functions, the identification and the LinearDivePlane FMU share.
- :func:`linearise_dive_plane`: central-difference Jacobians of the nonlinear dive-plane model
  (vehicle.dive_plane_derivative with the mean fin forces) → A, B (paper eq. 5.2-5.4), state
  [x, z, θ, u, w, q], inputs δ (through both fits), the pair forces (F_T, F_L) or the body load (X, Z, M).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq, fsolve

from .fins import fin_body_load, fin_pair_load, lift_slope, mean_lift, mean_thrust, thrust_slope
from .parameters import NRLParameters
from .vehicle import VehicleModel

STATE_NAMES = ("x", "z", "theta", "u", "w", "q")


def hover_bias(params: NRLParameters) -> float:
    """δ0 with F̄_L(δ0) = W - B (zero pitch, fins alone hold the net weight): (W - B - 0.1914)/0.2742."""
    c = params.fins.lift_mean
    return (params.net_weight - c[0]) / c[1]


def fin_tau3(delta: float, params: NRLParameters) -> np.ndarray:
    """Dive-plane load (X, Z, M) of the fin pair's mean forces at δ."""
    return fin_pair_load(delta, delta, 0.0, params, "mean")[[0, 2, 4]]


def _tau3_forces(thrust: float, lift: float, params: NRLParameters) -> np.ndarray:
    """Dive-plane load (X, Z, M) of pair forces split equally between the fins (eq. 4.8)."""
    f = np.array([0.5 * thrust, 0.0, -0.5 * lift])
    return fin_body_load(f, f, params)[[0, 2, 4]]


def nominal_point(params: NRLParameters, model: VehicleModel | None = None) -> dict:
    """δ0 (hover bias), u0 from F̄_T(δ0) = surge drag at w = θ = 0, and the residual E = f(x0, δ0)."""
    model = model or VehicleModel(params)
    d0 = hover_bias(params)

    def surge(u: float) -> float:
        return model.dive_plane_derivative(np.array([0, 0, 0, u, 0, 0]), fin_tau3(d0, params))[3]

    u0 = brentq(surge, 1e-4, 2.0)
    x0 = np.array([0.0, 0.0, 0.0, u0, 0.0, 0.0])
    E = model.dive_plane_derivative(x0, fin_tau3(d0, params))
    return {"delta": d0, "x": x0, "u": u0, "E": E}


def find_trim(params: NRLParameters, model: VehicleModel | None = None) -> dict:
    """Steady level flight: solve u̇ = ẇ = q̇ = 0 and ż = 0 for (u, w, θ, δ)."""
    model = model or VehicleModel(params)
    nom = nominal_point(params, model)

    def residual(y: np.ndarray) -> np.ndarray:
        u, w, th, d = y
        xd = model.dive_plane_derivative(np.array([0.0, 0.0, th, u, w, 0.0]), fin_tau3(d, params))
        return np.array([xd[3], xd[4], xd[5], xd[1]])

    y, _, ier, msg = fsolve(residual, [nom["u"], 0.0, 0.0, nom["delta"]], full_output=True, xtol=1e-13)
    if ier != 1:
        raise RuntimeError(f"trim did not converge: {msg}")
    u, w, th, d = y
    return {
        "delta": float(d),
        "u": float(u),
        "w": float(w),
        "theta": float(th),
        "x": np.array([0.0, 0.0, th, u, w, 0.0]),
        "residual": float(np.max(np.abs(residual(y)))),
        "thrust": float(mean_thrust(d, params.fins)),
        "lift": float(mean_lift(d, params.fins)),
    }


def numerical_jacobian(f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, rel: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian ∂f/∂x, step rel·max(1, |x_i|)."""
    x = np.asarray(x, dtype=float)
    f0 = np.asarray(f(x))
    J = np.zeros((f0.size, x.size))
    for i in range(x.size):
        h = rel * max(1.0, abs(x[i]))
        e = np.zeros_like(x)
        e[i] = h
        J[:, i] = (np.asarray(f(x + e)) - np.asarray(f(x - e))) / (2 * h)
    return J


def linearise_dive_plane(params: NRLParameters, point: dict | None = None) -> dict:
    """A (6×6), B_delta (6×1), B_forces (6×2, pair thrust and lift), B_tau (6×3), E at an operating point.

    ẋ ≈ A (x - x0) + B (u - u0) + E, E = f(x0, u0) (at a trim only ẋ = u0 cosθ0 + w0 sinθ0 is nonzero).
    Inputs: δ (B_delta, both fits), the pair forces (F_T, F_L) (B_forces), or the external body load
    τ3 = (X, Z, M) [N, N, N·m] at the CB (B_tau, about tau0 = the mean fin load at δ0; this is the input
    of the LinearDivePlane FMU, whose fins come from the PectoralFin FMU as for VehicleBody).
    point: find_trim(...) (default) or nominal_point.
    """
    model = VehicleModel(params)
    pt = point if point is not None else find_trim(params, model)
    x0, d0 = np.asarray(pt["x"], float), float(pt["delta"])
    A = numerical_jacobian(lambda x: model.dive_plane_derivative(x, fin_tau3(d0, params)), x0)
    B_delta = numerical_jacobian(lambda d: model.dive_plane_derivative(x0, fin_tau3(d[0], params)), np.array([d0]))
    T0, L0 = float(mean_thrust(d0, params.fins)), float(mean_lift(d0, params.fins))
    B_forces = numerical_jacobian(
        lambda f: model.dive_plane_derivative(x0, _tau3_forces(f[0], f[1], params)), np.array([T0, L0])
    )
    tau0 = fin_tau3(d0, params)
    B_tau = numerical_jacobian(lambda tau: model.dive_plane_derivative(x0, tau), tau0)
    E = model.dive_plane_derivative(x0, tau0)
    return {
        "A": A,
        "B_delta": B_delta,
        "B_forces": B_forces,
        "B_tau": B_tau,
        "tau0": tau0,
        "E": E,
        "x0": x0,
        "delta0": d0,
        "lift_slope": lift_slope(params.fins),
        "thrust_slope": thrust_slope(d0, params.fins),
    }


REDUCED_STATES = (1, 2, 3, 4, 5)  # [z, θ, u, w, q]: x is dropped, nothing depends on it


def reduced_dive_plane(lin: dict) -> tuple[np.ndarray, np.ndarray]:
    """A (5×5) and B_forces (5×2, pair thrust and lift) of the states [z, θ, u, w, q] (x dropped)."""
    keep = list(REDUCED_STATES)
    return lin["A"][np.ix_(keep, keep)], lin["B_forces"][keep, :]


def pitch_rate_loop(lin: dict, kq: float, sign: float = -1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Paper eq. 6.2: the pitch-rate loop closed through the lift slope, continuous, output depth.

    Lift only (as the paper: the thrust fit is quadratic and left out): A' = A - K_q k B_L C_q
    (k = dF̄_L/dδ = 0.2742 N, δ = δ_c - K_q q: the sign that damps with the lift ahead of the CB),
    B' = sign · k B_L (sign -1: depth per unit δ *reduction*, positive like eq. 6.3), C = depth.
    """
    A, Bf = reduced_dive_plane(lin)
    BL = Bf[:, [1]]
    k = lin["lift_slope"]
    Cq = np.zeros((1, 5))
    Cq[0, 4] = 1.0
    Cz = np.zeros((1, 5))
    Cz[0, 0] = 1.0
    return A - kq * k * BL @ Cq, sign * k * BL, Cz


def zoh(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation: Φ = e^{Ah}, Γ = ∫₀^h e^{As} ds B, from expm([[A, B], [0, 0]] h)."""
    n, m = A.shape[0], B.shape[1]
    aug = np.zeros((n + m, n + m))
    aug[:n, :n] = A
    aug[:n, n:] = B
    e = expm(aug * h)
    return e[:n, :n], e[:n, n:]


def zoh_delayed(A: np.ndarray, B: np.ndarray, h: float, tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Zero-order hold with an input delay τ ∈ [0, h): x_{k+1} = Φ x_k + Γ0 u_k + Γ1 u_{k-1}, the input
    u_{k-1} acting for the first τ of the step (the modified z-transform): Φ = e^{Ah},
    Γ0 = ∫₀^{h-τ} e^{As} ds B, Γ1 = e^{A(h-τ)} ∫₀^τ e^{As} ds B."""
    if not 0.0 <= tau < h:
        raise ValueError(f"delay {tau} s must lie in [0, {h}) s")
    Phi_a, Gamma0 = zoh(A, B, h - tau)
    if tau == 0.0:
        return Phi_a, Gamma0, np.zeros_like(Gamma0)
    Phi_t, Gamma_t = zoh(A, B, tau)
    return Phi_a @ Phi_t, Gamma0, Phi_a @ Gamma_t
