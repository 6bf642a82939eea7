"""FMU wrapper: ``TorqueDisturbance`` — the documents' 15 % caudal disturbance (REFERENCE A3).

An external lateral force F(t) on the caudal fin, normal to it, applied ``distance`` aft of the caudal joint
(default: the fin's planform centroid, an estimate), whose moment about the caudal joint is ``moment``
(default 150 in·lbf = 16.9 N·m, "15 % of input"); it loads every joint through the fin's Jacobian,
τ_ext = J_finᵀ F (components/tail/disturbance.py). Shapes: ``step``, ``sine`` (frequency, phase), ``random``
(piecewise constant over ``hold``, uniform in ±F₀, seeded), ``none``; nothing before ``start_time``.
The optional inputs ``q[i]`` give the pose for the Jacobian (straight tail if unconnected).
The native twin holds ``shape`` as the index of its value in ``SHAPES`` and draws the random shape's values
from the C twin of the counter-based generator (``counter_rng.h``).
"""

from __future__ import annotations

from biouuv.components.tail.disturbance import DISTURBANCE_MOMENT, SHAPES, FinDisturbance, fin_centre_of_pressure
from biouuv.components.tail.fmu_variables import RIGID_PARAMETERS, tail_parameters_from
from biouuv.components.tail.parameters import DEFAULT_TAIL, N_LINKS
from biouuv.slave import BiouuvSlave, Var, vector

_Q = tuple(f"q[{i}]" for i in range(1, N_LINKS + 1))


class TorqueDisturbance(BiouuvSlave):
    """Lateral force on the VCUUV caudal fin mapped to joint torques τ_ext = J_finᵀ F."""

    VARIABLES = (
        *RIGID_PARAMETERS[:N_LINKS],  # the link lengths give the fin's Jacobian
        Var("shape", "parameter", "step", description="step | sine | random | none", choices=SHAPES),
        Var("moment", "parameter", DISTURBANCE_MOMENT, "N.m", "moment of the fin force about the caudal joint"),
        Var("start_time", "parameter", 2.0, "s", "time the disturbance starts"),
        Var("frequency", "parameter", 1.0, "Hz", "frequency of the sine", min=1e-9),
        Var("phase", "parameter", 0.0, "rad", "phase of the sine"),
        Var("hold", "parameter", 0.1, "s", "hold time of the random shape", min=1e-9),
        Var("seed", "parameter", 0, description="seed of the random shape"),
        Var(
            "distance",
            "parameter",
            fin_centre_of_pressure(DEFAULT_TAIL),
            "m",
            "point of application aft of the caudal joint (estimate: planform centroid)",
            min=1e-9,
        ),
        *vector("q", N_LINKS, "input", unit="rad", description="angle of joint {i} (pose of the Jacobian)"),
        *vector("tau_ext", N_LINKS, "output", unit="N.m", depends=_Q, description="disturbance torque on joint {i}"),
        Var("force", "output", 0.0, "N", "lateral force on the fin"),
        Var("caudal_moment", "output", 0.0, "N.m", "its moment about the caudal joint"),
    )
    DEFAULT_EXPERIMENT = (0.0, 10.0, 0.001)
    STATIC_ATTRIBUTES = ("disturbance",)

    def setup(self) -> None:
        g = self.get
        self.disturbance = FinDisturbance(
            tail_parameters_from(self),
            shape=g("shape"),
            moment=g("moment"),
            start_time=g("start_time"),
            frequency=g("frequency"),
            phase=g("phase"),
            seed=g("seed"),
            hold=g("hold"),
            distance=g("distance"),
        )

    def step(self, t: float, h: float) -> None:
        """The disturbance is a function of time and pose: nothing to integrate."""

    def compute_outputs(self, t: float) -> None:
        self.set("tau_ext", self.disturbance.torques(t, self.get("q")))
        self.set("force", self.disturbance.force(t))
        self.set("caudal_moment", self.disturbance.caudal_moment(t))
