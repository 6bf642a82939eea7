"""Numbers of the tail model at the operating point, beside REFERENCE A2–A5 and the documents.

:func:`tail_report` computes them (a dict, for tests and scenario reports); :func:`format_report` prints
them; ``tools/tail_report.py`` is the command-line wrapper. Everything is evaluated on the reference
trajectory (REFERENCE A3) in steady state — one period sampled uniformly after the start-up ramp — by
inverse dynamics of the combined model τ = (H + Λ) q̈ + c + Ω q̇ + Θ q, with the default parameters.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

import numpy as np

from biouuv.units import INCH, to_inch_pound

from .control import DESIGN_SPEC_LIMITS, LOOSE_LIMITS, bryson_lqr_gains
from .disturbance import FinDisturbance
from .lighthill import SpineWave, added_mass_ratio, continuous_joint_loads, passive_eigenvalues
from .model import TailModel
from .parameters import DEFAULT_SPEED, DEFAULT_TAIL, TailParameters
from .rigid import inertia_and_coriolis
from .trajectory import DEFAULT_TRAJECTORY, ReferenceTrajectory

# What REFERENCE.md (A2, A4, A5) and the documents state, printed beside the measurements.
EXPECTED: dict[str, Any] = {
    "torque_amplitude_inlbf": (2300.0, 1820.0, 1110.0, 445.0),  # REFERENCE A4 (estimate)
    "hydro_share": 0.90,  # REFERENCE A4 "about 90 % hydrodynamic"
    "thrust": 27.0,  # N, REFERENCE A4
    "power": 98.0,  # W, REFERENCE A4
    "efficiency": 0.68,  # REFERENCE A4
    "discrete_over_continuous_documents": 1.3,  # slide notes #46 "about 30 % higher"
    "discrete_over_continuous_reference": 1.7,  # REFERENCE A2 "quick fit"
    "unstable_eigenvalues": (3.6, 8.4, 12.6),  # 1/s, REFERENCE A2
    "added_mass_ratio": 34.0,  # REFERENCE A5
    "coriolis_share_max": 0.01,  # slide notes #46 "< 1 %"
    "static_caudal_error_kp1000": 0.009,  # rad, REFERENCE A3 (estimate)
}


def _peak(x: np.ndarray) -> np.ndarray:
    return np.max(np.abs(x), axis=0)


def tail_report(
    params: TailParameters = DEFAULT_TAIL,
    U: float = DEFAULT_SPEED,
    trajectory: ReferenceTrajectory = DEFAULT_TRAJECTORY,
    wave: SpineWave | None = None,
    speeds: Sequence[float] = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0),
    samples: int = 720,
) -> dict[str, Any]:
    """All report numbers as plain floats / lists (SI unless the key says otherwise).

    Definitions: a torque "amplitude" is the peak |τ_i| over the period; ``hydro_share`` is
    |τ_hydro| / (|τ_hydro| + |τ_rigid|) with peak amplitudes (the two parts are not in phase, so
    ``hydro_over_total`` = |τ_hydro| / |τ| can exceed 1); ``coriolis_share`` = peak |c_i| / peak |τ_i|.
    """
    model = TailModel(params)
    hydro = model.hydro
    wave = SpineWave(frequency=trajectory.frequency) if wave is None else wave
    t, q, qd, qdd = trajectory.steady_period(samples)

    rigid = np.empty_like(q)
    coriolis = np.empty_like(q)
    for i in range(len(t)):
        h, c = inertia_and_coriolis(q[i], qd[i], params)
        rigid[i] = h @ qdd[i] + c
        coriolis[i] = c
    tau_hydro = -hydro.joint_loads(q, qd, qdd, U)  # what the actuators must supply against the water
    tau = rigid + tau_hydro
    amp, amp_h, amp_r = _peak(tau), _peak(tau_hydro), _peak(rigid)
    linear = TailModel(params, linear=True)
    tau_linear = np.array([linear.inverse_dynamics(q[i], qd[i], qdd[i], U) for i in range(len(t))])

    means = hydro.froude_efficiency(q, qd, U)
    actuator_power = float(np.mean(np.sum(qd * tau, axis=1)))
    te_power = float(np.mean(hydro.trailing_edge_power(q, qd, U)))

    cont = continuous_joint_loads(params, wave, t, U)
    qc, qdc, qddc = wave.chord_joint_angles(params, t)
    chord = -hydro.joint_loads(qc, qdc, qddc, U)
    # the same with the concentrated corner forces −U² m_a(X_k) q_k at the joints removed (distributed force only)
    no_corner = tau_hydro + hydro.corner_loads(q, U)
    chord_no_corner = chord + hydro.corner_loads(qc, U)

    ev = passive_eigenvalues(params, U, hydro)
    unstable = sorted(float(e.real) for e in ev if e.real > 0.0)

    kp_spec, kd_spec = bryson_lqr_gains(**DESIGN_SPEC_LIMITS)
    kp_loose, kd_loose = bryson_lqr_gains(**LOOSE_LIMITS)
    disturbance = FinDisturbance(params)
    m0 = model.mass_matrix(np.zeros(4))
    accel_dist = np.linalg.solve(m0, disturbance.torques(0.0, np.zeros(4)))  # M(0)⁻¹ τ_ext

    fin_force, fin_moment = hydro.fin_lateral_load(q, qd, qdd, U)
    fin_cop = float(np.mean(fin_force * fin_moment) / np.mean(fin_force * fin_force))  # least-squares M/F
    static_caudal = {}
    for label, d in (("planform centroid", disturbance.distance), ("hydrodynamic centre of pressure", fin_cop)):
        tau_d = FinDisturbance(params, distance=d).torques(0.0, np.zeros(4))
        static_caudal[label] = [d / INCH, float(-np.linalg.solve(m0, tau_d)[3] / kp_loose)]

    # the disturbance's point of application along the fin (every inch, and the sign change between)
    static_by_distance = []
    for d_in in (*range(1, 11), 6.375, 7.1, 7.2):
        tau_d = FinDisturbance(params, distance=d_in * INCH).torques(0.0, np.zeros(4))
        static_by_distance.append([float(d_in), float(-np.linalg.solve(m0, tau_d)[3] / kp_loose)])
    static_by_distance.sort()

    # trailing edge: lateral excursion (exact chain geometry, links at absolute angles Σq) and slope; Strouhal
    # number St = f A / U with A the peak-to-peak excursion; the spine wave's tangent slope at the tail's end
    link_angles = np.cumsum(q, axis=1)
    te_lateral = np.sum(np.asarray(params.link_lengths) * np.sin(link_angles), axis=1)
    wave_te = wave.derivatives(np.asarray(params.stations)[-1], t)
    te_excursion = float(np.ptp(te_lateral))

    sweep = []
    for speed in speeds:
        pm = hydro.froude_efficiency(q, qd, float(speed))
        sweep.append({"U": float(speed), "thrust": pm.thrust, "power": pm.power, "efficiency": pm.efficiency})

    return {
        "U": float(U),
        "frequency": trajectory.frequency,
        "torque_amplitude": amp.tolist(),
        "torque_amplitude_inlbf": to_inch_pound(amp).tolist(),
        "hydro_torque_amplitude": amp_h.tolist(),
        "rigid_torque_amplitude": amp_r.tolist(),
        "hydro_share": (amp_h / (amp_h + amp_r)).tolist(),
        "hydro_over_total": (amp_h / amp).tolist(),
        "rigid_over_total": (amp_r / amp).tolist(),
        "linear_model_torque_amplitude_inlbf": to_inch_pound(_peak(tau_linear)).tolist(),
        "coriolis_amplitude": _peak(coriolis).tolist(),
        "coriolis_share": (_peak(coriolis) / amp).tolist(),
        "thrust": means.thrust,
        "power": means.power,
        "actuator_power": actuator_power,
        "trailing_edge_power": te_power,
        "efficiency": means.efficiency,
        "continuous_hydro_amplitude_inlbf": to_inch_pound(_peak(cont)).tolist(),
        "discrete_over_continuous": (amp_h / _peak(cont)).tolist(),
        "discrete_without_corners_over_continuous": (_peak(no_corner) / _peak(cont)).tolist(),
        "chord_fit_without_corners_over_continuous": (_peak(chord_no_corner) / _peak(cont)).tolist(),
        "chord_fit_amplitude_deg": np.degrees(_peak(qc)).tolist(),
        "chord_fit_over_continuous": (_peak(chord) / _peak(cont)).tolist(),
        "eigenvalues": [[float(e.real), float(e.imag)] for e in ev],
        "unstable_eigenvalues": unstable,
        "added_mass_ratio": added_mass_ratio(params, hydro),
        "link_added_mass": hydro.added_mass_of_links().tolist(),
        "link_mass": list(params.masses),
        "gains_design_spec": [kp_spec, kd_spec],
        "gains_loose": [kp_loose, kd_loose],
        "disturbance_point_inch": disturbance.distance / INCH,
        "disturbance_force": disturbance.force_amplitude,
        "disturbance_torques": disturbance.torques(0.0, np.zeros(4)).tolist(),
        "static_disturbance_error_kp_loose": (-accel_dist / kp_loose).tolist(),
        "static_disturbance_error_kp_spec": (-accel_dist / kp_spec).tolist(),
        "fin_hydro_centre_of_pressure_inch": fin_cop / INCH,
        "static_caudal_error_kp_loose_by_point": static_caudal,
        "static_caudal_error_kp_loose_by_distance": static_by_distance,
        "disturbance_over_caudal_torque": float(disturbance.moment / amp[3]),
        "trailing_edge_excursion": te_excursion,
        "strouhal": trajectory.frequency * te_excursion / float(U),
        "trailing_edge_slope_deg": float(np.degrees(np.max(np.abs(link_angles[:, -1])))),
        "wave_trailing_edge_slope_deg": float(np.degrees(np.max(np.abs(np.arctan(wave_te["y_x"]))))),
        "sweep": sweep,
    }


def _row(label: str, values: Sequence[float], fmt: str = "{:9.1f}") -> str:
    return f"  {label:<38s}" + "".join(fmt.format(v) for v in values)


def format_report(r: dict[str, Any]) -> str:
    """Human-readable text of :func:`tail_report`'s dict, measured values beside REFERENCE.md's."""
    e = EXPECTED
    lines = [
        f"VCUUV tail at U = {r['U']:.3f} m/s ({r['U'] / 0.3048:.2f} ft/s), {r['frequency']:g} Hz, "
        "reference trajectory, steady state",
        "",
        f"{'Joint torque amplitudes (peak)':<40s}" + "".join(f"{'joint ' + str(i):>9s}" for i in range(1, 5)),
        _row("required [in-lbf]", r["torque_amplitude_inlbf"]),
        _row("REFERENCE A4 [in-lbf]", e["torque_amplitude_inlbf"]),
        _row("required [N m]", r["torque_amplitude"]),
        _row("linear rigid model [in-lbf]", r["linear_model_torque_amplitude_inlbf"]),
        _row("hydrodynamic part [N m]", r["hydro_torque_amplitude"]),
        _row("rigid part [N m]", r["rigid_torque_amplitude"]),
        _row("hydro share h/(h+r) (REF ~0.90)", r["hydro_share"], "{:9.3f}"),
        _row("hydro / total", r["hydro_over_total"], "{:9.3f}"),
        _row("Coriolis / total (docs < 0.01)", r["coriolis_share"], "{:9.5f}"),
        "",
        f"  mean thrust      {r['thrust']:8.2f} N    (REFERENCE ~{e['thrust']:g} N)",
        f"  mean power       {r['power']:8.2f} W    (REFERENCE ~{e['power']:g} W); actuators <q'tau> "
        f"{r['actuator_power']:.2f} W, Lighthill TE U m_a w h_t {r['trailing_edge_power']:.2f} W",
        f"  Froude efficiency {r['efficiency']:7.3f}      (REFERENCE ~{e['efficiency']:g})",
        "",
        "Discrete vs continuous hydrodynamic torques (spine wave, same frequency)",
        _row("continuous model [in-lbf]", r["continuous_hydro_amplitude_inlbf"]),
        _row("discrete (ref. trajectory) / continuous", r["discrete_over_continuous"], "{:9.2f}"),
        _row("discrete (joints on the wave) / cont.", r["chord_fit_over_continuous"], "{:9.2f}"),
        _row("  no corner forces (ref. trajectory)", r["discrete_without_corners_over_continuous"], "{:9.2f}"),
        _row("  no corner forces (joints on the wave)", r["chord_fit_without_corners_over_continuous"], "{:9.2f}"),
        _row("  joints-on-wave amplitudes [deg]", r["chord_fit_amplitude_deg"], "{:9.2f}"),
        f"  documents: ~{e['discrete_over_continuous_documents']:g}; REFERENCE quick fit: "
        f"~{e['discrete_over_continuous_reference']:g}",
        f"  trailing-edge slope amplitude: chain (caudal link, Σq) {r['trailing_edge_slope_deg']:.2f} deg; spine-wave "
        f"tangent at the tail's end {r['wave_trailing_edge_slope_deg']:.2f} deg",
        f"  trailing-edge excursion {r['trailing_edge_excursion']:.4f} m peak to peak: Strouhal number f A / U = "
        f"{r['strouhal']:.3f} (efficient fish swim at 0.25-0.35)",
        "",
        "Passive tail (open loop, linear): eigenvalues [1/s]",
        "  " + ", ".join(f"{re:+.2f}{im:+.2f}j" if im else f"{re:+.2f}" for re, im in r["eigenvalues"]),
        "  unstable: "
        + ", ".join(f"{v:+.2f}" for v in r["unstable_eigenvalues"])
        + f"   (REFERENCE {', '.join(f'+{v:g}' for v in e['unstable_eigenvalues'])})",
        f"  spectral radius of H(0)^-1 Lambda: {r['added_mass_ratio']:.2f} (REFERENCE ~{e['added_mass_ratio']:g})",
        _row("added mass per link [kg]", r["link_added_mass"]),
        _row("rigid mass per link [kg]", r["link_mass"]),
        "",
        "Control (Bryson LQR) and the caudal-fin disturbance",
        f"  design-spec limits: K_P = {r['gains_design_spec'][0]:.1f} 1/s^2, K_D = {r['gains_design_spec'][1]:.1f} 1/s"
        f";  loose: K_P = {r['gains_loose'][0]:.1f}, K_D = {r['gains_loose'][1]:.1f}",
        f"  fin force {r['disturbance_force']:.1f} N at {r['disturbance_point_inch']:.3f} in aft of joint 4 "
        f"(150 in-lbf about it: {100 * r['disturbance_over_caudal_torque']:.1f} % of the caudal torque amplitude)",
        _row("  tau_ext [N m]", r["disturbance_torques"], "{:9.2f}"),
        _row("  static error, K_P loose [rad]", r["static_disturbance_error_kp_loose"], "{:9.4f}"),
        _row("  static error, K_P design spec [rad]", r["static_disturbance_error_kp_spec"], "{:9.4f}"),
        f"  (REFERENCE A3: caudal ~{e['static_caudal_error_kp1000']:g} rad at K_P = 1000)",
        "  caudal static error at K_P loose vs point of application (sensitive):",
        *(
            f"    {label:<32s} {d_in:6.3f} in: {err:+.4f} rad"
            for label, (d_in, err) in r["static_caudal_error_kp_loose_by_point"].items()
        ),
        "  caudal static error at K_P loose vs distance aft of joint 4 (e = q_ref - q):",
        *(f"    {d_in:6.3f} in: {err:+.4f} rad" for d_in, err in r["static_caudal_error_kp_loose_by_distance"]),
        "",
        "Speed sweep (same trajectory)",
        "      U [m/s]   thrust [N]   power [W]   efficiency",
    ]
    for row in r["sweep"]:
        lines.append(f"  {row['U']:9.2f}  {row['thrust']:11.2f}  {row['power']:10.2f}  {row['efficiency']:11.3f}")
    return "\n".join(lines)


def rigid_timing(repeats: int = 20000, params: TailParameters = DEFAULT_TAIL) -> dict[str, float]:
    """Wall-clock µs per call of the rigid-dynamics functions (best of 5 runs of ``repeats`` calls)."""
    import timeit

    from .rigid import coriolis_vector, inertia_matrix

    rng = np.random.default_rng(0)
    q, qd = rng.uniform(-0.3, 0.3, 4), rng.uniform(-2.0, 2.0, 4)
    model = TailModel(params)
    cases = {
        "inertia_matrix": lambda: inertia_matrix(q, params),
        "coriolis_vector": lambda: coriolis_vector(q, qd, params),
        "inertia_matrix + coriolis_vector": lambda: (inertia_matrix(q, params), coriolis_vector(q, qd, params)),
        "inertia_and_coriolis": lambda: inertia_and_coriolis(q, qd, params),
        "TailModel.acceleration": lambda: model.acceleration(q, qd, qd, DEFAULT_SPEED),
    }
    return {name: 1e6 * min(timeit.repeat(fn, number=repeats, repeat=5)) / repeats for name, fn in cases.items()}


def hydraulic_sizing(U: float = DEFAULT_SPEED) -> dict[str, Any]:
    """The actuator sizing for both torque figures (:func:`.hydraulics.design_actuators`): our estimates on
    every joint, and the slides' 1000 in·lbf on the caudal joint (the FMU's default), per joint and overall."""
    from .hydraulics import (
        LITRE_PER_MINUTE,
        SLIDES_CAUDAL_TORQUE,
        design_actuators,
        hydraulic_modes,
        moment_arm,
        selected_valve_bandwidth,
    )
    from .model import steady_torques

    model = TailModel()
    _, rates, tau = steady_torques(model, U)
    estimate = np.abs(tau).max(axis=0)
    mass = model.mass_matrix(np.zeros(4))
    out: dict[str, Any] = {}
    for label, torques in (("estimates", estimate), ("slides caudal", np.r_[estimate[:3], SLIDES_CAUDAL_TORQUE])):
        d = design_actuators(torques, rates, DEFAULT_TRAJECTORY.period)
        area = np.asarray(d.piston_area)
        out[label] = {
            "torque_inlbf": [float(to_inch_pound(t)) for t in torques],
            "area_mm2": (area * 1e6).tolist(),
            "bore_mm": (np.sqrt(4.0 * area / np.pi) * 1e3).tolist(),  # a solid piston of that area
            "arm_mm": (moment_arm(np.zeros(4), d) * 1e3).tolist(),
            "stroke_mm": (np.asarray(d.stroke) * 1e3).tolist(),
            "rated_flow_lpm": (np.asarray(d.rated_flow) / LITRE_PER_MINUTE).tolist(),
            "modes_hz": hydraulic_modes(d, mass).tolist(),
            "valve_bandwidth_rule_hz": selected_valve_bandwidth(d, mass),
            "pump_lpm": d.pump_flow / LITRE_PER_MINUTE,
            "pump_power_w": d.pump_flow * d.supply_pressure,
            "accumulator_ml": d.accumulator_volume * 1e6,
            "precharge_mpa": d.accumulator_precharge / 1e6,
        }
    return out


def format_hydraulic_sizing(r: dict[str, Any]) -> str:
    lines = ["Hydraulic actuator sizing (Moog's procedure; components/tail/hydraulics.py)"]
    for label, d in r.items():
        lines.append(f"  design torques: {label}")
        lines.append(_row("    torque [in·lbf]", d["torque_inlbf"]))
        for key, name in (
            ("area_mm2", "piston area [mm²]"),
            ("bore_mm", "bore, solid piston [mm]"),
            ("arm_mm", "moment arm a(0) [mm]"),
            ("stroke_mm", "stroke [mm]"),
            ("rated_flow_lpm", "rated flow [L/min]"),
            ("modes_hz", "hydraulic modes [Hz]"),
        ):
            lines.append(_row(f"    {name}", d[key], "{:9.2f}"))
        lines.append(
            f"    valve by 3 × the highest mode {d['valve_bandwidth_rule_hz']:.1f} Hz; pump {d['pump_lpm']:.2f} L/min "
            f"({d['pump_power_w']:.0f} W at P_s); accumulator {d['accumulator_ml']:.2f} mL, precharge "
            f"{d['precharge_mpa']:.2f} MPa"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line: print the report (``--speed`` in m/s overrides U)."""
    parser = argparse.ArgumentParser(description="VCUUV tail model numbers beside REFERENCE.md")
    parser.add_argument("--speed", type=float, default=DEFAULT_SPEED, help="forward speed U [m/s]")
    parser.add_argument("--samples", type=int, default=720, help="samples per period")
    parser.add_argument("--timing", action="store_true", help="also time the rigid-dynamics calls")
    parser.add_argument("--hydraulics", action="store_true", help="also size the hydraulic actuators")
    args = parser.parse_args(argv)
    print(format_report(tail_report(U=args.speed, samples=args.samples)))
    if args.hydraulics:
        print("\n" + format_hydraulic_sizing(hydraulic_sizing(args.speed)))
    if args.timing:
        print("\nTiming (best of 5, µs per call)")
        for name, us in rigid_timing().items():
            print(f"  {name:<36s} {us:8.1f}")
    return 0
