"""The running window of the tail FMUs' period means and amplitudes, against a brute-force window."""

from __future__ import annotations

import numpy as np

from biouuv.components.tail.window import RunningWindow


def test_running_mean_and_peak_match_brute_force():
    rng = np.random.default_rng(3)
    data = rng.normal(size=(700, 3))
    window = RunningWindow(duration=0.1, width=3)  # 100 samples at h = 1 ms
    for k, row in enumerate(data):
        window.add(row, 1e-3)
        held = data[max(0, k - 99) : k + 1]
        assert np.allclose(window.mean(), held.mean(axis=0), rtol=0, atol=1e-12)
        assert np.array_equal(window.amplitude(), np.abs(held).max(axis=0))


def test_period_mean_of_a_sinusoid():
    window = RunningWindow(duration=1.0, width=1)
    h = 1e-3
    for k in range(2500):
        t = k * h
        window.add(np.array([3.0 + 2.0 * np.sin(2 * np.pi * t)]), h)
    assert abs(window.mean()[0] - 3.0) < 1e-9
    assert abs(window.amplitude()[0] - 5.0) < 1e-5
