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

from biouuv.components import backend as xp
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
            values = tuple(xp.scalar(v) for v in getattr(self, name))
            if len(values) != N_LINKS:
                raise ValueError(f"HydraulicDesign.{name} must have {N_LINKS} entries, got {len(values)}")
            object.__setattr__(self, name, values)
        # the checks see numbers only: a traced (symbolic) field is a parameter of the native FMU, whose minimum
        # (the FMU variable's ``min``) the runtime enforces before initialisation
        positive = ("bulk_modulus", "oil_density", "oil_viscosity", "supply_pressure", "regulation_band")
        for name in (*positive, "valve_bandwidth", "valve_damping", "rated_pressure_drop", "line_volume"):
            value = getattr(self, name)
            if not xp.is_symbolic(value) and not value > 0.0:
                raise ValueError(f"HydraulicDesign.{name} must be > 0, got {value}")
        lengths = (*self.crank_radius, *self.base_distance)
        if not xp.is_symbolic(lengths) and any(v <= 0.0 for v in lengths):
            raise ValueError("HydraulicDesign: crank radii and base distances must be > 0")

    # -- derived constants
    @property
    def omega_v(self) -> float:
        """ω_v = 2π f_v [rad/s]."""
        return 2.0 * math.pi * self.valve_bandwidth

    @property
    def valve_gain(self) -> FloatArray:
        """K = Q_r / √(ΔP_r/2) per joint [m³/(s √Pa)]."""
        return xp.asarray(self.rated_flow) / math.sqrt(0.5 * self.rated_pressure_drop)

    @property
    def transition_pressure(self) -> float:
        """Δ_t [Pa]: ½ ρ (Re_c ν / (C_d D_h))² with the hydraulic diameter D_h = 2 × the full port opening."""
        speed = self.critical_reynolds * self.oil_viscosity / (2.0 * self.port_opening)
        return 0.5 * self.oil_density * (speed / self.discharge_coefficient) ** 2

    @property
    def centre_volume(self) -> FloatArray:
        """V_c = V_d + A S/2, each chamber's volume at mid-stroke [m³]."""
        return self.dead_volume + xp.asarray(self.piston_area) * xp.asarray(self.stroke) / 2.0

    @property
    def pressure_gain(self) -> FloatArray:
        """K_p of the inner loop [1]: crossover at ω_c = 0.36 ω_v (module docstring)."""
        k_q = self.valve_gain * xp.sqrt(0.5 * self.supply_pressure)
        omega_c = CROSSOVER_RATIO * self.omega_v
        return omega_c * self.supply_pressure * self.centre_volume / (2.0 * self.bulk_modulus * k_q)

    @property
    def tare_coefficient(self) -> float:
        """C_v = tare flow / P_s [m³/(s Pa)]."""
        return self.tare_flow / self.supply_pressure


# ---- linkage ------------------------------------------------------------------------------------------
def cylinder_length(q: ArrayLike, design: HydraulicDesign) -> FloatArray:
    """L(q) = √(D² + r² − 2 r D sin q) [m] per joint."""
    r, d = xp.asarray(design.crank_radius), xp.asarray(design.base_distance)
    return xp.sqrt(d * d + r * r - 2.0 * r * d * xp.sin(xp.asarray(q)))


def piston_displacement(q: ArrayLike, design: HydraulicDesign) -> FloatArray:
    """z = L(0) − L(q) [m] per joint (positive q extends chamber 1)."""
    return cylinder_length(np.zeros(N_LINKS), design) - cylinder_length(q, design)


def moment_arm(q: ArrayLike, design: HydraulicDesign, length: FloatArray | None = None) -> FloatArray:
    """a(q) = dz/dq = r D cos q / L(q) [m/rad] per joint (``length``: L(q) if already computed)."""
    r, d = xp.asarray(design.crank_radius), xp.asarray(design.base_distance)
    length = cylinder_length(q, design) if length is None else length
    return r * d * xp.cos(xp.asarray(q)) / length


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

    Written for numbers and for symbols (the native twin computes the sizing in C at initialisation from the
    parameters, :mod:`biouuv.components.backend`): the sums run in index order (``dot``, ``total``, a cumulative
    sum), the running minimum and the maximum are exact whatever their order.
    """
    design = replace(base or HydraulicDesign(), **changes)  # type: ignore[arg-type]
    torque = xp.asarray(torque).reshape(N_LINKS)
    rates = np.asarray(rates, dtype=float).reshape(-1, N_LINKS)
    peak_rate = np.abs(rates).max(axis=0)
    numbers = not xp.is_symbolic(torque, period)  # traced: the FMU variables' minima keep the torques > 0
    if (numbers and (np.any(torque <= 0.0) or not period > 0.0)) or np.any(peak_rate <= 0.0):
        raise ValueError("design_actuators: design torques, peak rates and the period must be > 0")
    p_s = design.supply_pressure
    arm0 = moment_arm(np.zeros(N_LINKS), design)
    area = 1.3 * torque / (arm0 * p_s)
    reach = np.full(N_LINKS, design.joint_range)
    stroke = 2.0 * xp.maximum(np.abs(piston_displacement(reach, design)), np.abs(piston_displacement(-reach, design)))
    no_load_flow = area * arm0 * peak_rate / math.sqrt(1.0 - 1.0 / 1.3)
    rated_flow = 1.1 * no_load_flow * xp.sqrt(design.rated_pressure_drop / p_s)
    demand = xp.dot(np.abs(rates), area * arm0) + N_LINKS * design.tare_flow
    pump = 1.1 * xp.scalar(xp.total(demand) / len(demand))  # the mean demand
    dt = period / len(demand)
    volume = np.cumsum(np.tile(demand - pump, 2)) * dt  # oil drawn from the accumulator so far (in order)
    deficit = _largest(volume - _running_minimum(volume))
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


def _running_minimum(values: FloatArray) -> FloatArray:
    """m_k = min(0, v_0, …, v_k) (numbers: numpy; symbols: a chain of ``fmin``; exact either way)."""
    if not xp.is_symbolic(values):
        return np.minimum.accumulate(np.minimum(values, 0.0))
    out, low = [], 0.0
    for v in values:
        low = xp.smin(low, v)
        out.append(low)
    return xp.array(out)


def _largest(values: FloatArray) -> float:
    """max_k v_k (numbers: numpy; symbols: a chain of ``fmax``; exact either way)."""
    if not xp.is_symbolic(values):
        return float(np.max(values))
    top = values[0]
    for v in values[1:]:
        top = xp.smax(top, v)
    return top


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


class _Evaluation(NamedTuple):
    """ẏ, the flows and (optionally) the Jacobian's non-constant entries of one state, per joint as floats.

    ``blocks[j]`` = (w² du, a₁∂Q₁/∂x, J₂₂, J₂₃, a₂∂Q₂/∂x, J₃₂, J₃₃) of joint j's 4×4 block over (x, ẋ, p₁, p₂),
    whose other entries are constant (∂ẋ/∂ẋ = 1, ∂ẍ/∂x = −ω_v², ∂ẍ/∂ẋ = −2ζ_vω_v, ∂ẍ/∂p₁ = −w²du,
    ∂ẍ/∂p₂ = +w²du); ``columns[j]`` = ∂(ṗ₁, ṗ₂)/∂P_sup; ``rows[j]`` = ∂Ṗ_sup/∂(x, p₁, p₂); ``corner`` = ∂Ṗ_sup/∂P_sup.
    """

    rates: list[float]
    q1: list[float]
    q2: list[float]
    supply: list[float]
    pump: float
    blocks: list[tuple[float, ...]]
    columns: list[tuple[float, float]]
    rows: list[tuple[float, float, float]]
    corner: float


def _pick(condition: bool, if_true: float, if_false: float) -> float:
    """``if_true if condition else if_false`` (the numeric twin of :func:`backend.select`, without its check)."""
    return if_true if condition else if_false


MAX_TRACED_SUBSTEPS = 8
"""Sub-steps the native twin's step is generated for (:meth:`HydraulicActuators.integrate`): any count up to it
runs exactly, so a communication step h ≤ 8/ω_v (3.4 ms at the default 370 Hz valve) with the automatic count."""


class HydraulicActuators:
    """The four valve-cylinder actuators and their supply (the ``HydraulicActuator`` FMU's physics).

    The inputs held over a step (torque command τ_cmd [N m], joint angles q [rad] and rates q̇ [rad/s]) are
    set with :meth:`hold`; :meth:`rhs` and :meth:`jacobian` are the ODE of the module docstring and its
    exact Jacobian (one-sided at the kinks of the clips and of |x|); :meth:`integrate` advances a state.
    The per-joint arithmetic is scalar (four joints of a few terms each: Python floats beat numpy's call
    overhead several times over).
    """

    def __init__(self, design: HydraulicDesign) -> None:
        d = design
        sizes = (*d.piston_area, *d.rated_flow, d.pump_flow)
        if not xp.is_symbolic(sizes) and min(sizes) <= 0.0:
            raise ValueError("HydraulicActuators: size the design first (design_actuators)")
        self.design = d
        self.area = xp.asarray(d.piston_area)
        self.gain = d.valve_gain
        self.gain_per_pa = d.pressure_gain / d.supply_pressure  # K_p / P_s
        self.dt2 = d.transition_pressure**2
        self._k = self.gain.tolist()
        self._kps = self.gain_per_pa.tolist()
        self._length0 = cylinder_length(np.zeros(N_LINKS), d)
        self._half = 0.5 * xp.asarray(d.stroke)
        self._symbolic = False
        self.hold(np.zeros(N_LINKS), np.zeros(N_LINKS), np.zeros(N_LINKS))

    def initial_state(self) -> FloatArray:
        """At rest: spools centred, both chambers at half the supply pressure, the supply at P_s."""
        y = xp.zeros(N_STATES, like=self.design.supply_pressure)
        joint_states(y)[:, 2:] = 0.5 * self.design.supply_pressure
        y[_SUPPLY] = self.design.supply_pressure
        return y

    def hold(self, tau_cmd: ArrayLike, q: ArrayLike, qd: ArrayLike) -> None:
        """Inputs for the next step: everything that depends on them alone is computed once here."""
        d = self.design
        q = xp.asarray(q)
        length = cylinder_length(q, d)
        self.arm = moment_arm(q, d, length)
        z = self._length0 - length  # piston_displacement
        stiff1 = d.bulk_modulus / (d.dead_volume + self.area * xp.maximum(self._half + z, 0.0))  # β/V₁
        stiff2 = d.bulk_modulus / (d.dead_volume + self.area * xp.maximum(self._half - z, 0.0))  # β/V₂
        motion = self.area * self.arm * xp.asarray(qd)  # A ż [m³/s]
        p_s = d.supply_pressure
        self.p_cmd = xp.clip(xp.asarray(tau_cmd) / (self.area * self.arm), -p_s, p_s)
        need = motion + d.leakage * self.p_cmd
        sign = xp.indicator(need, ">", 0.0) - xp.indicator(0.0, ">", need)  # np.sign(need), also for symbols
        drop = xp.maximum(p_s - sign * self.p_cmd, 0.1 * p_s)
        x_ff = need / (self.gain * xp.sqrt(0.5 * drop))
        columns = (stiff1, stiff2, motion, self.p_cmd, x_ff)
        self._held = list(zip(*(c.tolist() for c in columns), strict=True))
        self._symbolic = xp.is_symbolic(*columns)

    def _pump(self, p_sup: float) -> tuple[float, float]:
        """(Q_p, dQ_p/dP_sup) of the pressure-compensated pump."""
        d = self.design
        frac = (d.supply_pressure + 0.5 * d.regulation_band - p_sup) / d.regulation_band
        return xp.choose(
            frac >= 1.0,
            lambda: (d.pump_flow, 0.0),
            lambda: xp.choose(
                frac <= 0.0, lambda: (0.0, 0.0), lambda: (d.pump_flow * frac, -d.pump_flow / d.regulation_band)
            ),
        )

    def _capacitance(self, p_sup: float) -> tuple[float, float]:
        """(C, dC/dP) of the supply line and the accumulator [m³/Pa, m³/Pa²]."""
        d = self.design
        c = d.line_volume / d.bulk_modulus
        p_abs, p0_abs = p_sup + ATMOSPHERE, d.accumulator_precharge + ATMOSPHERE

        def with_gas() -> tuple[float, float]:
            n = d.polytropic_exponent
            gas = d.accumulator_volume * (p0_abs / p_abs) ** (1.0 / n) / (n * p_abs)
            return c + gas, -(1.0 + 1.0 / n) * gas / p_abs

        def line_only() -> tuple[float, float]:
            return c, 0.0

        return xp.choose(d.accumulator_volume > 0.0, lambda: xp.choose(p_abs > p0_abs, with_gas, line_only), line_only)

    def command(self, y: FloatArray) -> FloatArray:
        """Valve command u = clip(x_ff + K_p (p_L,cmd − p_L)/P_s, ±1) of the inner pressure loop."""
        s = joint_states(y)
        x_ff = xp.array([h[4] for h in self._held])
        return xp.clip(x_ff + self.gain_per_pa * (self.p_cmd - (s[:, 2] - s[:, 3])), -1.0, 1.0)

    def _evaluate(self, y: ArrayLike, jacobian: bool) -> _Evaluation:
        """ẏ, the flows, and (if asked) the Jacobian's entries, sharing every intermediate (module docstring)."""
        d = self.design
        values = y.tolist() if isinstance(y, np.ndarray) else list(y)
        p_sup = values[_SUPPLY]
        if self._symbolic or xp.is_symbolic(values[0], p_sup):  # traced: the branches as selections (backend)
            lo, hi, pick, root = xp.smin, xp.smax, xp.select, xp.sqrt
        else:  # numbers: the builtins, a Python conditional (the same values, a few times faster)
            lo, hi, pick, root = min, max, _pick, math.sqrt
        w = d.omega_v
        w2, damping, c_l, dt2 = w * w, 2.0 * d.valve_damping * w, d.leakage, self.dt2
        rates = [0.0] * N_STATES
        q1s, q2s, supplies, blocks, columns, rows = [], [], [], [], [], []
        supply_sum = supply_slope = 0.0
        for j in range(N_LINKS):
            x, v, p1, p2 = values[4 * j : 4 * j + 4]
            a1, a2, motion, p_cmd, x_ff = self._held[j]
            k, kps = self._k[j], self._kps[j]
            raw_u = x_ff + kps * (p_cmd - (p1 - p2))
            opening = lo(1.0, hi(-1.0, x))
            fwd = opening >= 0.0
            dp1 = pick(fwd, p_sup - p1, p1)  # across the land that feeds / drains chamber 1
            dp2 = pick(fwd, p2, p_sup - p2)
            sq1, sq2 = dp1 * dp1 + dt2, dp2 * dp2 + dt2
            r1, r2 = 1.0 / root(root(sq1)), 1.0 / root(root(sq2))
            ko = k * opening
            q1, q2 = ko * dp1 * r1, -ko * dp2 * r2
            leak = c_l * (p1 - p2)
            rates[4 * j] = v
            rates[4 * j + 1] = w2 * (lo(1.0, hi(-1.0, raw_u)) - x) - damping * v
            rates[4 * j + 2] = a1 * (q1 - motion - leak)
            rates[4 * j + 3] = a2 * (q2 + motion + leak)
            supply = pick(fwd, q1, q2)
            q1s.append(q1)
            q2s.append(q2)
            supplies.append(supply)
            supply_sum += supply
            if jacobian:
                dg1 = (0.5 * dp1 * dp1 + dt2) * r1 / sq1  # g'(Δ) = (Δ²/2 + Δ_t²)/(Δ² + Δ_t²)^(5/4)
                dg2 = (0.5 * dp2 * dp2 + dt2) * r2 / sq2
                inside = pick(abs(x) < 1.0, 1.0, 0.0)
                dq1_dx, dq2_dx = k * dp1 * r1 * inside, -k * dp2 * r2 * inside
                sign = pick(fwd, -1.0, 1.0)
                dq1_dp1, dq2_dp2 = sign * ko * dg1, sign * ko * dg2
                dq1_ds, dq2_ds = pick(fwd, ko * dg1, 0.0), pick(fwd, 0.0, -ko * dg2)
                du = pick(abs(raw_u) < 1.0, kps, 0.0)  # −∂u/∂p₁ = ∂u/∂p₂
                blocks.append(
                    (w2 * du, a1 * dq1_dx, a1 * (dq1_dp1 - c_l), a1 * c_l, a2 * dq2_dx, a2 * c_l, a2 * (dq2_dp2 - c_l))
                )
                columns.append((a1 * dq1_ds, a2 * dq2_ds))
                rows.append((pick(fwd, dq1_dx, dq2_dx), pick(fwd, dq1_dp1, 0.0), pick(fwd, 0.0, dq2_dp2)))
                supply_slope += pick(fwd, dq1_ds, dq2_ds)
        q_p, dq_p = self._pump(p_sup)
        cap, dcap = self._capacitance(p_sup)
        net = q_p - supply_sum - N_LINKS * d.tare_coefficient * p_sup
        rates[_SUPPLY] = net / cap
        corner = 0.0
        if jacobian:
            rows = [(-a / cap, -b / cap, -c / cap) for a, b, c in rows]
            corner = (dq_p - supply_slope - N_LINKS * d.tare_coefficient) / cap - net * dcap / cap**2
        return _Evaluation(rates, q1s, q2s, supplies, q_p, blocks, columns, rows, corner)

    def rhs(self, y: FloatArray) -> FloatArray:
        """ẏ for the held inputs (module docstring)."""
        return xp.array(self._evaluate(y, jacobian=False).rates)

    def flows(self, y: FloatArray) -> Flows:
        """The valve, supply and pump flows of a state."""
        e = self._evaluate(y, jacobian=False)
        return Flows(xp.array(e.q1), xp.array(e.q2), xp.array(e.supply), e.pump)

    def jacobian(self, y: FloatArray) -> FloatArray:
        """∂ẏ/∂y as a dense (17, 17) matrix (the integrator uses its structure instead)."""
        e = self._evaluate(y, jacobian=True)
        d = self.design
        w = d.omega_v
        jac = np.zeros((N_STATES, N_STATES))
        for j, (w2du, b1, j22, j23, b2, j32, j33) in enumerate(e.blocks):
            x, v, p1, p2 = 4 * j, 4 * j + 1, 4 * j + 2, 4 * j + 3
            jac[x, v] = 1.0
            jac[v, x], jac[v, v], jac[v, p1], jac[v, p2] = -w * w, -2.0 * d.valve_damping * w, -w2du, w2du
            jac[p1, x], jac[p1, p1], jac[p1, p2] = b1, j22, j23
            jac[p2, x], jac[p2, p1], jac[p2, p2] = b2, j32, j33
            jac[p1, _SUPPLY], jac[p2, _SUPPLY] = e.columns[j]
            jac[_SUPPLY, x], jac[_SUPPLY, p1], jac[_SUPPLY, p2] = e.rows[j]
        jac[_SUPPLY, _SUPPLY] = e.corner
        return jac

    def substeps(self, h: float) -> int:
        """Sub-steps for a step h: each at most 1/ω_v (accuracy of the spool dynamics; ROS2 is stable at any):
        max(1, ⌈h ω_v⌉), written as −⌊−h ω_v⌋ so that a traced h gives the same integer (C ``floor``)."""
        return xp.smax(1, -xp.floor(-(h * self.design.omega_v)))

    def _linear_solver(self, e: _Evaluation, s: float):
        """A solver of (I − s J) k = r for the Jacobian of ``e``, by elimination in its structure: per joint
        ẋ's row gives k_x = r_x + s k_v, ẍ's row k_v in terms of (k₁, k₂), the pressure rows a 2×2 system
        whose solution is affine in the supply's k_s, and the supply row k_s (the Schur complement)."""
        d = self.design
        w = d.omega_v
        sw2, s_damp = s * w * w, s * 2.0 * d.valve_damping * w
        d1 = 1.0 + s_damp + s * sw2
        factors = []
        rest = 1.0 - s * e.corner
        for (w2du, b1, j22, j23, b2, j32, j33), (c1, c2), (rx, r1, r2) in zip(e.blocks, e.columns, e.rows, strict=True):
            g = s * w2du / d1  # k_v = (r_v − s w² r_x)/d1 − g (k₁ − k₂)
            h = s * g  # k_x = X₀ − h (k₁ − k₂)
            m11, m12 = 1.0 - s * j22 + s * b1 * h, -s * j23 - s * b1 * h
            m21, m22 = -s * j32 + s * b2 * h, 1.0 - s * j33 - s * b2 * h
            det = m11 * m22 - m12 * m21
            f1, f2 = s * c1, s * c2  # the k_s column of the 2×2 system
            beta1, beta2 = (m22 * f1 - m12 * f2) / det, (m11 * f2 - m21 * f1) / det
            beta_x = -h * (beta1 - beta2)
            rest -= s * (rx * beta_x + r1 * beta1 + r2 * beta2)
            factors.append((g, h, m11, m12, m21, m22, det, beta1, beta2, beta_x, b1, b2, rx, r1, r2))

        def solve(r: list[float]) -> list[float]:
            alphas, acc = [], r[_SUPPLY]
            for j, (_, h, m11, m12, m21, m22, det, _, _, _, b1, b2, rx, r1, r2) in enumerate(factors):
                r_x, r_v, r_1, r_2 = r[4 * j : 4 * j + 4]
                x0 = r_x + s * (r_v - sw2 * r_x) / d1
                e1, e2 = r_1 + s * b1 * x0, r_2 + s * b2 * x0
                a1, a2 = (m22 * e1 - m12 * e2) / det, (m11 * e2 - m21 * e1) / det
                ax = x0 - h * (a1 - a2)
                alphas.append((ax, a1, a2, r_v, r_x))
                acc += s * (rx * ax + r1 * a1 + r2 * a2)
            k_s = acc / rest
            out = [0.0] * N_STATES
            for j, ((ax, a1, a2, r_v, r_x), f) in enumerate(zip(alphas, factors, strict=True)):
                g, beta1, beta2, beta_x = f[0], f[7], f[8], f[9]
                k1, k2 = a1 + beta1 * k_s, a2 + beta2 * k_s
                out[4 * j] = ax + beta_x * k_s
                out[4 * j + 1] = (r_v - sw2 * r_x) / d1 - g * (k1 - k2)
                out[4 * j + 2], out[4 * j + 3] = k1, k2
            out[_SUPPLY] = k_s
            return out

        return solve

    def _ros2(self, state: list[float], dt: float) -> list[float]:
        """One ROS2 step of dt from ``state`` (module docstring)."""
        e = self._evaluate(state, jacobian=True)
        solve = self._linear_solver(e, ROS2_GAMMA * dt)
        k1 = solve(e.rates)
        mid = self._evaluate([a + dt * b for a, b in zip(state, k1, strict=True)], jacobian=False).rates
        k2 = solve([a - 2.0 * b for a, b in zip(mid, k1, strict=True)])
        return [a + dt * (1.5 * b + 0.5 * c) for a, b, c in zip(state, k1, k2, strict=True)]

    def integrate(self, y: FloatArray, h: float, substeps: int | None = None) -> FloatArray:
        """y at t + h by n ROS2 sub-steps of dt = h/n (module docstring) with the inputs held; ``substeps`` n,
        default :meth:`substeps`:

        (I − γ dt J) k₁ = f(y),  (I − γ dt J) k₂ = f(y + dt k₁) − 2 k₁,  y ← y + dt (3/2 k₁ + 1/2 k₂)

        Traced (a symbolic n or h, the native twin): a loop cannot run a symbolic number of times, so the
        generated step takes :data:`MAX_TRACED_SUBSTEPS` sub-steps of the same dt = h/n and keeps the state of
        the n-th (sub-step k ≥ n is computed and discarded by a selection): the same operations on the same
        numbers as the n numeric sub-steps, for every n ≤ the bound. n above the bound gives a non-finite state,
        which the native FMU reports as a discarded step naming t and h (the pythonfmu FMU takes any n).
        """
        n = self.substeps(h) if substeps is None else substeps
        state = y.tolist()
        if not xp.is_symbolic(n, h):
            n = int(n)
            dt = h / n
            for _ in range(n):
                state = self._ros2(state, dt)
            return np.array(state)
        dt = h / n
        for k in range(MAX_TRACED_SUBSTEPS):
            new = self._ros2(state, dt)
            state = new if k == 0 else [xp.select(n > k, a, b) for a, b in zip(new, state, strict=True)]
        beyond = n > MAX_TRACED_SUBSTEPS
        return xp.array([xp.select(beyond, math.nan, a) for a in state])

    def torque(self, y: FloatArray, arm: FloatArray | None = None) -> FloatArray:
        """τ = A (p₁ − p₂) a(q) [N m] with the moment arms ``arm`` (default: those of the held pose)."""
        s = joint_states(y)
        return self.area * (s[:, 2] - s[:, 3]) * (self.arm if arm is None else arm)

    def load_pressure(self, y: FloatArray) -> FloatArray:
        """p_L = p₁ − p₂ [Pa] per joint."""
        s = joint_states(y)
        return s[:, 2] - s[:, 3]
