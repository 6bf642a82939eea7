"""The coupling plan (biouuv.cosim.graph, the algorithms' plan semantics) on synthetic model descriptions:
real vs false algebraic loops, the stepping order, which connections carry a one-step delay."""

from __future__ import annotations

import pytest
from synthetic import Description, bound, variable

from biouuv.cosim.graph import algebraic_loops, stepping_order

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
    assert plan.order == ["a", "b"]  # the cycle is broken at the first FMU of the scenario: a steps first
    assert plan.cycles_broken == [["b", "a"]]  # the cycle, as b -> a -> b
    assert "real algebraic loops (iterated to tolerance" in plan.describe(0.1)


def test_undeclared_dependencies_mean_every_input(tmp_path):
    """FMI 2.0: an output without ``dependencies`` depends on every input — a loop appears."""
    descriptions = _two_way(True, False)
    descriptions["b"] = Description.of(
        "b", variable("u", "input", 1, start=0.0), variable("y", "output", 2, depends=None)
    )
    plan = _system(tmp_path, descriptions, ["a.y -> b.u", "b.y -> a.u"]).plan
    assert len(plan.loops) == 1


def test_order_follows_feedthrough_and_ties_keep_the_scenario_order(tmp_path):
    descriptions = {
        n: Description.of(n, variable("u", "input", 1, start=0.0), variable("y", "output", 2, depends=("u",)))
        for n in ("c", "a", "b", "d")
    }
    plan = _system(tmp_path, descriptions, ["a.y -> b.u", "b.y -> c.u"], order=["c", "a", "b", "d"]).plan
    assert plan.order == ["a", "b", "c", "d"]  # a before b before c; d (free) keeps its place after them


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
    """a steps before b (scenario order, no feedthrough edge between them) and reads b.y from before b's step.
    b.y feeds through from b.w, which b's own state z feeds: that value is one step old — a delay. A source
    output without feedthrough read the same way (b.z -> b.w) is a state sample, not a delay."""
    descriptions = {
        "a": Description.of("a", variable("u", "input", 1, start=0.0), variable("y", "output", 2)),
        "b": Description.of(
            "b",
            variable("w", "input", 1, start=0.0),
            variable("y", "output", 2, depends=("w",)),
            variable("z", "output", 3),
        ),
    }
    plan = _system(tmp_path, descriptions, ["b.y -> a.u", "b.z -> b.w"]).plan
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
    assert stepping_order(["b", "a"], connections, {"a": {"u"}, "b": {"u"}}) == (["b", "a"], [["a", "b"]])
    assert stepping_order(["a", "b"], connections, {"a": set(), "b": {"u"}}) == (["a", "b"], [])
    loops = algebraic_loops(descriptions, connections)
    assert len(loops) == 1 and sorted(loops[0]) == ["a.u", "a.y", "b.u", "b.y"]
