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

from biouuv.components.nrl.added_mass import added_mass_matrix
from biouuv.components.nrl.fins import thrust_peak_to_peak
from biouuv.components.nrl.parameters import NRLParameters
from biouuv.components.nrl.reference import depth_step, simulate
from biouuv.components.nrl.trim import linearise_dive_plane
from biouuv.cosim.engine import RunOptions, run_scenario
from biouuv.cosim.recorder import read_results
from biouuv.scenario import load_scenario

warnings.filterwarnings("ignore", module="control")
P = NRLParameters()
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
            # the body holds the sinusoidal fin load over each 0.01 s step (zero-order hold): a delay of
            # h/2, so the speed ripple (amplitude ½ p2p_T / ((m + A11) ω)) is off by ω h/2 of itself:
            # Δu ≈ p2p_T h / (4 (m + A11)) = 7.06e-4 m/s at δ = 1 (measured 7.14e-4; depth 3.6e-5 m,
            # pitch 8.4e-5 rad)
            m_surge = P.mass + added_mass_matrix(P)[0, 0]
            estimate = float(thrust_peak_to_peak(delta, P.fins)) * H / (4.0 * m_surge)
            assert err["u"] < 1.2 * estimate, (err, estimate)
            assert err["z"] < 1e-4 and err["theta"] < 1e-4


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
    linearised. The FMU's stroke averages are rectangle sums of the depth held over each 0.01 s step
    (right end points under Gauss-Seidel, the body steps first); reference.py integrates exactly. The mean
    differs by ≈ (h/2)|ż| ≤ 0.005 s × 0.025 m/s = 1.25e-4 m, which moves δ by ≈ Kp·1.25e-4 = 6e-4
    per sample; measured over 50 s: δ 5.6e-4, depth 6.2e-5 m (nonlinear); the linear run's δ stays at its
    0 limit from 1 s to 49 s, so the averages do not act and it agrees to 1e-10 m."""
    res = _run(tmp_path, _depth_step_spec(50.0), "depth_step")
    t = res["time"]
    for plant, pre in (("dive", "nl"), ("linear", "lin")):
        ref = depth_step(P, plant=plant, t_final=50.0, rtol=1e-9)
        z = np.interp(ref["t"], t, res[f"{pre}.depth"])
        assert np.max(np.abs(z - ref["z"])) < 5e-4
        theta = np.interp(ref["t"], t, res[f"{pre}.theta"])
        assert np.max(np.abs(theta - ref["x"][:, 2])) < 5e-4
        # the controller's samples: the same δ sequence (at the 0 limit from 1 s to 44 s nonlinear, 49 s linear)
        delta = np.interp(ref["control_t"], t, res[f"{pre}_ctrl.delta"])
        assert np.max(np.abs(delta - ref["control_delta"])) < 3e-3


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
    flow, the body's RK4 step adds O((h|λ|)⁴) ≈ 1e-8). Entries above 1e-6 of the largest agree within 1 %
    (measured at the default trim, w0 = 0.0081 m/s: A 2.7e-7, B_tau 1.4e-8, B_delta 2.5e-10, relative; the
    w|w| cross-flow drag is not differentiable at w = 0, so at a trim with w0 = 0 — the fins at the CB —
    the ±1e-4 difference sees its slope and A[w, w] differed by 0.05 %); B_delta through a PectoralFin
    (mean mode) feeding the body, too. The trim itself: only x moves, at u0 cosθ0 + w0 sinθ0."""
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
        np.testing.assert_allclose(ours[big], tool[big], rtol=0.01)
        assert np.max(np.abs(ours - tool)[~big], initial=0.0) < threshold
    # the trim is steady: only the north position moves, at u0 cosθ0 + w0 sinθ0 (the constant vector E;
    # the default vehicle trims nose-up, θ0 = 2.87°, flying level at w0 = u0 tanθ0)
    drift = (end("base") - x0) / H
    np.testing.assert_allclose(drift, lin["E"], atol=1e-12)
    u0, w0, th0 = lin["x0"][3], lin["x0"][4], lin["x0"][2]
    assert drift[0] == pytest.approx(u0 * np.cos(th0) + w0 * np.sin(th0), rel=1e-9)
    assert abs(drift[1]) < 1e-12  # level
