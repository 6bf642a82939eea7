"""FMU wrapper: ``VcuuvHull`` — the free-swimming VCUUV's hull, surge, sway and yaw, carrying the tail.

Integrates Kirchhoff's equations of the whole vehicle in momentum form (:mod:`.hull`; README "VCUUV free
swimming"): state the pose (x, y, ψ) and the total momentum p conjugate to ν = (u, v, r) — hull, tail links
and the water's impulse — with ν = M⁻¹(p − p_rel) from the tail's mass properties and momenta
(``TailPlant``) and the water's impulse of its motion (``TailHydrodynamics``); external loads: the thrust and
trailing-edge shedding force (``TailHydrodynamics``), the hull's resistance and cross-flow drag (evaluated at
the start of each step and held over it, as the tail's loads are).

Coupling in time: the hull's outputs depend on no input (its velocity comes from its state), so under
Gauss-Seidel it steps first. It takes the tail's values of t_n and extrapolates them linearly to t_{n+1}
(from t_{n−1}, t_n) inside its RK4 step (``integrators.rk4``, with the step's fraction as a state); its outputs
at t_{n+1} give the tail the bridge's velocity and the mean acceleration over the step the tail is about to
take. ``hydrodynamics = false`` removes the hull's water (the vacuum test of momentum conservation);
``towed = true`` holds u = u0 as a towing carriage would, leaving sway and yaw free
(``tools/vcuuv_thrust_curve.py`` measures the free tail's thrust against speed so).
"""

from __future__ import annotations

import numpy as np

from biouuv.components import backend as xp
from biouuv.components.integrators import rk4
from biouuv.components.tail.fmu_variables import HYDRO_PARAMETERS, RIGID_PARAMETERS, tail_parameters_from
from biouuv.components.tail.hull import DEFAULT_HULL, HullModel, HullParameters, TailCoupling
from biouuv.slave import BiouuvSlave, Var, vector

_H = DEFAULT_HULL
_HULL_PARAMETERS = (
    Var("length", "parameter", _H.length, "m", "overall length (documents: 8 ft)", min=1e-3),
    Var("bridge_position", "parameter", _H.bridge_position, "m", "nose to joint 1 (8 ft − the tail)", min=1e-3),
    Var("max_depth", "parameter", _H.max_depth, "m", "maximum section depth (documents: 19.54 in)", min=1e-3),
    Var(
        "max_depth_position",
        "parameter",
        _H.max_depth_position,
        "m",
        "nose to the deepest section (estimate)",
        min=1e-3,
    ),
    Var(
        "bridge_depth",
        "parameter",
        _H.bridge_depth,
        "m",
        "section depth at joint 1 (the tail's first station)",
        min=0.0,
    ),
    Var("width_ratio", "parameter", _H.width_ratio, "1", "section width / depth (neutral buoyancy)", min=1e-3),
    Var("mass", "parameter", _H.mass, "kg", "hull mass: 300 lb − the tail's dry mass", min=1e-3),
    Var("cg_position", "parameter", _H.cg_position, "m", "nose to the hull's centre of mass (trim)"),
    Var("yaw_inertia", "parameter", _H.yaw_inertia, "kg.m2", "hull's yaw inertia about its centre of mass", min=0.0),
    Var("surge_added_mass", "parameter", _H.surge_added_mass, "kg", "−X_u̇ (Lamb's k1 ρ V)", min=0.0),
    Var("viscosity", "parameter", _H.viscosity, "m2/s", "kinematic viscosity of the water", min=1e-9),
    Var(
        "crossflow_drag_coefficient",
        "parameter",
        _H.crossflow_drag_coefficient,
        "1",
        "C_D of the hull's sections in cross-flow",
        min=0.0,
    ),
    Var("fin_thickness_ratio", "parameter", _H.fin_thickness_ratio, "1", "caudal fin t/c (form factor)", min=0.0),
    Var(
        "drag_reduction",
        "parameter",
        _H.drag_reduction,
        "1",
        "swimming drag reduction (RoboTuna: 0.7)",
        min=0.0,
        max=0.99,
    ),
)
_TAIL_GEOMETRY = tuple(v for v in RIGID_PARAMETERS if v.name.startswith("link_length")) + HYDRO_PARAMETERS
_COUPLING = (
    Var("tail_mass", "input", 0.0, "kg", "mass of the tail's links (TailPlant.tail_mass)"),
    *vector(
        "tail_first_moment", 2, "input", unit="kg.m", description="links' first moment about joint 1, tail axis {i}"
    ),
    Var("tail_inertia", "input", 0.0, "kg.m2", "links' inertia about joint 1"),
    *vector(
        "tail_momentum", 2, "input", unit="kg.m/s", description="links' momentum relative to the hull, tail axis {i}"
    ),
    Var("tail_angular_momentum", "input", 0.0, "kg.m2/s", "links' angular momentum about joint 1 (z up)"),
    Var(
        "tail_impulse",
        "input",
        0.0,
        "kg.m/s",
        "water's lateral impulse of the tail's motion (TailHydrodynamics.impulse)",
    ),
    Var("tail_impulse_moment", "input", 0.0, "kg.m2/s", "its moment about joint 1 (z up)"),
    Var("tail_added_mass", "input", 0.0, "kg", "tail strips' lateral added mass"),
    Var("tail_added_mass_moment", "input", 0.0, "kg.m", "its first moment about joint 1"),
    Var("tail_added_mass_inertia", "input", 0.0, "kg.m2", "its second moment about joint 1"),
    *vector("tail_force", 2, "input", unit="N", description="thrust and TE shedding force, tail axis {i} (x aft, y)"),
    Var("tail_moment", "input", 0.0, "N.m", "their moment about joint 1 (z up)"),
)
_NAMES = ("u", "v", "r")


class VcuuvHull(BiouuvSlave):
    """Planar dynamics of the free-swimming VCUUV hull (surge, sway, yaw), Kirchhoff's equations in momentum form."""

    VARIABLES = (
        *_HULL_PARAMETERS,
        *_TAIL_GEOMETRY,
        Var("hydrodynamics", "parameter", True, description="the hull's water: added mass, resistance, cross-flow"),
        Var("substeps", "parameter", 1, description="RK4 sub-steps per communication step", min=1),
        Var("towed", "parameter", False, description="a carriage holds u = u0 (sway and yaw free): thrust vs speed"),
        Var("x0", "parameter", 0.0, "m", "initial north position of O"),
        Var("y0", "parameter", 0.0, "m", "initial east position of O"),
        Var("psi0", "parameter", 0.0, "rad", "initial heading"),
        Var("u0", "parameter", 0.0, "m/s", "initial surge velocity"),
        Var("v0", "parameter", 0.0, "m/s", "initial sway velocity"),
        Var("r0", "parameter", 0.0, "rad/s", "initial yaw rate"),
        *_COUPLING,
        Var("u", "output", 0.0, "m/s", "surge velocity of O (body axes)"),
        Var("v", "output", 0.0, "m/s", "sway velocity of O (body axes, starboard)"),
        Var("r", "output", 0.0, "rad/s", "yaw rate (clockwise from above)"),
        Var("psi", "output", 0.0, "rad", "heading from north, continuous (not wrapped)"),
        Var("x", "output", 0.0, "m", "north position of O"),
        Var("y", "output", 0.0, "m", "east position of O"),
        Var("drag", "output", 0.0, "N", "surge resistance of the swimming vehicle"),
        Var(
            "propulsion",
            "output",
            0.0,
            "N",
            "surge force that drives the vehicle: the tail's thrust + r p_y (Kirchhoff)",
        ),
        Var("speed", "output", 0.0, "m/s", "|(u, v)|"),
        Var("bridge_v", "output", 0.0, "m/s", "lateral velocity of joint 1 (for TailHydrodynamics.base_v)"),
        Var("bridge_rate", "output", 0.0, "rad/s", "yaw rate about the tail's z axis, −r"),
        Var("bridge_vd", "output", 0.0, "m/s2", "rate of bridge_v in the hull's frame, over the last step"),
        Var("bridge_alpha", "output", 0.0, "rad/s2", "rate of bridge_rate over the last step"),
        *vector("bridge_acc", 2, "output", unit="m/s2", description="absolute acceleration of joint 1, tail axis {i}"),
        *vector("momentum", 2, "output", unit="kg.m/s", description="total momentum, earth axis {i} (north, east)"),
        Var("angular_momentum", "output", 0.0, "kg.m2/s", "total angular momentum about the earth origin (z down)"),
    )
    DEFAULT_EXPERIMENT = (0.0, 60.0, 0.001)
    STATIC_ATTRIBUTES = ("model", "_inputs")
    #: the native twin's hull and tail geometry are evaluated at build time (HullModel's profile quadrature,
    #: strip sums, wetted areas and form factors, at the defaults), with the switches and the sub-step count;
    #: free: drag_reduction, viscosity and the initial pose and velocity (README "Native FMUs")
    NATIVE_STRUCTURAL = (
        *(v.name for v in _HULL_PARAMETERS if v.name not in ("drag_reduction", "viscosity")),
        *(v.name for v in _TAIL_GEOMETRY),
        *("hydrodynamics", "substeps", "towed"),
    )

    def setup(self) -> None:
        fields = HullParameters.__dataclass_fields__
        params = HullParameters(
            **{v.name: self.get(v.name) for v in _HULL_PARAMETERS if v.name in fields},
            density=xp.scalar(self.get("density")),
        )
        self.model = HullModel(params, tail_parameters_from(self), bool(self.get("hydrodynamics")))
        first, last = self._index["tail_mass"], self._index["tail_moment"]
        self._inputs = slice(first, last + 1)
        self.pose = xp.array([self.get("x0"), self.get("y0"), self.get("psi0")])
        self.nu = xp.array([self.get(n) for n in ("u0", "v0", "r0")])
        self.nu_dot = np.zeros(3)
        # the momentum is set at the first step (it needs the tail's inputs); `started` = 1.0 from then on
        # (a number, not None: the native twin's state is a fixed vector)
        self.started = 0.0
        self.p = np.zeros(3)
        self.previous = np.zeros(self._inputs.stop - self._inputs.start)
        self.surge = xp.scalar(self.get("u0")) if self.get("towed") else None

    def _coupling(self) -> np.ndarray:
        return xp.array(self.values[self._inputs])

    def step(self, t: float, h: float) -> None:
        model = self.model
        now = self._coupling()
        first = TailCoupling.from_vector
        self.p = xp.choose(self.started, lambda: self.p, lambda: model.momentum(self.nu, first(now)))
        ahead = xp.choose(self.started, lambda: 2.0 * now - self.previous, lambda: now)
        nu_start = xp.array(model.body_velocity(self.p, now, self.surge))
        viscous = model.viscous_loads(*nu_start.tolist())  # the hull's drag, held over the step
        slope = ahead - now

        def rates(x: np.ndarray) -> np.ndarray:  # x = (pose, p, s): s = the fraction of the step, ṡ = 1/h
            tail = (now + x[6] * slope).tolist()
            return xp.array((*model.state_rates(x[:6].tolist(), tail, viscous, self.surge), 1.0 / h))

        x = rk4(rates, np.concatenate((self.pose, self.p, [0.0])), h, int(self.get("substeps")))
        self.pose, self.p = x[:3], x[3:6]
        self.nu = xp.array(model.body_velocity(self.p, ahead, self.surge))
        self.nu_dot = (self.nu - nu_start) / h
        self.previous = now
        self.started = 1.0

    def compute_outputs(self, t: float) -> None:
        model = self.model
        for name, value in zip(_NAMES, self.nu, strict=True):
            self.set(name, xp.scalar(value))
        x, y, psi = (xp.scalar(v) for v in self.pose)
        self.set("x", x)
        self.set("y", y)
        self.set("psi", psi)
        u, v = xp.scalar(self.nu[0]), xp.scalar(self.nu[1])
        self.set("drag", model.resistance(u))
        self.set("speed", xp.sqrt(u * u + v * v))
        bridge = model.bridge_motion(self.nu, self.nu_dot)
        self.set("bridge_v", bridge.base.velocity)
        self.set("bridge_rate", bridge.base.rate)
        self.set("bridge_vd", bridge.base.accel)
        self.set("bridge_alpha", bridge.base.alpha)
        self.set("bridge_acc", bridge.acceleration)
        p = xp.choose(
            self.started, lambda: self.p, lambda: model.momentum(self.nu, TailCoupling.from_vector(self._coupling()))
        )
        self.set("propulsion", -xp.scalar(self.get("tail_force[1]")) + xp.scalar(self.nu[2] * p[1]))
        earth = model.earth_momentum(p, x, y, psi)
        self.set("momentum", earth[:2])
        self.set("angular_momentum", xp.scalar(earth[2]))
