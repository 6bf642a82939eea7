"""Valve-controlled hydraulic actuation of the tail joints (slides "Modeling – Hydraulic Actuation", "Modeling
Approach": hydraulic cylinders on aluminium links; speaker notes #8: "hydraulic plant design – actuator sizing,
… charge accumulator"; "Conclusions": "no sensor / servovalve dynamics").

Per joint, a symmetric (double-rod) cylinder of piston area A and stroke S, its body pinned on the previous
link a distance D behind the joint and its rod on a crank of radius r on the next link, driven by a four-way
critically centred servovalve; all joints share a pressure-compensated pump with an accumulator.

**Moment arm** (virtual work). With the crank pin at r(−sin q, cos q) and the body pin at (−D, 0), the
cylinder length is L(q) = √(D² + r² − 2rD sin q); the piston displacement z = L(0) − L(q) and

    ż = a(q) q̇,   a(q) = −dL/dq = r D cos q / L(q),   τ = A (p₁ − p₂) a(q)                        [N m]

**Chambers** (oil of effective bulk modulus β): V₁ = V_d + A(S/2 + z), V₂ = V_d + A(S/2 − z) and

    ṗ₁ = β/V₁ (Q₁ − A ż − C_L (p₁ − p₂)),   ṗ₂ = β/V₂ (Q₂ + A ż + C_L (p₁ − p₂))

with C_L the cylinder's cross-port leakage. The load pressure is p_L = p₁ − p₂.

**Servovalve**: spool position x ∈ [−1, 1] (normalised), a second-order lag of the command u with its natural
frequency at the catalogue's 90° phase point f_v (Thayer, *Transfer functions for Moog servovalves*, Moog
Technical Bulletin 103):  ẍ = ω_v² (u − x) − 2 ζ_v ω_v ẋ,  ω_v = 2π f_v.  Orifice law per land (turbulent,
flow ∝ opening × √ΔP), rated flow Q_r at the catalogue's rated valve drop ΔP_r (both lands, so ΔP_r/2 per land):

    x ≥ 0:  Q₁ = K x g(P_sup − p₁),  Q₂ = −K x g(p₂ − P_T);   x < 0:  Q₁ = K x g(p₁ − P_T),  Q₂ = −K x g(P_sup − p₂)
    K = Q_r / √(ΔP_r / 2),   g(Δ) = Δ / (Δ² + Δ_t²)^¼ ≈ sign(Δ) √|Δ|

g is the orifice law made laminar below Δ_t (Ellman & Piché 1996, "A modified orifice flow formula for
numerical simulation of fluid power systems"), from a critical Reynolds number of 10 at the fully open port.
A tare (pilot-stage) flow C_v P_sup runs from supply to return through every valve.

**Supply**: pump flow Q_p = Q_max · clip((P_s + ΔP_reg/2 − P_sup)/ΔP_reg, 0, 1) (pressure compensator), an
accumulator (gas precharge P₀, volume V₀, polytropic exponent n) on a supply line of volume V_line:

    Ṗ_sup = (Q_p − Σ_i Q_supply,i − N C_v P_sup) / C(P_sup),   C = V_line/β + [P ≥ P₀] V_gas/(n P_abs)

Hydraulic input power P_in = P_sup Q_p (what the pump delivers; the motor's losses come on top).

**Inner pressure loop** (the actuator's own electronics, needed because a servovalve controls flow, not force):
p_L,cmd = τ_cmd / (A a(q)), valve command u = x_ff + K_p (p_L,cmd − p_L)/P_s with the flow feed-forward
x_ff = (A ż + C_L p_L,cmd) / (K √(max(P_s − sign·p_L,cmd, P_s/10)/2)) (the opening that supplies the motion's
flow at the commanded load pressure). K_p puts the loop's crossover at ω_c = 0.36 ω_v: the pressure plant is
an integrator ṗ_L = (2β/V_c)(K_q x − …), K_q = K√(P_s/2), so |K_p (2βK_q/(V_c P_s))/ω_c| = 1, and the spool's
second-order lag at 0.36 ω_v (ζ_v = 0.7) costs 30° — a 60° phase margin.

**Stiffness and integration.** The chamber pressures relax through the orifices at rates up to
β/V · ∂Q/∂p ≈ 10⁴–10⁵ s⁻¹ (the laminar end of g), far beyond the 1 ms communication step and the spool's
ω_v: :func:`integrate` uses the L-stable two-stage Rosenbrock method ROS2 (Verwer, Spee, Blom & Hundsdorfer,
SIAM J. Sci. Comput. 20, 1999; second order, γ = 1 + 1/√2) with the analytic Jacobian, on sub-steps of at
most 1/ω_v (accuracy of the spool dynamics; stiffness does not limit the sub-step).
``tests/tail/test_tail_hydraulics.py`` compares it with scipy's Radau at rtol 1e-10 and shows explicit RK4
unstable at the communication step.

Every number of :class:`HydraulicDesign` is an **estimate** (the documents give none); each field says where
it comes from. :func:`design_actuators` sizes cylinders, valves, pump and accumulator from the torques and
rates of the reference motion by Moog's servovalve selection procedure.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from biouuv.units import INCH, INCH_POUND_FORCE

from .parameters import N_LINKS

FloatArray = NDArray[np.float64]

PSI = 6894.757293168361  # Pa per psi
LITRE_PER_MINUTE = 1e-3 / 60.0  # m³/s per L/min
ATMOSPHERE = 101_325.0  # Pa: absolute pressure of the return line (gauge pressures are relative to it)
ROS2_GAMMA = 1.0 + 1.0 / math.sqrt(2.0)
CROSSOVER_RATIO = 0.36
"""ω_c/ω_v of the pressure loop: 60° phase margin against a second-order spool with ζ_v = 0.7 (docstring)."""

#: The caudal-joint torque the slides imply: "disturbances to 15 % of input (150 in-lbf)" → 1000 in·lbf.
SLIDES_CAUDAL_TORQUE = 1000.0 * INCH_POUND_FORCE


def _four(value: float) -> tuple[float, ...]:
    return (float(value),) * N_LINKS


@dataclass(frozen=True)
class HydraulicDesign:
    """Every parameter of the four actuators and their supply (SI units); all estimates, sources beside them.

    Per-joint tuples have 4 entries (joints 1–4). Sizes that follow from the loads (areas, strokes, valve and
    pump flows, accumulator) come from :func:`design_actuators`; build a design by hand only to vary them.
    """

    # -- oil and supply
    bulk_modulus: float = 100_000.0 * PSI  # effective, with hoses and entrained air: Merritt (1967) §2's design value
    oil_density: float = 870.0  # ISO VG 32 mineral oil at 40 °C
    oil_viscosity: float = 32e-6  # m²/s, ISO VG 32 at 40 °C
    supply_pressure: float = 3000.0 * PSI  # the servovalve catalogues' rating supply (Moog: 3000 psi / 210 bar)
    regulation_band: float = 0.05 * 3000.0 * PSI  # pressure-compensator droop, full flow to none (5 % of P_s)
    pump_flow: float = 0.0  # Q_max [m³/s]: design_actuators (1.1 × the mean demand)
    accumulator_volume: float = 0.0  # V₀ [m³]: design_actuators
    accumulator_precharge: float = 0.0  # P₀ [Pa gauge]: 0.9 × the lowest working pressure (Hydac/Parker rule)
    polytropic_exponent: float = 1.4  # nitrogen, adiabatic at the 2 Hz flow ripple
    line_volume: float = 71e-6  # 1 m of 3/8 in hose (9.5 mm bore) from the hull's power unit
    # -- servovalves
    rated_pressure_drop: float = 1000.0 * PSI  # the catalogues' rating: Q_r at 1000 psi total valve drop
    rated_flow: tuple[float, ...] = _four(0.0)  # Q_r [m³/s]: design_actuators (Moog's procedure, +10 %)
    valve_bandwidth: float = 370.0  # f_v [Hz], 90° phase point: Moog's rule, 3 × the tail's highest hydraulic
    # mode (124 Hz for the default sizing, selected_valve_bandwidth), rounded to 10 Hz
    valve_damping: float = 0.7  # ζ_v of the second-order spool model (Moog TB 103)
    tare_flow: float = 0.15 * LITRE_PER_MINUTE  # pilot-stage (tare) flow per valve at P_s: small two-stage valves
    critical_reynolds: float = 10.0  # laminar below it (Ellman & Piché 1996)
    discharge_coefficient: float = 0.61  # sharp-edged orifice
    port_opening: float = 0.25e-3  # m: spool stroke of a small servovalve at full opening (hydraulic diameter 2×)
    # -- cylinders and linkage
    crank_radius: tuple[float, ...] = (2.0 * INCH, 2.0 * INCH, 1.5 * INCH, 1.0 * INCH)  # inside the section
    # half-depths 8.3, 5.9, 3.0, 1.2 in at joints 1–4 (parameters.py)
    base_distance: tuple[float, ...] = (6.0 * INCH, 6.0 * INCH, 5.0 * INCH, 5.0 * INCH)  # body pin behind the
    # joint: about half the previous link (12, 12, 10 in; the hull's bridge for joint 1)
    piston_area: tuple[float, ...] = _four(0.0)  # A [m²]: design_actuators (stall force 1.3 × the design force)
    stroke: tuple[float, ...] = _four(0.0)  # S [m]: design_actuators (joint range ±joint_range)
    joint_range: float = 0.3  # rad: the documents' "0.3 rad caudal max" (also the angle converter's range)
    dead_volume: float = 2e-6  # m³ per chamber: valve manifold-mounted on the cylinder, drilled passages
    leakage: float = 0.05 * LITRE_PER_MINUTE / (1000.0 * PSI)  # C_L [m³/(s Pa)]: 0.05 L/min at 1000 psi

    def __post_init__(self) -> None:
        for name in ("rated_flow", "crank_radius", "base_distance", "piston_area", "stroke"):
            values = tuple(float(v) for v in getattr(self, name))
            if len(values) != N_LINKS:
                raise ValueError(f"HydraulicDesign.{name} must have {N_LINKS} entries, got {len(values)}")
            object.__setattr__(self, name, values)
        positive = ("bulk_modulus", "oil_density", "oil_viscosity", "supply_pressure", "regulation_band")
        for name in (*positive, "valve_bandwidth", "valve_damping", "rated_pressure_drop", "line_volume"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"HydraulicDesign.{name} must be > 0, got {getattr(self, name)}")
        if any(r <= 0.0 for r in self.crank_radius) or any(d <= 0.0 for d in self.base_distance):
            raise ValueError("HydraulicDesign: crank radii and base distances must be > 0")

    # -- derived constants
    @property
    def omega_v(self) -> float:
        """ω_v = 2π f_v [rad/s]."""
        return 2.0 * math.pi * self.valve_bandwidth

    @property
    def valve_gain(self) -> FloatArray:
        """K = Q_r / √(ΔP_r/2) per joint [m³/(s √Pa)]."""
        return np.asarray(self.rated_flow) / math.sqrt(0.5 * self.rated_pressure_drop)

    @property
    def transition_pressure(self) -> float:
        """Δ_t [Pa]: ½ ρ (Re_c ν / (C_d D_h))² with the hydraulic diameter D_h = 2 × the full port opening."""
        speed = self.critical_reynolds * self.oil_viscosity / (2.0 * self.port_opening)
        return 0.5 * self.oil_density * (speed / self.discharge_coefficient) ** 2

    @property
    def centre_volume(self) -> FloatArray:
        """V_c = V_d + A S/2, each chamber's volume at mid-stroke [m³]."""
        return self.dead_volume + np.asarray(self.piston_area) * np.asarray(self.stroke) / 2.0

    @property
    def pressure_gain(self) -> FloatArray:
        """K_p of the inner loop [1]: crossover at ω_c = 0.36 ω_v (module docstring)."""
        k_q = self.valve_gain * math.sqrt(0.5 * self.supply_pressure)
        omega_c = CROSSOVER_RATIO * self.omega_v
        return omega_c * self.supply_pressure * self.centre_volume / (2.0 * self.bulk_modulus * k_q)

    @property
    def tare_coefficient(self) -> float:
        """C_v = tare flow / P_s [m³/(s Pa)]."""
        return self.tare_flow / self.supply_pressure


# ---- linkage ------------------------------------------------------------------------------------------
def cylinder_length(q: ArrayLike, design: HydraulicDesign) -> FloatArray:
    """L(q) = √(D² + r² − 2 r D sin q) [m] per joint."""
    r, d = np.asarray(design.crank_radius), np.asarray(design.base_distance)
    return np.sqrt(d * d + r * r - 2.0 * r * d * np.sin(np.asarray(q, dtype=float)))


def piston_displacement(q: ArrayLike, design: HydraulicDesign) -> FloatArray:
    """z = L(0) − L(q) [m] per joint (positive q extends chamber 1)."""
    return cylinder_length(np.zeros(N_LINKS), design) - cylinder_length(q, design)


def moment_arm(q: ArrayLike, design: HydraulicDesign) -> FloatArray:
    """a(q) = dz/dq = r D cos q / L(q) [m/rad] per joint."""
    r, d = np.asarray(design.crank_radius), np.asarray(design.base_distance)
    return r * d * np.cos(np.asarray(q, dtype=float)) / cylinder_length(q, design)


# ---- sizing ---------------------------------------------------------------------------------------------
def design_actuators(
    torque: ArrayLike,
    rates: ArrayLike,
    period: float,
    base: HydraulicDesign | None = None,
    **changes: object,
) -> HydraulicDesign:
    """Size the cylinders, valves, pump and accumulator for design torques [N m] and the joint rates of one
    period of the motion (``rates`` (n, 4) [rad/s] at n uniform samples over ``period`` [s]).

    Moog's servovalve selection procedure (Moog industrial servovalve catalogue, "Determine the required valve
    flow rate and frequency response"), the peak torque taken with the peak rate (the tail's load is mostly
    hydrodynamic damping, in phase with the rate):

    - area: stall force 1.3 × the design force at the supply pressure, A = 1.3 τ / (a(0) P_s);
    - stroke: z(+range) − z(−range), centred;
    - valve: loaded flow Q_L = A a(0) max|q̇| at p_L = τ/(A a(0)) = P_s/1.3, no-load flow
      Q_NL = Q_L/√(1 − p_L/P_s), rated flow Q_r = 1.1 Q_NL √(ΔP_r/P_s) (+10 % margin);
    - pump: 1.1 × the mean supply demand Σ A a(0) |q̇| + the tare flows;
    - accumulator: the largest oil deficit ΔV of demand over pump flow (over two periods, so a deficit across
      the period's end counts), delivered between P_min = 0.9 P_s and P_s; precharge P₀ = 0.9 P_min
      (absolute; the accumulator makers' rule), isentropic gas: V₀ = ΔV / ((P₀/P_min)^{1/n} − (P₀/P_s)^{1/n}).

    ``changes`` override fields of ``base`` (default :class:`HydraulicDesign`) before sizing.
    """
    design = replace(base or HydraulicDesign(), **changes)  # type: ignore[arg-type]
    torque = np.asarray(torque, dtype=float).reshape(N_LINKS)
    rates = np.asarray(rates, dtype=float).reshape(-1, N_LINKS)
    peak_rate = np.abs(rates).max(axis=0)
    if np.any(torque <= 0.0) or np.any(peak_rate <= 0.0) or not period > 0.0:
        raise ValueError("design_actuators: design torques, peak rates and the period must be > 0")
    p_s = design.supply_pressure
    arm0 = moment_arm(np.zeros(N_LINKS), design)
    area = 1.3 * torque / (arm0 * p_s)
    reach = np.full(N_LINKS, design.joint_range)
    stroke = 2.0 * np.maximum(np.abs(piston_displacement(reach, design)), np.abs(piston_displacement(-reach, design)))
    no_load_flow = area * arm0 * peak_rate / math.sqrt(1.0 - 1.0 / 1.3)
    rated_flow = 1.1 * no_load_flow * math.sqrt(design.rated_pressure_drop / p_s)
    demand = np.abs(rates) @ (area * arm0) + N_LINKS * design.tare_flow
    pump = 1.1 * float(demand.mean())
    dt = period / len(demand)
    volume = np.cumsum(np.tile(demand - pump, 2)) * dt  # oil drawn from the accumulator so far
    deficit = float(np.max(volume - np.minimum.accumulate(np.minimum(volume, 0.0))))
    p_top, p_min = p_s + ATMOSPHERE, 0.9 * p_s + ATMOSPHERE
    p_0 = 0.9 * p_min
    n = design.polytropic_exponent
    v_0 = deficit / ((p_0 / p_min) ** (1.0 / n) - (p_0 / p_top) ** (1.0 / n))
    return replace(
        design,
        piston_area=tuple(area),
        stroke=tuple(stroke),
        rated_flow=tuple(rated_flow),
        pump_flow=pump,
        accumulator_volume=v_0,
        accumulator_precharge=p_0 - ATMOSPHERE,
    )


def hydraulic_modes(design: HydraulicDesign, mass_matrix: ArrayLike) -> FloatArray:
    """Natural frequencies [Hz] of the tail on its oil springs (valves closed, mid-stroke), ascending.

    Each cylinder is a torsional spring k_h = β (A a(0))² (1/V₁ + 1/V₂) = 2 β (A a(0))² / V_c [N m/rad] on its
    joint; with the tail's inertia M (rigid + added mass, [kg m²]) the modes are the square roots of the
    eigenvalues of M⁻¹ diag(k_h).
    """
    a_r = np.asarray(design.piston_area) * moment_arm(np.zeros(N_LINKS), design)
    stiffness = 2.0 * design.bulk_modulus * a_r**2 / design.centre_volume
    eig = np.linalg.eigvals(np.linalg.solve(np.asarray(mass_matrix, dtype=float), np.diag(stiffness)))
    return np.sort(np.sqrt(eig.real)) / (2.0 * math.pi)


SELECTION_FACTOR = 3.0
"""Moog's selection rule: the servovalve's 90° phase point at least 3 × the load's resonant frequency."""


def selected_valve_bandwidth(design: HydraulicDesign, mass_matrix: ArrayLike) -> float:
    """f_v [Hz] by Moog's rule against the tail's highest hydraulic mode (:func:`hydraulic_modes`)."""
    return SELECTION_FACTOR * float(hydraulic_modes(design, mass_matrix)[-1])


# ---- the model ------------------------------------------------------------------------------------------
N_STATES = 4 * N_LINKS + 1
"""State y: per joint j the spool position x [1], its rate ẋ [1/s], the chamber pressures p₁, p₂ [Pa] at
y[4j : 4j + 4]; the supply pressure P_sup [Pa] last (gauge pressures, relative to the return line)."""

_SUPPLY = N_STATES - 1


def joint_states(y: FloatArray) -> FloatArray:
    """The (4 joints, 4) view [x, ẋ, p₁, p₂] of a state vector."""
    return y[:_SUPPLY].reshape(N_LINKS, 4)


class Flows(NamedTuple):
    """Flows [m³/s] of one state: into each chamber, from the supply into each valve, the pump's delivery."""

    q1: FloatArray
    q2: FloatArray
    supply: FloatArray
    pump: float


class _Jacobian(NamedTuple):
    """∂ẏ/∂y in its structure: four 4×4 joint blocks, the joints' column and row of the supply, the corner."""

    blocks: FloatArray  # (4, 4, 4): ∂(joint j's rates)/∂(joint j's states)
    column: FloatArray  # (4, 4): ∂(joint j's rates)/∂P_sup
    row: FloatArray  # (4, 4): ∂Ṗ_sup/∂(joint j's states)
    corner: float  # ∂Ṗ_sup/∂P_sup


class HydraulicActuators:
    """The four valve-cylinder actuators and their supply (the ``HydraulicActuator`` FMU's physics).

    The inputs held over a step (torque command τ_cmd [N m], joint angles q [rad] and rates q̇ [rad/s]) are
    set with :meth:`hold`; :meth:`rhs` and :meth:`jacobian` are the ODE of the module docstring and its
    exact Jacobian (one-sided at the kinks of the clips and of |x|); :meth:`integrate` advances a state.
    """

    def __init__(self, design: HydraulicDesign) -> None:
        d = design
        if min(d.piston_area) <= 0.0 or min(d.rated_flow) <= 0.0 or d.pump_flow <= 0.0:
            raise ValueError("HydraulicActuators: size the design first (design_actuators)")
        self.design = d
        self.area = np.asarray(d.piston_area)
        self.gain = d.valve_gain
        self.gain_per_pa = d.pressure_gain / d.supply_pressure  # K_p / P_s
        self.dt2 = d.transition_pressure**2
        self.hold(np.zeros(N_LINKS), np.zeros(N_LINKS), np.zeros(N_LINKS))

    def initial_state(self) -> FloatArray:
        """At rest: spools centred, both chambers at half the supply pressure, the supply at P_s."""
        y = np.zeros(N_STATES)
        joint_states(y)[:, 2:] = 0.5 * self.design.supply_pressure
        y[_SUPPLY] = self.design.supply_pressure
        return y

    def hold(self, tau_cmd: ArrayLike, q: ArrayLike, qd: ArrayLike) -> None:
        """Inputs for the next step: everything that depends on them alone is computed once here."""
        d = self.design
        q = np.asarray(q, dtype=float)
        self.arm = moment_arm(q, d)
        z = piston_displacement(q, d)
        half = 0.5 * np.asarray(d.stroke)
        self.stiff1 = d.bulk_modulus / (d.dead_volume + self.area * np.clip(half + z, 0.0, None))  # β/V₁
        self.stiff2 = d.bulk_modulus / (d.dead_volume + self.area * np.clip(half - z, 0.0, None))  # β/V₂
        self.motion = self.area * self.arm * np.asarray(qd, dtype=float)  # A ż [m³/s]
        p_s = d.supply_pressure
        self.p_cmd = np.clip(np.asarray(tau_cmd, dtype=float) / (self.area * self.arm), -p_s, p_s)
        need = self.motion + d.leakage * self.p_cmd
        drop = np.maximum(p_s - np.sign(need) * self.p_cmd, 0.1 * p_s)
        self.x_ff = need / (self.gain * np.sqrt(0.5 * drop))

    def _pump(self, p_sup: float) -> tuple[float, float]:
        """(Q_p, dQ_p/dP_sup) of the pressure-compensated pump."""
        d = self.design
        frac = (d.supply_pressure + 0.5 * d.regulation_band - p_sup) / d.regulation_band
        if frac >= 1.0:
            return d.pump_flow, 0.0
        if frac <= 0.0:
            return 0.0, 0.0
        return d.pump_flow * frac, -d.pump_flow / d.regulation_band

    def _capacitance(self, p_sup: float) -> tuple[float, float]:
        """(C, dC/dP) of the supply line and the accumulator [m³/Pa, m³/Pa²]."""
        d = self.design
        c, dc = d.line_volume / d.bulk_modulus, 0.0
        p_abs, p0_abs = p_sup + ATMOSPHERE, d.accumulator_precharge + ATMOSPHERE
        if d.accumulator_volume > 0.0 and p_abs > p0_abs:
            n = d.polytropic_exponent
            gas = d.accumulator_volume * (p0_abs / p_abs) ** (1.0 / n) / (n * p_abs)
            c += gas
            dc = -(1.0 + 1.0 / n) * gas / p_abs
        return c, dc

    def command(self, y: FloatArray) -> FloatArray:
        """Valve command u = clip(x_ff + K_p (p_L,cmd − p_L)/P_s, ±1) of the inner pressure loop."""
        s = joint_states(y)
        return np.clip(self.x_ff + self.gain_per_pa * (self.p_cmd - (s[:, 2] - s[:, 3])), -1.0, 1.0)

    def _evaluate(self, y: FloatArray, jacobian: bool) -> tuple[FloatArray, Flows, _Jacobian | None]:
        """ẏ, the flows, and (if asked) the Jacobian's parts, sharing every intermediate."""
        d = self.design
        s = joint_states(y)
        x, v, p1, p2 = s[:, 0], s[:, 1], s[:, 2], s[:, 3]
        p_sup = float(y[_SUPPLY])
        w = d.omega_v
        raw_u = self.x_ff + self.gain_per_pa * (self.p_cmd - (p1 - p2))
        opening = np.clip(x, -1.0, 1.0)
        fwd = opening >= 0.0
        dp1 = np.where(fwd, p_sup - p1, p1)  # across the land that feeds / drains chamber 1
        dp2 = np.where(fwd, p2, p_sup - p2)
        sq1, sq2 = dp1 * dp1 + self.dt2, dp2 * dp2 + self.dt2
        r1, r2 = sq1**-0.25, sq2**-0.25
        ko = self.gain * opening
        q1, q2 = ko * dp1 * r1, -ko * dp2 * r2
        leak = d.leakage * (p1 - p2)
        supply = np.where(fwd, q1, q2)
        q_p, dq_p = self._pump(p_sup)
        cap, dcap = self._capacitance(p_sup)
        net = q_p - float(supply.sum()) - N_LINKS * d.tare_coefficient * p_sup
        f = np.empty(N_STATES)
        rates = joint_states(f)
        rates[:, 0] = v
        rates[:, 1] = w * w * (np.clip(raw_u, -1.0, 1.0) - x) - 2.0 * d.valve_damping * w * v
        rates[:, 2] = self.stiff1 * (q1 - self.motion - leak)
        rates[:, 3] = self.stiff2 * (q2 + self.motion + leak)
        f[_SUPPLY] = net / cap
        flows = Flows(q1, q2, supply, q_p)
        if not jacobian:
            return f, flows, None
        dg1 = (0.5 * dp1 * dp1 + self.dt2) * r1 / sq1  # g'(Δ) = (Δ²/2 + Δ_t²)/(Δ² + Δ_t²)^(5/4)
        dg2 = (0.5 * dp2 * dp2 + self.dt2) * r2 / sq2
        inside = np.abs(x) < 1.0
        dq1_dx, dq2_dx = self.gain * dp1 * r1 * inside, -self.gain * dp2 * r2 * inside
        dq1_dp1 = np.where(fwd, -1.0, 1.0) * ko * dg1
        dq2_dp2 = np.where(fwd, -1.0, 1.0) * ko * dg2
        dq1_ds, dq2_ds = np.where(fwd, ko * dg1, 0.0), np.where(fwd, 0.0, -ko * dg2)
        du = np.where(np.abs(raw_u) < 1.0, self.gain_per_pa, 0.0)  # −∂u/∂p₁ = ∂u/∂p₂
        c_l, a1, a2 = d.leakage, self.stiff1, self.stiff2
        blocks = np.zeros((N_LINKS, 4, 4))
        blocks[:, 0, 1] = 1.0
        blocks[:, 1, 0] = -w * w
        blocks[:, 1, 1] = -2.0 * d.valve_damping * w
        blocks[:, 1, 2] = -w * w * du
        blocks[:, 1, 3] = w * w * du
        blocks[:, 2, 0] = a1 * dq1_dx
        blocks[:, 2, 2] = a1 * (dq1_dp1 - c_l)
        blocks[:, 2, 3] = a1 * c_l
        blocks[:, 3, 0] = a2 * dq2_dx
        blocks[:, 3, 2] = a2 * c_l
        blocks[:, 3, 3] = a2 * (dq2_dp2 - c_l)
        column = np.zeros((N_LINKS, 4))
        column[:, 2], column[:, 3] = a1 * dq1_ds, a2 * dq2_ds
        row = np.zeros((N_LINKS, 4))
        row[:, 0] = -np.where(fwd, dq1_dx, dq2_dx) / cap
        row[:, 2] = -np.where(fwd, dq1_dp1, 0.0) / cap
        row[:, 3] = -np.where(fwd, 0.0, dq2_dp2) / cap
        ds = float(np.where(fwd, dq1_ds, dq2_ds).sum())
        corner = (dq_p - ds - N_LINKS * d.tare_coefficient) / cap - net * dcap / cap**2
        return f, flows, _Jacobian(blocks, column, row, corner)

    def rhs(self, y: FloatArray) -> FloatArray:
        """ẏ for the held inputs (module docstring)."""
        return self._evaluate(y, jacobian=False)[0]

    def flows(self, y: FloatArray) -> Flows:
        """The valve, supply and pump flows of a state."""
        return self._evaluate(y, jacobian=False)[1]

    def jacobian(self, y: FloatArray) -> FloatArray:
        """∂ẏ/∂y as a dense (17, 17) matrix (the integrator uses its block structure instead)."""
        parts = self._evaluate(y, jacobian=True)[2]
        assert parts is not None
        jac = np.zeros((N_STATES, N_STATES))
        for j in range(N_LINKS):
            rows = slice(4 * j, 4 * j + 4)
            jac[rows, rows] = parts.blocks[j]
            jac[rows, _SUPPLY] = parts.column[j]
            jac[_SUPPLY, rows] = parts.row[j]
        jac[_SUPPLY, _SUPPLY] = parts.corner
        return jac

    def substeps(self, h: float) -> int:
        """Sub-steps for a step h: each at most 1/ω_v (accuracy of the spool dynamics; ROS2 is stable at any)."""
        return max(1, math.ceil(h * self.design.omega_v))

    def integrate(self, y: FloatArray, h: float, substeps: int | None = None) -> FloatArray:
        """y at t + h by ROS2 (module docstring) with the inputs held; ``substeps`` default :meth:`substeps`.

        Each stage solves (I − γ dt J) k = r by block elimination: the four joint blocks inverted at once, the
        supply pressure from the Schur complement.
        """
        n = self.substeps(h) if substeps is None else int(substeps)
        dt = h / n
        scale = ROS2_GAMMA * dt
        eye = np.eye(4)
        for _ in range(n):
            f, _, parts = self._evaluate(y, jacobian=True)
            assert parts is not None
            inv = np.linalg.inv(eye - scale * parts.blocks)  # (4, 4, 4)
            row = -scale * parts.row
            inv_col = np.einsum("jab,jb->ja", inv, -scale * parts.column)
            schur = 1.0 - scale * parts.corner - float(np.sum(row * inv_col))

            def solve(r: FloatArray, inv=inv, row=row, inv_col=inv_col, schur=schur) -> FloatArray:
                inv_r = np.einsum("jab,jb->ja", inv, joint_states(r))
                k_sup = (r[_SUPPLY] - float(np.sum(row * inv_r))) / schur
                out = np.empty(N_STATES)
                joint_states(out)[:] = inv_r - inv_col * k_sup
                out[_SUPPLY] = k_sup
                return out

            k1 = solve(f)
            k2 = solve(self._evaluate(y + dt * k1, jacobian=False)[0] - 2.0 * k1)
            y = y + dt * (1.5 * k1 + 0.5 * k2)
        return y

    def torque(self, y: FloatArray) -> FloatArray:
        """τ = A (p₁ − p₂) a(q) [N m] at the held pose."""
        s = joint_states(y)
        return self.area * (s[:, 2] - s[:, 3]) * self.arm

    def load_pressure(self, y: FloatArray) -> FloatArray:
        """p_L = p₁ − p₂ [Pa] per joint."""
        s = joint_states(y)
        return s[:, 2] - s[:, 3]
