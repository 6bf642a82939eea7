"""Step-response metrics: overshoot and settling time of a step to ``reference``, from the window's start.

Both are :class:`biouuv.step_response.StepResponse`, the code the NRL design tools call with their own
window (``components/nrl/report.py``): the checks measure from the first sample of their window.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from biouuv.checks.base import Metric, register_metric
from biouuv.step_response import StepResponse


class _StepMetric(Metric):
    def __init__(self, spec):
        super().__init__(spec)
        self.response = StepResponse(spec.tolerance or 0.0, spec.initial)

    def accumulate(self, t: np.ndarray, value: np.ndarray, reference: np.ndarray, denominator: np.ndarray) -> None:
        self.response.add(t, value, reference)


@register_metric
class Overshoot(_StepMetric):
    name = "overshoot"
    summary = "step response overshoot past `reference`, relative to the step size, ≤ limit"
    requires: ClassVar[dict[str, str]] = {"reference": " (the step's target)"}

    def value(self) -> float:
        return self.response.overshoot()


@register_metric
class SettlingTime(_StepMetric):
    name = "settling_time"
    summary = "time after which |signal − reference| stays within `tolerance` ≤ limit"
    requires: ClassVar[dict[str, str]] = {"reference": " (the step's target)", "tolerance": " (the settling band)"}

    def value(self) -> float:
        return self.response.settling_time()
