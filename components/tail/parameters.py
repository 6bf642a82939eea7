"""Physical parameters of the VCUUV robot-tuna tail (REFERENCE A4), SI units.

The slides (seed 000, "Tail System", "System Modeling") give the topology: a "bridge" fixed to the
hull, four hydraulically driven links of lengths l1..l4 whose relative angles q1..q4 are the state,
link masses that include the entrained free-flood water, centres of mass Lc_i. They give no numbers
for any of these, so every value below is an **estimate** from REFERENCE A4 (the source of each is
stated beside it). The documents' only geometric data used: max body depth 19.54 in (the section
depths are fractions of it) and the design speed 8 ft/s.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from biouuv.components import backend as xp
from biouuv.units import FOOT, INCH

N_LINKS = 4

DEFAULT_SPEED: float = 8.0 * FOOT
"""Design forward speed U = 8 ft/s in m/s (documents; an FMU input elsewhere, this is its start value)."""


def _as_float_tuple(name: str, values: object, size: int) -> tuple[float, ...]:
    try:
        out = tuple(xp.scalar(v) for v in values)  # type: ignore[attr-defined]
    except TypeError as exc:
        raise TypeError(f"TailParameters.{name} must be a sequence of {size} numbers") from exc
    if len(out) != size:
        raise ValueError(f"TailParameters.{name} must have {size} entries, got {len(out)}")
    return out


@dataclass(frozen=True)
class TailParameters:
    """Rigid and hydrodynamic parameters of the four-link tail (REFERENCE A4).

    Link i (1..4) spans joint i to joint i+1 (link 4, the caudal fin, ends at the trailing edge).
    Derived quantities (``masses``, ``com_distances``, ``inertias``, ``joint_positions``) are
    properties so that :meth:`scaled` scales everything consistently.

    Attributes:
        link_lengths: l_i [m]; estimate 12, 12, 10, 10 in (fit of the joint amplitudes/phases to the
            spine wave, REFERENCE A4).
        dry_masses: structural mass of each link [kg]; estimate 9, 6, 4, 2 kg (aluminium links,
            cylinders, skin).
        water_masses: entrained free-flood water moving rigidly with each link [kg]; estimate
            16, 6, 1.1, 0 kg (slide notes #12: "mass assigned to each link included free flood water").
        com_fractions: c_i / l_i, centre of mass measured from the link's own joint; estimate 0.45
            (fin 0.40).
        inertias: I_i about the link's centre of mass [kg m²]; ``None`` means the slender-rod estimate
            I_i = m_i l_i² / 12.
        section_depths: lateral section depth (span, at the caudal fin) at joints 1..4 and at the
            trailing edge [m]; estimate 16.6, 11.7, 5.9, 2.3 in (tuna profile 0.85/0.60/0.30/0.12 x
            19.54 in) and caudal span 24 in; linear between stations.
        density: water density rho [kg/m³]; 1025 (sea water).
    """

    link_lengths: tuple[float, ...] = (12.0 * INCH, 12.0 * INCH, 10.0 * INCH, 10.0 * INCH)  # estimate
    dry_masses: tuple[float, ...] = (9.0, 6.0, 4.0, 2.0)  # estimate
    water_masses: tuple[float, ...] = (16.0, 6.0, 1.1, 0.0)  # estimate
    com_fractions: tuple[float, ...] = (0.45, 0.45, 0.45, 0.40)  # estimate
    inertias: tuple[float, ...] | None = None  # None -> m l^2 / 12 (estimate)
    section_depths: tuple[float, ...] = (
        16.6 * INCH,
        11.7 * INCH,
        5.9 * INCH,
        2.3 * INCH,
        24.0 * INCH,
    )  # estimate
    density: float = 1025.0

    def __post_init__(self) -> None:
        for name in ("link_lengths", "dry_masses", "water_masses", "com_fractions"):
            object.__setattr__(self, name, _as_float_tuple(name, getattr(self, name), N_LINKS))
        object.__setattr__(self, "section_depths", _as_float_tuple("section_depths", self.section_depths, N_LINKS + 1))
        if self.inertias is not None:
            object.__setattr__(self, "inertias", _as_float_tuple("inertias", self.inertias, N_LINKS))
        object.__setattr__(self, "density", xp.scalar(self.density))
        symbolic = xp.is_symbolic(*(getattr(self, f.name) for f in fields(self)))
        object.__setattr__(self, "symbolic", symbolic)  # not a field: read by the physics' caches
        if symbolic:
            return  # symbols (the native generator's trace): the native FMU checks the parameters' ranges
        if self.inertias is not None and any(v < 0.0 for v in self.inertias):
            raise ValueError(f"TailParameters.inertias must be >= 0, got {self.inertias}")
        if any(v <= 0.0 for v in self.link_lengths):
            raise ValueError(f"TailParameters.link_lengths must be > 0, got {self.link_lengths}")
        if any(v < 0.0 for v in self.dry_masses + self.water_masses):
            raise ValueError("TailParameters: link masses must be >= 0")
        if any(m <= 0.0 for m in self.masses):
            raise ValueError(f"TailParameters: every link needs a positive total mass, got {self.masses}")
        if any(not 0.0 <= f <= 1.0 for f in self.com_fractions):
            raise ValueError(f"TailParameters.com_fractions must lie in [0, 1], got {self.com_fractions}")
        if any(v < 0.0 for v in self.section_depths):
            raise ValueError(f"TailParameters.section_depths must be >= 0, got {self.section_depths}")
        if self.density <= 0.0:
            raise ValueError(f"TailParameters.density must be > 0, got {self.density}")

    # ---- derived quantities -------------------------------------------------------------------
    @property
    def masses(self) -> tuple[float, ...]:
        """m_i = dry + entrained water [kg] (the water counted as rigid inertia, REFERENCE A4)."""
        return tuple(d + w for d, w in zip(self.dry_masses, self.water_masses, strict=True))

    @property
    def com_distances(self) -> tuple[float, ...]:
        """c_i, distance of link i's centre of mass from joint i along the link [m]."""
        return tuple(f * l for f, l in zip(self.com_fractions, self.link_lengths, strict=True))

    @property
    def link_inertias(self) -> tuple[float, ...]:
        """I_i about the centre of mass [kg m²]: ``inertias`` or the estimate m_i l_i² / 12."""
        if self.inertias is not None:
            return self.inertias
        return tuple(m * l * l / 12.0 for m, l in zip(self.masses, self.link_lengths, strict=True))

    @property
    def joint_positions(self) -> tuple[float, ...]:
        """X_1..X_4, joint positions aft of joint 1 along the straight tail [m] (X_1 = 0)."""
        x = [0.0]
        for l in self.link_lengths[:-1]:
            x.append(x[-1] + l)
        return tuple(x)

    @property
    def stations(self) -> tuple[float, ...]:
        """X_1..X_4 and the trailing edge L [m]: where ``section_depths`` are given."""
        return (*self.joint_positions, self.length)

    @property
    def length(self) -> float:
        """L, trailing-edge position aft of joint 1 [m]."""
        return sum(self.link_lengths)

    def scaled(self, factor: float) -> TailParameters:
        """Copy with every mass, inertia and the water density multiplied by ``factor``.

        This is the documents' "±25 % model perturbation" (slide "Controller Design"): the
        controller's internal model uses ``DEFAULT_TAIL.scaled(0.75)`` or ``scaled(1.25)``. Rigid
        inertia and added mass (proportional to rho) scale together; geometry is unchanged.
        """
        factor = xp.scalar(factor)
        if not xp.is_symbolic(factor) and factor <= 0.0:
            raise ValueError(f"scaled(factor): factor must be > 0, got {factor}")
        return replace(
            self,
            dry_masses=tuple(factor * m for m in self.dry_masses),
            water_masses=tuple(factor * m for m in self.water_masses),
            inertias=None if self.inertias is None else tuple(factor * v for v in self.inertias),
            density=factor * self.density,
        )


DEFAULT_TAIL = TailParameters()
