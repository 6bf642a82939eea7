"""The combined tail model (REFERENCE A2 "Combined Model"; slide "Combined Model"):

    (H(q) + Λ) q̈ + c(q, q̇) + Ω q̇ + Θ q = τ_total                                   [N m]

H, c from :mod:`.rigid` (linear model: H(0), c = 0), Λ, Ω, Θ from :class:`.lighthill.DiscreteLighthill`.
One class serves the plant (true parameters), the monolithic reference and the controller's internal
model (perturbed parameters); every formula lives once, here or in the modules it imports.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from biouuv.components import backend as xp

from .lighthill import NO_BASE_MOTION, BaseMotion, DiscreteLighthill
from .parameters import DEFAULT_TAIL, N_LINKS, TailParameters
from .rigid import inertia_and_coriolis, inertia_matrix, linear_inertia_matrix, moving_base_torques
from .trajectory import DEFAULT_TRAJECTORY, ReferenceTrajectory

FloatArray = NDArray[np.float64]


def solve_spd(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """x with a x = b for a symmetric positive definite ``a`` (Cholesky, :func:`components.backend.solve_spd`:
    written out, so the pythonfmu and the native FMUs take the same operations; ~10 µs at 4×4); ``b`` a vector
    or a matrix of right-hand sides (the Kalman filter's gain, :mod:`.kalman`).

    Falls back to LU (``numpy.linalg.solve``) if ``a`` is not positive definite.
    """
    x = xp.solve_spd(a, b)
    if x is not None:
        return x
    return np.linalg.solve(a, b)


class TailModel:
    """Rigid chain + discrete Lighthill hydrodynamics.

    Args:
        params: link and water parameters (the controller's model uses e.g. ``DEFAULT_TAIL.scaled(0.75)``).
        linear: linear rigid model of the documents (H(0), no Coriolis); hydrodynamics are linear anyway.
        hydro: precomputed :class:`DiscreteLighthill` for ``params`` (built if omitted).
        recoil: (4, 4) inertia the free hull takes back, C M_b⁻¹ Cᵀ (:func:`.swimming.recoil_inertia`):
            :meth:`mass_matrix` is then the inertia the actuators see on a free-swimming vehicle,
            H(q) + Λ − C M_b⁻¹ Cᵀ (a controller's model; the plant's own dynamics never use it).
    """

    def __init__(
        self,
        params: TailParameters = DEFAULT_TAIL,
        linear: bool = False,
        hydro: DiscreteLighthill | None = None,
        recoil: ArrayLike | None = None,
    ) -> None:
        self.params = params
        self.linear = linear if xp.is_symbolic(linear) else bool(linear)  # a symbol: traced both ways
        self.recoil = None if recoil is None else xp.asarray(recoil)
        self.hydro = DiscreteLighthill(params) if hydro is None else hydro
        if self.hydro.params != params:
            raise ValueError("TailModel: hydro was built for different parameters than params")
        self._h_linear = linear_inertia_matrix(params)

    def __repr__(self) -> str:
        return f"TailModel(linear={self.linear}, params={self.params!r})"

    def scaled(self, factor: float) -> TailModel:
        """Model with every mass, inertia and ρ times ``factor`` (the ±25 % model-error tests)."""
        if self.recoil is not None:
            raise ValueError("TailModel.scaled: build the recoil inertia for the scaled parameters instead")
        return TailModel(self.params.scaled(factor), linear=self.linear)

    def rigid_terms(self, q: ArrayLike, qd: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """(H [kg m²], c [N m]); (H(0), 0) for the linear model."""
        return xp.choose(
            self.linear,
            lambda: (self._h_linear.copy(), np.zeros(N_LINKS)),
            lambda: inertia_and_coriolis(q, qd, self.params),
        )

    def mass_matrix(self, q: ArrayLike) -> FloatArray:
        """M(q) = H(q) + Λ (− the recoil inertia, if given) [kg m²]."""
        h = xp.choose(self.linear, lambda: self._h_linear, lambda: inertia_matrix(q, self.params))  # h + Λ: new
        return self._with_recoil(h + self.hydro.Lambda)

    def _with_recoil(self, m: FloatArray) -> FloatArray:
        return m if self.recoil is None else m - self.recoil

    def mass_matrix_and_bias(
        self, q: ArrayLike, qd: ArrayLike, U: float, base: BaseMotion = NO_BASE_MOTION
    ) -> tuple[FloatArray, FloatArray]:
        """(M(q) (:meth:`mass_matrix`), c + Ω q̇ + Θ q) sharing one evaluation of H and c (what computed torque needs).

        On a moving base (the free-swimming hull) the bias is c(q, q̇ + ω e₁) + Ω q̇ + Θ q − Q_base with the
        water's load of the base's motion (:meth:`.lighthill.DiscreteLighthill.base_motion_loads`)."""
        if not xp.is_symbolic(base) and base == NO_BASE_MOTION:  # symbols: the general form (equal at zero)
            h, c = self.rigid_terms(q, qd)
            return self._with_recoil(h + self.hydro.Lambda), c - self.hydro.velocity_position_loads(q, qd, U)
        qd_abs = xp.asarray(qd).copy()
        qd_abs[0] += base.rate
        h, c = self.rigid_terms(q, qd_abs)
        water = self.hydro.velocity_position_loads(q, qd, U) + self.hydro.base_motion_loads(U, base)
        return self._with_recoil(h + self.hydro.Lambda), c - water

    def bias(self, q: ArrayLike, qd: ArrayLike, U: float) -> FloatArray:
        """c(q, q̇) + Ω q̇ + Θ q [N m] (everything but the acceleration terms)."""
        _, c = self.rigid_terms(q, qd)
        return c - self.hydro.velocity_position_loads(q, qd, U)

    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, U: float) -> FloatArray:
        """τ_total = (H + Λ) q̈ + c + Ω q̇ + Θ q [N m] for one state."""
        h, c = self.rigid_terms(q, qd)
        return xp.dot(h + self.hydro.Lambda, xp.asarray(qdd)) + c - self.hydro.velocity_position_loads(q, qd, U)

    def inverse_dynamics_by_speed(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> FloatArray:
        """(τ₀, τ₁, τ₂) (3, 4) [N m, N s, N s²/m] with τ_total = τ₀ + U τ₁ + U² τ₂ at every speed U:
        τ₀ = (H + Λ) q̈ + c, τ₁ = Ω₁ q̇, τ₂ = Θ₂ q (Ω = U Ω₁, Θ = U² Θ₂; :meth:`inverse_dynamics`'s terms)."""
        h, c = self.rigid_terms(q, qd)
        hydro = self.hydro
        moving = xp.dot(h + hydro.Lambda, xp.asarray(qdd)) + c
        return xp.array([moving, xp.dot(xp.asarray(qd), hydro.Omega1.T), xp.dot(xp.asarray(q), hydro.Theta2.T)])

    def rigid_acceleration(self, q: ArrayLike, qd: ArrayLike, tau_in: ArrayLike, added_mass: ArrayLike) -> FloatArray:
        """q̈ [rad/s²] from (H(q) + Λ) q̈ = τ_in − c(q, q̇), Λ = ``added_mass`` given [kg m²].

        The plant FMU's form: it receives Λ from the hydrodynamics FMU and the velocity/position
        loads −(Ω q̇ + Θ q) as part of ``tau_in`` (REFERENCE A5/A6).
        """
        h, c = self.rigid_terms(q, qd)
        return solve_spd(h + xp.asarray(added_mass), xp.asarray(tau_in) - c)

    def base_motion_torques(self, q: ArrayLike, base_alpha: float, base_acc: ArrayLike) -> FloatArray:
        """H(q)[:, 1] α + (∂S/∂q)ᵀ a [N m]: the inertial loads of the base's yaw acceleration α [rad/s²] (about the
        tail's z axis) and of joint 1's absolute acceleration a [m/s²] (tail axes) on the chain
        (:func:`.rigid.moving_base_torques`); the linear model takes H(0) and ∂S/∂q at q = 0."""
        return xp.choose(
            self.linear,
            lambda: moving_base_torques(np.zeros(N_LINKS), self._h_linear, self.params, base_alpha, base_acc),
            lambda: moving_base_torques(q, inertia_matrix(q, self.params), self.params, base_alpha, base_acc),
        )

    def moving_base_acceleration(
        self, q: ArrayLike, qd: ArrayLike, tau_in: ArrayLike, added_mass: ArrayLike, base_rate: float
    ) -> FloatArray:
        """q̈ [rad/s²] of the chain on a moving base (the free-swimming hull):

            (H(q) + Λ) q̈ = τ_in − c(q, q̇ + ω e₁)

        ω: the base's yaw rate [rad/s] about the tail's z axis (a rotation of the base is an offset of q1 for
        the chain); ``tau_in`` holds the actuators, the water (with the base's part,
        :meth:`.lighthill.DiscreteLighthill.base_motion_loads`) and −:meth:`base_motion_torques`.
        """
        qd_abs = xp.asarray(qd).copy()
        qd_abs[0] += base_rate
        h, c = self.rigid_terms(q, qd_abs)
        return solve_spd(h + xp.asarray(added_mass), xp.asarray(tau_in) - c)

    def acceleration(self, q: ArrayLike, qd: ArrayLike, tau_total: ArrayLike, U: float) -> FloatArray:
        """q̈ [rad/s²] from (H + Λ) q̈ = τ_total − c − Ω q̇ − Θ q (τ_total: actuators + external)."""
        tau_in = xp.asarray(tau_total) + self.hydro.velocity_position_loads(q, qd, U)
        return self.rigid_acceleration(q, qd, tau_in, self.hydro.Lambda)


def steady_torques(
    model: TailModel, U: float, trajectory: ReferenceTrajectory = DEFAULT_TRAJECTORY, samples: int = 256
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(t [s], q̇_ref [rad/s], τ [N m]) at ``samples`` uniform times over one steady period of ``trajectory``:
    the torques the actuators must supply (``model``'s inverse dynamics at speed U [m/s]), shapes (n,), (n, 4)."""
    t, q, qd, qdd = trajectory.steady_period(samples)
    tau = np.array([model.inverse_dynamics(a, b, c, U) for a, b, c in zip(q, qd, qdd, strict=True)])
    return t, qd, tau
