"""FMU wrapper: ``TailTrajectory`` — the documents' joint reference q_i = r(t) a_i sin(ω t + φ_i) (REFERENCE A3).

Amplitudes and phases in degrees as in the slides' table (7.25, 9.75, 9.13, 9.47°; 0, −120, −159.1, −267.9°),
1 Hz, with a quintic start-up ramp r(t) over ``ramp_time`` so the tail is not kicked at t = 0 (q̈ continuous).
Outputs are exact (analytic derivatives), evaluated at each communication point.
"""

from __future__ import annotations

from biouuv.components.tail.parameters import N_LINKS
from biouuv.components.tail.trajectory import AMPLITUDES_DEG, PHASES_DEG, ReferenceTrajectory
from biouuv.slave import BiouuvSlave, Var, vector
from biouuv.units import DEG


class TailTrajectory(BiouuvSlave):
    """Reference joint angles, rates and accelerations of the VCUUV tail (documents' table, 1 Hz)."""

    VARIABLES = (
        *vector("a", N_LINKS, "parameter", start=AMPLITUDES_DEG, unit="deg", description="amplitude of joint {i}"),
        *vector("phi", N_LINKS, "parameter", start=PHASES_DEG, unit="deg", description="phase of joint {i}"),
        Var("frequency", "parameter", 1.0, "Hz", "tail-beat frequency", min=1e-6),
        Var("ramp_time", "parameter", 1.0, "s", "duration of the smooth start-up ramp", min=0.0),
        *vector("q", N_LINKS, "output", unit="rad", description="reference angle of joint {i}"),
        *vector("qd", N_LINKS, "output", unit="rad/s", description="reference rate of joint {i}"),
        *vector("qdd", N_LINKS, "output", unit="rad/s2", description="reference acceleration of joint {i}"),
    )
    DEFAULT_EXPERIMENT = (0.0, 10.0, 0.001)
    STATIC_ATTRIBUTES = ("trajectory",)

    def setup(self) -> None:
        self.trajectory = ReferenceTrajectory(
            amplitudes=tuple(self.get("a") * DEG),
            phases=tuple(self.get("phi") * DEG),
            frequency=self.get("frequency"),
            ramp_time=self.get("ramp_time"),
        )

    def step(self, t: float, h: float) -> None:
        """Nothing to integrate: the reference is a function of time."""

    def compute_outputs(self, t: float) -> None:
        q, qd, qdd = self.trajectory(t)
        self.set("q", q)
        self.set("qd", qd)
        self.set("qdd", qdd)
