"""Rigid dynamics of the four-link tail (REFERENCE A1; slides "Tail Rigid Dynamics", "System Modeling").

Planar chain in the horizontal plane (no gravity), base (the "bridge", joint 1) fixed to the hull,
relative joint angles q1..q4 [rad]. Absolute link angles θ_i = q_1 + … + q_i, joint points
p_1 = 0, p_{i+1} = p_i + l_i e(θ_i) with e(θ) = (cos θ, sin θ); x aft along the straight tail, y lateral.
Link centre of mass g_i = p_i + c_i e(θ_i).

Lagrange (slide "Tail Rigid Dynamics"):

    E_T = ½ Σ_i ( m_i q̇ᵀ J_L,iᵀ J_L,i q̇ + I_i q̇ᵀ J_A,iᵀ J_A,i q̇ ) = ½ q̇ᵀ H(q) q̇
    τ_i = Σ_j H_ij q̈_j + Σ_jk h_ijk q̇_j q̇_k,   h_ijk = ∂H_ij/∂q_k − ½ ∂H_jk/∂q_i

Closed form used here (exact, no symbolic engine). With L_{i,a} = l_a for a < i and L_{i,i} = c_i,
g_i − p_j = Σ_{a=j..i} L_{i,a} e(θ_a), so

    H_jk(q) = H⁰_jk + Σ_{a>b} B^{ab}_jk cos(θ_a − θ_b),     θ_a − θ_b = q_{b+1} + … + q_a
    H⁰_jk   = Σ_{i ≥ max(j,k)} [ I_i + m_i Σ_{a=max(j,k)..i} L_{i,a}² ]
    B^{ab}_jk = Σ_{i ≥ a} m_i L_{i,a} L_{i,b} ( [j ≤ a][k ≤ b] + [j ≤ b][k ≤ a] )

(six pairs (a, b); H depends on q2..q4 only). The derivative is
∂H/∂q_m = −Σ_{a>b} B^{ab} sin(θ_a − θ_b) D^{ab}_m with D^{ab}_m = [b < m ≤ a], and the Coriolis /
centrifugal vector follows in closed form from it (see :func:`coriolis_vector`). The constant
coefficients are computed once per :class:`TailParameters` (cached). SI units throughout:
H [kg m²], c and τ [N m].
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from biouuv.components import backend as xp

from .parameters import N_LINKS, TailParameters

FloatArray = NDArray[np.float64]

# Link pairs (a, b), a > b, 0-based; their relative angle θ_a − θ_b = q_{b+1} + … + q_a (0-based q).
PAIRS: tuple[tuple[int, int], ...] = ((1, 0), (2, 1), (3, 2), (2, 0), (3, 1), (3, 0))


class _Coefficients:
    """Constant coefficients of the closed form (module docstring), for one parameter set.

    H0 (4,4), B (6,4,4), D (6,4); W (6,4,4,4) with W[p, j, k, i] = ½ D^p_i B^p_jk − B^p_ij D^p_k, so
    that c_i = Σ_p sin φ_p Σ_jk W[p, j, k, i] q̇_j q̇_k, stored as a (24, 16) matrix over (p j, k i).
    """

    __slots__ = ("B", "B_flat", "D", "H0", "H0_flat", "W_flat")

    def __init__(self, p: TailParameters) -> None:
        n = N_LINKS
        npairs = len(PAIRS)
        m = p.masses
        inertia = p.link_inertias
        lengths = p.link_lengths
        com = p.com_distances

        def arm(i: int, a: int) -> float:  # L_{i,a}
            return com[i] if a == i else lengths[a]

        h0 = xp.zeros((n, n), like=m)
        for j in range(n):
            for k in range(n):
                lo = max(j, k)
                h0[j, k] = sum(
                    inertia[i] + m[i] * sum(arm(i, a) * arm(i, a) for a in range(lo, i + 1)) for i in range(lo, n)
                )
        b = xp.zeros((npairs, n, n), like=m)
        d = np.zeros((npairs, n))
        for ip, (a, bb) in enumerate(PAIRS):
            weight = sum(m[i] * arm(i, a) * arm(i, bb) for i in range(a, n))
            for j in range(n):
                for k in range(n):
                    b[ip, j, k] = weight * ((j <= a and k <= bb) + (j <= bb and k <= a))
            d[ip, bb + 1 : a + 1] = 1.0
        w = 0.5 * np.einsum("pi,pjk->pjki", d, b) - np.einsum("pij,pk->pjki", b, d)
        self.H0 = h0
        self.H0_flat = h0.ravel()
        self.B = b
        self.B_flat = b.reshape(npairs, n * n)
        self.D = d
        self.W_flat = w.reshape(npairs * n, n * n)


@lru_cache(maxsize=64)
def _cached_coefficients(p: TailParameters) -> _Coefficients:
    return _Coefficients(p)


def _coefficients(p: TailParameters) -> _Coefficients:
    """The coefficients of ``p`` (cached for numbers; symbolic parameters are traced afresh)."""
    return _Coefficients(p) if p.symbolic else _cached_coefficients(p)


def _pair_angles(q: ArrayLike) -> tuple[float, ...]:
    """The six relative angles φ_p = θ_a − θ_b in the order of :data:`PAIRS`."""
    q2, q3, q4 = xp.scalar(q[1]), xp.scalar(q[2]), xp.scalar(q[3])  # type: ignore[index]
    return (q2, q3, q4, q2 + q3, q3 + q4, q2 + q3 + q4)


def _cos(q: ArrayLike) -> FloatArray:
    return xp.array([xp.cos(a) for a in _pair_angles(q)])


def _sin(q: ArrayLike) -> FloatArray:
    return xp.array([xp.sin(a) for a in _pair_angles(q)])


def _inertia(k: _Coefficients, cs: FloatArray) -> FloatArray:
    """H = H⁰ + Σ_p cos φ_p B^p."""
    return (k.H0_flat + xp.dot(cs, k.B_flat)).reshape(N_LINKS, N_LINKS)


def _coriolis(k: _Coefficients, sn: FloatArray, qd: FloatArray) -> FloatArray:
    """c_i = Σ_k q̇_k G_ki with G_ki = Σ_pj sin φ_p q̇_j W[p, j, k, i]."""
    return xp.dot(qd, xp.dot((sn[:, None] * qd).ravel(), k.W_flat).reshape(N_LINKS, N_LINKS))


def inertia_matrix(q: ArrayLike, p: TailParameters) -> FloatArray:
    """H(q) [kg m²], (4, 4), symmetric positive definite (REFERENCE A1, closed form above)."""
    return _inertia(_coefficients(p), _cos(q))


def inertia_matrix_gradient(q: ArrayLike, p: TailParameters) -> FloatArray:
    """dH[i, j, k] = ∂H_ij/∂q_k [kg m² / rad], shape (4, 4, 4).

    ∂H/∂q_m = −Σ_{a>b} B^{ab} sin(θ_a − θ_b) [b < m ≤ a]; the slice dH[:, :, 0] is zero.
    """
    k = _coefficients(p)
    return -np.einsum("p,pij,pk->ijk", _sin(q), k.B, k.D)


def coriolis_vector(q: ArrayLike, qd: ArrayLike, p: TailParameters) -> FloatArray:
    """Coriolis / centrifugal torques c_i = Σ_jk h_ijk q̇_j q̇_k [N m] (slide "System Modeling").

    h_ijk = ∂H_ij/∂q_k − ½ ∂H_jk/∂q_i. With the pair form of ∂H (module docstring):

        c = −Σ_{a>b} sin(θ_a − θ_b) [ (B^{ab} q̇)(D^{ab}·q̇) − ½ D^{ab} (q̇ᵀ B^{ab} q̇) ]

    evaluated with the precomputed tensor W (see ``_Coefficients``).
    """
    return _coriolis(_coefficients(p), _sin(q), xp.asarray(qd))


def inertia_and_coriolis(q: ArrayLike, qd: ArrayLike, p: TailParameters) -> tuple[FloatArray, FloatArray]:
    """(H(q), c(q, q̇)) in one call, sharing the trigonometry (what a plant right-hand side needs).

    Same formulas as :func:`inertia_matrix` and :func:`coriolis_vector`.
    """
    k = _coefficients(p)
    angles = _pair_angles(q)
    cs = xp.array([xp.cos(a) for a in angles])
    sn = xp.array([xp.sin(a) for a in angles])
    return _inertia(k, cs), _coriolis(k, sn, xp.asarray(qd))


def christoffel_matrix(q: ArrayLike, qd: ArrayLike, p: TailParameters) -> FloatArray:
    """C_ij = Σ_k Γ_ijk q̇_k, Γ_ijk = ½(∂H_ij/∂q_k + ∂H_ik/∂q_j − ∂H_jk/∂q_i)  [kg m²/s].

    C q̇ equals :func:`coriolis_vector` and Ḣ − 2C is skew-symmetric (REFERENCE A1).
    """
    dh = inertia_matrix_gradient(q, p)
    qd = np.asarray(qd, dtype=float)
    gamma = 0.5 * (dh + np.einsum("ikj->ijk", dh) - np.einsum("jki->ijk", dh))
    return gamma @ qd


def inverse_dynamics_jacobians(
    q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, p: TailParameters
) -> tuple[FloatArray, FloatArray]:
    """(∂τ/∂q, ∂τ/∂q̇) [N m/rad, N m s/rad] of τ = H(q) q̈ + c(q, q̇) at fixed q̈, each (4, 4).

    From the closed form (module docstring), with φ_p the pair angles, S_pi = Σ_jk W_pjki q̇_j q̇_k:
    ∂(H q̈)_i/∂q_m = −Σ_p sin φ_p D^p_m (B^p q̈)_i,  ∂c_i/∂q_m = Σ_p cos φ_p D^p_m S_pi,
    ∂c_i/∂q̇_m = Σ_pk sin φ_p (W_pmki + W_pkmi) q̇_k  (= 2 C_im for the Christoffel matrix C).
    """
    k = _coefficients(p)
    cs, sn = _cos(q), _sin(q)
    qd = xp.asarray(qd)
    n, npairs = N_LINKS, len(PAIRS)
    # every contraction in index order (backend.dot): the native twin of the Kalman filter traces this
    w_jk = xp.dot(k.W_flat.reshape(npairs * n, n, n).transpose(0, 2, 1), qd)  # Σ_k W[p, j, k, i] q̇_k
    s = xp.dot(w_jk.reshape(npairs, n, n).transpose(0, 2, 1), qd)  # S[p, i]
    b_qdd = xp.dot(k.B, xp.asarray(qdd))  # (B^p q̈)_i [p, i]
    d_q = xp.dot(((s * cs[:, None]) - (b_qdd * sn[:, None])).T, k.D)
    sw = xp.dot(sn, k.W_flat.reshape(npairs, n * n * n)).reshape(n, n, n)  # Σ_p sin φ_p W[p, j, k, i]
    d_qd = (xp.dot(sw.transpose(0, 2, 1), qd) + xp.dot(qd, sw.reshape(n, n * n)).reshape(n, n)).T
    return d_q, d_qd


def linear_inertia_matrix(p: TailParameters) -> FloatArray:
    """H(0) [kg m²], the linear model's constant inertia (slide "Tail Rigid Dynamics": c neglected)."""
    k = _coefficients(p)
    return k.H0 + xp.total(k.B, axis=0)


def kinetic_energy(q: ArrayLike, qd: ArrayLike, p: TailParameters) -> float:
    """E_T = ½ q̇ᵀ H(q) q̇ [J] (links plus entrained water; no added mass)."""
    qd = xp.asarray(qd)
    return 0.5 * xp.scalar(xp.dot(xp.dot(qd, inertia_matrix(q, p)), qd))


def link_points(q: ArrayLike, p: TailParameters) -> FloatArray:
    """Joint points p_1..p_4 and the trailing edge p_5 in the plane, shape (5, 2) [m]."""
    q = np.asarray(q, dtype=float)
    theta = np.cumsum(q)
    steps = np.column_stack((np.cos(theta), np.sin(theta))) * np.asarray(p.link_lengths)[:, None]
    return np.vstack((np.zeros((1, 2)), np.cumsum(steps, axis=0)))


def point_position(q: ArrayLike, p: TailParameters, link: int, distance: float) -> FloatArray:
    """Position (2,) [m] of the point on link ``link`` (1..4) at ``distance`` [m] from its joint."""
    _check_link(link)
    q = np.asarray(q, dtype=float)
    theta = float(np.sum(q[:link]))
    base = link_points(q, p)[link - 1]
    return base + distance * np.array([math.cos(theta), math.sin(theta)])


def point_jacobian(q: ArrayLike, p: TailParameters, link: int, distance: float) -> FloatArray:
    """Translational Jacobian (2, 4) of a point on link ``link`` (1..4) at ``distance`` from its joint.

    Column k ≤ link: ẑ × (r − p_k) = (−(r − p_k)_y, (r − p_k)_x); columns k > link are zero
    (REFERENCE A1). A force F (2,) [N] at the point loads the joints with τ_ext = Jᵀ F [N m].
    Float arithmetic (called every step by the disturbance FMU); :func:`link_points` gives the same points.
    Symbols too (components/backend.py: the native ``TorqueDisturbance``).
    """
    _check_link(link)
    lengths = p.link_lengths
    theta = xp.scalar(q[0])  # type: ignore[index]
    thetas = [theta]
    for i in range(1, link):
        theta = theta + xp.scalar(q[i])  # type: ignore[index]
        thetas.append(theta)
    # r − p_k summed from the point back to joint k (segments: the point on its link, then the whole links
    # before it), so no coordinate is subtracted from a sum holding it (the same operations traced or not)
    arms = [*lengths[: link - 1], distance]
    dx = arms[-1] * xp.cos(thetas[-1])
    dy = arms[-1] * xp.sin(thetas[-1])
    jac = xp.zeros((2, N_LINKS), like=(dx, dy))
    for k in range(link - 1, -1, -1):
        if k < link - 1:
            dx = arms[k] * xp.cos(thetas[k]) + dx
            dy = arms[k] * xp.sin(thetas[k]) + dy
        jac[0, k] = -dy
        jac[1, k] = dx
    return jac


def _check_link(link: int) -> None:
    if not isinstance(link, (int, np.integer)) or not 1 <= link <= N_LINKS:
        raise ValueError(f"link must be an integer in 1..{N_LINKS}, got {link!r}")


# ---- the chain on a moving base (the free-swimming vehicle, README "VCUUV free swimming") --------------
class ChainMomenta(NamedTuple):
    """Mass properties and momenta of the whole chain about joint 1, in the tail frame (x aft, y lateral,
    z up), relative to the base (the hull): what the hull needs to carry the tail (:mod:`.hull`)."""

    mass: float  # Σ m_i [kg]
    first_moment: FloatArray  # S = Σ m_i g_i [kg m], (2,)
    inertia: float  # I = Σ m_i |g_i|² + I_i about joint 1 [kg m²] (= H_11)
    momentum: FloatArray  # P = Σ m_i ġ_i [kg m/s], (2,), relative to the base
    angular_momentum: float  # L = Σ m_i g_i × ġ_i + I_i θ̇_i about joint 1 [kg m²/s] (= (H q̇)_1)


@lru_cache(maxsize=64)
def _cached_chain_constants(p: TailParameters) -> tuple[tuple[float, ...], ...]:
    return p.masses, p.link_inertias, p.link_lengths, p.com_distances


def _chain_constants(p: TailParameters) -> tuple[tuple[float, ...], ...]:
    """(masses, inertias, lengths, centres of mass) of ``p`` (its properties rebuild the tuples each call;
    cached for numbers)."""
    if p.symbolic:
        return p.masses, p.link_inertias, p.link_lengths, p.com_distances
    return _cached_chain_constants(p)


def chain_momenta(q: ArrayLike, qd: ArrayLike, p: TailParameters) -> ChainMomenta:
    """:class:`ChainMomenta` for one state (float arithmetic: the plant FMU calls it every step).

    g_i = p_i + c_i e(θ_i), ġ_i = Σ_{a<i} l_a θ̇_a e⊥(θ_a) + c_i θ̇_i e⊥(θ_i), e⊥(θ) = (−sin θ, cos θ).
    """
    masses, inertias, lengths, com = _chain_constants(p)
    theta = thetad = 0.0
    px = py = vx = vy = 0.0  # joint point p_i and its velocity
    sx = sy = mx = my = ang = inertia = 0.0
    for i in range(N_LINKS):
        theta += xp.scalar(q[i])  # type: ignore[index]
        thetad += xp.scalar(qd[i])  # type: ignore[index]
        cs, sn = xp.cos(theta), xp.sin(theta)
        gx, gy = px + com[i] * cs, py + com[i] * sn
        gvx, gvy = vx - com[i] * thetad * sn, vy + com[i] * thetad * cs
        m = masses[i]
        sx += m * gx
        sy += m * gy
        mx += m * gvx
        my += m * gvy
        inertia += m * (gx * gx + gy * gy) + inertias[i]
        ang += m * (gx * gvy - gy * gvx) + inertias[i] * thetad
        px, py = px + lengths[i] * cs, py + lengths[i] * sn
        vx, vy = vx - lengths[i] * thetad * sn, vy + lengths[i] * thetad * cs
    return ChainMomenta(xp.scalar(sum(masses)), xp.array([sx, sy]), inertia, xp.array([mx, my]), ang)


def first_moment_jacobian(q: ArrayLike, p: TailParameters) -> FloatArray:
    """∂S/∂q = Σ_i m_i J_L,i (2, 4) [kg m/rad]: column k is ẑ × Σ_{i ≥ k} m_i (g_i − p_k).

    Its transpose maps a translational acceleration of joint 1 onto the joints (:func:`moving_base_torques`).
    """
    masses, _, lengths, com = _chain_constants(p)
    theta = 0.0
    joints = [(0.0, 0.0)]
    coms = []
    for i in range(N_LINKS):
        theta += xp.scalar(q[i])  # type: ignore[index]
        cs, sn = xp.cos(theta), xp.sin(theta)
        jx, jy = joints[-1]
        coms.append((jx + com[i] * cs, jy + com[i] * sn))
        joints.append((jx + lengths[i] * cs, jy + lengths[i] * sn))
    jac = xp.zeros((2, N_LINKS), like=(theta, masses))
    mass_aft = sx = sy = 0.0
    for k in range(N_LINKS - 1, -1, -1):  # S_k = Σ_{i ≥ k} m_i g_i, M_k = Σ_{i ≥ k} m_i
        mass_aft += masses[k]
        sx += masses[k] * coms[k][0]
        sy += masses[k] * coms[k][1]
        rx, ry = sx - mass_aft * joints[k][0], sy - mass_aft * joints[k][1]
        jac[0, k], jac[1, k] = -ry, rx
    return jac


def moving_base_torques(
    q: ArrayLike, h: FloatArray, p: TailParameters, base_alpha: float, base_acc: ArrayLike
) -> FloatArray:
    """Joint torques [N m] the base's motion adds to the chain: H(q)[:, 1] α + (∂S/∂q)ᵀ a.

    The chain on a base that rotates at rate ω and angular acceleration α (about z, the same sense as q)
    with joint 1 accelerating at a (absolute, tail-frame components) obeys

        H(q)(q̈ + α e₁) + c(q, q̇ + ω e₁) + (∂S/∂q)ᵀ a = τ

    exactly: a rotation of the base is an offset of q1 for the chain (H and c depend on q2..q4 only), and the
    translation adds the inertial force −m_i a on every link. ``h`` is H(q) (already evaluated by the
    caller); the rate ω enters c through q̇ + ω e₁ (done by the caller, which evaluates c anyway).
    """
    torques = h[:, 0] * base_alpha
    ax, ay = xp.scalar(base_acc[0]), xp.scalar(base_acc[1])  # type: ignore[index]
    if xp.is_symbolic(ax, ay) or ax != 0.0 or ay != 0.0:  # symbols: traced whatever their value
        torques = torques + xp.dot(first_moment_jacobian(q, p).T, xp.array([ax, ay]))
    return torques
