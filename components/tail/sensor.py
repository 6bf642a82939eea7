"""Joint-angle and joint-rate sensors with quantisation and bounded noise (REFERENCE A3; slide
"Controller Design": "reject noise to 20 quantization levels").

Each channel is a converter of ``bits`` bits over ±``full_scale``: one level Δ = 2·full_scale / 2^bits.
A reading adds noise n ~ U(−N Δ, +N Δ) (N = ``noise_levels``) to the true value, rounds to the nearest
level and saturates to the converter's codes −2^(bits−1) … 2^(bits−1) − 1:

    code = clip(round((x + n) / Δ), −2^(b−1), 2^(b−1) − 1),   x_meas = code · Δ

so |x_meas − x| ≤ (N + ½) Δ inside the range. Angle converter (**estimate**, REFERENCE A3): 12 bits
over ±0.3 rad (the documents' "0.3 rad caudal max"), Δ = 0.6/4096 ≈ 1.46·10⁻⁴ rad, N = 20 (≈ ±0.003
rad, Bryson's "max sensor noise" e_max). The rate comes from its own sensor, never from differencing
the quantised angle (**estimate**: 12 bits over ±4 rad/s, about 4× the largest reference joint rate
1.07 rad/s; Δ ≈ 1.95·10⁻³ rad/s; N = 10, ≈ ±0.02 rad/s ≈ the documents' ė_max = 0.019 rad/s).

Noise comes from the counter-based generator of :mod:`biouuv.components.counter_rng` (Philox4x64-10, the
same bits in the native FMUs' C): reading k (k = 0, 1, … counts the calls) takes the draws 8k … 8k + 7 of
(``seed``, stream ``STREAM_JOINT_SENSOR``), 4 angle draws then 4 rate draws, so a run is reproducible and its
whole state is the count k.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import backend
from ..counter_rng import STREAM_JOINT_SENSOR
from .parameters import N_LINKS

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Converter:
    """A quantising converter channel: ``bits`` over ±``full_scale`` with ±``noise_levels`` levels of noise."""

    bits: int = 12
    full_scale: float = 0.3
    noise_levels: float = 20.0

    def __post_init__(self) -> None:
        if backend.is_symbolic(self.full_scale, self.noise_levels):
            return  # traced for the native FMU: its runtime checks the parameters' min/max
        if not 1 <= int(self.bits) <= 52:
            raise ValueError(f"Converter.bits must be in 1..52, got {self.bits}")
        if not self.full_scale > 0.0:
            raise ValueError(f"Converter.full_scale must be > 0, got {self.full_scale}")
        if self.noise_levels < 0.0:
            raise ValueError(f"Converter.noise_levels must be >= 0, got {self.noise_levels}")

    @property
    def step(self) -> float:
        """One quantisation level Δ = 2 full_scale / 2^bits."""
        return 2.0 * self.full_scale / 2.0 ** int(self.bits)

    @property
    def code_range(self) -> tuple[int, int]:
        """Smallest and largest output code."""
        half = 2 ** (int(self.bits) - 1)
        return -half, half - 1

    def quantise(self, x: ArrayLike, unit_noise: ArrayLike) -> FloatArray:
        """x_meas for true values x and noise samples ``unit_noise`` in [−1, 1] (scaled by N Δ)."""
        lo, hi = self.code_range
        d = self.step
        noisy = backend.asarray(x) + self.noise_levels * d * backend.asarray(unit_noise)
        return backend.clip(backend.rint(noisy / d), lo, hi) * d


ANGLE_CONVERTER = Converter(bits=12, full_scale=0.3, noise_levels=20.0)  # estimate (REFERENCE A3)
RATE_CONVERTER = Converter(bits=12, full_scale=4.0, noise_levels=10.0)  # estimate (see module docstring)


class JointSensor:
    """Measured joint angles and rates for the four joints (the ``JointSensor`` FMU's physics)."""

    def __init__(
        self,
        angle: Converter = ANGLE_CONVERTER,
        rate: Converter = RATE_CONVERTER,
        seed: int = 0,
        n_joints: int = N_LINKS,
    ) -> None:
        self.angle = angle
        self.rate = rate
        self.seed = seed if backend.is_symbolic(seed) else int(seed)
        self.n_joints = int(n_joints)
        self.sample = 0

    def noise(self, k: Any) -> FloatArray:
        """Reading k's unit noise in [−1, 1): draws 2n k … 2n k + 2n − 1, n angle draws then n rate draws."""
        n = 2 * self.n_joints
        return backend.unit_uniforms(self.seed, STREAM_JOINT_SENSOR, n * k, n)

    def draw_noise(self) -> FloatArray:
        """The next reading's unit noise (:meth:`noise` of the sample count, which it advances)."""
        noise = self.noise(self.sample)
        self.sample += 1
        return noise

    def read(self, q: ArrayLike, qd: ArrayLike, noise: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """(q_meas, q̇_meas) for the true (q, q̇) with the unit noise of :meth:`draw_noise`."""
        noise = backend.asarray(noise)
        return (
            self.angle.quantise(q, noise[: self.n_joints]),
            self.rate.quantise(qd, noise[self.n_joints :]),
        )

    def measure(self, t: float, q: ArrayLike, qd: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """(q_meas [rad], q̇_meas [rad/s]) for the true (q, q̇); draws fresh noise at every call.

        ``t`` [s] is accepted for the FMU interface; the converters sample at every call.
        """
        return self.read(q, qd, self.draw_noise())

    def get_state(self) -> dict[str, Any]:
        """Everything that changes between calls: the sample count."""
        return {"sample": self.sample}

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state from :meth:`get_state`; the following readings repeat exactly."""
        self.sample = int(state["sample"])

    def reset(self) -> None:
        """Back to the first sample."""
        self.sample = 0
