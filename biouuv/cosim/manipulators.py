"""Manipulators: what changes a run's values at its communication points — the scenario's timed events.

Like an observer (:mod:`biouuv.cosim.observers`), a manipulator is called only at the communication points
it asks for (its ``at_point`` returns the next step index due), before the observers, so what it changes at
t is recorded at t.

:class:`EventManipulator` applies the scenario's ``set`` and ``bias`` events at the first communication point
at or after their time. On a connected Real input an event overrides the connection (``set``: a constant
from then on) or adds to it (``bias``); on anything else (an unconnected input, a tunable parameter) it sets
the variable. Then it refreshes the touched FMUs, in the plan's order: inputs set, outputs read, so the new
values are in effect from t on — recorded at t and seen by every FMU stepping from t — and so do the FMUs
behind them through feedthrough, as far as their outputs may be re-read (``_refresh``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from biouuv.cosim.observers import NEVER, Scheduled

if TYPE_CHECKING:
    from biouuv.cosim.binding import BoundEvent, BoundSystem
    from biouuv.cosim.layout import Node


class Manipulator(Scheduled):
    """Changes values of the run (inputs, parameters) at the communication points it is due."""

    due = NEVER


class EventManipulator(Manipulator):
    """The scenario's timed events (see the module docstring); ``applied`` lists each application (the
    summary's ``events``)."""

    def __init__(
        self, system: BoundSystem, nodes: dict[str, Node], values: list[float], slots: dict[str, int], applied: list
    ):
        self.system = system
        self.nodes = nodes
        self.values = values
        self.slots = slots
        self.applied = applied
        self.pending: list[BoundEvent] = list(system.events)  # in time order
        self.order, self.downstream = refresh_graph(system, nodes)
        self.rereadable = {name: comp.refresh_outputs for name, comp in system.components.items()}
        #: FMI 3 FMUs refreshed in Event Mode
        self.event_mode = {name for name, comp in system.components.items() if comp.event_mode}
        #: instances feeding a connection that is not Float64 (its change cannot be seen in ``values``)
        self.slow_sources = {link.source.name for node in nodes.values() for link in node.slow_inputs}
        self.current: dict[tuple[str, str], Any] = {}  # values set on variables without a connection
        exp = system.experiment
        self._start, self._h = exp.start, exp.step
        self.due = self._due_step(self.pending[0].time) if self.pending else NEVER

    def _due_step(self, time: float) -> int:
        return first_point_reached(time, self._start, self._h)

    def at_point(self, steps: int, t: float) -> int:
        touched: set[str] = set()
        pending = self.pending
        while pending and reached(pending[0].time, self._start, steps, self._h):
            touched |= self._apply(pending.pop(0), t)
        self._refresh(touched)
        return self._due_step(pending[0].time) if pending else NEVER

    def _refresh(self, dirty: set[str]) -> None:
        """Refresh the changed FMUs and, through feedthrough, every FMU behind them whose outputs may be
        re-read (:func:`biouuv.cosim.binding.rereadable`): inputs set, outputs read, in the feedthrough
        graph's order, again while anything changes (a false FMU-level cycle; at most one pass per FMU), so
        the result does not depend on the order of the components. An FMI 3 FMU with Event Mode is refreshed
        in Event Mode: entered before its first set, its discrete states updated once nothing else changes
        (outputs read again, and what changed passed on), then back to Step Mode. An FMU that may not be
        re-read sees the change through its next step."""
        entered: list[Node] = []
        try:
            for _ in range(2 * len(self.order) + 2):
                if not dirty:
                    dirty = self._update_discrete_states(entered)
                    if not dirty:
                        return
                dirty = self._pass(dirty, entered)
            self._update_discrete_states(entered)  # a loop through feedthrough: what it reached stands
        finally:
            for node in entered:
                node.instance.enter_step_mode()

    def _pass(self, dirty: set[str], entered: list[Node]) -> set[str]:
        """One refresh pass in the feedthrough order; returns the instances behind those that changed."""
        values = self.values
        changed: set[str] = set()
        for node in self.order:
            if node.name not in dirty or not self.rereadable[node.name]:
                continue
            dirty.discard(node.name)
            if node.name in self.event_mode and node not in entered:
                node.instance.enter_event_mode()
                entered.append(node)
            before = values[node.out_start : node.out_stop]
            node.set_inputs(values)
            node.get_outputs(values)
            if values[node.out_start : node.out_stop] != before or node.name in self.slow_sources:
                changed |= self.downstream[node.name]
        return changed

    def _update_discrete_states(self, entered: list[Node]) -> set[str]:
        """fmi3UpdateDiscreteStates on the FMUs in Event Mode (each until it needs no more); returns the
        instances behind those whose outputs changed."""
        values = self.values
        changed: set[str] = set()
        for node in entered:
            before = values[node.out_start : node.out_stop]
            node.instance.update_discrete_states()
            node.get_outputs(values)
            if values[node.out_start : node.out_stop] != before or node.name in self.slow_sources:
                changed |= self.downstream[node.name]
        return changed

    def _apply(self, event: BoundEvent, t: float) -> set[str]:
        """Apply ``event`` at communication point ``t``; returns the instances it touched."""
        for target in event.targets:
            ref, var, value = target.ref, target.variable, target.value
            node = self.nodes[ref.instance]
            link = node.slow_link(var.name)
            if var.name in node.in_names:  # a connected Float64 input: override or bias the connection
                feed = node.feeds[node.in_names.index(var.name)]
                if event.action == "set":
                    feed.override = float(value)
                else:
                    feed.bias += float(value)
                node.rebuild_feed()
            elif link is not None:  # a connected input of another type: the same, through its own setter
                if event.action == "set":
                    link.override = value
                else:
                    link.bias += float(value)
            else:
                key = (ref.instance, var.name)
                current = self.current.get(key, self.system.initial_value(ref.instance, var))
                new = value if event.action == "set" else float(current) + float(value)
                node.instance.set_value(var, new)
                self.current[key] = new
                slot = self.slots.get(str(ref))
                if slot is not None and isinstance(new, (int, float)):
                    self.values[slot] = float(new)
            self.applied.append(
                {"time": t, "scheduled": event.time, "action": event.action, "target": str(ref), "value": value}
            )
        return {target.ref.instance for target in event.targets}


def refresh_graph(system: BoundSystem, nodes: dict[str, Node]) -> tuple[list[Node], dict[str, set[str]]]:
    """The nodes in the order of the feedthrough graph (:func:`biouuv.cosim.graph.stepping_order`: whatever
    the algorithm's stepping order), and for each instance the instances with an output that depends on an
    input it feeds."""
    from biouuv.cosim.graph import feedthrough_inputs, stepping_order

    feedthrough = {name: feedthrough_inputs(desc) for name, desc in system.descriptions.items()}
    order, _ = stepping_order(list(system.components), system.connections, feedthrough)
    downstream: dict[str, set[str]] = {name: set() for name in system.components}
    for conn in system.connections:
        inputs = feedthrough[conn.target_instance]
        if inputs is None or conn.target.name in inputs:
            downstream[conn.source_instance].add(conn.target_instance)
    return [nodes[name] for name in order], downstream


def reached(time: float, start: float, steps: int, h: float) -> bool:
    """The communication point after ``steps`` base steps is at or after ``time`` (to a billionth of a step)."""
    return time <= start + steps * h + 1e-9 * h


def first_point_reached(time: float, start: float, h: float) -> int:
    """The first step index whose communication point is at or after ``time`` (:func:`reached`)."""
    k = max(0, int((time - start) / h))
    while k > 0 and reached(time, start, k - 1, h):
        k -= 1
    while not reached(time, start, k, h):
        k += 1
    return k
