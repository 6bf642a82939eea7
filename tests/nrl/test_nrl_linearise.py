"""Trim, linearisation, transfer functions and margins (paper eq. 5.2-6.3; REFERENCE B3)."""

import warnings

import control
import numpy as np
import pytest
from biouuv.components.nrl.depth_control import DEFAULT_GAINS
from biouuv.components.nrl.fins import fin_pair_load
from biouuv.components.nrl.linearise import (
    depth_transfer_function,
    find_trim,
    hover_bias,
    implemented_depth_plant,
    linearise_dive_plane,
    margins,
    nominal_point,
    paper_transfer_function,
    pid_transfer_function,
    stability_analysis,
)
from biouuv.components.nrl.parameters import NRLParameters
from biouuv.components.nrl.vehicle import VehicleModel
from scipy.integrate import solve_ivp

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


def test_trim_is_steady_level_flight():
    vm = VehicleModel(P)
    t = find_trim(P, vm)
    xd = vm.dive_plane_derivative(t["x"], fin_pair_load(t["delta"], t["delta"], 0, P)[[0, 2, 4]])
    assert np.allclose(xd[1:], 0.0, atol=1e-12)  # ż = θ̇ = u̇ = ẇ = q̇ = 0
    assert 0.0 < t["delta"] < 1.0 and t["u"] > 0.05
    # the fins' lift 3 cm ahead of the CB trims the nose up, and the hull then carries part of W - B
    assert t["theta"] > 0 and t["w"] == pytest.approx(t["u"] * np.tan(t["theta"]), rel=1e-9)
    assert t["lift"] < P.net_weight
    n = nominal_point(P, vm)
    assert n["delta"] == pytest.approx(hover_bias(P)) and abs(n["E"][3]) < 1e-10  # thrust = drag there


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
    _, Pz = depth_transfer_function(LIN)
    poles = control.poles(Pz)
    assert np.sum(np.abs(poles - 1) < 1e-6) == 1 and np.sum(np.abs(poles) < 1 - 1e-6) == len(poles) - 1
    assert control.dcgain(Pz * control.tf([1, -1], [1, 0], 1.0)) > 0  # less δ → deeper


def test_pitch_rate_feedback_sign_damps():
    A, B = LIN["A"][1:, 1:], LIN["B_forces"][1:, [1]] * LIN["lift_slope"]
    Cq = np.zeros((1, 5))
    Cq[0, 4] = 1

    def damping(kq):
        e = np.linalg.eigvals(A - kq * B @ Cq)
        osc = e[np.abs(e.imag) > 1e-6]
        return np.min(-osc.real / np.abs(osc))

    assert damping(0.2) > damping(0.0) > damping(-0.2)


def test_pid_loop_margins():
    L = pid_transfer_function(*DEFAULT_GAINS) * implemented_depth_plant(LIN)
    assert np.all(np.abs(control.poles(control.feedback(L, 1))) < 1)
    m = margins(L)
    assert m["gm_db"] >= 6.0 and m["pm_deg"] >= 45.0


def test_stability_analysis_report_and_plots(tmp_path):
    r = stability_analysis(P, out_dir=tmp_path)
    assert len(r["plots"]) == 8 and all((tmp_path / f).exists() for f in r["plots"])
    assert r["margins_paper_plant"]["gm_db"] == pytest.approx(12.9, abs=0.1)
    assert len(r["zpk"]["poles"]) == 5  # z, θ, u, w, q (x is dropped)
