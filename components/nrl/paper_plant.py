"""The paper's own discrete dive-plane plant, eq. 6.3, and the numbers it reports about its loop (section 6.5).

    Y(z)/U(z) = 0.0595 (z + 1.153)(z − 0.761)(z − 0.536)(z + 0.0119)
                / ((z − 1)(z − 0.768)(z − 0.761)(z − 0.368)(z − 0.121))

Ts = 1 s, zero-order hold, the pitch-rate loop K_q = 0.2 closed inside (eq. 6.2); U is the command, Y depth.
The sign convention is ours throughout (``linearise``): U is the *reduction* of the rib deflection from its
operating value, u = δ0 − δ (less lift, deeper), so the gain is positive as printed. The paper reports, for its
loop with "PI control": GM 17.2 dB at 0.681 rad/s, PM 50.3° at 0.192 rad/s (Fig. 9).

:class:`PaperPlant` steps eq. 6.3 in state space (controllable canonical form) on the sample means of its input:
u_k = (1/Ts) ∫ over the sample of the applied command, the applied command being the input delayed by the
actuation lag τ (:class:`DelayLine`, exact for a piecewise-constant input). For a command that changes only at
the sample instants this is u_k = (1 − τ/Ts)(δ0 − δ_k) + (τ/Ts)(δ0 − δ_{k−1}): the lag's first-order effect on a
sampled loop, the factor (1 − f) + f z⁻¹, f = τ/Ts, that ``linearise.paper_loop`` puts in the loop. numpy only
(the PaperDivePlane FMU bundles it).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

PAPER_TF_GAIN = 0.0595
PAPER_TF_ZEROS = (-1.153, 0.761, 0.536, -0.0119)
PAPER_TF_POLES = (1.0, 0.768, 0.761, 0.368, 0.121)
PAPER_IDENTIFIABLE_POLES = (0.768, 0.368, 0.121)  # 1 is the depth integrator, 0.761 cancels its zero
PAPER_TS = 1.0  # s
PAPER_KQ = 0.2  # s/rad
PAPER_MARGINS = {"gm_db": 17.2, "wg": 0.681, "pm_deg": 50.3, "wp": 0.192}  # Fig. 9

# The paper's loop reproduced (fit_paper_loop, python tools/nrl_stability.py --paper-loop): eq. 6.3 with the
# backward-Euler PI of depth_control (Kp [1/m], Ki [1/(m·s)]) and a loop lag τ [s] whose sampled effect is the
# factor (1 - τ/Ts) + (τ/Ts) z⁻¹ (paper_plant). Fitted to the four reported numbers (GM, its frequency, PM,
# its frequency) in units of the tolerances (0.3 dB, 3 %, 1°, 3 %): Ki goes to its bound 0 (the
# margins need no integral; PAPER_LOOP_KI_MAX is the largest Ki they tolerate).
PAPER_LOOP = {"kp": 0.4984, "ki": 0.0, "lag": 0.1655}


def paper_polynomials() -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of eq. 6.3 in descending powers of z."""
    return PAPER_TF_GAIN * np.poly(PAPER_TF_ZEROS), np.poly(PAPER_TF_POLES)


def paper_frequency_response(w, ts: float = PAPER_TS) -> np.ndarray:
    """P_6.3(e^{jωTs}), depth per unit δ reduction."""
    num, den = paper_polynomials()
    z = np.exp(1j * np.asarray(w, dtype=float) * ts)
    return np.polyval(num, z) / np.polyval(den, z)


def paper_state_space() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(F, G, H) of eq. 6.3 in controllable canonical form: x_{k+1} = F x_k + G u_k, y_k = H x_k."""
    num, den = paper_polynomials()
    n = den.size - 1
    a = den[1:] / den[0]
    b = np.concatenate([np.zeros(n + 1 - num.size), num]) / den[0]  # degree n, b[0] = 0 (strictly proper)
    F = np.zeros((n, n))
    F[0, :] = -a
    F[1:, :-1] = np.eye(n - 1)
    G = np.zeros(n)
    G[0] = 1.0
    H = b[1:].copy()
    return F, G, H


@dataclass
class DelayLine:
    """A signal held piecewise constant, read back ``lag`` seconds late, integrated exactly.

    ``hold(t, value)`` records that the input is ``value`` from t on; ``integral(t0, t1)`` is ∫ u(s − lag) ds
    over [t0, t1] (before the first record, the first value). Records older than needed are dropped.
    """

    lag: float
    times: list[float] = field(default_factory=list)
    values: list[float] = field(default_factory=list)

    def hold(self, t: float, value: float) -> None:
        if self.values and value == self.values[-1]:
            return
        self.times.append(float(t))
        self.values.append(float(value))

    def integral(self, t0: float, t1: float) -> float:
        a, b = t0 - self.lag, t1 - self.lag
        total = 0.0
        for i, start in enumerate(self.times):
            end = self.times[i + 1] if i + 1 < len(self.times) else np.inf
            lo, hi = (max(a, start) if i > 0 else a), min(b, end)
            if hi > lo:
                total += self.values[i] * (hi - lo)
        # drop records that ended before the delayed window
        while len(self.times) > 1 and self.times[1] <= a:
            self.times.pop(0)
            self.values.pop(0)
        return total


@dataclass
class PaperPlant:
    """Eq. 6.3 stepped at its samples on the sample mean of the delayed command (see the module docstring)."""

    delta0: float
    lag: float = 0.0
    ts: float = PAPER_TS
    state: np.ndarray = field(default_factory=lambda: np.zeros(len(PAPER_TF_POLES)))
    line: DelayLine | None = None
    accumulated: float = 0.0
    start: float = 0.0  # s, time of sample 0
    samples: int = 0  # samples taken
    last_u: float = 0.0  # u_k of the last sample

    def __post_init__(self) -> None:
        self.F, self.G, self.H = paper_state_space()
        if self.line is None:
            self.line = DelayLine(self.lag)

    @property
    def depth(self) -> float:
        """y_k [m]: depth change since the start, held between samples."""
        return float(self.H @ self.state)

    @property
    def next_sample(self) -> float:
        """Time [s] of the next sample instant."""
        return self.start + (self.samples + 1) * self.ts

    def advance(self, t: float, h: float, delta: float) -> None:
        """Hold the command ``delta`` over [t, t + h] (which must not cross a sample instant); at a sample
        instant reached, step eq. 6.3."""
        tol = 1e-9 * self.ts
        if t + h > self.next_sample + tol:
            raise ValueError(
                f"step [{t}, {t + h}] s crosses the sample instant {self.next_sample} s (Ts = {self.ts} s)"
            )
        self.line.hold(t, delta)
        self.accumulated += self.line.integral(t, t + h)
        if t + h >= self.next_sample - tol:
            self.last_u = self.delta0 - self.accumulated / self.ts
            self.state = self.F @ self.state + self.G * self.last_u
            self.accumulated = 0.0
            self.samples += 1
