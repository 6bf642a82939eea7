"""Mass–spring–damper m ẍ + c ẋ + k x = F, discretised exactly for a force held over a step.

With state s = [x, v] and F constant over [t, t + h], s(t + h) = Φ s(t) + Γ F, where
Φ = exp(A h), Γ = A⁻¹(Φ − I) B, A = [[0, 1], [−k/m, −c/m]], B = [0, 1/m]ᵀ (zero-order hold; the
block-matrix exponential avoids inverting A, so k = 0 works too). Units: m kg, c N·s/m, k N/m, F N.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import expm


@dataclass
class Oscillator:
    """Exact zero-order-hold propagation of a mass–spring–damper (cached per step size)."""

    mass: float
    damping: float
    stiffness: float
    _cache: dict[float, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict, repr=False)

    def system_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """Continuous-time (A, B) of ṡ = A s + B F."""
        m, c, k = self.mass, self.damping, self.stiffness
        return np.array([[0.0, 1.0], [-k / m, -c / m]]), np.array([0.0, 1.0 / m])

    def transition(self, h: float) -> tuple[np.ndarray, np.ndarray]:
        """(Φ, Γ) for step ``h`` from the exponential of [[A, B], [0, 0]]·h."""
        if h not in self._cache:
            a, b = self.system_matrices()
            block = np.zeros((3, 3))
            block[:2, :2] = a
            block[:2, 2] = b
            e = expm(block * h)
            self._cache[h] = (e[:2, :2].copy(), e[:2, 2].copy())
        return self._cache[h]

    def propagate(self, state: np.ndarray, force: float, h: float) -> np.ndarray:
        """State after ``h`` seconds with ``force`` held."""
        phi, gamma = self.transition(h)
        return phi @ state + gamma * force

    def acceleration(self, state: np.ndarray, force: float) -> float:
        """ẍ = (F − c v − k x) / m."""
        return (force - self.damping * state[1] - self.stiffness * state[0]) / self.mass
