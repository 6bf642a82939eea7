"""FMU wrapper: ``TailController`` — computed-torque control with LQR gains from Bryson's rule (REFERENCE A3).

τ = M̂(q)(q̈_ref + K_D ė + K_P e) + ĉ(q, q̇) + Ω̂ q̇ + Θ̂ q − d̂ with e = q_ref − q (slides "Computed Torque",
"Controller & Simulation"); d̂ (``tau_dist``, default 0) is a filter's estimate of the loads the model
does not know. The hats are the controller's own model, built from the same physics functions
as the plant and the hydrodynamics FMUs (components/tail/model.py) with its own parameter values;
``model_error`` multiplies every mass, inertia and the density in it (the documents' ±25 % tests), and
``linear`` selects the linear rigid model (H(0), no Coriolis).

The gains come from an LQR design on the per-joint error dynamics ë = v with Bryson's weights
Q = diag(1/e_max², 1/ė_max²), R = 1/v_max², solved in closed form at initialisation. Defaults: the
documents' design-spec limits e_max = 0.003 rad ("0.3 rad caudal max × 1 %"), ė_max = 0.019 rad/s, and
v_max = 10 rad/s² — the largest error-correcting acceleration we allow beyond the feed-forward, about 1.5×
the reference's own peak acceleration (caudal joint: 0.165 rad × (2π)² = 6.5 rad/s²), i.e. the actuators
are asked for at most about twice the trajectory's demand. They give K_P = 3333 s⁻², K_D = 533 s⁻¹.

On the free-swimming vehicle ``base_v``, ``base_rate`` (the hull's velocities at joint 1, from ``VcuuvHull``)
add their loads to the model's bias — the water meeting the recoiling and turning tail, and the rotation of the
frame in the chain's Coriolis terms (:meth:`.model.TailModel.mass_matrix_and_bias`); zero, the default, is the
towing tank. ``free_swimming``: the model's inertia is the one the actuators see when the hull is free to recoil,
H + Λ − C M_b⁻¹ Cᵀ (:func:`.swimming.recoil_inertia`, the default hull): without it the fixed-base law over-drives
the tail's swing mode 4.7-fold on the free-swimming vehicle, and K_D·h = 0.53 becomes 2.5 > 2 at a 1 ms step —
the sampled loop is unstable (README "VCUUV free swimming"). The native twin traces it (a free parameter): the
recoil inertia is computed in its initialisation from the controller's own tail parameters and ``model_error``,
and selected by the flag (README "Native FMUs").
"""

from __future__ import annotations

import numpy as np

from biouuv.components import backend as xp
from biouuv.components.tail.control import bryson_lqr_gains, computed_torque
from biouuv.components.tail.fmu_variables import ALL_PARAMETERS, tail_parameters_from
from biouuv.components.tail.lighthill import BaseMotion
from biouuv.components.tail.model import TailModel
from biouuv.components.tail.parameters import DEFAULT_SPEED, N_LINKS
from biouuv.components.tail.swimming import recoil_inertia
from biouuv.slave import BiouuvSlave, Var, vector

_INPUTS = (
    *tuple(f"{n}[{i}]" for n in ("q", "qd", "q_ref", "qd_ref", "qdd_ref", "tau_dist") for i in range(1, N_LINKS + 1)),
    "U",
    "base_v",
    "base_rate",
)


class TailController(BiouuvSlave):
    """Computed-torque controller of the VCUUV tail with Bryson-rule LQR gains."""

    VARIABLES = (
        *ALL_PARAMETERS,
        Var("e_max", "parameter", 0.003, "rad", "Bryson limit on the angle error (design spec)", min=1e-12),
        Var("ed_max", "parameter", 0.019, "rad/s", "Bryson limit on the rate error (design spec)", min=1e-12),
        Var("v_max", "parameter", 10.0, "rad/s2", "Bryson limit on the corrective acceleration", min=1e-12),
        Var("model_error", "parameter", 1.0, "1", "factor on every mass, inertia and ρ of the model", min=1e-3),
        Var("linear", "parameter", False, description="linear rigid model in the controller (H(0), no Coriolis)"),
        Var(
            "free_swimming",
            "parameter",
            False,
            description="model the free hull's recoil (the inertia the actuators see)",
        ),
        *vector("q", N_LINKS, "input", unit="rad", description="measured angle of joint {i}"),
        *vector("qd", N_LINKS, "input", unit="rad/s", description="measured rate of joint {i}"),
        *vector("q_ref", N_LINKS, "input", unit="rad", description="reference angle of joint {i}"),
        *vector("qd_ref", N_LINKS, "input", unit="rad/s", description="reference rate of joint {i}"),
        *vector("qdd_ref", N_LINKS, "input", unit="rad/s2", description="reference acceleration of joint {i}"),
        *vector(
            "tau_dist",
            N_LINKS,
            "input",
            unit="N.m",
            description="estimated load on joint {i} the model does not know, cancelled (JointKalmanFilter)",
        ),
        Var("U", "input", DEFAULT_SPEED, "m/s", "forward speed used by the model"),
        Var("base_v", "input", 0.0, "m/s", "lateral velocity of joint 1 (free hull; VcuuvHull.bridge_v)"),
        Var("base_rate", "input", 0.0, "rad/s", "hull's yaw rate about the tail's z axis (VcuuvHull.bridge_rate)"),
        *vector("tau", N_LINKS, "output", unit="N.m", depends=_INPUTS, description="actuator torque on joint {i}"),
        *vector("e", N_LINKS, "output", unit="rad", depends=_INPUTS, description="q_ref − q (measured), joint {i}"),
        *vector("ed", N_LINKS, "output", unit="rad/s", depends=_INPUTS, description="q̇_ref − q̇ (measured), joint {i}"),
        *vector(
            "tau_p",
            N_LINKS,
            "output",
            unit="N.m",
            depends=_INPUTS,
            description="proportional effort M̂ K_P e, joint {i}",
        ),
        *vector(
            "tau_d", N_LINKS, "output", unit="N.m", depends=_INPUTS, description="derivative effort M̂ K_D ė, joint {i}"
        ),
        *vector(
            "tau_ff",
            N_LINKS,
            "output",
            unit="N.m",
            depends=_INPUTS,
            description="feed-forward M̂ q̈_ref + ĉ + Ω̂ q̇ + Θ̂ q − tau_dist, joint {i}",
        ),
        Var("kp", "output", 0.0, "1/s2", "proportional gain K_P from the LQR"),
        Var("kd", "output", 0.0, "1/s", "derivative gain K_D from the LQR"),
    )
    DEFAULT_EXPERIMENT = (0.0, 10.0, 0.001)
    STATIC_ATTRIBUTES = ("model",)

    def setup(self) -> None:
        params = tail_parameters_from(self).scaled(self.get("model_error"))
        free = self.get("free_swimming")
        if xp.is_symbolic(free):  # traced: both models, the recoil selected (M − 0 is M to the bit)
            recoil = xp.choose(free, lambda: recoil_inertia(params), lambda: np.zeros((N_LINKS, N_LINKS)))
        else:
            recoil = recoil_inertia(params) if free else None
        self.model = TailModel(params, linear=self.get("linear"), recoil=recoil)
        self.gains = bryson_lqr_gains(self.get("e_max"), self.get("ed_max"), self.get("v_max"))

    def step(self, t: float, h: float) -> None:
        """The control law is static: nothing to integrate."""

    def compute_outputs(self, t: float) -> None:
        kp, kd = self.gains
        q, qd = self.get("q"), self.get("qd")
        q_ref, qd_ref = self.get("q_ref"), self.get("qd_ref")
        base = BaseMotion(xp.scalar(self.get("base_v")), xp.scalar(self.get("base_rate")))
        tau, parts = computed_torque(
            self.model, q, qd, q_ref, qd_ref, self.get("qdd_ref"), self.get("U"), kp, kd, self.get("tau_dist"), base
        )
        self.set("tau", tau)
        self.set("e", q_ref - q)
        self.set("ed", qd_ref - qd)
        self.set("tau_p", parts.proportional)
        self.set("tau_d", parts.derivative)
        self.set("tau_ff", parts.feedforward)
        self.set("kp", kp)
        self.set("kd", kd)
