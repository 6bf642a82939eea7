"""Turn metrics of the free-swimming VCUUV, beside the documents' "turn radius 8 ft, yaw rate 75 °/s, 180° turn
in 10 s" (README "VCUUV free swimming"). Used by the ``TurnMonitor`` FMU (so a scenario's checks can read
them) and by ``tools/vcuuv_swim_plots.py`` (from a run's results).

All measured from the step of the heading command at t₀:

- heading change Δψ(t) = ψ(t) − ψ̄(t₀), ψ̄ the hull's heading averaged over the last tail beat (the recoil's
  wobble removed from the reference);
- time to the turn: the first t with |Δψ| ≥ |Δψ_ref| (the commanded change), minus t₀;
- peak yaw rate: max |r| and max |r̄| (r̄ over one beat: the turn rate without the recoil's 1 Hz swing);
- radius: of the circle fitted to the path (x, y) from t₀ to the end of the turn by linear least squares
  (Kåsa 1976: x² + y² + D x + E y + F = 0 minimises the algebraic distance; exact for points on a circle).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from biouuv.components import backend as xp

from .window import RunningWindow

FloatArray = NDArray[np.float64]


class Circle(NamedTuple):
    """Centre (x, y) [m] and radius [m]."""

    x: float
    y: float
    radius: float


class CircleFit:
    """Running sums for the Kåsa fit, so points can be added one at a time (coordinates relative to the first
    point, for conditioning).

    Fixed-size state (``origin``, the normal equations, ``count``) and branches through ``backend.choose``, so the
    native ``TurnMonitor`` traces it; the normal equations (a sum of outer products: positive semi-definite) are
    solved by the written-out Cholesky (``backend.solve_spd``): the same operations in both FMU flavours.
    """

    def __init__(self) -> None:
        self.origin = np.zeros(2)
        self.normal = np.zeros((3, 3))
        self.rhs = np.zeros(3)
        self.count = 0.0

    def add(self, x: float, y: float) -> None:
        self.origin = xp.choose(self.count == 0.0, lambda: xp.array([x, y]), lambda: self.origin)
        dx, dy = x - self.origin[0], y - self.origin[1]
        row = xp.array([dx, dy, 1.0])
        self.normal = self.normal + np.outer(row, row)
        self.rhs = self.rhs - (dx * dx + dy * dy) * row
        self.count = self.count + 1.0

    def circle(self) -> Circle:
        """The fitted circle (radius NaN with fewer than 3 points or collinear points)."""
        nan = Circle(math.nan, math.nan, math.nan)
        return xp.choose(self.count >= 3.0, self._fitted, lambda: nan)

    def _fitted(self) -> Circle:
        solution = xp.solve_spd(self.normal, self.rhs)
        if solution is None:  # numbers: not positive definite (collinear points)
            return Circle(math.nan, math.nan, math.nan)
        d, e, f = solution
        cx, cy = -0.5 * d, -0.5 * e
        r2 = cx * cx + cy * cy - f
        radius = xp.choose(r2 > 0.0, lambda: xp.sqrt(r2), lambda: math.nan)
        return Circle(xp.scalar(cx + self.origin[0]), xp.scalar(cy + self.origin[1]), radius)


def fit_circle(x: ArrayLike, y: ArrayLike) -> Circle:
    """Kåsa fit of a whole path."""
    fit = CircleFit()
    for xi, yi in zip(np.asarray(x, dtype=float).tolist(), np.asarray(y, dtype=float).tolist(), strict=True):
        fit.add(xi, yi)
    return fit.circle()


class TurnState(NamedTuple):
    """What :class:`TurnMeter` reports (NaN before the command steps; the turn's values freeze at its end)."""

    started: float  # t₀ [s]
    heading_change: float  # Δψ [rad]
    time: float  # time since t₀ until the turn is reached [s]
    reached: float  # 1.0 once reached, else 0.0
    peak_rate: float  # max |r| [rad/s]
    peak_mean_rate: float  # max |r̄| [rad/s]
    radius: float  # [m]


def _larger(a: float, b: float) -> float:
    """max(a, b) (fmax when traced)."""
    return max(a, b) if not xp.is_symbolic(a, b) else xp.maximum(a, b)[()]


class TurnMeter:
    """Measures the first turn after a step of the heading command (module docstring); ``window`` is the beat.

    Fixed-size state of numbers (flags 0/1: ``has_reference``, ``started``, ``reached``; the quantities 0 until
    the command steps, reported as NaN by :meth:`state`) and branches through ``backend.choose``, so the native
    ``TurnMonitor`` traces it. The beat mean at the command's step is the one of the samples before it
    (``last_mean``, the window's mean after the previous sample).
    """

    def __init__(self, window: float = 1.0) -> None:
        self.means = RunningWindow(window, 2)
        self.last_mean = np.zeros(2)
        self.reference = 0.0
        self.has_reference = self.started = self.reached = 0.0
        self.start = self.change = self.target = self.psi0 = self.elapsed = 0.0
        self.peak = self.peak_mean = 0.0
        self.fit = CircleFit()

    def add(self, t: float, h: float, psi: float, r: float, x: float, y: float, psi_ref: float) -> TurnState:
        """Take the state of communication point t (h: the step that follows it)."""
        begins = self.has_reference * (1.0 - self.started) * (psi_ref != self.reference)
        self.reference = xp.choose(self.has_reference, lambda: self.reference, lambda: psi_ref)
        self.has_reference = 1.0
        self.start, self.target, self.psi0, self.peak, self.peak_mean, self.started = xp.choose(
            begins,
            lambda: (t, psi_ref - self.reference, xp.scalar(self.last_mean[0]), 0.0, 0.0, 1.0),
            lambda: (self.start, self.target, self.psi0, self.peak, self.peak_mean, self.started),
        )
        self.means.add(xp.array([psi, r]), h)
        mean = self.means.mean()
        self.last_mean = mean
        fit = self.fit
        current = (self.change, self.elapsed, self.peak, self.peak_mean, self.reached, fit.origin, fit.normal)
        current = (*current, fit.rhs, fit.count)

        def measured() -> tuple:
            change = psi - self.psi0
            saved = (fit.origin, fit.normal, fit.rhs, fit.count)
            fit.add(x, y)
            added = (fit.origin, fit.normal, fit.rhs, fit.count)
            fit.origin, fit.normal, fit.rhs, fit.count = saved
            reached = xp.choose(abs(change) >= abs(self.target), lambda: 1.0, lambda: 0.0)
            peaks = (_larger(self.peak, abs(r)), _larger(self.peak_mean, abs(xp.scalar(mean[1]))))
            return (change, t - self.start, *peaks, reached, *added)

        (self.change, self.elapsed, self.peak, self.peak_mean, self.reached, *added) = xp.choose(
            self.started * (1.0 - self.reached), measured, lambda: current
        )
        fit.origin, fit.normal, fit.rhs, fit.count = added
        return self.state()

    def state(self) -> TurnState:
        """The measurements, NaN before the command steps (numbers; traced, the caller maps ``started``)."""
        radius = self.fit.circle().radius
        values = (self.start, self.change, self.elapsed, self.reached, self.peak, self.peak_mean, radius)
        if not xp.is_symbolic(*values, self.started) and not self.started:
            values = (math.nan, math.nan, math.nan, 0.0, math.nan, math.nan, math.nan)
        return TurnState(*values)
