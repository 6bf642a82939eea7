"""Rigid body (paper eq. 3.1-3.3), restoring forces (REFERENCE B1) and kinematics of the NRL vehicle."""

import dataclasses

import numpy as np
import pytest

from biouuv.components.nrl.hydrostatics import dive_plane_restoring, restoring_forces
from biouuv.components.nrl.kinematics import dive_plane_kinematics, kinematics_matrix, rotation_body_to_ned
from biouuv.components.nrl.parameters import NRLParameters
from biouuv.components.nrl.rigid_body import coriolis_from_mass, rigid_body_mass_matrix, skew

P = dataclasses.replace(NRLParameters(), x_G=0.004)  # x_G ≠ 0 exercises every r_G term
RNG = np.random.default_rng(7)


def paper_eq_3_3(p, nu, nud):
    """Left sides of the rigid-body equations with y_G = 0, I_xy = I_yz = 0 (paper eq. 3.3, Fossen)."""
    m, xg, zg = p.mass, p.x_G, p.z_G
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


def test_rigid_body_mass_symmetric_pd_and_box_inertia():
    M = rigid_body_mass_matrix(P)
    assert np.allclose(M, M.T) and np.all(np.linalg.eigvalsh(M) > 0)
    L, W, H = P.hull.length, P.hull.width, P.hull.height
    assert P.inertia_cg[1, 1] == pytest.approx(P.mass * (L**2 + H**2) / 12)
    assert P.mass == pytest.approx(P.rho * L * W * H + 0.034, rel=1e-12)
    assert P.net_weight == pytest.approx(0.333, abs=0.001)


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
    p = NRLParameters()  # x_G = 0, z_G = +10 mm
    for angle in (0.05, 0.3, -0.2):
        load_pitch = -restoring_forces(np.array([0, 0, 0, 0, angle, 0]), p)
        load_roll = -restoring_forces(np.array([0, 0, 0, angle, 0, 0]), p)
        assert np.sign(load_pitch[4]) == -np.sign(angle)
        assert np.sign(load_roll[3]) == -np.sign(angle)
        assert load_pitch[4] == pytest.approx(-p.z_G * p.weight * np.sin(angle), rel=1e-12)
        # Fossen's yaw row: pitch does not drive yaw (the paper's printed N_HS would, with z_G)
        assert load_pitch[5] == 0.0


def test_restoring_net_weight_and_x_G_moment():
    g = restoring_forces(np.zeros(6), P)
    assert g[2] == pytest.approx(-(P.weight - P.buoyancy))  # load +(W - B): sinks
    assert g[4] == pytest.approx(P.x_G * P.weight)  # nose-down load for CG ahead of the CB
    th = 0.2
    assert np.allclose(dive_plane_restoring(th, P), restoring_forces(np.array([0, 0, 0, 0, th, 0]), P)[[0, 2, 4]])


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
