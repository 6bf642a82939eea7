"""Fixed-step integration shared by every component that integrates inside its communication step.

:func:`rk4` is the classical fourth-order Runge–Kutta method (Butcher 1964; e.g. Hairer, Nørsett & Wanner,
*Solving ODEs I*, §II.1) on ẋ = f(x) with the inputs held over the step, as a co-simulation FMU holds its
inputs between communication points:

    k1 = f(x),  k2 = f(x + ½dt k1),  k3 = f(x + ½dt k2),  k4 = f(x + dt k3),
    x ← x + (dt/6)(k1 + 2 k2 + 2 k3 + k4),   dt = h / n, repeated n times.

Local error O(dt⁵), global O(dt⁴). :func:`substeps_for` picks n from a largest allowed sub-step.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

Derivative = Callable[[np.ndarray], np.ndarray]


def rk4(f: Derivative, x: np.ndarray, h: float, n: int = 1) -> np.ndarray:
    """``n`` classical Runge–Kutta steps of size h/n for ẋ = f(x); returns x(t + h) (a new array)."""
    dt = h / n
    for _ in range(n):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x = x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


def substeps_for(h: float, max_substep: float) -> int:
    """The fewest equal sub-steps of [t, t + h] no longer than ``max_substep`` (at least one)."""
    return max(1, math.ceil(h / max_substep - 1e-9))
