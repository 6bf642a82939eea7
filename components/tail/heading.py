"""Heading control of the free-swimming VCUUV through its tail (README "VCUUV free swimming").

**Actuation: a bias on the joint trajectory.** The controller adds b_i(t) = w_i δ(t) to each joint's reference
q_ref,i = a_i sin(ω t + φ_i). In Lighthill's theory the only lateral force the tail sheds on average is
−U m_a(L) w̄(L) at the trailing edge (:meth:`.lighthill.DiscreteLighthill.bridge_loads`), and the period mean of
w(L) = h_t + U θ_L is U θ̄_L + (the hull's mean sideslip and yaw at the TE): a stroke of any shape enters only
through its mean trailing-edge slope θ̄_L = Σ b_i = δ. An asymmetric stroke (different amplitudes on the two
sides) therefore steers exactly as much as the bias of its mean slope, and costs stroke range; a bias keeps
the documents' stroke intact. δ > 0 bends the tail to starboard, whose shedding force to port turns the
vehicle to starboard (ψ increases).

**Limits.** The actuators' range is taken as |q_i| ≤ q_max = 0.3 rad for every joint (estimate: the
documents' "0.3 rad (caudal max)"). Each joint gets the share of the bias that its spare range allows,
w_i = (q_max − a_i) / Σ_k (q_max − a_k), so every joint reaches its limit together at δ_max = Σ (q_max − a_i)
(0.579 rad with the documents' amplitudes): |q_ref,i| ≤ a_i + w_i |δ| ≤ q_max.

**Law.** The hull's heading and yaw rate recoil at the tail-beat frequency (±2° at 1 Hz); the law uses their
running means over one tail-beat period, ψ̄ and r̄, which cancel the beat and its harmonics exactly:

    δ_c = sat(K_ψ (ψ_ref − ψ̄) − K_r r̄, ±δ_max)

and the bias follows δ_c through a critically damped second-order filter, δ̈ = ω_f² (δ_c − δ) − 2 ω_f δ̇, whose
δ, δ̇, δ̈ (integrated exactly over each step) give the tail controller's reference rates and accelerations
(computed torque needs q̈_ref), and whose non-negative impulse response keeps |δ| ≤ δ_max.

The gains come from :func:`design_gains` on the linear sway–yaw model (:func:`nomoto_model`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from biouuv.components import backend as xp
from biouuv.units import DEG

from .hull import HullModel, TailCoupling, tail_coupling
from .lighthill import DiscreteLighthill
from .trajectory import AMPLITUDES_DEG
from .window import RunningWindow

FloatArray = NDArray[np.float64]

Q_MAX = 0.3
"""Actuator range |q_i| ≤ 0.3 rad (estimate, the documents' "0.3 rad (caudal max)")."""


def bias_weights(amplitudes: ArrayLike, q_max: float = Q_MAX) -> tuple[FloatArray, float]:
    """(w (4,), δ_max): the share of the bias per joint, ∝ its spare range q_max − a_i, and the largest bias."""
    spare = q_max - np.abs(np.asarray(amplitudes, dtype=float))
    if np.any(spare <= 0.0):
        raise ValueError(f"the stroke amplitudes {amplitudes} leave no range below q_max = {q_max} rad")
    return spare / spare.sum(), float(spare.sum())


DEFAULT_WEIGHTS, DEFAULT_BIAS_LIMIT = bias_weights(np.asarray(AMPLITUDES_DEG) * DEG)


class FilterState(NamedTuple):
    """The bias filter's output: δ [rad], δ̇ [rad/s], δ̈ [rad/s²]."""

    value: float
    rate: float
    acceleration: float


def critically_damped_step(value: float, rate: float, target: float, omega: float, h: float) -> FilterState:
    """Exact step of δ̈ = ω²(δ_c − δ) − 2ω δ̇ over h with δ_c = ``target`` held.

    With e = δ − δ_c: e(t) = (e₀ + (ė₀ + ω e₀) t) e^{−ωt}, ė(t) = (ė₀ − ω (ė₀ + ω e₀) t) e^{−ωt}.
    """
    e0 = value - target
    b = rate + omega * e0
    decay = xp.exp(-omega * h)
    e = (e0 + b * h) * decay
    ed = (rate - omega * b * h) * decay
    return FilterState(target + e, ed, -omega * omega * e - 2.0 * omega * ed)


@dataclass(frozen=True)
class HeadingGains:
    """K_ψ [rad bias / rad heading error], K_r [rad bias / (rad/s)], the filter's ω_f [rad/s] and the averaging
    window [s] (one tail-beat period)."""

    k_psi: float
    k_r: float
    filter_omega: float = 4.0
    window: float = 1.0


class HeadingLaw:
    """The law of the module docstring, stepped once per communication step (the FMU's and the tests' core)."""

    def __init__(
        self,
        gains: HeadingGains,
        weights: ArrayLike = DEFAULT_WEIGHTS,
        bias_limit: float = DEFAULT_BIAS_LIMIT,
    ) -> None:
        self.gains = gains
        self.weights = np.asarray(weights, dtype=float)
        self.bias_limit = float(bias_limit)
        self.window = RunningWindow(gains.window, 2)
        self.command = 0.0
        self.bias = FilterState(0.0, 0.0, 0.0)

    def means(self) -> tuple[float, float]:
        """(ψ̄, r̄) over the last window (zeros before the first sample)."""
        m = self.window.mean()
        return xp.scalar(m[0]), xp.scalar(m[1])

    def step(self, h: float, psi: float, r: float, psi_ref: float) -> FilterState:
        """Take the hull's ψ, r of this communication point, update δ_c, advance the bias filter over h."""
        self.window.add(xp.array([psi, r]), h)
        psi_avg, r_avg = self.means()
        g = self.gains
        raw = g.k_psi * (psi_ref - psi_avg) - g.k_r * r_avg
        self.command = xp.scalar(xp.clip(raw, -self.bias_limit, self.bias_limit))
        self.bias = critically_damped_step(self.bias.value, self.bias.rate, self.command, g.filter_omega, h)
        return self.bias

    def biased_reference(
        self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(q + w δ, q̇ + w δ̇, q̈ + w δ̈) for the tail's reference."""
        w, b = self.weights, self.bias
        return (
            xp.asarray(q) + w * b.value,
            xp.asarray(qd) + w * b.rate,
            xp.asarray(qdd) + w * b.acceleration,
        )


# ---- design on the linear sway–yaw model ---------------------------------------------------------------
class NomotoModel(NamedTuple):
    """Linear sway–yaw dynamics of the vehicle swimming straight at U with a constant bias δ (the stroke's
    mean effect; the beat averaged out): M [v̇, ṙ] = A [v, r] + B δ, and its first-order yaw summary
    r(s)/δ(s) ≈ K / (1 + T s) (Nomoto)."""

    speed: float  # U [m/s]
    mass: FloatArray  # (2, 2)
    a: FloatArray  # (2, 2)
    b: FloatArray  # (2,)
    gain: float  # K = steady r / δ [1/s]
    time_constant: float  # T [s]: of the slowest stable mode
    eigenvalues: FloatArray  # of M⁻¹ A [1/s]


def nomoto_model(
    hull: HullModel, hydro: DiscreteLighthill, speed: float, weights: ArrayLike = DEFAULT_WEIGHTS
) -> NomotoModel:
    """Linearise the hull's Kirchhoff equations (:class:`.hull.HullModel`) with the tail held in a static shape
    q = w δ (q̇ = 0) at surge speed U, by central differences in (v, r, δ): the lateral momentum
    p_lat(v, r) = M [v, r] and its rate ṗ_lat = A [v, r] + B δ (the stroke's oscillation left out)."""
    weights = np.asarray(weights, dtype=float)
    zero = np.zeros_like(weights)
    step = 1e-6

    def coupling(v: float, r: float, delta: float) -> TailCoupling:
        base = hull.bridge_motion((speed, v, r), (0.0, 0.0, 0.0)).base
        return tail_coupling(weights * delta, zero, speed, hydro.params, hydro, base)

    def rates(v: float, r: float, delta: float) -> FloatArray:
        tail = coupling(v, r, delta)
        state = np.concatenate(([0.0, 0.0, 0.0], hull.momentum((speed, v, r), tail)))
        return np.array(hull.state_rates(state, tail.vector())[4:])

    def momenta(v: float, r: float) -> FloatArray:
        return hull.momentum((speed, v, r), coupling(v, r, 0.0))[1:]

    def derivative(f, i: int, n: int) -> FloatArray:
        e = np.zeros(n)
        e[i] = step
        return (f(*e) - f(*(-e))) / (2.0 * step)

    a = np.column_stack([derivative(rates, 0, 3), derivative(rates, 1, 3)])
    b = derivative(rates, 2, 3)
    mass = np.column_stack([derivative(momenta, 0, 2), derivative(momenta, 1, 2)])
    eig = np.linalg.eigvals(np.linalg.solve(mass, a))
    steady = -np.linalg.solve(a, b)
    stable = eig[eig.real < 0]
    tc = float(1.0 / np.min(np.abs(stable.real))) if len(stable) else math.inf
    return NomotoModel(speed, mass, a, b, float(steady[1]), tc, eig)


def design_gains(model: NomotoModel, bandwidth: float, damping: float = 1.0, **kw: float) -> HeadingGains:
    """K_ψ, K_r placing the poles of T ψ̈ + (1 + K K_r) ψ̇ + K K_ψ ψ = K K_ψ ψ_ref at ω_n = ``bandwidth``
    [rad/s] with damping ζ: K_ψ = T ω_n² / K, K_r = (2 ζ ω_n T − 1) / K (clipped at 0). The averaging window
    and the bias filter are left out of the placement; :func:`loop_margins` measures what they cost."""
    k, tc = model.gain, model.time_constant
    k_psi = tc * bandwidth**2 / k
    k_r = max(0.0, (2.0 * damping * bandwidth * tc - 1.0) / k)
    return HeadingGains(k_psi, k_r, **kw)


class Margins(NamedTuple):
    """Of the heading loop broken at the bias command."""

    crossover: float  # [rad/s]
    phase_margin: float  # [deg]
    gain_margin: float  # [dB] (inf if the phase never reaches −180°)


def loop_margins(model: NomotoModel, gains: HeadingGains) -> Margins:
    """Margins of L(s) = (K_ψ + K_r s) · K / (s (1 + T s)) · W(s) · F(s) with the one-window running mean
    W(s) = (1 − e^{−s T_w}) / (s T_w) and the bias filter F(s) = ω_f² / (s + ω_f)² (frequency sweep)."""
    w = np.logspace(-3, 2, 20000)
    s = 1j * w
    window = (1.0 - np.exp(-s * gains.window)) / (s * gains.window)
    filt = gains.filter_omega**2 / (s + gains.filter_omega) ** 2
    loop = (gains.k_psi + gains.k_r * s) * model.gain / (s * (1.0 + model.time_constant * s)) * window * filt
    mag = np.abs(loop)
    phase = np.unwrap(np.angle(loop))
    cross = np.flatnonzero(np.diff(np.sign(mag - 1.0)))
    if len(cross) == 0:
        raise ValueError("loop_margins: the loop gain never crosses 1 in 1e-3..1e2 rad/s")
    i = cross[0]
    below = np.flatnonzero(np.diff(np.sign(phase + np.pi)))
    gm = float(-20.0 * np.log10(mag[below[0]])) if len(below) else math.inf
    return Margins(float(w[i]), float(180.0 + np.degrees(phase[i])), gm)
