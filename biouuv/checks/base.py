"""What a check metric is, the registry of metrics, and a check's result.

A metric is one subclass of :class:`Metric`, registered with :func:`register_metric` in a module of this
package (every module here is imported when the package is). It declares the scenario key that names it
(:attr:`~Metric.name`), what its limit is (a number, or ``[lo, hi]``), which other keys it needs, and
keeps running statistics of the samples it is given (:meth:`~Metric.accumulate`), so memory does not grow
with the run's length. Numeric statistics are class attributes holding their start value (``total = 0.0``):
``self.total += …`` then gives each check its own. :meth:`Metric.add_block` does what is common to every
metric: the window ``after ≤ t ≤ before``, the sample count, and failing the check on any NaN/Inf of the
signal or its reference. The scenario loader reads the metric keys and their requirements from :data:`METRICS`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from biouuv.registry import Registry

if TYPE_CHECKING:
    from biouuv.scenario import CheckSpec

#: every registered metric by its scenario key (filled when the modules of this package are imported)
METRICS = Registry("metric")


@dataclass
class CheckResult:
    """A check's verdict (the ``checks`` entries of ``summary.json``)."""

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


class Metric:
    """One check of a run: the statistics of one metric over its window (see the module docstring).

    Subclasses set :attr:`name`, :attr:`summary`, :attr:`limit_kind` and :attr:`requires`, and implement
    :meth:`accumulate` and :meth:`value`; :meth:`passes` compares with the limit (default: value ≤ limit).
    """

    #: the scenario key (``{name: ..., signal: ..., <name>: LIMIT}``)
    name: ClassVar[str] = ""
    #: when the check passes, in one line (the README table, the loader's list of metrics)
    summary: ClassVar[str] = ""
    #: "number" (a limit) or "pair" (``[lo, hi]``)
    limit_kind: ClassVar[str] = "number"
    #: keys a check of this metric must give → what the error message adds after the key's name
    requires: ClassVar[dict[str, str]] = {}

    def __init__(self, spec: CheckSpec):
        self.spec = spec
        self.count = 0
        self.nan_seen = False

    def add_block(self, t: np.ndarray, value: np.ndarray, reference: np.ndarray, denominator: np.ndarray) -> None:
        """Feed recorded samples; only those inside the window ``after ≤ t ≤ before`` count (huge values
        overflow to inf quietly: the check then fails on its value, with no warning printed)."""
        spec = self.spec
        mask = np.ones(t.shape, dtype=bool)
        if spec.after is not None:
            mask &= t >= spec.after - 1e-12
        if spec.before is not None:
            mask &= t <= spec.before + 1e-12
        if not mask.any():
            return
        t, value, reference, denominator = t[mask], value[mask], reference[mask], denominator[mask]
        with np.errstate(over="ignore", invalid="ignore"):
            if not (np.isfinite(value).all() and np.isfinite(reference).all()):
                self.nan_seen = True
                return
            self.count += len(t)
            self.accumulate(t, value, reference, denominator)

    def accumulate(self, t: np.ndarray, value: np.ndarray, reference: np.ndarray, denominator: np.ndarray) -> None:
        """Take in finite samples of the window (time order; ``reference`` is 0 and ``denominator`` 1 when the
        check names none)."""
        raise NotImplementedError

    def value(self) -> float:
        """The metric's value over every sample taken in (called only when there was at least one)."""
        raise NotImplementedError

    def passes(self, value: float) -> bool:
        return value <= self.spec.limit

    def result(self) -> CheckResult:
        spec = self.spec
        if self.count == 0 or self.nan_seen:
            value, passed = math.nan, False
        else:
            value = self.value()
            passed = self.passes(value)
        limit = spec.limit
        return CheckResult(
            name=spec.name,
            metric=spec.metric,
            passed=bool(passed),
            value=value,
            limit=list(limit) if isinstance(limit, tuple) else limit,
            required=spec.required,
            signal=spec.signal,
            description=spec.description,
            samples=self.count,
        )


class BetweenMetric(Metric):
    """A metric whose limit is ``[lo, hi]``: passes when lo ≤ value ≤ hi (a NaN value fails)."""

    limit_kind = "pair"

    def passes(self, value: float) -> bool:
        lo, hi = self.spec.limit
        return lo <= value <= hi


#: class decorator: make a :class:`Metric` subclass available under its :attr:`~Metric.name`
register_metric = METRICS.register


def start_check(spec: Any) -> Metric:
    """A fresh accumulator for the check ``spec`` (a :class:`biouuv.scenario.CheckSpec`)."""
    return METRICS[spec.metric](spec)
