"""Trim, linearisation, transfer functions and margins (paper eq. 5.2-6.3; REFERENCE B3)."""

import dataclasses
import json
import warnings

import control
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from biouuv.components.nrl.depth_control import DEFAULT_GAINS
from biouuv.components.nrl.fins import fin_pair_load
from biouuv.components.nrl.linearise import (
    PAPER_LOOP,
    PAPER_MARGINS,
    depth_transfer_function,
    design_depth_pid,
    find_trim,
    fit_paper_loop,
    hover_bias,
    implemented_depth_plant,
    lag_factor,
    linearise_dive_plane,
    margins,
    nominal_point,
    paper_loop,
    paper_transfer_function,
    pid_transfer_function,
    steady_depth_rate,
    zoh_delayed,
)
from biouuv.components.nrl.parameters import PARAMETER_SETS, parameter_set
from biouuv.components.nrl.report import format_report, pi_without_lag, stability_analysis, vehicle_loop
from biouuv.components.nrl.report import main as report_main
from biouuv.components.nrl.vehicle import VehicleModel

warnings.filterwarnings("ignore", module="control")
P = parameter_set("identified")
LIN = linearise_dive_plane(P)


def test_margin_code_reproduces_the_paper_plant_numbers():
    m = margins(paper_transfer_function())
    assert m["gm_db"] == pytest.approx(12.9, abs=0.1) and m["wg"] == pytest.approx(0.779, abs=0.005)
    assert m["pm_deg"] == pytest.approx(35.9, abs=0.1) and m["wp"] == pytest.approx(0.316, abs=0.005)
    h = margins(0.5 * paper_transfer_function())
    assert h["gm_db"] == pytest.approx(19.0, abs=0.1) and h["pm_deg"] == pytest.approx(52.0, abs=0.1)
    assert h["wp"] == pytest.approx(0.193, abs=0.005)


SETS = {name: parameter_set(name) for name in PARAMETER_SETS}


@pytest.mark.parametrize("name", PARAMETER_SETS)
@pytest.mark.parametrize("fin_x", [0.0, 0.03, 0.06])
def test_trim_is_steady_level_flight_at_the_hover_bias(name, fin_x):
    """The budget's lead trims the vehicle level in hover (fin lift moment balanced by x_G W - x_B B); at w = q =
    θ = 0 the hull makes no lift and no moment, so the forward-flight trim is the same: θ = 0, δ = the hover
    bias, for any fin position (the lead re-trims)."""
    p = dataclasses.replace(SETS[name], fin_x=fin_x)
    vm = VehicleModel(p)
    t = find_trim(p, vm)
    xd = vm.dive_plane_derivative(t["x"], fin_pair_load(t["delta"], t["delta"], 0, p)[[0, 2, 4]])
    assert np.allclose(xd[1:], 0.0, atol=1e-12)  # ż = θ̇ = u̇ = ẇ = q̇ = 0
    assert t["delta"] == pytest.approx(hover_bias(p), abs=1e-9) and hover_bias(p) == pytest.approx(0.5, abs=1e-12)
    assert abs(t["theta"]) < 1e-9 and abs(t["w"]) < 1e-12 and t["lift"] == pytest.approx(p.net_weight, rel=1e-9)
    n = nominal_point(p, vm)
    assert n["u"] == pytest.approx(t["u"], rel=1e-9) and abs(n["E"][3]) < 1e-10  # thrust = drag there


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


@pytest.mark.parametrize("name", PARAMETER_SETS)
def test_pitch_rate_feedback_through_the_lift(name):
    """δ = δ_c - K_q q: less lift when pitching nose-up; with the lift 3 cm ahead of the CB that is a nose-down
        moment, an added pitch damping: the sum of the poles (tr A') falls by K_q k (M⁻¹ B_L)_q, and the opposite sign
        raises it. With the fins at the CB (no pitch arm) K_q acts only through the heave-pitch coupling of M⁻¹ (the
    moving body's r_M and the tails' Z_q̇): less than half as much."""

    def pole_sum(params, kq):
        lin = linearise_dive_plane(params)
        A, B = lin["A"][1:, 1:], lin["B_forces"][1:, [1]] * lin["lift_slope"]
        Cq = np.zeros((1, 5))
        Cq[0, 4] = 1
        return float(np.sum(np.linalg.eigvals(A - kq * B @ Cq).real))

    p = SETS[name]
    assert pole_sum(p, 0.2) < pole_sum(p, 0.0) < pole_sum(p, -0.2)
    at_cb = dataclasses.replace(p, fin_x=0.0)
    arm = pole_sum(p, 0.0) - pole_sum(p, 0.2)
    assert abs(pole_sum(at_cb, 0.0) - pole_sum(at_cb, 0.2)) < 0.5 * arm


def test_paper_loop_reproduces_the_papers_margins():
    """eq. 6.3 × the stored PI × the loop lag: the paper's GM 17.2 dB at 0.681 rad/s and PM 50.3° at 0.192 rad/s
    within 0.3 dB, 1° and 3 % (the issue's tolerances)."""
    m = margins(paper_loop(PAPER_LOOP["kp"], PAPER_LOOP["ki"], PAPER_LOOP["lag"]))
    p = PAPER_MARGINS
    assert abs(m["gm_db"] - p["gm_db"]) <= 0.3 and abs(m["pm_deg"] - p["pm_deg"]) <= 1.0
    assert abs(m["wg"] / p["wg"] - 1) <= 0.03 and abs(m["wp"] / p["wp"] - 1) <= 0.03
    assert (PAPER_LOOP["kp"], PAPER_LOOP["ki"], 0.0) == DEFAULT_GAINS
    assert parameter_set("identified").fins.actuation_lag == PAPER_LOOP["lag"]


def test_paper_loop_command_writes_the_margins(tmp_path):
    out = tmp_path / "margins.json"
    assert report_main(["--paper-loop", "--json", str(out)]) == 0
    got = json.loads(out.read_text())
    assert set(got) == {"gm_db", "gm_freq", "pm_deg", "pm_freq"}
    p = PAPER_MARGINS
    assert abs(got["gm_db"] - p["gm_db"]) <= 0.3 and abs(got["pm_deg"] - p["pm_deg"]) <= 1.0
    assert abs(got["gm_freq"] / p["wg"] - 1) <= 0.03 and abs(got["pm_freq"] / p["wp"] - 1) <= 0.03


def test_no_pi_without_a_lag_reaches_the_papers_phase_crossover():
    """The audit's finding: every PI (Kp 0.3-0.7, Ki 0-0.1) that gives eq. 6.3 a phase margin of 49-51.5° has its
    phase crossover at 0.75 rad/s or above, against the paper's 0.681: the paper's loop had a lag."""
    best = pi_without_lag(np.arange(0.30, 0.701, 0.05), np.arange(0.0, 0.1001, 0.02))
    assert best is not None and best[2]["wg"] > 1.09 * PAPER_MARGINS["wg"]


def test_fitting_the_loop_lag_recovers_the_stored_loop():
    f = fit_paper_loop()
    assert f["kp"] == pytest.approx(PAPER_LOOP["kp"], abs=2e-4) and f["lag"] == pytest.approx(
        PAPER_LOOP["lag"], abs=2e-4
    )
    assert f["ki"] < 1e-3 and max(abs(v) for v in f["errors"].values()) < 0.05


def test_delayed_zoh_against_the_closed_form_of_a_first_order_lag():
    """ẋ = -a x + b u with the input delayed by τ: Γ0 = b (1 - e^{-a(h-τ)})/a, Γ1 = b e^{-a(h-τ)} (1 - e^{-aτ})/a."""
    a, b, h, tau = 0.7, 1.3, 1.0, 0.23
    Phi, G0, G1 = zoh_delayed(np.array([[-a]]), np.array([[b]]), h, tau)
    assert Phi[0, 0] == pytest.approx(np.exp(-a * h), rel=1e-12)
    assert G0[0, 0] == pytest.approx(b * (1 - np.exp(-a * (h - tau))) / a, rel=1e-12)
    assert G1[0, 0] == pytest.approx(b * np.exp(-a * (h - tau)) * (1 - np.exp(-a * tau)) / a, rel=1e-12)


def test_lag_factor_is_the_first_order_effect_of_the_exact_delay():
    """On our identified plant the loop with the exact input delay (modified z-transform) and the loop with
    (1 - f) + f z⁻¹ have margins within the issue's tolerances, 0.3 dB and 1° (measured 0.12 dB, 0.03°): at that
    precision the margins fix the lag's mean, not its shape."""
    lin = linearise_dive_plane(SETS["identified"])
    lag = PAPER_LOOP["lag"]
    C = pid_transfer_function(*DEFAULT_GAINS)
    exact = margins(C * implemented_depth_plant(lin, sampling="instant", lag=lag))
    approx = margins(C * lag_factor(lag) * implemented_depth_plant(lin, sampling="instant", lag=0.0))
    assert abs(exact["gm_db"] - approx["gm_db"]) < 0.3 and abs(exact["pm_deg"] - approx["pm_deg"]) < 1.0


def test_our_loop_with_the_papers_controller_is_stable():
    """The paper's controller on our identified implemented loop: closed loop stable; margins as reported
    (regression guard, next to the exact-delay check above)."""
    L = vehicle_loop(SETS["identified"])
    assert np.all(np.abs(control.poles(control.feedback(L, 1))) < 1)
    m = margins(L)
    assert m["gm_db"] == pytest.approx(15.53, abs=0.05) and m["pm_deg"] == pytest.approx(54.2, abs=0.1)


def test_design_procedure_meets_its_own_criteria():
    """linearise.design_depth_pid on a small grid: the gains it returns meet the criteria it states."""
    d = design_depth_pid(
        SETS["identified"],
        kp_grid=np.array([0.25, 0.5, 1.0]),
        ki_grid=np.array([0.0, 0.01]),
        kd_grid=np.array([0.0, 0.5]),
    )
    assert d["margins"]["gm_db"] >= 10.0 and d["margins"]["pm_deg"] >= 45.0
    assert d["step"]["overshoot_pct"] <= 20.0 and np.isfinite(d["step"]["settling_s"])


def test_stability_analysis_report_and_plots(tmp_path):
    r = stability_analysis(P, out_dir=tmp_path)
    assert len(r["plots"]) == 5 and all((tmp_path / f).exists() for f in r["plots"])
    assert "paper's loop reproduced" in format_report(r)
    assert r["margins_paper_plant"]["gm_db"] == pytest.approx(12.9, abs=0.1)
    assert len(r["zpk"]["poles"]) == 5  # z, θ, u, w, q (x is dropped)
