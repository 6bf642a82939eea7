"""Added mass of the NRL vehicle by strip theory (paper eq. 4.2-4.4; REFERENCE B1/B4).

The hull is a rectangular prism L × W × H. Strip theory with C_A = 1: every 2-D section moving normal
to one of its sides of length 2a carries the flat-plate added mass ρπa² per unit length (2a the section
dimension normal to the motion); rolling, a plate section carries ρπa⁴/8. The section values are
integrated over the third dimension, rotations with the lever arm squared (Patton 1965; Fossen 1994):

  -X_u̇ = ∫_{-W/2}^{W/2} ρπ(H/2)² dy          (x–z sections, surge)
  -Y_v̇ = ∫_{-L/2}^{L/2} ρπ(H/2)² dx          (y–z sections, sway)
  -Z_ẇ = ∫_{-L/2}^{L/2} ρπ(W/2)² dx          (y–z sections, heave)
  -K_ṗ = ∫_{-L/2}^{L/2} ρπ(W/2)⁴/8 dx        (y–z sections rolling)
  -M_q̇ = ∫ x² ρπ(W/2)² dx
  -N_ṙ = ∫ x² ρπ(H/2)² dx + ∫ y² ρπ(H/2)² dy  (both strip families, as the paper's eq. 4.2)

and the vertical tail as a flat plate of span L_f (paper eq. 4.3): ¼ρπ L_f² per unit chord, with its
x² moment for N_ṙ (and z² for K_ṗ, since it stands above the hull). The horizontal tail is taken the
same way (¼ρπ b_h² per unit chord, heave and pitch); the paper lists only the vertical tail.

Strip theory ignores the flow round the plate's ends; :class:`parameters.AddedMassFactors` scales the hull's
heave and pitch (1 by default, as the paper; the bounds from :func:`elliptic_disk_factors`, Lamb's exact
elliptic disk).

Each strip contributes m(s) g gᵀ ds to M_A, g = [n; r(s) × n] for its normal n at its position r(s),
so M_A is symmetric positive semi-definite by construction and carries the off-diagonal couplings
(e.g. Z_q̇ of the tail). Integrals use Gauss–Legendre quadrature (exact for these polynomials); the
closed forms are in :func:`hull_added_mass_closed_form` for checking.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .parameters import NRLParameters
from .rigid_body import coriolis_from_mass

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(12)

DERIVATIVE_NAMES = ("X_udot", "Y_vdot", "Z_wdot", "K_pdot", "M_qdot", "N_rdot")


def plate_added_mass_2d(rho: float, width: float) -> float:
    """Added mass per unit length of a 2-D flat plate of width 2a moving normal to itself: ρπa² [kg/m]."""
    return rho * np.pi * (0.5 * width) ** 2


def plate_rotational_added_inertia_2d(rho: float, width: float) -> float:
    """Added moment of inertia per unit length of a 2-D plate of width 2a rotating about its centre:
    ρπa⁴/8 [kg·m] (Newman 1977, Marine Hydrodynamics, table 4.2)."""
    return rho * np.pi * (0.5 * width) ** 4 / 8.0


def strip_integral(f, lo: float, hi: float) -> np.ndarray:
    """∫_lo^hi f(s) ds by 12-point Gauss–Legendre (exact for polynomials up to degree 23).

    ``f`` maps a 1-D array of stations to an array whose first axis is the station axis.
    """
    s = 0.5 * (hi - lo) * _GAUSS_X + 0.5 * (hi + lo)
    vals = np.asarray(f(s), dtype=float)
    return 0.5 * (hi - lo) * np.tensordot(_GAUSS_W, vals, axes=(0, 0))


def _strip_matrix(mass_per_length: float, normal: int, positions) -> tuple:
    """Integrand m g gᵀ for strips of one family: positions(s) → (n, 3) array of strip positions."""
    n_vec = np.zeros(3)
    n_vec[normal] = 1.0

    def integrand(s: np.ndarray) -> np.ndarray:
        r = positions(s)
        g = np.concatenate([np.broadcast_to(n_vec, r.shape), np.cross(r, n_vec)], axis=1)
        return mass_per_length * g[:, :, None] * g[:, None, :]

    return integrand


def _integrate_family(mass_per_length: float, normal: int, axis: int, lo: float, hi: float, offset):
    """∫ m g gᵀ ds over strips stacked along body ``axis`` from lo to hi at fixed ``offset`` position."""
    offset = np.asarray(offset, dtype=float)

    def positions(s: np.ndarray) -> np.ndarray:
        r = np.tile(offset, (s.size, 1))
        r[:, axis] = s
        return r

    return strip_integral(_strip_matrix(mass_per_length, normal, positions), lo, hi)


@lru_cache(maxsize=64)
def _breakdown(params: NRLParameters) -> dict[str, np.ndarray]:
    rho = params.rho
    L, W, H = params.hull.length, params.hull.width, params.hull.height
    zero = (0.0, 0.0, 0.0)
    hull = np.zeros((6, 6))
    # y–z sections stacked along x: heave (2a = W) and sway (2a = H), rolling plate (2a = W)
    hull += _integrate_family(plate_added_mass_2d(rho, W), 2, 0, -L / 2, L / 2, zero)
    hull += _integrate_family(plate_added_mass_2d(rho, H), 1, 0, -L / 2, L / 2, zero)
    hull[3, 3] += plate_rotational_added_inertia_2d(rho, W) * L
    # x–z sections stacked along y: surge (2a = H), with their y² moment for N_ṙ (eq. 4.2)
    hull += _integrate_family(plate_added_mass_2d(rho, H), 0, 1, -W / 2, W / 2, zero)
    f = params.added_mass  # three-dimensional end corrections (parameters.AddedMassFactors)
    scale = np.sqrt([1.0, 1.0, f.heave, 1.0, f.pitch, 1.0])
    hull = scale[:, None] * hull * scale[None, :]

    vt = params.vertical_tail
    vertical = _integrate_family(
        plate_added_mass_2d(rho, vt.span),  # ¼ρπL_f², eq. 4.3
        vt.normal,
        0,
        vt.x_trailing_edge,
        vt.x_leading_edge,
        (0.0, vt.y_centroid, vt.z_centroid),
    )
    vertical[3, 3] += plate_rotational_added_inertia_2d(rho, vt.span) * vt.chord

    ht = params.horizontal_tail
    horizontal = _integrate_family(
        plate_added_mass_2d(rho, ht.span),
        ht.normal,
        0,
        ht.x_trailing_edge,
        ht.x_leading_edge,
        (0.0, ht.y_centroid, ht.z_centroid),
    )
    horizontal[3, 3] += plate_rotational_added_inertia_2d(rho, ht.span) * ht.chord
    return {"hull": hull, "vertical_tail": vertical, "horizontal_tail": horizontal}


def added_mass_breakdown(params: NRLParameters) -> dict[str, np.ndarray]:
    """M_A contributions of the hull, the vertical tail and the horizontal tail (6×6 each) [kg, kg·m²]."""
    return {k: v.copy() for k, v in _breakdown(params).items()}


def added_mass_matrix(params: NRLParameters) -> np.ndarray:
    """M_A = -[X_u̇ … ; …] (6×6, symmetric, positive definite) [kg, kg·m, kg·m²] (Fossen 1994)."""
    return sum(_breakdown(params).values())


def added_mass_derivatives(M_A: np.ndarray) -> dict[str, float]:
    """Diagonal hydrodynamic derivatives X_u̇ … N_ṙ (negative numbers, Fossen's notation) of M_A."""
    return {name: -float(M_A[i, i]) for i, name in enumerate(DERIVATIVE_NAMES)}


def hull_added_mass_closed_form(params: NRLParameters) -> dict[str, float]:
    """The strip integrals of the box hull in closed form (for checking; REFERENCE B4 values).

    -X_u̇ = ρπH²W/4, -Y_v̇ = ρπH²L/4, -Z_ẇ = ρπW²L/4, -K_ṗ = ρπW⁴L/128,
    -M_q̇ = ρπW²L³/48, -N_ṙ = ρπH²(L³ + W³)/48.
    """
    rho, L, W, H = params.rho, params.hull.length, params.hull.width, params.hull.height
    pi = np.pi
    return {
        "X_udot": -rho * pi * H**2 * W / 4,
        "Y_vdot": -rho * pi * H**2 * L / 4,
        "Z_wdot": -rho * pi * W**2 * L / 4,
        "K_pdot": -rho * pi * W**4 * L / 128,
        "M_qdot": -rho * pi * W**2 * L**3 / 48,
        "N_rdot": -rho * pi * H**2 * (L**3 + W**3) / 48,
    }


def ellipsoid_integrals(a: float, b: float, c: float) -> tuple[float, float, float]:
    """Lamb's α0, β0, γ0 of an ellipsoid with semi-axes a, b, c (Hydrodynamics §114):
    α0 = abc ∫₀^∞ dλ / ((a² + λ) Δ), Δ = √((a² + λ)(b² + λ)(c² + λ)), likewise β0 (b²), γ0 (c²)."""
    from scipy.integrate import quad

    def delta(lam: float) -> float:
        return math.sqrt((a * a + lam) * (b * b + lam) * (c * c + lam))

    def integral(s2: float) -> float:
        # λ = t² removes the 1/√λ behaviour at the thin axis
        def f(t: float) -> float:
            return 2.0 * t / ((s2 + t * t) * delta(t * t))

        knee = 10.0 * min(a, b, c)
        return a * b * c * (quad(f, 0.0, knee, limit=200)[0] + quad(f, knee, math.inf, limit=200)[0])

    return integral(a * a), integral(b * b), integral(c * c)


def elliptic_disk_factors(length: float, width: float, rho: float = 1000.0) -> dict[str, float]:
    """Exact three-dimensional added mass of a thin elliptic disk (axes ``length`` along x, ``width`` along y)
    over its strip-theory value, heave and pitch (Lamb, Hydrodynamics §373, the disk as the limit c → 0):

      heave  m_z = ρ (4/3)π abc γ0 / (2 − γ0)              strip ∫ ρπ y(x)² dx = (4/3) ρπ a b²
      pitch  I_y = ρ (4/3)π abc (c² − a²)² (α0 − γ0) / (5 [2(c² − a²) + (c² + a²)(γ0 − α0)])
                                                           strip ∫ x² ρπ y(x)² dx = (4/15) ρπ a³ b²

    For a circular disk these are (8/3)ρa³ and (16/45)ρa⁵ (ratios 2/π and 0.42). The bounds of
    :class:`parameters.AddedMassFactors` start from them.
    """
    a, b = 0.5 * length, 0.5 * width
    c = 1e-5 * min(a, b)
    alpha, _, gamma = ellipsoid_integrals(a, b, c)
    volume = 4.0 / 3.0 * math.pi * a * b * c
    heave = rho * volume * gamma / (2.0 - gamma)
    pitch = rho * volume / 5.0 * (c * c - a * a) ** 2 * (alpha - gamma)
    pitch /= 2.0 * (c * c - a * a) + (c * c + a * a) * (gamma - alpha)
    return {
        "heave": heave / (4.0 / 3.0 * rho * math.pi * a * b * b),
        "pitch": pitch / (4.0 / 15.0 * rho * math.pi * a**3 * b * b),
        "heave_added_mass": heave,
        "pitch_added_inertia": pitch,
    }


def added_mass_coriolis(M_A: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """C_A(ν) (Fossen): :func:`coriolis_from_mass` applied to M_A. Contains the Munk moment
    (A33 - A11) u w in pitch (destabilising), and the surge–heave couplings A33 w q, A11 u q."""
    return coriolis_from_mass(M_A, nu)
