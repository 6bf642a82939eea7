"""The VCUUV hull: planar dynamics of the free-swimming robot tuna (surge, sway, yaw), carrying its tail.

**Frames.** Body axes at O (x forward, y starboard, z down; Fossen 2011, ch. 6), O = the centre of buoyancy
of the vehicle's envelope, which is also its centre of gravity with the tail straight (the vehicle is
trimmed, :func:`estimate_hull`). Earth axes: x north, y east, heading ψ from north, clockwise, continuous
(never wrapped). The tail's own frame (components/tail/rigid.py, lighthill.py) has x = ξ aft of joint 1
(the "bridge"), y starboard, z up: ξ = x_J1 − x, y_tail = y, and angles, rates and moments about z change
sign (ω_tail = −r).

**Momentum form (Kirchhoff's equations of a deforming body).** The state is the total generalised
momentum conjugate to ν = (u, v, r) — of the rigid hull, the rigid tail links and the water's impulse
around the whole body — in body axes, p = ∂T/∂ν:

    p = M(q) ν + p_rel(q, q̇)
    ṗ_x = r p_y + X,   ṗ_y = −r p_x + Y,   ṗ_r = −(u p_y − v p_x) + N        (Kirchhoff; Fossen 2011 §6.3)

These are the base's equations of a floating multibody system, exact whatever the tail does: the tail's
shape motion enters only through its mass properties and relative momentum (p_rel, from ``TailPlant``) and
the water's impulse of that motion (from ``TailHydrodynamics``), never through its accelerations. With no
external load (X, Y, N) the total momentum is conserved exactly (``tests/tail/test_swimming_fmus.py``).

- M(q) = hull (m_h, CoM x_h, I_h) + the tail links' composite inertia about O (from the chain's mass m_t,
  first moment S and inertia I_J1 about joint 1) + the water: A_uu (surge) and the strips' lateral added
  mass over the whole body, A = ∫ m_a [1, x]ᵀ[1, x] dx, m_a = ¼ ρ π s(x)² (slender-body theory, the
  section depth s; exact for an ellipse of any width moving sideways; Newman 1977, ch. 4 and 7; the tail
  uses the same strips, :mod:`.lighthill`).
- p_rel = the links' momentum relative to the hull (P, L about joint 1) + the water's impulse of the tail's
  own motion (∫ m_a w_r, ∫ x m_a w_r; w_r = J q̇ + U J' q), moved to O.
- X, Y, N: the loads that are not impulse rates. From the tail (``TailHydrodynamics``): the thrust at the
  trailing edge and the shedding force −U m_a(L) w(L) there. From the hull: the surge resistance and a
  cross-flow drag. The Munk moment and Fossen's C_A(ν)ν come out of Kirchhoff's −(u p_y − v p_x), with
  p_y holding the water's lateral impulse: slender-body theory for the whole vehicle (Lighthill 1960;
  Newman 1977, ch. 7) — the strip force f = −(∂t + U ∂x)(m_a w) integrated from the nose (m_a = 0) to the TE.

**Every coefficient is an estimate** (the documents give only length 8 ft, weight 300 lb, max depth
19.54 in); :func:`estimate_hull` derives each one, and README "VCUUV free swimming" tables them:

- hull = nose to joint 1: 8 ft − the tail's 44 in = 52 in;
- section depth: elliptic nose to the maximum 19.54 in (documents) at 35 % of the length (estimate: a
  thunniform body is deepest near a third of its length), then a parabola down to the tail's first station
  (16.6 in, REFERENCE A4) at joint 1; the tail body continues along the tail's stations to the peduncle
  (joint 4), then the caudal fin;
- elliptic sections of width κ × depth, κ from **neutral buoyancy**: ρ V_envelope = 300 lb + the tail's
  free-flood water (the vehicle was "trimmed for neutral buoyancy", documents);
- hull mass 300 lb − the tail links' dry 21 kg; its CoM where the whole vehicle's CG (tail straight) falls
  on the centre of buoyancy (trim); its yaw inertia that of a uniform solid of the hull's envelope;
- surge added mass: Lamb's k1 of the prolate spheroid of the vehicle's length and volume (Lamb 1932 §373);
- surge resistance ("dead body"): ITTC-1957 friction line C_F = 0.075/(log₁₀ Re − 2)² on the wetted
  surface of the body (Re on the nose-to-peduncle length) with Hoerner's form factor
  1 + 1.5 (d/l)^1.5 + 7 (d/l)³, plus the caudal fin (both faces, Re on its chord) with the foil form factor
  1 + 2 t/c + 60 (t/c)⁴, t/c = 0.12 (Hoerner 1965, ch. 6); Re floored at 10⁵ (the line's range; the drag
  below that speed is under 0.1 N);
- **swimming drag reduction**: the resistance × (1 − ``drag_reduction``); RoboTuna's "dead-body resistance
  decreases from swimming motion (70 %)" is ``drag_reduction = 0.7`` (documents); default 0;
- cross-flow drag of the hull's sections, ½ ρ C_D s |w| w with C_D = 1.2 (circular cylinder, subcritical;
  Hoerner 1965 ch. 3, the cross-flow drag principle of Allen & Perkins 1951); the tail's sections are left
  to Lighthill's reactive theory (no resistive force on them).

SI units throughout.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from biouuv.components import backend as xp
from biouuv.units import FOOT, INCH, POUND_MASS

from .lighthill import BaseMotion, DiscreteLighthill
from .parameters import DEFAULT_TAIL, TailParameters

FloatArray = NDArray[np.float64]

VEHICLE_LENGTH = 8.0 * FOOT
"""Overall length 8 ft (documents, slide "Length 8 ft, Weight 300 lb")."""
VEHICLE_WEIGHT = 300.0 * POUND_MASS
"""Dry weight 300 lb as a mass [kg] (documents)."""
MAX_DEPTH = 19.54 * INCH
"""Maximum body depth 19.54 in (documents, speaker notes #15)."""

MIN_REYNOLDS = 1.0e5
_LN10 = math.log(10.0)
_NODES = 24  # Gauss nodes on the nose and on the afterbody (s² is a trigonometric / plain polynomial there)
_CROSSFLOW_NODES = 8


def ittc_friction(reynolds: float) -> float:
    """ITTC-1957 model-ship correlation line C_F = 0.075 / (log₁₀ Re − 2)², Re floored at 10⁵.

    log₁₀ Re as ln Re / ln 10 (``backend.log``: the C library's ``log`` in both FMU flavours; CasADi has no
    ``log10`` of its own), the square as a product (the C compiler turns ``pow(x, 2)`` into x·x, which the C
    library's ``pow`` can miss by an ulp)."""
    re = xp.choose(reynolds > MIN_REYNOLDS, lambda: xp.scalar(reynolds), lambda: MIN_REYNOLDS)
    excess = xp.log(re) / _LN10 - 2.0
    return 0.075 / (excess * excess)


def body_form_factor(diameter: float, length: float) -> float:
    """Hoerner's form factor of a streamlined body of revolution, 1 + 1.5 (d/l)^1.5 + 7 (d/l)³ (Hoerner 1965, ch. 6)."""
    ratio = diameter / length
    return 1.0 + 1.5 * ratio**1.5 + 7.0 * ratio**3


def foil_form_factor(thickness_ratio: float) -> float:
    """Hoerner's form factor of a foil section, 1 + 2 t/c + 60 (t/c)⁴ (Hoerner 1965, ch. 6)."""
    return 1.0 + 2.0 * thickness_ratio + 60.0 * thickness_ratio**4


def spheroid_surge_coefficient(length: float, volume: float) -> float:
    """Lamb's k1 of the prolate spheroid of this length and volume (Lamb 1932 §373): k1 = α₀ / (2 − α₀),
    α₀ = 2 (1 − e²)/e³ (½ ln((1 + e)/(1 − e)) − e), e² = 1 − (b/a)², a = length/2, V = 4/3 π a b²."""
    a = 0.5 * length
    b = math.sqrt(3.0 * volume / (4.0 * math.pi * a))
    if b >= a:
        raise ValueError(f"the equivalent spheroid is not prolate (length {length} m, volume {volume} m3)")
    e = math.sqrt(1.0 - (b / a) ** 2)
    alpha0 = 2.0 * (1.0 - e * e) / e**3 * (0.5 * math.log((1.0 + e) / (1.0 - e)) - e)
    return alpha0 / (2.0 - alpha0)


def ellipse_perimeter_factor(width_ratio: float) -> float:
    """Perimeter / depth of an ellipse of depth s and width κ s (Ramanujan): (π/2)[3(1 + κ) − √((3 + κ)(1 + 3κ))]."""
    k = width_ratio
    return 0.5 * math.pi * (3.0 * (1.0 + k) - math.sqrt((3.0 + k) * (1.0 + 3.0 * k)))


@dataclass(frozen=True)
class HullParameters:
    """The hull's geometry, mass and drag coefficients (lengths from the nose, SI). ``None`` fields are
    derived by :func:`estimate_hull` (use :data:`DEFAULT_HULL`, where they are filled in)."""

    length: float = VEHICLE_LENGTH  # overall length, documents
    bridge_position: float | None = None  # nose to joint 1: length − tail length
    max_depth: float = MAX_DEPTH  # documents
    max_depth_position: float = 0.35 * VEHICLE_LENGTH  # estimate: deepest at ~1/3 of the length
    bridge_depth: float | None = None  # depth at joint 1: the tail's first station
    width_ratio: float | None = None  # κ: section width / depth, from neutral buoyancy
    mass: float | None = None  # 300 lb − the tail's dry mass
    cg_position: float | None = None  # nose to the hull's own CoM: the vehicle trimmed (CG on the CB)
    yaw_inertia: float | None = None  # about the hull's CoM: uniform solid of the hull envelope
    surge_added_mass: float | None = None  # Lamb's k1 ρ V
    density: float = 1025.0  # sea water, as the tail's
    viscosity: float = 1.188e-6  # kinematic, sea water at 15 °C (ITTC 2011 tables) [m²/s]
    crossflow_drag_coefficient: float = 1.2  # circular cylinder, subcritical (Hoerner 1965)
    fin_thickness_ratio: float = 0.12  # caudal fin t/c (estimate: a NACA 0012-like section)
    drag_reduction: float = 0.0  # swimming drag reduction: 0.7 = RoboTuna's 70 % (documents)

    def __post_init__(self) -> None:
        if xp.is_symbolic(*self.__dict__.values()):  # traced (the native FMU's bounds check the values)
            return
        if not 0.0 <= self.drag_reduction < 1.0:
            raise ValueError(f"HullParameters.drag_reduction must lie in [0, 1), got {self.drag_reduction}")
        for name in ("length", "max_depth", "max_depth_position", "density", "viscosity"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"HullParameters.{name} must be > 0, got {getattr(self, name)}")


class HullProfile:
    """Section depth s(d) of the envelope, d from the nose [m], and its quadrature (module docstring).

    Hull (0 ≤ d ≤ d_J1): s = s_max √(1 − (1 − d/d_m)²) for d ≤ d_m (elliptic nose), then
    s = s_max − (s_max − s_J1)((d − d_m)/(d_J1 − d_m))². Tail body: the tail's stations (joints 1..4).
    """

    def __init__(self, hull: HullParameters, tail: TailParameters, nodes: int = _NODES) -> None:
        self.hull, self.tail = hull, tail
        self.bridge = float(hull.bridge_position)  # type: ignore[arg-type]
        d_m = float(hull.max_depth_position)
        if not 0.0 < d_m < self.bridge:
            raise ValueError(f"the maximum depth must lie between the nose and joint 1 (d_m = {d_m} m)")
        phi, wphi = np.polynomial.legendre.leggauss(nodes)
        phi = 0.25 * math.pi * (phi + 1.0)  # [0, π/2]
        wphi = 0.25 * math.pi * wphi
        x, wx = np.polynomial.legendre.leggauss(nodes)
        aft = d_m + 0.5 * (self.bridge - d_m) * (x + 1.0)
        # d = d_m (1 − cos φ) on the nose removes the √ singularity of s at d = 0
        self.nodes = np.concatenate((d_m * (1.0 - np.cos(phi)), aft))
        self.weights = np.concatenate((d_m * np.sin(phi) * wphi, 0.5 * (self.bridge - d_m) * wx))
        self.depths = self.depth(self.nodes)

    def depth(self, d: ArrayLike) -> FloatArray:
        """s(d) [m] on the hull (0 ≤ d ≤ d_J1)."""
        d = np.asarray(d, dtype=float)
        h = self.hull
        s_max, d_m, s_j = float(h.max_depth), float(h.max_depth_position), float(h.bridge_depth)  # type: ignore[arg-type]
        nose = s_max * np.sqrt(np.clip(1.0 - (1.0 - d / d_m) ** 2, 0.0, None))
        aft = s_max - (s_max - s_j) * ((d - d_m) / (self.bridge - d_m)) ** 2
        return np.where(d <= d_m, nose, aft)

    def tail_body_integrals(self) -> tuple[float, float, float]:
        """(∫ s, ∫ s², ∫ d s²) over the tail's body, joint 1 to joint 4 (linear depths, exact 3-point Gauss)."""
        st = xp.asarray(self.tail.joint_positions)
        sd = xp.asarray(self.tail.section_depths[: len(st)])
        x, w = np.polynomial.legendre.leggauss(3)
        i1 = i2 = i3 = 0.0
        for a, b in itertools.pairwise(st):  # sums in index order (backend.dot): the same bits traced or not
            xi = 0.5 * (a + b) + 0.5 * (b - a) * x
            s = xp.interp(xi, st, sd)
            ww = 0.5 * (b - a) * w
            i1 += xp.scalar(xp.dot(ww, s))
            i2 += xp.scalar(xp.dot(ww, s**2))
            i3 += xp.scalar(xp.dot(ww, (self.bridge + xi) * s**2))
        return i1, i2, i3

    def fin_area(self) -> float:
        """Planform area of the caudal fin (link 4: joint 4 to the TE, span s linear) [m²], one face."""
        x4, length = self.tail.joint_positions[-1], self.tail.length
        return 0.5 * (length - x4) * (self.tail.section_depths[-2] + self.tail.section_depths[-1])


def estimate_hull(hull: HullParameters = HullParameters(), tail: TailParameters = DEFAULT_TAIL) -> HullParameters:
    """Fill in every ``None`` field of ``hull`` from the documents' figures and the tail's estimates.

    - bridge position = length − the tail's length; bridge depth = the tail's first station;
    - κ from neutral buoyancy: ρ (π/4) κ ∫ s² = 300 lb + the tail's free-flood water (the envelope: hull and
      tail body to the peduncle; the fin's volume neglected);
    - hull mass = 300 lb − the tail's dry mass; its CoM d_h such that the vehicle's CG (tail straight,
      links at their centres of mass) lies on the centre of buoyancy;
    - yaw inertia about its CoM: a uniform solid of the hull envelope, ∫ [(d − d_c)² A + π κ³ s⁴/64] ρ_h dd
      (A = π κ s²/4, d_c the hull's centroid);
    - surge added mass k1 ρ V (Lamb).
    """
    if hull.bridge_position is None:
        hull = replace(hull, bridge_position=hull.length - tail.length)
    if hull.bridge_depth is None:
        hull = replace(hull, bridge_depth=tail.section_depths[0])
    profile = HullProfile(hull, tail)
    s, w, d = profile.depths, profile.weights, profile.nodes
    _, tail_s2, tail_ds2 = profile.tail_body_integrals()
    hull_s2 = float(w @ s**2)
    dry_tail = float(sum(tail.dry_masses))
    total = VEHICLE_WEIGHT + float(sum(tail.water_masses))  # what the envelope must displace
    if hull.width_ratio is None:
        hull = replace(hull, width_ratio=total / (hull.density * 0.25 * math.pi * (hull_s2 + tail_s2)))
    kappa = float(hull.width_ratio)  # type: ignore[arg-type]
    if hull.mass is None:
        hull = replace(hull, mass=VEHICLE_WEIGHT - dry_tail)
    m_h = float(hull.mass)  # type: ignore[arg-type]
    area_factor = 0.25 * math.pi * kappa
    volume = area_factor * (hull_s2 + tail_s2)
    centre_of_buoyancy = area_factor * (float(w @ (d * s**2)) + tail_ds2) / volume
    if hull.cg_position is None:
        link_com = [hull.bridge_position + x + c for x, c in zip(tail.joint_positions, tail.com_distances, strict=True)]
        tail_moment = sum(m * x for m, x in zip(tail.masses, link_com, strict=True))
        vehicle_mass = m_h + sum(tail.masses)
        hull = replace(hull, cg_position=(vehicle_mass * centre_of_buoyancy - tail_moment) / m_h)
    if hull.yaw_inertia is None:
        hull_volume = area_factor * hull_s2
        centroid = area_factor * float(w @ (d * s**2)) / hull_volume
        per_volume = (
            float(w @ ((d - centroid) ** 2 * area_factor * s**2)) + float(w @ (math.pi * kappa**3 * s**4 / 64.0))
        ) / hull_volume
        hull = replace(hull, yaw_inertia=m_h * per_volume)
    if hull.surge_added_mass is None:
        k1 = spheroid_surge_coefficient(hull.length, volume)
        hull = replace(hull, surge_added_mass=k1 * hull.density * volume)
    return hull


DEFAULT_HULL = estimate_hull()
"""The estimates of the module docstring, with every derived field filled in."""


class TailCoupling(NamedTuple):
    """What the hull needs from the tail, in the tail frame about joint 1 (README "VCUUV free swimming").

    From ``TailPlant`` (:func:`.rigid.chain_momenta`): ``mass``, ``first_moment`` (2), ``inertia``,
    ``momentum`` (2), ``angular_momentum``. From ``TailHydrodynamics``: the water's impulse of the tail's
    motion ``impulse``, ``impulse_moment`` (:meth:`~.lighthill.DiscreteLighthill.relative_impulse`), the
    strips' added mass for the hull's motion ``added_mass`` (∫ m_a, ∫ m_a x, ∫ m_a x²), and the bridge loads
    ``force`` (2: x aft, y) and ``moment`` (z up) (:meth:`~.lighthill.DiscreteLighthill.bridge_loads`).
    """

    mass: float = 0.0
    first_moment: tuple[float, float] = (0.0, 0.0)
    inertia: float = 0.0
    momentum: tuple[float, float] = (0.0, 0.0)
    angular_momentum: float = 0.0
    impulse: float = 0.0
    impulse_moment: float = 0.0
    added_mass: tuple[float, float, float] = (0.0, 0.0, 0.0)
    force: tuple[float, float] = (0.0, 0.0)
    moment: float = 0.0

    @classmethod
    def from_vector(cls, values: ArrayLike) -> TailCoupling:
        """From the 15 numbers in field order (the hull FMU's inputs)."""
        v = [xp.scalar(x) for x in values]  # type: ignore[union-attr]
        return cls(
            v[0], (v[1], v[2]), v[3], (v[4], v[5]), v[6], v[7], v[8], (v[9], v[10], v[11]), (v[12], v[13]), v[14]
        )

    def vector(self) -> FloatArray:
        """The 15 numbers in field order."""
        return xp.array(
            [
                self.mass,
                *self.first_moment,
                self.inertia,
                *self.momentum,
                self.angular_momentum,
                self.impulse,
                self.impulse_moment,
                *self.added_mass,
                *self.force,
                self.moment,
            ]
        )


def tail_coupling(
    q: ArrayLike, qd: ArrayLike, U: float, tail: TailParameters, hydro: DiscreteLighthill, base: BaseMotion
) -> TailCoupling:
    """The :class:`TailCoupling` a tail state gives (what ``TailPlant`` and ``TailHydrodynamics`` output)."""
    from .rigid import chain_momenta

    chain = chain_momenta(q, qd, tail)
    impulse, impulse_moment = hydro.relative_impulse(q, qd, U)
    bridge = hydro.bridge_loads(q, qd, U, base)
    return TailCoupling(
        chain.mass,
        (float(chain.first_moment[0]), float(chain.first_moment[1])),
        chain.inertia,
        (float(chain.momentum[0]), float(chain.momentum[1])),
        chain.angular_momentum,
        impulse,
        impulse_moment,
        hydro.base_added_mass,
        (-bridge.thrust, bridge.side_force),
        bridge.moment,
    )


class BridgeMotion(NamedTuple):
    """The hull's motion at joint 1, in the tail frame (what ``TailPlant`` and ``TailHydrodynamics`` read)."""

    base: BaseMotion  # lateral velocity, yaw rate and their rates in the hull frame (for the water)
    acceleration: tuple[float, float]  # absolute acceleration of joint 1 [m/s²] (for the links)


class HullModel:
    """The hull's constant properties (from :class:`HullParameters`) and its momentum equations.

    Args:
        params: with every field filled in (:func:`estimate_hull`; default :data:`DEFAULT_HULL`).
        tail: the tail whose envelope continues the hull (its stations give the wetted surface).
        hydrodynamics: ``False`` leaves out the hull's water (added mass, resistance, cross-flow drag): the
            vehicle in a vacuum, for the momentum-conservation test.
    """

    def __init__(
        self, params: HullParameters = DEFAULT_HULL, tail: TailParameters = DEFAULT_TAIL, hydrodynamics: bool = True
    ) -> None:
        missing = [name for name, value in params.__dict__.items() if value is None]
        if missing:
            raise ValueError(f"HullModel: fill in {missing} first (estimate_hull)")
        self.params, self.tail = params, tail
        self.hydrodynamics = bool(hydrodynamics)
        profile = HullProfile(params, tail)
        kappa = float(params.width_ratio)  # type: ignore[arg-type]
        rho = params.density
        # O: the centre of buoyancy of the envelope, as a distance from the nose
        _, tail_s2, tail_ds2 = profile.tail_body_integrals()
        s, w, d = profile.depths, profile.weights, profile.nodes
        self.volume = 0.25 * math.pi * kappa * (float(w @ s**2) + tail_s2)
        self.origin = 0.25 * math.pi * kappa * (float(w @ (d * s**2)) + tail_ds2) / self.volume
        self.bridge_x = self.origin - profile.bridge  # x_J1 in body axes (< 0)
        self.mass = float(params.mass)  # type: ignore[arg-type]
        self.cg_x = self.origin - float(params.cg_position)  # type: ignore[arg-type]
        self.yaw_inertia = float(params.yaw_inertia)  # type: ignore[arg-type]
        # hull strips (lateral added mass and cross-flow drag), body x of each node
        self._strip_x = self.origin - d
        self._strip_added_mass = w * 0.25 * rho * math.pi * s**2
        coarse = HullProfile(params, tail, nodes=_CROSSFLOW_NODES)  # |w| w is only C¹: fewer nodes suffice
        self._crossflow_nodes = tuple(
            zip(
                (self.origin - coarse.nodes).tolist(),
                (coarse.weights * 0.5 * rho * params.crossflow_drag_coefficient * coarse.depths).tolist(),
                strict=True,
            )
        )
        ma = self._strip_added_mass
        self.hull_added_mass = np.array([ma.sum(), ma @ self._strip_x, ma @ self._strip_x**2])  # A_vv, A_vr, A_rr
        self.surge_added_mass = float(params.surge_added_mass)  # type: ignore[arg-type]
        if not self.hydrodynamics:
            self.hull_added_mass = np.zeros(3)
            self.surge_added_mass = 0.0
        # surge resistance: wetted surfaces, lengths, form factors
        body_s, _, _ = profile.tail_body_integrals()
        self.body_length = profile.bridge + tail.joint_positions[-1]  # nose to peduncle
        self.body_wetted_area = ellipse_perimeter_factor(kappa) * (float(w @ s) + body_s)
        self.fin_wetted_area = 2.0 * profile.fin_area()
        self.fin_chord = tail.length - tail.joint_positions[-1]
        self.body_form_factor = body_form_factor(math.sqrt(kappa) * params.max_depth, self.body_length)
        self.fin_form_factor = foil_form_factor(params.fin_thickness_ratio)

    # ---- resistance ---------------------------------------------------------------------------------
    def dead_body_resistance(self, u: float) -> float:
        """Surge resistance of the straight vehicle towed at u [m/s] (ITTC-57 + form factors) [N], sign of u."""
        p = self.params
        speed = abs(u)
        c_body = ittc_friction(speed * self.body_length / p.viscosity) * self.body_form_factor * self.body_wetted_area
        c_fin = ittc_friction(speed * self.fin_chord / p.viscosity) * self.fin_form_factor * self.fin_wetted_area
        return 0.5 * p.density * u * speed * (c_body + c_fin)

    def resistance(self, u: float) -> float:
        """The swimming vehicle's surge resistance: the dead body's × (1 − drag_reduction) [N]."""
        return (1.0 - self.params.drag_reduction) * self.dead_body_resistance(u)

    def drag_area(self, u: float) -> float:
        """C_D S [m²] with R = ½ ρ u² C_D S at speed u (a number to compare with other drag estimates)."""
        return 2.0 * self.resistance(u) / (self.params.density * u * u)

    def crossflow(self, v: float, r: float) -> tuple[float, float]:
        """(Y, N) of the hull sections' cross-flow drag −½ ρ C_D s |w| w, w = v + r x [N, N m]."""
        y = n = 0.0
        for x, c in self._crossflow_nodes:
            w = v + r * x
            f = c * abs(w) * w
            y -= f
            n -= f * x
        return y, n

    # ---- momentum (float arithmetic: the hull FMU evaluates this in every RK4 stage) ----------------------
    # ``t`` is a TailCoupling as its 15 numbers (TailCoupling.vector(), or the hull FMU's inputs).
    def _mass_entries(self, t: ArrayLike) -> tuple[float, float, float, float, float]:
        """(m11, m13, m22, m23, m33) of M (m12 = 0): hull + the links' composite inertia about O + water."""
        xj = self.bridge_x
        m_t, f_x, f_y, i_j = xp.scalar(t[0]), xp.scalar(t[1]), xp.scalar(t[2]), xp.scalar(t[3])  # type: ignore[index]
        a0, a1, a2 = xp.scalar(t[9]), xp.scalar(t[10]), xp.scalar(t[11])  # type: ignore[index]
        s_x = m_t * xj - f_x  # the links' first moment about O, body axes (tail x is aft)
        i_o = i_j - 2.0 * xj * f_x + m_t * xj * xj
        h = self.hull_added_mass
        m, xg = self.mass, self.cg_x
        return (
            m + m_t + self.surge_added_mass,
            -f_y,
            m + m_t + h[0] + a0,
            m * xg + s_x + h[1] + xj * a0 - a1,
            self.yaw_inertia + m * xg * xg + i_o + h[2] + xj * xj * a0 - 2.0 * xj * a1 + a2,
        )

    def _relative(self, t: ArrayLike) -> tuple[float, float, float]:
        """p_rel: the links' momentum relative to the hull and the water's impulse of the tail's motion, at O
        in body axes (tail frame → body: x → −x, z moments → −)."""
        lateral = xp.scalar(t[5]) + xp.scalar(t[7])  # type: ignore[index]
        return -xp.scalar(t[4]), lateral, self.bridge_x * lateral - xp.scalar(t[6]) - xp.scalar(t[8])  # type: ignore[index]

    def body_velocity(
        self, momentum: ArrayLike, t: ArrayLike, surge: float | None = None
    ) -> tuple[float, float, float]:
        """ν = M⁻¹ (p − p_rel) for the tail's 15 numbers ``t``; M symmetric with m12 = 0 (Cramer's rule).

        ``surge``: the vehicle towed at u = ``surge`` (a carriage holds the speed, sway and yaw free): (v, r) from
        the lateral rows, M₂₂ v + M₂₃ r = p_y − p_rel,y, M₂₃ v + M₃₃ r = p_r − p_rel,r − M₁₃ u.
        """
        m11, m13, m22, m23, m33 = self._mass_entries(t)
        r1, r2, r3 = self._relative(t)
        if surge is not None:
            b2, b3 = xp.scalar(momentum[1]) - r2, xp.scalar(momentum[2]) - r3 - m13 * surge  # type: ignore[index]
            det = m22 * m33 - m23 * m23
            return surge, (m33 * b2 - m23 * b3) / det, (m22 * b3 - m23 * b2) / det
        b1, b2, b3 = xp.scalar(momentum[0]) - r1, xp.scalar(momentum[1]) - r2, xp.scalar(momentum[2]) - r3  # type: ignore[index]
        c11, c13, c22, c23, c33 = m22 * m33 - m23 * m23, -m13 * m22, m11 * m33 - m13 * m13, -m11 * m23, m11 * m22
        c12 = m13 * m23
        det = m11 * c11 + m13 * c13
        return (
            (c11 * b1 + c12 * b2 + c13 * b3) / det,
            (c12 * b1 + c22 * b2 + c23 * b3) / det,
            (c13 * b1 + c23 * b2 + c33 * b3) / det,
        )

    def viscous_loads(self, u: float, v: float, r: float) -> tuple[float, float, float]:
        """(X, Y, N) of the hull's own water: −resistance, cross-flow drag (zero without ``hydrodynamics``)."""
        if not self.hydrodynamics:
            return 0.0, 0.0, 0.0
        yc, nc = self.crossflow(v, r)
        return -self.resistance(u), yc, nc

    def _loads(self, u: float, v: float, r: float, t: ArrayLike) -> tuple[float, float, float]:
        """(X, Y, N) at O: the tail's bridge loads (thrust, shedding) and :meth:`viscous_loads`."""
        fx, fy = -xp.scalar(t[12]), xp.scalar(t[13])  # type: ignore[index]
        n = -xp.scalar(t[14]) + self.bridge_x * fy  # type: ignore[index]
        xv, yv, nv = self.viscous_loads(u, v, r)
        return fx + xv, fy + yv, n + nv

    def state_rates(
        self,
        state: ArrayLike,
        t: ArrayLike,
        viscous: tuple[float, float, float] | None = None,
        surge: float | None = None,
    ) -> tuple[float, ...]:
        """d/dt of (x, y, ψ, p_x, p_y, p_r) with the tail's values ``t`` (Fossen's kinematics, Kirchhoff);
        ``viscous``: the hull's own water loads if already known (held over a step by the FMU); ``surge``: towed
        at that speed (:meth:`body_velocity`; the carriage takes the surge equation: ṗ_x = 0, p_x = M₁₁ u + M₁₃ r
        + p_rel,x in the Kirchhoff terms)."""
        psi = xp.scalar(state[2])  # type: ignore[index]
        px, py = xp.scalar(state[3]), xp.scalar(state[4])  # type: ignore[index]
        u, v, r = self.body_velocity(state[3:], t, surge)  # type: ignore[index]
        if surge is not None:
            m11, m13, *_ = self._mass_entries(t)
            px = m11 * u + m13 * r + self._relative(t)[0]
        if viscous is None:
            x, y, n = self._loads(u, v, r, t)
        else:
            fy = xp.scalar(t[13])  # type: ignore[index]
            x, y = -xp.scalar(t[12]) + viscous[0], fy + viscous[1]  # type: ignore[index]
            n = -xp.scalar(t[14]) + self.bridge_x * fy + viscous[2]  # type: ignore[index]
        c, s = xp.cos(psi), xp.sin(psi)
        surge_rate = 0.0 if surge is not None else r * py + x
        return u * c - v * s, u * s + v * c, r, surge_rate, -r * px + y, -(u * py - v * px) + n

    def mass_matrix(self, tail: TailCoupling) -> FloatArray:
        """M (3, 3) in body axes at O: hull + the tail's links (composite, at their current shape) + water."""
        m11, m13, m22, m23, m33 = self._mass_entries(tail.vector())
        return xp.array([[m11, 0.0, m13], [0.0, m22, m23], [m13, m23, m33]])

    def relative_momentum(self, tail: TailCoupling) -> FloatArray:
        """p_rel (3,) at O in body axes (:meth:`_relative`)."""
        return xp.array(self._relative(tail.vector()))

    def velocity(self, momentum: ArrayLike, tail: TailCoupling) -> FloatArray:
        """ν = M⁻¹ (p − p_rel) [m/s, m/s, rad/s]."""
        return xp.array(self.body_velocity(momentum, tail.vector()))

    def momentum(self, nu: ArrayLike, tail: TailCoupling) -> FloatArray:
        """p = M ν + p_rel."""
        return xp.dot(self.mass_matrix(tail), xp.asarray(nu)) + self.relative_momentum(tail)

    def external_loads(self, nu: ArrayLike, tail: TailCoupling) -> FloatArray:
        """(X, Y, N) at O (:meth:`_loads`)."""
        u, v, r = (xp.scalar(x) for x in nu)  # type: ignore[union-attr]
        return xp.array(self._loads(u, v, r, tail.vector()))

    @staticmethod
    def momentum_rate(nu: ArrayLike, momentum: ArrayLike, loads: ArrayLike) -> FloatArray:
        """Kirchhoff: ṗ = (r p_y + X, −r p_x + Y, −(u p_y − v p_x) + N)."""
        u, v, r = (xp.scalar(x) for x in nu)  # type: ignore[union-attr]
        px, py, _ = (xp.scalar(x) for x in momentum)  # type: ignore[union-attr]
        x, y, n = (xp.scalar(f) for f in loads)  # type: ignore[union-attr]
        return xp.array([r * py + x, -r * px + y, -(u * py - v * px) + n])

    def bridge_motion(self, nu: ArrayLike, nu_dot: ArrayLike) -> BridgeMotion:
        """The hull's motion at joint 1 in the tail frame, from ν and its rate ν̇ (body axes).

        Lateral velocity v + r x_J1 and its body-frame rate v̇ + ṙ x_J1; yaw rate −r, −ṙ (z up); absolute
        acceleration of joint 1 (u̇ − r(v + r x_J1), v̇ + ṙ x_J1 + r u) in body axes, x reversed.
        """
        u, v, r = (xp.scalar(x) for x in nu)  # type: ignore[union-attr]
        ud, vd, rd = (xp.scalar(x) for x in nu_dot)  # type: ignore[union-attr]
        xj = self.bridge_x
        lateral, lateral_rate = v + r * xj, vd + rd * xj
        acc = (-(ud - r * lateral), lateral_rate + r * u)
        return BridgeMotion(BaseMotion(lateral, -r, lateral_rate, -rd), acc)

    def earth_momentum(self, momentum: ArrayLike, x: float, y: float, psi: float) -> FloatArray:
        """(P_north, P_east, L about the earth origin): constant without external loads."""
        px, py, pr = (xp.scalar(v) for v in momentum)  # type: ignore[union-attr]
        c, s = xp.cos(psi), xp.sin(psi)
        pn, pe = c * px - s * py, s * px + c * py
        return xp.array([pn, pe, pr + x * pe - y * pn])


__all__ = [
    "DEFAULT_HULL",
    "BridgeMotion",
    "HullModel",
    "HullParameters",
    "HullProfile",
    "TailCoupling",
    "estimate_hull",
    "tail_coupling",
]
