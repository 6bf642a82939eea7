"""FMU wrapper: ``TurnMonitor`` — the turn radius, peak yaw rate and time to the commanded heading change of the
free-swimming VCUUV, measured from the step of the heading command (:mod:`.manoeuvre`), as outputs a scenario's
checks can read beside the documents' 8 ft, 75 °/s and 10 s."""

from __future__ import annotations

import math

from biouuv.components.tail.manoeuvre import TurnMeter
from biouuv.slave import BiouuvSlave, Var


class TurnMonitor(BiouuvSlave):
    """Turn metrics from the step of the heading command: time to the turn, peak yaw rates, fitted radius."""

    VARIABLES = (
        Var("window", "parameter", 1.0, "s", "running mean of ψ and r: one tail-beat period", min=1e-6),
        Var("psi_ref", "input", 0.0, "rad", "heading command (its first step starts the measurement)"),
        Var("psi", "input", 0.0, "rad", "hull heading (continuous)"),
        Var("r", "input", 0.0, "rad/s", "hull yaw rate"),
        Var("x", "input", 0.0, "m", "north position"),
        Var("y", "input", 0.0, "m", "east position"),
        Var("started", "output", 0.0, "s", "time of the command's step (0 before it)"),
        Var("heading_change", "output", 0.0, "rad", "ψ − ψ̄ at the step, until the turn is reached"),
        Var("turn_time", "output", 0.0, "s", "time from the step until |heading_change| ≥ |step| (running until then)"),
        Var("reached", "output", 0.0, "1", "1 once the commanded change is reached"),
        Var("peak_yaw_rate", "output", 0.0, "rad/s", "max |r| during the turn"),
        Var("peak_mean_yaw_rate", "output", 0.0, "rad/s", "max |r̄| (one-beat mean) during the turn"),
        Var("radius", "output", 0.0, "m", "radius of the circle fitted to the path during the turn"),
    )
    DEFAULT_EXPERIMENT = (0.0, 30.0, 0.001)

    def setup(self) -> None:
        self.meter = TurnMeter(float(self.get("window")))

    def step(self, t: float, h: float) -> None:
        g = self.get
        self.meter.add(t, h, float(g("psi")), float(g("r")), float(g("x")), float(g("y")), float(g("psi_ref")))

    def compute_outputs(self, t: float) -> None:
        s = self.meter.state()
        for name, value in (
            ("started", s.started),
            ("heading_change", s.heading_change),
            ("turn_time", s.time),
            ("peak_yaw_rate", s.peak_rate),
            ("peak_mean_yaw_rate", s.peak_mean_rate),
            ("radius", s.radius),
        ):
            self.set(name, 0.0 if math.isnan(value) else float(value))
        self.set("reached", 1.0 if s.reached else 0.0)
