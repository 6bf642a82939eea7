"""FMU wrapper: ``JointKalmanFilter`` — joint angles, rates and unknown loads from the quantised sensors.

An extended Kalman filter on x = [q, q̇, d] with the tail model M̂(q) q̈ = τ + d − b̂(q, q̇; U)
(components/tail/kalman.py gives the equations and where every covariance comes from). It reads the
``JointSensor``'s measurements (``q_meas``, ``qd_meas``) and the torque applied over the last step (``tau``,
the controller's output), and outputs the estimates ``q``, ``qd`` and the load estimate ``tau_dist`` for the
controller (``TailController.tau_dist`` cancels it), with their standard deviations and the normalised
innovation squared ``nis`` (χ² with 8 degrees of freedom when the filter is consistent).

- The model is the controller's: the same tail parameters, ``model_error`` and ``linear`` switches.
- R follows from the sensor's parameters (the same names and defaults as ``JointSensor``):
  Δ²(N²/3 + 1/12) per channel.
- Q_d = diag(max |ε/(1 − ε) τ̂̇|)² h², computed at initialisation from the filter's own model on the
  documents' reference trajectory at the start value of ``U`` (ε = ``model_perturbation``, 0.25).
- Native twin (issue 18): the same code traced. Q_d's peak loads come from :func:`load_basis` of the unscaled
  model computed at build time, so the tail parameters, ``linear`` and the converters' ``bits``/``rate_bits``
  are structural (``NATIVE_STRUCTURAL``: refused by name at initialisation if changed); ``model_error``, ``U``'s
  start value, ``model_perturbation``, the converters' ranges and noise levels and ``q0``/``qd0`` stay free
  (the generated C combines the basis with them at initialisation, :func:`load_from_basis`).
- Timing: at each communication point the estimate is the correction of the prior with the measurement
  present then (recomputed if that input changes); a step predicts the next prior from it with ``tau``
  held, so under Gauss-Seidel (plant, sensor, filter, controller) the controller's torque of t_n is the one
  the plant integrates over [t_n, t_n + h]. The state is the prior (``prior_x``, ``prior_p``) and the posterior
  the outputs last showed (``posterior_x``, ``posterior_p``, written by ``compute_outputs``; the native runtime
  stores what its outputs function writes to the state the same way).
"""

from __future__ import annotations

import numpy as np

from biouuv.components import backend as xp
from biouuv.components.tail.fmu_variables import ALL_PARAMETERS, tail_parameters_from
from biouuv.components.tail.kalman import (
    MODEL_PERTURBATION,
    Estimate,
    TailKalmanFilter,
    converter_variance,
    load_basis,
    load_from_basis,
)
from biouuv.components.tail.model import TailModel
from biouuv.components.tail.parameters import DEFAULT_SPEED, N_LINKS
from biouuv.components.tail.sensor import ANGLE_CONVERTER, RATE_CONVERTER, Converter
from biouuv.slave import BiouuvSlave, Var, vector

_MEASURED = tuple(f"{n}[{i}]" for n in ("q_meas", "qd_meas") for i in range(1, N_LINKS + 1))


class JointKalmanFilter(BiouuvSlave):
    """Extended Kalman filter of the VCUUV tail's joint states with an augmented disturbance torque."""

    VARIABLES = (
        *ALL_PARAMETERS,
        Var("model_error", "parameter", 1.0, "1", "factor on every mass, inertia and ρ of the model", min=1e-3),
        Var("linear", "parameter", False, description="linear rigid model (H(0), no Coriolis)"),
        Var("bits", "parameter", ANGLE_CONVERTER.bits, description="angle converter resolution", min=1, max=52),
        Var("full_scale", "parameter", ANGLE_CONVERTER.full_scale, "rad", "angle converter range ±", min=1e-12),
        Var("noise_levels", "parameter", ANGLE_CONVERTER.noise_levels, "1", "angle noise in levels", min=0.0),
        Var("rate_bits", "parameter", RATE_CONVERTER.bits, description="rate sensor resolution", min=1, max=52),
        Var("rate_full_scale", "parameter", RATE_CONVERTER.full_scale, "rad/s", "rate sensor range ±", min=1e-12),
        Var("rate_noise_levels", "parameter", RATE_CONVERTER.noise_levels, "1", "rate noise in levels", min=0.0),
        Var(
            "model_perturbation",
            "parameter",
            MODEL_PERTURBATION,
            "1",
            "ε: model perturbation the load state must accept (gives Q_d)",
            min=0.0,
            max=0.99,
        ),
        *vector("q0", N_LINKS, "parameter", unit="rad", description="initial guess of joint {i}'s angle"),
        *vector("qd0", N_LINKS, "parameter", unit="rad/s", description="initial guess of joint {i}'s rate"),
        *vector("q_meas", N_LINKS, "input", unit="rad", description="measured angle of joint {i}"),
        *vector("qd_meas", N_LINKS, "input", unit="rad/s", description="measured rate of joint {i}"),
        *vector("tau", N_LINKS, "input", unit="N.m", description="actuator torque applied to joint {i}"),
        Var("U", "input", DEFAULT_SPEED, "m/s", "forward speed used by the model"),
        *vector("q", N_LINKS, "output", unit="rad", depends=_MEASURED, description="estimated angle of joint {i}"),
        *vector("qd", N_LINKS, "output", unit="rad/s", depends=_MEASURED, description="estimated rate of joint {i}"),
        *vector(
            "tau_dist",
            N_LINKS,
            "output",
            unit="N.m",
            depends=_MEASURED,
            description="estimated load on joint {i} that the model does not know",
        ),
        *vector("sigma_q", N_LINKS, "output", unit="rad", depends=_MEASURED, description="σ of the angle {i}"),
        *vector("sigma_qd", N_LINKS, "output", unit="rad/s", depends=_MEASURED, description="σ of the rate {i}"),
        *vector("sigma_dist", N_LINKS, "output", unit="N.m", depends=_MEASURED, description="σ of the load {i}"),
        Var("nis", "output", 0.0, "1", "normalised innovation squared (χ², 8 degrees of freedom)", depends=_MEASURED),
    )
    DEFAULT_EXPERIMENT = (0.0, 10.0, 0.001)
    STATIC_ATTRIBUTES = ("filter",)
    #: the native twin takes the load basis (256 inverse dynamics and an FFT) from the build: its inputs are fixed
    NATIVE_STRUCTURAL = (*(v.name for v in ALL_PARAMETERS), "linear", "bits", "rate_bits")

    def setup(self) -> None:
        g = self.get
        params = tail_parameters_from(self)
        linear = bool(g("linear"))
        model = TailModel(params.scaled(g("model_error")), linear=linear)
        angle = Converter(int(g("bits")), g("full_scale"), g("noise_levels"))
        rate = Converter(int(g("rate_bits")), g("rate_full_scale"), g("rate_noise_levels"))
        # the unscaled model's loads × model_error (the inverse dynamics is linear in every mass, inertia and ρ)
        basis = load_basis(TailModel(params, linear=linear))
        load = load_from_basis(basis, xp.scalar(g("U")), xp.scalar(g("model_perturbation")), g("model_error"))
        self.filter = TailKalmanFilter(model, converter_variance(angle), converter_variance(rate), load.rate)
        # prior: nothing known beyond the converters' ranges and the largest unknown load
        ranges = xp.array([angle.full_scale] * N_LINKS + [rate.full_scale] * N_LINKS)
        prior = self.filter.initial(g("q0"), g("qd0"), np.concatenate((ranges, load.amplitude)))
        self.prior_x, self.prior_p = prior
        self.posterior_x, self.posterior_p = prior

    def step(self, t: float, h: float) -> None:
        posterior = Estimate(self.posterior_x, self.posterior_p)
        self.prior_x, self.prior_p = self.filter.predict(posterior, self.get("tau"), xp.scalar(self.get("U")), h)

    def compute_outputs(self, t: float) -> None:
        prior = Estimate(self.prior_x, self.prior_p)
        est, nis = self.filter.correct(prior, self.get("q_meas"), self.get("qd_meas"))
        self.posterior_x, self.posterior_p = est
        sigma = est.sigma
        self.set("q", est.q)
        self.set("qd", est.qd)
        self.set("tau_dist", est.d)
        self.set("sigma_q", sigma[:N_LINKS])
        self.set("sigma_qd", sigma[N_LINKS : 2 * N_LINKS])
        self.set("sigma_dist", sigma[2 * N_LINKS :])
        self.set("nis", nis)
