"""Lighthill strip theory (REFERENCE A2): matrices against brute-force quadrature, loads against the
strip force integrated directly (finite differences, concentrated forces at the kinks), power and
thrust identities, open-loop eigenvalues, the continuous model."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from biouuv.components.tail import lighthill as lh
from biouuv.components.tail.parameters import DEFAULT_SPEED, DEFAULT_TAIL
from biouuv.components.tail.trajectory import DEFAULT_TRAJECTORY
from biouuv.units import INCH

P = DEFAULT_TAIL
U = DEFAULT_SPEED
HYDRO = lh.DiscreteLighthill(P)
X = np.array(P.joint_positions)
L = P.length
ST = np.array(P.stations)


# ---- an independent strip model ----------------------------------------------------------------
def ma_on_link(x: float, i: int) -> float:
    """m_a = ¼ρπ s², s the linear depth of link i (continued analytically beyond the link's ends)."""
    s0, s1 = P.section_depths[i], P.section_depths[i + 1]
    s = s0 + (s1 - s0) * (x - ST[i]) / (ST[i + 1] - ST[i])
    return 0.25 * P.density * math.pi * s * s


def basis_on_link(x: float, i: int) -> tuple[np.ndarray, np.ndarray]:
    on = np.arange(4) <= i
    return np.where(on, x - X, 0.0), on.astype(float)


def strip_force(x: float, i: int, q, qd, qdd, speed: float, eps: float = 1e-6) -> float:
    """f = −∂t(m_a w) − U ∂x(m_a w) on link i; ∂x by central differences of m_a w."""

    def momentum(xx: float) -> float:
        j, jp = basis_on_link(xx, i)
        return ma_on_link(xx, i) * (j @ qd + speed * (jp @ q))

    j, jp = basis_on_link(x, i)
    dt = ma_on_link(x, i) * (j @ qdd + speed * (jp @ qd))
    dx = (momentum(x + eps) - momentum(x - eps)) / (2 * eps)
    return -dt - speed * dx


def kink_forces(q, speed: float) -> np.ndarray:
    """Concentrated force at joint k: −U [m_a w] jump = −U² m_a(X_k) q_k (∂h/∂x jumps by q_k)."""
    return np.array([-(speed**2) * ma_on_link(X[k], k) * q[k] for k in range(4)])


def brute_joint_loads(q, qd, qdd, speed):
    out = np.zeros(4)
    for jj in range(4):
        total = 0.0
        for i in range(4):
            total += quad(
                lambda x, i=i, jj=jj: strip_force(x, i, q, qd, qdd, speed) * max(x - X[jj], 0.0),
                ST[i],
                ST[i + 1],
                epsabs=1e-12,
                epsrel=1e-11,
            )[0]
        total += kink_forces(q, speed) @ np.maximum(X - X[jj], 0.0)
        out[jj] = total
    return out


def brute_link_forces(q, qd, qdd, speed):
    kinks = kink_forces(q, speed)
    return np.array(
        [
            quad(lambda x, i=i: strip_force(x, i, q, qd, qdd, speed), ST[i], ST[i + 1], epsabs=1e-12)[0] + kinks[i]
            for i in range(4)
        ]
    )


STATES = [
    (np.array([0.1, -0.05, 0.2, -0.15]), np.array([0.3, 0.8, -1.0, 0.6]), np.array([-2.0, 4.0, 3.0, -5.0])),
    (np.array([-0.2, 0.1, 0.05, 0.3]), np.array([-0.7, 0.2, 0.9, -1.2]), np.array([1.0, -3.0, 6.0, 2.0])),
]


# ---- matrices -----------------------------------------------------------------------------------
def _quad_all(fn):
    return sum(quad(fn, ST[i], ST[i + 1], epsabs=1e-14, epsrel=1e-12)[0] for i in range(4))


def test_strip_integrals_against_adaptive_quadrature():
    def ma(x):
        return float(lh.added_mass_per_length(x, P))

    lam = np.zeros((4, 4))
    a = np.zeros((4, 4))
    s = np.zeros((4, 4))
    for j in range(4):
        for k in range(4):
            lam[j, k] = _quad_all(lambda x, j=j, k=k: ma(x) * max(x - X[j], 0) * max(x - X[k], 0))
            a[j, k] = _quad_all(lambda x, j=j, k=k: ma(x) * max(x - X[j], 0) * (x > X[k]))
            s[j, k] = _quad_all(lambda x, j=j, k=k: ma(x) * (x > X[j]) * (x > X[k]))
    mal = ma(L)
    jl = L - X
    omega1 = a - a.T + mal * np.outer(jl, jl)
    theta2 = mal * np.outer(jl, np.ones(4)) - s
    assert np.allclose(HYDRO.Lambda, lam, rtol=1e-11, atol=1e-13)
    assert np.allclose(HYDRO.Omega1, omega1, rtol=1e-11, atol=1e-12)
    assert np.allclose(HYDRO.Theta2, theta2, rtol=1e-11, atol=1e-12)


def test_gauss_quadrature_is_exact_from_three_nodes_per_link():
    # integrands are polynomials of degree 4 per link: 3 Gauss nodes are exact, 2 are not
    ref = lh.DiscreteLighthill(P, nodes_per_link=12)
    for n in (3, 5):
        h = lh.DiscreteLighthill(P, nodes_per_link=n)
        for name in ("Lambda", "Omega1", "Theta2"):
            assert np.allclose(getattr(h, name), getattr(ref, name), rtol=1e-13, atol=1e-14)
    two = lh.DiscreteLighthill(P, nodes_per_link=2)
    assert np.abs(two.Lambda - ref.Lambda).max() > 1e-6 * np.abs(ref.Lambda).max()


def test_lambda_symmetric_positive_definite_and_fin_added_mass():
    lam = HYDRO.Lambda
    assert np.allclose(lam, lam.T, atol=0)
    assert np.linalg.eigvalsh(lam).min() > 0
    # closed form of the fin (linear span s0 -> s1 over l4): ∫ m_a dx = ¼ρπ l (s0² + s0 s1 + s1²)/3
    s0, s1, l4 = P.section_depths[3], P.section_depths[4], P.link_lengths[3]
    fin = 0.25 * P.density * math.pi * l4 * (s0 * s0 + s0 * s1 + s1 * s1) / 3
    assert HYDRO.added_mass_of_links()[3] == pytest.approx(fin, rel=1e-13)
    assert fin == pytest.approx(28.0, abs=0.05)  # REFERENCE A5: "≈ 28 kg of added mass" on the fin
    assert HYDRO.added_mass_te == pytest.approx(0.25 * P.density * math.pi * (24 * INCH) ** 2)


def test_speed_scaling_and_structure():
    _lam, om, th = HYDRO.matrices(0.0)
    assert np.all(om == 0) and np.all(th == 0)
    _lam2, om2, th2 = HYDRO.matrices(2.0)
    assert np.allclose(om2, 2.0 * HYDRO.Omega1) and np.allclose(th2, 4.0 * HYDRO.Theta2)
    # the symmetric (dissipative) part of Ω is U m_a(L) J(L) J(L)ᵀ, positive semi-definite
    sym = 0.5 * (HYDRO.Omega1 + HYDRO.Omega1.T)
    assert np.allclose(sym, HYDRO.added_mass_te * np.outer(L - X, L - X), atol=1e-12)
    assert HYDRO.matrices(2.0)[1] is HYDRO.matrices(2.0)[1]  # cached for a constant U


# ---- loads against the directly integrated strip force --------------------------------------------
@pytest.mark.parametrize("state", STATES)
def test_joint_loads_equal_brute_force_strip_integral(state):
    q, qd, qdd = state
    expected = brute_joint_loads(q, qd, qdd, U)
    got = HYDRO.joint_loads(q, qd, qdd, U)
    assert np.allclose(got, expected, rtol=1e-6, atol=1e-6 * np.abs(expected).max())
    # the split: velocity/position part + added-mass part
    assert np.allclose(HYDRO.velocity_position_loads(q, qd, U) + HYDRO.added_mass_loads(qdd), got)


@pytest.mark.parametrize("state", STATES)
def test_corner_loads_are_the_concentrated_forces_at_the_joints(state):
    """corner_loads = Σ_k (−U² m_a(X_k) q_k) J_j(X_k); without them the loads are the distributed strip force's."""
    q, qd, qdd = state
    arms = np.maximum(X[None, :] - X[:, None], 0.0)  # arms[j, k] = J_j(X_k)
    assert np.allclose(HYDRO.corner_loads(q, U), arms @ kink_forces(q, U), rtol=1e-12, atol=0.0)
    distributed = np.array(
        [
            sum(
                quad(lambda x, i=i, j=j: strip_force(x, i, q, qd, qdd, U) * max(x - X[j], 0.0), ST[i], ST[i + 1])[0]
                for i in range(4)
            )
            for j in range(4)
        ]
    )
    got = HYDRO.joint_loads(q, qd, qdd, U) - HYDRO.corner_loads(q, U)
    assert np.allclose(got, distributed, rtol=1e-6, atol=1e-6 * np.abs(distributed).max())


@pytest.mark.parametrize("state", STATES)
def test_link_forces_and_hull_loads_equal_brute_force(state):
    q, qd, qdd = state
    expected = brute_link_forces(q, qd, qdd, U)
    got = HYDRO.link_lateral_forces(q, qd, qdd, U)
    assert np.allclose(got, expected, rtol=1e-6, atol=1e-6 * np.abs(expected).max())
    force, moment = HYDRO.hull_side_force_and_yaw_moment(q, qd, qdd, U)
    assert force == pytest.approx(expected.sum(), rel=1e-6)
    # moment of all strip forces about joint 1 = ∫ x f dx
    arm = sum(
        quad(lambda x, i=i: strip_force(x, i, q, qd, qdd, U) * x, ST[i], ST[i + 1], epsabs=1e-12)[0] for i in range(4)
    )
    arm += kink_forces(q, U) @ X
    assert moment == pytest.approx(arm, rel=1e-6)
    fin_force, fin_moment = HYDRO.fin_lateral_load(q, qd, qdd, U)
    assert fin_force == pytest.approx(expected[3], rel=1e-6)
    assert fin_moment == pytest.approx(HYDRO.joint_loads(q, qd, qdd, U)[3])


def test_loads_are_vectorised_over_time():
    t, q, qd, qdd = DEFAULT_TRAJECTORY.steady_period(16)
    batch = HYDRO.joint_loads(q, qd, qdd, U)
    single = np.array([HYDRO.joint_loads(q[i], qd[i], qdd[i], U) for i in range(len(t))])
    assert batch.shape == (16, 4) and np.allclose(batch, single)


# ---- power and thrust -----------------------------------------------------------------------------
def test_mean_power_three_ways_and_wake_energy():
    """⟨P_strip⟩ = ⟨−∫ f h_t dx⟩ = ⟨q̇ᵀ(Ω q̇ + Θ q)⟩ = ⟨U m_a(L) w h_t⟩ (derivation in lighthill.py)."""
    t, q, qd, qdd = DEFAULT_TRAJECTORY.steady_period(24)
    strip_power = np.array([-qd[n] @ brute_joint_loads(q[n], qd[n], qdd[n], U) for n in range(len(t))])
    p_model = HYDRO.power(q, qd, U)
    p_te = HYDRO.trailing_edge_power(q, qd, U)
    assert np.mean(strip_power) == pytest.approx(np.mean(p_model), rel=1e-6)
    assert np.mean(p_te) == pytest.approx(np.mean(p_model), rel=1e-10)
    # instantaneous strip power carries the added-mass term q̇ᵀΛq̈ in addition
    assert np.allclose(strip_power, p_model + np.sum(qd * (qdd @ HYDRO.Lambda), axis=1), rtol=1e-5, atol=1e-3)
    # P̄ − T̄U = ½ U m_a(L) ⟨w²⟩ ≥ 0
    means = HYDRO.froude_efficiency(q, qd, U)
    _, _, w = HYDRO.trailing_edge_kinematics(q, qd, U)
    assert means.power - means.thrust * U == pytest.approx(0.5 * U * HYDRO.added_mass_te * np.mean(w * w), rel=1e-10)
    assert 0.0 < means.efficiency < 1.0


def test_mean_thrust_from_phasors():
    traj = DEFAULT_TRAJECTORY
    a = np.array(traj.amplitudes) * np.exp(1j * np.array(traj.phases))  # q = Im(a e^{iωt})
    om = traj.omega
    ht2 = 0.5 * abs(om * (L - X) @ a) ** 2  # ⟨h_t(L)²⟩
    th2 = 0.5 * abs(a.sum()) ** 2  # ⟨θ_L²⟩
    expected = 0.5 * HYDRO.added_mass_te * (ht2 - U * U * th2)
    _t, q, qd, _ = traj.steady_period(32)
    assert np.mean(HYDRO.thrust(q, qd, U)) == pytest.approx(expected, rel=1e-12)
    ht, hx, _ = HYDRO.trailing_edge_kinematics(q, qd, U)
    assert np.allclose(HYDRO.thrust(q, qd, U), 0.5 * HYDRO.added_mass_te * (ht**2 - U**2 * hx**2))


def test_operating_point_thrust_power_efficiency_reference_a4():
    _t, q, qd, _ = DEFAULT_TRAJECTORY.steady_period(64)
    m = HYDRO.froude_efficiency(q, qd, U)
    # measured 27.29 N, 97.71 W, 0.681; REFERENCE A4: ≈ 27 N, ≈ 98 W, ≈ 0.68
    assert m.thrust == pytest.approx(27.0, abs=0.5)
    assert m.power == pytest.approx(98.0, abs=1.0)
    assert m.efficiency == pytest.approx(0.68, abs=0.005)


# ---- stability and added-mass ratio ---------------------------------------------------------------
def test_passive_tail_is_open_loop_unstable_at_speed():
    ev = lh.passive_eigenvalues(P, U, HYDRO)
    unstable = np.sort(ev[ev.real > 0].real)
    # measured +3.564, +8.442, +12.555 1/s; REFERENCE A2 ≈ +3.6, +8.4, +12.6
    assert len(unstable) == 3 and np.allclose(ev[ev.real > 0].imag, 0.0)
    assert unstable == pytest.approx([3.6, 8.4, 12.6], abs=0.05)
    # without speed the passive tail is a free chain: all eigenvalues zero
    assert np.abs(lh.passive_eigenvalues(P, 0.0, HYDRO)).max() < 1e-9
    # the negative stiffness −U²∫m_a J'J'ᵀ makes Θ indefinite
    assert np.linalg.eigvalsh(0.5 * (HYDRO.Theta2 + HYDRO.Theta2.T)).min() < 0


def test_added_mass_ratio_reference_a5():
    # measured 33.92; REFERENCE A5 ≈ 34
    assert lh.added_mass_ratio(P, HYDRO) == pytest.approx(34.0, abs=0.5)


# ---- continuous model -----------------------------------------------------------------------------
def test_spine_wave_derivatives_match_finite_differences():
    wave = lh.SpineWave()
    x, t, e = 0.7, 0.37, 1e-5
    d = wave.derivatives(x, t)

    def y(xx, tt):
        return float(wave.derivatives(xx, tt)["y"])

    assert d["y_t"] == pytest.approx((y(x, t + e) - y(x, t - e)) / (2 * e), rel=1e-7)
    assert d["y_x"] == pytest.approx((y(x + e, t) - y(x - e, t)) / (2 * e), rel=1e-7)
    assert d["y_tt"] == pytest.approx((y(x, t + e) - 2 * y(x, t) + y(x, t - e)) / e**2, rel=1e-4)
    assert d["y_xx"] == pytest.approx((y(x + e, t) - 2 * y(x, t) + y(x - e, t)) / e**2, rel=1e-4)
    yxt = (y(x + e, t + e) - y(x + e, t - e) - y(x - e, t + e) + y(x - e, t - e)) / (4 * e * e)
    assert d["y_xt"] == pytest.approx(yxt, rel=1e-4)


def test_continuous_loads_against_integration_by_parts_quadrature():
    """Q_j = −∫ m_a (x−X_j) w_t dx − U (L−X_j) m_a(L) w(L) + U ∫_{X_j}^{L} m_a w dx (adaptive quad)."""
    wave = lh.SpineWave()
    times = np.array([0.1, 0.45])
    got = lh.continuous_joint_loads(P, wave, times, U)

    def parts(x, t):
        d = wave.derivatives(x, t)
        return float(d["y_t"] + U * d["y_x"]), float(d["y_tt"] + U * d["y_xt"])

    def ma(x):
        return float(lh.added_mass_per_length(x, P))

    def expected_load(t, j):
        segs = [(max(ST[i], X[j]), ST[i + 1]) for i in range(4) if ST[i + 1] > X[j]]
        i1 = sum(quad(lambda x: ma(x) * (x - X[j]) * parts(x, t)[1], a, b, epsabs=1e-12)[0] for a, b in segs)
        i2 = sum(quad(lambda x: ma(x) * parts(x, t)[0], a, b, epsabs=1e-12)[0] for a, b in segs)
        return -i1 - U * (L - X[j]) * ma(L) * parts(L, t)[0] + U * i2

    for n, t in enumerate(times):
        for j in range(4):
            assert got[n, j] == pytest.approx(expected_load(t, j), rel=1e-8, abs=1e-8)


def test_continuous_quadrature_converged():
    wave = lh.SpineWave()
    t = np.linspace(0, 1, 7)
    a = lh.continuous_joint_loads(P, wave, t, U, nodes_per_link=24)
    b = lh.continuous_joint_loads(P, wave, t, U, nodes_per_link=48)
    assert np.allclose(a, b, rtol=1e-12, atol=1e-10)


def test_chord_joint_angles_put_joints_on_the_wave():
    wave = lh.SpineWave()
    t = np.array([0.0, 0.3, 0.8])
    q, qd, qdd = wave.chord_joint_angles(P, t)
    theta = np.cumsum(q, axis=1)
    y_joints = np.concatenate((np.zeros((3, 1)), np.cumsum(theta * np.array(P.link_lengths), axis=1)), axis=1)
    assert np.allclose(y_joints, wave.derivatives(ST[None, :], t[:, None])["y"], atol=1e-15)
    e = 1e-6
    qp, _, _ = wave.chord_joint_angles(P, t + e)
    qm, _, _ = wave.chord_joint_angles(P, t - e)
    assert np.allclose(qd, (qp - qm) / (2 * e), atol=1e-8)
    assert np.allclose(qdd, (qp - 2 * q + qm) / e**2, rtol=1e-4, atol=1e-3)


def test_discrete_over_continuous_torque_ratio():
    """Documents: discrete ≈ 30 % higher; REFERENCE's quick fit ≈ 1.7. Measured 1.70, 1.77, 1.74, 1.76."""
    t, q, qd, qdd = DEFAULT_TRAJECTORY.steady_period(360)
    discrete = np.abs(HYDRO.joint_loads(q, qd, qdd, U)).max(axis=0)
    continuous = np.abs(lh.continuous_joint_loads(P, lh.SpineWave(), t, U)).max(axis=0)
    ratio = discrete / continuous
    assert np.all(ratio > 1.6) and np.all(ratio < 1.85)


def test_wavelength_assumption_of_ebt():
    # documents: wavelength ≥ 5 × section depth (109.2 in / 19.54 in = 5.6)
    assert lh.SpineWave().wavelength / (19.54 * INCH) == pytest.approx(5.59, abs=0.01)
    assert lh.SpineWave().wavelength > 5 * max(P.section_depths[:4])


def test_combined_loads_equal_the_individual_formulas():
    """DiscreteLighthill.loads (what the FMU calls once per step) returns the same numbers as the
    individual methods it shares formulas with."""
    import numpy as np

    from biouuv.components.tail.lighthill import DiscreteLighthill
    from biouuv.components.tail.parameters import DEFAULT_TAIL

    hydro = DiscreteLighthill(DEFAULT_TAIL)
    rng = np.random.default_rng(7)
    for _ in range(20):
        q, qd, qdd = rng.normal(0, 0.1, 4), rng.normal(0, 1, 4), rng.normal(0, 5, 4)
        u = rng.uniform(0.1, 3.0)
        loads = hydro.loads(q, qd, qdd, u)
        assert np.allclose(loads.velocity_position, hydro.velocity_position_loads(q, qd, u), rtol=1e-13, atol=1e-12)
        assert np.allclose(loads.total, hydro.joint_loads(q, qd, qdd, u), rtol=1e-13, atol=1e-12)
        assert np.isclose(loads.thrust, float(hydro.thrust(q, qd, u)), rtol=1e-13)
        assert np.isclose(loads.power, float(hydro.power(q, qd, u)), rtol=1e-13)
        side, yaw = hydro.hull_side_force_and_yaw_moment(q, qd, qdd, u)
        assert np.isclose(loads.link_forces.sum(), float(side), rtol=1e-12)
        assert np.isclose(loads.total[0], float(yaw), rtol=1e-12)
        assert np.isclose(loads.link_forces[3], float(hydro.fin_lateral_load(q, qd, qdd, u)[0]), rtol=1e-12)
