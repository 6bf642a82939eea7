"""Hydrodynamic loads on the tail: Lighthill elongated-body theory (REFERENCE A2; slides "Hydrodynamics",
"Discrete Linkage Hydrodynamics Model", "Combined Model", "Continuous Function Hydrodynamics Model").

Small-angle strip theory in the body frame moving at forward speed U [m/s]. x [m] runs aft from joint 1
(the "bridge"), joints at X_1 = 0 < X_2 < X_3 < X_4, trailing edge (TE) at L.

- Section added mass per unit length (rigid-cylinder approximation, slide notes #15):
  m_a(x) = ¼ ρ π s(x)² [kg/m], s the local section depth (caudal span on the fin), linear between the
  stations of :class:`TailParameters`.
- Relative lateral velocity of the water w = ∂h/∂t + U ∂h/∂x [m/s]; strip force on the body
  f = −(∂/∂t + U ∂/∂x)(m_a w) [N/m] on 0 ≤ x < L (the momentum reaching the TE is shed into the wake).

Discrete linkage (links rigid, small angles): h(x, t) = Σ_k J_k(x) q_k, J_k = max(x − X_k, 0),
J'_k = step(x − X_k). Because ∂h/∂x jumps by q_k at joint k, f carries a concentrated force
−U² m_a(X_k) q_k at every joint (the water slice turns the corner). Integrating f J by parts (J(0) = 0):

    Q = ∫₀ᴸ f J dx = −(Λ q̈ + Ω q̇ + Θ q)                                [N m]
    Λ = ∫ m_a J Jᵀ dx                                                    [kg m²]
    Ω = U Ω₁,  Ω₁ = ∫ m_a (J J'ᵀ − J' Jᵀ) dx + m_a(L) J(L) J(L)ᵀ          [kg m]
    Θ = U² Θ₂, Θ₂ = m_a(L) J(L) J'(L)ᵀ − ∫ m_a J' J'ᵀ dx                 [kg]

m_a is piecewise quadratic and J piecewise linear, so each integrand is a polynomial of degree ≤ 4 on
every link: Gauss-Legendre quadrature with ≥ 3 nodes per link is exact (5 are used).

Thrust and power (Lighthill 1971, at the TE): T = m_a(L) (h_t w − ½ w²) = ½ m_a(L) (h_t² − U² h_x²)
[N]; actuator power against the hydrodynamic load P = q̇ᵀ(Λ q̈ + Ω q̇ + Θ q), whose period mean is
P̄ = ⟨q̇ᵀ(Ω q̇ + Θ q)⟩ = U m_a(L) ⟨w h_t⟩_L (the antisymmetric part of Ω does no work, the symmetric
−U² ∫ m_a J'J'ᵀ stiffness and Λ store energy only); Froude efficiency η = T̄ U / P̄, and
P̄ − T̄ U = ½ U m_a(L) ⟨w²⟩_L ≥ 0 (kinetic energy left in the wake).

On a moving hull (the free-swimming vehicle, :class:`BaseMotion`; README "VCUUV free swimming") every strip also
moves laterally with the hull, V(x) = v + ω x (v the lateral velocity of joint 1, ω the yaw rate about z):
w = J q̇ + U J' q + V. The extra joint loads are :meth:`DiscreteLighthill.base_motion_loads`; the whole tail's
lateral impulse, the strips' added mass for the hull's motion and the trailing-edge loads are what the hull
needs (:meth:`DiscreteLighthill.relative_impulse`, ``base_added_mass``, :meth:`DiscreteLighthill.bridge_loads`).

Continuous model: the same strip force on the smooth spine wave y = (c1 x + c2 x²) sin(kx − ωt)
(:class:`SpineWave`), joint torques Q_j = ∫_{X_j}^{L} f (x − X_j) dx (slide notes #16: "integrate
force × x dx to find torque on each link").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from biouuv.components import backend as xp
from biouuv.units import INCH

from .parameters import N_LINKS, TailParameters
from .rigid import linear_inertia_matrix

FloatArray = NDArray[np.float64]


# ---- geometry of the strips -------------------------------------------------------------------------
def section_depth(x: ArrayLike, p: TailParameters) -> FloatArray:
    """s(x) [m], linear between the stations X_1..X_4, L of ``p`` (REFERENCE A2/A4); x in [0, L]."""
    return xp.interp(xp.asarray(x), p.stations, p.section_depths)


def section_depth_slope(x: ArrayLike, p: TailParameters) -> FloatArray:
    """ds/dx [-], piecewise constant (the slope of the segment containing x; right limit at stations)."""
    x = xp.asarray(x)
    st = xp.asarray(p.stations)
    slopes = np.diff(xp.asarray(p.section_depths)) / np.diff(st)
    if not xp.is_symbolic(x, st, slopes):
        idx = np.clip(np.searchsorted(st, x, side="right") - 1, 0, N_LINKS - 1)
        return slopes[idx]

    def one(v: object) -> object:  # the same segment: the last station at or before v (clipped to 0..3)
        out = slopes[0]
        for j in range(1, N_LINKS):
            out = xp.choose(v >= st[j], lambda j=j: slopes[j], lambda out=out: out)
        return out

    out = np.empty(x.shape, dtype=object)
    for idx, v in np.ndenumerate(x):
        out[idx] = one(v)
    return out


def added_mass_per_length(x: ArrayLike, p: TailParameters) -> FloatArray:
    """m_a(x) = ¼ ρ π s(x)² [kg/m] (rigid-cylinder strip added mass, slide notes #15)."""
    s = section_depth(x, p)
    return 0.25 * p.density * math.pi * s * s


def added_mass_per_length_slope(x: ArrayLike, p: TailParameters) -> FloatArray:
    """dm_a/dx = ½ ρ π s s' [kg/m²]."""
    return 0.5 * p.density * math.pi * section_depth(x, p) * section_depth_slope(x, p)


def link_quadrature(p: TailParameters, nodes_per_link: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Gauss-Legendre nodes x [m], weights [m] and link index (0..3) on each link [X_i, X_{i+1}]."""
    if nodes_per_link < 1:
        raise ValueError(f"nodes_per_link must be >= 1, got {nodes_per_link}")
    xi, wi = np.polynomial.legendre.leggauss(nodes_per_link)
    st = xp.asarray(p.stations)
    half = 0.5 * np.diff(st)
    mid = 0.5 * (st[1:] + st[:-1])
    x = (mid[:, None] + half[:, None] * xi[None, :]).ravel()
    w = (half[:, None] * wi[None, :]).ravel()
    seg = np.repeat(np.arange(N_LINKS), nodes_per_link)
    return x, w, seg


def deflection_basis(x: ArrayLike, p: TailParameters) -> tuple[FloatArray, FloatArray]:
    """J(x) = max(x − X_k, 0) [m] and J'(x) = step(x − X_k) [-], each of shape (..., 4).

    h(x) = J(x)·q is the small-angle lateral deflection of the chain (REFERENCE A2). J' is taken as the
    right limit at a joint (the slope of the downstream link).
    """
    x = xp.asarray(x)[..., None]
    xk = xp.asarray(p.joint_positions)
    return xp.maximum(x - xk, 0.0), xp.indicator(x, ">=", xk)


class PeriodMeans(NamedTuple):
    """Period averages of the propulsive quantities."""

    thrust: float  # T̄ [N]
    power: float  # P̄ [W]
    efficiency: float  # η = T̄ U / P̄ [-]


# ---- discrete linkage model -----------------------------------------------------------------------
class BaseMotion(NamedTuple):
    """Motion of the base (the hull at joint 1) in the tail frame, for the free-swimming vehicle.

    The hull's sway and yaw move every tail strip laterally by V(x) = v + ω x (x aft of joint 1), so the
    water sees w = ∂h/∂t + U ∂h/∂x + V(x) (recoil). ``accel`` and ``alpha`` are the rates of v and ω seen
    in the hull's frame (the lateral added mass of a strip responds to them; README "VCUUV free swimming").
    """

    velocity: float = 0.0  # v: lateral velocity of joint 1 [m/s]
    rate: float = 0.0  # ω: yaw rate about the tail's z axis (the sense of q) [rad/s]
    accel: float = 0.0  # dv/dt [m/s²]
    alpha: float = 0.0  # dω/dt [rad/s²]


NO_BASE_MOTION = BaseMotion()


class BridgeLoads(NamedTuple):
    """What the tail's water does to the vehicle beyond the strips' impulse (tail frame, at joint 1)."""

    thrust: float  # Lighthill thrust m_a(L)(h_t w − ½w²) at the TE, forward [N]
    side_force: float  # TE shedding force −U m_a(L) w(L) [N] (lateral, y)
    moment: float  # moment about joint 1 (z up) of the two, acting at the TE (L, y_TE) [N m]


class HydroLoads(NamedTuple):
    """One state's hydrodynamic loads (:meth:`DiscreteLighthill.loads`)."""

    velocity_position: FloatArray  # −(Ω q̇ + Θ q) [N m]
    total: FloatArray  # −(Λ q̈ + Ω q̇ + Θ q) [N m]
    thrust: float  # Lighthill thrust at the TE [N]
    power: float  # q̇ᵀ(Ω q̇ + Θ q) [W]
    link_forces: FloatArray  # lateral strip force per link [N]


class DiscreteLighthill:
    """Discrete-linkage Lighthill model of the tail (REFERENCE A2): Λ, Ω(U), Θ(U) and derived loads.

    The strip integrals are computed once in the constructor (exact Gauss-Legendre quadrature per link,
    module docstring); :meth:`matrices` only scales Ω₁ by U and Θ₂ by U². Every load function accepts
    arrays with a trailing axis of 4 (one state, or a time series of shape (n, 4)).
    """

    def __init__(self, p: TailParameters, nodes_per_link: int = 5) -> None:
        self.params = p
        x, w, seg = link_quadrature(p, nodes_per_link)
        ma = added_mass_per_length(x, p)
        j, jp = deflection_basis(x, p)
        wm = (w * ma)[:, None]
        lam = xp.dot((wm * j).T, j)
        a = xp.dot((wm * j).T, jp)  # ∫ m_a J J'ᵀ
        s = xp.dot((wm * jp).T, jp)  # ∫ m_a J' J'ᵀ
        self.length = p.length
        self.added_mass_te = xp.scalar(added_mass_per_length(p.length, p))  # m_a(L) [kg/m]
        self.joint_positions = xp.asarray(p.joint_positions)
        self.arm_te = p.length - self.joint_positions  # J(L) [m]
        self.Lambda: FloatArray = 0.5 * (lam + lam.T)
        self.Omega1: FloatArray = a - a.T + self.added_mass_te * np.outer(self.arm_te, self.arm_te)
        self.Theta2: FloatArray = self.added_mass_te * np.outer(self.arm_te, np.ones(N_LINKS)) - s
        # per-link momentum integrals for the lateral forces: row i = ∫_{link i} m_a J dx, ∫ m_a J' dx
        self._link_m1 = xp.zeros((N_LINKS, N_LINKS), like=ma)
        self._link_m0 = xp.zeros((N_LINKS, N_LINKS), like=ma)
        for i in range(N_LINKS):
            on = seg == i
            self._link_m1[i] = xp.dot(w[on] * ma[on], j[on])
            self._link_m0[i] = xp.dot(w[on] * ma[on], jp[on])
        self._ma_joint = added_mass_per_length(self.joint_positions, p)  # m_a(X_k)
        # J(X_k) rows and the upstream slope J'(X_k^-) rows (strictly upstream joints only)
        self._arm_joint = xp.maximum(self.joint_positions[:, None] - self.joint_positions[None, :], 0.0)
        self._slope_joint_upstream = xp.indicator(self.joint_positions[:, None], ">", self.joint_positions[None, :])
        self._speed_cache: tuple[float, FloatArray, FloatArray] = (math.nan, self.Omega1, self.Theta2)
        # strip integrals for the base's motion: ∫ m_a J, ∫ m_a J', ∫ m_a x J' (each (4,)) and ∫ m_a x^n, n = 0..2
        self.lambda0: FloatArray = xp.dot(w * ma, j)
        self.mu0: FloatArray = xp.dot(w * ma, jp)
        self.mu1: FloatArray = xp.dot(w * ma * x, jp)
        self.base_added_mass: tuple[float, float, float] = (
            xp.scalar(xp.total(w * ma)),
            xp.scalar(xp.total(w * ma * x)),
            xp.scalar(xp.total(w * ma * x * x)),
        )

    # -- strip properties
    def added_mass_per_length(self, x: ArrayLike) -> FloatArray:
        """m_a(x) = ¼ ρ π s(x)² [kg/m]."""
        return added_mass_per_length(x, self.params)

    def added_mass_of_links(self) -> FloatArray:
        """∫_{link i} m_a dx [kg] for each link (the caudal fin's ≈ 28 kg, REFERENCE A5)."""
        return self._link_m0.diagonal().copy()

    # -- matrices
    def matrices(self, U: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(Λ [kg m²], Ω = U Ω₁ [kg m²/s], Θ = U² Θ₂ [N m/rad]) at forward speed U [m/s].

        The scaled pair for the last U is cached (runs usually hold U constant); do not modify them.
        """
        if xp.is_symbolic(U):  # symbols: no cache
            return self.Lambda, U * self.Omega1, (U * U) * self.Theta2
        cache = self._speed_cache
        if cache[0] != U:
            U = float(U)
            cache = (U, U * self.Omega1, (U * U) * self.Theta2)
            self._speed_cache = cache
        return self.Lambda, cache[1], cache[2]

    # -- joint loads
    def velocity_position_loads(self, q: ArrayLike, qd: ArrayLike, U: float) -> FloatArray:
        """−(Ω q̇ + Θ q) [N m]: the load the hydrodynamics FMU sends to the plant (REFERENCE A6).

        The added-mass part −Λ q̈ travels with the plant's inertia (REFERENCE A5).
        """
        _, om, th = self.matrices(U)
        return -(xp.dot(xp.asarray(qd), om.T) + xp.dot(xp.asarray(q), th.T))

    def corner_loads(self, q: ArrayLike, U: float) -> FloatArray:
        """The part of −Θ q [N m] that the concentrated corner forces carry: −U² C q, C_jk = J_j(X_k) m_a(X_k).

        The force −U² m_a(X_k) q_k acts at joint k (the slope jumps by q_k there) and loads every joint upstream
        of it through the arm J_j(X_k) = X_k − X_j. ``joint_loads(...) − corner_loads(...)`` is the discrete model
        with the distributed strip forces alone (README "VCUUV tail": the corners' share of the torque ratio).
        """
        corner = self._arm_joint.T * self._ma_joint[None, :]  # C[j, k] = J_j(X_k) m_a(X_k)
        return -(U * U) * (np.asarray(q, dtype=float) @ corner.T)

    def added_mass_loads(self, qdd: ArrayLike) -> FloatArray:
        """−Λ q̈ [N m]."""
        return -xp.dot(xp.asarray(qdd), self.Lambda)

    def joint_loads(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, U: float) -> FloatArray:
        """Q = −(Λ q̈ + Ω q̇ + Θ q) [N m], the generalised hydrodynamic joint torques (all three terms)."""
        return self.added_mass_loads(qdd) + self.velocity_position_loads(q, qd, U)

    def loads(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, U: float, base: BaseMotion = NO_BASE_MOTION
    ) -> HydroLoads:
        """Everything the hydrodynamics FMU publishes for one state, each formula evaluated once:
        the same values as :meth:`velocity_position_loads` (+ :meth:`base_motion_loads`), :meth:`joint_loads`,
        :meth:`thrust`, :meth:`power` and :meth:`link_lateral_forces` (the hull force is their sum, the fin's
        is link 4's, the hull yaw moment is the joint-1 load)."""
        q = xp.asarray(q)
        qd = xp.asarray(qd)
        vp = self.velocity_position_loads(q, qd, U)
        if xp.is_symbolic(base) or base != NO_BASE_MOTION:  # symbols: traced whatever their value
            vp = vp + self.base_motion_loads(U, base)
        total = vp + self.added_mass_loads(qdd)
        ht, _, w = self.trailing_edge_kinematics(q, qd, U, base)
        thrust = xp.scalar(self.added_mass_te * (ht * w - 0.5 * w * w))
        power = xp.scalar(-xp.dot(qd, vp))
        return HydroLoads(vp, total, thrust, power, self.link_lateral_forces(q, qd, qdd, U, base))

    # -- kinematics at the trailing edge
    def trailing_edge_kinematics(
        self, q: ArrayLike, qd: ArrayLike, U: float, base: BaseMotion = NO_BASE_MOTION
    ) -> tuple[FloatArray, ...]:
        """(h_t, h_x, w) at x = L: lateral velocity J(L)·q̇ (+ v + ω L of the base) [m/s], slope θ_L = Σ q
        [rad] relative to the hull, w = h_t + U θ_L [m/s]."""
        q = xp.asarray(q)
        qd = xp.asarray(qd)
        ht = xp.dot(qd, self.arm_te) + (base.velocity + base.rate * self.length)
        hx = xp.total(q, axis=-1)
        return ht, hx, ht + U * hx

    def thrust(self, q: ArrayLike, qd: ArrayLike, U: float) -> FloatArray:
        """Lighthill thrust at the TE, T = m_a(L)(h_t w − ½ w²) [N] (positive forward, REFERENCE A2).

        Its period mean is T̄ = ½ m_a(L) ⟨h_t² − U² θ_L²⟩ (the two are equal pointwise here).
        """
        ht, _, w = self.trailing_edge_kinematics(q, qd, U)
        return self.added_mass_te * (ht * w - 0.5 * w * w)

    def power(self, q: ArrayLike, qd: ArrayLike, U: float) -> FloatArray:
        """q̇ᵀ(Ω q̇ + Θ q) [W]: power the actuators deliver against the velocity/position loads.

        The added-mass part q̇ᵀ Λ q̈ = d/dt(½ q̇ᵀ Λ q̇) is omitted (zero mean over a period).
        """
        return -np.sum(np.asarray(qd, dtype=float) * self.velocity_position_loads(q, qd, U), axis=-1)

    def trailing_edge_power(self, q: ArrayLike, qd: ArrayLike, U: float) -> FloatArray:
        """Lighthill's working rate at the TE, U m_a(L) w h_t [W]; same period mean as :meth:`power`."""
        ht, _, w = self.trailing_edge_kinematics(q, qd, U)
        return U * self.added_mass_te * w * ht

    def froude_efficiency(self, q: ArrayLike, qd: ArrayLike, U: float) -> PeriodMeans:
        """(T̄, P̄, η = T̄ U / P̄) from a state history sampled uniformly over whole periods.

        ``q``, ``qd`` have shape (n, 4) at t_0 + m T/n, m = 0..n−1 (end point excluded), so plain means are
        the exact period averages of trigonometric polynomials of degree < n.
        """
        t_mean = float(np.mean(self.thrust(q, qd, U)))
        p_mean = float(np.mean(self.power(q, qd, U)))
        eta = t_mean * U / p_mean if p_mean != 0.0 else math.nan
        return PeriodMeans(t_mean, p_mean, eta)

    # -- lateral forces on links and hull
    def link_lateral_forces(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, U: float, base: BaseMotion = NO_BASE_MOTION
    ) -> FloatArray:
        """Lateral force F_i [N] of the strip forces on each link i, shape (..., 4).

        F_i = −d/dt ∫_{link i} m_a w dx − U [(m_a w)(X_{i+1}⁻) − (m_a w)(X_i⁻)], i.e. the distributed
        strip force on the link plus the concentrated force at its leading joint (the corner the water
        turns there, −U² m_a(X_i) q_i); ahead of the bridge w(0⁻) is the base's lateral velocity (0 on a
        fixed hull). The sum over links is the total lateral strip force; link 4 is the caudal fin's load.
        """
        q = xp.asarray(q)
        qd = xp.asarray(qd)
        qdd = xp.asarray(qdd)
        momentum_rate = xp.dot(qdd, self._link_m1.T) + U * xp.dot(qd, self._link_m0.T)
        # (m_a w) just upstream of each joint X_1..X_4, then at the TE
        w_joint = xp.dot(qd, self._arm_joint.T) + U * xp.dot(q, self._slope_joint_upstream.T)
        if (
            xp.is_symbolic(base) or base != NO_BASE_MOTION
        ):  # ∫_link m_a = _link_m0[:, 0] and ∫_link m_a x = _link_m1[:, 0] (J_1 = x)
            momentum_rate = momentum_rate + base.accel * self._link_m0[:, 0] + base.alpha * self._link_m1[:, 0]
            w_joint = w_joint + base.velocity + base.rate * self.joint_positions
        flux_in = self._ma_joint * w_joint
        _, _, w_te = self.trailing_edge_kinematics(q, qd, U, base)
        flux_out = np.concatenate((flux_in[..., 1:], xp.asarray(self.added_mass_te * w_te)[..., None]), axis=-1)
        return -momentum_rate - U * (flux_out - flux_in)

    def hull_side_force_and_yaw_moment(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, U: float
    ) -> tuple[FloatArray, FloatArray]:
        """(F_y [N], N_z [N m]): the strip forces summed and their moment about joint 1 (z up, x aft).

        F_y = −d/dt ∫₀ᴸ m_a w dx − U m_a(L) w(L); N_z = ∫ x f dx = Q_1 (the generalised load of q1, since
        J_1 = x). This is the hydrodynamic load the tail passes to the hull through the bridge; the
        tail's own inertia reaction is not included.
        """
        forces = self.link_lateral_forces(q, qd, qdd, U)
        return forces.sum(axis=-1), self.joint_loads(q, qd, qdd, U)[..., 0]

    def fin_lateral_load(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, U: float) -> tuple[FloatArray, FloatArray]:
        """(F [N], M [N m]): lateral strip force on the caudal fin (link 4) and its moment about joint 4."""
        return self.link_lateral_forces(q, qd, qdd, U)[..., 3], self.joint_loads(q, qd, qdd, U)[..., 3]

    # -- the tail on a moving hull (free swimming)
    def base_motion_loads(self, U: float, base: BaseMotion) -> FloatArray:
        """Joint loads [N m] of the strip forces caused by the base's motion V(x) = v + ω x:

            Q_base = −(λ₀ v̇ + Λ[:, 1] ω̇) − U J(L) m_a(L) (v + ω L) + U (μ₀ v + μ₁ ω)

        with λ₀ = ∫ m_a J, μ₀ = ∫ m_a J', μ₁ = ∫ m_a x J' (∫ m_a x J = Λ[:, 1] since J_1 = x): the ∂/∂t part of
        f = −(∂t + U ∂x)(m_a V) and, integrated by parts, its convected part. A yaw rate of the base is not
        a rate of q1 for the water: the hull's yaw relative to the flow enters through v (the drift).
        """
        conv = (
            U * (self.mu0 * base.velocity + self.mu1 * base.rate)
            - (U * self.added_mass_te * (base.velocity + base.rate * self.length)) * self.arm_te
        )
        return conv - (self.lambda0 * base.accel + self.Lambda[:, 0] * base.alpha)

    def relative_impulse(self, q: ArrayLike, qd: ArrayLike, U: float) -> tuple[float, float]:
        """(∫ m_a w_r dx [kg m/s], ∫ x m_a w_r dx [kg m²/s]): lateral impulse of the water around the tail and
        its moment about joint 1 (z up), for the tail's own motion w_r = J q̇ + U J' q (the base's part is the
        hull's added mass, :attr:`base_added_mass`)."""
        q = xp.asarray(q)
        qd = xp.asarray(qd)
        return (
            xp.scalar(xp.dot(self.lambda0, qd) + U * xp.dot(self.mu0, q)),
            xp.scalar(xp.dot(self.Lambda[:, 0], qd) + U * xp.dot(self.mu1, q)),
        )

    def bridge_loads(self, q: ArrayLike, qd: ArrayLike, U: float, base: BaseMotion = NO_BASE_MOTION) -> BridgeLoads:
        """:class:`BridgeLoads`: the thrust and the trailing-edge shedding force, with their moment about joint 1.

        Slender-body theory of the whole vehicle (README "VCUUV free swimming"): the lateral force on the body
        is −d/dt ∫ m_a w dx − U m_a(L) w(L); the first term is the rate of the water's impulse (the hull
        integrates it with its momentum), the second is shed at the TE. The thrust acts along the hull axis at
        the TE, whose lateral offset is y_TE = J(L)·q.
        """
        q = xp.asarray(q)
        qd = xp.asarray(qd)
        ht, _, w = self.trailing_edge_kinematics(q, qd, U, base)
        thrust = xp.scalar(self.added_mass_te * (ht * w - 0.5 * w * w))
        side = xp.scalar(-U * self.added_mass_te * w)
        y_te = xp.scalar(xp.dot(self.arm_te, q))
        return BridgeLoads(thrust, side, self.length * side + y_te * thrust)


# ---- passive stability and added-mass ratio --------------------------------------------------------
def passive_state_matrix(p: TailParameters, U: float, hydro: DiscreteLighthill | None = None) -> FloatArray:
    """A (8, 8) of the passive linear tail ẋ = A x, x = [q, q̇]: (H(0) + Λ) q̈ + Ω q̇ + Θ q = 0."""
    hydro = DiscreteLighthill(p) if hydro is None else hydro
    lam, om, th = hydro.matrices(U)
    m = linear_inertia_matrix(p) + lam
    a = np.zeros((2 * N_LINKS, 2 * N_LINKS))
    a[:N_LINKS, N_LINKS:] = np.eye(N_LINKS)
    a[N_LINKS:, :N_LINKS] = -np.linalg.solve(m, th)
    a[N_LINKS:, N_LINKS:] = -np.linalg.solve(m, om)
    return a


def passive_eigenvalues(p: TailParameters, U: float, hydro: DiscreteLighthill | None = None) -> FloatArray:
    """Eigenvalues [1/s] of :func:`passive_state_matrix`, sorted by real part (REFERENCE A2)."""
    ev = np.linalg.eigvals(passive_state_matrix(p, U, hydro))
    return ev[np.argsort(ev.real)]


def added_mass_ratio(p: TailParameters, hydro: DiscreteLighthill | None = None) -> float:
    """Spectral radius of H(0)⁻¹ Λ [-] (REFERENCE A5: the coupling-iteration amplification factor)."""
    hydro = DiscreteLighthill(p) if hydro is None else hydro
    return float(np.max(np.abs(np.linalg.eigvals(np.linalg.solve(linear_inertia_matrix(p), hydro.Lambda)))))


# ---- continuous model ------------------------------------------------------------------------------
@dataclass(frozen=True)
class SpineWave:
    """Travelling spine wave y(x, t) = (c1 x + c2 x²) sin(k x − ω t) [m] (slide "System Modeling - Tail").

    Defaults are REFERENCE A2 **estimates**: c1 ≈ 0.12, c2 ≈ −3·10⁻⁴ in⁻¹ (x in inches from joint 1),
    λ = 109.2 in (documents, at 0.93 Hz); the frequency defaults to the reference trajectory's 1 Hz.
    """

    c1: float = 0.12  # [-], estimate
    c2: float = -3.0e-4 / INCH  # [1/m], estimate
    wavelength: float = 109.2 * INCH  # [m], documents
    frequency: float = 1.0  # [Hz]

    @property
    def k(self) -> float:
        """Wavenumber 2π/λ [rad/m]."""
        return 2.0 * math.pi / self.wavelength

    @property
    def omega(self) -> float:
        """Angular frequency 2π f [rad/s]."""
        return 2.0 * math.pi * self.frequency

    def derivatives(self, x: ArrayLike, t: ArrayLike) -> dict[str, FloatArray]:
        """y and its partial derivatives y_t, y_tt, y_x, y_xt, y_xx at broadcast (x, t)."""
        x = xp.asarray(x)
        t = xp.asarray(t)
        k, om = self.k, self.omega
        amp = self.c1 * x + self.c2 * x * x
        damp = self.c1 + 2.0 * self.c2 * x
        ddamp = 2.0 * self.c2
        ph = k * x - om * t
        s, c = xp.sin(ph), xp.cos(ph)
        return {
            "y": amp * s,
            "y_t": -om * amp * c,
            "y_tt": -om * om * amp * s,
            "y_x": damp * s + k * amp * c,
            "y_xt": -om * (damp * c - k * amp * s),
            "y_xx": ddamp * s + 2.0 * k * damp * c - k * k * amp * s,
        }

    def chord_joint_angles(self, p: TailParameters, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Relative joint angles (q, q̇, q̈), each (n, 4), of the chain whose joints lie on the wave.

        Small angles: link angle θ_i = (y(X_{i+1}) − y(X_i)) / l_i, q_i = θ_i − θ_{i−1}, θ_0 = 0 (hull).
        This isolates the discretisation effect of four rigid links from the choice of trajectory.
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        d = self.derivatives(np.asarray(p.stations)[None, :], t[:, None])
        lengths = np.asarray(p.link_lengths)
        out = []
        for key in ("y", "y_t", "y_tt"):
            theta = np.diff(d[key], axis=1) / lengths
            out.append(np.diff(theta, axis=1, prepend=0.0))
        return out[0], out[1], out[2]


def continuous_joint_loads(
    p: TailParameters, wave: SpineWave, t: ArrayLike, U: float, nodes_per_link: int = 24
) -> FloatArray:
    """Joint torques Q_j(t) = ∫_{X_j}^{L} f (x − X_j) dx [N m] of the continuous model, shape (n, 4).

    f = −(∂t + U ∂x)(m_a w) = −m_a w_t − U (m_a' w + m_a w_x), w = y_t + U y_x, on the smooth spine
    wave (no concentrated forces). Gauss-Legendre per link (the integrand is smooth on each link; the
    node count is checked for convergence in the tests).
    """
    t = xp.array([t]) if xp.is_symbolic(t) and not isinstance(t, np.ndarray) else np.atleast_1d(xp.asarray(t))
    x, w, _ = link_quadrature(p, nodes_per_link)
    ma = added_mass_per_length(x, p)
    dma = added_mass_per_length_slope(x, p)
    d = wave.derivatives(x[None, :], t[:, None])
    wrel = d["y_t"] + U * d["y_x"]
    wrel_t = d["y_tt"] + U * d["y_xt"]
    wrel_x = d["y_xt"] + U * d["y_xx"]
    f = -ma * wrel_t - U * (dma * wrel + ma * wrel_x)  # (n, nodes)
    arm, _ = deflection_basis(x, p)  # (nodes, 4)
    return xp.dot(f * w, arm)  # summed node by node (the same bits traced)
