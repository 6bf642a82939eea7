"""Rigid chain (REFERENCE A1): H against an independent Jacobian construction, its gradient, the
Coriolis vector and Christoffel matrix, energy balance of integrated runs, Jacobians of points."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from biouuv.components.tail import rigid
from biouuv.components.tail.model import TailModel
from biouuv.components.tail.parameters import DEFAULT_TAIL, TailParameters

P = DEFAULT_TAIL
angles = st.lists(st.floats(-np.pi, np.pi), min_size=4, max_size=4).map(np.array)
rates = st.lists(st.floats(-5.0, 5.0), min_size=4, max_size=4).map(np.array)


def jacobian_inertia(q: np.ndarray, p: TailParameters) -> np.ndarray:
    """H = Σ m_i J_L,iᵀ J_L,i + I_i J_A,iᵀ J_A,i from the COM Jacobians (REFERENCE A1 definition)."""
    h = np.zeros((4, 4))
    for i in range(1, 5):
        jl = rigid.point_jacobian(q, p, i, p.com_distances[i - 1])
        ja = np.zeros(4)
        ja[:i] = 1.0
        h += p.masses[i - 1] * jl.T @ jl + p.link_inertias[i - 1] * np.outer(ja, ja)
    return h


@settings(max_examples=60, deadline=None)
@given(angles)
def test_inertia_symmetric_positive_definite_and_equals_jacobian_form(q):
    h = rigid.inertia_matrix(q, P)
    assert np.allclose(h, h.T, atol=1e-14)
    assert np.linalg.eigvalsh(h).min() > 0.0
    assert np.allclose(h, jacobian_inertia(q, P), rtol=1e-12, atol=1e-14)


@settings(max_examples=30, deadline=None)
@given(angles, st.floats(-3.0, 3.0))
def test_inertia_independent_of_q1(q, q1):
    q2 = q.copy()
    q2[0] = q1
    assert np.allclose(rigid.inertia_matrix(q, P), rigid.inertia_matrix(q2, P), atol=1e-14)


def test_linear_inertia_matrix_is_h_at_zero_and_straight_chain_closed_form():
    h0 = rigid.linear_inertia_matrix(P)
    assert np.allclose(h0, rigid.inertia_matrix(np.zeros(4), P), atol=1e-14)
    # straight chain: H_44 = I_4 + m_4 c_4², H_11 = Σ I_i + m_i (X_i + c_i)² (parallel-axis theorem)
    x = np.array(P.joint_positions) + np.array(P.com_distances)
    assert h0[3, 3] == pytest.approx(P.link_inertias[3] + P.masses[3] * P.com_distances[3] ** 2, rel=1e-13)
    assert h0[0, 0] == pytest.approx(sum(np.array(P.link_inertias) + np.array(P.masses) * x**2), rel=1e-13)


@settings(max_examples=30, deadline=None)
@given(angles)
def test_gradient_matches_central_differences(q):
    dh = rigid.inertia_matrix_gradient(q, P)
    eps = 1e-6
    for k in range(4):
        dq = np.zeros(4)
        dq[k] = eps
        fd = (rigid.inertia_matrix(q + dq, P) - rigid.inertia_matrix(q - dq, P)) / (2 * eps)
        assert np.allclose(dh[:, :, k], fd, atol=1e-8)


@settings(max_examples=50, deadline=None)
@given(angles, rates)
def test_coriolis_vector_christoffel_and_skew_property(q, qd):
    dh = rigid.inertia_matrix_gradient(q, P)
    h_ijk = dh - 0.5 * np.einsum("jki->ijk", dh)  # ∂H_ij/∂q_k − ½ ∂H_jk/∂q_i
    c_def = np.einsum("ijk,j,k->i", h_ijk, qd, qd)
    c = rigid.coriolis_vector(q, qd, P)
    cm = rigid.christoffel_matrix(q, qd, P)
    scale = 1e-12 * (1.0 + np.abs(c_def).max())
    assert np.allclose(c, c_def, atol=scale)
    assert np.allclose(cm @ qd, c_def, atol=scale)
    hdot = dh @ qd
    n = hdot - 2.0 * cm
    assert np.allclose(n, -n.T, atol=1e-12 * (1.0 + np.abs(hdot).max()))
    # a matrix built directly from h_ijk gives the same vector but is NOT skew in general (REFERENCE A1)
    h_mat = h_ijk @ qd
    assert np.allclose(h_mat @ qd, c_def, atol=scale)
    h, c2 = rigid.inertia_and_coriolis(q, qd, P)
    assert np.allclose(h, rigid.inertia_matrix(q, P), atol=1e-14) and np.allclose(c2, c, atol=scale)


def test_direct_h_ijk_matrix_is_not_skew():
    q = np.array([0.1, 0.4, -0.3, 0.5])
    qd = np.array([1.0, -2.0, 1.5, 3.0])
    dh = rigid.inertia_matrix_gradient(q, P)
    h_mat = (dh - 0.5 * np.einsum("jki->ijk", dh)) @ qd
    n = dh @ qd - 2.0 * h_mat
    assert np.abs(n + n.T).max() > 1e-3


def test_coriolis_vanishes_at_rest_and_is_quadratic_in_rate():
    q = np.array([0.2, -0.3, 0.4, 0.1])
    qd = np.array([0.5, 1.0, -1.5, 2.0])
    assert np.allclose(rigid.coriolis_vector(q, np.zeros(4), P), 0.0)
    assert np.allclose(rigid.coriolis_vector(q, 3 * qd, P), 9 * rigid.coriolis_vector(q, qd, P))
    assert np.allclose(rigid.coriolis_vector(np.zeros(4), qd, P), 0.0)  # straight chain: all sin φ = 0


def _kinetic_energy_from_positions(q, qd, p, eps=1e-6):
    """½ Σ m_i |ġ_i|² + ½ I_i θ̇_i² with ġ_i by central differences of the COM positions along q̇."""
    e = 0.0
    for i in range(1, 5):
        gp = rigid.point_position(q + eps * qd, p, i, p.com_distances[i - 1])
        gm = rigid.point_position(q - eps * qd, p, i, p.com_distances[i - 1])
        v = (gp - gm) / (2 * eps)
        e += 0.5 * p.masses[i - 1] * v @ v + 0.5 * p.link_inertias[i - 1] * np.sum(qd[:i]) ** 2
    return e


@settings(max_examples=30, deadline=None)
@given(angles, rates)
def test_kinetic_energy_matches_link_velocities(q, qd):
    assert rigid.kinetic_energy(q, qd, P) == pytest.approx(
        _kinetic_energy_from_positions(q, qd, P), rel=1e-7, abs=1e-10
    )


@settings(max_examples=30, deadline=None)
@given(angles, st.integers(1, 4), st.floats(0.0, 0.3))
def test_point_jacobian_matches_finite_differences(q, link, distance):
    jac = rigid.point_jacobian(q, P, link, distance)
    eps = 1e-6
    for k in range(4):
        dq = np.zeros(4)
        dq[k] = eps
        fd = (rigid.point_position(q + dq, P, link, distance) - rigid.point_position(q - dq, P, link, distance)) / (
            2 * eps
        )
        assert np.allclose(jac[:, k], fd, atol=1e-8)


def test_link_points_geometry():
    q = np.array([0.3, -0.2, 0.5, -0.4])
    pts = rigid.link_points(q, P)
    assert pts.shape == (5, 2) and np.allclose(pts[0], 0.0)
    assert np.allclose(np.linalg.norm(np.diff(pts, axis=0), axis=1), P.link_lengths)
    assert np.allclose(rigid.link_points(np.zeros(4), P)[:, 0], P.stations)
    te = rigid.point_position(q, P, 4, P.link_lengths[3])
    assert np.allclose(te, pts[4])
    with pytest.raises(ValueError):
        rigid.point_jacobian(q, P, 5, 0.1)


def _run_with_work(model, tau_of_t, U, y0, t_end, hydro):
    """Integrate [q, q̇, W], Ẇ = q̇ᵀ(τ + Q_vp): the work of the applied and velocity/position loads."""

    def rhs(t, y):
        q, qd = y[:4], y[4:8]
        tau = tau_of_t(t)
        if hydro:
            load = tau + model.hydro.velocity_position_loads(q, qd, U)
            qdd = model.acceleration(q, qd, tau, U)
        else:
            load = tau
            qdd = model.rigid_acceleration(q, qd, tau, np.zeros((4, 4)))
        return np.concatenate((qd, qdd, [qd @ load]))

    return solve_ivp(
        rhs,
        (0.0, t_end),
        np.concatenate((y0, [0.0])),
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        dense_output=False,
        t_eval=np.linspace(0.0, t_end, 21),
    )


def test_unforced_chain_conserves_energy():
    model = TailModel(P)
    y0 = np.array([0.1, -0.4, 0.6, -0.8, 1.5, -2.0, 3.0, -4.0])
    sol = _run_with_work(model, lambda t: np.zeros(4), 0.0, y0, 2.0, hydro=False)
    e = [rigid.kinetic_energy(y[:4], y[4:8], P) for y in sol.y.T]
    assert np.ptp(sol.y[:4], axis=1).max() > 0.5  # the chain really moved
    assert np.abs(np.array(e) - e[0]).max() < 1e-9 * e[0]


def test_forced_chain_work_equals_kinetic_energy_change():
    model = TailModel(P)
    amp = np.array([40.0, 25.0, 10.0, 3.0])

    def tau(t):
        return amp * np.sin(2 * np.pi * t + np.array([0.0, 1.0, 2.0, 3.0]))

    y0 = np.array([0.0, 0.2, -0.2, 0.3, 0.0, 0.5, -0.5, 1.0])
    sol = _run_with_work(model, tau, 0.0, y0, 1.5, hydro=False)
    e = np.array([rigid.kinetic_energy(y[:4], y[4:8], P) for y in sol.y.T])
    work = sol.y[8]
    assert np.abs(work).max() > 1.0
    assert np.allclose(e - e[0], work, atol=1e-9 * np.abs(work).max())


def test_energy_balance_with_hydrodynamics():
    # d/dt ½ q̇ᵀ(H + Λ)q̇ = q̇ᵀ(τ − Ω q̇ − Θ q): the plant's acceleration with constant added mass
    model = TailModel(P)
    U = 2.4
    y0 = np.array([0.05, -0.05, 0.1, -0.1, 0.3, -0.2, 0.5, -0.6])

    def tau(t):
        return np.array([50.0, 30.0, 10.0, 5.0]) * np.cos(3 * t)

    sol = _run_with_work(model, tau, U, y0, 0.4, hydro=True)
    lam = model.hydro.Lambda
    e = np.array([0.5 * y[4:8] @ (rigid.inertia_matrix(y[:4], P) + lam) @ y[4:8] for y in sol.y.T])
    assert np.allclose(e - e[0], sol.y[8], atol=1e-9 * max(1.0, np.abs(sol.y[8]).max()))
