"""The heading controller's law (components/tail/heading.py) and the turn metrics (components/tail/manoeuvre.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from biouuv.components.tail.heading import (
    DEFAULT_BIAS_LIMIT,
    DEFAULT_WEIGHTS,
    Q_MAX,
    HeadingGains,
    HeadingLaw,
    bias_weights,
    critically_damped_step,
    design_gains,
    loop_margins,
    nomoto_model,
)
from biouuv.components.tail.hull import HullModel
from biouuv.components.tail.lighthill import DiscreteLighthill
from biouuv.components.tail.manoeuvre import TurnMeter, fit_circle
from biouuv.components.tail.parameters import DEFAULT_TAIL
from biouuv.components.tail.trajectory import DEFAULT_TRAJECTORY


def test_bias_shares_bring_every_joint_to_its_limit_together():
    a = np.array(DEFAULT_TRAJECTORY.amplitudes)
    w, limit = bias_weights(a)
    assert w.sum() == pytest.approx(1.0)
    assert a + w * limit == pytest.approx(np.full(4, Q_MAX))
    assert limit == pytest.approx(4 * Q_MAX - a.sum())
    with pytest.raises(ValueError, match="no range"):
        bias_weights([0.31, 0.1, 0.1, 0.1])


def test_critically_damped_step_is_exact():
    """Against scipy on δ̈ = ω²(δ_c − δ) − 2ω δ̇ from a non-rest state."""
    omega, target, h = 4.0, 0.5, 0.37
    sol = solve_ivp(
        lambda _t, y: [y[1], omega**2 * (target - y[0]) - 2 * omega * y[1]], (0, h), [0.1, -0.3], rtol=1e-12, atol=1e-14
    )
    out = critically_damped_step(0.1, -0.3, target, omega, h)
    assert (out.value, out.rate) == pytest.approx(tuple(sol.y[:, -1]), abs=1e-10)
    assert out.acceleration == pytest.approx(omega**2 * (target - out.value) - 2 * omega * out.rate)


def test_the_law_keeps_every_joint_within_the_actuators_range():
    """A 180° error saturates δ_c at δ_max; the filtered bias never exceeds it, and the biased reference stays
    within ±q_max over the whole stroke."""
    law = HeadingLaw(HeadingGains(5.0, 1.0, filter_omega=4.0))
    h = 1e-3
    peak = 0.0
    for n in range(8000):
        t = n * h
        bias = law.step(h, 0.0, 0.0, math.pi)
        q, _, _ = law.biased_reference(*DEFAULT_TRAJECTORY(t))
        peak = max(peak, float(np.max(np.abs(q))))
    assert law.command == DEFAULT_BIAS_LIMIT
    assert bias.value == pytest.approx(DEFAULT_BIAS_LIMIT, rel=1e-6)
    assert peak <= Q_MAX + 1e-12
    assert peak > Q_MAX - 1e-3  # the limit is used


def test_the_running_means_cancel_a_beat_frequency_wobble():
    """ψ = ψ₀ + A sin(2π t): the one-beat mean is ψ₀ exactly once the window is full, so the law does not steer."""
    law = HeadingLaw(HeadingGains(1.0, 1.0))
    h = 1e-3
    for n in range(3000):
        t = n * h
        law.step(h, 0.2 + 0.05 * math.sin(2 * math.pi * t), 0.05 * 2 * math.pi * math.cos(2 * math.pi * t), 0.2)
    psi_avg, r_avg = law.means()
    assert psi_avg == pytest.approx(0.2, abs=1e-6)
    assert abs(r_avg) < 1e-6
    assert abs(law.command) < 1e-5


def test_the_linear_yaw_model_scales_with_speed_as_slender_body_theory_says():
    """Every sway–yaw derivative of the linear model is ∝ U and the control derivative ∝ U² (the Munk terms,
    the TE shedding −U m_a(L) w(L) with w = U δ + …): K ∝ U, T ∝ 1/U, the turn radius U/(K δ) independent of U."""
    hull, hydro = HullModel(), DiscreteLighthill(DEFAULT_TAIL)
    slow, fast = nomoto_model(hull, hydro, 0.8), nomoto_model(hull, hydro, 1.6)
    assert fast.gain == pytest.approx(2 * slow.gain, rel=1e-5)
    assert fast.time_constant == pytest.approx(slow.time_constant / 2, rel=1e-5)
    assert np.all(slow.eigenvalues.real < 0)  # the vehicle is directionally stable: the fin's shedding force


def test_design_places_the_delay_free_poles_and_keeps_margins_with_the_delays():
    """The default design (U = 1.12 m/s, ω_n 0.6, ζ 0.7, ω_f 4) keeps PM ≥ 40° and GM ≥ 10 dB with the window and
    the filter, at cruise and at 0.85 m/s (the slowest speed in vcuuv_turn)."""
    hull, hydro = HullModel(), DiscreteLighthill(DEFAULT_TAIL)
    model = nomoto_model(hull, hydro, 1.12)
    gains = design_gains(model, 0.6, 0.7, filter_omega=4.0)
    k, tc = model.gain, model.time_constant
    poles = np.roots([tc, 1 + k * gains.k_r, k * gains.k_psi])
    assert np.abs(poles) == pytest.approx([0.6, 0.6])
    assert -poles[0].real / 0.6 == pytest.approx(0.7)
    for speed in (0.85, 1.12):
        margins = loop_margins(nomoto_model(hull, hydro, speed), gains)
        assert margins.phase_margin >= 40.0 and margins.gain_margin >= 10.0, (speed, margins)
    assert DEFAULT_WEIGHTS.shape == (4,)


def test_circle_fit_is_exact_on_a_circle_and_on_an_arc():
    a = np.linspace(0.3, 0.3 + math.pi, 200)
    c = fit_circle(5.0 + 2.5 * np.cos(a), -3.0 + 2.5 * np.sin(a))
    assert (c.x, c.y, c.radius) == pytest.approx((5.0, -3.0, 2.5), rel=1e-10)
    assert math.isnan(fit_circle([0, 1], [0, 1]).radius)


def test_turn_meter_on_a_steady_turn():
    """A command step at t₀ = 2 s and an ideal turn at r = 0.3 rad/s, U = 1 m/s from then on: 180° after π/r,
    radius U/r, peak rates r."""
    meter = TurnMeter(1.0)
    h, r, speed = 1e-3, 0.3, 1.0
    x = y = psi = 0.0
    for n in range(14000):
        t = n * h
        turning = t >= 2.0
        state = meter.add(t, h, psi, r if turning else 0.0, x, y, math.pi if turning else 0.0)
        x += h * speed * math.cos(psi)
        y += h * speed * math.sin(psi)
        psi += h * (r if turning else 0.0)
    assert state.reached
    assert state.started == pytest.approx(2.0)
    assert state.time == pytest.approx(math.pi / r, abs=2e-3)
    assert state.radius == pytest.approx(speed / r, rel=1e-3)
    assert state.peak_rate == pytest.approx(r)
    assert state.peak_mean_rate == pytest.approx(r)
