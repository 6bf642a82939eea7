"""Monolithic reference of the platform demo: mass–spring–damper + optional actuator lag + sampled PID.

The yardstick the co-simulations of ``scenarios/spring_pid.yaml`` and ``spring_pid_actuator.yaml`` are
measured against. The continuous part — m ẍ + c ẋ + k x = F, with F = y_act and T ẏ_act = K u − y_act
when the actuator is present, F = u otherwise — is linear, so over each communication step with u held it
is propagated *exactly* by the matrix exponential of the whole coupled system (one 3×3 system, where the
co-simulation has separate FMUs exchanging sampled values). The PID is sampled at t_n = n·h exactly as
the co-simulation samples it: its memory is advanced with the measurement at t_n and the set point in
effect during the step that ends there, then its output is computed from the measurement and the set
point in effect from t_n, and held over [t_n, t_{n+1}].
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.linalg import expm

from biouuv.components.demo.oscillator import Oscillator
from biouuv.components.demo.pid import PidGains, PidState


def coupled_transition(
    plant: Oscillator, h: float, actuator: tuple[float, float] | None
) -> tuple[np.ndarray, np.ndarray]:
    """(Φ, Γ) of s = [x, v(, y_act)] over ``h`` with u held: s⁺ = Φ s + Γ u."""
    a2, b2 = plant.system_matrices()
    if actuator is None:
        a, b = a2, b2
    else:
        t_lag, k_lag = actuator
        a = np.zeros((3, 3))
        a[:2, :2] = a2
        a[:2, 2] = b2  # F = y_act
        a[2, 2] = -1.0 / t_lag
        b = np.array([0.0, 0.0, k_lag / t_lag])
    n = len(b)
    block = np.zeros((n + 1, n + 1))
    block[:n, :n] = a
    block[:n, n] = b
    e = expm(block * h)
    return e[:n, :n], e[:n, n]


def simulate_monolithic(
    t_stop: float,
    h: float,
    plant: Oscillator,
    gains: PidGains,
    setpoint: Callable[[float], float],
    actuator: tuple[float, float] | None = None,
) -> dict[str, np.ndarray]:
    """Returns {"time", "x", "v", "u"} at the communication points; ``actuator`` = (T, K) or None."""
    n_steps = round(t_stop / h)
    phi, gamma = coupled_transition(plant, h, actuator)
    state = np.zeros(len(gamma))
    memory = PidState()
    times = np.arange(n_steps + 1) * h
    xs, vs, us = np.empty(n_steps + 1), np.empty(n_steps + 1), np.empty(n_steps + 1)
    for n in range(n_steps + 1):
        if n > 0:
            memory.advance(gains, setpoint(times[n - 1]), state[0], h)
        u = memory.output(gains, setpoint(times[n]), state[0])
        xs[n], vs[n], us[n] = state[0], state[1], u
        state = phi @ state + gamma * u
    return {"time": times, "x": xs, "v": vs, "u": us}
