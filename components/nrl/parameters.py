"""Parameters of the NRL pectoral-fin UUV (Geder et al., NRL; REFERENCE B4/B5), SI units.

Everything is a frozen dataclass so a parameter set is hashable (models cache matrices per set) and a
variant is made with :func:`dataclasses.replace`. Frames (Fossen): NED earth frame with depth z
positive down; body frame at the centre of buoyancy (CB), x forward, y starboard, z down.

Values the paper does not give are **estimates**; each carries its reasoning in a comment.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from biouuv.units import G0, INCH

from .mass_budget import BudgetSpec, MassProperties, mass_properties
from .paper_plant import PAPER_LOOP

# Hull as printed in the paper (section 2): 13 in long, 7 in wide, 1.3 in high.
HULL_LENGTH = 13.0 * INCH
HULL_WIDTH = 7.0 * INCH
HULL_HEIGHT = 1.3 * INCH


def helmbold_lift_slope(aspect_ratio: float) -> float:
    """Lift-curve slope of a flat plate wing, Helmbold's low-aspect-ratio formula [1/rad].

    a = 2π A / (2 + sqrt(A² + 4)); tends to π A / 2 (slender wing) for A → 0 and 2π for A → ∞.
    """
    return 2.0 * math.pi * aspect_ratio / (2.0 + math.sqrt(aspect_ratio**2 + 4.0))


@dataclass(frozen=True)
class HullGeometry:
    """Rectangular prism hull (paper section 2), body frame at its centroid (= CB) [m]."""

    length: float = HULL_LENGTH
    width: float = HULL_WIDTH
    height: float = HULL_HEIGHT

    @property
    def volume(self) -> float:
        """Displaced volume L·W·H [m³] (1.94 L)."""
        return self.length * self.width * self.height

    @property
    def frontal_area(self) -> float:
        """A_F = W·H [m²], the paper's reference area for the coefficients of eq. 4.5."""
        return self.width * self.height

    @property
    def planform_area(self) -> float:
        """S = W·L [m²], plan (x–y) area: reference of the plate lift and heave cross-flow drag."""
        return self.width * self.length

    @property
    def side_area(self) -> float:
        """A_S = L·H [m²], side (x–z) area: reference of the side force and sway cross-flow drag."""
        return self.length * self.height

    @property
    def aspect_ratio(self) -> float:
        """AR = W² / (W·L) = W/L of the flat hull seen as a wing (REFERENCE B5)."""
        return self.width**2 / self.planform_area

    @property
    def side_aspect_ratio(self) -> float:
        """H² / (H·L) = H/L of the hull's side seen as a (vertical) wing, for the side force."""
        return self.height**2 / self.side_area


@dataclass(frozen=True)
class TailPlane:
    """A flat-plate tail surface (rectangular), positions in body axes [m].

    ``normal`` is the body axis the plate's normal points along: 2 (z) for the horizontal tail,
    1 (y) for the vertical tail. ``x_leading_edge`` is the most forward x of the plate;
    ``y_centroid``/``z_centroid`` locate its centroid. The aerodynamic centre is the quarter chord.
    """

    chord: float
    span: float
    x_leading_edge: float
    z_centroid: float
    normal: int
    y_centroid: float = 0.0

    @property
    def area(self) -> float:
        return self.chord * self.span

    @property
    def aspect_ratio(self) -> float:
        return self.span / self.chord

    @property
    def lift_slope(self) -> float:
        """dC_L/dα [1/rad], Helmbold (low aspect ratio plate)."""
        return helmbold_lift_slope(self.aspect_ratio)

    @property
    def x_trailing_edge(self) -> float:
        return self.x_leading_edge - self.chord

    @property
    def x_aerodynamic_centre(self) -> float:
        """Quarter-chord point (thin-plate theory) [m]."""
        return self.x_leading_edge - 0.25 * self.chord


# Estimate (tail planes; the paper shows them in Fig. 1 but gives no size): both plates 2 in chord,
# leading edge at the hull's trailing edge (x = -L/2). Horizontal tail 6 in span (a little narrower than
# the 7 in hull, AR 3) in the hull mid-plane; vertical tail 2 in high (AR 1) standing on the hull's top
# (centroid z = -H/2 - 1 in). Sized so that the tails' restoring moment (lift slope x area x lever arm,
# with the hull's downwash) is of the order of the flat hull's destabilising lift moment, which is what
# the paper's "stabilising surfaces ... to prevent yaw motion and further damp pitch oscillation" asks.
def _default_horizontal_tail() -> TailPlane:
    return TailPlane(chord=2.0 * INCH, span=6.0 * INCH, x_leading_edge=-HULL_LENGTH / 2, z_centroid=0.0, normal=2)


def _default_vertical_tail() -> TailPlane:
    return TailPlane(
        chord=2.0 * INCH,
        span=2.0 * INCH,
        x_leading_edge=-HULL_LENGTH / 2,
        z_centroid=-HULL_HEIGHT / 2 - 1.0 * INCH,
        normal=1,
    )


@dataclass(frozen=True)
class HullCoefficients:
    """Coefficient fits of the hull loads (paper eq. 4.5; REFERENCE B5), all **estimates** (no CFD).

    Drag along the flow: C_D(α, β) = c + b α + a_α α² + a_β β² on the frontal area A_F (paper's fit
    form; b = 0 because the flat box is symmetric top/bottom and port/starboard). Lift: slender flat-plate
    theory C_L = (π AR / 2) α on the planform area (equivalently ρπ(W/2)² U² α, the slender-body lift).
    """

    drag_c: float = 1.0  # estimate: bluff flat box end-on, C_D ≈ 1 on W·H (REFERENCE B5)
    drag_b: float = 0.0  # estimate: zero by the box's top/bottom symmetry
    drag_a_alpha: float = 2.0  # estimate: REFERENCE B5 "a ≈ 2" (profile-drag rise with α, on A_F)
    drag_a_beta: float = 2.0  # estimate: same rise in sideslip (no data; the paper fits the same form)
    # Estimate: normal-flow drag of a flat plate of aspect ratio ~0.5-2 (Hoerner, Fluid-Dynamic Drag
    # ch. 3: 1.17-1.2); used for the box's cross-flow drag (hover heave, pitch/roll/yaw rates) and tails.
    crossflow_cd: float = 1.2
    # Estimate: centre of pressure of the hull's lift at the quarter chord from the leading edge (thin
    # plate theory; low-aspect-ratio rectangular plates measure 0.15-0.25 c). The hull's total steady
    # pitch (yaw) moment is its lift (side force) times this arm: the potential-flow Munk moment of
    # C_A(ν) is replaced by it (see hull.py: "Kutta correction").
    centre_of_pressure_from_nose: float = 0.25
    # Estimate: downwash the hull induces at the horizontal tail, dε/dα. Lifting line far behind the
    # wing gives 2 C_Lα / (π AR) = 1.0 for this hull; at its trailing edge about half of that.
    downwash_gradient: float = 0.5
    # Factors on the plate-theory lift slopes of the hull (π AR / 2 = 0.846/rad) and of the tails (Helmbold);
    # 1 in the estimated set. The identification (components/nrl/identification.py) moves them within bounds.
    lift_slope_factor: float = 1.0
    tail_lift_slope_factor: float = 1.0


@dataclass(frozen=True)
class FinFits:
    """Pectoral fin pair force fits vs rib-deflection multiple δ (paper Fig. 7; REFERENCE B2/B5).

    Polynomials as coefficient tuples (c0, c1, c2, ...) in δ, forces of the **pair** in newtons; each
    fin gives half. Lift is positive up (along -z body).
    """

    thrust_mean: tuple[float, ...] = (0.06, 0.06, 0.12)  # estimate, REFERENCE B5 (×4 rigid → flexible)
    lift_mean: tuple[float, ...] = (0.1914, 0.2742)  # paper eq. 6.2 (B' = 0.2742 B, E' = 0.1914 B + E)
    thrust_p2p: tuple[float, ...] = (0.3, 0.2, 0.1)  # estimate, REFERENCE B5 (Fig. 7b shape)
    lift_p2p: tuple[float, ...] = (0.4, 0.2, 0.1)  # estimate, REFERENCE B5 (Fig. 7b shape)
    # Estimate: spanwise (lateral) force of each fin, mean zero, outward positive, with the same
    # peak-to-peak as the lift (the stroke plane is inclined, so the spanwise and vertical oscillations
    # are of one order). The two fins' lateral forces cancel for symmetric flapping (eq. 4.8).
    lateral_p2p: tuple[float, ...] = (0.4, 0.2, 0.1)
    frequency: float = 2.0  # Hz, paper section 6.2
    # Estimate: phases of the oscillating parts within a stroke (not given; only relevant to ripple).
    phase_thrust: float = 0.0
    phase_lift: float = 0.0
    phase_lateral: float = 0.0
    delta_min: float = 0.0
    delta_max: float = 1.0
    # k_T: scale of the whole thrust (mean and ripple) on REFERENCE B5's estimate; 1 estimated, identified
    # against eq. 6.3 (it sets the trim speed u0, which the paper does not state).
    thrust_scale: float = 1.0
    # τ [s]: actuation lag, the fin does the previous stroke's δ for the first τ of a new stroke (0 estimated;
    # identified from the paper's margins, linearise.PAPER_LOOP).
    actuation_lag: float = 0.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.actuation_lag < self.period:
            raise ValueError(f"actuation_lag = {self.actuation_lag} s must lie in [0, {self.period}) (one stroke)")

    @property
    def period(self) -> float:
        """Stroke period 1/f [s] (0.5 s)."""
        return 1.0 / self.frequency


@dataclass(frozen=True)
class AddedMassFactors:
    """Three-dimensional corrections of the hull's strip-theory added mass (paper eq. 4.2), heave and pitch.

    Strip theory (C_A = 1 per section) ignores the flow round the ends of a finite plate, so it overestimates.
    The hull's strip block M_hull is scaled as S M_hull S, S = diag(1, 1, √f_heave, 1, √f_pitch, 1) (stays
    symmetric positive definite; Z_q̇ scales with √(f_heave f_pitch)). Bounds: 1 (strip theory) down to the
    exact three-dimensional value of a thin elliptic disk of the hull's planform ratio 7:13 (Lamb,
    Hydrodynamics §373: 0.81 in heave, 0.63 in pitch, :func:`added_mass.elliptic_disk_factors`) lowered by
    0.9 for a rectangle's corners (a square plate carries 0.58 of its strip value against the circular disk's
    2/π = 0.64): [0.70, 1] and [0.55, 1]. The estimated set keeps strip theory, as the paper does.
    """

    heave: float = 1.0
    pitch: float = 1.0


@dataclass(frozen=True)
class NRLParameters:
    """Full parameter set of the NRL vehicle (REFERENCE B4/B5; mass budget: :mod:`mass_budget`).

    Weight, buoyancy, their centres and the moving body's mass and inertia are not parameters: they follow
    from the part table ``budget`` (:func:`mass_budget.mass_properties`). The body frame's origin O is the
    hull's geometric centre (where the added mass and the hull loads are computed); with the flooded hull the
    centre of buoyancy r_B is the centroid of the solids' volume, a millimetre from O.
    """

    rho: float = 1000.0  # kg/m³, laboratory tank fresh water (REFERENCE B5)
    g: float = G0  # m/s²
    hull: HullGeometry = field(default_factory=HullGeometry)
    budget: BudgetSpec = field(default_factory=BudgetSpec)
    # Fin roots x = +0.03 m ahead of O (REFERENCE B5: "fins at the sides, ahead of the centre"); the trim lead
    # balances their lift moment in hover (mass_budget: level hover), so the vehicle trims level at δ = 0.5
    # when still, and the forward-flight trim follows from the hull loads.
    fin_x: float = 0.03  # m
    fin_y: float = 0.10  # m, ± (left fin at -y, right at +y), REFERENCE B5
    fin_z: float = 0.0  # m, REFERENCE B5
    horizontal_tail: TailPlane = field(default_factory=_default_horizontal_tail)
    vertical_tail: TailPlane = field(default_factory=_default_vertical_tail)
    coefficients: HullCoefficients = field(default_factory=HullCoefficients)
    added_mass: AddedMassFactors = field(default_factory=AddedMassFactors)
    fins: FinFits = field(default_factory=FinFits)

    def __hash__(self) -> int:
        # the models cache matrices per parameter set (lru_cache): hash the nested fields once per instance
        cached = self.__dict__.get("_hash")
        if cached is None:
            cached = hash(tuple(getattr(self, f.name) for f in dataclasses.fields(self)))
            object.__setattr__(self, "_hash", cached)
        return cached

    @property
    def mass_properties(self) -> MassProperties:
        """The closed mass budget (cached per parameter set)."""
        return mass_properties(self)

    @property
    def weight(self) -> float:
        """W = m_s g of the solids (2.2 lb) [N]."""
        return self.mass_properties.weight

    @property
    def buoyancy(self) -> float:
        """B = ρ g V of the solids' volume [N]."""
        return self.mass_properties.buoyancy

    @property
    def net_weight(self) -> float:
        """W − B [N] (F̄_L(0.5) = 0.329 N by the budget's closing rule)."""
        return self.mass_properties.net_weight

    @property
    def mass(self) -> float:
        """m of the moving body, solids + entrained water [kg] (M_RB)."""
        return self.mass_properties.moving_mass

    @property
    def r_G(self) -> np.ndarray:
        """Centre of gravity of the weight (x_G, 0, z_G) [m], in g(η)."""
        return self.mass_properties.r_G

    @property
    def r_B(self) -> np.ndarray:
        """Centre of buoyancy (x_B, 0, z_B) [m], in g(η)."""
        return self.mass_properties.r_B

    @property
    def r_M(self) -> np.ndarray:
        """Centre of mass of the moving body (solids + entrained water) [m], in M_RB."""
        return self.mass_properties.r_M

    @property
    def x_G(self) -> float:
        return float(self.r_G[0])

    @property
    def z_G(self) -> float:
        return float(self.r_G[2])

    @property
    def inertia_origin(self) -> np.ndarray:
        """I_O of the moving body about O [kg·m²] (the parts as boxes, the entrained water)."""
        return self.mass_properties.inertia_origin

    def fin_positions(self) -> tuple[np.ndarray, np.ndarray]:
        """Left and right fin root positions (x_l, y_l, z_l), (x_r, y_r, z_r) [m] (eq. 4.8)."""
        from biouuv.components import backend as xp  # parameters is imported before the backend's users

        left = xp.array([self.fin_x, -self.fin_y, self.fin_z])
        right = xp.array([self.fin_x, self.fin_y, self.fin_z])
        return left, right


def with_values(params: NRLParameters, values: dict[str, float]) -> NRLParameters:
    """``params`` with the fields named by dotted paths replaced, e.g. {"coefficients.lift_slope_factor": 0.5}."""
    for path, value in values.items():
        params = _replace_path(params, path.split("."), value)
    return params


def _replace_path(obj, names: list[str], value):
    if len(names) == 1:
        return dataclasses.replace(obj, **{names[0]: value})
    return dataclasses.replace(obj, **{names[0]: _replace_path(getattr(obj, names[0]), names[1:], value)})


PARAMETER_SETS = ("estimated", "identified")

# The identified set: the bounded, regularised fit of our eq. 6.2-6.3 plant to the paper's eq. 6.3
# (components/nrl/identification.py; `python tools/nrl_identify.py` prints these, rounded to 4 digits), and
# the actuation lag from the paper's margins (paper_plant.PAPER_LOOP; `python tools/nrl_stability.py
# --paper-loop`). Six of the seven fitted parameters end at a bound: the paper's gain is not reachable within
# the physical bounds (see identification.py and README "System identification against eq. 6.3").
IDENTIFIED_VALUES: dict[str, float] = {
    "fins.thrust_scale": 4.0,
    "coefficients.lift_slope_factor": 0.5,
    "coefficients.tail_lift_slope_factor": 1.2,
    "coefficients.centre_of_pressure_from_nose": 0.3,
    "coefficients.downwash_gradient": 0.0,
    "added_mass.heave": 0.7885,
    "added_mass.pitch": 0.55,
    "fins.actuation_lag": PAPER_LOOP["lag"],
}


def parameter_set(name: str = "identified") -> NRLParameters:
    """The named parameter set: "estimated" (REFERENCE B4/B5 and the mass budget's estimates) or "identified"
    (the estimated set with :data:`IDENTIFIED_VALUES`)."""
    if name == "estimated":
        return NRLParameters()
    if name == "identified":
        return with_values(NRLParameters(), IDENTIFIED_VALUES)
    raise ValueError(f"unknown parameter_set {name!r}; choose one of {PARAMETER_SETS}")
