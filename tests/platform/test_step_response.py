"""Step-response metrics (biouuv.step_response) against closed forms, and independent of block boundaries."""

from __future__ import annotations

import math

import numpy as np
import pytest

from biouuv.step_response import StepResponse, step_metrics


def test_second_order_overshoot_is_the_closed_form():
    # y = 1 - e^{-ζωt}(cos ω_d t + ζ/√(1-ζ²) sin ω_d t): peak overshoot exp(-ζπ/√(1-ζ²)) at t = π/ω_d
    zeta, wn = 0.3, 2.0
    wd = wn * math.sqrt(1 - zeta**2)
    t = np.linspace(0.0, 20.0, 200001)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))
    m = step_metrics(t, y, 1.0, band=0.02)
    assert m["overshoot"] == pytest.approx(math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2)), rel=1e-8)
    # downwards: the same step mirrored has the same relative overshoot
    assert step_metrics(t, 3.0 - 2.0 * y, 1.0, band=0.04, initial=3.0)["overshoot"] == pytest.approx(m["overshoot"])


def test_first_order_settling_time_is_the_closed_form():
    # y = 1 - e^{-t/τ} leaves the ±b band for the last time at t = τ ln(1/b); no overshoot
    tau, band, h = 2.0, 0.02, 1e-4
    t = np.arange(0.0, 20.0 + h / 2, h)
    m = step_metrics(t, 1 - np.exp(-t / tau), 1.0, band)
    assert m["overshoot"] == 0.0
    assert tau * math.log(1 / band) - h <= m["settling_time"] <= tau * math.log(1 / band)
    # measured from the window's first sample
    late = t >= 5.0
    assert step_metrics(t[late], 1 - np.exp(-t[late] / tau), 1.0, band)["settling_time"] == pytest.approx(
        m["settling_time"] - 5.0, abs=1e-9
    )


def test_unsettled_settled_and_empty():
    t = np.linspace(0, 1, 11)
    assert step_metrics(t, np.zeros(11), 1.0, 0.1)["settling_time"] == math.inf  # never reaches the band
    assert step_metrics(t, np.ones(11), 1.0, 0.1)["settling_time"] == 0.0  # inside from the start
    empty = StepResponse(0.1)
    assert math.isnan(empty.overshoot()) and math.isnan(empty.settling_time())
    assert step_metrics(t, np.ones(11), 1.0, 0.1, initial=1.0)["overshoot"] == math.inf  # a zero step


def test_blocks_give_the_same_numbers_as_one_array():
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(0.01, 0.02, 500))
    y = 1 - np.exp(-t) * np.cos(4 * t) + rng.normal(0, 0.01, t.size)
    reference = np.where(t > 2.0, 1.5, 1.0)  # a reference signal that steps again
    whole = step_metrics(t, y, reference, 0.05)
    streamed = StepResponse(0.05)
    for part in np.array_split(np.arange(t.size), 17):
        streamed.add(t[part], y[part], reference[part])
    assert (streamed.overshoot(), streamed.settling_time()) == (whole["overshoot"], whole["settling_time"])
