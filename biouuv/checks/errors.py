"""Metrics of the error e = signal − reference (reference: a constant or a recorded signal; 0 when absent)."""

from __future__ import annotations

import math

import numpy as np

from biouuv.checks.base import Metric, register_metric


class _Largest(Metric):
    """max |signal − reference| (the reference is 0 when the check names none)."""

    largest = 0.0  # max |signal − reference| so far

    def accumulate(self, t: np.ndarray, value: np.ndarray, reference: np.ndarray, denominator: np.ndarray) -> None:
        self.largest = max(self.largest, float(np.abs(value - reference).max()))

    def value(self) -> float:
        return self.largest


class _MeanAbsolute(Metric):
    """mean |signal − reference|."""

    total = 0.0  # Σ |signal − reference|

    def accumulate(self, t: np.ndarray, value: np.ndarray, reference: np.ndarray, denominator: np.ndarray) -> None:
        self.total += float(np.abs(value - reference).sum())

    def value(self) -> float:
        return self.total / self.count


@register_metric
class MaxAbsError(_Largest):
    name = "max_abs_error"
    summary = "max |signal − reference| ≤ limit"


@register_metric
class MeanAbsError(_MeanAbsolute):
    name = "mean_abs_error"
    summary = "mean |signal − reference| ≤ limit"


@register_metric
class RmsError(Metric):
    name = "rms_error"
    summary = "root-mean-square of (signal − reference) ≤ limit"

    sum_sq = 0.0  # Σ (signal − reference)²

    def accumulate(self, t: np.ndarray, value: np.ndarray, reference: np.ndarray, denominator: np.ndarray) -> None:
        e = value - reference
        self.sum_sq += float(e @ e)

    def value(self) -> float:
        return math.sqrt(self.sum_sq / self.count)


@register_metric
class MaxAbs(_Largest):
    name = "max_abs"
    summary = "max |signal| ≤ limit"


@register_metric
class MeanAbs(_MeanAbsolute):
    name = "mean_abs"
    summary = "mean |signal| ≤ limit"
