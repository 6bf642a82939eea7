"""Restoring forces g(η) of the NRL vehicle (Fossen 1994 eq. 2.xx; paper section 4.3, REFERENCE B1).

g(η) is on the left of M ν̇ + C ν + D ν + g(η) = τ. Fossen's six rows are used; the paper's printed
N_HS (with z_G where Fossen has x_G) is a misprint (with it, pitch would drive yaw): REFERENCE B1.
The paper puts the origin at the centre of buoyancy (r_B = 0); here the origin is the hull's centre and the
mass budget gives W, B and both centres (the flooded hull's r_B is the centroid of the solids' volume).
"""

from __future__ import annotations

import numpy as np

from biouuv.components import backend as xp

from .parameters import NRLParameters


def restoring_forces(eta: np.ndarray, params: NRLParameters) -> np.ndarray:
    """g(η) [N, N·m] for the weight W at r_G and the buoyancy B at r_B of the mass budget (:func:`restoring`)."""
    return restoring(eta, params.weight, params.buoyancy, params.r_G, params.r_B)


def restoring(eta: np.ndarray, W: float, B: float, r_G: np.ndarray, r_B: np.ndarray) -> np.ndarray:
    """g(η) [N, N·m] for weight W [N] at r_G and buoyancy B [N] at r_B [m] (body axes at O).

    g = [ (W-B) sθ,
          -(W-B) cθ sφ,
          -(W-B) cθ cφ,
          -(y_G W - y_B B) cθ cφ + (z_G W - z_B B) cθ sφ,
           (z_G W - z_B B) sθ + (x_G W - x_B B) cθ cφ,
          -(x_G W - x_B B) cθ sφ - (y_G W - y_B B) sθ ]
    """
    phi, theta = xp.scalar(eta[3]), xp.scalar(eta[4])
    xg, yg, zg = r_G
    xb, yb, zb = r_B
    sf, cf, st, ct = xp.sin(phi), xp.cos(phi), xp.sin(theta), xp.cos(theta)
    net = W - B
    mx, my, mz = xg * W - xb * B, yg * W - yb * B, zg * W - zb * B
    return xp.array(
        [
            net * st,
            -net * ct * sf,
            -net * ct * cf,
            -my * ct * cf + mz * ct * sf,
            mz * st + mx * ct * cf,
            -mx * ct * sf - my * st,
        ]
    )


def dive_plane_restoring(theta: float, W: float, B: float, r_G: np.ndarray, r_B: np.ndarray) -> np.ndarray:
    """Surge, heave, pitch rows of g(η) at φ = 0 (eq. 5.1):
    [(W-B) sθ, -(W-B) cθ, (z_G W - z_B B) sθ + (x_G W - x_B B) cθ]."""
    return restoring(xp.array([0.0, 0.0, 0.0, 0.0, theta, 0.0]), W, B, r_G, r_B)[[0, 2, 4]]
