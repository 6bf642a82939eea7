"""FMU wrapper: ``DepthController`` — discrete PID on depth with pitch-rate feedback through the rib
deflection (``depth_control.DepthController``; REFERENCE B3, paper sections 6.4-6.5).

At each sample k (every ``ts``, 1 s = two whole 0.5 s strokes):

    e_k = z_ref - z̄_k,   δ_k = δ0 - (Kp e_k + Ki Σ e Ts - Kd (z̄_k - z̄_{k-1})/Ts) - K_q q̄_k,   δ_k ∈ [0, 1]

with conditional-integration anti-windup. Defaults: the paper's loop as its margins give it (a proportional
gain 0.498 m⁻¹, no integral or derivative, K_q = 0.2; ``paper_plant.PAPER_LOOP``). ``sampling``: "instant"
(the default, the paper's) takes z̄_k, q̄_k as the inputs at the sample instant; "mean" averages the inputs
over the last sample window (``depth_control.SampleSchedule``: ∫z dt and ∫q dt with the inputs held over each
step), so the 2 Hz fin ripple averages out instead of aliasing into the 1 s samples. The output changes only
at the sample instants. ``ts`` must be a whole number of strokes (``fin_frequency``). ``depth_ref`` is an
input, so a scenario event can step it. The output δ starts at ``delta_init`` (bumpless: the integral is
preset so that δ = delta_init at zero error and rate). ``delta0`` and ``delta_init`` at their default −1 take
the ``parameter_set``'s hover bias (F̄_L(δ0) = W − B) and level-flight trim δ (trim.find_trim).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from biouuv.components import backend as xp
from biouuv.components.nrl.depth_control import (
    DEFAULT_GAINS,
    KQ_DEFAULT,
    SAMPLINGS,
    TS_DEFAULT,
    DepthControllerConfig,
    DepthControllerState,
    SampleAverager,
    SampleSchedule,
)
from biouuv.components.nrl.depth_control import DepthController as DepthControlLaw
from biouuv.components.nrl.fmu_variables import DEFAULTS, PARAMETER_SET, parameters_of
from biouuv.components.nrl.trim import find_trim, hover_bias
from biouuv.slave import BiouuvSlave, ComponentError, Var

FROM_SET = -1.0  # delta0 / delta_init: take the parameter set's value


class DepthController(BiouuvSlave):
    """NRL depth PID + K_q pitch-rate feedback, sampled every ts (instant or stroke-averaged samples)."""

    VARIABLES = (
        PARAMETER_SET,
        Var("kp", "parameter", DEFAULT_GAINS[0], "1/m", "proportional gain (on depth error)", min=0.0),
        Var("ki", "parameter", DEFAULT_GAINS[1], "1/m.s", "integral gain", min=0.0),
        Var("kd", "parameter", DEFAULT_GAINS[2], "s/m", "derivative gain (on the measured depth)", min=0.0),
        Var("kq", "parameter", KQ_DEFAULT, "s/rad", "pitch-rate feedback gain through δ (paper: 0.2)"),
        Var("ts", "parameter", TS_DEFAULT, "s", "sample time (whole strokes)", min=1e-3),
        Var(
            "sampling",
            "parameter",
            "instant",
            description="instant (the value at the sample, the paper's) | mean (over the last sample)",
            choices=SAMPLINGS,
        ),
        Var("fin_frequency", "parameter", DEFAULTS.fins.frequency, "Hz", "stroke rate; ts·f must be whole", min=0.01),
        Var(
            "delta0",
            "parameter",
            FROM_SET,
            "1",
            "hover bias δ0, F̄_L(δ0) = W - B; -1: the parameter set's",
            min=FROM_SET,
            max=1.0,
        ),
        Var(
            "delta_min", "parameter", DEFAULTS.fins.delta_min, "1", "lower limit of δ (0: rigid ribs)", min=0.0, max=1.0
        ),
        Var(
            "delta_max",
            "parameter",
            DEFAULTS.fins.delta_max,
            "1",
            "upper limit of δ (1: fully flexible)",
            min=0.0,
            max=1.0,
        ),
        Var(
            "delta_init",
            "parameter",
            FROM_SET,
            "1",
            "output until the first sample (bumpless start); -1: the parameter set's level-flight trim δ",
            min=FROM_SET,
            max=1.0,
        ),
        Var("depth", "input", 0.0, "m", "measured depth (NED z, down +)"),
        Var("q", "input", 0.0, "rad/s", "measured pitch rate"),
        Var("depth_ref", "input", 0.0, "m", "depth set point"),
        Var("delta", "output", 0.0, "1", "rib-deflection command δ (held between samples)"),
        Var("depth_avg", "output", 0.0, "m", "depth the controller used at the last sample"),
        Var("q_avg", "output", 0.0, "rad/s", "pitch rate the controller used at the last sample"),
        Var("depth_error", "output", 0.0, "m", "z_ref - sampled depth at the last sample"),
        Var("integral", "output", 0.0, "m.s", "integral of the depth error"),
    )
    DEFAULT_EXPERIMENT = (0.0, 60.0, 0.01)
    STATIC_ATTRIBUTES = ("config", "schedule", "delta_init", "law")
    #: the native twin takes the parameter set (hover bias, trim δ: scipy at build time) and the sample schedule
    NATIVE_STRUCTURAL = ("parameter_set", "ts", "fin_frequency")

    def setup(self) -> None:
        g = self.get
        ts = g("ts")
        try:
            self.schedule = SampleSchedule(ts, 1.0 / g("fin_frequency"))
        except ValueError as exc:
            raise ComponentError(str(exc)) from None
        params = parameters_of(self)
        delta0 = xp.choose(g("delta0") == FROM_SET, lambda: hover_bias(params), lambda: xp.scalar(g("delta0")))
        self.delta_init = xp.choose(
            g("delta_init") == FROM_SET, lambda: find_trim(params)["delta"], lambda: xp.scalar(g("delta_init"))
        )
        if not xp.is_symbolic(delta0, self.delta_init, g("delta_min"), g("delta_max")):
            if not g("delta_min") <= self.delta_init <= g("delta_max"):
                limits = f"[{g('delta_min')}, {g('delta_max')}]"
                raise ComponentError(f"delta_init = {self.delta_init} is outside [delta_min, delta_max] = {limits}")
            if not 0.0 <= delta0 <= 1.0:
                raise ComponentError(f"delta0 = {delta0} is outside [0, 1]")
            refused = False
        else:  # traced: the same refusals, with their reasons (the native FMU's initialisation logs them)
            outside = [
                (self.delta_init < g("delta_min"), "delta_init is below delta_min", self.delta_init),
                (self.delta_init > g("delta_max"), "delta_init is above delta_max", self.delta_init),
                (delta0 < 0.0, "delta0 is outside [0, 1]", delta0),
                (delta0 > 1.0, "delta0 is outside [0, 1]", delta0),
            ]
            for condition, reason, value in outside:
                xp.refuse(condition, reason, value)
            refused = sum(xp.choose(c, lambda: 1.0, lambda: 0.0) for c, _, _ in outside) > 0
        self.config = DepthControllerConfig(
            kp=g("kp"),
            ki=g("ki"),
            kd=g("kd"),
            kq=g("kq"),
            ts=ts,
            delta0=delta0,
            delta_min=g("delta_min"),
            delta_max=g("delta_max"),
            sampling=g("sampling"),
        )
        self.law = DepthControlLaw(self.config)
        state = self.law.state  # (integral, previous depth, δ): numbers as state (no previous depth yet: 0.0)
        self.control = (state.integral, 0.0, xp.choose(refused, lambda: np.nan, lambda: state.delta))
        self.started = False
        self.window_start = self.time
        self.depth_mean = (0.0, 0.0)  # SampleAverager's (total, duration)
        self.q_mean = (0.0, 0.0)
        self.last = (0.0, 0.0, 0.0)  # depth_avg, q_avg, depth_error at the last sample

    def _law(self, control: tuple) -> DepthControlLaw:
        """The control law with the state ``control`` (its config is this instance's)."""
        return DepthControlLaw(self.config, DepthControllerState(*control))

    def step(self, t: float, h: float) -> None:
        depth, q = self.get("depth"), self.get("q")
        # bumpless start at the first step (the inputs are connected by now)
        fresh = self._law(self.control)
        fresh.initialise(depth, self.delta_init)
        started = self.started
        control = xp.choose(started, lambda: self.control, lambda: _fields(fresh.state))
        last = xp.choose(started, lambda: self.last, lambda: (depth, *self.last[1:]))
        self.started = xp.choose(started, lambda: started, lambda: 1.0 if xp.is_symbolic(started) else True)
        depth_mean = SampleAverager(*self.depth_mean).add(depth, h)
        q_mean = SampleAverager(*self.q_mean).add(q, h)

        def sample() -> tuple:
            z_s, q_s = xp.choose(
                self.config.sampling == "mean",
                lambda: (depth_mean.mean(), q_mean.mean()),
                lambda: (depth, q),  # the inputs at the sample instant t + h (a plant stepped before this FMU)
            )
            z_ref = self.get("depth_ref")
            law = self._law(control)
            law.step(z_s, q_s, z_ref)
            return _fields(law.state), (z_s, q_s, z_ref - z_s), t + h, (0.0, 0.0), (0.0, 0.0)

        def hold() -> tuple:
            return control, last, self.window_start, _fields(depth_mean), _fields(q_mean)

        due = self.schedule.due(self.window_start, t + h)
        self.control, self.last, self.window_start, self.depth_mean, self.q_mean = xp.choose(due, sample, hold)

    def compute_outputs(self, t: float) -> None:
        integral, _, delta = self.control
        delta = xp.choose(self.started, lambda: delta, lambda: self.delta_init)
        self.set("delta", xp.scalar(delta))
        for name, value in zip(("depth_avg", "q_avg", "depth_error"), self.last, strict=True):
            self.set(name, xp.scalar(value))
        self.set("integral", xp.scalar(integral))


def _fields(state) -> tuple:
    """A dataclass's fields as a tuple (None: 0.0, see DepthController.setup)."""
    return tuple(0.0 if v is None else v for v in dataclasses.astuple(state))
