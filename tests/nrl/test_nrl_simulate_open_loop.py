"""Open-loop runs of the NRL vehicle with the fin model (paper Fig. 6, 8, 10)."""

import dataclasses
import warnings

import numpy as np
import pytest

from biouuv.components.nrl.linearise import find_trim, hover_bias
from biouuv.components.nrl.parameters import FinFits, NRLParameters
from biouuv.components.nrl.reference import open_loop_speed

warnings.filterwarnings("ignore", module="control")
P = NRLParameters()


def test_speed_ratio_follows_the_quadratic_drag_law_without_vertical_imbalance():
    # W = B and no fin lift: level flight, thrust ×4 (0.06 → 0.24 N) must give exactly ×2 speed
    p = dataclasses.replace(P, net_weight=0.0, fins=FinFits(lift_mean=(0.0, 0.0)))
    r0, r1 = open_loop_speed(p, 0.0, t_final=60), open_loop_speed(p, 1.0, t_final=60)
    assert r1["u"] / r0["u"] == pytest.approx(2.0, rel=2e-3)
    u_drag = np.sqrt(0.06 / (0.5 * p.rho * p.hull.frontal_area * p.coefficients.drag_c))
    assert r0["u"] == pytest.approx(u_drag, rel=2e-3)


@pytest.mark.parametrize(("fin_x", "z_g"), [(0.03, 0.005), (0.0, 0.005), (0.03, 0.010)])
def test_rigid_vs_flexible_speed_ratio_and_trim_against_the_fin_position_and_cg(fin_x, z_g):
    """Evidence for the fin-position and CG decision (parameters.py, NRLParameters.fin_x and z_G).

    REFERENCE B5 as printed (fin roots x = +0.03 m, z_G = 5 mm): measured ratio 2.72 (outside the spec
    1.6-2.4; paper Fig. 6 ≈ 2) and level-flight trim at δ = 0.273, θ = 5.57°: the rigid-fin vehicle sinks
    and trims nose-up (fin lift ahead of the CB), so (W - B) sinθ and the α-drag eat a large part of its
    small thrust. The previous default, fins at the CB (x = 0, z_G = 5 mm): ratio 2.31, trim at the hover
    bias δ0 = 0.518, θ = 0 (but the 1 m step then saturates and the linearised model settles at 78 s:
    test_nrl_simulate_closed_loop.py). The default, B5's x = +0.03 m with z_G = 10 mm: the larger
    restoring moment halves the trim pitch (2.87°, δ = 0.342) and the ratio is 2.32 (inside).
    """
    p = dataclasses.replace(P, fin_x=fin_x, z_G=z_g)
    r0, r1 = open_loop_speed(p, 0.0), open_loop_speed(p, 1.0)
    ratio = r1["u"] / r0["u"]
    trim = find_trim(p)
    if (fin_x, z_g) == (0.03, 0.005):
        assert ratio == pytest.approx(2.72, abs=0.01) and ratio > 2.4
        assert trim["delta"] == pytest.approx(0.273, abs=0.002)
        assert np.degrees(trim["theta"]) == pytest.approx(5.57, abs=0.05)
    elif fin_x == 0.0:
        assert 1.6 <= ratio <= 2.4 and ratio == pytest.approx(2.31, abs=0.01)
        assert trim["delta"] == pytest.approx(hover_bias(p), abs=1e-9) and hover_bias(p) == pytest.approx(
            0.518, abs=1e-3
        )
        assert abs(trim["theta"]) < 1e-9
    else:
        assert (p.fin_x, p.z_G) == (P.fin_x, P.z_G)  # the default vehicle
        assert 1.6 <= ratio <= 2.4 and ratio == pytest.approx(2.32, abs=0.01)
        assert trim["delta"] == pytest.approx(0.342, abs=0.002)
        assert np.degrees(trim["theta"]) == pytest.approx(2.87, abs=0.05)
    # steady surge balance of the rigid-fin run (thrust = hull drag + (W - B) sinθ + ...): it sinks nose-up
    x = r0["run"]["x"][-1]
    assert abs(x[3] - r0["run"]["x"][-20, 3]) < 1e-4 and x[2] > 0
    # open loop is stable in heave and pitch: constant θ, w at the end of both runs
    for r in (r0, r1):
        tail = r["run"]["x"][-40:]
        assert np.ptp(tail[:, 2]) < 1e-4 and np.ptp(tail[:, 4]) < 1e-4


def test_speed_ratio_same_in_6dof_with_lateral_states_zero():
    r0, r1 = open_loop_speed(P, 0.0), open_loop_speed(P, 1.0)
    s0, s1 = open_loop_speed(P, 0.0, plant="6dof"), open_loop_speed(P, 1.0, plant="6dof")
    assert s1["u"] / s0["u"] == pytest.approx(r1["u"] / r0["u"], rel=1e-4)
    assert np.max(np.abs(s1["run"]["x"][:, [1, 3, 5, 7, 9, 11]])) < 1e-9
