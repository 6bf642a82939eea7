"""Rigid body (paper eq. 3.1-3.3), restoring forces (REFERENCE B1) and kinematics of the NRL vehicle."""

import numpy as np
import pytest

from biouuv.components.nrl.hydrostatics import dive_plane_restoring, restoring_forces
from biouuv.components.nrl.kinematics import dive_plane_kinematics, kinematics_matrix, rotation_body_to_ned
from biouuv.components.nrl.parameters import parameter_set
from biouuv.components.nrl.rigid_body import coriolis_from_mass, rigid_body_mass_matrix, skew

P = parameter_set("identified")  # r_M = (x_M, 0, z_M) with both nonzero exercises every term of eq. 3.3
RNG = np.random.default_rng(7)


def paper_eq_3_3(p, nu, nud):
    """Left sides of the rigid-body equations with y_G = 0, I_xy = I_yz = 0 (paper eq. 3.3, Fossen); the
    rigid body's centre of mass is the moving body's r_M (solids and entrained water)."""
    m, xg, zg = p.mass, p.r_M[0], p.r_M[2]
    I = p.inertia_origin
    Ix, Iy, Iz, Ixz = I[0, 0], I[1, 1], I[2, 2], -I[0, 2]
    u, v, w, pp, q, r = nu
    ud, vd, wd, pd, qd, rd = nud
    return np.array(
        [
            m * (ud - v * r + w * q - xg * (q**2 + r**2) + zg * (pp * r + qd)),
            m * (vd - w * pp + u * r + xg * (q * pp + rd) + zg * (q * r - pd)),
            m * (wd - u * q + v * pp + xg * (r * pp - qd) - zg * (pp**2 + q**2)),
            Ix * pd + (Iz - Iy) * q * r - Ixz * (pp * q + rd) - m * zg * (vd - w * pp + u * r),
            Iy * qd
            + (Ix - Iz) * r * pp
            + Ixz * (pp**2 - r**2)
            + m * (zg * (ud - v * r + w * q) - xg * (wd - u * q + v * pp)),
            Iz * rd + (Iy - Ix) * pp * q + Ixz * (q * r - pd) + m * xg * (vd - w * pp + u * r),
        ]
    )


def test_rigid_body_matrices_reproduce_paper_eq_3_3():
    M = rigid_body_mass_matrix(P)
    for _ in range(20):
        nu, nud = RNG.normal(size=6), RNG.normal(size=6)
        lhs = M @ nud + coriolis_from_mass(M, nu) @ nu
        assert np.allclose(lhs, paper_eq_3_3(P, nu, nud), rtol=1e-12, atol=1e-12)


def test_rigid_body_mass_symmetric_pd_with_the_moving_body():
    M = rigid_body_mass_matrix(P)
    assert np.allclose(M, M.T) and np.all(np.linalg.eigvalsh(M) > 0)
    assert M[0, 0] == P.mass == P.mass_properties.moving_mass
    assert np.allclose(M[3:, 3:], P.inertia_origin)


def test_coriolis_skew_no_work():
    M = rigid_body_mass_matrix(P)
    for _ in range(20):
        nu = RNG.normal(size=6)
        C = coriolis_from_mass(M, nu)
        assert np.allclose(C, -C.T)
        assert abs(nu @ C @ nu) < 1e-13
    a, b = RNG.normal(size=3), RNG.normal(size=3)
    assert np.allclose(skew(a) @ b, np.cross(a, b))


def test_bottom_heavy_restoring_opposes_pitch_and_roll():
    """G below B (the budget's lead on the bottom skin): the restoring moment about O is the weight at r_G and the
    buoyancy at r_B, each its own arm: -(z_G W - z_B B) sinθ - (x_G W - x_B B) cosθ in pitch."""
    W, B = P.weight, P.buoyancy
    (xg, _, zg), (xb, _, zb) = P.r_G, P.r_B
    level = -(xg * W - xb * B)  # the pitch load at θ = 0 (balanced by the fins' lift in hover)
    for angle in (0.05, 0.3, -0.2):
        load_pitch = -restoring_forces(np.array([0, 0, 0, 0, angle, 0]), P)
        load_roll = -restoring_forces(np.array([0, 0, 0, angle, 0, 0]), P)
        assert np.sign(load_pitch[4] - level * np.cos(angle)) == -np.sign(angle)
        assert np.sign(load_roll[3]) == -np.sign(angle)
        expected = -(zg * W - zb * B) * np.sin(angle) - (xg * W - xb * B) * np.cos(angle)
        assert load_pitch[4] == pytest.approx(expected, rel=1e-12)
        # Fossen's yaw row: pitch does not drive yaw (the paper's printed N_HS would, with z_G)
        assert load_pitch[5] == 0.0


def test_restoring_net_weight_and_moment_of_the_two_centres():
    g = restoring_forces(np.zeros(6), P)
    assert g[2] == pytest.approx(-(P.weight - P.buoyancy))  # load +(W - B): sinks
    assert g[4] == pytest.approx(P.r_G[0] * P.weight - P.r_B[0] * P.buoyancy)  # CG ahead of the CB: nose down
    th = 0.2
    hydro = (P.weight, P.buoyancy, P.r_G, P.r_B)
    assert np.allclose(dive_plane_restoring(th, *hydro), restoring_forces(np.array([0, 0, 0, 0, th, 0]), P)[[0, 2, 4]])


def test_kinematics():
    for _ in range(10):
        phi, th, psi = RNG.uniform(-1, 1, 3)
        R = rotation_body_to_ned(phi, th, psi)
        assert np.allclose(R.T @ R, np.eye(3)) and np.linalg.det(R) == pytest.approx(1.0)
    assert np.allclose(kinematics_matrix(np.zeros(6)), np.eye(6))
    # body x pitched nose-up points up (negative z in NED)
    assert rotation_body_to_ned(0, 0.3, 0)[2, 0] == pytest.approx(-np.sin(0.3))
    th, u, w, q = 0.2, 0.3, 0.02, 0.1
    eta = np.array([0, 0, 0, 0, th, 0])
    full = kinematics_matrix(eta) @ np.array([u, 0, w, 0, q, 0])
    assert np.allclose(dive_plane_kinematics(th, u, w, q), full[[0, 2, 4]])
    assert full[1] == 0 and full[3] == 0 and full[5] == 0
