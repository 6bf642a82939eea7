"""FMU wrapper: ``TurnMonitor`` — the turn radius, peak yaw rate and time to the commanded heading change of the
free-swimming VCUUV, measured from the step of the heading command (:mod:`.manoeuvre`), as outputs a scenario's
checks can read beside the documents' 8 ft, 75 °/s and 10 s."""

from __future__ import annotations

from biouuv.components import backend as xp
from biouuv.components.tail.manoeuvre import TurnMeter
from biouuv.slave import BiouuvSlave, Var

_METER = (
    *("last_mean", "reference", "has_reference", "started", "reached", "start", "change", "target", "psi0"),
    *("elapsed", "peak", "peak_mean"),
)
_FIT = ("origin", "normal", "rhs", "count")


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
    STATIC_ATTRIBUTES = ("meter",)  # its state is mirrored as the wrapper's own (_METER, _FIT)

    def setup(self) -> None:
        self.meter = TurnMeter(xp.scalar(self.get("window")))
        self.means = self.meter.means
        self._save()

    def _save(self) -> None:
        """The meter's state as the wrapper's attributes (the native twin's state is the wrapper's)."""
        for name in _METER:
            setattr(self, "meter_" + name, getattr(self.meter, name))
        for name in _FIT:
            setattr(self, "fit_" + name, getattr(self.meter.fit, name))

    def _load(self) -> TurnMeter:
        meter = self.meter
        for name in _METER:
            setattr(meter, name, getattr(self, "meter_" + name))
        for name in _FIT:
            setattr(meter.fit, name, getattr(self, "fit_" + name))
        meter.means = self.means
        return meter

    def step(self, t: float, h: float) -> None:
        g = self.get
        values = (xp.scalar(g(n)) for n in ("psi", "r", "x", "y", "psi_ref"))
        self._load().add(t, h, *values)
        self._save()

    def compute_outputs(self, t: float) -> None:
        s = self._load().state()
        for name, value in (
            ("started", s.started),
            ("heading_change", s.heading_change),
            ("turn_time", s.time),
            ("peak_yaw_rate", s.peak_rate),
            ("peak_mean_yaw_rate", s.peak_mean_rate),
            ("radius", s.radius),
        ):  # NaN (before the command's step, a fit of < 3 points) is reported as 0
            self.set(name, xp.choose(value == value, lambda value=value: xp.scalar(value), lambda: 0.0))
        self.set("reached", xp.scalar(s.reached))
