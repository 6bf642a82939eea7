"""The identification against eq. 6.3 (identification.py): like-for-like discretisation checked by a second
method, the identified set inside its bounds and at the fit's optimum, the residuals as reported, and the heave
inertia that makes the paper's gain unreachable. The fit itself runs in tools/nrl_identify.py, not here."""

import warnings

import control
import numpy as np
import pytest

from biouuv.components.nrl.identification import (
    FREE_PARAMETERS,
    FREQUENCIES,
    REGULARISATION,
    _vector,
    heave_inertia_evidence,
    lead_height_evidence,
    model_plant,
    paper_summary,
    plant_summary,
    residual_summary,
    residuals,
)
from biouuv.components.nrl.linearise import depth_transfer_function, paper_transfer_function, steady_depth_rate
from biouuv.components.nrl.parameters import IDENTIFIED_VALUES, NRLParameters, parameter_set
from biouuv.components.nrl.trim import pitch_rate_loop

warnings.filterwarnings("ignore", module="control")
ESTIMATED, IDENTIFIED = parameter_set("estimated"), parameter_set("identified")


@pytest.mark.parametrize("params", [ESTIMATED, IDENTIFIED], ids=["estimated", "identified"])
def test_our_plant_is_discretised_like_eq_6_3(params):
    """model_plant (numpy ZOH of the eq. 6.2 form) against python-control's sample_system of the same
    continuous loop: the same frequency response; and its steady depth rate against the continuous closed form."""
    plant = model_plant(params)
    _, tf = depth_transfer_function(plant.lin)
    ref = np.asarray(tf(np.exp(1j * FREQUENCIES)), dtype=complex)
    assert np.allclose(plant.frequency_response(), ref, rtol=1e-8)
    Ak, Bk, _ = pitch_rate_loop(plant.lin, 0.2)
    assert plant_summary(plant)["depth_rate"] == pytest.approx(steady_depth_rate(Ak, Bk), rel=1e-9)


def test_paper_summary_against_the_step_response_of_eq_6_3():
    """eq. 6.3's steady depth rate (its integrator's residue) and first Markov parameter (its leading coefficient)
    against the step response computed by python-control."""
    s = paper_summary()
    y = np.squeeze(control.step_response(paper_transfer_function(), T=np.arange(200.0)).outputs)
    assert np.diff(y)[-1] == pytest.approx(s["depth_rate"], rel=1e-9)
    assert y[1] == pytest.approx(s["first_markov"], rel=1e-12)
    assert s["depth_rate"] == pytest.approx(0.4667, abs=1e-4)


def test_raising_the_lead_loses_the_open_loop_glide():
    """Why the lead stays on the bottom skin (the paper's stable open loop, section 6.2): with it on the skin the
    glides at δ = 0 and 1 exist and decay; 8 mm below O (5.4 mm higher) the fully flexible glide is gone."""
    rows = {round(r["lead_z"], 4): r for r in lead_height_evidence(IDENTIFIED, heights=(0.0134, 0.008))}
    low, high = rows[0.0134], rows[0.008]
    assert low["rigid"]["exists"] and low["flexible"]["exists"]
    assert low["rigid"]["slowest"] < 0 and low["flexible"]["slowest"] < 0
    assert high["rigid"]["exists"] and not high["flexible"]["exists"]


def test_identified_set_lies_within_the_physical_bounds():
    for p in FREE_PARAMETERS:
        assert p.lower <= p.estimate(IDENTIFIED) <= p.upper, p.path
        assert p.lower <= p.estimate(ESTIMATED) <= p.upper, p.path
    assert set(IDENTIFIED_VALUES) == {p.path for p in FREE_PARAMETERS} | {"fins.actuation_lag"}
    assert IDENTIFIED.budget.lead_z is None and IDENTIFIED.budget.lead_x is None  # the budget's rules
    # the fin lift fit is printed (eq. 6.2) and stays fixed
    assert IDENTIFIED.fins.lift_mean == ESTIMATED.fins.lift_mean == (0.1914, 0.2742)


def test_identified_set_is_the_constrained_optimum_of_the_fit():
    """KKT conditions of the bounded least squares at the stored values (central differences of the cost): the
    gradient vanishes in the interior parameters and points outward at the bounds it rests on."""
    x = _vector(IDENTIFIED)

    def cost(v):
        return 0.5 * float(np.sum(residuals(v, NRLParameters(), REGULARISATION) ** 2))

    c0 = cost(x)
    for i, p in enumerate(FREE_PARAMETERS):
        h = 1e-3 * (p.upper - p.lower)
        if x[i] - p.lower < h:  # at the lower bound: the cost must rise inwards
            e = np.zeros_like(x)
            e[i] = h
            assert cost(x + e) > c0, p.path
        elif p.upper - x[i] < h:
            e = np.zeros_like(x)
            e[i] = -h
            assert cost(x + e) > c0, p.path
        else:
            e = np.zeros_like(x)
            e[i] = h
            slope = (cost(x + e) - cost(x - e)) / (2 * h) * (p.upper - p.lower)
            assert abs(slope) < 2e-3 * c0, p.path


def test_residuals_as_reported():
    """The identified set moves the gain two thirds of the way to eq. 6.3; the numbers the README and
    tools/nrl_identify.py report (regression guard, next to the discretisation checks above)."""
    est, idf = residual_summary(ESTIMATED), residual_summary(IDENTIFIED)
    assert idf["cost"] < 0.2 * est["cost"]
    assert idf["rms_db"] == pytest.approx(6.26, abs=0.02) and est["rms_db"] == pytest.approx(17.12, abs=0.02)
    assert idf["rms_deg"] == pytest.approx(15.93, abs=0.05)
    assert idf["depth_rate"] == pytest.approx(0.2951, abs=5e-4) and est["depth_rate"] == pytest.approx(0.0454, abs=5e-4)
    assert idf["first_markov"] == pytest.approx(0.0189, abs=2e-4)
    assert idf["pole_distance"] == pytest.approx(0.201, abs=0.002)
    assert idf["u0"] == pytest.approx(0.404, abs=0.001)


def test_the_first_markov_parameter_measures_the_heave_inertia():
    """y₁ ≈ k Ts²/(2 m_heave): our plant's first Markov parameter gives back its own m + A33 (within 5 %, the
    heave mode being slow against Ts for the estimated set), so eq. 6.3's 0.0595 m means about 2.3 kg of heave
    inertia, below the flooded vehicle's m + A33 anywhere within the added-mass bounds: the gain the first second
    shows cannot be reached physically."""
    e = heave_inertia_evidence(ESTIMATED)
    assert e["ours_implied_kg"] == pytest.approx(e["ours_m_plus_A33_kg"], rel=0.05)
    assert e["paper_implied_kg"] == pytest.approx(2.30, abs=0.01)
    assert e["lowest_m_plus_A33_kg"] > 3 * e["paper_implied_kg"]
