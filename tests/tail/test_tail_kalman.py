"""The tail's extended Kalman filter (components/tail/kalman.py): the noise covariances from the sensor, the
discretisation and Jacobians against independent computations, and consistency — Monte Carlo runs over
seeds on a truth that matches the filter's noise model, average NEES inside its χ² bounds — plus the
FMU through the master replayed against the physics class."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sl
from scipy.stats import chi2
from support import SCENARIOS

from biouuv.components.tail.control import bryson_lqr_gains, computed_torque
from biouuv.components.tail.kalman import (
    TailKalmanFilter,
    converter_variance,
    nees,
    transition_matrices,
    unmodelled_load,
)
from biouuv.components.tail.model import TailModel
from biouuv.components.tail.parameters import DEFAULT_SPEED as U
from biouuv.components.tail.parameters import DEFAULT_TAIL
from biouuv.components.tail.rigid import christoffel_matrix, inertia_and_coriolis, inverse_dynamics_jacobians
from biouuv.components.tail.sensor import ANGLE_CONVERTER, RATE_CONVERTER
from biouuv.components.tail.trajectory import DEFAULT_TRAJECTORY
from biouuv.cosim.engine import RunOptions, run_scenario
from biouuv.cosim.recorder import read_results
from biouuv.scenario import load_scenario

H = 1e-3
KP, KD = bryson_lqr_gains(0.003, 0.019, 10.0)


def _filter(model: TailModel, r_scale: float = 1.0) -> tuple[TailKalmanFilter, np.ndarray]:
    load = unmodelled_load(model, U)
    rq, rv = converter_variance(ANGLE_CONVERTER), converter_variance(RATE_CONVERTER)
    kf = TailKalmanFilter(model, r_scale * rq, r_scale * rv, load.rate)
    sigma0 = np.concatenate(([3.0 * np.sqrt(rq)] * 4, [3.0 * np.sqrt(rv)] * 4, load.amplitude))
    return kf, sigma0


# ---- the noise model ----------------------------------------------------------------------------------
@pytest.mark.parametrize("converter", [ANGLE_CONVERTER, RATE_CONVERTER], ids=["angle", "rate"])
def test_measurement_variance_is_dither_plus_rounding(converter):
    """R = Δ²(N²/3 + 1/12): the error of a reading, computed over the uniform dither by quadrature, for true
    values across one level (the error's moments depend on x only through its place within a level). The
    mean is 0 at every x (the dither spans a whole number of levels); the variance averaged over x is R, and
    at a given x it stays within [R − Δ²/6, R + Δ²/12] (0.13 % of R for the angles, 0.5 % for the rates)."""
    step, levels = converter.step, converter.noise_levels
    unit_noise = (np.arange(200_000) + 0.5) / 200_000 * 2.0 - 1.0  # quadrature over n ∈ [−NΔ, NΔ]
    variances = []
    for frac in np.arange(40) / 40:
        x = 37.0 * step + frac * step
        err = converter.quantise(np.full_like(unit_noise, x), unit_noise) - x
        assert abs(err.mean()) < 1e-4 * step
        variances.append(err.var())
    r = converter_variance(converter)
    assert r == pytest.approx(step**2 * (levels**2 / 3 + 1 / 12))
    assert np.mean(variances) == pytest.approx(r, rel=1e-5)
    assert min(variances) >= r - step**2 / 6 * (1 + 1e-3) and max(variances) <= r + step**2 / 12 * (1 + 1e-3)


def test_unmodelled_load_is_a_third_of_the_model_torque_at_the_tail_beat():
    """ε/(1 − ε) = 1/3 of the model's torque amplitudes (README: 260.6, 206.1, 125.1, 50.3 N m), and the
    rate of a load dominated by the 1 Hz tail beat is about 2π times its amplitude (harmonics add a little)."""
    load = unmodelled_load(TailModel(), U)
    _, q, qd, qdd = DEFAULT_TRAJECTORY.steady_period(256)
    tau = np.array([TailModel().inverse_dynamics(a, b, c, U) for a, b, c in zip(q, qd, qdd, strict=True)])
    assert load.amplitude == pytest.approx(np.abs(tau).max(axis=0) / 3.0)
    assert load.amplitude == pytest.approx(np.array([260.6, 206.1, 125.1, 50.3]) / 3.0, rel=2e-3)
    ratio = load.rate / load.amplitude
    assert np.all(ratio > 2 * np.pi * 0.99) and np.all(ratio < 2 * np.pi * 1.1)
    lighter = unmodelled_load(TailModel(DEFAULT_TAIL.scaled(0.75)), U)  # the −25 % model's own torques
    assert lighter.rate == pytest.approx(0.75 * load.rate, rel=1e-9)


# ---- discretisation and Jacobians ---------------------------------------------------------------------
def test_transition_matrices_match_the_matrix_exponential():
    kf, _ = _filter(TailModel())
    x = np.concatenate((DEFAULT_TRAJECTORY(2.3)[0], DEFAULT_TRAJECTORY(2.3)[1], [5.0, -3.0, 2.0, 1.0]))
    _, a = kf.derivative_and_jacobian(x, np.array([100.0, 50.0, 20.0, 10.0]), U)
    for h in (1e-3, 4e-3):
        phi, gamma = transition_matrices(a, h)
        aug = sl.expm(np.block([[a, np.eye(12)], [np.zeros((12, 24))]]) * h)  # [[Φ, Γ], [0, I]]
        assert np.abs(phi - aug[:12, :12]).max() <= 1e-12 * np.abs(aug[:12, :12]).max()
        assert np.abs(gamma - aug[:12, 12:]).max() <= 1e-12 * np.abs(aug[:12, 12:]).max()


@pytest.mark.parametrize("linear", [False, True], ids=["nonlinear", "linear"])
def test_jacobian_matches_finite_differences(linear):
    kf, _ = _filter(TailModel(linear=linear))
    q, qd, _ = DEFAULT_TRAJECTORY(2.3)
    x = np.concatenate((q, qd, [5.0, -3.0, 2.0, 1.0]))
    tau = np.array([100.0, 50.0, 20.0, 10.0])
    _, a = kf.derivative_and_jacobian(x, tau, U)
    fd = np.zeros((12, 12))
    for k in range(12):
        dx = np.zeros(12)
        dx[k] = 1e-6
        fd[:, k] = (
            kf.derivative_and_jacobian(x + dx, tau, U)[0] - kf.derivative_and_jacobian(x - dx, tau, U)[0]
        ) / 2e-6
    assert np.abs(fd - a).max() <= 1e-7 * np.abs(a).max()


def test_rigid_inverse_dynamics_jacobians_match_finite_differences_and_the_christoffel_matrix():
    p = DEFAULT_TAIL
    q, qd, qdd = np.array([0.1, -0.12, 0.14, 0.16]), np.array([0.6, 1.0, -0.9, 0.8]), np.array([3.0, -2.0, 5.0, 7.0])

    def tau(qq, qqd):
        h, c = inertia_and_coriolis(qq, qqd, p)
        return h @ qdd + c

    d_q, d_qd = inverse_dynamics_jacobians(q, qd, qdd, p)
    eye = np.eye(4) * 1e-6
    fd_q = np.column_stack([(tau(q + e, qd) - tau(q - e, qd)) / 2e-6 for e in eye])
    fd_qd = np.column_stack([(tau(q, qd + e) - tau(q, qd - e)) / 2e-6 for e in eye])
    assert np.abs(d_q - fd_q).max() <= 1e-7 * np.abs(d_q).max()
    assert np.abs(d_qd - fd_qd).max() <= 1e-7 * np.abs(d_qd).max()
    assert np.abs(d_qd - 2.0 * christoffel_matrix(q, qd, p)).max() <= 1e-14 * np.abs(d_qd).max()


# ---- consistency: Monte Carlo over seeds --------------------------------------------------------------
def _linear_truth(model: TailModel) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of the linear tail with the load held over the sample (scipy's expm, not the
    filter's series): x⁺ = Φ x + Γ_τ τ, written from the physics (M(0), Ω, Θ) independently of the filter."""
    m_inv = np.linalg.inv(model.mass_matrix(np.zeros(4)))
    _, omega, theta = model.hydro.matrices(U)
    big = np.zeros((16, 16))
    big[:4, 4:8] = np.eye(4)
    big[4:8, :4], big[4:8, 4:8], big[4:8, 8:12], big[4:8, 12:] = -m_inv @ theta, -m_inv @ omega, m_inv, m_inv
    e = sl.expm(big * H)
    return e[:12, :12], e[:12, 12:]


def _rk4_truth(model: TailModel, x: np.ndarray, tau: np.ndarray, substeps: int = 4) -> np.ndarray:
    """One sample of the nonlinear tail (H(q), Coriolis, Lighthill) with τ + d held, by RK4 sub-steps."""
    q, qd, d = x[:4], x[4:8], x[8:]
    dt = H / substeps

    def acc(a, b):
        return model.acceleration(a, b, tau + d, U)

    for _ in range(substeps):
        a1 = acc(q, qd)
        q2, qd2 = q + 0.5 * dt * qd, qd + 0.5 * dt * a1
        a2 = acc(q2, qd2)
        q3, qd3 = q + 0.5 * dt * qd2, qd + 0.5 * dt * a2
        a3 = acc(q3, qd3)
        q4, qd4 = q + dt * qd3, qd + dt * a3
        a4 = acc(q4, qd4)
        q, qd = q + dt / 6 * (qd + 2 * qd2 + 2 * qd3 + qd4), qd + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
    return np.concatenate((q, qd, d))


def _monte_carlo(linear: bool, sensor: str, runs: int, steps: int, t0: float, r_scale: float = 1.0, seed: int = 0):
    """Per-step run-averaged NEES and NIS of the filter in the loop (computed torque on its estimates, the
    load estimate cancelled, as in the scenarios) on a truth with the filter's own noise model:
    x₀ ~ N(x̂₀, P₀), the load a random walk with the filter's Q_d, measurements with its R (Gaussian, or
    the real converters' uniform dither and rounding)."""
    model = TailModel(linear=linear)
    kf, sigma0 = _filter(model, r_scale)
    rq, rv = converter_variance(ANGLE_CONVERTER), converter_variance(RATE_CONVERTER)
    sd_meas = np.sqrt([rq] * 4 + [rv] * 4)
    phi, gamma = _linear_truth(model)
    rng = np.random.default_rng(seed)
    q0, qd0, _ = DEFAULT_TRAJECTORY(t0)
    avg_nees, avg_nis = np.zeros(steps), np.zeros(steps)
    for _ in range(runs):
        est = kf.initial(q0, qd0, sigma0)
        x = est.x + sigma0 * rng.standard_normal(12)
        for k in range(steps):
            if sensor == "gaussian":
                y = x[:8] + sd_meas * rng.standard_normal(8)
            else:
                y = np.concatenate(
                    (
                        ANGLE_CONVERTER.quantise(x[:4], rng.uniform(-1, 1, 4)),
                        RATE_CONVERTER.quantise(x[4:8], rng.uniform(-1, 1, 4)),
                    )
                )
            post, nis = kf.correct(est, y[:4], y[4:])
            avg_nees[k] += nees(x, post) / runs
            avg_nis[k] += nis / runs
            q_ref, qd_ref, qdd_ref = DEFAULT_TRAJECTORY(t0 + k * H)
            tau, _ = computed_torque(model, post.q, post.qd, q_ref, qd_ref, qdd_ref, U, KP, KD, post.d)
            est = kf.predict(post, tau, U, H)
            x = phi @ x + gamma @ tau if linear else _rk4_truth(model, x, tau)
            x[8:] += kf.load_rate * H * rng.standard_normal(4)
    return avg_nees, avg_nis


def _chi2_band(dof: int, runs: int, level: float = 0.95) -> tuple[float, float]:
    lo, hi = chi2.ppf([(1 - level) / 2, (1 + level) / 2], dof * runs) / runs
    return float(lo), float(hi)


def _share_inside(average: np.ndarray, dof: int, runs: int) -> tuple[float, bool]:
    """(share of the steps whose run-average lies in its 95 % χ² band, whether the overall mean does)."""
    lo, hi = _chi2_band(dof, runs)
    inside = float(np.mean((average >= lo) & (average <= hi)))
    print(f"dof {dof}: mean {average.mean():.3f}, {inside:.1%} of the steps in [{lo:.2f}, {hi:.2f}]")
    return inside, bool(lo <= average.mean() <= hi)


def test_filter_is_consistent_on_the_linear_tail_with_gaussian_noise():
    """The textbook test (Bar-Shalom et al. 2001, §5.4.2): 30 runs × 200 steps; the run-averaged NEES at each
    step is χ²(12·30)/30 if the filter is consistent — about 95 % of the steps inside the 95 % band
    [10.3, 13.8]; the same for NIS with 8 degrees of freedom."""
    avg_nees, avg_nis = _monte_carlo(linear=True, sensor="gaussian", runs=30, steps=200, t0=0.0)
    inside, mean_ok = _share_inside(avg_nees, 12, 30)
    assert inside >= 0.9 and mean_ok
    inside, mean_ok = _share_inside(avg_nis, 8, 30)
    assert inside >= 0.9 and mean_ok


def test_filter_is_consistent_on_the_nonlinear_tail_with_the_real_quantised_sensors():
    """The EKF on the nonlinear tail (H(q), Coriolis) mid-stroke from t = 2 s, the measurements from the
    JointSensor's converters (uniform dither, rounding): R derived from the quantisation step and the noise
    levels keeps the NEES in its band. 10 runs × 150 steps."""
    avg_nees, _ = _monte_carlo(linear=False, sensor="converters", runs=10, steps=150, t0=2.0)
    inside, mean_ok = _share_inside(avg_nees, 12, 10)
    assert inside >= 0.9 and mean_ok


@pytest.mark.parametrize("r_scale", [0.5, 3.0], ids=["R_halved", "R_from_the_noise_bound"])
def test_the_consistency_test_rejects_a_misderived_measurement_noise(r_scale):
    """The test can fail: R halved, or taken as (NΔ)² (the noise bound read as σ: 3× too large), puts the
    average NEES far outside the band (measured 19.2 and 6.0 against [9.2, 15.2] at 10 runs)."""
    avg_nees, _ = _monte_carlo(linear=True, sensor="gaussian", runs=10, steps=100, t0=0.0, r_scale=r_scale)
    inside, mean_ok = _share_inside(avg_nees, 12, 10)
    assert inside < 0.2 and not mean_ok


def test_a_constant_unknown_load_is_estimated_and_cancelled():
    """A constant load on the exact linear tail, no noise: the load state converges to it, and with d̂
    cancelled the loop tracks over the last period as it does without the load, the difference below 1 % of
    the error the load leaves when d̂ is not cancelled (the augmented state's purpose)."""
    model = TailModel(linear=True)
    phi, gamma = _linear_truth(model)
    steps = 2000

    def run(load: np.ndarray, cancel: bool) -> tuple[np.ndarray, np.ndarray]:
        kf, sigma0 = _filter(model)
        est = kf.initial(np.zeros(4), np.zeros(4), sigma0)
        x = np.concatenate((np.zeros(8), load))
        errors = []
        for k in range(steps):
            post, _ = kf.correct(est, x[:4], x[4:8])
            q_ref, qd_ref, qdd_ref = DEFAULT_TRAJECTORY(k * H)
            errors.append(x[:4] - q_ref)
            d_hat = post.d if cancel else None
            tau, _ = computed_torque(model, post.q, post.qd, q_ref, qd_ref, qdd_ref, U, KP, KD, d_hat)
            est = kf.predict(post, tau, U, H)
            x = phi @ x + gamma @ tau
        return post.d, np.abs(np.array(errors[-1000:])).max(axis=0)

    load = np.array([40.0, -25.0, 10.0, 16.9])
    d_hat, with_load = run(load, cancel=True)
    _, without_load = run(np.zeros(4), cancel=True)
    _, uncancelled = run(load, cancel=False)
    assert d_hat == pytest.approx(load, abs=1e-6 * np.abs(load).max())
    assert np.all(np.abs(with_load - without_load) <= 0.01 * uncancelled)
    assert np.all(uncancelled > 1e-4)  # the load matters: 1e-4 to 1e-2 rad without the cancellation


# ---- the FMU through the master ------------------------------------------------------------------------
def test_fmu_in_the_loop_equals_the_filter_replayed_on_its_recorded_inputs(fmu_dir, tmp_path):
    """vcuuv_kalman_noise_disturbance through the master for 0.3 s: feeding the recorded measurements and
    controller torques to the physics class step by step (the correction with the measurement of t_n, the
    prediction with the torque of t_n) reproduces the FMU's estimates — the FMU adds no delay of its own."""
    out = tmp_path / "kf"
    result = run_scenario(
        load_scenario(SCENARIOS / "vcuuv_kalman_noise_disturbance.yaml"),
        RunOptions(out_dir=out, plot=False, progress=False, stop=0.3),
    )
    assert result.status in ("ok", "check_failed"), result.summary["error"]
    data = read_results(out / "results.csv")
    n = len(data["time"])
    col = lambda name: np.column_stack([data[f"{name}[{i}]"] for i in range(1, 5)])  # noqa: E731
    y_q, y_qd, tau, q_hat, d_hat = col("sensor.q"), col("sensor.qd"), col("ctrl.tau"), col("kf.q"), col("kf.tau_dist")
    model = TailModel()
    load = unmodelled_load(model, U)
    kf = TailKalmanFilter(model, converter_variance(ANGLE_CONVERTER), converter_variance(RATE_CONVERTER), load.rate)
    est = kf.initial(np.zeros(4), np.zeros(4), np.concatenate(([0.3] * 4, [4.0] * 4, load.amplitude)))
    for k in range(n):
        post, _ = kf.correct(est, y_q[k], y_qd[k])
        assert post.q == pytest.approx(q_hat[k], abs=1e-12)
        assert post.d == pytest.approx(d_hat[k], abs=1e-9)
        est = kf.predict(post, tau[k], U, H)
