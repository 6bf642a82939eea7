"""Check metrics (biouuv.checks) on synthetic samples: each streamed value against the same quantity computed
at once with numpy (a second method), the window, NaN handling, block boundaries; the loader's schema read
from the registry."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from biouuv.checks import METRICS, start_check
from biouuv.scenario import CheckSpec, ScenarioError, load_scenario

RNG = np.random.default_rng(7)
T = np.linspace(0.0, 10.0, 1001)
Y = np.sin(T) + 0.1 * RNG.normal(size=T.size)
R = np.cos(T)
D = 2.0 + np.sin(3 * T)


def _spec(metric: str, limit, **keys) -> CheckSpec:
    return CheckSpec(name="c", signal="s.y", metric=metric, limit=limit, line=1, **keys)


def _feed(spec: CheckSpec, t=T, y=Y, r=None, d=None, blocks=None):
    """The metric fed in blocks (reference 0 and denominator 1 when absent, as the master feeds them)."""
    check = start_check(spec)
    r = np.zeros_like(t) if r is None else r
    d = np.ones_like(t) if d is None else d
    blocks = blocks or (0, t.size // 7, t.size // 2, t.size)
    for a, b in itertools.pairwise(blocks):
        check.add_block(t[a:b], y[a:b], r[a:b], d[a:b])
    return check.result()


@pytest.mark.parametrize(
    ("metric", "keys", "expected"),
    [
        ("max_abs_error", {"reference": "s.r"}, lambda y, r, d: np.max(np.abs(y - r))),
        ("mean_abs_error", {"reference": "s.r"}, lambda y, r, d: np.mean(np.abs(y - r))),
        ("rms_error", {"reference": "s.r"}, lambda y, r, d: np.sqrt(np.mean((y - r) ** 2))),
        ("max_abs", {}, lambda y, r, d: np.max(np.abs(y))),
        ("mean_abs", {}, lambda y, r, d: np.mean(np.abs(y))),
        ("min", {}, lambda y, r, d: np.min(y)),
        ("max", {}, lambda y, r, d: np.max(y)),
        ("final", {"tolerance": 0.1}, lambda y, r, d: y[-1]),
        ("mean_between", {}, lambda y, r, d: np.mean(y)),
        ("ratio_between", {"denominator": "s.d"}, lambda y, r, d: np.mean(y) / np.mean(d)),
        ("mean_power", {}, lambda y, r, d: np.mean(y**2)),
    ],
)
def test_each_metric_streams_what_numpy_computes_at_once(metric, keys, expected):
    r = R if "reference" in keys else None
    d = D if "denominator" in keys else None
    limit = [-1e9, 1e9] if METRICS[metric].limit_kind == "pair" else 0.0
    result = _feed(_spec(metric, limit, **keys), r=r, d=d)
    want = expected(Y, np.zeros_like(T) if r is None else r, d)
    assert result.value == pytest.approx(want, rel=1e-12, abs=1e-15)
    assert result.samples == T.size


def test_the_window_bounds_the_samples_both_ends_included():
    spec = _spec("max", 0.0, after=2.0, before=5.0)
    inside = (T >= 2.0 - 1e-12) & (T <= 5.0 + 1e-12)
    result = _feed(spec)
    assert result.samples == inside.sum() == 301
    assert result.value == np.max(Y[inside])


def test_limits_are_compared_in_the_metric_s_sense():
    assert _feed(_spec("max", float(np.max(Y)))).passed  # max ≤ limit, equality passes
    assert not _feed(_spec("max", float(np.max(Y)) - 1e-9)).passed
    assert _feed(_spec("min", float(np.min(Y)))).passed  # min ≥ limit
    assert not _feed(_spec("min", float(np.min(Y)) + 1e-9)).passed
    final = float(Y[-1])
    assert _feed(_spec("final", final + 0.05, tolerance=0.05 + 1e-12)).passed
    assert not _feed(_spec("final", final + 0.05, tolerance=0.04)).passed
    mean = float(np.mean(Y))
    assert _feed(_spec("mean_between", (mean - 1e-6, mean + 1e-6))).passed
    assert not _feed(_spec("mean_between", (mean + 1e-6, mean + 1.0))).passed


def test_a_nan_in_the_window_fails_the_check_and_one_outside_does_not():
    y = Y.copy()
    y[700] = math.nan
    inside = _feed(_spec("max_abs", 10.0), y=y)
    assert not inside.passed and math.isnan(inside.value) and inside.as_dict()["value"] is None
    outside = _feed(_spec("max_abs", 10.0, before=6.0), y=y)
    assert outside.passed and outside.value == np.max(np.abs(Y[T <= 6.0 + 1e-12]))


def test_an_empty_window_fails():
    result = _feed(_spec("max_abs", 10.0, after=20.0))
    assert not result.passed and result.samples == 0 and math.isnan(result.value)


def test_a_zero_denominator_fails_the_ratio():
    result = _feed(_spec("ratio_between", [-1.0, 1.0], denominator="s.d"), d=np.zeros_like(T))
    assert math.isnan(result.value) and not result.passed


def test_block_boundaries_do_not_change_the_value():
    """One block or many: the same samples give the same value (to round-off of the partial sums)."""
    for metric, keys in (("rms_error", {}), ("mean_abs", {}), ("settling_time", {"reference": 1.0, "tolerance": 0.5})):
        spec = _spec(metric, 1.0, **keys)
        r = np.ones_like(T) if "reference" in keys else None
        whole = _feed(spec, r=r, blocks=(0, T.size)).value
        split = _feed(spec, r=r, blocks=(0, 1, 2, 333, 334, 1000, 1001)).value
        assert split == pytest.approx(whole, rel=1e-14)


def test_step_metrics_measure_from_the_window_start():
    """y = 1 − e^(−t/τ) from 1 s: settling to 2 % is τ ln 50 after the window's first sample (one sample
    step of quantisation), overshoot 0."""
    tau, t = 0.5, np.linspace(0.0, 10.0, 10001)
    y = np.where(t < 1.0, 0.0, 1.0 - np.exp(-(t - 1.0) / tau))
    result = _feed(_spec("settling_time", 10.0, reference=1.0, tolerance=0.02, after=1.0), t=t, y=y, r=np.ones_like(t))
    assert result.value == pytest.approx(tau * math.log(50), abs=1e-3)
    overshoot = _feed(_spec("overshoot", 0.1, reference=1.0, after=1.0), t=t, y=y, r=np.ones_like(t))
    assert overshoot.value == 0.0 and overshoot.passed


def _load(tmp_path, check: str):
    path = tmp_path / "c.yaml"
    path.write_text(
        "name: c\nexperiment: {stop: 1, step: 0.1}\ncomponents: {s: {fmu: X}}\n"
        f"checks:\n  - {{name: c, signal: s.y, {check}}}\n"
    )
    return load_scenario(path)


def test_the_loader_reads_metric_keys_and_their_requirements_from_the_registry(tmp_path):
    assert _load(tmp_path, "mean_power: 2.0").checks[0].metric == "mean_power"
    assert _load(tmp_path, "ratio_between: [0.5, 2], denominator: s.d").checks[0].limit == (0.5, 2.0)
    for check, message in (
        ("settling_time: 1.0, reference: 1.0", "'settling_time' needs a 'tolerance' (the settling band)"),
        ("overshoot: 0.1", "'overshoot' needs a 'reference' (the step's target)"),
        ("final: 1.0", "'final' needs a 'tolerance'"),
        ("ratio_between: [0, 1]", "'ratio_between' needs a 'denominator' signal"),
        ("mean_between: 1.0", "expected a list of two numbers [lo, hi]"),
        ("max: 1, min: 0", "a check names exactly one metric, found ['min', 'max']"),
    ):
        with pytest.raises(ScenarioError, match=message.replace("[", r"\[").replace("(", r"\(").replace(")", r"\)")):
            _load(tmp_path, check)
    with pytest.raises(ScenarioError) as error:
        _load(tmp_path, "maximum: 1")
    assert "unknown key 'maximum'" in str(error.value) and "mean_power" in str(error.value)


def test_every_registered_metric_says_what_it_checks():
    assert len(METRICS) >= 13
    for name, metric in METRICS.items():
        assert metric.name == name and metric.summary and metric.limit_kind in ("number", "pair")
