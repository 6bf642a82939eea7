"""Computed-torque control with LQR gains from Bryson's rule (REFERENCE A3; slides "Controller Design").

    τ = M̂(q)(q̈_ref + K_D ė + K_P e) + ĉ(q, q̇) + Ω̂ q̇ + Θ̂ q − d̂,   e = q_ref − q,  M̂ = Ĥ + Λ̂     [N m]

Hats: the controller's internal :class:`~.model.TailModel` (possibly with perturbed parameters); d̂ an
estimate of the joint loads the model does not know (a Kalman filter's disturbance state, :mod:`.kalman`;
zero without one). With an exact model (and d̂ equal to the unknown load) the closed loop reduces to
ë + K_D ė + K_P e = 0 per joint. The gains come from LQR on
the per-joint error dynamics ë = v, state [e, ė], with Bryson's weights Q = diag(1/e_max², 1/ė_max²),
R = 1/v_max² (slide "LQR Design": Q_ii = 1/(max sensor noise)², R_ii = 1/(max actuation effort)²).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from biouuv.components import backend as xp

from .lighthill import NO_BASE_MOTION, BaseMotion
from .model import TailModel

FloatArray = NDArray[np.float64]

__all__ = [
    "DESIGN_SPEC_LIMITS",
    "LOOSE_LIMITS",
    "ComputedTorqueController",
    "TailModel",
    "TorqueParts",
    "bryson_lqr_gains",
    "computed_torque",
]


class Sensor(Protocol):
    """Anything with ``measure(t, q, qd) -> (q_meas, qd_meas)``."""

    def measure(self, t: float, q: ArrayLike, qd: ArrayLike) -> tuple[FloatArray, FloatArray]: ...


DESIGN_SPEC_LIMITS: dict[str, float] = {"e_max": 0.003, "ed_max": 0.019, "v_max": 10.0}
"""Documents' design-spec limits: 0.003 rad, 0.019 rad/s (slide "Maximum Errors"); v_max = 10 rad/s²
(REFERENCE A3). Gives K_P ≈ 3333 s⁻², K_D ≈ 533 s⁻¹."""

LOOSE_LIMITS: dict[str, float] = {"e_max": 0.01, "ed_max": 0.1, "v_max": 10.0}
"""The looser specification ±0.01 rad, ±0.1 rad/s used as Bryson limits: K_P = 1000, K_D ≈ 110."""


def bryson_lqr_gains(e_max: float, ed_max: float, v_max: float) -> tuple[float, float]:
    """(K_P [1/s²], K_D [1/s]) of the LQR on ë = v with Bryson weights, in closed form.

    A = [[0, 1], [0, 0]], B = [[0], [1]], Q = diag(q₁, q₂) = diag(1/e_max², 1/ė_max²), R = r = 1/v_max²;
    v = −K [e, ė] with K = [K_P, K_D]. The algebraic Riccati equation of this double integrator solves by hand:
    K_P = √(q₁/r) = v_max/e_max, K_D = √(q₂/r + 2 K_P) = √(v_max²/ė_max² + 2 v_max/e_max) (tests check it
    against python-control's ``lqr``). The closed form is what both FMU flavours evaluate at initialisation.
    """
    if not xp.is_symbolic(e_max, ed_max, v_max):
        for name, val in (("e_max", e_max), ("ed_max", ed_max), ("v_max", v_max)):
            if not val > 0.0:
                raise ValueError(f"bryson_lqr_gains: {name} must be > 0, got {val}")
    kp = xp.sqrt((1.0 / (e_max * e_max)) / (1.0 / (v_max * v_max)))
    kd = xp.sqrt((1.0 / (ed_max * ed_max)) / (1.0 / (v_max * v_max)) + 2.0 * kp)
    return xp.scalar(kp), xp.scalar(kd)


class TorqueParts(NamedTuple):
    """Split of the computed torque [N m]; proportional + derivative + feedforward = τ."""

    proportional: FloatArray  # M̂ K_P e
    derivative: FloatArray  # M̂ K_D ė
    feedforward: FloatArray  # M̂ q̈_ref + ĉ + Ω̂ q̇ + Θ̂ q − d̂


def computed_torque(
    model: TailModel,
    q: ArrayLike,
    qd: ArrayLike,
    q_ref: ArrayLike,
    qd_ref: ArrayLike,
    qdd_ref: ArrayLike,
    U: float,
    kp: float | ArrayLike,
    kd: float | ArrayLike,
    load: ArrayLike | None = None,
    base: BaseMotion = NO_BASE_MOTION,
) -> tuple[FloatArray, TorqueParts]:
    """Computed-torque law (REFERENCE A3) from the measured (q, q̇); returns (τ [N m], parts).

    ``kp``, ``kd`` are scalars or per-joint arrays (4,) [1/s², 1/s]; ``load`` is d̂ [N m] (None: zero).
    ``base``: the free hull's motion at joint 1 (its velocities; the model's bias then holds their loads,
    :meth:`.model.TailModel.mass_matrix_and_bias`).
    """
    q = xp.asarray(q)
    qd = xp.asarray(qd)
    e = xp.asarray(q_ref) - q
    ed = xp.asarray(qd_ref) - qd
    m, bias = model.mass_matrix_and_bias(q, qd, U, base)
    prop = xp.dot(m, xp.asarray(kp) * e)
    der = xp.dot(m, xp.asarray(kd) * ed)
    ff = xp.dot(m, xp.asarray(qdd_ref)) + bias
    if load is not None:
        ff = ff - xp.asarray(load)
    return prop + der + ff, TorqueParts(prop, der, ff)


class ComputedTorqueController:
    """``controller(t, q, qd) -> tau`` closure for :func:`.reference.simulate_monolithic`.

    Reads the reference from ``trajectory(t) -> (q_ref, qd_ref, qdd_ref)``, optionally passes the true
    state through ``sensor.measure(t, q, qd)`` (e.g. :class:`.sensor.JointSensor`), and applies
    :func:`computed_torque` with the internal ``model``. The last call's parts and errors are kept.
    """

    def __init__(
        self,
        model: TailModel,
        trajectory: Callable[[float], tuple[ArrayLike, ArrayLike, ArrayLike]],
        U: float,
        kp: float | ArrayLike,
        kd: float | ArrayLike,
        sensor: Sensor | None = None,
    ) -> None:
        self.model = model
        self.trajectory = trajectory
        self.U = float(U)
        self.kp = kp
        self.kd = kd
        self.sensor = sensor
        self.last_parts: TorqueParts | None = None

    def __call__(self, t: float, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        if self.sensor is not None:
            q, qd = self.sensor.measure(t, q, qd)
        q_ref, qd_ref, qdd_ref = self.trajectory(t)
        tau, self.last_parts = computed_torque(self.model, q, qd, q_ref, qd_ref, qdd_ref, self.U, self.kp, self.kd)
        return tau
