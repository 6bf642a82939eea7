"""Euler-angle (zyx) kinematics η̇ = J(η) ν (Fossen 1994 eq. 2.xx; NED earth frame, z down).

η = [x, y, z, φ, θ, ψ] (m, rad), ν = [u, v, w, p, q, r] (m/s, rad/s). Singular at θ = ±90°.
"""

from __future__ import annotations

import numpy as np

from biouuv.components import backend as xp


def rotation_body_to_ned(phi: float, theta: float, psi: float) -> np.ndarray:
    """R = Rz(ψ) Ry(θ) Rx(φ): body-frame vector → NED vector."""
    cf, sf = xp.cos(phi), xp.sin(phi)
    ct, st = xp.cos(theta), xp.sin(theta)
    cp, sp = xp.cos(psi), xp.sin(psi)
    return xp.array(
        [
            [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
            [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
            [-st, ct * sf, ct * cf],
        ]
    )


def euler_rate_matrix(phi: float, theta: float) -> np.ndarray:
    """T(φ, θ): body rates (p, q, r) → Euler-angle rates (φ̇, θ̇, ψ̇)."""
    cf, sf = xp.cos(phi), xp.sin(phi)
    ct = xp.cos(theta)
    tt = xp.sin(theta) / ct  # tan θ (the backend has no tan)
    return xp.array([[1.0, sf * tt, cf * tt], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]])


def kinematics_matrix(eta: np.ndarray) -> np.ndarray:
    """J(η) = diag(R(φ, θ, ψ), T(φ, θ)), so η̇ = J(η) ν (6×6)."""
    J = xp.zeros((6, 6), like=eta)
    J[:3, :3] = rotation_body_to_ned(eta[3], eta[4], eta[5])
    J[3:, 3:] = euler_rate_matrix(eta[3], eta[4])
    return J


def dive_plane_kinematics(theta: float, u: float, w: float, q: float) -> np.ndarray:
    """Dive-plane reduction of J(η)ν: (ẋ, ż, θ̇) = (u cosθ + w sinθ, -u sinθ + w cosθ, q)."""
    ct, st = xp.cos(theta), xp.sin(theta)
    return xp.array([u * ct + w * st, -u * st + w * ct, q])
