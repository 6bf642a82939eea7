"""Monolithic reference (the co-simulation yardstick): held torque, perfect feedforward, closed-loop
numbers of REFERENCE A3 (model error, caudal-fin disturbance)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from biouuv.components.tail.control import (
    DESIGN_SPEC_LIMITS,
    LOOSE_LIMITS,
    ComputedTorqueController,
    bryson_lqr_gains,
)
from biouuv.components.tail.disturbance import FinDisturbance
from biouuv.components.tail.model import TailModel
from biouuv.components.tail.parameters import DEFAULT_SPEED, DEFAULT_TAIL
from biouuv.components.tail.reference import communication_times, simulate_monolithic
from biouuv.components.tail.trajectory import DEFAULT_TRAJECTORY, ReferenceTrajectory

U = DEFAULT_SPEED
PLANT = TailModel(DEFAULT_TAIL)
Z = np.zeros(4)


def test_torque_is_sampled_at_communication_points_and_held():
    calls = []

    def controller(t, q, qd):
        calls.append(t)
        return np.array([20.0, -10.0, 5.0, 1.0]) * np.cos(7 * t) - 30.0 * q - 2.0 * qd

    step = 0.01
    res = simulate_monolithic(0.2, step, controller, PLANT, 0.0, Z, Z)
    assert calls == pytest.approx(list(communication_times(0.2, step)), abs=0)
    assert np.allclose(res.t, np.arange(21) * step)
    # re-integrate one step independently with the recorded torque held constant
    n = 7
    sol = solve_ivp(
        lambda s, y: np.concatenate((y[4:], PLANT.acceleration(y[:4], y[4:], res.tau[n], 0.0))),
        (res.t[n], res.t[n + 1]),
        np.concatenate((res.q[n], res.qd[n])),
        method="DOP853",
        rtol=1e-12,
        atol=1e-14,
    )
    assert np.allclose(sol.y[:4, -1], res.q[n + 1], atol=1e-11)
    assert np.allclose(res.qdd[n], PLANT.acceleration(res.q[n], res.qd[n], res.tau[n], 0.0))
    # a torque evaluated continuously would differ: the hold matters
    sol_c = solve_ivp(
        lambda s, y: np.concatenate((y[4:], PLANT.acceleration(y[:4], y[4:], controller(s, y[:4], y[4:]), 0.0))),
        (0.0, 0.2),
        Z.tolist() * 2,
        method="DOP853",
        rtol=1e-12,
        atol=1e-14,
    )
    assert np.abs(sol_c.y[:4, -1] - res.q[-1]).max() > 1e-6


def _tracking_error(step, t_stop=0.8, model=PLANT, gains=None, trajectory=DEFAULT_TRAJECTORY):
    kp, kd = gains or bryson_lqr_gains(**DESIGN_SPEC_LIMITS)
    ctrl = ComputedTorqueController(model, trajectory, U, kp, kd)
    q0, qd0, _ = trajectory(0.0)
    res = simulate_monolithic(t_stop, step, ctrl, PLANT, U, q0, qd0)
    return res, trajectory(res.t)[0] - res.q


def test_perfect_feedforward_error_vanishes_with_the_step():
    """Exact model + exact measurements: the only error is the torque hold, first order in the step
    (measured max |e| over 0.8 s: 6.1e-5 rad at 2 ms, 3.4e-5 at 1 ms)."""
    _, e2 = _tracking_error(0.002)
    _, e1 = _tracking_error(0.001)
    assert np.abs(e1).max() < 5e-5
    assert np.abs(e2).max() / np.abs(e1).max() == pytest.approx(2.0, abs=0.25)
    # with the controller's model 25 % off the error is ~50x larger (the check can fail)
    _, e_off = _tracking_error(0.002, model=PLANT.scaled(0.75))
    assert np.abs(e_off).max() > 20 * np.abs(e2).max()


def _model_error_closed_form(kp: float, kd: float, factor: float, trajectory: ReferenceTrajectory) -> np.ndarray:
    """Steady periodic tracking error of computed torque whose model is the plant × ``factor`` (masses,
    inertias and ρ; the inverse dynamics ID(q, q̇, q̈) = M q̈ + n is linear in them). Plant M q̈ + n =
    factor·(M (q̈_r + K_D ė + K_P e) + n) gives, per joint, ë + f K_D ė + f K_P e = (1 − f) M⁻¹ ID(q, q̇, q̈_r);
    evaluated on the reference (q ≈ q_r, first order in e) the forcing is periodic and each harmonic passes
    1/((jnω)² + f K_D jnω + f K_P). Returns e (n, 4) over one period."""
    t, q, qd, qdd = trajectory.steady_period(512)
    force = np.array(
        [
            (1 - factor) * np.linalg.solve(PLANT.mass_matrix(q[i]), PLANT.inverse_dynamics(q[i], qd[i], qdd[i], U))
            for i in range(len(t))
        ]
    )
    s = 1j * trajectory.omega * np.fft.rfftfreq(len(t), d=1.0 / len(t))
    return np.fft.irfft(np.fft.rfft(force, axis=0) / (s * s + factor * kd * s + factor * kp)[:, None], len(t), axis=0)


@pytest.mark.parametrize("kp", [1000.0, 2000.0])
def test_minus_25_percent_model_error_against_its_closed_form(kp):
    """The caudal error at −25 % model error, simulated, against the linear error dynamics it must obey (above):
    within 5 %: the closed form neglects the change of M⁻¹ ID off the reference, first order in e/q_r (about 0.1
    at the caudal joint; measured 4.1 % at K_P = 1000, 0.0166 against 0.0159 rad) and the 2 ms torque hold.
    REFERENCE A3: K_P = 1000 misses the 0.01 rad spec (≈ 0.017 rad), K_P ≈ 2000 meets it (≈ 0.009 rad)."""
    kd = float(np.sqrt(LOOSE_LIMITS["v_max"] ** 2 / LOOSE_LIMITS["ed_max"] ** 2 + 2 * kp))
    steady = ReferenceTrajectory(ramp_time=0.0)
    res, e = _tracking_error(0.002, t_stop=1.6, model=PLANT.scaled(0.75), gains=(kp, kd), trajectory=steady)
    caudal = np.abs(e[res.t >= 0.6, 3]).max()
    closed = np.abs(_model_error_closed_form(kp, kd, 0.75, steady)[:, 3]).max()
    assert caudal == pytest.approx(closed, rel=0.05)
    assert (caudal > 0.01) if kp == 1000.0 else (caudal < 0.01)  # REFERENCE A3's verdicts on the 0.01 rad spec


def test_step_disturbance_static_error_equals_closed_form():
    """Zero reference, exact model: e → −M(q)⁻¹ τ_ext / K_P (computed torque ⇒ ë + K_D ė + K_P e = −M⁻¹τ_ext)."""
    kp, kd = bryson_lqr_gains(**LOOSE_LIMITS)
    still = ReferenceTrajectory(amplitudes=(0.0,) * 4, phases=(0.0,) * 4)
    dist = FinDisturbance(DEFAULT_TAIL, shape="step", start_time=0.0)
    ctrl = ComputedTorqueController(PLANT, still, U, kp, kd)
    res = simulate_monolithic(1.0, 0.002, ctrl, PLANT, U, Z, Z, external=dist)
    q_end = res.q[-1]
    expected = -np.linalg.solve(PLANT.mass_matrix(q_end), dist.torques(res.t[-1], q_end)) / kp
    assert np.allclose(-q_end, expected, rtol=2e-3, atol=1e-6)
    # regression guard (the closed form above is the test): 0.0225 rad at the planform centroid, where REFERENCE A3
    # estimates ≈ 0.009; the point of application decides (tools/tail_report.py tabulates it)
    assert abs(q_end[3]) == pytest.approx(0.0225, abs=0.0005)
    # continuous (unheld) evaluation of the disturbance gives the same static error
    res_c = simulate_monolithic(1.0, 0.002, ctrl, PLANT, U, Z, Z, external=dist, hold_external=False)
    assert np.allclose(res_c.q[-1], q_end, atol=1e-6)


def test_divergence_is_reported():
    # K_D · step = 533 × 0.005 > 2: the sampled PD loop is unstable
    kp, kd = bryson_lqr_gains(**DESIGN_SPEC_LIMITS)
    ctrl = ComputedTorqueController(PLANT, DEFAULT_TRAJECTORY, U, kp, kd)
    with pytest.raises(RuntimeError, match="diverged"):
        simulate_monolithic(2.0, 0.005, ctrl, PLANT, U, Z, Z)


def test_arguments_checked():
    with pytest.raises(ValueError):
        communication_times(1.0, 0.3)
    with pytest.raises(ValueError):
        simulate_monolithic(0.1, 0.01, lambda t, q, qd: Z, PLANT, U, np.zeros(3), Z)
