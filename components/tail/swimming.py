"""The free-swimming VCUUV as one model: hull (surge, sway, yaw) and tail (q1..q4) in one ODE — the yardstick
for the co-simulated ``VcuuvHull`` + tail FMUs (README "VCUUV free swimming").

Generalised speeds z = (u, v, r, q̇1..q̇4) (body axes at O, :mod:`.hull`), coordinates (x, y, ψ, q). Kane's
equations, M(q) ż = Q(q, z, τ) − b(q, z), assembled from first principles, independently of the hull FMU's
momentum form:

- **rigid bodies** — the hull (m_h at x_h, I_h) and the four links (m_i at ρ_i = (x_J1 − g_ξ,i, g_y,i),
  I_i, angular velocity r − θ̇_i): partial velocities P_i = [[1, 0, −ρ_y, −J_ξ,i], [0, 1, ρ_x, J_y,i]],
  M = Σ m_i P_iᵀP_i + I_i Ω_iᵀΩ_i, and b = Σ m_i P_iᵀ a_i⁰ with the acceleration at ż = 0,
  a⁰ = ω × v_O + ω × (ω × ρ) + 2 ω × ρ̇ + ρ̈⁰ (ρ̈⁰: the chain's centripetal terms);
- **water** — slender-body strips over the whole body, nose to trailing edge: lateral partial velocity
  a(x) = [0, 1, x_b, J(x)], w = a·z + U J'(x)·q (J = 0 on the hull), strip force f = −(∂t + U ∂x)(m_a w):
  M_A = ∫ m_a a aᵀ + A_uu e_u e_uᵀ, and the rest integrated by parts,
  −U ∫ a m_a J'·q̇ − U a(L) m_a(L) w(L) + U ∫ (∂a/∂x) m_a w, ∂a/∂x = [0, 0, −1, J'], and the rate of
  the slope term when the speed changes, −u̇ ∫ a m_a J'·q (a column of the mass matrix);
  the impulse's rotating-frame terms r ∫ m_a w (surge), −r A_uu u (sway), v A_uu u (yaw); Lighthill's thrust at
  the TE (surge, moment −y_TE T); the hull's resistance and cross-flow drag (:class:`.hull.HullModel`);
- **actuators** τ on q (the hull feels their reaction through the coupling).

U = u (the water passes the body at the surge speed). The co-simulated tail neglects u̇ in its joint loads
(``TailHydrodynamics`` holds U, Lighthill's theory at steady speed); the hull's momentum form keeps it.

:func:`.reference.simulate_free_swimming` integrates it with scipy, the controller's torque held over each
communication step as the co-simulation holds the controller FMU's output.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from biouuv.components import backend as xp

from .hull import DEFAULT_HULL, HullModel, HullParameters
from .lighthill import DiscreteLighthill, added_mass_per_length, deflection_basis, link_quadrature
from .parameters import DEFAULT_TAIL, N_LINKS, TailParameters
from .rigid import point_jacobian

FloatArray = NDArray[np.float64]
NZ = 3 + N_LINKS


class FreeSwimmingModel:
    """Hull + tail in Kane's form (module docstring).

    Args:
        hull: hull parameters (filled in, :data:`.hull.DEFAULT_HULL`).
        tail: tail parameters.
        hydrodynamics: ``False`` removes every water load and added mass (the momentum-conservation test).
        ordered: the mass matrices' products summed in index order (``backend.dot``) instead of numpy's BLAS
            ``@``: the same bits traced or not (:func:`recoil_inertia`, evaluated in the native TailController's
            initialisation); the reference's time stepping keeps the faster BLAS.
    """

    def __init__(
        self,
        hull: HullParameters = DEFAULT_HULL,
        tail: TailParameters = DEFAULT_TAIL,
        hydrodynamics: bool = True,
        ordered: bool = False,
    ) -> None:
        self._dot = xp.dot if ordered else np.matmul
        self.hull = HullModel(hull, tail, hydrodynamics)
        self.tail = tail
        self.hydro = DiscreteLighthill(tail)
        self.hydrodynamics = bool(hydrodynamics)
        xj = self.hull.bridge_x
        # strips: hull nodes, then the tail's (exact Gauss per link)
        xi, wt, _ = link_quadrature(tail, 5)
        j, jp = deflection_basis(xi, tail)
        nh = len(self.hull._strip_x)
        self._strip_x = np.concatenate((self.hull._strip_x, xj - xi))  # body x of each strip
        self._strip_m = np.concatenate((self.hull._strip_added_mass, wt * added_mass_per_length(xi, tail)))
        self._strip_j = np.vstack((np.zeros((nh, N_LINKS)), j))
        self._strip_jp = np.vstack((np.zeros((nh, N_LINKS)), jp))
        a = xp.zeros((len(self._strip_x), NZ), like=self._strip_x)
        a[:, 1] = 1.0
        a[:, 2] = self._strip_x
        a[:, 3:] = self._strip_j
        self._strip_a = a
        da = xp.zeros(a.shape, like=a)
        da[:, 2] = -1.0
        da[:, 3:] = self._strip_jp
        self._strip_da = da
        m_a = self._dot((a * self._strip_m[:, None]).T, a)
        m_a[0, 0] += self.hull.surge_added_mass
        self.added_mass = m_a if self.hydrodynamics else np.zeros((NZ, NZ))
        self._te = np.concatenate(([0.0, 1.0, xj - tail.length], self.hydro.arm_te))  # a(L)

    # ---- rigid bodies ------------------------------------------------------------------------------------
    def rigid_terms(self, q: ArrayLike, z: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """(M_rigid (7, 7) [kg, kg m, kg m²], b (7,)): Kane's mass matrix and velocity-product terms."""
        q = np.asarray(q, dtype=float)
        z = np.asarray(z, dtype=float)
        u, v, r = z[:3]
        qd = z[3:]
        p = self.tail
        hull, dot = self.hull, self._dot
        like = (hull.bridge_x, p.link_lengths, p.masses)  # symbols (traced) make object arrays
        mass = xp.zeros((NZ, NZ), like=like)
        bias = xp.zeros(NZ, like=like)
        # hull: V = (u, v + r x_h)
        ph = xp.zeros((2, NZ), like=like)
        ph[0, 0] = ph[1, 1] = 1.0
        ph[1, 2] = hull.cg_x
        mass += dot(hull.mass * ph.T, ph)
        mass[2, 2] += hull.yaw_inertia
        acc_h = xp.array([-r * v - r * r * hull.cg_x, r * u])
        bias += dot(hull.mass * ph.T, acc_h)
        # links
        theta = np.cumsum(q)
        thetad = np.cumsum(qd)
        joint = np.zeros(2)
        centripetal = np.zeros(2)  # Σ_{a<i} −l_a θ̇_a² e(θ_a), tail frame
        for i in range(N_LINKS):
            e = xp.array([xp.cos(theta[i]), xp.sin(theta[i])])
            g = joint + p.com_distances[i] * e
            jl = point_jacobian(q, p, i + 1, p.com_distances[i])  # tail frame
            gd = dot(jl, qd)
            gdd0 = centripetal - p.com_distances[i] * thetad[i] ** 2 * e
            rho = xp.array([hull.bridge_x - g[0], g[1]])
            rho_d = xp.array([-gd[0], gd[1]])
            rho_dd0 = xp.array([-gdd0[0], gdd0[1]])
            pi = xp.zeros((2, NZ), like=like)
            pi[0, 0] = pi[1, 1] = 1.0
            pi[0, 2], pi[1, 2] = -rho[1], rho[0]
            pi[0, 3:], pi[1, 3:] = -jl[0], jl[1]
            omega = np.zeros(NZ)
            omega[2] = 1.0
            omega[3 : 4 + i] = -1.0
            m_i = p.masses[i]
            mass += dot(m_i * pi.T, pi) + p.link_inertias[i] * np.outer(omega, omega)
            a0 = r * np.array([-v, u]) - r * r * rho + 2.0 * r * xp.array([-rho_d[1], rho_d[0]]) + rho_dd0
            bias += dot(m_i * pi.T, a0)
            joint = joint + p.link_lengths[i] * e
            centripetal = centripetal - p.link_lengths[i] * thetad[i] ** 2 * e
        return mass, bias

    # ---- water -------------------------------------------------------------------------------------------
    def fluid_loads(self, q: ArrayLike, z: ArrayLike) -> FloatArray:
        """Generalised water loads (7,) that are not −M_A ż (module docstring), U = u."""
        if not self.hydrodynamics:
            return np.zeros(NZ)
        q = np.asarray(q, dtype=float)
        z = np.asarray(z, dtype=float)
        u, v, r = z[:3]
        U = u
        slope = self._strip_jp @ q
        w = self._strip_a @ z + U * slope
        mw = self._strip_m * w
        loads = -U * (self._strip_a.T @ (self._strip_m * (self._strip_jp @ z[3:])))
        loads += U * (self._strip_da.T @ mw)
        m_te = self.hydro.added_mass_te
        h_t = float(self._te @ z)
        w_te = h_t + U * float(np.sum(q))
        loads -= U * m_te * w_te * self._te
        impulse = float(np.sum(mw))
        a_uu = self.hull.surge_added_mass
        loads[0] += r * impulse
        loads[1] -= r * a_uu * u
        loads[2] += v * a_uu * u
        thrust = m_te * (h_t * w_te - 0.5 * w_te * w_te)
        loads[0] += thrust
        loads[2] -= float(self.hydro.arm_te @ q) * thrust
        loads[0] -= self.hull.resistance(u)
        yc, nc = self.hull.crossflow(v, r)
        loads[1] += yc
        loads[2] += nc
        return loads

    def impulse_momentum(self, q: ArrayLike, z: ArrayLike, U: float | None = None) -> FloatArray:
        """∂T/∂(u, v, r) (3,): the total momentum the hull FMU integrates (rigid + the water's impulse);
        U (default u) is the flow speed in the tail's slope term w = … + U J'·q."""
        q = np.asarray(q, dtype=float)
        z = np.asarray(z, dtype=float)
        mass, _ = self.rigid_terms(q, z)
        p = (mass @ z)[:3]
        if self.hydrodynamics:
            w = self._strip_a @ z + (z[0] if U is None else U) * (self._strip_jp @ q)
            p = p + self._strip_a[:, :3].T @ (self._strip_m * w)
            p[0] += self.hull.surge_added_mass * z[0]
        return p

    def mass_matrix(self, q: ArrayLike, z: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """(the coefficient matrix of ż (7, 7), b): rigid + water, the latter with the surge column
        ∫ a m_a J'·q dx — the rate of the impulse's U J'·q part when U = u changes."""
        mass, bias = self.rigid_terms(q, z)
        mass = mass + self.added_mass
        if self.hydrodynamics:
            mass[:, 0] += self._strip_a.T @ (self._strip_m * (self._strip_jp @ np.asarray(q, dtype=float)))
        return mass, bias

    def accelerations(self, q: ArrayLike, z: ArrayLike, tau: ArrayLike) -> FloatArray:
        """ż (7,) under the actuator torques τ (4,) [N m]."""
        mass, bias = self.mass_matrix(q, z)
        force = self.fluid_loads(q, z) - bias
        force[3:] += np.asarray(tau, dtype=float)
        return np.linalg.solve(mass, force)

    def rhs(self, state: ArrayLike, tau: ArrayLike) -> FloatArray:
        """d/dt of the state (x, y, ψ, q (4), z (7))."""
        s = np.asarray(state, dtype=float)
        psi = s[2]
        q, z = s[3 : 3 + N_LINKS], s[3 + N_LINKS :]
        u, v, r = z[:3]
        c, sn = math.cos(psi), math.sin(psi)
        return np.concatenate(([u * c - v * sn, u * sn + v * c, r], z[3:], self.accelerations(q, z, tau)))


def recoil_inertia(tail: TailParameters = DEFAULT_TAIL, hull: HullParameters = DEFAULT_HULL) -> FloatArray:
    """C M_b⁻¹ Cᵀ (4, 4) [kg m²] at q = 0: the part of the tail's joint inertia H + Λ that a free hull gives back.

    With the hull free, M_b ν̇ + C q̈ = F_b and Cᵀ ν̇ + (H + Λ) q̈ = τ + F_q (C = the base–joint block of
    :class:`FreeSwimmingModel`'s mass matrix, rigid and water), so the actuators accelerate the joints through
    the Schur complement H + Λ − C M_b⁻¹ Cᵀ. On the VCUUV one mode of it (the tail swinging while the hull
    yaws back) is 4.7× lighter than H + Λ (README "VCUUV free swimming"). Evaluated at q = 0: over the
    documents' stroke the eigenvalues of the true-to-modelled ratio stay within 2 % of 1.
    """
    model = FreeSwimmingModel(hull, tail, ordered=True)
    mass, _ = model.rigid_terms(np.zeros(N_LINKS), np.zeros(NZ))
    mass = mass + model.added_mass
    coupling = mass[:3, 3:]
    # M_b⁻¹ Cᵀ column by column, written-out Cholesky (M_b is positive definite), sums in index order: the same
    # operations in the pythonfmu flavour and in the native TailController's initialisation (tail parameters free)
    columns = [xp.solve_spd(mass[:3, :3], coupling[:, k]) for k in range(N_LINKS)]
    return xp.dot(coupling.T, np.stack(columns, axis=1))
