"""Open-loop runs of the NRL vehicle with the fin model (paper Fig. 6): the rigid/flexible speed ratio."""

import warnings

import numpy as np
import pytest

from biouuv.components.nrl.identification import glide_stability
from biouuv.components.nrl.parameters import parameter_set, with_values
from biouuv.components.nrl.reference import open_loop_speed

warnings.filterwarnings("ignore", module="control")
P = parameter_set("identified")


@pytest.mark.parametrize("name", ["estimated", "identified"])
def test_speed_ratio_follows_the_quadratic_drag_law_without_vertical_imbalance(name):
    """No fin lift: the budget's rule then makes W = B and the lead balances the vehicle level, so it flies level
    and thrust ×4 (0.06 → 0.24 N, times k_T) must give exactly ×2 speed, at u = √(T / (½ ρ A_F c))."""
    p = with_values(parameter_set(name), {"fins.lift_mean": (0.0, 0.0)})
    assert abs(p.net_weight) < 1e-12
    r0, r1 = open_loop_speed(p, 0.0, t_final=60), open_loop_speed(p, 1.0, t_final=60)
    assert r1["u"] / r0["u"] == pytest.approx(2.0, rel=2e-3)
    thrust = 0.06 * p.fins.thrust_scale
    u_drag = np.sqrt(thrust / (0.5 * p.rho * p.hull.frontal_area * p.coefficients.drag_c))
    assert r0["u"] == pytest.approx(u_drag, rel=2e-3)


def test_open_loop_settles_in_the_steady_glide_the_linear_analysis_finds():
    """Paper section 6.2: stable in heave and pitch without control. The 60 s runs from rest at δ = 0 and 1 end in
    the steady glide that glide_stability solves for (an independent route: the equilibrium equations), and that
    glide's modes all decay."""
    for delta in (0.0, 1.0):
        run = open_loop_speed(P, delta)["run"]
        x = run["x"][-1]
        g = glide_stability(P, delta, (x[2], x[3], x[4]))
        assert g["exists"] and g["slowest"] < 0.0
        assert x[2] == pytest.approx(g["theta"], abs=2e-3) and x[3] == pytest.approx(g["u"], rel=2e-3)
        tail = run["x"][-40:]
        assert np.ptp(tail[:, 2]) < 1e-3 and np.ptp(tail[:, 3]) < 1e-3


def test_speed_ratio_of_the_identified_vehicle():
    """The rigid (δ = 0) sinks nose-down, the flexible (δ = 1) climbs nose-up; both glides cost speed against the
    level-flight √4 = 2 of the test above. The ratio is whatever the physics gives (the paper's Fig. 6: about 2):
    regression guard on 1.57 (next to the quadratic-drag and the glide-equilibrium checks above); the dive-plane
    and 6-DOF models agree, and symmetric flapping leaves the lateral states at zero (a real symmetry check)."""
    r0, r1 = open_loop_speed(P, 0.0), open_loop_speed(P, 1.0)
    ratio = r1["u"] / r0["u"]
    assert 1.0 < ratio < 2.0
    assert ratio == pytest.approx(1.57, abs=0.01)
    s0, s1 = open_loop_speed(P, 0.0, plant="6dof"), open_loop_speed(P, 1.0, plant="6dof")
    assert s1["u"] / s0["u"] == pytest.approx(ratio, rel=1e-4)
    assert np.max(np.abs(s1["run"]["x"][:, [1, 3, 5, 7, 9, 11]])) < 1e-9
