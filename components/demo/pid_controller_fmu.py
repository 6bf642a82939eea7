"""FMU wrapper: ``PidController`` — the controller of the platform demo (see ``pid.py``)."""

from __future__ import annotations

from biouuv.components.demo.pid import PidGains, PidState
from biouuv.slave import BiouuvSlave, Var


class PidController(BiouuvSlave):
    """Position PID (force out): error setpoint − y, filtered derivative, output limits, anti-windup."""

    VARIABLES = (
        Var("kp", "parameter", 1.0, "N/m", "proportional gain"),
        Var("ki", "parameter", 0.0, "N/m.s", "integral gain"),
        Var("kd", "parameter", 0.0, "N.s/m", "derivative gain"),
        Var("tf", "parameter", 0.01, "s", "derivative filter time constant", min=0.0),
        Var("u_min", "parameter", -1e6, "N", "lower output limit"),
        Var("u_max", "parameter", 1e6, "N", "upper output limit"),
        Var("y", "input", 0.0, "m", "measured position"),
        Var("setpoint", "input", 0.0, "m", "position set point"),
        Var("u", "output", 0.0, "N", "control force", depends=("y", "setpoint")),
        Var("error", "output", 0.0, "m", "setpoint − y", depends=("y", "setpoint")),
    )
    DEFAULT_EXPERIMENT = (0.0, 10.0, 0.001)

    def setup(self) -> None:
        g = self.get
        self.gains = PidGains(g("kp"), g("ki"), g("kd"), g("tf"), g("u_min"), g("u_max"))
        if self.gains.u_min > self.gains.u_max:
            raise ValueError(f"u_min = {self.gains.u_min} exceeds u_max = {self.gains.u_max}")
        self.memory = PidState()

    def step(self, t: float, h: float) -> None:
        self.memory.advance(self.gains, self.get("setpoint"), self.get("y"), h)

    def compute_outputs(self, t: float) -> None:
        r, y = self.get("setpoint"), self.get("y")
        self.set("u", self.memory.output(self.gains, r, y))
        self.set("error", r - y)
