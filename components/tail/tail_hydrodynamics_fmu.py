"""FMU wrapper: ``TailHydrodynamics`` — Lighthill elongated-body loads on the 4-link tail (REFERENCE A2).

Discrete linkage model (strip theory over the four rigid links, added mass ¼ρπs² per strip, substantial
derivative at forward speed U). The generalised joint load is Q = −(Λ q̈ + Ω q̇ + Θ q); this FMU sends the
velocity- and position-dependent part ``tau_hydro = −(Ω q̇ + Θ q)`` to the plant every step and publishes Λ
(``Lambda[i,j]``), which the plant integrates with its own inertia — exchanging −Λ q̈ from a lagged q̈ instead
diverges at any step (REFERENCE A5). With the plant's q̈ connected (``qdd[i]``, optional) it also gives the
full load (``tau_total``), the hull side force and yaw moment and the caudal fin's lateral load.

On the free-swimming vehicle (README "VCUUV free swimming") the hull's motion at joint 1 — ``base_v``,
``base_rate`` and their rates ``base_vd``, ``base_alpha``, from ``VcuuvHull`` — moves every strip (recoil,
:class:`~.lighthill.BaseMotion`): it enters the loads, the thrust and the strip forces; and the FMU publishes
what the hull needs (:class:`~.hull.TailCoupling`): the water's impulse of the tail's motion, the strips' added
mass for the hull's motion, and the thrust and trailing-edge shedding force at the bridge. All zero (the
default) is the towing tank.

Running means over ``averaging_time`` (default one period of the 1 Hz reference): thrust, power, Froude
efficiency η = T̄ U / P̄, and the amplitude (peak) of the total joint loads — the numbers the documents quote.
"""

from __future__ import annotations

import numpy as np

from biouuv.components import backend as xp
from biouuv.components.tail.fmu_variables import ALL_PARAMETERS, tail_parameters_from
from biouuv.components.tail.lighthill import BaseMotion, DiscreteLighthill
from biouuv.components.tail.parameters import DEFAULT_SPEED, N_LINKS
from biouuv.components.tail.window import RunningWindow
from biouuv.slave import BiouuvSlave, Var, matrix, vector

_STATE = (*tuple(f"{n}[{i}]" for n in ("q", "qd") for i in range(1, N_LINKS + 1)), "U")
_BASE_VELOCITY = ("base_v", "base_rate")
_BASE = (*_BASE_VELOCITY, "base_vd", "base_alpha")
_KINEMATIC = _STATE + _BASE_VELOCITY
_STRIP_ADDED_MASS = ("strip_added_mass", "strip_added_mass_moment", "strip_added_mass_inertia")
_ALL = _STATE + _BASE + tuple(f"qdd[{i}]" for i in range(1, N_LINKS + 1))


class TailHydrodynamics(BiouuvSlave):
    """Lighthill discrete-linkage hydrodynamics of the VCUUV tail: loads, added mass, thrust, power."""

    VARIABLES = (
        *ALL_PARAMETERS,
        Var("averaging_time", "parameter", 1.0, "s", "window of the running means and amplitudes", min=1e-6),
        *vector("q", N_LINKS, "input", unit="rad", description="angle of joint {i}"),
        *vector("qd", N_LINKS, "input", unit="rad/s", description="rate of joint {i}"),
        *vector("qdd", N_LINKS, "input", unit="rad/s2", description="acceleration of joint {i} (optional)"),
        Var("U", "input", DEFAULT_SPEED, "m/s", "forward speed (8 ft/s design point)"),
        Var("base_v", "input", 0.0, "m/s", "lateral velocity of joint 1 (the hull's sway and yaw there)"),
        Var("base_rate", "input", 0.0, "rad/s", "yaw rate of the hull about the tail's z axis (up)"),
        Var("base_vd", "input", 0.0, "m/s2", "rate of base_v in the hull's frame"),
        Var("base_alpha", "input", 0.0, "rad/s2", "rate of base_rate"),
        *vector(
            "tau_hydro",
            N_LINKS,
            "output",
            unit="N.m",
            depends=_STATE + _BASE,
            description="−(Ω q̇ + Θ q): velocity/position hydrodynamic load on joint {i}",
        ),
        *matrix("Lambda", N_LINKS, N_LINKS, "output", unit="kg.m2", description="added-mass matrix Λ ({i},{j})"),
        *vector(
            "tau_total",
            N_LINKS,
            "output",
            unit="N.m",
            depends=_ALL,
            description="−(Λ q̈ + Ω q̇ + Θ q): total hydrodynamic load on joint {i}",
        ),
        Var(
            "thrust",
            "output",
            0.0,
            "N",
            "Lighthill thrust at the trailing edge m_a(L)(h_t w − ½w²)",
            depends=_KINEMATIC,
        ),
        Var("power", "output", 0.0, "W", "−q̇ᵀ tau_hydro, power into the water", depends=_STATE + _BASE),
        Var("hull_side_force", "output", 0.0, "N", "lateral strip force passed to the hull", depends=_ALL),
        Var("hull_yaw_moment", "output", 0.0, "N.m", "yaw moment of the strip forces about joint 1", depends=_ALL),
        Var("fin_force", "output", 0.0, "N", "lateral strip force on the caudal fin (link 4)", depends=_ALL),
        Var("mean_thrust", "output", 0.0, "N", "thrust averaged over the last averaging_time"),
        Var("mean_power", "output", 0.0, "W", "power averaged over the last averaging_time"),
        Var("efficiency", "output", 0.0, "1", "Froude efficiency T̄ U / P̄ over the window (0 until P̄ > 0)"),
        *vector(
            "tau_amplitude",
            N_LINKS,
            "output",
            unit="N.m",
            description="peak |total load| on joint {i} over the last averaging_time",
        ),
        Var(
            "impulse",
            "output",
            0.0,
            "kg.m/s",
            "∫ m_a w_r: lateral impulse of the water of the tail's motion",
            depends=_STATE,
        ),
        Var("impulse_moment", "output", 0.0, "kg.m2/s", "∫ x m_a w_r: its moment about joint 1 (z up)", depends=_STATE),
        Var("strip_added_mass", "output", 0.0, "kg", "∫ m_a dx: the strips' lateral added mass"),
        Var("strip_added_mass_moment", "output", 0.0, "kg.m", "∫ x m_a dx, about joint 1"),
        Var("strip_added_mass_inertia", "output", 0.0, "kg.m2", "∫ x² m_a dx, about joint 1"),
        *vector(
            "bridge_force",
            2,
            "output",
            unit="N",
            depends=_KINEMATIC,
            description="thrust and TE shedding force on the vehicle, tail axis {i} (x aft, y)",
        ),
        Var("bridge_moment", "output", 0.0, "N.m", "their moment about joint 1 (z up)", depends=_KINEMATIC),
    )
    DEFAULT_EXPERIMENT = (0.0, 10.0, 0.001)
    STATIC_ATTRIBUTES = ("hydro", "_inputs")

    def setup(self) -> None:
        self.hydro = DiscreteLighthill(tail_parameters_from(self))
        self.window = RunningWindow(self.get("averaging_time"), 2 + N_LINKS)
        first, last = self._index["q[1]"], self._index["base_alpha"]  # the inputs are declared consecutively
        self._inputs = slice(first, last + 1)
        self._cache: tuple[tuple, object] | None = None

    def _loads(self):
        """The loads for the current inputs (the step and the outputs that follow it share one evaluation)."""
        key = tuple(self.values[self._inputs])
        if self._cache is None or xp.is_symbolic(key) or self._cache[0] != key:
            q, qd, qdd, u = self.get("q"), self.get("qd"), self.get("qdd"), xp.scalar(self.get("U"))
            base = BaseMotion(*(xp.scalar(self.get(name)) for name in _BASE))
            self._cache = (key, (self.hydro.loads(q, qd, qdd, u, base), self.hydro.bridge_loads(q, qd, u, base)))
        return self._cache[1]

    def step(self, t: float, h: float) -> None:
        loads, _ = self._loads()
        self.window.add(np.concatenate(([loads.thrust, loads.power], loads.total)), h)

    def compute_outputs(self, t: float) -> None:
        loads, bridge = self._loads()
        u = xp.scalar(self.get("U"))
        self.set("tau_hydro", loads.velocity_position)
        self.set("Lambda", self.hydro.Lambda)
        self.set("tau_total", loads.total)
        self.set("thrust", loads.thrust)
        self.set("power", loads.power)
        self.set("hull_side_force", xp.scalar(xp.total(loads.link_forces)))
        self.set("hull_yaw_moment", xp.scalar(loads.total[0]))
        self.set("fin_force", xp.scalar(loads.link_forces[3]))
        mean = self.window.mean()
        self.set("mean_thrust", xp.scalar(mean[0]))
        self.set("mean_power", xp.scalar(mean[1]))
        self.set("efficiency", xp.scalar(xp.choose(mean[1] > 0, lambda: mean[0] * u / mean[1], lambda: 0.0)))
        self.set("tau_amplitude", self.window.amplitude()[2:])
        impulse, impulse_moment = self.hydro.relative_impulse(self.get("q"), self.get("qd"), u)
        self.set("impulse", impulse)
        self.set("impulse_moment", impulse_moment)
        for name, value in zip(_STRIP_ADDED_MASS, self.hydro.base_added_mass, strict=True):
            self.set(name, value)
        self.set("bridge_force", (-bridge.thrust, bridge.side_force))
        self.set("bridge_moment", bridge.moment)
