"""Pectoral fin force model (REFERENCE B2/B5; paper eq. 4.8)."""

import dataclasses

import numpy as np
import pytest

from biouuv.components.nrl.fins import (
    DEFAULT_HISTORY_CSV,
    FinForceTable,
    PectoralFinPair,
    fin_forces,
    fin_pair_load,
    lift_peak_to_peak,
    mean_lift,
    mean_thrust,
    thrust_peak_to_peak,
)
from biouuv.components.nrl.parameters import NRLParameters

P = NRLParameters()
F = P.fins
PHASES = np.arange(2000) / 2000


def test_fits():
    assert mean_thrust(0.0, F) == pytest.approx(0.06) and mean_thrust(1.0, F) == pytest.approx(0.24)
    assert mean_lift(0.0, F) == pytest.approx(0.1914) and mean_lift(1.0, F) == pytest.approx(0.4656)
    t, lf, lat = fin_forces(0.5, 0.3, F, "mean")
    assert t == pytest.approx(0.5 * mean_thrust(0.5, F)) and lf == pytest.approx(0.5 * mean_lift(0.5, F))
    assert lat == 0.0


@pytest.mark.parametrize("mode", ["mean_sinusoid", "time_history"])
@pytest.mark.parametrize("delta", [0.0, 0.37, 1.0])
def test_stroke_mean_and_peak_to_peak(mode, delta):
    table = FinForceTable() if mode == "time_history" else None
    f = np.array([fin_forces(delta, s, F, mode, table) for s in PHASES])
    tol = 2e-3 if mode == "time_history" else 1e-9  # table: linear in δ between grid rows, 64 phases
    assert 2 * f[:, 0].mean() == pytest.approx(float(mean_thrust(delta, F)), abs=tol)
    assert 2 * f[:, 1].mean() == pytest.approx(float(mean_lift(delta, F)), abs=tol)
    assert f[:, 2].mean() == pytest.approx(0.0, abs=1e-3)
    ptp_tol = 0.02 if mode == "time_history" else 1e-5
    assert 2 * np.ptp(f[:, 0]) == pytest.approx(float(thrust_peak_to_peak(delta, F)), rel=ptp_tol)
    assert 2 * np.ptp(f[:, 1]) == pytest.approx(float(lift_peak_to_peak(delta, F)), rel=ptp_tol)


def test_shipped_table_is_reproducible(tmp_path):
    import importlib.util
    from pathlib import Path

    tool = Path(__file__).resolve().parents[2] / "tools" / "nrl_make_fin_history.py"
    spec = importlib.util.spec_from_file_location("nrl_make_fin_history", tool)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path / "t.csv"
    mod.main(["--out", str(out)])
    assert out.read_bytes() == DEFAULT_HISTORY_CSV.read_bytes()
    assert "SYNTHETIC" in DEFAULT_HISTORY_CSV.read_text().splitlines()[1]


@pytest.mark.parametrize("mode", ["mean", "mean_sinusoid", "time_history"])
@pytest.mark.parametrize("fin_x", [0.0, 0.03])
def test_body_load_eq_4_8_symmetric_flapping(mode, fin_x):
    table = FinForceTable() if mode == "time_history" else None
    p = dataclasses.replace(P, fin_x=fin_x)
    for s in (0.0, 0.13, 0.61):
        tau = fin_pair_load(0.6, 0.6, s, p, mode, table)
        t, lf, _ = fin_forces(0.6, s, F, mode, table)
        assert tau[0] == pytest.approx(2 * t) and tau[2] == pytest.approx(-2 * lf)  # lift up = -z
        assert tau[1] == pytest.approx(0.0, abs=1e-15)  # lateral forces cancel
        assert tau[3] == pytest.approx(0.0, abs=1e-15) and tau[5] == pytest.approx(0.0, abs=1e-15)
        # M = -(x_l f_lz + x_r f_rz) = x_fin · lift: lift ahead of the CB pitches nose up; none at the CB
        assert tau[4] == pytest.approx(fin_x * 2 * lf, abs=1e-15)


def test_asymmetric_command_yaws_and_rolls():
    tau = fin_pair_load(1.0, 0.0, 0.0, P, "mean")
    tl, ll, _ = fin_forces(1.0, 0.0, F, "mean")
    tr, lr, _ = fin_forces(0.0, 0.0, F, "mean")
    assert tau[5] == pytest.approx(P.fin_y * (tl - tr))  # more port thrust turns to starboard
    assert tau[3] == pytest.approx(P.fin_y * (ll - lr))  # more port lift: starboard side down (K > 0)


def test_command_is_latched_at_stroke_boundaries_and_state_restores():
    fins = PectoralFinPair(P, "mean_sinusoid", delta0=0.2)
    fins.advance(0.1)
    before = fins.load(0.2)
    fins.command(0.9)  # mid-stroke: no effect until t = 0.5
    assert np.allclose(fins.load(0.2), before)
    saved = fins.state
    fins.advance(0.49)
    assert fins.state.delta_left == 0.2
    fins.advance(0.5)
    assert fins.state.delta_left == 0.9 and fins.state.stroke_start == pytest.approx(0.5)
    other = PectoralFinPair(P, "mean_sinusoid", state=saved)
    other.advance(0.5)
    assert np.allclose(other.load(0.7), fins.load(0.7))
    fins.command(5.0)
    assert fins.state.pending_left == 1.0  # limited to [0, 1]


@pytest.mark.parametrize("mode", ["mean", "mean_sinusoid", "time_history"])
def test_thrust_scale_scales_the_whole_thrust_and_nothing_else(mode):
    scaled = dataclasses.replace(F, thrust_scale=4.0)
    table = FinForceTable() if mode == "time_history" else None
    for delta, phase in ((0.0, 0.1), (0.6, 0.37), (1.0, 0.8)):
        t1, l1, s1 = fin_forces(delta, phase, F, mode, table)
        t4, l4, s4 = fin_forces(delta, phase, scaled, mode, table)
        assert t4 == pytest.approx(4.0 * t1, rel=1e-12) and (l4, s4) == (l1, s1)


def test_actuation_lag_keeps_the_previous_stroke_for_its_duration():
    """One kinematics set per stroke (latched at its start); with the lag τ the fin still does the previous
    stroke's δ for the first τ of the stroke, then the new one, until the next stroke starts."""
    p = dataclasses.replace(P, fins=dataclasses.replace(F, actuation_lag=0.166))
    pair = PectoralFinPair(p, "mean", delta0=0.2)
    pair.command(0.8)
    pair.advance(0.5 + 1e-12)  # the stroke starting at 0.5 s latches 0.8
    assert pair.state.delta_left == 0.8
    assert pair.applied(0.6) == (0.2, 0.2) and pair.applied(0.5 + 0.166) == (0.8, 0.8)
    assert np.allclose(pair.load(0.6), fin_pair_load(0.2, 0.2, 0.2, p, "mean"))
    pair.advance(1.0 + 1e-12)  # the next stroke keeps 0.8: the lag changes nothing
    assert pair.applied(1.01) == (0.8, 0.8)
    with pytest.raises(ValueError, match="one stroke"):
        dataclasses.replace(F, actuation_lag=0.5)
