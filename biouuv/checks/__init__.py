"""Checks: a scenario's pass/fail assertions on recorded signals (the YAML key ``checks:``), evaluated while
the run streams.

Each check sees every recorded sample (t, signal, and reference/denominator when it has one) inside its
window ``after ≤ t ≤ before`` and keeps only running statistics, so memory does not grow with run length.
Each metric is one class in one module of this package, registered in :data:`METRICS`
(:mod:`biouuv.checks.base` says what a metric is):

- :mod:`.errors` — ``max_abs_error`` / ``mean_abs_error`` / ``rms_error`` on e = signal − reference
  (reference a constant or another recorded signal; 0 when absent), and ``max_abs`` / ``mean_abs``;
- :mod:`.extremes` — ``min`` / ``max`` of the signal, ``final``: |signal at the last sample − final| ≤ tolerance;
- :mod:`.means` — ``mean_between`` and ``ratio_between`` (mean(signal) / mean(denominator)) within [lo, hi];
- :mod:`.step` — ``overshoot`` (for a step from the signal's value at the window start, or ``initial``, to
  ``reference``: max excursion beyond the target over |target − initial|) and ``settling_time`` (time from
  the window start after which |signal − reference| stays ≤ tolerance; infinite if it never settles), both
  :class:`biouuv.step_response.StepResponse`, the code the NRL design tools use;
- :mod:`.mean_power` — ``mean_power``: mean(signal²).

A new metric is a new module here with one registered class (README "Extending biouuv").
"""

from __future__ import annotations

from biouuv.checks.base import METRICS, BetweenMetric, CheckResult, Metric, register_metric, start_check

METRICS.discover(__name__, __path__)

__all__ = ["METRICS", "BetweenMetric", "CheckResult", "Metric", "register_metric", "start_check"]
