"""External disturbance load on the caudal fin (REFERENCE A3; slide "Controller Design": "reject 15 %
torque disturbance at caudal fin", "Robustness Testing": "disturbances to 15 % of input (150 in-lbf)").

The disturbance is a lateral force F [N] on the caudal fin (link 4), normal to the fin, applied at the
fin's planform centroid — a stand-in for its centre of pressure — at distance d from the caudal joint
(joint 4). With section span s linear from s(X_4) to s(L) over the fin chord l_4 (trapezoid),

    d = l_4 (s(X_4) + 2 s(L)) / (3 (s(X_4) + s(L)))      (= 6.375 in = 0.162 m with the A4 estimates)

Its moment about the caudal joint is F d, exactly, at any q (the force is normal to the fin); the
amplitude is set so that F d = 150 in-lbf = 16.9 N m. It loads every joint through the point's
Jacobian, τ_ext = J_finᵀ n(θ_4) F (n = (−sin θ_4, cos θ_4) the fin normal; :func:`.rigid.point_jacobian`).

Shapes (all zero before ``start_time``; deterministic functions of t):
- ``"step"``:   F = F₀
- ``"sine"``:   F = F₀ sin(2π f (t − t₀) + φ)
- ``"random"``: piecewise constant, F = F₀ u_n on [t₀ + n T_h, t₀ + (n+1) T_h), u_n ∈ [−1, 1) is draw n of
  (seed, stream ``STREAM_TORQUE_DISTURBANCE``) of the counter-based generator
  (:mod:`biouuv.components.counter_rng`, the same bits in the native FMUs' C): bounded by F₀, white up to
  ≈ 1/T_h (band-limited by the hold), independent of how often or in which order it is evaluated (no state
  to save).
- ``"none"``:   F = 0.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from biouuv.units import INCH_POUND_FORCE

from .. import backend as xp
from ..counter_rng import STREAM_TORQUE_DISTURBANCE
from .parameters import DEFAULT_TAIL, N_LINKS, TailParameters
from .rigid import point_jacobian

FloatArray = NDArray[np.float64]

DISTURBANCE_MOMENT: float = 150.0 * INCH_POUND_FORCE
"""150 in-lbf in N m (≈ 16.95): the documents' caudal-fin disturbance, as a moment about joint 4."""

SHAPES = ("none", "step", "sine", "random")


def fin_centre_of_pressure(p: TailParameters) -> float:
    """d [m]: distance of the fin's planform centroid from the caudal joint (trapezoid, module docstring)."""
    s0, s1 = p.section_depths[N_LINKS - 1], p.section_depths[N_LINKS]
    chord = p.link_lengths[N_LINKS - 1]
    if s0 + s1 <= 0.0:
        return 0.5 * chord
    return chord * (s0 + 2.0 * s1) / (3.0 * (s0 + s1))


class FinDisturbance:
    """τ_ext(t, q) [N m] of a lateral force on the caudal fin (the ``TorqueDisturbance`` FMU's physics).

    Args:
        params: tail parameters (geometry of the fin and chain).
        shape: one of :data:`SHAPES`.
        moment: amplitude F₀ d of the moment about the caudal joint [N m]; default 150 in-lbf.
        start_time: t₀ [s].
        frequency: f [Hz] for ``"sine"``.
        phase: φ [rad] for ``"sine"``.
        seed: seed of ``"random"``.
        hold: T_h [s], hold time of ``"random"``.
        distance: point of application d [m] from the caudal joint; default the planform centroid.

    Traced for the native FMU (components/backend.py), every argument but ``params``' structure may be a symbol;
    ``shape`` is then the index of the shape in :data:`SHAPES` (the native runtime's String choice).
    """

    def __init__(
        self,
        params: TailParameters = DEFAULT_TAIL,
        shape: str = "step",
        moment: float = DISTURBANCE_MOMENT,
        start_time: float = 0.0,
        frequency: float = 1.0,
        phase: float = 0.0,
        seed: int = 0,
        hold: float = 0.1,
        distance: float | None = None,
    ) -> None:
        symbolic = xp.is_symbolic(shape, moment, start_time, frequency, phase, seed, hold, distance)
        if not symbolic and shape not in SHAPES:
            raise ValueError(f"FinDisturbance.shape must be one of {SHAPES}, got {shape!r}")
        self.params = params
        self.shape = shape
        self.distance = fin_centre_of_pressure(params) if distance is None else xp.scalar(distance)
        self.moment = xp.scalar(moment)
        self.force_amplitude = self.moment / self.distance  # F₀ [N]
        self.start_time = xp.scalar(start_time)
        self.frequency = xp.scalar(frequency)
        self.phase = xp.scalar(phase)
        self.seed = seed if xp.is_symbolic(seed) else int(seed)
        self.hold = xp.scalar(hold)
        if symbolic:
            return  # the native runtime checks the parameters' min/max
        if not 0.0 < self.distance <= params.link_lengths[N_LINKS - 1]:
            raise ValueError(
                f"FinDisturbance.distance must lie on the fin (0, {params.link_lengths[-1]}] m, got {self.distance}"
            )
        if frequency <= 0.0:
            raise ValueError(f"FinDisturbance.frequency must be > 0, got {frequency}")
        if hold <= 0.0:
            raise ValueError(f"FinDisturbance.hold must be > 0, got {hold}")

    def _is(self, shape: str) -> object:
        """``self.shape == shape`` (a bool; a symbol when the shape is a traced index into :data:`SHAPES`)."""
        return self.shape == shape if isinstance(self.shape, str) else self.shape == SHAPES.index(shape)

    def force(self, t: float) -> float:
        """F(t) [N] along the fin normal."""
        tau = xp.scalar(t) - self.start_time

        def random() -> float:
            n = xp.floor(tau / self.hold)
            return self.force_amplitude * xp.unit_uniforms(self.seed, STREAM_TORQUE_DISTURBANCE, n, 1)[0]

        def sine() -> float:
            return self.force_amplitude * xp.sin(2.0 * math.pi * self.frequency * tau + self.phase)

        def started() -> float:
            return xp.choose(
                self._is("step"),
                lambda: self.force_amplitude,
                lambda: xp.choose(self._is("sine"), sine, random),
            )

        return xp.choose(self._is("none"), lambda: 0.0, lambda: xp.choose(tau < 0.0, lambda: 0.0, started))

    def caudal_moment(self, t: float) -> float:
        """F(t) d [N m], the moment about the caudal joint (= τ_ext,4 at any q)."""
        return self.force(t) * self.distance

    def torques(self, t: float, q: ArrayLike | None = None) -> FloatArray:
        """τ_ext = J_finᵀ n(θ_4) F(t) [N m], shape (4,); q = None uses the straight tail (q = 0)."""
        q = np.zeros(N_LINKS) if q is None else xp.asarray(q)
        theta4 = xp.scalar(xp.total(q))
        normal = xp.array([-xp.sin(theta4), xp.cos(theta4)])
        jac = point_jacobian(q, self.params, N_LINKS, self.distance)
        return xp.dot(jac.T, normal * self.force(t))

    def __call__(self, t: float, q: ArrayLike | None = None) -> FloatArray:
        """Same as :meth:`torques` (the ``external(t, q)`` callable of the monolithic reference)."""
        return self.torques(t, q)
