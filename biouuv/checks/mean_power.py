"""``mean_power``: the signal's average power, mean(signal²) ≤ limit (e.g. of a control effort).

For a sine of amplitude A over whole periods it is A²/2; for a constant c, c². The worked example of
README "Extending biouuv": a metric is this one file (and its test, ``tests/platform/test_metric_mean_power.py``).
"""

from __future__ import annotations

import numpy as np

from biouuv.checks.base import Metric, register_metric


@register_metric
class MeanPower(Metric):
    name = "mean_power"
    summary = "mean(signal²) ≤ limit (the signal's average power)"

    sum_sq = 0.0  # Σ signal²

    def accumulate(self, t: np.ndarray, value: np.ndarray, reference: np.ndarray, denominator: np.ndarray) -> None:
        self.sum_sq += float(value @ value)

    def value(self) -> float:
        return self.sum_sq / self.count
