"""FMU wrapper: ``SpineWaveLoads`` — the continuous Lighthill model on the documents' spine wave (REFERENCE A2).

The tail's centre line prescribed as the travelling wave y(x, t) = (c1 x + c2 x²) sin(k x − ω t) (slide
"System Modeling - Tail"; c1, c2 are REFERENCE **estimates**, λ = 109.2 in from the documents) and the
strip-theory loads integrated continuously along it (no rigid links): the joint torques Q_j(t) =
∫_{X_j}^{L} f (x − X_j) dx the documents compare with the discrete linkage model ("the discrete model shows
about 30 % higher torques"). Running amplitudes over ``averaging_time`` give the comparison.
"""

from __future__ import annotations

import math

from biouuv.components import backend as xp
from biouuv.components.tail.fmu_variables import ALL_PARAMETERS, tail_parameters_from
from biouuv.components.tail.lighthill import SpineWave, continuous_joint_loads
from biouuv.components.tail.parameters import DEFAULT_SPEED, N_LINKS
from biouuv.components.tail.window import RunningWindow
from biouuv.slave import BiouuvSlave, Var, vector

_WAVE = SpineWave()


class SpineWaveLoads(BiouuvSlave):
    """Continuous elongated-body joint loads of the VCUUV tail moving on the prescribed spine wave."""

    VARIABLES = (
        *ALL_PARAMETERS,
        Var("c1", "parameter", _WAVE.c1, "1", "linear amplitude coefficient of the spine wave (estimate)"),
        Var("c2", "parameter", _WAVE.c2, "1/m", "quadratic amplitude coefficient (estimate)"),
        Var("wavelength", "parameter", _WAVE.wavelength, "m", "body wavelength (documents: 109.2 in)", min=1e-6),
        Var("frequency", "parameter", _WAVE.frequency, "Hz", "tail-beat frequency", min=1e-9),
        Var("averaging_time", "parameter", 1.0, "s", "window of the running amplitudes", min=1e-6),
        Var("U", "input", DEFAULT_SPEED, "m/s", "forward speed"),
        *vector(
            "tau",
            N_LINKS,
            "output",
            unit="N.m",
            depends=("U",),
            description="continuous-model hydrodynamic load on joint {i}",
        ),
        *vector(
            "tau_amplitude",
            N_LINKS,
            "output",
            unit="N.m",
            description="peak |load| on joint {i} over the last averaging_time",
        ),
    )
    DEFAULT_EXPERIMENT = (0.0, 10.0, 0.001)
    STATIC_ATTRIBUTES = ("params", "wave")

    def setup(self) -> None:
        g = self.get
        self.params = tail_parameters_from(self)
        self.wave = SpineWave(c1=g("c1"), c2=g("c2"), wavelength=g("wavelength"), frequency=g("frequency"))
        self.window = RunningWindow(g("averaging_time"), N_LINKS)
        self._cache = None

    def _loads(self, t: float):
        """Loads at time t for the current U (the step and the outputs after it share one evaluation)."""
        U = self.get("U")
        if xp.is_symbolic(t, U):  # traced (the native twin): no memo
            return continuous_joint_loads(self.params, self.wave, t, U)[0]
        key = (t, float(U))
        if self._cache is None or self._cache[0] != key:
            self._cache = (key, continuous_joint_loads(self.params, self.wave, key[0], key[1])[0])
        return self._cache[1]

    def step(self, t: float, h: float) -> None:
        loads = self._loads(t + h)
        if xp.is_symbolic(loads) or all(math.isfinite(v) for v in loads):
            self.window.add(loads, h)

    def compute_outputs(self, t: float) -> None:
        self.set("tau", self._loads(t))
        self.set("tau_amplitude", self.window.amplitude())
