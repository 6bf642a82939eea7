"""Hull and tail velocity loads τ = -D(ν)ν (paper eq. 4.5; REFERENCE B5)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from biouuv.components.nrl.added_mass import added_mass_coriolis, added_mass_matrix
from biouuv.components.nrl.hull import hull_derivatives, hull_load
from biouuv.components.nrl.linearise import numerical_jacobian
from biouuv.components.nrl.parameters import NRLParameters

P = NRLParameters()
U0 = 0.2
VEL = st.floats(-1.0, 1.0, allow_nan=False)


def test_zero_and_finite_at_hover():
    assert np.all(hull_load(np.zeros(6), P) == 0.0)
    for nu in (
        [0, 0, 0.1, 0, 0, 0],
        [0, 0.1, 0, 0, 0, 0],
        [0, 0, 0, 0.5, 0.5, 0.5],
        [0, 0, -0.05, 0, 0.2, 0],
    ):
        tau = hull_load(np.array(nu, float), P)
        assert np.all(np.isfinite(tau))


def test_hover_sinking_is_resisted_by_cross_flow_drag():
    w = 0.1
    tau = hull_load(np.array([0, 0, w, 0, 0, 0]), P)
    h, c, ht = P.hull, P.coefficients, P.horizontal_tail
    assert tau[2] < 0 and tau[0] == pytest.approx(0.0, abs=1e-15)
    # only the tail's cross-flow drag has an arm: it resists the sinking aft of the CB → nose down
    tail_force = -0.5 * P.rho * c.crossflow_cd * ht.area * w**2
    assert tau[4] == pytest.approx(-ht.x_aerodynamic_centre * tail_force, rel=1e-9) and tau[4] < 0
    # box plan face + horizontal tail (cross-flow C_D) + profile drag at α = 90° (c + a on A_F)
    expected = (
        -0.5
        * P.rho
        * w**2
        * (c.crossflow_cd * (h.planform_area + P.horizontal_tail.area) + h.frontal_area * (c.drag_c + c.drag_a_alpha))
    )
    assert tau[2] == pytest.approx(expected, rel=1e-9)


@settings(max_examples=60, deadline=None)
@given(VEL, VEL, VEL)
def test_translation_loads_dissipate(u, v, w):
    # for pure translation the hull forces never add energy (moments do no work at ν₂ = 0)
    nu = np.array([u, v, w, 0, 0, 0])
    assert nu[:3] @ hull_load(nu, P)[:3] <= 1e-15


@settings(max_examples=40, deadline=None)
@given(VEL, VEL, VEL, VEL, VEL, VEL)
def test_port_starboard_mirror_symmetry(u, v, w, p, q, r):
    # mirror y → -y: v, p, r change sign, so do Y, K, N
    a = hull_load(np.array([u, v, w, p, q, r]), P)
    b = hull_load(np.array([u, -v, w, -p, q, -r]), P)
    s = np.array([1, -1, 1, -1, 1, -1])
    assert np.allclose(a, s * b, atol=1e-14)


def test_dive_plane_motion_gives_no_lateral_load():
    tau = hull_load(np.array([0.2, 0, 0.03, 0, 0.1, 0]), P)
    assert tau[1] == 0.0 and tau[3] == pytest.approx(0.0, abs=1e-15) and tau[5] == pytest.approx(0.0, abs=1e-15)


def test_taylor_coefficients_match_the_nonlinear_loads():
    d = hull_derivatives(P)
    nu0 = np.array([U0, 0, 0, 0, 0, 0])
    J = numerical_jacobian(lambda nu: hull_load(nu, P), nu0, rel=1e-7)
    assert J[2, 2] == pytest.approx(d["Z_uw"] * U0, rel=1e-6)
    assert J[2, 4] == pytest.approx(d["Z_uq"] * U0, rel=1e-6)
    assert J[4, 2] == pytest.approx(d["M_uw_D"] * U0, rel=1e-6)
    assert J[4, 4] == pytest.approx(d["M_uq"] * U0, rel=1e-6)
    assert J[1, 1] == pytest.approx(d["Y_uv"] * U0, rel=1e-6)
    assert J[1, 5] == pytest.approx(d["Y_ur"] * U0, rel=1e-6)
    assert J[5, 1] == pytest.approx(d["N_uv_D"] * U0, rel=1e-6)
    assert J[5, 5] == pytest.approx(d["N_ur"] * U0, rel=1e-6)
    assert J[3, 3] == pytest.approx(d["K_up"] * U0, rel=1e-6)
    assert J[0, 0] == pytest.approx(2 * d["X_u|u|"] * U0, rel=1e-6)
    # X_ww = -½ρA_F(a + c/2) (the paper's list) from the curvature in w
    h = 1e-4
    f = [hull_load(np.array([U0, 0, w, 0, 0, 0]), P)[0] for w in (-h, 0, h)]
    assert (f[0] - 2 * f[1] + f[2]) / h**2 / 2 == pytest.approx(d["X_ww"], rel=2e-3)


def test_total_steady_pitch_moment_is_lift_at_centres_of_pressure():
    # D(ν) (with the Kutta correction) plus the Munk moment of C_A(ν): M = Σ lift × x_cp
    d = hull_derivatives(P)
    u, w = U0, 1e-4
    nu = np.array([u, 0, w, 0, 0, 0])
    munk_load = -(added_mass_coriolis(added_mass_matrix(P), nu) @ nu)
    total = hull_load(nu, P)[4] + munk_load[4]
    assert total == pytest.approx(d["M_uw_total"] * u * w, rel=1e-3)
    assert d["munk_pitch"] > 0  # potential flow alone would be strongly destabilising


def test_tails_stabilise_yaw_and_damp_rates():
    d = hull_derivatives(P)
    assert d["N_uv_total"] > 0  # weathercock stable: sideslip turns the nose into the flow
    assert d["M_uq"] < 0 and d["N_ur"] < 0 and d["K_up"] < 0
    assert d["Z_uw"] < 0 and d["Y_uv"] < 0
