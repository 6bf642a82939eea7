"""The tail's physical parameters as FMU variables — one table shared by every tail FMU.

Each FMU that needs the tail's geometry or inertia declares these parameters (defaults: the REFERENCE A4
**estimates** of :data:`~.parameters.DEFAULT_TAIL`) and rebuilds a :class:`~.parameters.TailParameters`
from them with :func:`tail_parameters_from`, so the plant, the hydrodynamics, the controller's internal
model and the disturbance all read the same numbers — and a scenario can change any of them, for one FMU
(e.g. a wrong model in the controller) or for all.

Masses are declared as the total rigid mass of each link (structure + entrained free-flood water, the
documents' "mass assigned to each link included free flood water"); inertias about each link's centre of
mass default to the slender-rod estimate m l²/12.
"""

from __future__ import annotations

from typing import Any

from biouuv.components import backend as xp
from biouuv.components.tail.parameters import DEFAULT_TAIL, N_LINKS, TailParameters
from biouuv.slave import Var, vector

_P = DEFAULT_TAIL

RIGID_PARAMETERS: tuple[Var, ...] = (
    *vector(
        "link_length",
        N_LINKS,
        "parameter",
        start=_P.link_lengths,
        unit="m",
        min=1e-6,
        description="length of link {i} (estimate, REFERENCE A4)",
    ),
    *vector(
        "link_mass",
        N_LINKS,
        "parameter",
        start=_P.masses,
        unit="kg",
        min=1e-9,
        description="rigid mass of link {i}: structure + entrained water (estimate)",
    ),
    *vector(
        "com_fraction",
        N_LINKS,
        "parameter",
        start=_P.com_fractions,
        unit="1",
        min=0.0,
        max=1.0,
        description="centre of mass of link {i} from its joint, as a fraction of its length (estimate)",
    ),
    *vector(
        "link_inertia",
        N_LINKS,
        "parameter",
        start=_P.link_inertias,
        unit="kg.m2",
        min=0.0,
        description="moment of inertia of link {i} about its centre of mass (estimate m l²/12)",
    ),
)

HYDRO_PARAMETERS: tuple[Var, ...] = (
    *vector(
        "section_depth",
        N_LINKS + 1,
        "parameter",
        start=_P.section_depths,
        unit="m",
        min=0.0,
        description="section depth (span) at station {i}: joints 1-4, then the trailing edge (estimate)",
    ),
    Var("density", "parameter", _P.density, "kg/m3", "water density", min=1e-9),
)

ALL_PARAMETERS: tuple[Var, ...] = RIGID_PARAMETERS + HYDRO_PARAMETERS


def tail_parameters_from(slave: Any) -> TailParameters:
    """Rebuild the tail parameters from a component's parameter values (those it declares; the others
    keep their defaults)."""
    names = {v.name.split("[")[0] for v in slave.VARIABLES}

    def take(name: str, default: Any) -> Any:
        return tuple(slave.get(name)) if name in names else default

    return TailParameters(
        link_lengths=take("link_length", _P.link_lengths),
        dry_masses=take("link_mass", _P.masses),
        water_masses=(0.0,) * N_LINKS,
        com_fractions=take("com_fraction", _P.com_fractions),
        inertias=take("link_inertia", _P.link_inertias),
        section_depths=take("section_depth", _P.section_depths),
        density=xp.scalar(slave.get("density")) if "density" in names else _P.density,
    )
