"""Reference trajectory (REFERENCE A3): documents' amplitudes/phases, exact derivatives, C² ramp."""

from __future__ import annotations

import numpy as np
import pytest

from biouuv.components.tail.trajectory import (
    DEFAULT_TRAJECTORY,
    ReferenceTrajectory,
    smoothstep5,
)
from biouuv.units import DEG

TR = DEFAULT_TRAJECTORY


def test_documents_table():
    assert np.array(TR.amplitudes) / DEG == pytest.approx([7.25, 9.75, 9.13, 9.47])
    assert np.array(TR.phases) / DEG == pytest.approx([0.0, -120.0, -159.1, -267.9])
    assert TR.omega == pytest.approx(2 * np.pi) and TR.ramp_time == 1.0


@pytest.mark.parametrize("t", [0.05, 0.3, 0.5, 0.77, 0.999, 1.2, 2.6])
def test_derivatives_match_finite_differences(t):
    e = 1e-5
    q, qd, qdd = TR(t)
    qp, qdp, _ = TR(t + e)
    qm, qdm, _ = TR(t - e)
    assert np.allclose(qd, (qp - qm) / (2 * e), atol=1e-8)
    assert np.allclose(qdd, (qdp - qdm) / (2 * e), atol=1e-6)
    assert np.allclose(qdd, (qp - 2 * q + qm) / e**2, atol=2e-4)


def test_ramp_is_c2_and_starts_at_rest():
    for t in (0.0, 1.0):  # the ramp's end points
        lo, hi = TR(t - 1e-9), TR(t + 1e-9)
        for a, b in zip(lo, hi, strict=True):
            assert np.allclose(a, b, atol=1e-6)
    q, qd, qdd = TR(0.0)
    assert np.allclose(q, 0) and np.allclose(qd, 0) and np.allclose(qdd, 0)
    q, qd, qdd = TR(-0.5)
    assert np.allclose(q, 0) and np.allclose(qd, 0)
    r, dr, ddr = smoothstep5(np.linspace(0, 1, 11), 1.0)
    assert r[0] == 0 and r[-1] == 1 and np.all(np.diff(r) > 0)
    assert dr[0] == 0 and dr[-1] == 0 and ddr[0] == 0 and ddr[-1] == 0


def test_steady_state_is_the_documents_sinusoid():
    t = np.linspace(1.0, 3.0, 41)
    q, _qd, qdd = TR(t)
    a, ph = np.array(TR.amplitudes), np.array(TR.phases)
    assert np.allclose(q, a * np.sin(2 * np.pi * t[:, None] + ph), atol=1e-15)
    assert np.allclose(qdd, -((2 * np.pi) ** 2) * q, atol=1e-12)
    no_ramp = ReferenceTrajectory(ramp_time=0.0)
    assert np.allclose(no_ramp(0.3)[0], a * np.sin(2 * np.pi * 0.3 + ph))


def test_steady_period_and_shapes():
    t, q, _qd, _qdd = TR.steady_period(8)
    assert t[0] == 1.0 and t[-1] == pytest.approx(1.875) and q.shape == (8, 4)
    assert TR(0.5)[0].shape == (4,)
    with pytest.raises(ValueError):
        TR.steady_period(8, start=0.5)
    with pytest.raises(ValueError):
        ReferenceTrajectory(ramp_time=-1.0)
