"""Metrics of the signal's mean: within a band, or as a ratio to another signal's mean."""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from biouuv.checks.base import BetweenMetric, register_metric


@register_metric
class MeanBetween(BetweenMetric):
    name = "mean_between"
    summary = "lo ≤ mean(signal) ≤ hi"

    total = 0.0  # Σ signal

    def accumulate(self, t: np.ndarray, value: np.ndarray, reference: np.ndarray, denominator: np.ndarray) -> None:
        self.total += float(value.sum())

    def value(self) -> float:
        return self.total / self.count


@register_metric
class RatioBetween(BetweenMetric):
    name = "ratio_between"
    summary = "lo ≤ mean(signal) / mean(denominator) ≤ hi"
    requires: ClassVar[dict[str, str]] = {"denominator": " signal"}

    total = 0.0  # Σ signal
    total_den = 0.0  # Σ denominator

    def accumulate(self, t: np.ndarray, value: np.ndarray, reference: np.ndarray, denominator: np.ndarray) -> None:
        self.total += float(value.sum())
        self.total_den += float(denominator.sum())

    def value(self) -> float:
        return (self.total / self.total_den) if self.total_den else math.nan
