"""FMU wrapper: ``HydraulicActuator`` — the tail's four valve-controlled cylinders and their supply, between the
controller and the plant (slides "Modeling – Hydraulic Actuation"; components/tail/hydraulics.py has the
equations and the source of every number).

Per joint a servovalve (second-order spool, its 90° phase point ``valve_bandwidth``; orifice law
Q ∝ x √ΔP), two chambers with the oil's bulk modulus, a double-rod cylinder on a crank (torque = load
pressure × area × a(q)), cross-port leakage and the valve's tare flow, and an inner pressure loop that turns
the torque command into a valve command; one pressure-compensated pump and an accumulator for all four.
The sizes (piston areas, strokes, rated valve flows, pump flow, accumulator) follow at initialisation from
``design_torque`` and the joint rates of the documents' reference motion (Moog's selection procedure,
:func:`~biouuv.components.tail.hydraulics.design_actuators`); they are published as outputs.

Defaults of ``design_torque``: joints 1–3 the peak torques of the reference motion at 8 ft/s (REFERENCE A4's
≈ 2300, 1820, 1110 in·lbf), the caudal joint the slides' 1000 in·lbf ("150 in-lbf = 15 % of input"), which
exceeds our 445 in·lbf estimate — so the design covers both figures.

Integration: ROS2 (L-stable Rosenbrock, exact Jacobian) on ``substeps`` sub-steps per communication step
(0: automatic, each at most 1/ω_v). The outputs are functions of the state and of the pose held at the
start of the last step (no direct feedthrough), so a Gauss-Seidel master steps the actuator before the
plant and the plant integrates the torque the actuator reached.

Native twin (``biouuv build --native``): every parameter stays free; the sizing runs in the generated C at
initialisation. The step is generated for at most ``MAX_TRACED_SUBSTEPS`` (8) sub-steps, the n-th state kept by
selection (:meth:`~biouuv.components.tail.hydraulics.HydraulicActuators.integrate`), so the two flavours take the
same sub-steps for any n ≤ 8 (``substeps``, or automatic: h ≤ 8/ω_v, 3.4 ms at 370 Hz); a step needing more is a
discarded step of the native FMU (the pythonfmu FMU takes any count).
"""

from __future__ import annotations

import numpy as np

from biouuv.components import backend as xp
from biouuv.components.tail.hydraulics import (
    SLIDES_CAUDAL_TORQUE,
    HydraulicActuators,
    HydraulicDesign,
    design_actuators,
    joint_states,
    moment_arm,
)
from biouuv.components.tail.model import TailModel, steady_torques
from biouuv.components.tail.parameters import DEFAULT_SPEED, N_LINKS
from biouuv.components.tail.trajectory import DEFAULT_TRAJECTORY
from biouuv.slave import BiouuvSlave, Var, vector

_D = HydraulicDesign()
_PERIOD_T, _PERIOD_RATES, _PERIOD_TAU = steady_torques(TailModel(), DEFAULT_SPEED)
DESIGN_TORQUES = (*np.abs(_PERIOD_TAU).max(axis=0)[:3], SLIDES_CAUDAL_TORQUE)


class HydraulicActuator(BiouuvSlave):
    """Servovalve-controlled hydraulic cylinders of the VCUUV tail with pump and accumulator."""

    VARIABLES = (
        *vector(
            "design_torque",
            N_LINKS,
            "parameter",
            start=DESIGN_TORQUES,
            unit="N.m",
            min=1e-6,
            description="torque joint {i}'s cylinder is sized for (estimate; see the module docstring)",
        ),
        Var("supply_pressure", "parameter", _D.supply_pressure, "Pa", "pump setting P_s (3000 psi)", min=1e5),
        Var("valve_bandwidth", "parameter", _D.valve_bandwidth, "Hz", "servovalve 90° phase frequency", min=1e-3),
        Var("valve_damping", "parameter", _D.valve_damping, "1", "damping ratio of the spool model", min=1e-3),
        Var("bulk_modulus", "parameter", _D.bulk_modulus, "Pa", "effective bulk modulus of the oil", min=1e6),
        Var("tare_flow", "parameter", _D.tare_flow, "m3/s", "pilot (tare) flow per valve at P_s", min=0.0),
        Var("leakage", "parameter", _D.leakage, "m3/Pa.s", "cylinder cross-port leakage coefficient", min=0.0),
        Var("dead_volume", "parameter", _D.dead_volume, "m3", "oil volume per chamber beyond the swept", min=1e-9),
        Var("line_volume", "parameter", _D.line_volume, "m3", "supply line volume", min=1e-9),
        *vector(
            "crank_radius", N_LINKS, "parameter", start=_D.crank_radius, unit="m", min=1e-6, description="crank r, {i}"
        ),
        *vector(
            "base_distance",
            N_LINKS,
            "parameter",
            start=_D.base_distance,
            unit="m",
            min=1e-6,
            description="cylinder body pin behind joint {i}",
        ),
        Var("substeps", "parameter", 0, description="ROS2 sub-steps per step (0: each at most 1/ω_v)", min=0),
        *vector("tau_cmd", N_LINKS, "input", unit="N.m", description="torque command for joint {i}"),
        *vector("q", N_LINKS, "input", unit="rad", description="angle of joint {i}"),
        *vector("qd", N_LINKS, "input", unit="rad/s", description="rate of joint {i}"),
        *vector("tau", N_LINKS, "output", unit="N.m", description="torque delivered to joint {i}"),
        *vector("p_load", N_LINKS, "output", unit="Pa", description="load pressure p₁ − p₂ of cylinder {i}"),
        *vector("flow", N_LINKS, "output", unit="m3/s", description="load flow (Q₁ − Q₂)/2 of valve {i}"),
        Var("power", "output", 0.0, "W", "hydraulic input power P_sup × pump flow (all joints)"),
        *vector("p_a", N_LINKS, "output", unit="Pa", description="pressure of chamber 1 of cylinder {i}"),
        *vector("p_b", N_LINKS, "output", unit="Pa", description="pressure of chamber 2 of cylinder {i}"),
        *vector("spool", N_LINKS, "output", unit="1", description="spool position of valve {i} (±1 full open)"),
        Var("p_supply", "output", 0.0, "Pa", "supply (accumulator) pressure"),
        Var("pump_flow", "output", 0.0, "m3/s", "pump delivery"),
        *vector("piston_area", N_LINKS, "output", unit="m2", description="sized piston area, cylinder {i}"),
        *vector("rated_flow", N_LINKS, "output", unit="m3/s", description="sized rated flow of valve {i}"),
        *vector("flow_limit", N_LINKS, "output", unit="m3/s", description="no-load flow of valve {i} at P_s"),
        Var("pump_capacity", "output", 0.0, "m3/s", "sized pump flow"),
        Var("accumulator_volume", "output", 0.0, "m3", "sized accumulator gas volume"),
    )
    DEFAULT_EXPERIMENT = (0.0, 10.0, 0.001)
    STATIC_ATTRIBUTES = ("actuators",)

    def setup(self) -> None:
        g = self.get
        base = HydraulicDesign(
            supply_pressure=g("supply_pressure"),
            regulation_band=_D.regulation_band / _D.supply_pressure * g("supply_pressure"),
            valve_bandwidth=g("valve_bandwidth"),
            valve_damping=g("valve_damping"),
            bulk_modulus=g("bulk_modulus"),
            tare_flow=g("tare_flow"),
            leakage=g("leakage"),
            dead_volume=g("dead_volume"),
            line_volume=g("line_volume"),
            crank_radius=tuple(g("crank_radius")),
            base_distance=tuple(g("base_distance")),
        )
        design = design_actuators(g("design_torque"), _PERIOD_RATES, DEFAULT_TRAJECTORY.period, base)
        self.actuators = HydraulicActuators(design)
        self.state = self.actuators.initial_state()
        self.arm = moment_arm(self.get("q"), design)  # of the pose held over the last step (FMU state)

    def step(self, t: float, h: float) -> None:
        act = self.actuators
        act.hold(self.get("tau_cmd"), self.get("q"), self.get("qd"))
        self.arm = act.arm
        n = self.get("substeps")
        self.state = act.integrate(self.state, h, xp.select(n > 0, n, act.substeps(h)))

    def compute_outputs(self, t: float) -> None:
        act, y = self.actuators, self.state  # outputs depend on the state and the pose of the last step only
        d = act.design
        flows = act.flows(y)
        joints = joint_states(y)
        self.set("tau", act.torque(y, self.arm))
        self.set("p_load", act.load_pressure(y))
        self.set("flow", 0.5 * (flows.q1 - flows.q2))
        self.set("power", xp.scalar(y[-1] * flows.pump))
        self.set("p_a", joints[:, 2])
        self.set("p_b", joints[:, 3])
        self.set("spool", joints[:, 0])
        self.set("p_supply", xp.scalar(y[-1]))
        self.set("pump_flow", xp.scalar(flows.pump))
        self.set("piston_area", xp.asarray(d.piston_area))
        self.set("rated_flow", xp.asarray(d.rated_flow))
        self.set("flow_limit", xp.asarray(d.rated_flow) * xp.sqrt(d.supply_pressure / d.rated_pressure_drop))
        self.set("pump_capacity", d.pump_flow)
        self.set("accumulator_volume", d.accumulator_volume)
