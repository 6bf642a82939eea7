"""Discrete depth controller of the NRL vehicle: PID on depth + pitch-rate feedback (REFERENCE B3).

Control law at each sample k (Ts = 1 s, i.e. two whole 0.5 s strokes; paper section 6.4-6.5):

  e_k = z_ref - z̄_k                         (z̄_k, q̄_k: the samples, see Sampling below)
  I_k = I_{k-1} + e_k Ts                     (only if it does not drive a saturated output further)
  δ_k = δ0 - (Kp e_k + Ki I_k - Kd (z̄_k - z̄_{k-1})/Ts) - K_q q̄_k,   clipped to [0, 1]

More δ gives more lift (up), so a positive depth error (too shallow) lowers δ. The derivative acts on
the measurement (no kick on a set-point step; same loop transfer function). δ0 is the hover bias
F̄_L(δ0) = W - B (linearise.hover_bias); the integral takes up the rest of the trim. Anti-windup by
conditional integration. K_q = 0.2 (paper) with the sign that damps: nose-up rate lowers δ, and the fin lift
3 cm ahead of the CB (the default) turns less lift into a nose-down moment (with the fins at the CB the lift
has no pitch arm and K_q barely acts: tests/nrl/test_nrl_linearise.py).

Sampling (``DepthControllerConfig.sampling``): "instant" (the default, the paper's: depth and pitch rate at
the sample instant; the 2 Hz ripple then aliases into a constant offset of a fraction of a millimetre) or
"mean" (the averages over the last sample, whole strokes: no alias, but half a sample of lag).

Gains (DEFAULT_GAINS): the paper's loop, reproduced from its margins (``paper_plant.PAPER_LOOP``, fitted by
``linearise.fit_paper_loop``: a proportional gain 0.498 m⁻¹ and no integral; the loop lag τ = 0.166 s it needs
is the fins' actuation lag, ``FinFits.actuation_lag``); not tuned on any of our runs.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from biouuv.components import backend as xp

from .paper_plant import PAPER_LOOP
from .parameters import NRLParameters
from .trim import hover_bias

KQ_DEFAULT = 0.2  # rad⁻¹·s: pitch-rate feedback gain through the rib deflection (paper section 6.5)
TS_DEFAULT = 1.0  # s: controller sample time, two whole 0.5 s strokes (paper section 6.5)

SAMPLINGS = ("instant", "mean")
# Kp [1/m], Ki [1/(m·s)], Kd [s/m]: the paper's PI as its margins give it (paper_plant.PAPER_LOOP).
DEFAULT_GAINS = (PAPER_LOOP["kp"], PAPER_LOOP["ki"], 0.0)


@dataclass(frozen=True)
class SampleSchedule:
    """When the depth controller samples, and over what it averages (paper section 6.5; REFERENCE B3).

    Samples fall every ``ts`` from the start, ``ts`` a whole number of fin strokes (1 s = two 0.5 s strokes), so
    a new δ always starts with a stroke; at each sample the controller takes depth and pitch rate at the
    instant ("instant") or their means over the window since the previous sample, z̄_k = (∫z dt over the
    window) / ts ("mean": the stroke ripple averages out instead of aliasing into the samples), and δ is held
    until the next sample (a zero-order hold). Before the first sample (at t0 + ts) δ
    is the start value. The ``DepthController`` FMU, the monolithic reference (``reference.simulate``) and the
    exact discrete model (``linearise.implemented_discrete_model``) all follow this schedule.
    """

    ts: float = TS_DEFAULT  # s
    stroke_period: float = 0.5  # s (1 / fin frequency)

    def __post_init__(self) -> None:
        n = self.ts / self.stroke_period
        if not (n >= 1 - 1e-9 and abs(n - round(n)) <= 1e-9 * max(1.0, n)):
            raise ValueError(
                f"ts = {self.ts} s is not a whole number of strokes of {self.stroke_period} s: the averages "
                "would alias the fin ripple"
            )

    @property
    def strokes_per_sample(self) -> int:
        return round(self.ts / self.stroke_period)

    def due(self, window_start: float, t: float) -> bool:
        """A sample falls at ``t`` when a whole ``ts`` has passed since the window opened at ``window_start``."""
        return t - window_start >= self.ts - 1e-9

    def due_at_stroke(self, k: int) -> bool:
        """A sample falls at the start of stroke ``k`` (k = 0 is the start: no sample yet)."""
        return k > 0 and k % self.strokes_per_sample == 0


@dataclass(frozen=True)
class DepthControllerConfig:
    """Gains, limits and sample time of the depth controller."""

    kp: float = DEFAULT_GAINS[0]
    ki: float = DEFAULT_GAINS[1]
    kd: float = DEFAULT_GAINS[2]
    kq: float = KQ_DEFAULT  # rad⁻¹·s, pitch-rate feedback through the rib deflection (paper)
    ts: float = TS_DEFAULT  # s
    delta0: float = 0.5  # hover bias; use for_vehicle() to compute it from the parameters
    delta_min: float = 0.0
    delta_max: float = 1.0
    sampling: str = "instant"  # SAMPLINGS

    def __post_init__(self) -> None:
        if isinstance(self.sampling, str) and self.sampling not in SAMPLINGS:  # (a traced choice is one of them)
            raise ValueError(f"unknown sampling {self.sampling!r}; choose one of {SAMPLINGS}")

    @classmethod
    def for_vehicle(cls, params: NRLParameters, **kw) -> DepthControllerConfig:
        """Config with δ0 = hover_bias(params) (F̄_L(δ0) = W - B)."""
        return cls(delta0=hover_bias(params), **kw)


@dataclass(frozen=True)
class DepthControllerState:
    """Explicit controller state: integral of the error [m·s], last averaged depth [m], last output."""

    integral: float = 0.0
    previous_depth: float | None = None
    delta: float | None = None


class DepthController:
    """The discrete PID + K_q law; ``step`` is called once per sample with the sample averages."""

    def __init__(self, config: DepthControllerConfig, state: DepthControllerState | None = None):
        self.config = config
        self.state = state if state is not None else DepthControllerState(delta=config.delta0)

    def initialise(self, depth: float, delta: float) -> None:
        """Bumpless start at a steady state: integral set so that δ = ``delta`` at zero error and rate."""
        c = self.config
        integral = xp.choose(c.ki != 0, lambda: (c.delta0 - delta) / c.ki, lambda: 0.0)
        self.state = DepthControllerState(integral=integral, previous_depth=depth, delta=delta)

    def step(self, depth: float, pitch_rate: float, depth_ref: float) -> float:
        """New δ from the averaged depth [m] and pitch rate [rad/s] over the last sample."""
        c, s = self.config, self.state
        e = depth_ref - depth
        rate = 0.0 if s.previous_depth is None else (depth - s.previous_depth) / c.ts
        base = c.delta0 - c.kp * e + c.kd * rate - c.kq * pitch_rate
        integral = s.integral + e * c.ts
        delta = base - c.ki * integral
        # conditional integration: freeze the integral when it would push further into a limit
        if not xp.is_symbolic(delta, e):
            if (delta < c.delta_min and e > 0) or (delta > c.delta_max and e < 0):
                integral = s.integral
                delta = base - c.ki * integral
        else:  # the same condition on symbols (the two limits' cases, added: an "or")
            below = xp.choose(delta < c.delta_min, lambda: e > 0, lambda: 0.0)
            above = xp.choose(delta > c.delta_max, lambda: e < 0, lambda: 0.0)
            freeze = below + above > 0
            frozen = base - c.ki * s.integral
            integral = xp.choose(freeze, lambda: s.integral, lambda i=integral: i)
            delta = xp.choose(freeze, lambda: frozen, lambda d=delta: d)
        delta = xp.clip(delta, c.delta_min, c.delta_max)
        self.state = DepthControllerState(integral=integral, previous_depth=depth, delta=delta)
        return delta

    def copy(self) -> DepthController:
        return DepthController(self.config, dataclasses.replace(self.state))


@dataclass(frozen=True)
class SampleAverager:
    """Time average of a signal over a window (e.g. one controller sample = whole strokes), as state.

    ``add(value, dt)`` returns a new averager (rectangle rule over samples of width dt).
    """

    total: float = 0.0
    duration: float = 0.0

    def add(self, value: float, dt: float) -> SampleAverager:
        return SampleAverager(self.total + value * dt, self.duration + dt)

    def mean(self) -> float:
        if not xp.is_symbolic(self.duration) and self.duration <= 0.0:
            raise ValueError("SampleAverager.mean(): no samples in the window")
        return self.total / self.duration
