"""``mean_power`` (biouuv/checks/mean_power.py), the worked example of README "Extending biouuv": the average
power mean(y²) of a recorded signal, against closed forms."""

from __future__ import annotations

import numpy as np
import pytest

from biouuv.checks import start_check
from biouuv.scenario import CheckSpec


def _mean_power(t, y, limit=1.0, **window):
    check = start_check(CheckSpec(name="p", signal="s.y", metric="mean_power", limit=limit, line=1, **window))
    half = len(t) // 2  # two blocks, as the recorder hands them over
    for part in (slice(0, half), slice(half, None)):
        check.add_block(t[part], y[part], np.zeros(len(t[part])), np.ones(len(t[part])))
    return check.result()


def test_a_sine_over_whole_periods_has_half_its_amplitude_squared():
    t = np.arange(0.0, 4.0, 1e-3)  # four periods of 1 s, 1000 samples each
    result = _mean_power(t, 3.0 * np.sin(2 * np.pi * t), limit=4.5)
    assert result.value == pytest.approx(4.5, rel=1e-12)
    assert result.passed  # 4.5 ≤ 4.5


def test_a_constant_has_its_square_and_the_window_counts():
    t = np.linspace(0.0, 2.0, 201)
    y = np.where(t < 1.0, 10.0, -2.0)
    assert _mean_power(t, y, after=1.0).value == pytest.approx(4.0, rel=1e-15)
    assert not _mean_power(t, y, limit=3.99, after=1.0).passed
