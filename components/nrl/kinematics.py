"""Euler-angle (zyx) kinematics η̇ = J(η) ν (Fossen 1994 eq. 2.xx; NED earth frame, z down).

η = [x, y, z, φ, θ, ψ] (m, rad), ν = [u, v, w, p, q, r] (m/s, rad/s). Singular at θ = ±90°.
"""

from __future__ import annotations

import numpy as np


def rotation_body_to_ned(phi: float, theta: float, psi: float) -> np.ndarray:
    """R = Rz(ψ) Ry(θ) Rx(φ): body-frame vector → NED vector."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    return np.array(
        [
            [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
            [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
            [-st, ct * sf, ct * cf],
        ]
    )


def euler_rate_matrix(phi: float, theta: float) -> np.ndarray:
    """T(φ, θ): body rates (p, q, r) → Euler-angle rates (φ̇, θ̇, ψ̇)."""
    cf, sf = np.cos(phi), np.sin(phi)
    ct, tt = np.cos(theta), np.tan(theta)
    return np.array([[1.0, sf * tt, cf * tt], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]])


def kinematics_matrix(eta: np.ndarray) -> np.ndarray:
    """J(η) = diag(R(φ, θ, ψ), T(φ, θ)), so η̇ = J(η) ν (6×6)."""
    J = np.zeros((6, 6))
    J[:3, :3] = rotation_body_to_ned(eta[3], eta[4], eta[5])
    J[3:, 3:] = euler_rate_matrix(eta[3], eta[4])
    return J


def dive_plane_kinematics(theta: float, u: float, w: float, q: float) -> np.ndarray:
    """Dive-plane reduction of J(η)ν: (ẋ, ż, θ̇) = (u cosθ + w sinθ, -u sinθ + w cosθ, q)."""
    ct, st = np.cos(theta), np.sin(theta)
    return np.array([u * ct + w * st, -u * st + w * ct, q])
