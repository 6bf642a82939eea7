"""Hydraulic actuation of the tail (components/tail/hydraulics.py): the orifice law and the valve rating, the
linkage's moment arm by virtual work, the sizing rules, the exact Jacobian, the inner pressure loop's design
margin from the linearised model, and the stiff pressure dynamics — ROS2 sub-steps against scipy's Radau,
explicit RK4 unstable at the same step."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from biouuv.components.tail.hydraulics import (
    CROSSOVER_RATIO,
    SLIDES_CAUDAL_TORQUE,
    HydraulicActuators,
    HydraulicDesign,
    design_actuators,
    hydraulic_modes,
    joint_states,
    moment_arm,
    piston_displacement,
    selected_valve_bandwidth,
)
from biouuv.components.tail.model import TailModel, steady_torques
from biouuv.components.tail.parameters import DEFAULT_SPEED
from biouuv.components.tail.trajectory import DEFAULT_TRAJECTORY
from biouuv.units import INCH_POUND_FORCE

_, RATES, TAU = steady_torques(TailModel(), DEFAULT_SPEED)
TORQUES = np.array([*np.abs(TAU).max(axis=0)[:3], SLIDES_CAUDAL_TORQUE])


def _design(**changes) -> HydraulicDesign:
    return design_actuators(TORQUES, RATES, DEFAULT_TRAJECTORY.period, **changes)


def _state(act: HydraulicActuators, spool, p1, p2) -> np.ndarray:
    y = act.initial_state()
    s = joint_states(y)
    s[:, 0], s[:, 2], s[:, 3] = spool, p1, p2
    return y


# ---- geometry and sizing --------------------------------------------------------------------------------
def test_moment_arm_is_the_derivative_of_the_piston_stroke_and_torque_follows_by_virtual_work():
    d = _design()
    q = np.array([0.25, -0.2, 0.1, -0.28])
    arm = moment_arm(q, d)
    fd = (piston_displacement(q + 1e-7, d) - piston_displacement(q - 1e-7, d)) / 2e-7
    assert arm == pytest.approx(fd, rel=1e-7)
    # the limit D ≫ r: a crank pushed by a far-away cylinder, a = r cos q
    r = np.asarray(d.crank_radius)
    far = replace(d, base_distance=tuple(1e4 * r))
    assert moment_arm(q, far) == pytest.approx(r * np.cos(q), rel=2e-4)
    # τ δq = F δz: the torque of a load pressure
    act = HydraulicActuators(d)
    act.hold(np.zeros(4), q, np.zeros(4))
    y = _state(act, 0.0, 12e6, 4e6)
    force = np.asarray(d.piston_area) * 8e6
    assert act.torque(y) == pytest.approx(force * fd, rel=1e-6)


def test_sizing_follows_moogs_procedure():
    d = _design()
    p_s = d.supply_pressure
    arm0 = moment_arm(np.zeros(4), d)
    area = np.asarray(d.piston_area)
    assert area * arm0 * p_s == pytest.approx(1.3 * TORQUES)  # stall torque 1.3 × the design torque
    # at p_L = P_s/1.3 and full opening the valve passes 1.1 × the peak motion flow
    k = d.valve_gain
    loaded = k * np.sqrt((p_s - p_s / 1.3) / 2.0)
    assert loaded == pytest.approx(1.1 * area * arm0 * np.abs(RATES).max(axis=0))
    # the stroke covers the joint range ±0.3 rad in both directions
    for sign in (1.0, -1.0):
        assert np.all(np.abs(piston_displacement(np.full(4, sign * d.joint_range), d)) <= 0.5 * np.asarray(d.stroke))
    assert TORQUES[3] / INCH_POUND_FORCE == pytest.approx(1000.0)
    assert TORQUES[:3] / INCH_POUND_FORCE == pytest.approx([2306.7, 1824.4, 1107.2], rel=1e-4)  # README loads


def test_valve_passes_its_rated_flow_at_the_rated_drop_and_follows_the_orifice_law():
    """Q ∝ x √ΔP: at full opening and a total valve drop ΔP_r (P_s − p_L = ΔP_r, chambers symmetric) the
    load flow is the catalogue's rated flow; half the opening halves it, four times the drop doubles it."""
    d = _design()
    act = HydraulicActuators(d)
    p_s, drop = d.supply_pressure, d.rated_pressure_drop
    p_l = p_s - drop
    y = _state(act, 1.0, 0.5 * (p_s + p_l), 0.5 * (p_s - p_l))
    flows = act.flows(y)
    assert flows.q1 == pytest.approx(np.asarray(d.rated_flow), rel=1e-6)
    assert -flows.q2 == pytest.approx(np.asarray(d.rated_flow), rel=1e-6)
    assert act.flows(_state(act, 0.5, 0.5 * (p_s + p_l), 0.5 * (p_s - p_l))).q1 == pytest.approx(0.5 * flows.q1)
    p_l4 = p_s - drop / 4.0
    quarter = act.flows(_state(act, 1.0, 0.5 * (p_s + p_l4), 0.5 * (p_s - p_l4))).q1
    assert flows.q1 == pytest.approx(2.0 * quarter, rel=1e-6)
    reverse = act.flows(_state(act, -1.0, 0.5 * (p_s - p_l), 0.5 * (p_s + p_l)))
    assert reverse.q1 == pytest.approx(-flows.q1, rel=1e-9)  # symmetric valve


def test_the_valve_selection_clears_the_tails_hydraulic_modes_three_times():
    d = _design()
    modes = hydraulic_modes(d, TailModel().mass_matrix(np.zeros(4)))
    assert np.all(np.diff(modes) > 0.0) and modes[0] > 0.0
    assert selected_valve_bandwidth(d, TailModel().mass_matrix(np.zeros(4))) == pytest.approx(3.0 * modes[-1])


# ---- the model's Jacobian, the pressure loop ---------------------------------------------------------
@pytest.mark.parametrize(
    "spool, p1, p2",
    [
        ([0.3, -0.2, 0.5, -0.7], [12e6, 9e6, 11e6, 8e6], [8e6, 11e6, 9e6, 12e6]),
        ([0.9, -0.95, 0.02, -0.01], [20.6e6, 0.2e6, 10e6, 10e6], [0.05e6, 20.5e6, 10e6, 10e6]),  # near the ends
    ],
    ids=["mid", "near_supply_and_return"],
)
def test_jacobian_matches_finite_differences(spool, p1, p2):
    act = HydraulicActuators(_design())
    act.hold(np.array([100.0, -80.0, 50.0, 30.0]), np.array([0.1, 0.2, -0.1, 0.05]), np.array([0.5, -0.5, 0.8, 1.0]))
    y = _state(act, np.array(spool), np.array(p1), np.array(p2))
    y[-1] = 0.98 * act.design.supply_pressure
    jac = act.jacobian(y)
    fd = np.zeros_like(jac)
    for k in range(len(y)):
        e = np.zeros(len(y))
        e[k] = 1e-7 * max(1.0, abs(y[k]))
        fd[:, k] = (act.rhs(y + e) - act.rhs(y - e)) / (2.0 * e[k])
    assert np.abs(jac - fd).max() <= 1e-6 * np.abs(jac).max()


def test_pressure_loop_has_its_designed_crossover_and_phase_margin():
    """The loop of one joint broken at the valve command, from the exact linearisation (blocked load, centre
    pose): |L(jω)| = 1 at ω_c = 0.36 ω_v within 10 % (the gain formula neglects the spool's |G| = 0.97 and
    the orifice's flow-pressure slope), and the phase margin 60° ± 6°."""
    d = _design()
    act = HydraulicActuators(d)
    act.hold(np.zeros(4), np.zeros(4), np.zeros(4))
    y = _state(act, 1e-4, 0.5 * d.supply_pressure, 0.5 * d.supply_pressure)  # just open: the forward lands
    jac = act.jacobian(y)
    w2 = d.omega_v**2
    for j in range(4):
        a = jac[4 * j : 4 * j + 4, 4 * j : 4 * j + 4].copy()
        a[1, 2] = a[1, 3] = 0.0  # open the loop: u is the input
        b = np.array([0.0, w2, 0.0, 0.0])
        c = np.array([0.0, 0.0, 1.0, -1.0]) * act.gain_per_pa[j]  # the feedback signal K_p p_L / P_s

        def loop(omega: float, a=a, b=b, c=c) -> complex:
            return complex(c @ np.linalg.solve(1j * omega * np.eye(4) - a, b))

        crossing = brentq(lambda w, loop=loop: abs(loop(w)) - 1.0, 0.05 * d.omega_v, 3.0 * d.omega_v, xtol=1e-9)
        assert crossing == pytest.approx(CROSSOVER_RATIO * d.omega_v, rel=0.1)
        margin = 180.0 + math.degrees(np.angle(loop(crossing)))  # L = c (jω − A)⁻¹ b, negative feedback
        assert margin == pytest.approx(60.0, abs=6.0)


def test_blocked_load_delivers_the_commanded_torque():
    """Joint held still, a torque step of half the design torque: the inner loop delivers it within 0.5 %
    after 50 ms (the flow feed-forward covers the leakage; the pump's droop band shifts P_sup a little)."""
    d = _design()
    act = HydraulicActuators(d)
    command = 0.5 * TORQUES * np.array([1.0, -1.0, 1.0, -1.0])
    act.hold(command, np.zeros(4), np.zeros(4))
    y = act.initial_state()
    for _ in range(50):
        y = act.integrate(y, 1e-3)
    assert act.torque(y) == pytest.approx(command, rel=5e-3)


# ---- stiffness and the integrator ---------------------------------------------------------------------
def _near_stall(act: HydraulicActuators) -> np.ndarray:
    """A hard state: commands above the stall torque, spools nearly fully open, the draining chambers within
    the orifice's laminar band (Δ_t ≈ 480 Pa) of the return pressure — where β/V · ∂Q/∂p is largest."""
    act.hold(TORQUES * np.array([1.4, -1.4, 1.4, 1.4]), np.array([0.1, -0.15, 0.12, 0.2]), np.zeros(4))
    y = act.initial_state()
    s = joint_states(y)
    s[:, 0] = [0.95, -0.95, 0.95, 0.95]
    s[:, 2] = [act.design.supply_pressure - 2e6, 200.0, act.design.supply_pressure - 2e6, 20.0e6]
    s[:, 3] = [200.0, act.design.supply_pressure - 2e6, 200.0, 300.0]
    return y


def _radau(act: HydraulicActuators, y0: np.ndarray, inputs: list, h: float = 1e-3) -> list[np.ndarray]:
    """Reference: scipy's Radau at rtol 1e-9 over each step with that step's inputs held."""
    out, y = [], y0
    atol = np.r_[np.tile([1e-9, 1e-6, 1e-2, 1e-2], 4), 1e-2]
    for held in inputs:
        act.hold(*held)
        sol = solve_ivp(
            lambda t, z: act.rhs(z), (0.0, h), y, method="Radau", rtol=1e-9, atol=atol, jac=lambda t, z: act.jacobian(z)
        )
        assert sol.success
        y = sol.y[:, -1]
        out.append(y)
    return out


def _torque_errors(act, y0, inputs, reference, substeps) -> list[float]:
    """Largest |τ_ROS2 − τ_Radau| / design torque over the steps, for each sub-step count."""
    errors = []
    for n in substeps:
        y, err = y0.copy(), 0.0
        for held, ref in zip(inputs, reference, strict=True):
            act.hold(*held)
            y = act.integrate(y, 1e-3, n)
            err = max(err, float(np.max(np.abs(act.torque(y) - act.torque(ref)) / TORQUES)))
        errors.append(err)
    return errors


def test_pressure_dynamics_are_stiff_near_stall_and_ros2_stays_stable_at_any_substep():
    """Near stall the chambers relax through the laminar end of the orifice law: the Jacobian's spectral
    radius times the 1 ms step exceeds 28 (measured 64), ten times the stability limit of explicit RK4. ROS2 is
    L-stable: at one sub-step per step it stays within 2 % of the design torque of Radau's solution over 10
    ms, and the error falls as the sub-steps shrink (measured 1.6 %, 0.74 %, 0.37 % at 1, 2, 3)."""
    act = HydraulicActuators(_design())
    y0 = _near_stall(act)
    assert float(np.abs(np.linalg.eigvals(act.jacobian(y0))).max()) * 1e-3 > 28.0
    held = (act.p_cmd * act.area * act.arm, np.array([0.1, -0.15, 0.12, 0.2]), np.zeros(4))
    inputs = [held] * 10
    errors = _torque_errors(act, y0, inputs, _radau(act, y0, inputs), (1, 2, 3))
    assert errors[0] < 0.02
    assert errors[0] > errors[1] > errors[2]


def test_ros2_at_the_automatic_substep_follows_radau_on_the_tails_motion():
    """The actuator driven as in the tail scenario: the reference motion's torques (sampled 256 per period)
    and joint motion, held per 1 ms step; from a state Radau reached after 10 steps, 15 steps compared.
    ROS2 at the automatic sub-step (each ≤ 1/ω_v: 3 at 370 Hz) stays within 0.5 % of the design torque
    (measured 0.31 %), four times the sub-steps within 0.1 %."""
    inputs = []
    for k in range(25):
        t = DEFAULT_TRAJECTORY.ramp_time + 1e-3 * k
        q, qd, _ = DEFAULT_TRAJECTORY(t)
        i = round((t - DEFAULT_TRAJECTORY.ramp_time) / DEFAULT_TRAJECTORY.period * len(TAU)) % len(TAU)
        inputs.append((TAU[i], q, qd))
    act = HydraulicActuators(_design())
    reference = _radau(act, act.initial_state(), inputs)
    auto = act.substeps(1e-3)
    assert auto == 3
    errors = _torque_errors(act, reference[9], inputs[10:], reference[10:], (auto, 4 * auto))
    assert errors[0] < 5e-3
    assert errors[1] < 1e-3


def test_default_valve_bandwidth_is_the_selection_rules_for_the_default_sizing():
    d = _design()
    rule = selected_valve_bandwidth(d, TailModel().mass_matrix(np.zeros(4)))
    assert d.valve_bandwidth == pytest.approx(round(rule, -1))
    assert rule == pytest.approx(371.6, abs=0.1)  # 3 × 123.9 Hz (regression guard beside the rule above)
