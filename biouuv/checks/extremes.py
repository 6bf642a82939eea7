"""Metrics of the signal's extremes and of its last sample."""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from biouuv.checks.base import Metric, register_metric


@register_metric
class Minimum(Metric):
    name = "min"
    summary = "min(signal) ≥ limit"

    smallest = math.inf

    def accumulate(self, t: np.ndarray, value: np.ndarray, reference: np.ndarray, denominator: np.ndarray) -> None:
        self.smallest = min(self.smallest, float(value.min()))

    def value(self) -> float:
        return self.smallest

    def passes(self, value: float) -> bool:
        return value >= self.spec.limit


@register_metric
class Maximum(Metric):
    name = "max"
    summary = "max(signal) ≤ limit"

    largest = -math.inf

    def accumulate(self, t: np.ndarray, value: np.ndarray, reference: np.ndarray, denominator: np.ndarray) -> None:
        self.largest = max(self.largest, float(value.max()))

    def value(self) -> float:
        return self.largest


@register_metric
class Final(Metric):
    name = "final"
    summary = "|signal(end) − final| ≤ tolerance"
    requires: ClassVar[dict[str, str]] = {"tolerance": ""}

    last = math.nan

    def accumulate(self, t: np.ndarray, value: np.ndarray, reference: np.ndarray, denominator: np.ndarray) -> None:
        self.last = float(value[-1])

    def value(self) -> float:
        return self.last

    def passes(self, value: float) -> bool:
        return abs(value - self.spec.limit) <= (self.spec.tolerance or 0.0)
