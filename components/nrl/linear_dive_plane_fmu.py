"""FMU wrapper: ``LinearDivePlane`` — the NRL vehicle's dive plane linearised about level-flight trim
(paper eq. 5.2-5.4), beside the nonlinear ``VehicleBody`` in the same scenario (paper Fig. 10).

    ẋ = A (x - x0) + B (τ3 - τ3,0) + E,   x = [x, z, θ, u, w, q],  τ3 = (X, Z, M) = (tau[1], tau[3], tau[5])

A, B = B_tau and E come from trim.linearise_dive_plane (central-difference Jacobians of
vehicle.dive_plane_derivative) at trim.find_trim with the mean fin forces, computed in setup() from the
parameters; x0 is the trim state, τ3,0 the mean fin load there, E = f(x0, τ3,0) = (u0 cosθ0 + w0 sinθ0,
0, …) (only the north position moves at trim). The fins stay nonlinear (the PectoralFin FMU computes τ
from δ with its quadratic thrust fit), as in reference.py's "linear" plant.

Integration is exact for τ held over each communication step (zero-order hold): with
c = -A x0 + B (τ3 - τ3,0) + E, x(t + h) = Φ x(t) + Γ c, Φ = e^{Ah}, Γ = ∫₀ʰ e^{As} ds, both from one
matrix exponential of [[A, I], [0, 0]] h (cached per step size). Starts at the trim, ``depth0`` deeper.

Native twin: the vehicle parameters are structural (A, B, E and the trim at build time, as ``VehicleBody``), and
Φ, Γ are scipy's for the default communication step (``DEFAULT_EXPERIMENT``, 0.01 s), computed at build time: the
native FMU takes that step only, to 1e-9 of it (another gives a non-finite state, reported as a discarded step).
"""

from __future__ import annotations

import numpy as np

from biouuv.components import backend as xp
from biouuv.components.nrl.fmu_variables import (
    DIVE_PLANE_OUTPUTS,
    VEHICLE_PARAMETERS,
    tau_variables,
    vehicle_parameters,
)
from biouuv.components.nrl.trim import linearise_dive_plane, zoh
from biouuv.components.nrl.vehicle import DIVE
from biouuv.slave import BiouuvSlave, Var


class LinearDivePlane(BiouuvSlave):
    """NRL dive plane linearised about level-flight trim, ẋ = A(x - x0) + B(τ - τ0) + E (paper eq. 5.4)."""

    VARIABLES = (
        *VEHICLE_PARAMETERS,
        Var("depth0", "parameter", 0.0, "m", "initial depth (the trim state, this much deeper)"),
        *tau_variables("input", " (external, e.g. the fins; X, Z, M are used)"),
        *DIVE_PLANE_OUTPUTS,
    )
    DEFAULT_EXPERIMENT = (0.0, 60.0, 0.01)
    STATIC_ATTRIBUTES = ("A", "B", "E", "x_trim", "tau_trim", "delta_trim", "discrete")
    #: the native twin linearises at build time for these parameters' defaults (and for the default step)
    NATIVE_STRUCTURAL = ("parameter_set", "rho", "fin_x", "fin_z")

    def setup(self) -> None:
        lin = linearise_dive_plane(vehicle_parameters(self))
        self.A, self.B, self.E = lin["A"], lin["B_tau"], lin["E"]
        self.x_trim, self.tau_trim, self.delta_trim = lin["x0"], lin["tau0"], lin["delta0"]
        self.discrete: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self.state_vector = self.x_trim + xp.array([0.0, self.get("depth0"), 0.0, 0.0, 0.0, 0.0])

    def _transition(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        """(Φ, Γ) for step h: the zero-order hold of (A, I) (trim.zoh), cached per step size."""
        if h not in self.discrete:
            self.discrete[h] = zoh(self.A, np.eye(self.A.shape[0]), h)
        return self.discrete[h]

    def step(self, t: float, h: float) -> None:
        tau3 = self.get("tau")[DIVE]
        c = -self.A @ self.x_trim + xp.dot(self.B, tau3 - self.tau_trim) + self.E  # (the first term: numbers)
        if not xp.is_symbolic(h):
            phi, gamma = self._transition(h)
            self.state_vector = xp.dot(phi, self.state_vector) + xp.dot(gamma, c)
            return
        # traced: scipy's Φ, Γ of the default step, another step refused (NaN). "The default step" to 1e-9 of it:
        # an importer that counts time in integer nanoseconds (OSP libcosim) passes h = 0.01 + 1 ulp
        h0 = self.DEFAULT_EXPERIMENT[2]
        phi, gamma = self._transition(h0)
        x1 = xp.dot(phi, self.state_vector) + xp.dot(gamma, c)
        self.state_vector = xp.choose(abs(h - h0) <= 1e-9 * h0, lambda: x1, lambda: x1 * np.nan)

    def compute_outputs(self, t: float) -> None:
        x, z, theta, u, w, q = (xp.scalar(v) for v in self.state_vector)
        for name, value in (("x", x), ("z", z), ("theta", theta), ("u", u), ("w", w), ("q", q), ("depth", z)):
            self.set(name, value)
        self.set("speed", xp.sqrt(u * u + w * w))
