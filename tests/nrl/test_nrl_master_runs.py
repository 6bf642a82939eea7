"""The NRL FMUs coupled by the master against the pure-numpy references (reference.py, linearise/trim.py):
open-loop runs, the closed-loop depth step (nonlinear and linearised), and the linearisation tool's
Jacobians A, B against finite differences of the nonlinear VehicleBody FMU run through the master."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import yaml
from scipy.linalg import expm, logm
from support import ROOT, SCENARIOS

from biouuv.components.nrl.depth_control import DepthControllerConfig
from biouuv.components.nrl.fins import lift_peak_to_peak, thrust_peak_to_peak
from biouuv.components.nrl.parameters import parameter_set
from biouuv.components.nrl.reference import depth_step, simulate
from biouuv.components.nrl.trim import linearise_dive_plane
from biouuv.components.nrl.vehicle import VehicleModel
from biouuv.cosim.engine import RunOptions, run_scenario
from biouuv.cosim.recorder import read_results
from biouuv.scenario import load_scenario

warnings.filterwarnings("ignore", module="control")
P = parameter_set("identified")
H = 0.01
DIVE_OUTPUTS = ("x", "z", "theta", "u", "w", "q")


def _run(tmp_path, spec: dict, name: str = "run") -> dict:
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    result = run_scenario(
        load_scenario(path),
        RunOptions(out_dir=tmp_path / name, fmu_dir=ROOT / "fmus", plot=False, progress=False),
    )
    assert result.status == "ok", result.summary["error"]
    return read_results(tmp_path / name / "results.csv")


def _open_loop_spec(stop: float, cases: dict[str, tuple[str, float]]) -> dict:
    components, connections = {}, []
    for name, (mode, delta) in cases.items():
        components[name] = {"fmu": "VehicleBody", "parameters": {"mode": "dive_plane"}}
        components[f"{name}_fins"] = {
            "fmu": "PectoralFin",
            "parameters": {"mode": mode},
            "start": {"delta_left": delta, "delta_right": delta},
        }
        connections += [f"{name}_fins.tau[{i}] -> {name}.tau[{i}]" for i in (1, 3, 5)]
    return {
        "name": "open_loop",
        "experiment": {"start": 0.0, "stop": stop, "step": H},
        "components": components,
        "connections": connections,
        "record": [f"{n}.{o}" for n in cases for o in DIVE_OUTPUTS],
    }


def test_open_loop_runs_match_simulate(fmu_dir, tmp_path):
    cases = {"rigid": ("mean", 0.0), "flex": ("mean", 1.0), "flex_sine": ("mean_sinusoid", 1.0)}
    res = _run(tmp_path, _open_loop_spec(12.0, cases))
    t = res["time"]
    for name, (mode, delta) in cases.items():
        ref = simulate(P, t_final=12.0, delta=delta, fin_mode=mode, samples_per_stroke=50, rtol=1e-10, atol=1e-13)
        err = {
            o: np.max(np.abs(np.interp(ref["t"], t, res[f"{name}.{o}"]) - ref["x"][:, k]))
            for k, o in enumerate(DIVE_OUTPUTS)
        }
        if mode == "mean":
            # piecewise-constant fin load, held exactly by the master: only RK4 (h = 0.01 s, local error
            # ~(h/τ)⁵ with τ ≥ 1 s) against solve_ivp at rtol 1e-10 is left (measured ≤ 8.4e-11)
            assert max(err.values()) < 1e-8, err
        else:
            # the body holds the sinusoidal fin load over each 0.01 s step (zero-order hold): a delay of h/2, so
            # each velocity ripple (amplitude a/ω for the acceleration amplitude a = M⁻¹ ½ p2p of the loads) is
            # off by ω h/2 of itself: Δν ≈ a h/2 (identified set at δ = 1: u 2.73e-3, w 2.0e-4 m/s, q 8.5e-4
            # rad/s; measured 2.75e-3, 2.0e-4, 8.8e-4). Integrated from a start at rest the pitch error is at most
            # twice the ripple's, 2 Δq/ω (measured 1.4e-4 rad)
            half = 0.5 * np.array(
                [
                    thrust_peak_to_peak(delta, P.fins),
                    -lift_peak_to_peak(delta, P.fins),
                    P.fin_x * lift_peak_to_peak(delta, P.fins),
                ]
            )
            a = np.abs(np.linalg.solve(VehicleModel(P).M3, half))
            for k, o in enumerate(("u", "w", "q")):
                assert err[o] < 1.2 * a[k] * H / 2, (o, err, a * H / 2)
            omega = 2 * np.pi * P.fins.frequency
            assert err["theta"] < 2.0 * 1.2 * a[2] * H / 2 / omega


def _depth_step_spec(stop: float) -> dict:
    spec = yaml.safe_load((SCENARIOS / "nrl_depth_step.yaml").read_text())
    spec["experiment"]["stop"] = stop
    for fins in ("nl_fins", "lin_fins"):
        spec["components"][fins]["parameters"]["mode"] = "mean"
    spec["record"] = [
        *(f"nl.{o}" for o in ("depth", "theta", "u")),
        *(f"lin.{o}" for o in ("depth", "theta", "u")),
        "nl_ctrl.delta",
        "lin_ctrl.delta",
    ]
    spec.pop("checks")
    spec.pop("plots")
    return spec


def test_depth_step_scenario_matches_simulate(fmu_dir, tmp_path):
    """The shipped closed-loop scenario (fins in mean mode) against reference.depth_step, nonlinear and
    linearised, on the identified vehicle under the paper's controller (instant samples, the fins' actuation
    lag). The master applies each new δ at the first communication point at or after the lag's end (0.17 s
    into the stroke against 0.1655 s in reference.py, which splits the stroke there) and the body holds the fin
    load of the start of each 0.01 s step: both shift every change of the lift by a few milliseconds, so the
    depths differ by a fraction of a millimetre (measured over 50 s: 3.6e-4 m nonlinear, 4.0e-4 m linear;
    pitch 2.8e-4 rad). The controller's δ then differs by what its law makes of that:
    |Δδ| ≤ Kp |Δz| + K_q |Δq| at the samples (measured 1.7e-4 and 1.9e-4)."""
    spec = _depth_step_spec(50.0)
    spec["record"] += ["nl.q", "lin.q"]
    res = _run(tmp_path, spec, "depth_step")
    t = res["time"]
    config = DepthControllerConfig.for_vehicle(P)
    for plant, pre in (("dive", "nl"), ("linear", "lin")):
        ref = depth_step(P, plant=plant, t_final=50.0, rtol=1e-9)
        z = np.interp(ref["t"], t, res[f"{pre}.depth"])
        dz = np.max(np.abs(z - ref["z"]))
        assert dz < 5e-4
        theta = np.interp(ref["t"], t, res[f"{pre}.theta"])
        assert np.max(np.abs(theta - ref["x"][:, 2])) < 5e-4
        dq = np.max(np.abs(np.interp(ref["t"], t, res[f"{pre}.q"]) - ref["x"][:, 5]))
        # the controller's samples: the δ sequence its law makes of the (nearly) same depth and pitch rate
        delta = np.interp(ref["control_t"], t, res[f"{pre}_ctrl.delta"])
        assert np.max(np.abs(delta - ref["control_delta"])) <= config.kp * dz + config.kq * dq


STATE_PARAMETERS = ("x0", "depth0", "theta0", "u0", "w0", "q0")
EPS = 1e-4


def _body(x: np.ndarray, tau3: np.ndarray | None) -> dict:
    comp = {
        "fmu": "VehicleBody",
        "parameters": {"mode": "dive_plane", **{p: float(v) for p, v in zip(STATE_PARAMETERS, x, strict=True)}},
    }
    if tau3 is not None:
        comp["start"] = {f"tau[{i}]": float(v) for i, v in zip((1, 3, 5), tau3, strict=True)}
    return comp


def test_linearisation_jacobians_agree_with_the_fmu_through_the_master(fmu_dir, tmp_path):
    """A, B of the linearisation tool (trim.linearise_dive_plane, central differences of the numpy model)
    against the nonlinear VehicleBody FMU stepped by the master: one communication step h = 0.01 s from
    trim with each state and input perturbed by ±1e-4 gives the step map's Jacobians Φ = ∂x(h)/∂x(0) and
    Γ = ∂x(h)/∂u (held input); then A = log(Φ)/h and B = (∫₀ʰ e^{As} ds)⁻¹ Γ (exact for the linearised
    flow, the body's RK4 step adds O((h|λ|)⁴) ≈ 1e-8). Entries above 1e-6 of the largest agree within 0.1 %: the
    identified vehicle trims level at w0 = 0, where the w|w| cross-flow drag is not differentiable, so the ±1e-4
    differences see its slope on one side each and A[w, w] differs most (measured 3.4e-4 relative; B_tau and
    B_delta 2.1e-6); B_delta through a PectoralFin (mean mode) feeding the body, too. The trim itself: only x
    moves, at u0 cosθ0 + w0 sinθ0."""
    lin = linearise_dive_plane(P)
    x0, tau0, d0 = lin["x0"], lin["tau0"], lin["delta0"]
    components: dict[str, dict] = {"base": _body(x0, tau0)}
    connections: list[str] = []
    for j in range(6):
        for sign, tag in ((1, "p"), (-1, "m")):
            x = x0.copy()
            x[j] += sign * EPS
            components[f"x{j}{tag}"] = _body(x, tau0)
    for k in range(3):
        for sign, tag in ((1, "p"), (-1, "m")):
            tau = tau0.copy()
            tau[k] += sign * EPS
            components[f"u{k}{tag}"] = _body(x0, tau)
    for sign, tag in ((1, "p"), (-1, "m")):
        d = float(d0 + sign * EPS)
        components[f"d{tag}"] = _body(x0, None)
        components[f"d{tag}_fins"] = {
            "fmu": "PectoralFin",
            "parameters": {"mode": "mean"},
            "start": {"delta_left": d, "delta_right": d},
        }
        connections += [f"d{tag}_fins.tau[{i}] -> d{tag}.tau[{i}]" for i in (1, 3, 5)]
    bodies = [n for n, c in components.items() if c["fmu"] == "VehicleBody"]
    spec = {
        "name": "jacobians",
        "experiment": {"start": 0.0, "stop": H, "step": H},
        "components": components,
        "connections": connections,
        "record": [f"{b}.{o}" for b in bodies for o in DIVE_OUTPUTS],
    }
    res = _run(tmp_path, spec, "jacobians")

    def end(name):
        return np.array([res[f"{name}.{o}"][-1] for o in DIVE_OUTPUTS])

    Phi = np.column_stack([(end(f"x{j}p") - end(f"x{j}m")) / (2 * EPS) for j in range(6)])
    Gamma = np.column_stack([(end(f"u{k}p") - end(f"u{k}m")) / (2 * EPS) for k in range(3)])
    Gamma_delta = ((end("dp") - end("dm")) / (2 * EPS))[:, None]
    A = np.real(logm(Phi)) / H
    aug = np.zeros((12, 12))
    aug[:6, :6] = A
    aug[:6, 6:] = np.eye(6)
    W = expm(aug * H)[:6, 6:]  # ∫₀ʰ e^{As} ds
    B_tau = np.linalg.solve(W, Gamma)
    B_delta = np.linalg.solve(W, Gamma_delta)
    for ours, tool in ((A, lin["A"]), (B_tau, lin["B_tau"]), (B_delta, lin["B_delta"])):
        threshold = 1e-6 * np.max(np.abs(tool))
        big = np.abs(tool) > threshold
        assert big.sum() >= 3
        np.testing.assert_allclose(ours[big], tool[big], rtol=1e-3)
        assert np.max(np.abs(ours - tool)[~big], initial=0.0) < threshold
    # the trim is steady: only the north position moves, at u0 cosθ0 + w0 sinθ0 (the constant vector E; the
    # identified vehicle trims level, θ0 = w0 = 0)
    drift = (end("base") - x0) / H
    np.testing.assert_allclose(drift, lin["E"], atol=1e-12)
    u0, w0, th0 = lin["x0"][3], lin["x0"][4], lin["x0"][2]
    assert drift[0] == pytest.approx(u0 * np.cos(th0) + w0 * np.sin(th0), rel=1e-9)
    assert abs(drift[1]) < 1e-12  # level
