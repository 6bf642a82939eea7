"""Variable rows shared by the NRL FMU wrappers (VehicleBody, LinearDivePlane, PectoralFin): one place for
the body-load vector τ, the vehicle parameters an FMU may override, and the motion outputs.

Not a wrapper itself (the name does not end in ``_fmu``): the builder bundles it into each FMU that
imports it. Defaults come from :class:`parameters.NRLParameters`, so an FMU and the pure-numpy model
start from the same values.
"""

from __future__ import annotations

import dataclasses

from biouuv.slave import BiouuvSlave, Var

from .parameters import PARAMETER_SETS, NRLParameters, parameter_set

#: The parameter set every NRL FMU takes (parameters.parameter_set); the FMUs' defaults are the identified set's.
PARAMETER_SET = Var(
    "parameter_set",
    "parameter",
    "identified",
    description="NRL parameter set: estimated | identified (parameters.parameter_set); the same on every NRL "
    "FMU of one vehicle (its trim values depend on it)",
    choices=PARAMETER_SETS,
)
DEFAULTS = parameter_set("identified")


def parameters_of(slave: BiouuvSlave) -> NRLParameters:
    """The NRLParameters of the slave's ``parameter_set``."""
    return parameter_set(str(slave.get("parameter_set")))


#: The external body load τ = (X, Y, Z, K, M, N) at the origin O (the hull's centre) in body axes (eq. 4.8).
TAU_COMPONENTS = (
    ("N", "X: surge force"),
    ("N", "Y: sway force"),
    ("N", "Z: heave force (z down)"),
    ("N.m", "K: roll moment"),
    ("N.m", "M: pitch moment (nose up +)"),
    ("N.m", "N: yaw moment"),
)


def tau_variables(causality: str, suffix: str = "", depends: tuple[str, ...] = ()) -> tuple[Var, ...]:
    """``tau[1]``..``tau[6]`` with the unit of each component (N for forces, N.m for moments)."""
    return tuple(
        Var(f"tau[{i}]", causality, 0.0, unit, f"{text} in body axes at the hull's centre{suffix}", depends=depends)
        for i, (unit, text) in enumerate(TAU_COMPONENTS, start=1)
    )


#: Vehicle parameters an FMU may override (the rest comes from the parameter set; weight, buoyancy and their
#: centres follow from its mass budget, mass_budget.py, and are not parameters).
VEHICLE_PARAMETERS = (
    PARAMETER_SET,
    Var("rho", "parameter", DEFAULTS.rho, "kg/m3", "water density (estimate: laboratory tank)", min=1.0),
    Var(
        "fin_x",
        "parameter",
        DEFAULTS.fin_x,
        "m",
        "fin root x, for the level-flight trim and the mass budget (the fin loads come in through tau)",
        min=-0.2,
        max=0.2,
    ),
    Var(
        "fin_z",
        "parameter",
        DEFAULTS.fin_z,
        "m",
        "fin root z, for the level-flight trim only (the fin loads come in through tau)",
        min=-0.05,
        max=0.05,
    ),
)


def vehicle_parameters(slave: BiouuvSlave) -> NRLParameters:
    """The slave's parameter set with the values of :data:`VEHICLE_PARAMETERS` read from ``slave``."""
    values = {v.name: float(slave.get(v.name)) for v in VEHICLE_PARAMETERS if v is not PARAMETER_SET}
    return dataclasses.replace(parameters_of(slave), **values)


#: Dive-plane motion outputs (state outputs: no input feeds through).
DIVE_PLANE_OUTPUTS = (
    Var("x", "output", 0.0, "m", "north position (NED)"),
    Var("z", "output", 0.0, "m", "depth, NED z (down +)"),
    Var("theta", "output", 0.0, "rad", "pitch angle (nose up +)"),
    Var("u", "output", 0.0, "m/s", "surge velocity (body x)"),
    Var("w", "output", 0.0, "m/s", "heave velocity (body z, down +)"),
    Var("q", "output", 0.0, "rad/s", "pitch rate"),
    Var("depth", "output", 0.0, "m", "depth (= z)"),
    Var("speed", "output", 0.0, "m/s", "speed through the water |(u, v, w)|"),
)
