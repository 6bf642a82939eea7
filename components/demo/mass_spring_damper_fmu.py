"""FMU wrapper: ``MassSpringDamper`` — the plant of the platform demo (see ``oscillator.py``)."""

from __future__ import annotations

import numpy as np

from biouuv.components.demo.oscillator import Oscillator
from biouuv.slave import BiouuvSlave, Var


class MassSpringDamper(BiouuvSlave):
    """Mass–spring–damper m ẍ + c ẋ + k x = F, exact for F held over each communication step."""

    VARIABLES = (
        Var("m", "parameter", 1.0, "kg", "mass", min=1e-9),
        Var("c", "parameter", 0.5, "N.s/m", "viscous damping", min=0.0),
        Var("k", "parameter", 4.0, "N/m", "spring stiffness", min=0.0),
        Var("x0", "parameter", 0.0, "m", "initial position"),
        Var("v0", "parameter", 0.0, "m/s", "initial velocity"),
        Var("F", "input", 0.0, "N", "applied force"),
        Var("x", "output", 0.0, "m", "position"),
        Var("v", "output", 0.0, "m/s", "velocity"),
        Var("a", "output", 0.0, "m/s2", "acceleration (direct feedthrough of F)", depends=("F",)),
    )
    DEFAULT_EXPERIMENT = (0.0, 10.0, 0.001)

    def setup(self) -> None:
        self.oscillator = Oscillator(self.get("m"), self.get("c"), self.get("k"))
        self.state = np.array([self.get("x0"), self.get("v0")])

    def step(self, t: float, h: float) -> None:
        self.state = self.oscillator.propagate(self.state, self.get("F"), h)

    def compute_outputs(self, t: float) -> None:
        self.set("x", float(self.state[0]))
        self.set("v", float(self.state[1]))
        self.set("a", self.oscillator.acceleration(self.state, self.get("F")))
