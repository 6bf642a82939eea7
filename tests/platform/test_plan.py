"""The coupling plan (biouuv.cosim.graph, the algorithms' plan semantics) on synthetic model descriptions:
real vs false algebraic loops, the stepping order, which connections carry a one-step delay."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from synthetic import Block, Description, bound, run, variable

from biouuv.cosim.graph import algebraic_loops, stepping_order
from biouuv.cosim.recorder import read_results

HEADER = "name: plan\nexperiment: {stop: 1.0, step: 0.1, algorithm: ALGORITHM}\ncomponents:\n"


def _two_way(a_feeds_through: bool, b_feeds_through: bool) -> dict[str, Description]:
    """a.y -> b.u and b.y -> a.u; each output depends on its FMU's input or on none."""
    return {
        name: Description.of(
            name,
            variable("u", "input", 1, start=0.0),
            variable("y", "output", 2, depends=("u",) if feeds else ()),
        )
        for name, feeds in (("a", a_feeds_through), ("b", b_feeds_through))
    }


def _system(tmp_path, descriptions, connections, algorithm="gauss-seidel", order=None):
    comps = "".join(f"  {n}: {{fmu: X}}\n" for n in (order or descriptions))
    text = (
        HEADER.replace("ALGORITHM", algorithm) + comps + "connections:\n" + "".join(f"  - {c}\n" for c in connections)
    )
    return bound(tmp_path, text, descriptions)


def test_a_cycle_between_fmus_without_feedthrough_around_it_is_a_false_loop(tmp_path):
    plan = _system(tmp_path, _two_way(True, False), ["a.y -> b.u", "b.y -> a.u"]).plan
    assert plan.loops == []
    # b's output is a state: b steps first, a (feedthrough) sees b's newest value
    assert plan.order == ["b", "a"]
    assert plan.cycles_broken == []


def test_feedthrough_all_around_the_cycle_is_a_real_loop(tmp_path):
    plan = _system(tmp_path, _two_way(True, True), ["a.y -> b.u", "b.y -> a.u"]).plan
    assert len(plan.loops) == 1 and set(plan.loops[0]) == {"a.u", "a.y", "b.u", "b.y"}
    assert plan.order == ["a", "b"]  # feedthrough on both sides: the cycle is broken at the first by name
    assert plan.cycles_broken == [["a", "b"]]  # the cycle a -> b -> a, from where it is broken
    assert "FMU-level cycle a -> b broken at a" in plan.describe(0.1)
    reversed_listing = _system(tmp_path, _two_way(True, True), ["a.y -> b.u", "b.y -> a.u"], order=["b", "a"]).plan
    assert reversed_listing.order == plan.order and reversed_listing.cycles_broken == plan.cycles_broken
    assert "real algebraic loops (iterated to tolerance" in plan.describe(0.1)


def test_undeclared_dependencies_mean_every_input(tmp_path):
    """FMI 2.0: an output without ``dependencies`` depends on every input — a loop appears."""
    descriptions = _two_way(True, False)
    descriptions["b"] = Description.of(
        "b", variable("u", "input", 1, start=0.0), variable("y", "output", 2, depends=None)
    )
    plan = _system(tmp_path, descriptions, ["a.y -> b.u", "b.y -> a.u"]).plan
    assert len(plan.loops) == 1


def test_order_follows_feedthrough_and_ties_go_by_name(tmp_path):
    descriptions = {
        n: Description.of(n, variable("u", "input", 1, start=0.0), variable("y", "output", 2, depends=("u",)))
        for n in ("c", "a", "b", "d")
    }
    plan = _system(tmp_path, descriptions, ["a.y -> b.u", "b.y -> c.u"], order=["c", "a", "b", "d"]).plan
    assert plan.order == ["a", "b", "c", "d"]  # a before b before c; d (free) by name, whatever the listing


@pytest.mark.parametrize(
    ("algorithm", "delayed"),
    [
        ("gauss-seidel", []),  # the source steps first: the newest value, no delay anywhere
        ("jacobi", ["g1.y -> g2.u"]),  # g1.y feeds through: its consumer sees it one step late
        ("jacobi-noniterative", ["g1.y -> g2.u"]),
    ],
)
def test_which_connections_are_one_step_late(tmp_path, algorithm, delayed):
    descriptions = {
        "src": Description.of("src", variable("y", "output", 1)),
        **{
            n: Description.of(n, variable("u", "input", 1, start=0.0), variable("y", "output", 2, depends=("u",)))
            for n in ("g1", "g2")
        },
    }
    plan = _system(tmp_path, descriptions, ["src.y -> g1.u", "g1.y -> g2.u"], algorithm).plan
    assert plan.delayed == delayed
    text = plan.describe(0.1)
    assert text.count("ONE-STEP DELAY") == len(delayed)
    if algorithm == "gauss-seidel":
        assert plan.order == ["src", "g1", "g2"]
        assert "newest value: the source steps first" in plan.timing["src.y -> g1.u"]


def test_gauss_seidel_source_after_its_target_is_late_when_it_feeds_through_from_a_later_fmu(tmp_path):
    """a steps before b (a.y feeds b.v, which b.y depends on) and reads b.y from before b's step. b.y feeds
    through from b.w, which b's own state z feeds: that value is one step old — a delay. A source output
    without feedthrough read the same way (b.z -> b.w) is a state sample, not a delay."""
    descriptions = {
        "a": Description.of("a", variable("u", "input", 1, start=0.0), variable("y", "output", 2)),
        "b": Description.of(
            "b",
            variable("w", "input", 1, start=0.0),
            variable("v", "input", 4, start=0.0),
            variable("y", "output", 2, depends=("w", "v")),
            variable("z", "output", 3),
        ),
    }
    plan = _system(tmp_path, descriptions, ["b.y -> a.u", "b.z -> b.w", "a.y -> b.v"], order=["b", "a"]).plan
    assert plan.order == ["a", "b"] and plan.loops == []
    assert plan.timing["b.y -> a.u"] == "value at the start of the step: the source steps later"
    assert plan.delayed == ["b.y -> a.u"]


def test_stepping_order_and_loops_as_functions():
    """The graph functions on their own: Tarjan's components, the FMU-level order."""
    descriptions = _two_way(True, True)
    from types import SimpleNamespace

    conn = lambda s, t: SimpleNamespace(  # noqa: E731
        source_instance=s,
        target_instance=t,
        source=descriptions[s].variables["y"],
        target=descriptions[t].variables["u"],
    )
    connections = [conn("a", "b"), conn("b", "a")]
    assert stepping_order(["b", "a"], connections, {"a": {"u"}, "b": {"u"}}) == (["a", "b"], [["a", "b"]])
    assert stepping_order(["a", "b"], connections, {"a": set(), "b": {"u"}}) == (["a", "b"], [])
    loops = algebraic_loops(descriptions, connections)
    assert len(loops) == 1 and sorted(loops[0]) == ["a.u", "a.y", "b.u", "b.y"]


def _false_cycle_parts():
    """plant (x' = F by explicit Euler; y = x a state, a = F with feedthrough), ctrl (ours: u = 2·(r − y)),
    gain (third party, strict: y = u, its outputs those of its last step): an FMU-level cycle
    plant -> ctrl -> gain -> plant that is no algebraic loop (plant.y does not depend on plant.F)."""
    plant = Description.of(
        "plant",
        variable("F", "input", 1, start=0.0),
        variable("y", "output", 2),
        variable("a", "output", 3, depends=("F",)),
    )
    ctrl = Description.of(
        "ctrl",
        variable("y", "input", 1, start=0.0),
        variable("r", "input", 2, start=0.0),
        variable("u", "output", 3, depends=("y", "r")),
    )
    gain = Description.of(
        "gain",
        variable("u", "input", 1, start=0.0),
        variable("y", "output", 2, depends=("u",)),
        generation_tool="SomeTool 1.0",
    )
    return {
        "plant": (plant, lambda: Block(plant, lambda t, u, x: {"y": x, "a": u["F"]}, advance=_euler)),
        "ctrl": (ctrl, lambda: Block(ctrl, lambda t, u, x: {"u": 2.0 * (u["r"] - u["y"])})),
        "gain": (gain, lambda: Block(gain, lambda t, u, x: {"y": u["u"]}, strict=True)),
    }


def _euler(t, h, u, x):
    return x + h * u["F"]


@pytest.mark.parametrize("listing", list(itertools.permutations(["plant", "ctrl", "gain"])), ids="-".join)
def test_the_listing_order_never_changes_the_stepping_order_or_the_result(tmp_path, listing):
    """Every order of the three components in the file gives the same plan — the cycle broken at plant,
    whose output to the cycle is a state — and the same results, to the bit. (Before, the cycle was
    broken at the first FMU listed, and the third-party gain, not re-read at the event, made the results
    depend on the listing.) The results are also checked against the recurrence of that order:
    y[n+1] = y[n] + h·g[n], g[n+1] = u[n+1] = 2·(r − y[n+1])."""
    parts = _false_cycle_parts()
    comps = "".join(f"  {n}: {{fmu: X}}\n" for n in listing)
    text = (
        "name: perm\nexperiment: {stop: 1.0, step: 0.1}\ncomponents:\n" + comps + "connections: [plant.y -> ctrl.y,"
        " ctrl.u -> gain.u, gain.y -> plant.F]\nrecord: [plant.y, ctrl.u, gain.y]\n"
        "events: [{time: 0.5, set: {ctrl.r: 1.0}}]\n"
    )
    system = bound(tmp_path, text, {n: d for n, (d, _) in parts.items()})
    assert system.plan.order == ["plant", "ctrl", "gain"]
    assert system.plan.cycles_broken == [["plant", "ctrl", "gain"]]
    run(system, {n: make() for n, (_, make) in parts.items()}, tmp_path / "out")
    r = read_results(tmp_path / "out" / "results.csv")
    y, u, g = [0.0], [0.0], [0.0]
    for n in range(10):
        r_n = 1.0 if n >= 5 else 0.0
        y.append(y[-1] + 0.1 * g[-1])
        u.append(2.0 * (r_n - y[-1]))
        g.append(u[-1])
        if n == 4:  # the event at 0.5 s refreshes ctrl (ours) at once; gain (third party) sees it next step
            u[-1] = 2.0 * (1.0 - y[-1])
    np.testing.assert_array_equal(r["plant.y"], y)
    np.testing.assert_array_equal(r["ctrl.u"], u)
    np.testing.assert_array_equal(r["gain.y"], g)
