"""Rigid-body mass and Coriolis matrices of the NRL vehicle (Fossen 1994; paper eq. 3.1-3.3).

The body frame's origin O is the hull's geometric centre. The rigid body is the *moving* body of the mass
budget: the solids and the water entrained in the flooded hull (mass m, centre of mass r_M = (x_M, 0, z_M),
inertia I_O about O; :mod:`mass_budget`). Fossen's r_G in M_RB is this r_M, which is not the centre of
gravity of the weight (the entrained water weighs nothing in water): that one is in g(η). x–z symmetry,
so y_M = 0 and I_xy = I_yz = 0 (paper eq. 3.3). ν = [u, v, w, p, q, r] (m/s, rad/s).
"""

from __future__ import annotations

import numpy as np

from biouuv.components import backend as xp

from .parameters import NRLParameters


def skew(a: np.ndarray) -> np.ndarray:
    """Cross-product matrix S(a), S(a) b = a × b."""
    return xp.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def coriolis_from_mass(M: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """Fossen's Coriolis–centripetal matrix of a symmetric 6×6 inertia M at velocity ν.

    C(ν) = [[0, -S(a1)], [-S(a1), -S(a2)]],  a1 = M11 ν1 + M12 ν2,  a2 = M21 ν1 + M22 ν2
    (Fossen 1994 eq. 2.xx / Fossen 2011 Thm 3.2). Skew-symmetric, so νᵀ C(ν) ν = 0 (no work). The
    same formula gives C_RB from M_RB and C_A from M_A (one formula, two uses). Units: N·s/m, N·s, ….
    """
    nu = xp.asarray(nu)
    a1, a2 = xp.dot(M[:3], nu), xp.dot(M[3:], nu)  # M11 ν1 + M12 ν2, M21 ν1 + M22 ν2, in index order (backend)
    C = xp.zeros((6, 6), like=nu)
    C[:3, 3:] = -skew(a1)
    C[3:, :3] = -skew(a1)
    C[3:, 3:] = -skew(a2)
    return C


def rigid_body_mass_matrix(params: NRLParameters) -> np.ndarray:
    """M_RB = [[m 1, -m S(r_M)], [m S(r_M), I_O]] about O [kg, kg·m, kg·m²] (paper eq. 3.1; r_M the moving
    body's centre of mass, Fossen's r_G)."""
    m = params.mass
    S = skew(params.r_M)
    M = np.zeros((6, 6))
    M[:3, :3] = m * np.eye(3)
    M[:3, 3:] = -m * S
    M[3:, :3] = m * S
    M[3:, 3:] = params.inertia_origin
    return M


def rigid_body_coriolis(params: NRLParameters, nu: np.ndarray) -> np.ndarray:
    """C_RB(ν) from M_RB by :func:`coriolis_from_mass`; C_RB(ν)ν reproduces the left sides of eq. 3.2."""
    return coriolis_from_mass(rigid_body_mass_matrix(params), nu)
