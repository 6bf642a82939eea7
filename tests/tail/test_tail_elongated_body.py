"""Lighthill's elongated-body closed form of the tail's period means (components/tail/elongated_body.py): against
the phasor form of the same theory, against the discrete strip model on the reference kinematics, its physical
relations (a quadratic in U, the wake's energy), and the scenario checks that compare with it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from support import SCENARIOS

from biouuv.components.tail import elongated_body as eb
from biouuv.components.tail.lighthill import DiscreteLighthill
from biouuv.components.tail.parameters import DEFAULT_SPEED, DEFAULT_TAIL
from biouuv.components.tail.trajectory import DEFAULT_TRAJECTORY, ReferenceTrajectory
from biouuv.scenario import load_scenario
from biouuv.units import INCH, conversion_factor

P = DEFAULT_TAIL
SPEEDS = (0.0, 0.5, 1.0, 1.5, 2.0, DEFAULT_SPEED, 2.5, 3.0)


def phasor_means(U: float, traj: ReferenceTrajectory = DEFAULT_TRAJECTORY) -> tuple[float, float]:
    """(T̄, P̄) in closed form: q_k = Im(a_k e^{iωt}), so ⟨Im(X e^{iωt}) Im(Y e^{iωt})⟩ = ½ Re(X Ȳ); the TE
    added mass from the caudal span alone, ¼ ρ π (24 in)²."""
    a = np.array(traj.amplitudes) * np.exp(1j * np.array(traj.phases))
    ht = 1j * traj.omega * ((P.length - np.array(P.joint_positions)) @ a)  # phasor of h_t(L)
    hx = a.sum()  # phasor of h_x(L)
    m_te = 0.25 * P.density * math.pi * (24.0 * INCH) ** 2
    mean_ht2, mean_hx2, mean_hthx = 0.5 * abs(ht) ** 2, 0.5 * abs(hx) ** 2, 0.5 * (ht * hx.conjugate()).real
    return 0.5 * m_te * (mean_ht2 - U * U * mean_hx2), U * m_te * (mean_ht2 + U * mean_hthx)


@pytest.mark.parametrize("U", SPEEDS)
def test_quadrature_equals_the_phasor_closed_form(U):
    m = eb.closed_form_means(U)
    thrust, power = phasor_means(U)
    assert m.thrust == pytest.approx(thrust, rel=1e-12)
    assert m.power == pytest.approx(power, rel=1e-12, abs=1e-12)
    # a few samples already integrate the period exactly (trigonometric polynomials of degree 2)
    assert eb.closed_form_means(U, samples=5).thrust == pytest.approx(thrust, rel=1e-12)


@pytest.mark.parametrize("U", SPEEDS[1:])
def test_the_strip_model_on_the_reference_kinematics_gives_the_closed_form(U):
    """The discrete model's thrust is the TE formula pointwise; its power is a body integral q̇ᵀ(Ω q̇ + Θ q),
    equal in the mean to U m(L)⟨w h_t⟩ only with the corner forces −U² m_a(X_k) q_k included (lighthill.py)."""
    _t, q, qd, _ = DEFAULT_TRAJECTORY.steady_period(720)
    model = DiscreteLighthill(P).froude_efficiency(q, qd, U)
    m = eb.closed_form_means(U)
    assert model.thrust == pytest.approx(m.thrust, rel=1e-12)
    assert model.power == pytest.approx(m.power, rel=1e-10)
    assert model.efficiency == pytest.approx(m.efficiency, rel=1e-10)


def test_without_the_corner_forces_the_body_integral_misses_the_closed_form_power():
    """The corner forces are what makes the body integral's power Lighthill's: without them the strip model on the
    reference kinematics reports 108.33 W at 8 ft/s against 97.71 W (+10.9 %, measured); the thrust, taken at the
    trailing edge, does not depend on them."""
    _t, q, qd, _ = DEFAULT_TRAJECTORY.steady_period(720)
    hydro = DiscreteLighthill(P)
    corner_power = float(np.mean(-np.sum(qd * hydro.corner_loads(q, DEFAULT_SPEED), axis=1)))
    closed = eb.closed_form_means(DEFAULT_SPEED).power
    assert float(np.mean(hydro.power(q, qd, DEFAULT_SPEED))) == pytest.approx(closed, rel=1e-10)
    assert (float(np.mean(hydro.power(q, qd, DEFAULT_SPEED))) - corner_power) / closed - 1.0 > 0.05


def test_thrust_is_a_quadratic_in_speed_and_the_wake_takes_the_rest():
    means = [eb.closed_form_means(U) for U in SPEEDS]
    a, b = means[0].static_thrust, means[0].slope_coefficient
    u = np.array(SPEEDS)
    thrust = np.array([m.thrust for m in means])
    assert thrust == pytest.approx(a - b * u * u, rel=1e-13)
    # fit a + c U + d U² to the speeds: no linear term, the same curvature
    coeffs = np.polyfit(u, thrust, 2)
    assert coeffs[1] == pytest.approx(0.0, abs=1e-10 * a) and coeffs[0] == pytest.approx(-b, rel=1e-10)
    assert eb.closed_form_means(math.sqrt(a / b)).thrust == pytest.approx(0.0, abs=1e-10 * a)
    ht, hx = eb.trailing_edge_history()
    m_te = 0.25 * P.density * math.pi * (24.0 * INCH) ** 2
    for m in means[1:]:
        wake = 0.5 * m.U * m_te * np.mean((ht + m.U * hx) ** 2)  # kinetic energy shed per unit time
        assert m.power - m.thrust * m.U == pytest.approx(wake, rel=1e-12)
        assert 0.0 < m.efficiency < 1.0
    assert np.all(np.diff([m.efficiency for m in means[1:]]) > 0)  # fixed kinematics: η rises with U


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="samples"):
        eb.trailing_edge_history(samples=1)
    with pytest.raises(ValueError, match="rel_tol"):
        eb.band(1.0, 0.0)


def test_cli_prints_the_table_and_bands(capsys):
    assert eb.main(["--speeds", "0.5", "2.4384", "--rel-tol", "1e-4", "--efficiency-rel-tol", "2e-6"]) == 0
    out = capsys.readouterr().out
    assert "27.28709" in out and "thrust [" in out and "efficiency [" in out


# ---- the scenario checks compare with the closed form ----------------------------------------------
CLOSED_FORM_SIGNALS = {"hydro.mean_thrust": "thrust", "hydro.efficiency": "efficiency"}
#: widest band a closed-form check may have (relative half-width): the +25 % model error behind the Kalman
#: filter, whose band is |mean| + 4 sd of the deviation over sensor seeds 1-8 (mean -5.8e-3, sd 2.1e-3:
#: 1.5e-2; README "VCUUV tail"), is the loosest
WIDEST = 1.5e-2


def _speed_at(scenario, time: float) -> float:
    """hydro.U in force at ``time`` [m/s]: its start value, then the events up to that time."""
    hydro = scenario.components["hydro"]
    start = hydro.start.get("U", DEFAULT_SPEED)
    if isinstance(start, dict):
        start = start["value"] * conversion_factor(start["unit"], "m/s")
    speed = float(start)
    for event in sorted(scenario.events, key=lambda e: e.time):
        for ref, value in event.values.items():
            if event.time <= time and ref.instance == "hydro" and ref.variable == "U":
                speed = float(value)
    return speed


def _towing_tank_scenarios():
    """Shipped scenarios with the tail in a towing tank (no free-swimming hull) that check its means."""
    out = []
    for path in sorted(SCENARIOS.glob("vcuuv_*.yaml")):
        scenario = load_scenario(path)
        if any(c.fmu == "VcuuvHull" for c in scenario.components.values()):
            continue
        checks = [c for c in scenario.checks if c.signal in CLOSED_FORM_SIGNALS and c.metric == "mean_between"]
        if checks:
            out.append((path.stem, scenario, checks))
    return out


def test_every_towing_tank_thrust_check_is_centred_on_the_closed_form():
    found = _towing_tank_scenarios()
    names = {name for name, _, _ in found}
    assert {"vcuuv_tracking", "vcuuv_speed_sweep", "vcuuv_disturbance", "vcuuv_model_plus25"} <= names
    for name, scenario, checks in found:
        for check in checks:
            U = _speed_at(scenario, check.after or 0.0)
            assert _speed_at(scenario, check.before if check.before is not None else scenario.stop) == U, (
                f"{name}.{check.name}: U changes inside the window"
            )
            expected = getattr(eb.closed_form_means(U), CLOSED_FORM_SIGNALS[check.signal])
            lo, hi = check.limit
            centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo) / expected
            assert centre == pytest.approx(expected, rel=2e-7), f"{name}.{check.name}: band not centred"
            # limits are written with 5 decimals
            assert 0.0 < half <= WIDEST * (1 + 1e-5), f"{name}.{check.name}: ±{half:.1e} is not a check"
            assert "closed form" in check.description, f"{name}.{check.name}: say what the band is"
