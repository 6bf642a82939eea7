"""Extended Kalman filter of the tail's joint states with an augmented disturbance torque (REFERENCE A3;
slides "Future Work": "Kalman filter implementation"; "Conclusions": "no sensor / servovalve dynamics").

State x = [q, q̇, d] ∈ ℝ¹² (joint angles [rad], rates [rad/s], joint-space load the model does not know
[N m]). The filter's model is the controller's :class:`~.model.TailModel` (with its own, possibly wrong,
parameters):

    M̂(q) q̈ = τ + d − b̂(q, q̇; U),   M̂ = Ĥ(q) + Λ̂,   b̂ = ĉ(q, q̇) + Ω̂ q̇ + Θ̂ q                   [N m]

so d gathers every load the model lacks: the caudal-fin disturbance τ_ext, and in the ±25 % cases the model
error itself (with M̂ = 0.75 M it is d = −0.25 τ + 0.75 τ_ext). τ is the actuator torque applied over the
sample (the controller's output, an input of the filter).

**Discrete model** (sample h, the communication step): d is held over each sample and changes at the samples
by a random step, the disturbance analogue of the discrete white-noise acceleration model (Bar-Shalom, Li &
Kirubarajan, *Estimation with Applications to Tracking and Navigation*, Wiley 2001, §6.3.2):

    x_{k+1} = F_h(x_k, τ_k) + G w_k,   w_k ~ N(0, Q_d),  G = [0 0 I]ᵀ
    y_k = [q_k; q̇_k] + v_k,            v_k ~ (0, R)  (the JointSensor's readings)

F_h is the local-linearisation step x + Γ(h) f(x), Γ = ∫₀ʰ e^{As} ds, A = ∂f/∂x at x (exact for the linear
model, where F_h is affine); Φ = e^{Ah} = I + A Γ propagates the covariance. Both come from the Taylor series
of e^{As}, summed until the terms fall below 1e-16 of the sum (9 terms at h = 1 ms, 14 at 10 ms), within a
fixed bound of :data:`TRANSITION_TERMS` (:func:`transition_matrices`).

**Jacobian** ∂f/∂x = [[0, I, 0], [A_q, A_v, M̂⁻¹], [0, 0, 0]] with A_q = −M̂⁻¹(Θ̂ + ∂(Ĥ q̈ + ĉ)/∂q) and
A_v = −M̂⁻¹(Ω̂ + ∂ĉ/∂q̇), the rigid terms in closed form (:func:`.rigid.inverse_dynamics_jacobians`); the
linear model (Ĥ(0), ĉ = 0) has none.

**Measurement noise R from the sensor** (:mod:`.sensor`): a reading is round((x + n)/Δ)·Δ with n uniform in
±NΔ, so the error is the dither n (variance (2NΔ)²/12 = N²Δ²/3) plus the rounding error, uniform in ±Δ/2
(variance Δ²/12). Because the dither spans a whole number 2N of levels the error's mean is zero at every x
and its variance, averaged over x, is exactly the sum; at a given x it lies within −Δ²/6 … +Δ²/12 of it
(0.13 % of R for the angles, 0.5 % for the rates; ``tests/tail/test_tail_kalman.py``):

    R_channel = Δ² (N²/3 + 1/12)      angles: (1.69·10⁻³ rad)², rates: (1.129·10⁻² rad/s)²

A fresh sample is drawn at every communication point, so v_k is white.

**Process noise Q_d from the loads the spec requires us to accept.** Bar-Shalom's rule for the
nearly-constant-velocity models (§6.3.2): the per-sample noise is the change the "constant" undergoes in a
sample, its standard deviation ½ to 1 times the largest rate of change times h. Here the constant is d, and
the largest unknown load the documents' spec must accept is the ±25 % model perturbation (slide "Controller
Design"): a model 25 % light (or heavy) is the truth × (1 ∓ ε), so the truth's torque differs from the
model's τ̂ by τ̂ ε/(1 − ε) = τ̂/3 at worst (−25 %; +25 % gives τ̂/5). Read as Bryson's rule reads the
controller's limits — as maxima — the per-sample change is bounded by the largest rate of that load:

    Q_d = diag(max_t |ε/(1 − ε) τ̂̇_i(t)|)² h²

with τ̂ the inverse dynamics of the filter's own model over one steady period of the reference trajectory
(:func:`unmodelled_load`; default model, 8 ft/s: 545, 431, 262, 105 N m/s). Nothing here is fitted to
the scenarios' results; README "Kalman filter" lists where they land for ε from 0.05 to 0.75 (Q_d × 0.025
to × 81), including ε = 0.15 (× 0.28, the root-mean-square reading with ε instead of ε/(1 − ε)), too slow.

The update is the Joseph form, P⁺ = (I − KH) P⁻ (I − KH)ᵀ + K R Kᵀ, which keeps P symmetric positive
definite. :meth:`TailKalmanFilter.correct` and :meth:`~TailKalmanFilter.predict` are pure functions of an
:class:`Estimate`, so an FMU can recompute the correction when its measurement input changes.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from biouuv.components import backend as xp

from .model import TailModel, solve_spd
from .parameters import N_LINKS
from .rigid import inverse_dynamics_jacobians
from .sensor import Converter
from .trajectory import DEFAULT_TRAJECTORY, ReferenceTrajectory

FloatArray = NDArray[np.float64]

N_STATES = 3 * N_LINKS
N_MEASURED = 2 * N_LINKS
MODEL_PERTURBATION = 0.25
"""ε: the model perturbation the disturbance state must accept (documents: "accept ±25 % model perturbations")."""


class Estimate(NamedTuple):
    """Mean x = [q, q̇, d] (12,) and covariance P (12, 12) of the filter's state."""

    x: FloatArray
    P: FloatArray

    @property
    def q(self) -> FloatArray:
        return self.x[:N_LINKS]

    @property
    def qd(self) -> FloatArray:
        return self.x[N_LINKS:N_MEASURED]

    @property
    def d(self) -> FloatArray:
        return self.x[N_MEASURED:]

    @property
    def sigma(self) -> FloatArray:
        """Standard deviations √diag(P) (12,)."""
        return xp.sqrt(xp.maximum(np.diag(self.P), 0.0))


def converter_variance(converter: Converter) -> float:
    """Δ² (N²/3 + 1/12): variance of a reading's error, dither plus rounding (module docstring)."""
    step, levels = converter.step, converter.noise_levels
    return step * step * (levels * levels / 3.0 + 1.0 / 12.0)


class UnmodelledLoad(NamedTuple):
    """Largest load a model perturbed by ±ε leaves unknown, per joint: ε/(1 − ε) max |τ̂| and max |τ̂̇|."""

    amplitude: FloatArray  # [N m]
    rate: FloatArray  # [N m/s]


class LoadBasis(NamedTuple):
    """τ̂ and τ̂̇ over one steady period by powers of the speed: ``torque[k]``, ``rate[k]`` (samples, 4) are the
    coefficients of U^k (k = 0, 1, 2), so τ̂(U) = τ̂₀ + U τ̂₁ + U² τ̂₂
    (:meth:`.model.TailModel.inverse_dynamics_by_speed`)."""

    torque: FloatArray  # (3, samples, 4)
    rate: FloatArray  # (3, samples, 4)


def load_basis(model: TailModel, trajectory: ReferenceTrajectory = DEFAULT_TRAJECTORY, samples: int = 256) -> LoadBasis:
    """The speed-independent parts of ``model``'s inverse dynamics τ̂ and of its time derivative τ̂̇ over one
    steady period of ``trajectory`` (numbers only).

    The derivative is spectral (the motion is periodic and smooth: the FFT derivative is exact to round-off at
    256 samples), applied to each part (it is linear).
    """
    _, q, qd, qdd = trajectory.steady_period(samples)
    parts = np.array([model.inverse_dynamics_by_speed(a, b, c) for a, b, c in zip(q, qd, qdd, strict=True)])
    torque = np.ascontiguousarray(np.moveaxis(parts, 1, 0))  # (3, samples, 4)
    omega_k = 2.0 * np.pi * np.fft.rfftfreq(samples, d=trajectory.period / samples)
    rate = np.fft.irfft(1j * omega_k[None, :, None] * np.fft.rfft(torque, axis=1), n=samples, axis=1)
    return LoadBasis(torque, np.ascontiguousarray(rate))


def _peak(parts: FloatArray, U: float) -> FloatArray:
    """max over the samples of |parts₀ + U parts₁ + U² parts₂|, per joint (a max is exact in any order)."""
    values = np.abs(parts[0] + U * parts[1] + (U * U) * parts[2])
    if not xp.is_symbolic(values):
        return values.max(axis=0)
    peak = values[0]
    for row in values[1:]:
        peak = xp.maximum(peak, row)
    return peak


def load_from_basis(
    basis: LoadBasis, U: float, perturbation: float = MODEL_PERTURBATION, scale: float = 1.0
) -> UnmodelledLoad:
    """ε/(1 − ε) · scale · max_t |τ̂_i| and the same of τ̂̇ at speed U [m/s], from :func:`load_basis`.

    ``scale`` is a factor on every mass, inertia and ρ of the basis's model (``model_error``): the inverse
    dynamics is linear in them (H, c, Λ, Ω₁, Θ₂ all scale with them), so the scaled model's load is ``scale``
    times the unscaled one's — what lets the native twin take the basis from the build (its tail parameters
    structural) and still accept any ``model_error``, ``U`` and ε at initialisation.
    """
    if not xp.is_symbolic(perturbation) and not 0.0 <= perturbation < 1.0:
        raise ValueError(f"unmodelled_load: perturbation must lie in [0, 1), got {perturbation}")
    share = scale * (perturbation / (1.0 - perturbation))
    return UnmodelledLoad(share * _peak(basis.torque, U), share * _peak(basis.rate, U))


def unmodelled_load(
    model: TailModel,
    U: float,
    perturbation: float = MODEL_PERTURBATION,
    trajectory: ReferenceTrajectory = DEFAULT_TRAJECTORY,
    samples: int = 256,
) -> UnmodelledLoad:
    """ε/(1 − ε) max_t |τ̂_i| and ε/(1 − ε) max_t |τ̂̇_i| over one steady period of ``trajectory``.

    τ̂ is ``model``'s inverse dynamics at speed U [m/s] (:func:`load_basis`, :func:`load_from_basis`).
    """
    return load_from_basis(load_basis(model, trajectory, samples), U, perturbation)


TRANSITION_TERMS = 16
"""Bound on the Taylor series of :func:`transition_matrices` (its ``max_terms``): the tail's filter needs 9 terms
at h = 1 ms, 10 at 2 ms, 12 at 5 ms, 14 at 10 ms (every model_error of the scenarios), so h up to ~12 ms fits."""


def transition_matrices(
    a: FloatArray, h: float, rtol: float = 1e-16, max_terms: int = TRANSITION_TERMS
) -> tuple[FloatArray, ...]:
    """(Φ = e^{Ah}, Γ = ∫₀ʰ e^{As} ds) from the Taylor series Γ = h Σ_j (Ah)^j/(j+1)!, Φ = I + A Γ.

    Summed until a term's Frobenius norm falls below rtol·h (|Γ| ≈ h), with at most ``max_terms`` terms.
    Numbers stop at that term; symbols (the native twin) compute all ``max_terms`` terms and keep the sum once
    converged (``backend.choose``), so both flavours add the same terms. Not converged within the bound: an
    error for numbers, NaN (a discarded step) for symbols. A fixed count would need the bound for the
    largest ‖Ah‖ at every step and lose the exact stop of the pythonfmu flavour; a bound keeps both.
    The products and sums run in index order (:func:`backend.dot`).
    """
    n = a.shape[0]
    a = xp.asarray(a)
    eye = np.eye(n)
    ah = _times(a, h)
    term = _times(ah, 0.5 * h)
    gamma = _times(eye, h) + term
    limit = (rtol * h) * (rtol * h)
    converged: object = False
    for j in range(2, max_terms):
        term = xp.dot(term, ah) * (1.0 / (j + 1))
        gamma = xp.choose(converged, lambda g=gamma: g, lambda g=gamma, t=term: g + t)
        flat = term.ravel()
        small = xp.dot(flat, flat) <= limit
        converged = xp.choose(converged, lambda: 1.0, lambda s=small: s)
        if not xp.is_symbolic(converged) and converged:
            return eye + xp.dot(a, gamma), gamma
    if not xp.is_symbolic(converged):
        raise ValueError(f"transition_matrices: the series did not converge in {max_terms} terms (h = {h} s too large)")
    # not converged: NaN on Γ's diagonal (Γ_ii ≈ h > 0, so + 0.0 leaves it), which every x + Γ f then carries
    failed = xp.choose(converged, lambda: 0.0, lambda: math.nan)
    gamma = gamma.copy()
    for i in range(n):
        gamma[i, i] = gamma[i, i] + failed
    return eye + xp.dot(a, gamma), gamma


def _times(m: np.ndarray, s: object) -> np.ndarray:
    """m · s elementwise; traced, the entries that are the number 0 stay 0 (the Jacobian's empty blocks, which
    :func:`backend.dot` then skips; numerically 0 · s = 0 for the finite s here)."""
    if not xp.is_symbolic(m, s):
        return m * s
    out = np.asarray(m, dtype=object).copy()
    for idx, v in np.ndenumerate(out):
        if not (isinstance(v, float | int) and v == 0.0):
            out[idx] = v * s
    return out


def _as_object_if(value: FloatArray, symbolic: bool) -> np.ndarray:
    return value.astype(object) if symbolic else value


class TailKalmanFilter:
    """EKF on [q, q̇, d] for the tail (module docstring); the ``JointKalmanFilter`` FMU's physics.

    Args:
        model: the filter's model (the controller's, e.g. ``TailModel(DEFAULT_TAIL.scaled(0.75))``).
        angle_variance, rate_variance: R of each angle [rad²] and rate [rad²/s²] channel
            (:func:`converter_variance`).
        load_rate: √(Q_d)/h per joint [N m/s] (:func:`unmodelled_load`).

    Every product and sum runs in index order (:func:`backend.dot`, the written-out Cholesky), so the native
    twin (the same code traced) takes the same operations.
    """

    def __init__(self, model: TailModel, angle_variance: float, rate_variance: float, load_rate: ArrayLike) -> None:
        self.model = model
        self._r_diag = xp.array([angle_variance] * N_LINKS + [rate_variance] * N_LINKS)
        self.R = np.diag(self._r_diag)
        self.load_rate = xp.asarray(load_rate).reshape(N_LINKS)
        if not xp.is_symbolic(self._r_diag, self.load_rate) and (
            np.any(self._r_diag <= 0.0) or np.any(self.load_rate < 0.0)
        ):
            raise ValueError("TailKalmanFilter: the measurement variances must be > 0 and the load rates >= 0")

    def initial(self, q: ArrayLike, qd: ArrayLike, sigma: ArrayLike) -> Estimate:
        """Prior at the start: mean [q, q̇, 0], P = diag(sigma²) (sigma: 12 standard deviations)."""
        x = np.concatenate((xp.asarray(q), xp.asarray(qd), np.zeros(N_LINKS)))
        sigma = xp.asarray(sigma)
        return Estimate(x, np.diag(sigma * sigma))

    def process_noise(self, h: float) -> FloatArray:
        """G Q_d Gᵀ (12, 12) with Q_d = diag(load_rate² h²)."""
        q = xp.zeros((N_STATES, N_STATES), like=(self.load_rate, h))
        step = self.load_rate * h
        q[N_MEASURED:, N_MEASURED:] = np.diag(step * step)
        return q

    def derivative_and_jacobian(self, x: FloatArray, tau: ArrayLike, U: float) -> tuple[FloatArray, FloatArray]:
        """(f(x) = ẋ, A = ∂f/∂x) for the held torque τ [N m] at speed U [m/s] (module docstring)."""
        n = N_LINKS
        q, qd, d = x[:n], x[n : 2 * n], x[2 * n :]
        model = self.model
        m, bias = model.mass_matrix_and_bias(q, qd, U)
        _, omega, theta = model.hydro.matrices(U)
        # one Cholesky solve for q̈ and M̂⁻¹ (a first pass for q̈, which the rigid Jacobians need)
        qdd = solve_spd(m, xp.asarray(tau) + d - bias)

        def rigid() -> tuple[FloatArray, FloatArray]:
            d_q, d_qd = inverse_dynamics_jacobians(q, qd, qdd, model.params)
            return theta + d_q, omega + d_qd

        stiffness, damping = xp.choose(model.linear, lambda: (theta, omega), rigid)
        m_inv = solve_spd(m, np.eye(n))
        a = xp.zeros((N_STATES, N_STATES), like=(m_inv, stiffness, damping))
        a[:n, n : 2 * n] = np.eye(n)
        a[n : 2 * n, :n] = -xp.dot(m_inv, stiffness)
        a[n : 2 * n, n : 2 * n] = -xp.dot(m_inv, damping)
        a[n : 2 * n, 2 * n :] = m_inv
        return np.concatenate((qd, qdd, np.zeros(n))), a

    def predict(self, estimate: Estimate, tau: ArrayLike, U: float, h: float) -> Estimate:
        """Prior at t + h from the posterior at t, τ held over the sample."""
        f, a = self.derivative_and_jacobian(estimate.x, tau, U)
        phi, gamma = transition_matrices(a, h)
        p = xp.dot(xp.dot(phi, estimate.P), phi.T) + self.process_noise(h)
        return Estimate(estimate.x + xp.dot(gamma, f), 0.5 * (p + p.T))

    def correct(self, prior: Estimate, q_meas: ArrayLike, qd_meas: ArrayLike) -> tuple[Estimate, float]:
        """(posterior, NIS) from the prior and one reading (Joseph form); NIS = νᵀ S⁻¹ ν, ν the innovation."""
        m = N_MEASURED
        nu = np.concatenate((xp.asarray(q_meas), xp.asarray(qd_meas))) - prior.x[:m]
        p = prior.P
        solved = solve_spd(p[:m, :m] + self.R, np.column_stack((p[:m, :], nu)))  # S⁻¹ [H P, ν]
        gain = solved[:, :N_STATES].T  # K = P Hᵀ S⁻¹ (12, 8)
        i_kh = _as_object_if(np.eye(N_STATES), xp.is_symbolic(gain))
        i_kh[:, :m] -= gain
        post = xp.dot(xp.dot(i_kh, p), i_kh.T) + xp.dot(gain * self._r_diag, gain.T)
        nis = xp.scalar(xp.dot(nu, solved[:, N_STATES]))
        return Estimate(prior.x + xp.dot(gain, nu), 0.5 * (post + post.T)), nis


def nees(x_true: ArrayLike, estimate: Estimate) -> float:
    """Normalised estimation error squared (x − x̂)ᵀ P⁻¹ (x − x̂) (χ² with 12 degrees of freedom if consistent)."""
    e = np.asarray(x_true, dtype=float) - estimate.x
    return float(xp.dot(e, solve_spd(estimate.P, e)))
