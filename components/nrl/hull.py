"""Velocity-dependent hull and tail loads τ_hull = -D(ν)ν of the NRL vehicle (paper eq. 4.5; REFERENCE B5).

Paper eq. 4.5: forces and moments ½ ρ A V² C(α, β), with C_D = c + bα + aα² (c on the frontal area
A_F = W·H), C_L ∝ α, side force ∝ β, pitch moment ∝ α, yaw moment ∝ β. No CFD is available, so the
coefficients are plate/box-theory **estimates** (parameters.HullCoefficients). The loads, in body axes
for the flow velocity ν₁ = (u, v, w) (no current), at the CB:

1. Profile drag along the flow:  F = -½ρ A_F C_D V ν₁,  C_D = c + b sinα|cosα| + a_α sin²α + a_β sin²β,
   α = atan2(w, u), sinβ = v/V. To second order this is the paper's list X_u|u| = -½ρA_F c,
   X_ww = -½ρA_F(a_α + c/2), X_vv = -½ρA_F(a_β + c/2), Z_uw (drag part) = -½ρA_F c.
2. Hull lift (flat plate, slender-wing slope C_Lα = πAR/2 on S = W·L) at the centre of pressure
   x_cp (quarter chord): Z = -½ρ S C_Lα |u| (w - x_cp q), M = -x_cp Z; roll damping of the same
   lift with local incidence p·y: K = -½ρ S C_Lα |u| (W²/12) p. Side force likewise on the side area
   with C_Yβ = π(H/L)/2: Y = -½ρ A_S C_Yβ |u| (v + x_cp r), N = x_cp Y.
3. Kutta correction: the potential-flow Munk moment (M_A11 ν₁) × ν₁ that C_A(ν)ν contains (pitch:
   (Z_ẇ... i.e. (A33 - A11) u w, destabilising) is cancelled here, so the vehicle's total steady moment in
   translation is the lift of each surface at its centre of pressure (2. and 5.). The potential Munk
   moment assumes attached flow with no wake; a plate sheds its circulation at the trailing edge and
   its measured centre of pressure sits near the quarter chord (estimate, see HullCoefficients).
4. Cross-flow drag of the box (valid at hover, u = 0): plan face with local normal velocity
   w - q x + p y, side face with v + r x - p z, each element -½ρ C_Dc dA v_n|v_n|; integrated by
   Gauss–Legendre over the faces (gives Z_w|w|, M_q|q|, K_p|p|, Y_v|v|, N_r|r|).
5. Tail planes as flat plates (Helmbold slope, quarter-chord): horizontal tail
   Z = -½ρ S_h a_h |u| ((1 - dε/dα) w - x_h q) - ½ρ C_Dc S_h w_h|w_h|, M = -x_h Z, plus roll damping
   -½ρ a_h S_h |u| b_h²/12 p; vertical tail Y = -½ρ S_v a_v |u| (v + x_v r - z_v p) - cross-flow,
   K = -z_v Y, N = x_v Y. These give the pitch and yaw stiffness and the rate damping
   (Z_uq, M_uq, N_ur, K_p) that make the open-loop dive plane stable.

|u| instead of u in the lift terms keeps them opposing the cross velocity in either direction of
travel; every term is finite at ν = 0 (hover) and at u = 0 (no division by u).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from biouuv.components import backend as xp

from .added_mass import added_mass_matrix
from .parameters import NRLParameters
from .rigid_body import skew

_N_FACE = 6  # Gauss points per face direction for the cross-flow drag
_GX, _GW = np.polynomial.legendre.leggauss(_N_FACE)


def hull_lift_slope(params: NRLParameters) -> float:
    """C_Lα = f · π AR / 2 on the planform area S = W·L, AR = W/L (slender flat plate, f = 1 estimated) [1/rad]."""
    return params.coefficients.lift_slope_factor * 0.5 * np.pi * params.hull.aspect_ratio


def tail_lift_slope(tail, params: NRLParameters) -> float:
    """dC_L/dα of a tail plate [1/rad]: Helmbold's slope times the tails' factor (1 estimated)."""
    return params.coefficients.tail_lift_slope_factor * tail.lift_slope


def hull_side_force_slope(params: NRLParameters) -> float:
    """C_Yβ = π (H/L) / 2 on the side area L·H (the hull's side as a slender plate) [1/rad]."""
    return 0.5 * np.pi * params.hull.side_aspect_ratio


def centre_of_pressure(params: NRLParameters) -> float:
    """x_cp of the hull lift and side force [m]: L/2 - (fraction from nose)·L (= +L/4 by default)."""
    L = params.hull.length
    return 0.5 * L - params.coefficients.centre_of_pressure_from_nose * L


@lru_cache(maxsize=64)
def _face_grids(params: NRLParameters):
    """Gauss points and area weights of the plan (x, y) and side (x, z) faces."""
    L, W, H = params.hull.length, params.hull.width, params.hull.height
    x = 0.5 * L * _GX
    wx = 0.5 * L * _GW
    y = 0.5 * W * _GX
    wy = 0.5 * W * _GW
    z = 0.5 * H * _GX
    wz = 0.5 * H * _GW
    px, py = (a.ravel() for a in np.meshgrid(x, y, indexing="ij"))
    pa = np.outer(wx, wy).ravel()
    sx, sz = (a.ravel() for a in np.meshgrid(x, z, indexing="ij"))
    sa = np.outer(wx, wz).ravel()
    return (px, py, pa), (sx, sz, sa)


@lru_cache(maxsize=64)
def _face_arms(params: NRLParameters) -> tuple[np.ndarray, np.ndarray]:
    """The cross-flow drag's sums as one product each: rows (1, y, -x) on the plan face, (1, -z, x) on the side."""
    (px, py, _), (sx, sz, _) = _face_grids(params)
    return np.array([np.ones_like(px), py, -px]), np.array([np.ones_like(sx), -sz, sx])


@lru_cache(maxsize=64)
def _translational_added_mass(params: NRLParameters) -> np.ndarray:
    return added_mass_matrix(params)[:3, :3].copy()


def profile_drag_coefficient(u: float, v: float, w: float, params: NRLParameters) -> float:
    """C_D(α, β) = c + b sinα|cosα| + a_α sin²α + a_β sin²β (dimensionless, on A_F); c at ν₁ = 0."""
    c = params.coefficients
    V2 = u * u + v * v + w * w
    uw2 = u * u + w * w
    sin2_a = xp.choose(uw2 > 0.0, lambda: w * w / uw2, lambda: 0.0)
    sa_ca = xp.choose(uw2 > 0.0, lambda: w * abs(u) / uw2, lambda: 0.0)
    sin2_b = xp.choose(V2 > 0.0, lambda: v * v / V2, lambda: 0.0)
    return c.drag_c + c.drag_b * sa_ca + c.drag_a_alpha * sin2_a + c.drag_a_beta * sin2_b


def hull_load(nu: np.ndarray, params: NRLParameters) -> np.ndarray:
    """τ_hull = -D(ν)ν [N, N·m]: hull and tail velocity loads at the CB, body axes (see module doc)."""
    u, v, w, p, q, r = (xp.scalar(a) for a in nu)
    rho = params.rho
    hull, coef = params.hull, params.coefficients
    half_rho = 0.5 * rho
    tau = xp.zeros(6, like=nu)
    au = abs(u)

    # 1. profile drag along the flow
    V = xp.sqrt(u * u + v * v + w * w)
    cd = profile_drag_coefficient(u, v, w, params)
    tau[:3] += -half_rho * hull.frontal_area * cd * V * xp.array([u, v, w])

    # 2. hull lift, side force and roll damping of the flat plate
    xcp = centre_of_pressure(params)
    z_lift = -half_rho * hull.planform_area * hull_lift_slope(params) * au * (w - xcp * q)
    y_side = -half_rho * hull.side_area * hull_side_force_slope(params) * au * (v + xcp * r)
    tau[1] += y_side
    tau[2] += z_lift
    tau[3] += -half_rho * hull.planform_area * hull_lift_slope(params) * au * hull.width**2 / 12.0 * p
    tau[4] += -xcp * z_lift
    tau[5] += xcp * y_side

    # 3. Kutta correction: cancel the translational Munk moment of C_A(ν)ν
    nu1 = xp.array([u, v, w])
    # ν₁ × (M_A,11 ν₁); np.cross is ~8× slower
    tau[3:] += xp.dot(skew(nu1), xp.dot(_translational_added_mass(params), nu1))

    # 4. cross-flow drag of the box faces
    (px, py, pa), (sx, sz, sa) = _face_grids(params)
    plan_arms, side_arms = _face_arms(params)
    vn = w - q * px + p * py
    fz = -half_rho * coef.crossflow_cd * pa * vn * np.abs(vn)
    z_force, z_roll, z_pitch = xp.dot(plan_arms, fz)  # Σ fz, Σ y fz, Σ -x fz, in index order (backend.dot)
    tau[2] += z_force
    tau[3] += z_roll
    tau[4] += z_pitch
    vs = v + r * sx - p * sz
    fy = -half_rho * coef.crossflow_cd * sa * vs * np.abs(vs)
    y_force, y_roll, y_yaw = xp.dot(side_arms, fy)  # Σ fy, Σ -z fy, Σ x fy
    tau[1] += y_force
    tau[3] += y_roll
    tau[5] += y_yaw

    # 5. tail planes
    ht = params.horizontal_tail
    xh = ht.x_aerodynamic_centre
    w_h = w - xh * q
    z_h = -half_rho * ht.area * tail_lift_slope(ht, params) * au * ((1.0 - coef.downwash_gradient) * w - xh * q)
    z_h += -half_rho * coef.crossflow_cd * ht.area * w_h * abs(w_h)
    tau[2] += z_h
    tau[4] += -xh * z_h
    tau[3] += -half_rho * ht.area * tail_lift_slope(ht, params) * au * ht.span**2 / 12.0 * p

    vt = params.vertical_tail
    xv, zv = vt.x_aerodynamic_centre, vt.z_centroid
    v_t = v + xv * r - zv * p
    y_v = -half_rho * vt.area * tail_lift_slope(
        vt, params
    ) * au * v_t - half_rho * coef.crossflow_cd * vt.area * v_t * abs(v_t)
    tau[1] += y_v
    tau[3] += -zv * y_v
    tau[5] += xv * y_v
    return tau


def hull_derivatives(params: NRLParameters) -> dict[str, float]:
    """The paper's hydrodynamic coefficients (eq. 4.5 list, Ridley et al. 2003 form) implied by hull_load.

    Dimensional, SI, for u > 0 and small angles; "_D" moment terms are those of D(ν) alone (with the
    Kutta correction), "_total" adds the Munk part of C_A(ν) (so M_uw_total = Σ lift·x_cp).
    """
    rho = params.rho
    h, c = params.hull, params.coefficients
    AF, S, AS = h.frontal_area, h.planform_area, h.side_area
    xcp = centre_of_pressure(params)
    ht, vt = params.horizontal_tail, params.vertical_tail
    xh, xv, zv = ht.x_aerodynamic_centre, vt.x_aerodynamic_centre, vt.z_centroid
    kh = 0.5 * rho * ht.area * tail_lift_slope(ht, params)
    kv = 0.5 * rho * vt.area * tail_lift_slope(vt, params)
    kl = 0.5 * rho * S * hull_lift_slope(params)
    ks = 0.5 * rho * AS * hull_side_force_slope(params)
    A = added_mass_matrix(params)
    munk_pitch = A[2, 2] - A[0, 0]
    munk_yaw = A[1, 1] - A[0, 0]
    eps = 1.0 - c.downwash_gradient
    Z_uw = -(kl + 0.5 * rho * AF * c.drag_c + kh * eps)
    M_uw_total = kl * xcp + kh * eps * xh
    N_uv_total = -ks * xcp - kv * xv
    return {
        "X_u|u|": -0.5 * rho * AF * c.drag_c,
        "X_uw": -0.5 * rho * AF * c.drag_b,
        "X_ww": -0.5 * rho * AF * (c.drag_a_alpha + c.drag_c / 2),
        "X_vv": -0.5 * rho * AF * (c.drag_a_beta + c.drag_c / 2),
        "Z_uw": Z_uw,
        "Z_uq": kl * xcp + kh * xh,
        "M_uw_D": M_uw_total - munk_pitch,
        "M_uw_total": M_uw_total,
        "M_uq": -(kl * xcp**2 + kh * xh**2),
        "Y_uv": -(ks + 0.5 * rho * AF * c.drag_c + kv),
        "Y_ur": -(ks * xcp + kv * xv),
        "N_uv_D": N_uv_total + munk_yaw,
        "N_uv_total": N_uv_total,
        "N_ur": -(ks * xcp**2 + kv * xv**2),
        "K_up": -(kl * h.width**2 / 12 + kh * ht.span**2 / 12 + kv * zv**2),
        "Z_w|w|": -0.5 * rho * c.crossflow_cd * (S + ht.area),
        "M_q|q|": -0.5 * rho * c.crossflow_cd * (h.width * 2 * (h.length / 2) ** 4 / 4 + ht.area * abs(xh) ** 3),
        "munk_pitch": munk_pitch,
        "munk_yaw": munk_yaw,
    }
