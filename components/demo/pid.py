"""Discrete PID controller with a filtered derivative on the measurement and anti-windup.

u = kp·e + I + kd·D, e = r − y, held between samples. Over a step of length h (inputs held):
- integral (forward Euler, conditional integration for anti-windup): I ← I + ki·e·h unless u is saturated
  and e would push it further into saturation;
- derivative of −y through a first-order filter with time constant tf: D ← D + (h/(tf + h))·(−(y − y_prev)/h − D)
  (backward Euler, so stable for any h), which avoids a derivative kick on set-point steps.
Output limits u_min ≤ u ≤ u_max. Units follow the loop: e in the measurement's unit, u in the actuator's.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class PidGains:
    """Gains and limits of :class:`PidState`."""

    kp: float
    ki: float = 0.0
    kd: float = 0.0
    derivative_filter: float = 0.01  # s
    u_min: float = -1e30
    u_max: float = 1e30


@dataclass
class PidState:
    """Integral, filtered derivative and the last measurement: the controller's whole memory."""

    integral: float = 0.0
    derivative: float = 0.0
    last_measurement: float | None = None

    def output(self, gains: PidGains, setpoint: float, measurement: float) -> float:
        """u = clip(kp·e + I + kd·D) for the current inputs (direct feedthrough of r and y)."""
        e = setpoint - measurement
        u = gains.kp * e + self.integral + gains.kd * self.derivative
        return min(max(u, gains.u_min), gains.u_max)

    def advance(self, gains: PidGains, setpoint: float, measurement: float, h: float) -> None:
        """Update the memory over a step of ``h`` seconds with the inputs held."""
        e = setpoint - measurement
        u_unclipped = gains.kp * e + self.integral + gains.kd * self.derivative
        saturated_high = u_unclipped >= gains.u_max and e > 0
        saturated_low = u_unclipped <= gains.u_min and e < 0
        if not (saturated_high or saturated_low):
            self.integral += gains.ki * e * h
        if self.last_measurement is not None and h > 0:
            rate = -(measurement - self.last_measurement) / h
            self.derivative += h / (gains.derivative_filter + h) * (rate - self.derivative)
        self.last_measurement = measurement
