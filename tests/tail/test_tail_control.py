"""Bryson/LQR gains (REFERENCE A3) and the computed-torque law on the combined model."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.linalg import solve_continuous_are

from biouuv.components.tail import rigid
from biouuv.components.tail.control import (
    DESIGN_SPEC_LIMITS,
    LOOSE_LIMITS,
    ComputedTorqueController,
    TailModel,
    bryson_lqr_gains,
    computed_torque,
)
from biouuv.components.tail.parameters import DEFAULT_SPEED, DEFAULT_TAIL
from biouuv.components.tail.trajectory import DEFAULT_TRAJECTORY

U = DEFAULT_SPEED
MODEL = TailModel(DEFAULT_TAIL)


@settings(max_examples=25, deadline=None)
@given(st.floats(1e-3, 1.0), st.floats(1e-3, 10.0), st.floats(0.1, 100.0))
def test_bryson_gains_match_riccati_and_closed_form(e_max, ed_max, v_max):
    kp, kd = bryson_lqr_gains(e_max, ed_max, v_max)
    a = np.array([[0.0, 1.0], [0.0, 0.0]])
    b = np.array([[0.0], [1.0]])
    q = np.diag([1 / e_max**2, 1 / ed_max**2])
    r = np.array([[1 / v_max**2]])
    x = solve_continuous_are(a, b, q, r)
    k = np.linalg.solve(r, b.T @ x)
    assert kp == pytest.approx(k[0, 0], rel=1e-6) and kd == pytest.approx(k[0, 1], rel=1e-6)
    assert kp == pytest.approx(v_max / e_max, rel=1e-6)
    assert kd == pytest.approx(np.sqrt(v_max**2 / ed_max**2 + 2 * v_max / e_max), rel=1e-6)


def test_documents_gains():
    kp, kd = bryson_lqr_gains(**DESIGN_SPEC_LIMITS)
    assert kp == pytest.approx(3333.3, abs=0.1) and kd == pytest.approx(532.6, abs=0.1)
    kp, kd = bryson_lqr_gains(**LOOSE_LIMITS)
    assert kp == pytest.approx(1000.0) and kd == pytest.approx(109.5, abs=0.1)
    with pytest.raises(ValueError):
        bryson_lqr_gains(0.0, 1.0, 1.0)


def test_model_terms():
    q = np.array([0.1, -0.2, 0.3, -0.1])
    qd = np.array([0.5, -1.0, 1.5, 2.0])
    lam, om, th = MODEL.hydro.matrices(U)
    m = MODEL.mass_matrix(q)
    assert np.allclose(m, rigid.inertia_matrix(q, DEFAULT_TAIL) + lam)
    assert np.allclose(MODEL.bias(q, qd, U), rigid.coriolis_vector(q, qd, DEFAULT_TAIL) + om @ qd + th @ q)
    lin = TailModel(DEFAULT_TAIL, linear=True)
    assert np.allclose(lin.mass_matrix(q), rigid.linear_inertia_matrix(DEFAULT_TAIL) + lam)
    assert np.allclose(lin.bias(q, qd, U), om @ qd + th @ q)
    # forward and inverse dynamics are inverses; the plant's split form agrees
    tau = np.array([100.0, -50.0, 20.0, 5.0])
    qdd = MODEL.acceleration(q, qd, tau, U)
    assert np.allclose(MODEL.inverse_dynamics(q, qd, qdd, U), tau, rtol=1e-12, atol=1e-10)
    tau_in = tau + MODEL.hydro.velocity_position_loads(q, qd, U)
    assert np.allclose(MODEL.rigid_acceleration(q, qd, tau_in, lam), qdd, rtol=1e-13)
    s = MODEL.scaled(0.75)
    assert np.allclose(s.mass_matrix(q), 0.75 * m) and np.allclose(s.bias(q, qd, U), 0.75 * MODEL.bias(q, qd, U))


def test_computed_torque_parts_sum_and_exact_model_gives_error_dynamics():
    kp, kd = bryson_lqr_gains(**DESIGN_SPEC_LIMITS)
    q = np.array([0.1, -0.2, 0.3, -0.1])
    qd = np.array([0.5, -1.0, 1.5, 2.0])
    q_ref, qd_ref, qdd_ref = DEFAULT_TRAJECTORY(1.3)
    tau, parts = computed_torque(MODEL, q, qd, q_ref, qd_ref, qdd_ref, U, kp, kd)
    assert np.allclose(parts.proportional + parts.derivative + parts.feedforward, tau, atol=0)
    m = MODEL.mass_matrix(q)
    e, ed = q_ref - q, qd_ref - qd
    assert np.allclose(parts.proportional, m @ (kp * e)) and np.allclose(parts.derivative, m @ (kd * ed))
    # exact model: ë = q̈_ref − q̈ = −K_D ė − K_P e
    qdd = MODEL.acceleration(q, qd, tau, U)
    assert np.allclose(qdd_ref - qdd, -kd * ed - kp * e, rtol=1e-9, atol=1e-9)
    # per-joint gains broadcast
    tau2, _ = computed_torque(MODEL, q, qd, q_ref, qd_ref, qdd_ref, U, np.full(4, kp), np.full(4, kd))
    assert np.allclose(tau2, tau)


def test_controller_closure_uses_sensor_and_keeps_parts():
    class Offset:
        def measure(self, t, q, qd):
            return np.asarray(q) + 0.01, np.asarray(qd)

    c = ComputedTorqueController(MODEL, DEFAULT_TRAJECTORY, U, 1000.0, 100.0, sensor=Offset())
    q = np.zeros(4)
    tau = c(1.25, q, q)
    ref = computed_torque(MODEL, q + 0.01, q, *DEFAULT_TRAJECTORY(1.25), U, 1000.0, 100.0)[0]
    assert np.allclose(tau, ref) and c.last_parts is not None
