"""FMU wrapper: ``VehicleBody`` — the NRL vehicle's body: rigid body + added mass + hull loads + restoring
forces (``vehicle.VehicleModel``), 6-DOF or dive plane, integrated by RK4 sub-steps (``integrators.rk4``).

Paper section 4.5 / REFERENCE B1 (6-DOF, ``mode = "6dof"``), state x = [η; ν] (12):

    M ν̇ + C(ν) ν + D(ν) ν + g(η) = τ,   η̇ = J(η) ν,   M = M_RB + M_A,  C = C_RB + C_A

and the dive-plane reduction of paper eq. 5.1 (``mode = "dive_plane"``), state [x, z, θ, u, w, q] (6),
load (X, Z, M) (the lateral components of τ are ignored). τ is the external load, the fins' (eq. 4.8),
held over each communication step; every other load is computed inside, at every RK4 stage:

- the added mass M_A stays with M_RB: strip theory gives 4.6× the rigid mass in heave and 5.9× the pitch
  inertia (REFERENCE B4's "≈ 8×" is against the paper's 2.2 lb); an added-mass force sent across an FMU
  boundary from the previous step's acceleration would multiply the acceleration error by that ratio at
  every step (REFERENCE A5);
- the velocity-dependent hull and tail loads -D(ν)ν (eq. 4.5) stay too: hull.hull_load cancels the Munk
  moment of C_A(ν)ν (its "Kutta correction"), so the two halves of one physical moment live together.

Initial state from the parameters ``x0`` … ``r0``; with ``start_at_trim`` the pitch angle, surge and heave
velocities are replaced by the level-flight trim (trim.find_trim: mean fin forces of the fins at
``fin_x``, ``fin_z``), so a scenario starts in steady flight.

State: [η; ν] (12) in both modes; the dive plane steps its six entries and leaves the lateral ones at zero.

Native twin (``biouuv build --native``): the vehicle parameters (``parameter_set``, ``rho``, ``fin_x``,
``fin_z``) are structural (``NATIVE_STRUCTURAL``): M, M⁻¹, the hydrostatics and the trim (scipy's fsolve) are
computed at build time and the native FMU refuses other values. ``mode``, ``start_at_trim``, the initial state
and ``substep`` stay parameters; the native step takes one RK4 step per communication step, so it needs
h ≤ ``substep`` (a longer step gives a non-finite state, which it reports as a discarded step).
"""

from __future__ import annotations

import numpy as np

from biouuv.components import backend as xp
from biouuv.components.integrators import rk4, substeps_for
from biouuv.components.nrl.fmu_variables import VEHICLE_PARAMETERS, tau_variables, vehicle_parameters
from biouuv.components.nrl.trim import find_trim
from biouuv.components.nrl.vehicle import DIVE, VehicleModel
from biouuv.slave import BiouuvSlave, ComponentError, Var

MODES = ("6dof", "dive_plane")
_INITIAL = (
    ("x0", "m", "initial north position"),
    ("y0", "m", "initial east position"),
    ("depth0", "m", "initial depth (NED z)"),
    ("phi0", "rad", "initial roll angle"),
    ("theta0", "rad", "initial pitch angle (replaced by the trim with start_at_trim)"),
    ("psi0", "rad", "initial yaw angle"),
    ("u0", "m/s", "initial surge velocity (replaced by the trim with start_at_trim)"),
    ("v0", "m/s", "initial sway velocity"),
    ("w0", "m/s", "initial heave velocity (replaced by the trim with start_at_trim)"),
    ("p0", "rad/s", "initial roll rate"),
    ("q0", "rad/s", "initial pitch rate"),
    ("r0", "rad/s", "initial yaw rate"),
)
_RANGES = {"theta0": {"min": -1.5, "max": 1.5}, "phi0": {"min": -3.15, "max": 3.15}}  # Euler angles: |θ| < 90°
_LATERAL_INITIAL = ("y0", "phi0", "psi0", "v0", "p0", "r0")
_OUTPUTS = (
    ("x", "m", "north position (NED)"),
    ("y", "m", "east position (NED)"),
    ("z", "m", "depth, NED z (down +)"),
    ("phi", "rad", "roll angle"),
    ("theta", "rad", "pitch angle (nose up +)"),
    ("psi", "rad", "yaw angle"),
    ("u", "m/s", "surge velocity (body x)"),
    ("v", "m/s", "sway velocity (body y)"),
    ("w", "m/s", "heave velocity (body z, down +)"),
    ("p", "rad/s", "roll rate"),
    ("q", "rad/s", "pitch rate"),
    ("r", "rad/s", "yaw rate"),
)
_DIVE_STATE = (0, 2, 4, 6, 8, 10)  # [x, z, θ, u, w, q] within [η; ν]


class VehicleBody(BiouuvSlave):
    """NRL pectoral-fin UUV body: M ν̇ + C(ν)ν + D(ν)ν + g(η) = τ (6-DOF or dive plane), RK4 sub-steps."""

    VARIABLES = (
        Var("mode", "parameter", "6dof", description="6dof | dive_plane (paper eq. 5.1)", choices=MODES),
        Var("substep", "parameter", 0.01, "s", "largest RK4 sub-step inside a communication step", min=1e-6),
        *VEHICLE_PARAMETERS,
        Var("start_at_trim", "parameter", False, description="start at level-flight trim (theta, u, w)"),
        *(Var(name, "parameter", 0.0, unit, text, **_RANGES.get(name, {})) for name, unit, text in _INITIAL),
        *tau_variables("input", " (external, e.g. the fins; dive_plane uses X, Z, M)"),
        *(Var(name, "output", 0.0, unit, text) for name, unit, text in _OUTPUTS),
        Var("depth", "output", 0.0, "m", "depth (= z)"),
        Var("speed", "output", 0.0, "m/s", "speed through the water |(u, v, w)|"),
    )
    DEFAULT_EXPERIMENT = (0.0, 60.0, 0.01)
    STATIC_ATTRIBUTES = ("model", "six_dof")
    #: the native twin computes the vehicle's matrices and its trim at build time for these parameters' defaults
    NATIVE_STRUCTURAL = ("parameter_set", "rho", "fin_x", "fin_z")

    def setup(self) -> None:
        params = vehicle_parameters(self)
        self.model = VehicleModel(params)
        self.six_dof = self.get("mode") == "6dof"  # a symbol when traced (backend.choose below)
        x = xp.array([self.get(name) for name, _, _ in _INITIAL])
        # the trim (scipy's fsolve) runs on the parameters' numbers, at build time for the native twin
        x = xp.choose(self.get("start_at_trim"), lambda: _with_trim(x, find_trim(params, self.model)), lambda: x)
        lateral = [self.get(name) for name in _LATERAL_INITIAL]
        if not xp.is_symbolic(self.six_dof, *lateral):
            named = [name for name, value in zip(_LATERAL_INITIAL, lateral, strict=True) if value != 0.0]
            if not self.six_dof and named:
                raise ComponentError(f"mode dive_plane has no lateral states: {', '.join(named)} must be 0")
        else:  # traced: the same refusal, with its reason (the native FMU's initialisation logs it)
            flags = [xp.indicator(abs(value), ">", 0.0)[()] for value in lateral]
            for name, flag, value in zip(_LATERAL_INITIAL, flags, lateral, strict=True):
                named = xp.choose(self.six_dof, lambda: 0.0, lambda flag=flag: flag) > 0.0
                xp.refuse(named, f"mode dive_plane has no lateral states: {name} must be 0", value)
            bad = xp.choose(self.six_dof, lambda: 0.0, lambda: sum(flags))
            x = xp.choose(bad > 0.0, lambda: x * np.nan, lambda: x)
        self.state_vector = x  # [η; ν] in both modes (the dive plane keeps the lateral entries at zero)

    def step(self, t: float, h: float) -> None:
        tau = self.get("tau")
        model, x = self.model, self.state_vector
        if not xp.is_symbolic(h, self.six_dof):
            n = substeps_for(h, self.get("substep"))
            if self.six_dof:
                self.state_vector = rk4(lambda s: model.state_derivative(s, tau), x, h, n)
            else:
                dive = rk4(lambda s: model.dive_plane_derivative(s, tau[DIVE]), x[_DIVE], h, n)
                self.state_vector = _embedded(dive, x)
            return
        # traced: both modes, one RK4 step of h (n = 1 needs h <= substep; else NaN: a discarded step)
        six = rk4(lambda s: model.state_derivative(s, tau), x, h, 1)
        dive = _embedded(rk4(lambda s: model.dive_plane_derivative(s, tau[DIVE]), x[_DIVE], h, 1), x)
        x1 = xp.choose(self.six_dof, lambda: six, lambda: dive)
        self.state_vector = xp.choose(h / self.get("substep") - 1e-9 > 1.0, lambda: x1 * np.nan, lambda: x1)

    def compute_outputs(self, t: float) -> None:
        x = self.state_vector
        for i, (name, _, _) in enumerate(_OUTPUTS):
            self.set(name, xp.scalar(x[i]))
        self.set("depth", xp.scalar(x[2]))
        self.set("speed", xp.scalar(xp.sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8])))


_DIVE = list(_DIVE_STATE)


def _with_trim(x: np.ndarray, trim: dict) -> np.ndarray:
    """x with the pitch angle, surge and heave velocities of the level-flight trim."""
    x = x.copy()
    x[4], x[6], x[8] = trim["theta"], trim["u"], trim["w"]
    return x


def _embedded(dive: np.ndarray, x: np.ndarray | None = None) -> np.ndarray:
    """[η; ν] with the dive-plane entries ``dive`` and the lateral ones from ``x`` (zero if None)."""
    out = xp.zeros(12, like=dive) if x is None else x.copy()
    out[_DIVE] = dive
    return out
