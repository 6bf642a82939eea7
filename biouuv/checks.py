"""Checks: a scenario's pass/fail assertions on recorded signals, evaluated while the run streams.

Each check sees every recorded sample (t, signal, and reference/denominator when it has one) inside its
window ``after ≤ t ≤ before`` and keeps only running statistics, so memory does not grow with run length.
The metrics are listed in :data:`biouuv.scenario.CHECK_METRICS`:

- ``max_abs_error`` / ``mean_abs_error`` / ``rms_error``: on e = signal − reference (reference a constant
  or another recorded signal; 0 when absent);
- ``max_abs`` / ``mean_abs`` / ``min`` / ``max`` / ``mean_between``: on the signal itself;
- ``final``: |signal at the last sample − final| ≤ tolerance;
- ``ratio_between``: mean(signal) / mean(denominator) within [lo, hi];
- ``overshoot``: for a step from the signal's value at the window start (or ``initial``) to ``reference``,
  max excursion beyond the target divided by |target − initial| ≤ limit;
- ``settling_time``: time (from the window start) after which |signal − reference| stays ≤ tolerance;
  infinite if it never settles.

The last two are :class:`biouuv.step_response.StepResponse`, the same code the NRL design tools use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from biouuv.scenario import CheckSpec
from biouuv.step_response import StepResponse


@dataclass
class CheckResult:
    name: str
    metric: str
    passed: bool
    value: float | None
    limit: float | list[float]
    required: bool
    signal: str
    description: str = ""
    samples: int = 0

    def as_dict(self) -> dict:
        value = self.value
        if value is not None and not math.isfinite(value):
            value = None if math.isnan(value) else (1e308 if value > 0 else -1e308)
        return {
            "name": self.name,
            "metric": self.metric,
            "passed": self.passed,
            "value": value,
            "limit": self.limit,
            "required": self.required,
            "signal": self.signal,
            "description": self.description,
            "samples": self.samples,
        }


class CheckAccumulator:
    """Running statistics of one check, fed block by block (see the module docstring)."""

    def __init__(self, spec: CheckSpec):
        self.spec = spec
        self.count = 0
        self.max_abs = 0.0
        self.sum_abs = 0.0
        self.sum_sq = 0.0
        self.sum = 0.0
        self.sum_den = 0.0
        self.min = math.inf
        self.max = -math.inf
        self.last = math.nan
        self.step_response = (
            StepResponse(spec.tolerance or 0.0, spec.initial) if spec.metric in ("overshoot", "settling_time") else None
        )
        self.nan_seen = False

    def add_block(self, t: np.ndarray, value: np.ndarray, reference: np.ndarray, denominator: np.ndarray) -> None:
        """Feed recorded samples; only those inside the window ``after ≤ t ≤ before`` count (huge values
        overflow to inf quietly: the check then fails on its value, with no warning printed)."""
        with np.errstate(over="ignore", invalid="ignore"):
            self._add_block(t, value, reference, denominator)

    def _add_block(self, t: np.ndarray, value: np.ndarray, reference: np.ndarray, denominator: np.ndarray) -> None:
        spec = self.spec
        mask = np.ones(t.shape, dtype=bool)
        if spec.after is not None:
            mask &= t >= spec.after - 1e-12
        if spec.before is not None:
            mask &= t <= spec.before + 1e-12
        if not mask.any():
            return
        t, value, reference, denominator = t[mask], value[mask], reference[mask], denominator[mask]
        if not (np.isfinite(value).all() and np.isfinite(reference).all()):
            self.nan_seen = True
            return
        self.count += len(t)
        e = value - reference
        a = np.abs(e)
        self.max_abs = max(self.max_abs, float(a.max()))
        self.sum_abs += float(a.sum())
        self.sum_sq += float(e @ e)
        self.sum += float(value.sum())
        self.sum_den += float(denominator.sum())
        self.min = min(self.min, float(value.min()))
        self.max = max(self.max, float(value.max()))
        self.last = float(value[-1])
        if self.step_response is not None:
            self.step_response.add(t, value, reference)

    def result(self) -> CheckResult:
        spec = self.spec
        metric, limit = spec.metric, spec.limit
        value: float | None
        if self.count == 0 or self.nan_seen:
            value = math.nan
            passed = False
        elif metric in ("max_abs_error", "max_abs"):
            value = self.max_abs
            passed = value <= limit
        elif metric in ("mean_abs_error", "mean_abs"):
            value = self.sum_abs / self.count
            passed = value <= limit
        elif metric == "rms_error":
            value = math.sqrt(self.sum_sq / self.count)
            passed = value <= limit
        elif metric == "final":
            value = self.last
            passed = abs(self.last - limit) <= (spec.tolerance or 0.0)
        elif metric == "min":
            value = self.min
            passed = value >= limit
        elif metric == "max":
            value = self.max
            passed = value <= limit
        elif metric == "mean_between":
            value = self.sum / self.count
            passed = limit[0] <= value <= limit[1]
        elif metric == "ratio_between":
            value = (self.sum / self.sum_den) if self.sum_den else math.nan
            passed = limit[0] <= value <= limit[1] if math.isfinite(value) else False
        elif metric == "overshoot":
            value = self.step_response.overshoot()  # type: ignore[union-attr]
            passed = value <= limit
        elif metric == "settling_time":
            value = self.step_response.settling_time()  # type: ignore[union-attr]
            passed = value <= limit
        else:  # pragma: no cover - the loader rejects unknown metrics
            raise ValueError(metric)
        return CheckResult(
            name=spec.name,
            metric=metric,
            passed=bool(passed),
            value=value,
            limit=list(limit) if isinstance(limit, tuple) else limit,
            required=spec.required,
            signal=spec.signal,
            description=spec.description,
            samples=self.count,
        )
