"""Re-reading outputs after a set, by the FMI rules: FMI 3 Event Mode at events, and real algebraic loops
through FMUs that may not be re-read (iterated, stepped again from a saved state, or broken with a named
one-step delay).

The blocks here are *strict* (:class:`synthetic.Block` with ``strict=True``): like an FMI 2 co-simulation
FMU outside initialisation, or an FMI 3 FMU in Step Mode, they return the outputs of their last step
whatever was set since, and recompute them only in Event Mode. So a master that re-read them after a set
would get stale values, and the closed forms below would fail.
"""

from __future__ import annotations

import numpy as np
import pytest
from synthetic import Block, Description, H, bound, integrator, run, variable

from biouuv.cosim.recorder import read_results

THIRD_PARTY = "SomeTool 1.0"


def _strict_gain(name: str, k: float, **options) -> tuple[Description, Block]:
    """y = k·u, a third-party FMU that returns its last step's outputs (``options``: fmi_major,
    has_event_mode, can_get_set_state)."""
    desc = Description.of(
        name,
        variable("u", "input", 1, start=0.0),
        variable("y", "output", 2, depends=("u",)),
        generation_tool=THIRD_PARTY,
        **options,
    )
    return desc, Block(desc, lambda t, u, x: {"y": k * u["u"]}, strict=True)


# ---- FMI 3 Event Mode at events -----------------------------------------------------------------------------
EVENT_CHAIN = f"""\
name: event_chain
experiment: {{stop: 1.0, step: {H}}}
components: {{g: {{fmu: X}}, body: {{fmu: X}}}}
connections: [g.y -> body.u]
events: [{{time: 0.5, set: {{g.u: 1.0}}}}]
"""


@pytest.mark.parametrize("event_mode", [True, False], ids=["with-event-mode", "without"])
def test_an_fmi3_fmu_with_event_mode_is_refreshed_at_an_event_in_event_mode(tmp_path, event_mode):
    """body.x' = g.y = 2·g.u, with g.u set from 0 to 1 at t = 0.5 s (body steps first: no feedthrough edge
    orders the two, and it comes first by name). Refreshed in Event Mode, g.y = 2 from t = 0.5 s:
    body.x(1) = 2 · 0.5 = 1 exactly (Euler is exact for a constant rate). Without Event Mode g's Step Mode
    outputs change only through its next step, so body steps from 0.5 s with g.y = 0:
    body.x(1) = 2 · 0.4 = 0.8 — and ``--plan`` says which."""
    g = _strict_gain("g", 2.0, fmi_major=3, has_event_mode=event_mode)
    parts = {"body": integrator("body"), "g": g}
    system = bound(tmp_path, EVENT_CHAIN, {n: d for n, (d, _) in parts.items()})
    blocks = {n: b for n, (_, b) in parts.items()}
    assert system.plan.order == ["body", "g"]
    result = run(system, blocks, tmp_path / "out")
    assert result.status == "ok", result.summary.get("error")
    r = read_results(tmp_path / "out" / "results.csv")
    plan = system.plan.describe(H)
    if event_mode:
        assert system.components["g"].event_mode
        assert "g: outputs re-read at once — an FMI 3 FMU with Event Mode (hasEventMode)" in plan
        assert r["g.y"][5] == 2.0 and r["g.y"][4] == 0.0
        assert r["body.y"][-1] == pytest.approx(1.0, rel=1e-12)
        # after initialisation, then at the event: enter, update, back to Step Mode
        after_init = ["update_discrete_states", "enter_step_mode"]
        at_event = ["enter_event_mode", "update_discrete_states", "enter_step_mode"]
        assert blocks["g"].calls == after_init + at_event
    else:
        assert not system.components["g"].event_mode
        assert "g: sees the change through its next step — an FMI 3 FMU without Event Mode" in plan
        assert r["g.y"][5] == 0.0 and r["g.y"][6] == 2.0
        assert r["body.y"][-1] == pytest.approx(0.8, rel=1e-12)
        assert blocks["g"].calls == []


def test_event_mode_is_used_only_where_the_scenario_needs_it(tmp_path):
    """No event and no loop reaches g: it is instantiated without eventModeUsed, and ``--plan`` says so."""
    g = _strict_gain("g", 2.0, fmi_major=3, has_event_mode=True)
    parts = {"body": integrator("body"), "g": g}
    text = EVENT_CHAIN.replace("events: [{time: 0.5, set: {g.u: 1.0}}]", "events: [{time: 0.5, set: {body.u: 1.0}}]")
    text = text.replace("connections: [g.y -> body.u]", "connections: []")
    system = bound(tmp_path, text, {n: d for n, (d, _) in parts.items()})
    assert not system.components["g"].event_mode
    assert "not needed by this scenario, so not used" in system.plan.describe(H)


# ---- algebraic loops through FMUs that may not be re-read ----------------------------------------------------
LOOP = f"""\
name: loop
experiment: {{stop: 1.0, step: {H}, tolerance: 1.0e-12, max_iterations: 100}}
components: {{a: {{fmu: X}}, b: {{fmu: X}}}}
connections: [a.y -> b.u, b.y -> a.u]
"""


def _loop(tmp_path, **b_options):
    """a.y = 0.5·a.u + s(t) (ours, s = 1 from t = 0.5 s), b.y = 0.5·b.u (third party, strict)."""
    a_desc = Description.of("a", variable("u", "input", 1, start=0.0), variable("y", "output", 2, depends=("u",)))
    a = Block(a_desc, lambda t, u, x: {"y": 0.5 * u["u"] + (1.0 if t >= 0.5 - 1e-12 else 0.0)})
    b_desc, b = _strict_gain("b", 0.5, **b_options)
    system = bound(tmp_path, LOOP, {"a": a_desc, "b": b_desc})
    result = run(system, {"a": a, "b": b}, tmp_path / "out")
    return system, result, read_results(tmp_path / "out" / "results.csv"), b


def test_a_loop_through_an_fmu_that_can_save_its_state_repeats_its_step(tmp_path):
    """b may not be re-read but can get and set its state: its step to each point is taken again from the
    saved state with the loop's newest input until the loop converges — the fixed point a.y = 4/3,
    b.y = 2/3 from the switch on (a stale b, re-read without a step, would leave b.y at 0 there)."""
    system, result, r, b = _loop(tmp_path, can_get_set_state=True)
    assert result.status == "ok", result.summary.get("error")
    assert system.plan.loop_modes[0][0] == "restep" and system.plan.restep == ["b"]
    assert "repeating the step of b from its saved state" in system.plan.describe(H)
    on = r["time"] >= 0.5 - 1e-9
    np.testing.assert_allclose(r["a.y"][on], 4 / 3, rtol=1e-10)
    np.testing.assert_allclose(r["b.y"][on], 2 / 3, rtol=1e-10)
    assert np.all(r["a.y"][~on] == 0.0)
    assert [t for t, _ in b.steps] == pytest.approx([H * n for n in range(10)])  # each step kept once
    assert "set_state" in b.calls


def test_a_loop_through_an_fmu_that_cannot_save_its_state_carries_a_named_one_step_delay(tmp_path):
    """b can neither be re-read nor save its state: the loop is not iterated; b.y -> a.u (against the
    stepping order a, b) carries a one-step delay, named in ``--plan`` and warned about in the run. The run
    is then the recurrence a.y[n+1] = 0.5·b.y[n] + s(t_n+1), b.y[n+1] = 0.5·a.y[n+1]."""
    system, result, r, _ = _loop(tmp_path, can_get_set_state=False)
    assert result.status == "ok", result.summary.get("error")
    plan = system.plan.describe(H)
    assert "b.y -> a.u" in system.plan.delayed
    assert "b.y -> a.u: value at the start of the step: the source steps later  ONE-STEP DELAY" in plan
    assert "ONE-STEP DELAY on b.y -> a.u: not iterated, as b may not be re-read" in plan
    warning = next(w for w in result.summary["warnings"] if "is not iterated" in w)
    assert "broken with a one-step delay on b.y -> a.u" in warning and "canGetAndSetFMUstate" in warning
    a_y, b_y = [0.0], [0.0]
    for n in range(10):
        t = (n + 1) * H
        a_y.append(0.5 * b_y[-1] + (1.0 if t >= 0.5 - 1e-12 else 0.0))
        b_y.append(0.5 * a_y[-1])
    np.testing.assert_allclose(r["a.y"], a_y, rtol=1e-14)
    np.testing.assert_allclose(r["b.y"], b_y, rtol=1e-14)


def test_a_loop_through_an_fmi3_fmu_with_event_mode_is_iterated_in_event_mode(tmp_path):
    """b (FMI 3, Event Mode) is re-read in Event Mode at every communication point: the fixed point again,
    and each point's iteration is framed by fmi3EnterEventMode … fmi3EnterStepMode."""
    system, result, r, b = _loop(tmp_path, can_get_set_state=False, fmi_major=3, has_event_mode=True)
    assert result.status == "ok", result.summary.get("error")
    assert system.plan.loop_modes[0][0] == "iterate" and system.components["b"].event_mode
    on = r["time"] >= 0.5 - 1e-9
    np.testing.assert_allclose(r["a.y"][on], 4 / 3, rtol=1e-10)
    np.testing.assert_allclose(r["b.y"][on], 2 / 3, rtol=1e-10)
    assert b.calls.count("enter_event_mode") == 10 and b.calls.count("enter_step_mode") == 11


def test_a_multi_rate_fmu_repeats_its_step_only_where_its_step_ends(tmp_path):
    """b (restep, step 0.2 s) in the loop with a (every 0.1 s): at 0.5 s b is between its communication
    points, its output held (0 from 0.4 s), so a.y = 0.5·0 + 1 = 1; at 0.6 s b's step from 0.4 s is taken
    again with the loop's inputs until the fixed point 4/3, 2/3, which holds from then on."""
    a_desc = Description.of("a", variable("u", "input", 1, start=0.0), variable("y", "output", 2, depends=("u",)))
    a = Block(a_desc, lambda t, u, x: {"y": 0.5 * u["u"] + (1.0 if t >= 0.5 - 1e-12 else 0.0)})
    b_desc, b = _strict_gain("b", 0.5, can_get_set_state=True)
    text = LOOP.replace("b: {fmu: X}", "b: {fmu: X, step: 0.2}")
    system = bound(tmp_path, text, {"a": a_desc, "b": b_desc})
    result = run(system, {"a": a, "b": b}, tmp_path / "out")
    assert result.status == "ok", result.summary.get("error")
    r = read_results(tmp_path / "out" / "results.csv")
    np.testing.assert_array_equal(r["a.y"][:5], 0.0)
    assert r["a.y"][5] == 1.0 and r["b.y"][5] == 0.0
    np.testing.assert_allclose(r["a.y"][6:], 4 / 3, rtol=1e-10)
    np.testing.assert_allclose(r["b.y"][6:], 2 / 3, rtol=1e-10)
    assert [t for t, _ in b.steps] == pytest.approx([0.0, 0.2, 0.4, 0.6, 0.8])


class _Fmi3Stub:
    """The fmpy FMU3Slave calls FmuInstance makes around a step, recorded; doStep reports an event."""

    def __init__(self, updates: list[tuple[bool, bool]]):
        self.calls: list[str] = []
        self.updates = list(updates)  # (discreteStatesNeedUpdate, terminateSimulation) per call

    def doStep(self, t, h):  # fmpy FMU3Slave names
        self.calls.append("doStep")
        return True, False, False, t + h  # eventHandlingNeeded, terminate, earlyReturn, lastSuccessfulTime

    def enterEventMode(self):
        self.calls.append("enterEventMode")

    def updateDiscreteStates(self):
        self.calls.append("updateDiscreteStates")
        need, terminate = self.updates.pop(0)
        return need, terminate, False, False, False, 0.0

    def enterStepMode(self):
        self.calls.append("enterStepMode")


def _stub_instance(updates: list[tuple[bool, bool]], event_mode: bool):
    from types import SimpleNamespace

    from biouuv.cosim.fmu import FmuInstance

    inst = object.__new__(FmuInstance)
    inst.description = SimpleNamespace(fmi_major=3, has_event_mode=True)
    inst.name, inst.log, inst.log_total, inst.time = "x", [], 0, None
    inst.dead = inst.fatal = False
    inst.event_mode = event_mode
    inst._raw_do_step = None
    inst.fmu = _Fmi3Stub(updates)
    return inst


def test_a_step_that_needs_event_handling_is_followed_by_the_event_iteration():
    """fmi3DoStep with eventHandlingNeeded (eventModeUsed): fmi3EnterEventMode, fmi3UpdateDiscreteStates
    until discreteStatesNeedUpdate is false, fmi3EnterStepMode; a terminateSimulation there is the step's
    termination request. Without eventModeUsed the flag is ignored (the FMU handles its events itself)."""
    inst = _stub_instance([(True, False), (False, False)], event_mode=True)
    assert inst.do_step(0.0, 0.1) is None and inst.time == pytest.approx(0.1)
    assert inst.fmu.calls == [
        "doStep",
        "enterEventMode",
        "updateDiscreteStates",
        "updateDiscreteStates",
        "enterStepMode",
    ]
    inst = _stub_instance([(False, True)], event_mode=True)
    request = inst.do_step(0.0, 0.1)
    assert "asked to end the simulation: fmi3UpdateDiscreteStates returned terminateSimulation = true" in request
    assert inst.fmu.calls[-1] == "enterStepMode"
    inst = _stub_instance([], event_mode=False)
    assert inst.do_step(0.0, 0.1) is None and inst.fmu.calls == ["doStep"]
