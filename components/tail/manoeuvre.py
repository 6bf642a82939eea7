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

from .window import RunningWindow

FloatArray = NDArray[np.float64]


class Circle(NamedTuple):
    """Centre (x, y) [m] and radius [m]."""

    x: float
    y: float
    radius: float


class CircleFit:
    """Running sums for the Kåsa fit, so points can be added one at a time (coordinates relative to the first
    point, for conditioning)."""

    def __init__(self) -> None:
        self.origin: tuple[float, float] | None = None
        self.normal = np.zeros((3, 3))
        self.rhs = np.zeros(3)
        self.count = 0

    def add(self, x: float, y: float) -> None:
        if self.origin is None:
            self.origin = (x, y)
        dx, dy = x - self.origin[0], y - self.origin[1]
        row = np.array([dx, dy, 1.0])
        self.normal += np.outer(row, row)
        self.rhs -= (dx * dx + dy * dy) * row
        self.count += 1

    def circle(self) -> Circle:
        """The fitted circle (radius NaN with fewer than 3 points or collinear points)."""
        if self.count < 3 or self.origin is None:
            return Circle(math.nan, math.nan, math.nan)
        try:
            d, e, f = np.linalg.solve(self.normal, self.rhs)
        except np.linalg.LinAlgError:
            return Circle(math.nan, math.nan, math.nan)
        cx, cy = -0.5 * d, -0.5 * e
        r2 = cx * cx + cy * cy - f
        radius = math.sqrt(r2) if r2 > 0.0 else math.nan
        return Circle(float(cx + self.origin[0]), float(cy + self.origin[1]), radius)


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
    reached: bool
    peak_rate: float  # max |r| [rad/s]
    peak_mean_rate: float  # max |r̄| [rad/s]
    radius: float  # [m]


class TurnMeter:
    """Measures the first turn after a step of the heading command (module docstring); ``window`` is the beat."""

    def __init__(self, window: float = 1.0) -> None:
        self.means = RunningWindow(window, 2)
        self.reference: float | None = None
        self.start = self.change = self.target = math.nan
        self.psi0 = math.nan
        self.elapsed = math.nan
        self.reached = False
        self.peak = self.peak_mean = math.nan
        self.fit = CircleFit()

    def add(self, t: float, h: float, psi: float, r: float, x: float, y: float, psi_ref: float) -> TurnState:
        """Take the state of communication point t (h: the step that follows it)."""
        if self.reference is None:
            self.reference = psi_ref
        elif math.isnan(self.start) and psi_ref != self.reference:
            self.start, self.target = t, psi_ref - self.reference
            self.psi0 = float(self.means.mean()[0])
            self.peak = self.peak_mean = 0.0
        self.means.add(np.array([psi, r]), h)
        if not math.isnan(self.start) and not self.reached:
            self.change = psi - self.psi0
            self.elapsed = t - self.start
            self.peak = max(self.peak, abs(r))
            self.peak_mean = max(self.peak_mean, abs(float(self.means.mean()[1])))
            self.fit.add(x, y)
            self.reached = abs(self.change) >= abs(self.target)
        return self.state()

    def state(self) -> TurnState:
        return TurnState(
            self.start, self.change, self.elapsed, self.reached, self.peak, self.peak_mean, self.fit.circle().radius
        )
