"""Mass budget of the NRL vehicle: weight, buoyancy, their centres and the moving body's inertia from a table
of parts (paper section 2; REFERENCE B4, which supersedes B5's mass, z_G and box-inertia rows).

The paper gives the hull (13 × 7 × 1.3 in), its dry weight (2.2 lb) "making it slightly negatively buoyant",
the battery (2600 mAh, 7 V NiMH), the electronics (ATmega644, a 3-axis accelerometer, two gyros, a depth
sensor, a radio) and the fins and tails (Fig. 1). A closed 13 × 7 × 1.3 in box would displace 1.94 L
(19.0 N of buoyancy against 9.8 N of weight), so the hull must be **flooded** (our inference; the paper does
not say so): it displaces only the volume of its solid parts, and the water inside moves with it. Every
mass, volume and position below is an **estimate** (marked in each part's ``source``) except the dry
weight. Three centres follow, and they are different points:

- the centre of gravity r_G of the weight W = m_s g (the solids, m_s = 2.2 lb): in g(η);
- the centre of buoyancy r_B of the displaced volume V (the solids' volume, B = ρ g V): in g(η);
- the centre of mass r_M of the moving body, the solids plus the entrained (flooded) water, whose mass m
  and inertia I_O go into M_RB only. The entrained water weighs nothing in water (its weight and its
  buoyancy cancel) and the external added mass M_A is that of the hull's outer shape, unchanged.

Two rows close the budget on the paper's two statements, as a builder trims a vehicle: the trim lead's mass
makes the dry weight 2.2 lb, and the trim float's volume makes W − B "slightly negative" by the design rule
that the fins hover the vehicle at mid-range rib deflection (F̄_L(δ = 0.5) = W − B = 0.329 N, REFERENCE
B5's reasoning: authority both ways). The lead lies on the bottom skin (as low as it goes), and by default
its x makes the vehicle hover level (the fins' lift moment about the origin balanced by x_G W − x_B B).
z_G then follows from where the parts are; nobody picks it. Entrained water in rotation: an ideal fluid in
a thin closed cavity turns with it almost rigidly in pitch and roll (for an elliptic cavity of the hull's
x–z section the potential-flow inertia is ((a² − b²)/(a² + b²))² = 0.96 of the rigid one; Lamb,
Hydrodynamics §72), less in yaw (0.30); the parts inside divide the cavity further, so it is taken as rigid.

Frame: body axes at the origin O, the hull's geometric centre (x forward, y starboard, z down); all
positions are the centres of each part's box. Inertia of each part: a uniform box of its size, shifted to O.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from biouuv.units import INCH, POUND_MASS

if TYPE_CHECKING:  # pragma: no cover - typing only (parameters imports this module)
    from .parameters import NRLParameters

DRY_WEIGHT = 2.2 * POUND_MASS  # kg, paper section 2 ("a dry weight of 2.2 pounds")

# Densities of the materials [kg/m³] (handbook values).
ABS = 1050.0  # ABS sheet 1030-1070
POLYCARBONATE = 1200.0
LEAD = 11340.0
PVC_FOAM = 100.0  # closed-cell PVC foam (Divinycell H100 class)

# Hull geometry as printed (paper section 2), needed here for the default positions; parameters.py has the same.
_L, _W, _H = 13.0 * INCH, 7.0 * INCH, 1.3 * INCH
SHELL_THICKNESS = INCH / 16  # m: 1/16 in ABS sheet (estimate)
_INNER_TOP = -(_H / 2 - SHELL_THICKNESS)  # z of the inside of the top skin
_INNER_BOTTOM = _H / 2 - SHELL_THICKNESS  # z of the inside of the bottom skin


@dataclass(frozen=True)
class Part:
    """One row of the mass budget (per side when ``mirrored``).

    ``volume`` is the water it displaces [m³] (0 for what sits inside the dry housing: the housing's outer
    volume counts for it); ``position`` the centre of its box [m], body axes at O; ``size`` the box [m] for its
    own inertia; ``inside_hull`` whether it takes room in the flooded interior (so that water is not entrained);
    ``mirrored`` one at +y and one at −y.
    """

    name: str
    mass: float
    volume: float
    position: tuple[float, float, float]
    size: tuple[float, float, float]
    inside_hull: bool
    source: str
    mirrored: bool = False

    def copies(self) -> tuple[Part, ...]:
        """The part itself, or its two mirror images (each with the per-side values)."""
        if not self.mirrored:
            return (self,)
        x, y, z = self.position
        return (
            Part(self.name, self.mass, self.volume, (x, -abs(y), z), self.size, self.inside_hull, self.source),
            Part(self.name, self.mass, self.volume, (x, abs(y), z), self.size, self.inside_hull, self.source),
        )


def _box(size: tuple[float, float, float]) -> float:
    return size[0] * size[1] * size[2]


# The dry housing (electronics and battery): a sealed polycarbonate box, 2 mm walls, on the bottom skin behind
# the fins' actuators. Its contents displace nothing of their own.
_HOUSING_SIZE = (0.140, 0.100, 0.027)
_HOUSING_X = -0.030
_HOUSING_Z = _INNER_BOTTOM - _HOUSING_SIZE[2] / 2
_HOUSING_WALL = 0.002
_HOUSING_WALL_VOLUME = _box(_HOUSING_SIZE) - _box(tuple(s - 2 * _HOUSING_WALL for s in _HOUSING_SIZE))
_CELL = 0.0145  # m, AA cell diameter (IEC R6: 14.5 mm × 50.5 mm)
_BATTERY_Z = _HOUSING_Z + _HOUSING_SIZE[2] / 2 - _HOUSING_WALL - _CELL / 2  # cells lying on the housing floor
_ACTUATOR_SIZE = (0.060, 0.030, 0.025)

INTERIOR_PARTS: tuple[Part, ...] = (
    Part(
        "battery: 6 NiMH AA cells, 7.2 V 2600 mAh",
        6 * 0.030 + 0.006,
        0.0,
        (_HOUSING_X, 0.0, _BATTERY_Z),
        (2 * 0.0505, 3 * _CELL, _CELL),
        True,
        "paper: 2600 mAh, 7 V NiMH; estimate: AA cells of 2600 mAh weigh 30 g (cell datasheets), 6 g of leads; "
        "in the dry housing on its floor. 7.2 V × 2.6 Ah over the paper's 50 min is 22 W, of the order of "
        "12 servos working",
    ),
    Part(
        "electronics: ATmega644 board, IMU, depth sensor, radio",
        0.040,
        0.0,
        (_HOUSING_X, 0.0, _BATTERY_Z - _CELL / 2 - 0.005),
        (0.080, 0.060, 0.010),
        True,
        "paper: ATmega644, 3-axis accelerometer, 2 gyros, depth sensor, wireless; estimate: 40 g of boards on "
        "stand-offs above the cells",
    ),
    Part(
        "dry housing: polycarbonate box 140 × 100 × 27 mm, 2 mm walls",
        POLYCARBONATE * _HOUSING_WALL_VOLUME + 0.010,
        _box(_HOUSING_SIZE),
        (_HOUSING_X, 0.0, _HOUSING_Z),
        _HOUSING_SIZE,
        True,
        "estimate: what keeps the electronics and cells dry in the flooded hull (fits between the actuators "
        "and the skins); walls + 10 g of lid screws and O-ring; displaces its outer volume",
    ),
    Part(
        "fin actuators: 5 rib servos + 1 stroke servo",
        5 * 0.009 + 0.020,
        0.045e-3,
        (0.030, _W / 2 - SHELL_THICKNESS - _ACTUATOR_SIZE[1] / 2, _INNER_BOTTOM - _ACTUATOR_SIZE[2] / 2),
        _ACTUATOR_SIZE,
        True,
        "paper: the ribs' deflections and the bulk rotation are servo-driven (section 6.1); estimate: five "
        "9 g micro servos and a 20 g stroke servo per fin, sealed, at the fin root against the side skin",
        mirrored=True,
    ),
    Part(
        "wiring, connectors, penetrators, fasteners",
        0.030,
        0.020e-3,
        (0.0, 0.0, 0.0),
        (0.20, 0.12, 0.02),
        True,
        "estimate: spread through the hull",
    ),
)


@dataclass(frozen=True)
class BudgetSpec:
    """The estimates that shape the budget beside the part rows, and the two closing rows' rules.

    ``lead_x``/``lead_z``: the trim lead's position; None: the rules (level hover; on the bottom skin).
    ``hover_delta``: rib deflection at which the fins' mean lift equals W − B (design rule, 0.5).
    """

    interior: tuple[Part, ...] = INTERIOR_PARTS
    dry_weight: float = DRY_WEIGHT  # kg, paper
    shell_thickness: float = SHELL_THICKNESS  # m, estimate: 1/16 in ABS sheet, a closed box with flood holes
    shell_density: float = ABS
    fin_mass: float = 0.025  # kg per fin, estimate: five ribs, membrane, root spar (polymer, 1250 kg/m³)
    fin_volume: float = 0.020e-3  # m³ per fin
    fin_span_centroid: float = 0.030  # m outboard of the fin root, estimate
    tail_thickness: float = INCH / 8  # m, 1/8 in ABS plates (estimate)
    tail_density: float = ABS
    hover_delta: float = 0.5
    lead_thickness: float = 0.003  # m, lead sheet
    lead_x: float | None = None
    lead_z: float | None = None
    float_density: float = PVC_FOAM
    float_thickness: float = 0.010  # m, a foam plate under the top skin
    float_x: float = 0.110  # m, ahead of the actuators, under the top skin (estimate)


@dataclass(frozen=True)
class MassProperties:
    """What the budget gives the model (SI). ``parts`` lists every row with both closing rows sized."""

    parts: tuple[Part, ...]
    solid_mass: float  # m_s [kg]
    weight: float  # W = m_s g [N]
    displaced_volume: float  # V [m³]
    buoyancy: float  # B = ρ g V [N]
    r_G: np.ndarray  # centre of gravity of the weight [m]
    r_B: np.ndarray  # centre of buoyancy [m]
    flooded_volume: float  # entrained water [m³]
    moving_mass: float  # m = m_s + ρ V_flooded [kg]
    r_M: np.ndarray  # centre of mass of the moving body [m]
    inertia_origin: np.ndarray  # I_O of the moving body about O [kg·m²]

    @property
    def net_weight(self) -> float:
        return self.weight - self.buoyancy


def box_inertia(mass: float, size: tuple[float, float, float], position) -> np.ndarray:
    """Inertia about O of a uniform box of ``mass`` and ``size`` centred at ``position``:
    I = m/12 diag(b² + c², a² + c², a² + b²) + m (|r|² 1 − r rᵀ) [kg·m²]."""
    a, b, c = size
    r = np.asarray(position, dtype=float)
    own = mass / 12.0 * np.diag([b * b + c * c, a * a + c * c, a * a + b * b])
    return own + mass * (float(r @ r) * np.eye(3) - np.outer(r, r))


def _shell_and_appendages(params: NRLParameters) -> tuple[Part, ...]:
    """The rows that follow the geometry of the parameters: shell, fins (at the fin roots) and tail plates."""
    spec, hull = params.budget, params.hull
    t = spec.shell_thickness
    L, W, H = hull.length, hull.width, hull.height
    shell_volume = L * W * H - (L - 2 * t) * (W - 2 * t) * (H - 2 * t)
    rows = [
        Part(
            "hull shell: 1/16 in ABS box, flooded",
            spec.shell_density * shell_volume,
            shell_volume,
            (0.0, 0.0, 0.0),
            (L, W, H),  # inertia: corrected below (outer minus inner box)
            False,
            "paper: 13 × 7 × 1.3 in; estimate: 1/16 in ABS walls",
        ),
        Part(
            "fin: 5 ribs, membrane, root spar",
            spec.fin_mass,
            spec.fin_volume,
            (params.fin_x, params.fin_y + spec.fin_span_centroid, params.fin_z),
            (0.06, 2 * spec.fin_span_centroid, 0.005),
            False,
            "paper: two fins (Palmisano et al. 2007); estimate: 25 g, 20 cm³ each",
            mirrored=True,
        ),
    ]
    for label, tail in (("horizontal", params.horizontal_tail), ("vertical", params.vertical_tail)):
        x = tail.x_leading_edge - tail.chord / 2
        size = (
            (tail.chord, tail.span, spec.tail_thickness)
            if tail.normal == 2
            else (tail.chord, spec.tail_thickness, tail.span)
        )
        volume = tail.chord * tail.span * spec.tail_thickness
        rows.append(
            Part(
                f"{label} tail: {tail.chord / INCH:g} × {tail.span / INCH:g} in ABS plate",
                spec.tail_density * volume,
                volume,
                (x, tail.y_centroid, tail.z_centroid),
                size,
                False,
                "paper: fixed tails (Fig. 1); estimate: size (parameters.TailPlane) and 1/8 in ABS",
            )
        )
    return tuple(rows)


def _closing_rows(params: NRLParameters, fixed: tuple[Part, ...]) -> tuple[Part, Part]:
    """Trim lead (mass: dry weight) and trim float (volume: W − B = F̄_L(hover δ)), see the module docstring."""
    from .fins import mean_lift  # fins imports parameters, which imports this module

    spec, rho, g = params.budget, params.rho, params.g
    net_target = float(mean_lift(spec.hover_delta, params.fins))
    volume_target = spec.dry_weight / rho - net_target / (rho * g)
    m_fixed = sum(p.mass for q in fixed for p in q.copies())
    v_fixed = sum(p.volume for q in fixed for p in q.copies())
    # m_lead + ρ_f V_f = dry weight − m_fixed,  m_lead/ρ_lead + V_f = V target − v_fixed
    A = np.array([[1.0, spec.float_density], [1.0 / LEAD, 1.0]])
    m_lead, v_float = (float(v) for v in np.linalg.solve(A, [spec.dry_weight - m_fixed, volume_target - v_fixed]))
    if m_lead <= 0.0 or v_float <= 0.0:
        raise ValueError(
            f"mass budget does not close: trim lead {m_lead * 1e3:.1f} g, trim float {v_float * 1e6:.1f} cm³ "
            f"(the parts weigh {m_fixed * 1e3:.1f} g and displace {v_fixed * 1e6:.1f} cm³)"
        )
    area_lead = m_lead / (LEAD * spec.lead_thickness)
    area_float = v_float / spec.float_thickness
    inner_bottom = params.hull.height / 2 - spec.shell_thickness
    lead_z = inner_bottom - spec.lead_thickness / 2 if spec.lead_z is None else spec.lead_z
    float_z = -(inner_bottom - spec.float_thickness / 2)
    side = float(np.sqrt(area_float))
    float_row = Part(
        "trim float: closed-cell PVC foam under the top skin",
        spec.float_density * v_float,
        v_float,
        (spec.float_x, 0.0, float_z),
        (side, side, spec.float_thickness),
        True,
        "closes the displacement: W − B = F̄_L(δ = 0.5) (the fins hover the vehicle at mid-range)",
    )
    lead_side = float(np.sqrt(area_lead))
    lead_size = (lead_side, lead_side, spec.lead_thickness)
    if spec.lead_x is not None:
        lead_x = spec.lead_x
    else:
        # level hover: the fins' lift moment x_f F̄_L (nose up) = x_G W − x_B B (eq. 4.3's M_HS at θ = 0)
        trial = Part("lead", m_lead, m_lead / LEAD, (0.0, 0.0, lead_z), lead_size, True, "")
        rows = (*fixed, float_row, trial)
        moment_w = g * sum(p.mass * p.position[0] for q in rows for p in q.copies())
        moment_b = rho * g * sum(p.volume * p.position[0] for q in rows for p in q.copies())
        fin_moment = params.fin_x * net_target  # lift up at fin_x, lift = W − B at hover
        lead_x = float((fin_moment - (moment_w - moment_b)) / (m_lead * g - rho * g * m_lead / LEAD))
    lead_row = Part(
        "trim lead: sheet on the bottom skin",
        m_lead,
        m_lead / LEAD,
        (lead_x, 0.0, lead_z),
        lead_size,
        True,
        "closes the dry weight (2.2 lb); x: level hover (or the identified position)",
    )
    return lead_row, float_row


@lru_cache(maxsize=128)
def mass_properties(params: NRLParameters) -> MassProperties:
    """Close the budget of ``params`` and compute W, B, r_G, r_B, the entrained water, m, r_M and I_O."""
    spec, hull, rho, g = params.budget, params.hull, params.rho, params.g
    fixed = (*_shell_and_appendages(params), *spec.interior)
    lead, float_row = _closing_rows(params, fixed)
    rows = (*fixed, lead, float_row)
    solids = [p for q in rows for p in q.copies()]
    m_s = float(sum(p.mass for p in solids))
    V = float(sum(p.volume for p in solids))
    r_G = sum(p.mass * np.asarray(p.position) for p in solids) / m_s
    r_B = sum(p.volume * np.asarray(p.position) for p in solids) / V
    inertia = sum(box_inertia(p.mass, p.size, p.position) for p in solids[1:])
    t = spec.shell_thickness
    inner = (hull.length - 2 * t, hull.width - 2 * t, hull.height - 2 * t)
    shell = solids[0]
    rho_shell = shell.mass / shell.volume
    inertia = inertia + box_inertia(rho_shell * hull.volume, (hull.length, hull.width, hull.height), (0, 0, 0))
    inertia = inertia - box_inertia(rho_shell * _box(inner), inner, (0, 0, 0))
    # entrained water: the interior filled, less the room the parts inside take (each a box of its shape
    # scaled to its displaced volume)
    inside = [p for p in solids if p.inside_hull and p.volume > 0.0]
    v_flood = float(_box(inner) - sum(p.volume for p in inside))
    if v_flood <= 0.0:
        raise ValueError("mass budget: the parts inside take more room than the hull has")
    water_moment = -sum(rho * p.volume * np.asarray(p.position) for p in inside)
    water_inertia = box_inertia(rho * _box(inner), inner, (0, 0, 0))
    for p in inside:
        scale = (p.volume / _box(p.size)) ** (1.0 / 3.0)
        water_inertia = water_inertia - box_inertia(rho * p.volume, tuple(s * scale for s in p.size), p.position)
    m = m_s + rho * v_flood
    r_M = (m_s * r_G + water_moment) / m
    return MassProperties(
        parts=rows,
        solid_mass=m_s,
        weight=m_s * g,
        displaced_volume=V,
        buoyancy=rho * g * V,
        r_G=r_G,
        r_B=r_B,
        flooded_volume=v_flood,
        moving_mass=m,
        r_M=r_M,
        inertia_origin=inertia + water_inertia,
    )


def lead_height_range(params: NRLParameters) -> tuple[float, float]:
    """The trim lead sheet's centre at the inside of the top skin and of the bottom skin (z, m)."""
    spec = params.budget
    inner = params.hull.height / 2 - spec.shell_thickness - spec.lead_thickness / 2
    return -inner, inner


def trim_lead(params: NRLParameters) -> Part:
    """The trim lead's row of the closed budget (its mass and position)."""
    return next(p for p in mass_properties(params).parts if p.name.startswith("trim lead"))


def budget_table(params: NRLParameters) -> list[dict]:
    """Rows of the budget for reports: name, count, mass [g], volume [cm³], position [mm], source."""
    props = mass_properties(params)
    rows = []
    for p in props.parts:
        rows.append(
            {
                "part": p.name,
                "count": 2 if p.mirrored else 1,
                "mass_g": 1e3 * p.mass,
                "volume_cm3": 1e6 * p.volume,
                "x_mm": 1e3 * p.position[0],
                "y_mm": 1e3 * abs(p.position[1]) if p.mirrored else 1e3 * p.position[1],
                "z_mm": 1e3 * p.position[2],
                "source": p.source,
            }
        )
    return rows
