"""FMU wrapper: ``TailPlant`` — the tail's rigid 4-link chain, carrying the added mass (REFERENCE A1, A5).

Integrates (H(q) + Λ) q̈ = τ + τ_hydro + τ_ext − c(q, q̇) over each communication step with the inputs held
(classical RK4, ``substeps`` per step: ``integrators.rk4`` on x = [q; q̇]). Λ (the added mass, published by
``TailHydrodynamics``) travels with the inertia: computing −Λ q̈ in another FMU from a lagged acceleration
diverges, since Λ is ~34× the rigid inertia (REFERENCE A5; see README "VCUUV tail"). ``linear`` switches to
the documents' linear rigid model (H(0), no Coriolis).

On the free-swimming vehicle (README "VCUUV free swimming") the bridge moves: ``base_rate``, ``base_alpha``
(the hull's yaw rate and acceleration about the tail's z axis) and ``base_acc`` (joint 1's absolute
acceleration, tail axes), from ``VcuuvHull``, add their inertial loads (held over the step,
:meth:`.model.TailModel.base_motion_torques`, :meth:`.model.TailModel.moving_base_acceleration`); all zero
(the default) is the towing tank. The chain's mass properties and momentum relative to the hull
(:func:`.rigid.chain_momenta`) are outputs for the hull.
"""

from __future__ import annotations

import numpy as np

from biouuv.components import backend as xp
from biouuv.components.integrators import rk4
from biouuv.components.tail.fmu_variables import RIGID_PARAMETERS, tail_parameters_from
from biouuv.components.tail.model import TailModel
from biouuv.components.tail.parameters import N_LINKS
from biouuv.components.tail.rigid import chain_momenta, kinetic_energy
from biouuv.slave import BiouuvSlave, Var, matrix, vector

LOADS = ("tau", "tau_hydro", "tau_ext", "Lambda")
_INPUT_NAMES = (
    tuple(f"{n}[{i}]" for n in LOADS[:3] for i in range(1, N_LINKS + 1))
    + tuple(f"Lambda[{i},{j}]" for i in range(1, N_LINKS + 1) for j in range(1, N_LINKS + 1))
    + ("base_rate", "base_alpha", "base_acc[1]", "base_acc[2]")
)


class TailPlant(BiouuvSlave):
    """VCUUV tail rigid dynamics (H + Λ) q̈ = τ + τ_hydro + τ_ext − c, RK4 inside each step."""

    VARIABLES = (
        *RIGID_PARAMETERS,
        Var("linear", "parameter", False, description="linear rigid model: H(0), no Coriolis (documents)"),
        Var("substeps", "parameter", 1, description="RK4 sub-steps per communication step", min=1),
        *vector("q0", N_LINKS, "parameter", unit="rad", description="initial angle of joint {i}"),
        *vector("qd0", N_LINKS, "parameter", unit="rad/s", description="initial rate of joint {i}"),
        *vector("tau", N_LINKS, "input", unit="N.m", description="actuator torque on joint {i}"),
        *vector(
            "tau_hydro",
            N_LINKS,
            "input",
            unit="N.m",
            description="velocity- and position-dependent hydrodynamic load on joint {i}",
        ),
        *vector("tau_ext", N_LINKS, "input", unit="N.m", description="external load on joint {i}"),
        *matrix("Lambda", N_LINKS, N_LINKS, "input", unit="kg.m2", description="added-mass matrix entry ({i},{j})"),
        Var("base_rate", "input", 0.0, "rad/s", "yaw rate of the hull about the tail's z axis (up)"),
        Var("base_alpha", "input", 0.0, "rad/s2", "yaw acceleration of the hull about the tail's z axis"),
        *vector(
            "base_acc",
            2,
            "input",
            unit="m/s2",
            description="absolute acceleration of joint 1, tail axis {i} (x aft, y)",
        ),
        *vector("q", N_LINKS, "output", unit="rad", description="angle of joint {i} (relative to link i-1)"),
        *vector("qd", N_LINKS, "output", unit="rad/s", description="rate of joint {i}"),
        *vector(
            "qdd",
            N_LINKS,
            "output",
            unit="rad/s2",
            depends=_INPUT_NAMES,
            description="acceleration of joint {i} under the current inputs",
        ),
        Var("kinetic_energy", "output", 0.0, "J", "½ q̇ᵀ H(q) q̇ of the rigid chain (without added mass)"),
        Var("actuator_power", "output", 0.0, "W", "q̇ᵀ τ, power delivered by the actuators", depends=_INPUT_NAMES[:4]),
        Var("tail_mass", "output", 0.0, "kg", "mass of the four links (with their entrained water)"),
        *vector("first_moment", 2, "output", unit="kg.m", description="Σ m_i g_i about joint 1, tail axis {i}"),
        Var("inertia", "output", 0.0, "kg.m2", "moment of inertia of the links about joint 1"),
        *vector(
            "momentum", 2, "output", unit="kg.m/s", description="links' momentum relative to the hull, tail axis {i}"
        ),
        Var("angular_momentum", "output", 0.0, "kg.m2/s", "links' angular momentum about joint 1 relative to the hull"),
    )
    DEFAULT_EXPERIMENT = (0.0, 10.0, 0.001)
    STATIC_ATTRIBUTES = ("model",)
    #: parameters the native twin is generated for one value of (the loop count of the integrator)
    NATIVE_STRUCTURAL = ("substeps",)

    def setup(self) -> None:
        self.model = TailModel(tail_parameters_from(self), linear=self.get("linear"))
        self.q = self.get("q0")
        self.qd = self.get("qd0")

    def _loads(self) -> tuple[np.ndarray, np.ndarray]:
        """(τ_in, Λ): the joint loads and the added mass, held over the step; on a moving base τ_in also holds
        −(the base's inertial loads) at the current state (:meth:`.model.TailModel.base_motion_torques`)."""
        tau_in = self.get("tau") + self.get("tau_hydro") + self.get("tau_ext")
        alpha, acc = xp.scalar(self.get("base_alpha")), self.get("base_acc")
        if xp.is_symbolic(alpha, acc) or alpha != 0.0 or acc.any():  # symbols: traced whatever their value
            tau_in = tau_in - self.model.base_motion_torques(self.q, alpha, acc)
        return tau_in, self.get("Lambda").reshape(N_LINKS, N_LINKS)

    def _acceleration(self):
        """q̈(q, q̇, τ_in, Λ) for the current base rate (the fixed-base form when the base does not turn)."""
        rate = xp.scalar(self.get("base_rate"))
        if not xp.is_symbolic(rate) and rate == 0.0:  # symbols: the moving-base form (equal at rate 0)
            return self.model.rigid_acceleration

        def accel(q, qd, tau_in, added_mass):
            return self.model.moving_base_acceleration(q, qd, tau_in, added_mass, rate)

        return accel

    def step(self, t: float, h: float) -> None:
        tau_in, added_mass = self._loads()
        accel = self._acceleration()

        def derivative(x: np.ndarray) -> np.ndarray:  # x = [q; q̇], ẋ = [q̇; q̈]
            return np.concatenate((x[N_LINKS:], accel(x[:N_LINKS], x[N_LINKS:], tau_in, added_mass)))

        x = rk4(derivative, np.concatenate((self.q, self.qd)), h, int(self.get("substeps")))
        self.q, self.qd = x[:N_LINKS], x[N_LINKS:]

    def compute_outputs(self, t: float) -> None:
        tau_in, added_mass = self._loads()
        self.set("q", self.q)
        self.set("qd", self.qd)
        self.set("qdd", self._acceleration()(self.q, self.qd, tau_in, added_mass))
        self.set("kinetic_energy", xp.scalar(kinetic_energy(self.q, self.qd, self.model.params)))
        self.set("actuator_power", xp.scalar(xp.dot(self.qd, self.get("tau"))))
        chain = chain_momenta(self.q, self.qd, self.model.params)
        self.set("tail_mass", chain.mass)
        self.set("first_moment", chain.first_moment)
        self.set("inertia", chain.inertia)
        self.set("momentum", chain.momentum)
        self.set("angular_momentum", chain.angular_momentum)
