"""6-DOF model of the NRL vehicle, M ν̇ + C(ν) ν + D(ν) ν + g(η) = τ (paper section 4.5; REFERENCE B1).

M = M_RB + M_A, C = C_RB + C_A (Fossen), D(ν)ν from hull.hull_load, g(η) from hydrostatics, η̇ = J(η)ν.
State x = [η; ν] = [x, y, z, φ, θ, ψ, u, v, w, p, q, r] (MSS's ẋ = f(x, u) form); τ is the external
load (the fins') in body axes at the origin O (the hull's centre).

The dive-plane reduction (paper eq. 5.1: surge, heave, pitch with v = p = r = φ = ψ = 0) has state
x3 = [x, z, θ, u, w, q] and load τ3 = [X, Z, M]; it is written out from the 3×3 blocks (see
:meth:`VehicleModel.dive_plane_derivative`), and equals the 6-DOF model with the lateral states zero.
"""

from __future__ import annotations

import numpy as np

from biouuv.components import backend as xp

from .added_mass import added_mass_matrix
from .hull import hull_load
from .hydrostatics import dive_plane_restoring, restoring
from .kinematics import dive_plane_kinematics, kinematics_matrix
from .parameters import NRLParameters, parameter_set
from .rigid_body import coriolis_from_mass, rigid_body_mass_matrix

DIVE = [0, 2, 4]  # surge, heave, pitch indices in ν (and in τ)


class VehicleModel:
    """The NRL vehicle's rigid body + added mass + hull loads + restoring forces.

    ``damping=False`` drops D(ν)ν and ``restoring=False`` drops g(η) (for energy checks).
    """

    def __init__(self, params: NRLParameters | None = None, *, damping: bool = True, restoring: bool = True):
        self.params = params if params is not None else parameter_set()
        self.include_damping = damping
        self.include_restoring = restoring
        self.M_RB = rigid_body_mass_matrix(self.params)
        self.M_A = added_mass_matrix(self.params)
        self.M = self.M_RB + self.M_A
        self.M_inv = np.linalg.inv(self.M)
        self.M3 = self.M[np.ix_(DIVE, DIVE)]
        self.M3_inv = np.linalg.inv(self.M3)
        p = self.params
        self.hydrostatics = (p.weight, p.buoyancy, p.r_G.copy(), p.r_B.copy())  # W, B, r_G, r_B (mass budget)

    def coriolis(self, nu: np.ndarray) -> np.ndarray:
        """C(ν) = C_RB(ν) + C_A(ν) (6×6); both from Fossen's skew form, so C(ν) = coriolis_from_mass(M, ν)."""
        return coriolis_from_mass(self.M_RB, nu) + coriolis_from_mass(self.M_A, nu)

    def hull_load(self, nu: np.ndarray) -> np.ndarray:
        """-D(ν)ν [N, N·m] (zero when damping is off)."""
        return hull_load(nu, self.params) if self.include_damping else np.zeros(6)

    def restoring(self, eta: np.ndarray) -> np.ndarray:
        """g(η) [N, N·m] (zero when restoring is off)."""
        return restoring(eta, *self.hydrostatics) if self.include_restoring else np.zeros(6)

    def acceleration(self, eta: np.ndarray, nu: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """ν̇ = M⁻¹ (τ - C(ν)ν - D(ν)ν - g(η))."""
        rhs = xp.asarray(tau) - xp.dot(self.coriolis(nu), nu) + self.hull_load(nu) - self.restoring(eta)
        return xp.dot(self.M_inv, rhs)

    def state_derivative(self, x: np.ndarray, tau_ext: np.ndarray | None = None) -> np.ndarray:
        """ẋ = [J(η)ν; ν̇] for x = [η; ν] (12,) and external body load τ (6,) [N, N·m]."""
        x = xp.asarray(x)
        eta, nu = x[:6], x[6:]
        tau = np.zeros(6) if tau_ext is None else tau_ext
        return np.concatenate([xp.dot(kinematics_matrix(eta), nu), self.acceleration(eta, nu, tau)])

    def kinetic_energy(self, nu: np.ndarray) -> float:
        """T = ½ νᵀ M ν [J] (rigid body + fluid)."""
        return 0.5 * float(nu @ self.M @ nu)

    def dive_plane_derivative(self, x3: np.ndarray, tau3: np.ndarray | None = None) -> np.ndarray:
        """Dive-plane model (paper eq. 5.1) for x3 = [x, z, θ, u, w, q] and τ3 = [X, Z, M].

        With ν₁ = (u, 0, w), ν₂ = (0, q, 0) and a₁ = M₁₁ν₁ + M₁₂ν₂, Fossen's C(ν)ν reduces to
        [q a₁z, -q a₁x, w a₁x - u a₁z] with a₁x = M_uu u + M_uw w + M_uq q, a₁z = M_wu u + M_ww w + M_wq q
        (rigid body: m(wq - x_M q²), -m(uq + z_M q²), m z_M wq - m x_M uq + the Munk moment
        (A33 - A11)uw...); then M3 [u̇, ẇ, q̇] = τ3 - C3 + τ_hull,3 - g3(θ).
        """
        x3 = xp.asarray(x3)
        _, _, theta, u, w, q = x3
        M3 = self.M3
        a1x = M3[0, 0] * u + M3[0, 1] * w + M3[0, 2] * q
        a1z = M3[1, 0] * u + M3[1, 1] * w + M3[1, 2] * q
        cor = xp.array([q * a1z, -q * a1x, w * a1x - u * a1z])
        hull = self.hull_load(xp.array([u, 0.0, w, 0.0, q, 0.0]))[DIVE] if self.include_damping else np.zeros(3)
        g3 = dive_plane_restoring(theta, *self.hydrostatics) if self.include_restoring else np.zeros(3)
        tau = np.zeros(3) if tau3 is None else xp.asarray(tau3)
        nudot = xp.dot(self.M3_inv, tau - cor + hull - g3)
        return np.concatenate([dive_plane_kinematics(theta, u, w, q), nudot])


def embed_dive_plane(x3: np.ndarray) -> np.ndarray:
    """6-DOF state (12,) with the dive-plane state x3 = [x, z, θ, u, w, q] and the lateral states zero."""
    x = np.zeros(12)
    x[[0, 2, 4, 6, 8, 10]] = x3
    return x
