"""The paper's own discrete dive-plane plant, eq. 6.3, and the numbers it reports about its loop (section 6.5).

    Y(z)/U(z) = 0.0595 (z + 1.153)(z − 0.761)(z − 0.536)(z + 0.0119)
                / ((z − 1)(z − 0.768)(z − 0.761)(z − 0.368)(z − 0.121))

Ts = 1 s, zero-order hold, the pitch-rate loop K_q = 0.2 closed inside (eq. 6.2); U is the command, Y depth.
The sign convention is ours throughout (``linearise``): U is the *reduction* of the rib deflection from its
operating value, u = δ0 − δ (less lift, deeper), so the gain is positive as printed. The paper reports, for its
loop with "PI control": GM 17.2 dB at 0.681 rad/s, PM 50.3° at 0.192 rad/s (Fig. 9).

:class:`PaperPlant` steps eq. 6.3 in state space (controllable canonical form) on the sample means of its input:
u_k = (1/Ts) ∫ over the sample of the applied command, the applied command being the input delayed by the
actuation lag τ (a delay line of :data:`DELAY_CAPACITY` records,
exact for a piecewise-constant input). For a command that changes only at
the sample instants this is u_k = (1 − τ/Ts)(δ0 − δ_k) + (τ/Ts)(δ0 − δ_{k−1}): the lag's first-order effect on a
sampled loop, the factor (1 − f) + f z⁻¹, f = τ/Ts, that ``linearise.paper_loop`` puts in the loop. numpy only
(the PaperDivePlane FMU bundles it).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from biouuv.components import backend as xp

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


@lru_cache(maxsize=1)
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


#: records the delay line holds (the newest last): changes of the command within one lag, with margin
DELAY_CAPACITY = 32


@dataclass(frozen=True)
class PlantState:
    """Eq. 6.3's state and its input's delay line, as numbers (the FMU's state; the native generator traces it).

    The delay line holds the command piecewise constant: record k is ``values[k]`` from ``times[k]`` to the next
    record's time (the last: on), the last ``count`` of the ``DELAY_CAPACITY`` slots valid, the oldest extending
    back without limit (before the first record, the first value).
    """

    x: np.ndarray  # eq. 6.3's state (controllable canonical form)
    times: np.ndarray  # [s] record start times, newest last
    values: np.ndarray  # the command of each record
    count: float  # valid records (the last ``count`` slots)
    accumulated: float  # ∫ of the delayed command since the last sample [s]
    samples: float  # samples taken
    last_u: float  # u_k of the last sample


def hold(state: PlantState, t: float, value: float, lag: float) -> PlantState | None:
    """The state with the command ``value`` held from t on (a new record if it changed). ``None`` if the line is
    full and its oldest record is still needed (a command changing more than ``DELAY_CAPACITY`` times per lag)."""
    n, times, values = state.count, state.times, state.values
    changed = xp.choose(n == 0, lambda: True, lambda: value != values[-1])
    shifted_t = np.concatenate((times[1:], xp.array([t])))
    shifted_v = np.concatenate((values[1:], xp.array([value])))
    # a full line drops its oldest record: it must lie before every window still to come (from t - lag on)
    overflow = xp.choose(n >= DELAY_CAPACITY, lambda: times[1] > t - lag, lambda: False)
    if not xp.is_symbolic(changed, overflow):
        if not changed:
            return state
        if overflow:
            return None
        return dataclasses.replace(state, times=shifted_t, values=shifted_v, count=min(n + 1, DELAY_CAPACITY))
    keep = [xp.choose(changed, lambda a=a: a, lambda b=b: b) for a, b in ((shifted_t, times), (shifted_v, values))]
    count = xp.choose(
        changed, lambda: xp.choose(n + 1 > DELAY_CAPACITY, lambda: DELAY_CAPACITY, lambda: n + 1), lambda: n
    )
    bad = xp.choose(changed, lambda: overflow, lambda: False)
    count = xp.choose(bad, lambda: np.nan, lambda: count)  # the native FMU: a non-finite state, a discarded step
    return dataclasses.replace(state, times=keep[0], values=keep[1], count=count)


def delayed_integral(state: PlantState, t0: float, t1: float, lag: float) -> float:
    """∫ u(s − lag) ds over [t0, t1] of the held command (records in order, each its overlap with the window)."""
    a, b = t0 - lag, t1 - lag
    n, times, values = state.count, state.times, state.values
    symbolic = xp.is_symbolic(n, a, b, times, values)
    first = 0 if symbolic else DELAY_CAPACITY - int(n)  # numbers: the valid slots only (the others add nothing)
    total = 0.0
    for i in range(first, DELAY_CAPACITY):
        oldest = i == DELAY_CAPACITY - n
        start = times[i]
        lo = xp.choose(oldest, lambda: a, lambda s=start: xp.choose(s > a, lambda: s, lambda: a))  # max(a, start)
        if i + 1 < DELAY_CAPACITY:
            end = times[i + 1]
            hi = xp.choose(end < b, lambda e=end: e, lambda: b)  # min(b, end)
        else:
            hi = b
        if not symbolic:
            if hi > lo:
                total += values[i] * (hi - lo)
            continue
        valid = i >= DELAY_CAPACITY - n
        adds = xp.choose(valid, lambda h=hi, lo=lo: h > lo, lambda: False)
        total = total + xp.choose(adds, lambda v=values[i], h=hi, lo=lo: v * (h - lo), lambda: 0.0)
    return total


@dataclass(frozen=True)
class PaperPlant:
    """Eq. 6.3 stepped at its samples on the sample mean of the delayed command (see the module docstring).

    Its configuration; the state is a :class:`PlantState` (:meth:`initial`, :meth:`advance`)."""

    delta0: float
    lag: float = 0.0
    ts: float = PAPER_TS
    start: float = 0.0  # s, time of sample 0

    @property
    def matrices(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return paper_state_space()

    def initial(self) -> PlantState:
        zeros = np.zeros(DELAY_CAPACITY)
        return PlantState(np.zeros(len(PAPER_TF_POLES)), zeros, zeros.copy(), 0, 0.0, 0, 0.0)

    def depth(self, state: PlantState) -> float:
        """y_k [m]: depth change since the start, held between samples."""
        return xp.scalar(xp.dot(self.matrices[2], state.x))

    def next_sample(self, state: PlantState) -> float:
        """Time [s] of the next sample instant."""
        return self.start + (state.samples + 1) * self.ts

    def advance(self, state: PlantState, t: float, h: float, delta: float) -> PlantState:
        """Hold the command ``delta`` over [t, t + h] (which must not cross a sample instant); at a sample
        instant reached, step eq. 6.3. Symbols: a refused step gives a non-finite state."""
        tol = 1e-9 * self.ts
        next_sample = self.next_sample(state)
        crosses = t + h > next_sample + tol
        if not xp.is_symbolic(crosses) and crosses:
            raise ValueError(f"step [{t}, {t + h}] s crosses the sample instant {next_sample} s (Ts = {self.ts} s)")
        held = hold(state, t, delta, self.lag)
        if held is None:
            raise ValueError(f"the delay line holds {DELAY_CAPACITY} changes of the command within one lag at most")
        accumulated = held.accumulated + delayed_integral(held, t, t + h, self.lag)
        accumulated = xp.choose(crosses, lambda: np.nan, lambda: accumulated)
        F, G, _ = self.matrices

        def sample() -> tuple:
            last_u = self.delta0 - accumulated / self.ts
            return xp.dot(F, held.x) + G * last_u, 0.0, held.samples + 1, last_u

        def wait() -> tuple:
            return held.x, accumulated, held.samples, held.last_u

        x, accumulated, samples, last_u = xp.choose(t + h >= next_sample - tol, sample, wait)
        return dataclasses.replace(held, x=x, accumulated=accumulated, samples=samples, last_u=last_u)
