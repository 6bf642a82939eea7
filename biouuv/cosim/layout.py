"""The stepping loop's data: one flat list of values, each FMU's slices of it, and its ports.

The loop state is a flat list ``values`` holding every signal a run needs — first the Float64 outputs that
are connected or recorded (so one finiteness test covers them all), then the connected Float64 inputs, then
the recorded signals that are neither (parameters, locals, unconnected inputs, outputs of other types: read
through their own getter at each recorded point). Connections of other types are :class:`SlowLink` objects.
Each FMU's outputs and connected inputs are contiguous, so a get or set of all of them is one
:class:`~biouuv.cosim.fmu.RealPort` call and one list slice: no per-step allocation or dictionary lookup.

:func:`lay_out` computes the slots from a bound system (plain data, no FMU needed); :func:`build_nodes`
gives each instance its :class:`Node` — ports, feeds and slices — once the instances exist.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from operator import itemgetter
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from biouuv.cosim.binding import BoundSystem
    from biouuv.cosim.fmu import FmuInstance, RealPort, VariableInfo
    from biouuv.cosim.graph import Connection


@dataclass
class InputFeed:
    """How one connected Real input is computed from ``values``: factor·values[source] + offset + bias,
    or a constant once a ``set`` event has overridden the connection."""

    source: int
    factor: float = 1.0
    offset: float = 0.0
    bias: float = 0.0
    override: float | None = None


@dataclass
class SlowLink:
    """A connection that is not Float64 (Float32, the integers, Enumeration, Boolean, String, Binary): the
    value is got and set through the variables' own getter and setter at every step. A Real (Float32) value
    is converted like an :class:`InputFeed` (factor, offset, an event's bias); a Boolean or integer one goes
    through its ``mapping`` table, if any (a value it does not list passes unchanged); ``override`` is a
    ``set`` event's constant."""

    source: Node
    source_var: VariableInfo
    target_var: VariableInfo
    factor: float = 1.0
    offset: float = 0.0
    bias: float = 0.0
    override: Any = None
    mapping: dict[Any, Any] = field(default_factory=dict)

    def value(self) -> Any:
        if self.override is not None:
            return self.override
        value = self.source.instance.get_value(self.source_var)
        if self.target_var.type == "Real":
            return value * self.factor + self.offset + self.bias
        if self.mapping:
            return self.mapping.get(value, value)
        return value


@dataclass
class Node:
    """One FMU instance in the loop: its ports and its slices of ``values``."""

    name: str
    instance: FmuInstance
    rate: int
    out_port: RealPort | None
    out_start: int
    out_stop: int
    out_names: list[str]
    in_port: RealPort | None
    in_start: int
    in_stop: int
    feeds: list[InputFeed]
    in_names: list[str] = field(default_factory=list)
    slow_inputs: list[SlowLink] = field(default_factory=list)
    feed: Callable[[list[float]], Sequence[float]] = field(default=lambda values: ())

    def rebuild_feed(self) -> None:
        """Specialise :attr:`feed` for the current feeds (called at set-up and after events)."""
        feeds = self.feeds
        if not feeds:
            self.feed = lambda values: ()
        elif all(f.factor == 1.0 and f.offset == 0.0 and f.bias == 0.0 and f.override is None for f in feeds):
            if len(feeds) == 1:
                s = feeds[0].source
                self.feed = lambda values: (values[s],)
            else:
                self.feed = itemgetter(*[f.source for f in feeds])  # type: ignore[assignment]
        else:
            terms = [(f.source, f.factor, f.offset + f.bias, f.override) for f in feeds]
            self.feed = lambda values: [c if c is not None else values[s] * k + o for s, k, o, c in terms]

    def set_inputs(self, values: list[float]) -> None:
        if self.in_port is not None:
            vals = self.feed(values)
            values[self.in_start : self.in_stop] = vals
            self.in_port.set(vals)
        for link in self.slow_inputs:
            self.instance.set_value(link.target_var, link.value())

    def get_outputs(self, values: list[float]) -> None:
        if self.out_port is not None:
            values[self.out_start : self.out_stop] = self.out_port.get()

    def slow_link(self, input_name: str) -> SlowLink | None:
        """The non-Float64 connection feeding ``input_name``, if there is one."""
        return next((link for link in self.slow_inputs if link.target_var.name == input_name), None)


def nonfinite_output(node: Node, values: list[float]) -> str | None:
    """Name of the first NaN/Inf output of ``node``, or None (sum is finite iff every term is)."""
    chunk = values[node.out_start : node.out_stop]
    total = sum(chunk)
    if total - total == 0.0:
        return None
    for name, value in zip(node.out_names, chunk, strict=True):
        if not math.isfinite(value):
            return f"{name} = {value}"
    return None  # overflow of a finite sum: not an error


class AllFinite:
    """True while the first ``n`` values are all finite (their sum is finite iff every term is)."""

    __slots__ = ("n", "values")

    def __init__(self, values: list[float], n: int):
        self.values = values
        self.n = n

    def __call__(self) -> bool:
        total = sum(self.values[: self.n])
        return total - total == 0.0


@dataclass
class Layout:
    """Where each signal lives in ``values`` (see the module docstring); plain data."""

    slots: dict[str, int]  # "instance.variable" → index
    initial: list[float]  # the values before initialisation (NaN where the FMU will say)
    n_outputs: int  # outputs occupy values[:n_outputs]
    outputs: dict[str, list[VariableInfo]]  # instance → its Real outputs in slots (contiguous)
    real_inputs: dict[str, list[Connection]]  # instance → its connected Real inputs (contiguous)
    other_inputs: dict[str, list[Connection]]  # instance → its connections that are not Float64 (get/set)
    record_slots: list[int]  # the recorded columns, in order
    #: recorded variables the ports do not read — outputs that are not Float64, parameters, locals,
    #: unconnected inputs: (column, slot, instance, variable), read through their own getter when recorded
    slow_records: list[tuple[int, int, str, VariableInfo]]


def lay_out(system: BoundSystem) -> Layout:
    """The slots of every signal the run of ``system`` needs."""
    descriptions = system.descriptions
    recorded = set(system.record)
    outputs: dict[str, list[VariableInfo]] = {name: [] for name in descriptions}
    for name, desc in descriptions.items():
        sources = {c.source.name for c in system.connections if c.source_instance == name}
        for var in desc.variables.values():
            if var.causality == "output" and var.is_fast and (var.name in sources or f"{name}.{var.name}" in recorded):
                outputs[name].append(var)
    slots: dict[str, int] = {}
    initial: list[float] = []
    for name in descriptions:
        for var in outputs[name]:
            slots[f"{name}.{var.name}"] = len(initial)
            initial.append(math.nan)
    n_outputs = len(initial)
    real_inputs: dict[str, list[Connection]] = {name: [] for name in descriptions}
    other_inputs: dict[str, list[Connection]] = {name: [] for name in descriptions}
    for conn in system.connections:
        fast = conn.target.is_fast and conn.source.is_fast
        (real_inputs if fast else other_inputs)[conn.target_instance].append(conn)
    for name in descriptions:
        for conn in real_inputs[name]:
            slots[f"{name}.{conn.target.name}"] = len(initial)
            initial.append(math.nan)
    slow_records = []
    for column, text in enumerate(system.record):  # what the ports do not read: read when recorded
        if text not in slots:
            instance, var = system.variable(text)
            slots[text] = len(initial)
            initial.append(math.nan)
            slow_records.append((column, slots[text], instance, var))
    return Layout(
        slots=slots,
        initial=initial,
        n_outputs=n_outputs,
        outputs=outputs,
        real_inputs=real_inputs,
        other_inputs=other_inputs,
        record_slots=[slots[text] for text in system.record],
        slow_records=slow_records,
    )


def build_nodes(system: BoundSystem, layout: Layout, instances: Mapping[str, Any]) -> dict[str, Node]:
    """Each instance's :class:`Node`: ports over its slots, feeds from its sources' slots."""
    slots = layout.slots
    nodes: dict[str, Node] = {}
    for name in system.components:
        inst = instances[name]
        outs = layout.outputs[name]
        ins = layout.real_inputs[name]
        o0 = slots[f"{name}.{outs[0].name}"] if outs else 0
        i0 = slots[f"{name}.{ins[0].target.name}"] if ins else 0
        node = Node(
            name=name,
            instance=inst,
            rate=system.plan.steps[name],
            out_port=inst.real_port([v.value_reference for v in outs], setter=False) if outs else None,
            out_start=o0,
            out_stop=o0 + len(outs),
            out_names=[v.name for v in outs],
            in_port=inst.real_port([c.target.value_reference for c in ins], setter=True) if ins else None,
            in_start=i0,
            in_stop=i0 + len(ins),
            feeds=[InputFeed(slots[f"{c.source_instance}.{c.source.name}"], c.factor, c.offset) for c in ins],
            in_names=[c.target.name for c in ins],
        )
        node.rebuild_feed()
        nodes[name] = node
    for name, conns in layout.other_inputs.items():
        for conn in conns:
            link = SlowLink(
                nodes[conn.source_instance],
                conn.source,
                conn.target,
                conn.factor,
                conn.offset,
                mapping=dict(conn.mapping),
            )
            nodes[name].slow_inputs.append(link)
    return nodes
