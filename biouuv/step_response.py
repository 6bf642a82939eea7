"""Step-response metrics: overshoot and settling time, computed once for the scenario checks and the tools.

For a response y(t) to a step from ``initial`` to the target r(t) (a constant, or a recorded reference signal),
over the samples t_0 … t_N of a window:

- **overshoot** = max(0, maxₖ dₖ (yₖ − rₖ)) / |r_N − initial|, the largest excursion beyond the target in the
  step's direction dₖ = sign(rₖ − initial) (+1 when rₖ = initial), relative to the step size (a fraction;
  ×100 for percent). ``initial`` defaults to y at the window's first sample;
- **settling time** = t_last_outside − t_0, where t_last_outside is the last sample with |yₖ − rₖ| > band:
  0 when no sample is outside the band, infinite when the last sample still is.

:class:`StepResponse` accumulates these block by block (the scenario checks see a run in blocks, with
constant memory); :func:`step_metrics` is the one-shot form for arrays (the NRL design tools). Both give the
same numbers for the same samples however they are split into blocks.
"""

from __future__ import annotations

import math

import numpy as np


class StepResponse:
    """Running overshoot and settling time of one step response (see the module docstring)."""

    def __init__(self, band: float, initial: float | None = None):
        self.band = band
        self.initial = initial
        self.t_first = math.nan
        self.t_last = math.nan
        self.last_target = math.nan
        self.last_outside = math.nan
        self.peak_beyond = 0.0

    def add(self, t: np.ndarray, y: np.ndarray, target: np.ndarray | float) -> None:
        """Feed samples in time order (``target`` an array of the same length, or a constant)."""
        t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
        if t.size == 0:
            return
        target = np.broadcast_to(np.asarray(target, dtype=float), t.shape)
        if math.isnan(self.t_first):
            self.t_first = float(t[0])
            if self.initial is None:
                self.initial = float(y[0])
        self.t_last = float(t[-1])
        self.last_target = float(target[-1])
        outside = np.nonzero(np.abs(y - target) > self.band)[0]
        if len(outside):
            self.last_outside = float(t[outside[-1]])
        direction = np.where(target >= self.initial, 1.0, -1.0)
        self.peak_beyond = max(self.peak_beyond, float((direction * (y - target)).max()))

    def overshoot(self) -> float:
        """Excursion beyond the target over the step size (a fraction); inf for a zero step, nan if empty."""
        if math.isnan(self.t_first):
            return math.nan
        size = abs(self.last_target - float(self.initial))  # type: ignore[arg-type]
        return self.peak_beyond / size if size > 0 else math.inf

    def settling_time(self) -> float:
        """Time from the window's first sample to the last one outside the band [s] (0, inf, nan if empty)."""
        if math.isnan(self.t_first):
            return math.nan
        if math.isnan(self.last_outside):
            return 0.0
        if self.last_outside >= self.t_last:
            return math.inf
        return self.last_outside - self.t_first


def step_metrics(
    t: np.ndarray, y: np.ndarray, target: np.ndarray | float, band: float, initial: float | None = None
) -> dict[str, float]:
    """``{"overshoot", "settling_time"}`` of the samples (t, y) against ``target`` (see the module docstring)."""
    response = StepResponse(band, initial)
    response.add(t, y, target)
    return {"overshoot": response.overshoot(), "settling_time": response.settling_time()}
