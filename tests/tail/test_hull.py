"""The VCUUV hull (components/tail/hull.py): its estimates against their derivations, closed-form motions of the
hull alone, and its momentum equations against Kane's equations of the whole vehicle (components/tail/swimming.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from biouuv.components.tail.hull import (
    DEFAULT_HULL,
    VEHICLE_WEIGHT,
    HullModel,
    HullParameters,
    TailCoupling,
    estimate_hull,
    ittc_friction,
    spheroid_surge_coefficient,
    tail_coupling,
)
from biouuv.components.tail.lighthill import NO_BASE_MOTION, BaseMotion
from biouuv.components.tail.model import TailModel
from biouuv.components.tail.parameters import DEFAULT_TAIL
from biouuv.components.tail.rigid import chain_momenta
from biouuv.components.tail.swimming import FreeSwimmingModel
from biouuv.units import FOOT, INCH

NO_TAIL = TailCoupling().vector()


def _integrate(model: HullModel, state0, t_stop: float, tail=NO_TAIL):
    sol = solve_ivp(
        lambda _t, s: model.state_rates(s, tail),
        (0.0, t_stop),
        state0,
        method="DOP853",
        rtol=1e-11,
        atol=1e-12,
        dense_output=True,
    )
    assert sol.success
    return sol


def test_estimates_follow_their_derivations():
    """Neutral buoyancy, trim (CG on the CB), the mass budget and the geometry the docstring states."""
    hull, tail = DEFAULT_HULL, DEFAULT_TAIL
    model = HullModel()
    assert hull.bridge_position == pytest.approx(8 * FOOT - 44 * INCH)
    assert hull.mass == pytest.approx(VEHICLE_WEIGHT - sum(tail.dry_masses))
    # neutral buoyancy: the envelope displaces the dry weight plus the free-flood water
    assert model.params.density * model.volume == pytest.approx(VEHICLE_WEIGHT + sum(tail.water_masses), rel=1e-12)
    # trim: the vehicle's CG (tail straight) on O, the centre of buoyancy
    link_x = [model.bridge_x - x - c for x, c in zip(tail.joint_positions, tail.com_distances, strict=True)]
    first_moment = hull.mass * model.cg_x + sum(m * x for m, x in zip(tail.masses, link_x, strict=True))
    assert abs(first_moment) < 1e-12 * hull.mass
    # the section depth is continuous at joint 1 with the tail's first station, and at its maximum
    from biouuv.components.tail.hull import HullProfile

    profile = HullProfile(hull, tail)
    assert profile.depth(hull.bridge_position) == pytest.approx(tail.section_depths[0])
    assert profile.depth(hull.max_depth_position) == pytest.approx(19.54 * INCH)
    assert 0.4 < hull.width_ratio < 0.9  # a tuna's section: deeper than wide


def test_lateral_added_mass_is_the_strip_integral():
    """A_vv = ∫ ¼ρπs² over the hull: against an independent fine trapezoid sum of the profile."""
    from biouuv.components.tail.hull import HullProfile

    profile = HullProfile(DEFAULT_HULL, DEFAULT_TAIL)
    d = np.linspace(0.0, DEFAULT_HULL.bridge_position, 200001)
    s = profile.depth(d)
    ma = 0.25 * DEFAULT_HULL.density * math.pi * s**2
    assert HullModel().hull_added_mass[0] == pytest.approx(np.trapezoid(ma, d), rel=1e-8)


def test_surge_added_mass_of_a_sphere_and_a_slender_spheroid():
    """Lamb's k1 → ½ for a sphere (e → 0) and → 0 for a needle."""
    radius = 0.3
    volume = 4.0 / 3.0 * math.pi * radius**3
    assert spheroid_surge_coefficient(2.0 * radius * 1.0001, volume) == pytest.approx(0.5, abs=1e-3)
    assert spheroid_surge_coefficient(100.0, 1e-3) < 1e-3


def test_ittc_line_and_resistance_scale():
    assert ittc_friction(1e7) == pytest.approx(0.075 / 25.0)
    assert ittc_friction(1.0) == ittc_friction(1e5)  # the floor
    model = HullModel()
    assert model.resistance(-1.0) == pytest.approx(-model.resistance(1.0))
    reduced = HullModel(estimate_hull(HullParameters(drag_reduction=0.7)))
    assert reduced.resistance(2.0) == pytest.approx(0.3 * model.resistance(2.0))


def test_straight_line_deceleration_under_quadratic_drag_is_closed_form():
    """The hull alone coasting from u0: with C_F held (a viscosity that keeps Re below the line's floor, so the
    resistance is exactly k u²), M u̇ = −k u² gives u = u0 / (1 + k u0 t / M), x = (M/k) ln(1 + k u0 t / M)."""
    params = estimate_hull(HullParameters(viscosity=10.0))
    model = HullModel(params)
    k = model.resistance(1.0)
    mass = model.mass + model.surge_added_mass
    u0 = 2.0
    sol = _integrate(model, [0.0, 0.0, 0.3, mass * u0, 0.0, 0.0], 20.0)
    for t in (1.0, 5.0, 20.0):
        x, y, psi, px, py, pr = sol.sol(t)
        u = px / mass
        assert u == pytest.approx(u0 / (1.0 + k * u0 * t / mass), rel=1e-9)
        distance = math.hypot(x, y)
        assert distance == pytest.approx(mass / k * math.log1p(k * u0 * t / mass), rel=1e-9)
        assert psi == 0.3 and abs(py) < 1e-9 and abs(pr) < 1e-9  # no sway, no yaw: a straight line


def test_free_rigid_body_in_a_vacuum_moves_its_centre_of_gravity_in_a_straight_line():
    """Hydrodynamics off, hull alone, spinning and drifting: r stays constant and the CG (x_G ahead of O) moves
    at constant velocity, however O itself circles — the closed form of a free rigid body."""
    model = HullModel(hydrodynamics=False)
    nu0 = np.array([1.5, 0.2, 0.8])
    tail = TailCoupling()
    p0 = model.momentum(nu0, tail)
    sol = _integrate(model, [0.0, 0.0, 0.0, *p0], 10.0)
    xg = model.cg_x

    def cg(t):
        x, y, psi = sol.sol(t)[:3]
        return np.array([x + xg * math.cos(psi), y + xg * math.sin(psi)])

    v_cg = (cg(1e-4) - cg(0.0)) / 1e-4
    for t in (2.0, 5.0, 10.0):
        assert cg(t) == pytest.approx(cg(0.0) + v_cg * t, abs=1e-6)
        assert sol.sol(t)[2] == pytest.approx(nu0[2] * t, rel=1e-9)


def _random_state(seed: int):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=4) * 0.2
    z = np.concatenate(([rng.uniform(0.5, 2.5), rng.normal() * 0.1, rng.normal() * 0.3], rng.normal(size=4)))
    return q, z, rng.normal(size=4) * 50.0


def _coupling(model: FreeSwimmingModel, q, z) -> TailCoupling:
    if not model.hydrodynamics:
        c = chain_momenta(q, z[3:], model.tail)
        return TailCoupling(c.mass, tuple(c.first_moment), c.inertia, tuple(c.momentum), c.angular_momentum)
    base = model.hull.bridge_motion(z[:3], (0.0, 0.0, 0.0)).base
    return tail_coupling(q, z[3:], z[0], model.tail, model.hydro, base)


@pytest.mark.parametrize("hydrodynamics", [False, True])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_momentum_form_matches_kanes_equations_of_the_whole_vehicle(hydrodynamics, seed):
    """The hull FMU's physics (Kirchhoff in momentum form, the tail entering through its mass properties, momenta
    and the water's impulse) against an independent derivation: Kane's equations of hull + links + slender-body
    strips in one 7×7 system. Same momentum p = ∂T/∂ν, and dp/dt along Kane's solution (central differences)
    equals Kirchhoff's right-hand side."""
    model = FreeSwimmingModel(hydrodynamics=hydrodynamics)
    q, z, tau = _random_state(seed)
    zd = model.accelerations(q, z, tau)
    tail = _coupling(model, q, z)
    p = model.hull.momentum(z[:3], tail)
    assert p == pytest.approx(model.impulse_momentum(q, z), rel=1e-12, abs=1e-12)
    eps = 1e-6
    rate = (
        model.impulse_momentum(q + eps * z[3:], z + eps * zd) - model.impulse_momentum(q - eps * z[3:], z - eps * zd)
    ) / (2 * eps)
    kirchhoff = model.hull.momentum_rate(z[:3], p, model.hull.external_loads(z[:3], tail))
    assert kirchhoff == pytest.approx(rate, rel=1e-7, abs=1e-6 * np.max(np.abs(rate)))


@pytest.mark.parametrize("seed", [4, 5])
def test_the_partitioned_tail_equations_match_kanes(seed):
    """Given the hull's accelerations, the plant's moving-base equation (rigid: the base's rotation as an offset
    of q1, joint 1's acceleration as −m a on every link) plus the water's base-motion loads reproduce Kane's q̈ —
    but for the one term the tail's FMUs leave out, the rate of the speed in the slope term, −u̇ ∫ J m_a J'·q,
    which is added here (it is below 0.1 % of the joint loads at the vehicle's accelerations)."""
    model = FreeSwimmingModel()
    q, z, tau = _random_state(seed)
    zd = model.accelerations(q, z, tau)
    bridge = model.hull.bridge_motion(z[:3], zd[:3])
    tail = TailModel(model.tail)
    water = model.hydro.velocity_position_loads(q, z[3:], z[0]) + model.hydro.base_motion_loads(z[0], bridge.base)
    speed_rate = -zd[0] * (model._strip_a[:, 3:].T @ (model._strip_m * (model._strip_jp @ q)))
    tau_in = tau + water + speed_rate - tail.base_motion_torques(q, bridge.base.alpha, bridge.acceleration)
    qdd = tail.moving_base_acceleration(q, z[3:], tau_in, model.hydro.Lambda, bridge.base.rate)
    assert qdd == pytest.approx(zd[3:], rel=1e-10, abs=1e-9)


def test_base_motion_loads_match_a_direct_strip_integration():
    """Q = ∫ J f dx with f = −(∂t + U ∂x)(m_a w), w = J q̇ + U J' q + v + ω x, evaluated by brute force (fine
    trapezoid in x, central differences in t and x of m_a w along a motion with the given rates), against
    velocity_position_loads + base_motion_loads."""
    from biouuv.components.tail.lighthill import DiscreteLighthill, added_mass_per_length, deflection_basis

    p = DEFAULT_TAIL
    hydro = DiscreteLighthill(p)
    rng = np.random.default_rng(7)
    q, qd = rng.normal(size=4) * 0.1, rng.normal(size=4)
    qdd = np.zeros(4)
    base = BaseMotion(0.13, -0.4, 0.7, 1.1)
    U = 1.7
    x = np.linspace(0.0, p.length, 400001)[:-1]  # strips 0 ≤ x < L
    ma = added_mass_per_length(x, p)
    j, jp = deflection_basis(x, p)

    def momentum(dt):  # m_a w at t + dt (q, q̇ and the base's v, ω advanced by their rates)
        qq, qqd = q + dt * qd, qd + dt * qdd
        v, w_rate = base.velocity + dt * base.accel, base.rate + dt * base.alpha
        return ma * (j @ qqd + U * (jp @ qq) + v + w_rate * x)

    h = 1e-6
    dmdt = (momentum(h) - momentum(-h)) / (2 * h)
    mw = momentum(0.0)
    dmdx = np.gradient(mw, x)  # the corners at the joints are jumps of m_a w: the corner forces
    f = -(dmdt + U * dmdx)
    brute = np.trapezoid(j * f[:, None], x, axis=0)  # over 0 ≤ x < L: the flux at the TE is shed
    ours = hydro.velocity_position_loads(q, qd, U) + hydro.base_motion_loads(U, base)
    assert ours == pytest.approx(brute, rel=2e-3, abs=2e-3 * np.max(np.abs(ours)))
    assert hydro.base_motion_loads(U, NO_BASE_MOTION) == pytest.approx(np.zeros(4))
