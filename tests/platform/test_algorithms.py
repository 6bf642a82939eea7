"""The coupling algorithms on synthetic FMUs with closed-form outputs (biouuv.cosim.algorithms): who sees which
value when under Gauss-Seidel and Jacobi, the multi-rate sample-and-hold, and real algebraic loops re-solved
(or, for jacobi-noniterative, not)."""

from __future__ import annotations

import numpy as np
import pytest
from synthetic import H, bound, clock, gain, gain_loop, run

from biouuv.cosim.algorithms import ALGORITHMS, algorithm_names, unknown_algorithm
from biouuv.cosim.recorder import read_results


def _chain(tmp_path, algorithm):
    """clock -> g1 (×2) -> g2 (×3), 1 s at 0.1 s."""
    parts = {"clock": clock("clock"), "g1": gain("g1", 2.0), "g2": gain("g2", 3.0)}
    text = f"""\
name: chain
experiment: {{stop: 1.0, step: {H}, algorithm: {algorithm}}}
components: {{clock: {{fmu: X}}, g1: {{fmu: X}}, g2: {{fmu: X}}}}
connections: [clock.y -> g1.u, g1.y -> g2.u]
"""
    system = bound(tmp_path, text, {n: d for n, (d, _) in parts.items()})
    result = run(system, {n: b for n, (_, b) in parts.items()}, tmp_path / algorithm)
    assert result.status == "ok", result.summary["error"]
    return read_results(tmp_path / algorithm / "results.csv")


def test_gauss_seidel_consumers_see_the_newest_values(tmp_path):
    r = _chain(tmp_path, "gauss-seidel")
    t = r["time"]
    np.testing.assert_allclose(r["g1.y"], 2 * t, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(r["g2.y"], 6 * t, rtol=1e-12, atol=1e-15)


def test_jacobi_consumers_see_the_values_at_the_start_of_the_step(tmp_path):
    """g1 steps with clock(t_n) and reports 2 t_n at t_n+1; g2 steps with that one step later: 6 t_n-1."""
    r = _chain(tmp_path, "jacobi")
    t = r["time"]
    previous = np.concatenate([[0.0], t[:-1]])
    before_previous = np.concatenate([[0.0, 0.0], t[:-2]])
    np.testing.assert_allclose(r["clock.y"], t, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(r["g1.y"], 2 * previous, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(r["g2.y"], 6 * before_previous, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_a_slow_component_is_sampled_and_held(tmp_path, algorithm):
    """clock steps every 2 base steps: it steps over [t, t + 2h] and its value of t + 2h is visible from then
    until its next communication point."""
    parts = {"clock": clock("clock"), "g": gain("g", 1.0)}
    text = f"""\
name: slow
experiment: {{stop: 1.0, step: {H}, algorithm: {algorithm}}}
components: {{clock: {{fmu: X, step: 0.2}}, g: {{fmu: X}}}}
connections: [clock.y -> g.u]
"""
    blocks = {n: b for n, (_, b) in parts.items()}
    run(bound(tmp_path, text, {n: d for n, (d, _) in parts.items()}), blocks, tmp_path / "out")
    r = read_results(tmp_path / "out" / "results.csv")
    held = 0.2 * np.floor(np.round(r["time"] / H) / 2)  # the last even communication point
    np.testing.assert_allclose(r["clock.y"], held, rtol=1e-12, atol=1e-15)
    assert [h for _, h in blocks["clock"].steps] == pytest.approx([0.2] * 5)
    assert [t for t, _ in blocks["clock"].steps] == pytest.approx([0.0, 0.2, 0.4, 0.6, 0.8])
    assert len(blocks["g"].steps) == 10


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_real_loops_are_solved_at_every_communication_point(tmp_path, algorithm):
    """The fixed point of a.y = 0.5·(0.5·a.y) + 1 is 4/3 (b.y = 2/3) from the switch on."""
    system, result = gain_loop(tmp_path, algorithm)
    assert result.status == "ok" and len(system.plan.loops) == 1
    r = read_results(tmp_path / algorithm / "results.csv")
    on = r["time"] >= 0.5 - 1e-9
    np.testing.assert_allclose(r["a.y"][on], 4 / 3, rtol=1e-10)
    np.testing.assert_allclose(r["b.y"][on], 2 / 3, rtol=1e-10)
    assert np.all(r["a.y"][~on] == 0.0)


def test_a_diverging_loop_stops_the_run_naming_its_variables(tmp_path):
    """Loop gain 4: no fixed point is reached; at initialisation (s = 1 from t = 0) that is exit 2."""
    _, result = gain_loop(tmp_path, "gauss-seidel", k_a=2.0, k_b=2.0, switch=0.0)
    assert result.exit_code == 2 and result.status == "error"
    assert "did not converge to 1e-12 in 100 iterations" in result.summary["error"]
    assert all(name in result.summary["error"] for name in ("a.u", "a.y", "b.u", "b.y"))


def test_the_registry_names_every_algorithm_once():
    assert algorithm_names()[0] == "gauss-seidel"
    assert set(algorithm_names()) == set(ALGORITHMS) >= {"gauss-seidel", "jacobi", "jacobi-noniterative"}
    assert all(cls.name == name and cls.summary for name, cls in ALGORITHMS.items())
    assert unknown_algorithm("jacobi") is None
    assert "did you mean 'jacobi'" in unknown_algorithm("jacoby")
