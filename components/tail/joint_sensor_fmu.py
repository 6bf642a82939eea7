"""FMU wrapper: ``JointSensor`` — joint-angle converters and rate sensors with noise (REFERENCE A3).

Angles: a ``bits``-bit converter over ±``full_scale`` (default 12 bits over ±0.3 rad, one level ≈ 1.5·10⁻⁴ rad)
with uniform noise of up to ``noise_levels`` levels (default 20: the documents' "noise to 20 quantization
levels"). Rates come from rate sensors of their own (``rate_*`` parameters, estimates: 12 bits over ±4 rad/s,
10 levels), never from differencing the quantised angle. The noise is drawn once per communication step from
the counter-based generator seeded with ``seed``: reading k (the communication point's count, the FMU's
whole state) takes the draws 8k … 8k + 7 (components/tail/sensor.py). The native twin fills them from the C twin
of the generator (``counter_rng.h``); its converter resolutions ``bits`` and ``rate_bits`` are fixed at their
defaults (``NATIVE_STRUCTURAL``: the code range is a power of two of them).

Inputs are the true joint states (``q_true``, ``qd_true``), outputs the measurements (``q``, ``qd``).
"""

from __future__ import annotations

from biouuv.components import backend
from biouuv.components.tail.parameters import N_LINKS
from biouuv.components.tail.sensor import Converter
from biouuv.components.tail.sensor import JointSensor as SensorModel
from biouuv.slave import BiouuvSlave, Var, vector


class JointSensor(BiouuvSlave):
    """Quantised, noisy joint-angle and joint-rate measurements of the VCUUV tail."""

    VARIABLES = (
        Var("bits", "parameter", 12, description="angle converter resolution", min=1, max=52),
        Var("full_scale", "parameter", 0.3, "rad", "angle converter range ±full_scale", min=1e-12),
        Var("noise_levels", "parameter", 20.0, "1", "angle noise amplitude in quantisation levels", min=0.0),
        Var("rate_bits", "parameter", 12, description="rate sensor resolution (estimate)", min=1, max=52),
        Var("rate_full_scale", "parameter", 4.0, "rad/s", "rate sensor range (estimate)", min=1e-12),
        Var("rate_noise_levels", "parameter", 10.0, "1", "rate noise in levels (estimate)", min=0.0),
        Var("seed", "parameter", 0, description="seed of the noise generator"),
        *vector("q_true", N_LINKS, "input", unit="rad", description="true angle of joint {i}"),
        *vector("qd_true", N_LINKS, "input", unit="rad/s", description="true rate of joint {i}"),
        *vector(
            "q",
            N_LINKS,
            "output",
            unit="rad",
            depends=tuple(f"q_true[{i}]" for i in range(1, N_LINKS + 1)),
            description="measured angle of joint {i}",
        ),
        *vector(
            "qd",
            N_LINKS,
            "output",
            unit="rad/s",
            depends=tuple(f"qd_true[{i}]" for i in range(1, N_LINKS + 1)),
            description="measured rate of joint {i}",
        ),
    )
    DEFAULT_EXPERIMENT = (0.0, 10.0, 0.001)
    STATIC_ATTRIBUTES = ("sensor",)
    NATIVE_STRUCTURAL = ("bits", "rate_bits")

    def setup(self) -> None:
        g = self.get
        self.sensor = SensorModel(
            angle=Converter(int(g("bits")), g("full_scale"), g("noise_levels")),
            rate=Converter(int(g("rate_bits")), g("rate_full_scale"), g("rate_noise_levels")),
            seed=g("seed"),
        )
        self.sample = 0  # the reading of this communication point
        self._noise = None  # memo: (sample, its noise)

    def step(self, t: float, h: float) -> None:
        self.sample = self.sample + 1  # the reading of the next communication point

    def _reading_noise(self):
        """The current reading's unit noise (drawn once per reading in Python; every call when traced)."""
        if self._noise is None or backend.is_symbolic(self.sample) or self._noise[0] != self.sample:
            self._noise = (self.sample, self.sensor.noise(self.sample))
        return self._noise[1]

    def compute_outputs(self, t: float) -> None:
        q, qd = self.sensor.read(self.get("q_true"), self.get("qd_true"), self._reading_noise())
        self.set("q", q)
        self.set("qd", qd)
