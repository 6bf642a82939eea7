"""6-DOF model M ν̇ + C(ν)ν + D(ν)ν + g(η) = τ and its dive-plane reduction (REFERENCE B1; eq. 5.1)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from biouuv.components.nrl.hydrostatics import restoring_forces
from biouuv.components.nrl.parameters import parameter_set
from biouuv.components.nrl.vehicle import VehicleModel, embed_dive_plane

P = parameter_set("identified")
RNG = np.random.default_rng(3)


def test_mass_matrix_symmetric_positive_definite():
    vm = VehicleModel(P)
    assert np.allclose(vm.M, vm.M.T, atol=1e-15)
    assert np.all(np.linalg.eigvalsh(vm.M) > 0)


def test_coriolis_does_no_work():
    vm = VehicleModel(P)
    for _ in range(30):
        nu = RNG.normal(scale=0.5, size=6)
        assert abs(nu @ vm.coriolis(nu) @ nu) < 1e-13
        from biouuv.components.nrl.rigid_body import coriolis_from_mass

        assert abs(nu @ coriolis_from_mass(vm.M_RB, nu) @ nu) < 1e-13
        assert abs(nu @ coriolis_from_mass(vm.M_A, nu) @ nu) < 1e-13


def test_dive_plane_reduction_equals_6dof_with_lateral_states_zero():
    vm = VehicleModel(P)
    for _ in range(30):
        x3 = np.array(
            [
                RNG.normal(),
                RNG.normal(),
                RNG.uniform(-0.5, 0.5),
                RNG.uniform(-0.5, 0.5),
                RNG.uniform(-0.2, 0.2),
                RNG.uniform(-0.5, 0.5),
            ]
        )
        tau3 = RNG.normal(scale=0.3, size=3)
        tau6 = np.zeros(6)
        tau6[[0, 2, 4]] = tau3
        full = vm.state_derivative(embed_dive_plane(x3), tau6)
        assert np.allclose(vm.dive_plane_derivative(x3, tau3), full[[0, 2, 4, 6, 8, 10]], rtol=1e-10, atol=1e-13)
        assert np.allclose(full[[1, 3, 5, 7, 9, 11]], 0.0, atol=1e-13)  # lateral states stay zero


def test_kinetic_energy_conserved_unforced_undamped_no_restoring():
    vm = VehicleModel(P, damping=False, restoring=False)
    x0 = np.zeros(12)
    x0[6:] = [0.3, 0.05, 0.04, 0.6, -0.4, 0.5]
    sol = solve_ivp(lambda t, x: vm.state_derivative(x), (0, 20), x0, rtol=1e-10, atol=1e-12)
    T = [vm.kinetic_energy(x[6:]) for x in sol.y.T]
    assert np.ptp(T) / T[0] < 1e-7
    # and the motion is not trivial (the Coriolis terms exchange energy between the axes)
    assert np.max(np.abs(sol.y[6:, -1] - x0[6:])) > 1e-2


def test_damping_dissipates_energy():
    vm = VehicleModel(P, restoring=False)
    x0 = np.zeros(12)
    x0[6:] = [0.3, 0.05, 0.04, 0.6, -0.4, 0.5]
    sol = solve_ivp(lambda t, x: vm.state_derivative(x), (0, 10), x0, rtol=1e-9, atol=1e-12)
    assert vm.kinetic_energy(sol.y[6:, -1]) < 0.5 * vm.kinetic_energy(x0[6:])


def test_released_at_rest_sinks_with_net_weight():
    vm = VehicleModel(P)
    xd = vm.state_derivative(np.zeros(12), np.zeros(6))
    load = -restoring_forces(np.zeros(6), P)  # W - B down, and the moment of G ahead of B
    assert load[2] == pytest.approx(P.net_weight) and load[4] < 0
    assert np.allclose(xd[6:], np.linalg.solve(vm.M, load), rtol=1e-12)
    # downwards (z positive down), at about (W - B)/(m + A33): the added mass dominates the inertia
    assert xd[8] == pytest.approx(P.net_weight / vm.M[2, 2], rel=0.1) and xd[8] > 0
    assert xd[2] == 0.0 and xd[8] < 0.25 * P.net_weight / P.mass
