"""Strip-theory added mass of the NRL hull and tails (paper eq. 4.2-4.4; REFERENCE B4)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from biouuv.components.nrl.added_mass import (
    added_mass_breakdown,
    added_mass_coriolis,
    added_mass_derivatives,
    added_mass_matrix,
    hull_added_mass_closed_form,
    plate_added_mass_2d,
    strip_integral,
)
from biouuv.components.nrl.parameters import NRLParameters

P = NRLParameters()
VEL = st.floats(-2.0, 2.0, allow_nan=False)


def test_strip_integrals_equal_closed_form():
    hull = added_mass_derivatives(added_mass_breakdown(P)["hull"])
    closed = hull_added_mass_closed_form(P)
    for name, value in closed.items():
        assert hull[name] == pytest.approx(value, rel=1e-12), name


def test_strip_integral_of_polynomial():
    # ∫_{-1}^{2} x^4 dx = (32 + 1)/5
    assert strip_integral(lambda s: s**4, -1.0, 2.0) == pytest.approx(33 / 5, rel=1e-13)


def test_hull_values_against_reference_b4():
    hull = added_mass_breakdown(P)["hull"]
    d = added_mass_derivatives(hull)
    assert -d["X_udot"] == pytest.approx(0.15, rel=0.03)
    assert -d["Y_vdot"] == pytest.approx(0.28, rel=0.03)
    assert -d["Z_wdot"] == pytest.approx(8.2, rel=0.01)
    assert -d["K_pdot"] == pytest.approx(0.0081, rel=0.01)
    assert -d["M_qdot"] == pytest.approx(0.0745, rel=0.01)
    # REFERENCE's 0.0026 is the sway strips' x² moment alone; eq. 4.2 adds the surge strips' y² moment
    L, W, H = P.hull.length, P.hull.width, P.hull.height
    sway_part = plate_added_mass_2d(P.rho, H) * L**3 / 12
    surge_part = plate_added_mass_2d(P.rho, H) * W**3 / 12
    assert sway_part == pytest.approx(0.0026, rel=0.02)
    assert -d["N_rdot"] == pytest.approx(sway_part + surge_part, rel=1e-12)


def test_vertical_tail_flat_plate_eq_4_3():
    vt = P.vertical_tail
    A = added_mass_breakdown(P)["vertical_tail"]
    m = 0.25 * P.rho * np.pi * vt.span**2  # ¼ρπL_f² per unit chord
    assert A[1, 1] == pytest.approx(m * vt.chord, rel=1e-12)
    x2 = (vt.x_leading_edge**3 - vt.x_trailing_edge**3) / 3
    assert A[5, 5] == pytest.approx(m * x2, rel=1e-12)
    # the tail stands above the CB: sway–roll coupling -m z_v and roll lever arm z_v²
    assert A[1, 3] == pytest.approx(-m * vt.chord * vt.z_centroid, rel=1e-12)
    assert A[0, 0] == 0.0 and A[2, 2] == 0.0


def test_added_mass_matrix_symmetric_positive_definite_and_xz_symmetric():
    M = added_mass_matrix(P)
    assert np.allclose(M, M.T, atol=1e-15)
    assert np.all(np.linalg.eigvalsh(M) > 0)
    dive, lateral = [0, 2, 4], [1, 3, 5]
    assert np.allclose(M[np.ix_(dive, lateral)], 0.0)


def test_added_mass_exceeds_rigid_mass_in_heave():
    # REFERENCE B4: heave added mass ≈ 4 × the rigid mass (8.2 kg vs 1.97 kg) — keep them in one model
    assert added_mass_matrix(P)[2, 2] > 4 * P.mass


@settings(max_examples=50, deadline=None)
@given(st.lists(VEL, min_size=6, max_size=6))
def test_added_mass_coriolis_does_no_work(nu):
    nu = np.array(nu)
    C = added_mass_coriolis(added_mass_matrix(P), nu)
    assert abs(nu @ C @ nu) < 1e-12 * (1 + nu @ nu)


def test_munk_moment_of_c_a():
    # pure translation (u, w): C_A(ν)ν pitch row = (A11 - A33) u w (Munk moment, destabilising)
    M = added_mass_matrix(P)
    u, w = 0.3, 0.05
    nu = np.array([u, 0, w, 0, 0, 0])
    cnu = added_mass_coriolis(M, nu) @ nu
    assert cnu[4] == pytest.approx((M[0, 0] - M[2, 2]) * u * w, rel=1e-12)
    assert cnu[3] == pytest.approx(0.0, abs=1e-15) and cnu[5] == pytest.approx(0.0, abs=1e-15)
