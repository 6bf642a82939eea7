"""Reference joint trajectory of the tail (REFERENCE A3; slide "Control Objectives").

    q_ref,i(t) = r(t) a_i sin(ω t + φ_i),   ω = 2π f,  f = 1 Hz
    a = [7.25, 9.75, 9.13, 9.47] deg,  φ = [0, −120, −159.1, −267.9] deg   (documents)

r(t) is a start-up ramp (convention, REFERENCE A4: 1 s): the quintic smoothstep
r = 10 s³ − 15 s⁴ + 6 s⁵, s = t / T_ramp clipped to [0, 1], which is C² (r, r', r'' continuous, r' = r'' = 0
at both ends), so q̈_ref is continuous. Rates and accelerations are exact product-rule derivatives:

    q̇ = r' a sin + r a ω cos,    q̈ = r'' a sin + 2 r' a ω cos − r a ω² sin
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from biouuv.components import backend as xp
from biouuv.units import DEG

FloatArray = NDArray[np.float64]

AMPLITUDES_DEG: tuple[float, ...] = (7.25, 9.75, 9.13, 9.47)
PHASES_DEG: tuple[float, ...] = (0.0, -120.0, -159.1, -267.9)


def smoothstep5(t: ArrayLike, ramp_time: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Quintic smoothstep r(t) and its derivatives r' [1/s], r'' [1/s²]; r = 1 for t ≥ ramp_time.

    ``ramp_time`` = 0 means no ramp (r = 1 for every t, including t < 0).
    """
    t = np.asarray(t, dtype=float)
    if ramp_time < 0.0:
        raise ValueError(f"ramp_time must be >= 0, got {ramp_time}")
    if ramp_time == 0.0:
        one = np.ones_like(t)
        return one, np.zeros_like(t), np.zeros_like(t)
    s = np.clip(t / ramp_time, 0.0, 1.0)
    inside = (t > 0.0) & (t < ramp_time)
    r = s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
    dr = np.where(inside, 30.0 * s * s * (1.0 - s) * (1.0 - s) / ramp_time, 0.0)
    ddr = np.where(inside, 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (ramp_time * ramp_time), 0.0)
    return r, dr, ddr


@dataclass(frozen=True)
class ReferenceTrajectory:
    """q_ref(t) = r(t) a sin(ω t + φ) for the four joints (angles in rad, times in s)."""

    amplitudes: tuple[float, ...] = tuple(a * DEG for a in AMPLITUDES_DEG)  # [rad]
    phases: tuple[float, ...] = tuple(ph * DEG for ph in PHASES_DEG)  # [rad]
    frequency: float = 1.0  # [Hz]
    ramp_time: float = 1.0  # [s], convention (REFERENCE A4)

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitudes", tuple(xp.scalar(v) for v in self.amplitudes))
        object.__setattr__(self, "phases", tuple(xp.scalar(v) for v in self.phases))
        if len(self.amplitudes) != len(self.phases):
            raise ValueError("ReferenceTrajectory: amplitudes and phases need the same length")
        if xp.is_symbolic(self.frequency, self.ramp_time):
            return  # symbols (the native generator's trace): the native FMU checks the parameters' ranges
        if self.frequency <= 0.0:
            raise ValueError(f"ReferenceTrajectory.frequency must be > 0, got {self.frequency}")
        if self.ramp_time < 0.0:
            raise ValueError(f"ReferenceTrajectory.ramp_time must be >= 0, got {self.ramp_time}")

    @property
    def omega(self) -> float:
        """ω = 2π f [rad/s]."""
        return 2.0 * math.pi * self.frequency

    @property
    def period(self) -> float:
        """1 / f [s]."""
        return 1.0 / self.frequency

    def __call__(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(q, q̇, q̈) at time(s) t: shape (4,) for scalar t, (n, 4) for an array of n times."""
        if isinstance(t, float | int) or xp.is_symbolic(t):
            return self._at(xp.scalar(t))
        t = np.asarray(t, dtype=float)
        r, dr, ddr = (v[..., None] for v in smoothstep5(t, self.ramp_time))
        a = np.asarray(self.amplitudes)
        om = self.omega
        ph = om * t[..., None] + np.asarray(self.phases)
        s, c = a * np.sin(ph), a * np.cos(ph)
        q = r * s
        qd = dr * s + r * om * c
        qdd = ddr * s + 2.0 * dr * om * c - r * om * om * s
        return q, qd, qdd

    def _at(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The same formulas for one scalar time, in float arithmetic (the FMU's per-step call)."""
        tr = self.ramp_time

        def ramp() -> tuple[float, float, float]:
            s = t / tr
            return (
                s * s * s * (10.0 + s * (-15.0 + 6.0 * s)),
                30.0 * s * s * (1.0 - s) * (1.0 - s) / tr,
                60.0 * s * (1.0 - s) * (1.0 - 2.0 * s) / (tr * tr),
            )

        r, dr, ddr = xp.choose(
            t <= 0.0,
            lambda: (0.0, 0.0, 0.0),
            lambda: xp.choose(t >= tr, lambda: (1.0, 0.0, 0.0), ramp),
        )
        om = self.omega
        q, qd, qdd = [], [], []
        for a, phase in zip(self.amplitudes, self.phases, strict=True):
            ph = om * t + phase
            sn, cs = a * xp.sin(ph), a * xp.cos(ph)
            q.append(r * sn)
            qd.append(dr * sn + r * om * cs)
            qdd.append(ddr * sn + 2.0 * dr * om * cs - r * om * om * sn)
        return xp.array(q), xp.array(qd), xp.array(qdd)

    def steady_period(self, samples: int, start: float | None = None) -> tuple[FloatArray, ...]:
        """(t, q, q̇, q̈) at ``samples`` uniform times over one period after the ramp (end excluded)."""
        t0 = self.ramp_time if start is None else float(start)
        if t0 < self.ramp_time:
            raise ValueError(f"start {t0} s lies inside the ramp (ramp_time {self.ramp_time} s)")
        t = t0 + self.period * np.arange(samples) / samples
        return (t, *self(t))


DEFAULT_TRAJECTORY = ReferenceTrajectory()
