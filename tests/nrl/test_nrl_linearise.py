"""Trim, linearisation, transfer functions and margins (paper eq. 5.2-6.3; REFERENCE B3)."""

import dataclasses
import warnings

import control
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from biouuv.components.nrl.depth_control import DEFAULT_GAINS
from biouuv.components.nrl.fins import fin_pair_load
from biouuv.components.nrl.linearise import (
    depth_transfer_function,
    design_depth_pid,
    find_trim,
    hover_bias,
    implemented_depth_plant,
    linearise_dive_plane,
    margins,
    nominal_point,
    paper_transfer_function,
    pid_transfer_function,
    steady_depth_rate,
)
from biouuv.components.nrl.parameters import NRLParameters
from biouuv.components.nrl.report import stability_analysis
from biouuv.components.nrl.vehicle import VehicleModel

warnings.filterwarnings("ignore", module="control")
P = NRLParameters()
LIN = linearise_dive_plane(P)


def test_margin_code_reproduces_the_paper_plant_numbers():
    m = margins(paper_transfer_function())
    assert m["gm_db"] == pytest.approx(12.9, abs=0.1) and m["wg"] == pytest.approx(0.779, abs=0.005)
    assert m["pm_deg"] == pytest.approx(35.9, abs=0.1) and m["wp"] == pytest.approx(0.316, abs=0.005)
    h = margins(0.5 * paper_transfer_function())
    assert h["gm_db"] == pytest.approx(19.0, abs=0.1) and h["pm_deg"] == pytest.approx(52.0, abs=0.1)
    assert h["wp"] == pytest.approx(0.193, abs=0.005)


# (fin_x, z_G): the fins at the CB (the previous default), REFERENCE B5 as printed, the default
CASES = [(0.0, 0.005), (0.03, 0.005), (0.03, 0.010)]


@pytest.mark.parametrize(("fin_x", "z_g"), CASES)
def test_trim_is_steady_level_flight(fin_x, z_g):
    p = dataclasses.replace(P, fin_x=fin_x, z_G=z_g)
    vm = VehicleModel(p)
    t = find_trim(p, vm)
    xd = vm.dive_plane_derivative(t["x"], fin_pair_load(t["delta"], t["delta"], 0, p)[[0, 2, 4]])
    assert np.allclose(xd[1:], 0.0, atol=1e-12)  # ż = θ̇ = u̇ = ẇ = q̇ = 0
    assert 0.0 < t["delta"] < 1.0 and t["u"] > 0.05
    assert t["w"] == pytest.approx(t["u"] * np.tan(t["theta"]), rel=1e-9, abs=1e-15)
    if fin_x == 0.0:
        # fin lift at the CB, so the fins alone hold W - B level at the hover bias
        assert t["delta"] == pytest.approx(hover_bias(p), abs=1e-9)
        assert abs(t["theta"]) < 1e-9 and t["lift"] == pytest.approx(p.net_weight, rel=1e-9)
    else:
        # the lift 3 cm ahead of the CB trims the nose up and the hull then carries part of W - B:
        # measured 5.57°, δ = 0.273 with B5's z_G = 5 mm; 2.87°, δ = 0.342 with the default z_G = 10 mm
        theta, delta = {0.005: (5.57, 0.273), 0.010: (2.87, 0.342)}[z_g]
        assert t["theta"] == pytest.approx(np.radians(theta), abs=np.radians(0.05))
        assert t["delta"] == pytest.approx(delta, abs=0.002) and t["lift"] < p.net_weight
    n = nominal_point(p, vm)
    assert n["delta"] == pytest.approx(hover_bias(p)) and abs(n["E"][3]) < 1e-10  # thrust = drag there


def test_linear_model_predicts_small_nonlinear_response():
    vm = VehicleModel(P)
    x0, d0 = LIN["x0"], LIN["delta0"]
    dd = 0.02

    def nl(t, x):
        return vm.dive_plane_derivative(x, fin_pair_load(d0 + dd, d0 + dd, 0, P)[[0, 2, 4]])

    def lin(t, x):
        return LIN["A"] @ (x - x0) + LIN["B_delta"][:, 0] * dd + LIN["E"]  # E: ẋ = u0 cosθ0 + …

    a = solve_ivp(nl, (0, 10), x0, rtol=1e-9, atol=1e-12).y[:, -1] - x0
    b = solve_ivp(lin, (0, 10), x0, rtol=1e-9, atol=1e-12).y[:, -1] - x0
    assert np.allclose(a, b, rtol=0.05, atol=0.02 * np.max(np.abs(b)))


def test_open_loop_dive_plane_stable_with_depth_integrator():
    eig = np.linalg.eigvals(LIN["A"][1:, 1:])
    assert np.sum(np.abs(eig) < 1e-9) == 1  # depth: one integrator
    assert np.all(eig[np.abs(eig) > 1e-9].real < 0)  # the paper: stable in heave and pitch
    sysc, Pz = depth_transfer_function(LIN)
    poles = control.poles(Pz)
    assert np.sum(np.abs(poles - 1) < 1e-6) == 1 and np.sum(np.abs(poles) < 1 - 1e-6) == len(poles) - 1
    # less δ → deeper: the steady depth rate per unit δ reduction (closed form from the state space) is
    # positive, and the sampled plant's step response grows by that rate per sample once its transient dies
    rate = steady_depth_rate(sysc.A, sysc.B)
    assert rate > 0
    y = np.squeeze(control.step_response(Pz, T=np.arange(201.0)).outputs)
    assert np.diff(y)[-1] == pytest.approx(rate * Pz.dt, rel=1e-6)


def test_margins_closed_form_and_python_control():
    # L(z) = K / (z (z - 1)): |L| = K / (2 sin(ω/2)), arg L = -π/2 - 3ω/2 (Ts = 1 s). Phase crossover at
    # ω = π/3 with |L| = K; gain crossover at ω_c = 2 arcsin(K/2), PM = 90° - 1.5 ω_c (in degrees)
    k = 0.5
    m = margins(control.tf([k], [1, -1, 0], 1.0))
    wc = 2 * np.arcsin(k / 2)
    assert m["wg"] == pytest.approx(np.pi / 3, rel=1e-9) and m["gm_db"] == pytest.approx(-20 * np.log10(k), rel=1e-9)
    assert m["wp"] == pytest.approx(wc, rel=1e-9) and m["pm_deg"] == pytest.approx(90 - np.degrees(1.5 * wc), rel=1e-9)
    # the same as python-control's polynomial method on the paper's plant (well conditioned: no fallback),
    # and unchanged by an uncancelled pole/zero pair at z = 1 that its root finding would trip on
    loop = paper_transfer_function()
    gm, pm, _, wg, wp, _ = control.stability_margins(loop, method="poly")
    expect = {"gm_db": 20 * np.log10(gm), "pm_deg": pm, "wg": wg, "wp": wp}
    padded = loop * control.tf([1, -1], [1, -1], 1.0)
    for got in (margins(loop), margins(padded)):
        assert got == pytest.approx(expect, rel=1e-6)


@pytest.mark.parametrize(("fin_x", "z_g"), CASES)
def test_pitch_rate_feedback_through_the_lift(fin_x, z_g):
    lin = linearise_dive_plane(dataclasses.replace(P, fin_x=fin_x, z_G=z_g))
    A, B = lin["A"][1:, 1:], lin["B_forces"][1:, [1]] * lin["lift_slope"]
    Cq = np.zeros((1, 5))
    Cq[0, 4] = 1

    def damping(kq):
        e = np.linalg.eigvals(A - kq * B @ Cq)
        osc = e[np.abs(e.imag) > 1e-6]
        return np.min(-osc.real / np.abs(osc))

    if fin_x == 0.03:
        # lift 3 cm ahead of the CB (the default): δ = δ_c - K_q q (less lift when pitching nose-up)
        # damps the pitch mode (measured ζ 0.304 → 0.313 with z_G = 5 mm; 0.252 → 0.260 with the default
        # z_G = 10 mm, whose larger restoring moment stiffens the mode: 0.86 → 1.22 rad/s)
        assert damping(0.2) > damping(0.0) > damping(-0.2)
        assert damping(0.0) == pytest.approx({0.005: 0.304, 0.010: 0.252}[z_g], abs=0.005)
    else:
        # lift at the CB: no pitch arm, only the small heave-pitch coupling of M⁻¹ remains, so the
        # paper's K_q = 0.2 changes the damping by less than 0.1 % (measured ζ 0.3954 → 0.3952); the
        # pitch mode is damped by the tails already (ζ ≈ 0.40 against 0.30 with the fins ahead)
        assert damping(0.0) == pytest.approx(0.395, abs=0.005)
        assert abs(damping(0.2) - damping(0.0)) < 1e-3 * damping(0.0)


def test_pid_loop_margins():
    # the design criteria of linearise.design_depth_pid (measured GM 10.59 dB, PM 64.2°)
    L = pid_transfer_function(*DEFAULT_GAINS) * implemented_depth_plant(LIN)
    assert np.all(np.abs(control.poles(control.feedback(L, 1))) < 1)
    m = margins(L)
    assert m["gm_db"] >= 10.0 and m["pm_deg"] >= 45.0


def test_default_gains_are_the_design_procedures_result():
    # DEFAULT_GAINS are not hand-tuned: the grid search of design_depth_pid on the linear implemented loop
    # (python tools/nrl_stability.py --design) for the default vehicle returns them (about 25 s)
    d = design_depth_pid(P)
    assert d["gains"] == DEFAULT_GAINS
    assert d["margins"]["gm_db"] >= 10.0 and d["margins"]["pm_deg"] >= 45.0
    # settling: the last 1 s sample outside the ±5 % band (the scenario checks' definition, step_response)
    assert d["step"]["overshoot_pct"] == pytest.approx(3.4, abs=0.1) and d["step"]["settling_s"] == 8.0


def test_stability_analysis_report_and_plots(tmp_path):
    r = stability_analysis(P, out_dir=tmp_path)
    assert len(r["plots"]) == 8 and all((tmp_path / f).exists() for f in r["plots"])
    assert r["margins_paper_plant"]["gm_db"] == pytest.approx(12.9, abs=0.1)
    assert len(r["zpk"]["poles"]) == 5  # z, θ, u, w, q (x is dropped)
