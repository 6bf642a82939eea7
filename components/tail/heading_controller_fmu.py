"""FMU wrapper: ``HeadingController`` — heading and yaw-rate feedback for the free-swimming VCUUV, steering
through a bias on the tail's joint trajectory (:mod:`.heading`; README "VCUUV free swimming").

Sits between ``TailTrajectory`` and ``TailController``: q_ref = q_traj + w δ (and the rates and accelerations
of the bias, so the computed torque tracks it). δ_c = sat(K_ψ (ψ_ref − ψ̄) − K_r r̄, ±δ_max) from the one-beat
running means of the hull's ψ and r, through a critically damped filter. The bias shares w_i ∝ q_max − a_i
keep every joint's reference within ±q_max (the actuators' range). The gains are designed at initialisation
on the linear sway–yaw model at ``design_speed`` (:func:`.heading.nomoto_model`, :func:`.heading.design_gains`)
and published as outputs; ``psi_ref`` is an input (a scenario event steps it).
"""

from __future__ import annotations

from biouuv.components import backend as xp
from biouuv.components.tail.fmu_variables import HYDRO_PARAMETERS, RIGID_PARAMETERS, tail_parameters_from
from biouuv.components.tail.heading import Q_MAX, HeadingLaw, bias_weights, design_gains, nomoto_model
from biouuv.components.tail.hull import DEFAULT_HULL, HullModel
from biouuv.components.tail.lighthill import DiscreteLighthill
from biouuv.components.tail.parameters import N_LINKS
from biouuv.components.tail.trajectory import AMPLITUDES_DEG
from biouuv.slave import BiouuvSlave, Var, vector
from biouuv.units import DEG

_TRAJ = tuple(f"{n}[{i}]" for n in ("q_traj", "qd_traj", "qdd_traj") for i in range(1, N_LINKS + 1))


class HeadingController(BiouuvSlave):
    """Heading control of the VCUUV by a bias on the tail's joint trajectory."""

    VARIABLES = (
        *RIGID_PARAMETERS,
        *HYDRO_PARAMETERS,
        Var(
            "design_speed",
            "parameter",
            1.12,
            "m/s",
            "surge speed of the gain design (the free-swimming cruise)",
            min=1e-3,
        ),
        Var("bandwidth", "parameter", 0.6, "rad/s", "closed-loop natural frequency of the design", min=1e-6),
        Var("damping", "parameter", 0.7, "1", "closed-loop damping ratio of the design", min=0.0),
        Var(
            "filter_omega",
            "parameter",
            4.0,
            "rad/s",
            "bias filter (critically damped), below the beat (2π rad/s)",
            min=1e-6,
        ),
        Var("window", "parameter", 1.0, "s", "running mean of ψ and r: one tail-beat period", min=1e-6),
        Var("q_max", "parameter", Q_MAX, "rad", "actuator range |q_i| (estimate: the documents' 0.3 rad)", min=1e-6),
        *vector(
            "a", N_LINKS, "parameter", start=AMPLITUDES_DEG, unit="deg", description="stroke amplitude of joint {i}"
        ),
        *vector("q_traj", N_LINKS, "input", unit="rad", description="stroke reference of joint {i} (TailTrajectory.q)"),
        *vector("qd_traj", N_LINKS, "input", unit="rad/s", description="its rate"),
        *vector("qdd_traj", N_LINKS, "input", unit="rad/s2", description="its acceleration"),
        Var("psi", "input", 0.0, "rad", "hull heading (continuous)"),
        Var("r", "input", 0.0, "rad/s", "hull yaw rate"),
        Var("psi_ref", "input", 0.0, "rad", "heading command (continuous: π = half a turn to starboard)"),
        *vector("q_ref", N_LINKS, "output", unit="rad", depends=_TRAJ, description="biased reference of joint {i}"),
        *vector("qd_ref", N_LINKS, "output", unit="rad/s", depends=_TRAJ, description="its rate"),
        *vector("qdd_ref", N_LINKS, "output", unit="rad/s2", depends=_TRAJ, description="its acceleration"),
        Var("bias", "output", 0.0, "rad", "δ: the bias of the trailing-edge slope (Σ of the joints' biases)"),
        Var("bias_command", "output", 0.0, "rad", "δ_c, before the filter"),
        Var("psi_avg", "output", 0.0, "rad", "ψ̄: heading averaged over the last window"),
        Var("r_avg", "output", 0.0, "rad/s", "r̄: yaw rate averaged over the last window"),
        Var("bias_limit", "output", 0.0, "rad", "δ_max = Σ (q_max − a_i)"),
        Var("k_psi", "output", 0.0, "1", "K_ψ from the design"),
        Var("k_r", "output", 0.0, "s", "K_r from the design"),
    )
    DEFAULT_EXPERIMENT = (0.0, 30.0, 0.001)
    STATIC_ATTRIBUTES = ("law",)  # its state (window, command, bias) is mirrored as the wrapper's own
    #: the native twin's gain design (the linearised hull and tail, central differences, eigenvalues) runs at
    #: build time, at the defaults of the parameters it depends on; free: filter_omega and window
    NATIVE_STRUCTURAL = (
        *(v.name for v in (*RIGID_PARAMETERS, *HYDRO_PARAMETERS)),
        *("design_speed", "bandwidth", "damping", "q_max"),
        *(f"a[{i}]" for i in range(1, N_LINKS + 1)),
    )

    def setup(self) -> None:
        tail = tail_parameters_from(self)
        weights, limit = bias_weights(self.get("a") * DEG, float(self.get("q_max")))
        model = nomoto_model(
            HullModel(DEFAULT_HULL, tail), DiscreteLighthill(tail), float(self.get("design_speed")), weights
        )
        gains = design_gains(
            model,
            float(self.get("bandwidth")),
            float(self.get("damping")),
            filter_omega=xp.scalar(self.get("filter_omega")),
            window=xp.scalar(self.get("window")),
        )
        self.law = HeadingLaw(gains, weights, limit)
        self.window, self.command, self.bias = self.law.window, self.law.command, self.law.bias

    def _law(self) -> HeadingLaw:
        """The law with the wrapper's state (the wrapper holds it: the native twin's state is its attributes)."""
        law = self.law
        law.window, law.command, law.bias = self.window, self.command, self.bias
        return law

    def step(self, t: float, h: float) -> None:
        g = self.get
        law = self._law()
        law.step(h, xp.scalar(g("psi")), xp.scalar(g("r")), xp.scalar(g("psi_ref")))
        self.command, self.bias = law.command, law.bias

    def compute_outputs(self, t: float) -> None:
        law = self._law()
        q, qd, qdd = law.biased_reference(self.get("q_traj"), self.get("qd_traj"), self.get("qdd_traj"))
        self.set("q_ref", q)
        self.set("qd_ref", qd)
        self.set("qdd_ref", qdd)
        self.set("bias", law.bias.value)
        self.set("bias_command", law.command)
        psi_avg, r_avg = law.means()
        self.set("psi_avg", psi_avg)
        self.set("r_avg", r_avg)
        self.set("bias_limit", law.bias_limit)
        self.set("k_psi", law.gains.k_psi)
        self.set("k_r", law.gains.k_r)
