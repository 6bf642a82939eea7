"""The mass budget (mass_budget.py): the paper's two statements closed, the flooded hull's entrained water, the
three centres, the inertia; and the added-mass bounds' independent reference (Lamb's elliptic disk)."""

import numpy as np
import pytest

from biouuv.components.nrl.added_mass import added_mass_matrix, elliptic_disk_factors
from biouuv.components.nrl.fins import fin_body_load, mean_lift
from biouuv.components.nrl.identification import FREE_PARAMETERS
from biouuv.components.nrl.mass_budget import DRY_WEIGHT, LEAD, mass_properties, trim_lead
from biouuv.components.nrl.parameters import PARAMETER_SETS, parameter_set, with_values
from biouuv.components.nrl.vehicle import VehicleModel
from biouuv.units import POUND_MASS

SETS = {name: parameter_set(name) for name in PARAMETER_SETS}


@pytest.mark.parametrize("name", PARAMETER_SETS)
def test_budget_closes_on_the_papers_dry_weight_and_slight_negative_buoyancy(name):
    p = SETS[name]
    mp = mass_properties(p)
    solids = [q for row in mp.parts for q in row.copies()]
    assert sum(q.mass for q in solids) == pytest.approx(2.2 * POUND_MASS, rel=1e-12)  # paper: 2.2 lb
    assert mp.solid_mass == pytest.approx(DRY_WEIGHT, rel=1e-12)
    # "slightly negatively buoyant": W - B = the fins' mean lift at mid-range δ (the closing rule), 3 % of W
    assert mp.net_weight == pytest.approx(float(mean_lift(0.5, p.fins)), rel=1e-12)
    assert 0.0 < mp.net_weight < 0.05 * mp.weight
    assert mp.buoyancy == pytest.approx(p.rho * p.g * sum(q.volume for q in solids), rel=1e-12)
    assert all(q.mass > 0.0 and q.volume >= 0.0 for q in solids)


@pytest.mark.parametrize("name", PARAMETER_SETS)
def test_flooded_hull_weighs_in_water_like_a_closed_envelope_of_the_moving_mass(name):
    """Archimedes for the flooded body: the moving mass (solids + entrained water) in the envelope of the hull plus
    the solids outside it has the same net weight as the solids alone, (m - ρ V_envelope) g = W - B."""
    p = SETS[name]
    mp = mass_properties(p)
    outside = sum(q.volume for row in mp.parts for q in row.copies() if not q.inside_hull and "shell" not in q.name)
    envelope = p.hull.volume + outside
    assert (mp.moving_mass - p.rho * envelope) * p.g == pytest.approx(mp.net_weight, rel=1e-9)
    # the entrained water is most of the interior: about as much again as the solids
    assert 0.5 * mp.solid_mass < p.rho * mp.flooded_volume < 1.5 * mp.solid_mass


def test_three_centres_are_three_points_and_the_moving_centre_is_their_mass_average():
    p = SETS["identified"]
    mp = mass_properties(p)
    assert np.linalg.norm(mp.r_G - mp.r_B) > 1e-3 and np.linalg.norm(mp.r_G - mp.r_M) > 1e-3
    # r_M: the solids at r_G and the entrained water at the interior's centre (O) less the parts inside it
    inside = [q for row in mp.parts for q in row.copies() if q.inside_hull and q.volume > 0]
    water_first_moment = -p.rho * sum(q.volume * np.asarray(q.position) for q in inside)
    expected = (mp.solid_mass * mp.r_G + water_first_moment) / mp.moving_mass
    assert np.allclose(mp.r_M, expected, atol=1e-15)
    # bottom-heavy: the lead and the cells low, the foam and the housing's air high, so G below B
    assert mp.r_G[2] > mp.r_B[2]
    # the rigid body uses r_M, the restoring forces r_G and r_B
    vm = VehicleModel(p)
    assert vm.M_RB[0, 4] == pytest.approx(mp.moving_mass * mp.r_M[2], rel=1e-12)
    assert vm.hydrostatics[2] is not None and np.allclose(vm.hydrostatics[2], mp.r_G)


def test_z_G_follows_the_lead():
    """Moving the trim lead by Δz moves the centre of gravity by m_lead Δz / m_s and the centre of buoyancy by
    (m_lead/ρ_lead) Δz / V (nothing else moves)."""
    p = SETS["estimated"]
    lead = trim_lead(p)
    q = with_values(p, {"budget.lead_z": lead.position[2] - 0.01})
    a, b = mass_properties(p), mass_properties(q)
    assert a.r_G[2] - b.r_G[2] == pytest.approx(lead.mass * 0.01 / a.solid_mass, rel=1e-9)
    assert a.r_B[2] - b.r_B[2] == pytest.approx(lead.mass / LEAD * 0.01 / a.displaced_volume, rel=1e-9)
    assert b.net_weight == pytest.approx(a.net_weight, rel=1e-12)


@pytest.mark.parametrize("name", PARAMETER_SETS)
def test_the_lead_trims_the_vehicle_level_in_hover(name):
    """At rest at the hover δ the fins' lift balances W - B and the lead's x their moment: only their thrust
    accelerates the vehicle, along x, and nothing pitches or heaves."""
    p = SETS[name]
    delta = p.budget.hover_delta
    lift = 0.5 * float(mean_lift(delta, p.fins))
    tau = fin_body_load(np.array([0.0, 0.0, -lift]), np.array([0.0, 0.0, -lift]), p)
    xd = VehicleModel(p).state_derivative(np.zeros(12), tau)
    assert np.allclose(xd, 0.0, atol=1e-15)


@pytest.mark.parametrize("name", PARAMETER_SETS)
def test_moving_body_inertia_is_physical(name):
    mp = mass_properties(SETS[name])
    r = mp.r_M
    about_cm = mp.inertia_origin - mp.moving_mass * (float(r @ r) * np.eye(3) - np.outer(r, r))
    eig = np.linalg.eigvalsh(about_cm)
    assert np.all(eig > 0)
    # triangle inequalities of principal moments (any mass distribution)
    a, b, c = eig
    assert a + b >= c and b + c >= a and a + c >= b
    # a flat box: pitch and yaw inertia close to the box value m (L² + H²)/12 of the moving mass
    p = SETS[name]
    L, H = p.hull.length, p.hull.height
    assert mp.inertia_origin[1, 1] == pytest.approx(mp.moving_mass * (L**2 + H**2) / 12, rel=0.3)


def test_elliptic_disk_reproduces_the_circular_disk_closed_forms():
    # Lamb: a circular disk of radius a carries (8/3) ρ a³ in heave and (16/45) ρ a⁵ rotating about a diameter
    f = elliptic_disk_factors(2.0, 2.0, rho=1.0)
    assert f["heave_added_mass"] == pytest.approx(8.0 / 3.0, rel=1e-4)
    assert f["pitch_added_inertia"] == pytest.approx(16.0 / 45.0, rel=1e-4)
    assert f["heave"] == pytest.approx(2.0 / np.pi, rel=1e-4)


def test_added_mass_bounds_follow_their_source():
    """The heave and pitch factor bounds: 0.9 × Lamb's elliptic disk of the hull's 13:7 planform (a rectangle's
    corners relieve more than an ellipse's ends), never below; strip theory (1) above."""
    p = SETS["estimated"]
    f = elliptic_disk_factors(p.hull.length, p.hull.width)
    bounds = {q.path: q for q in FREE_PARAMETERS}
    for key in ("heave", "pitch"):
        b = bounds[f"added_mass.{key}"]
        assert b.upper == 1.0 and 0.85 * f[key] <= b.lower <= 0.9 * f[key] < f[key] < 1.0
    # the factors scale the hull's strip block as S M S: heave by f, pitch by f, their coupling by √(f f)
    q = with_values(p, {"added_mass.heave": 0.8, "added_mass.pitch": 0.6})
    A0, A1 = added_mass_matrix(p), added_mass_matrix(q)
    assert np.all(np.linalg.eigvalsh(A1) > 0)
    assert A1[0, 0] == A0[0, 0] and A1[1, 1] == A0[1, 1]
