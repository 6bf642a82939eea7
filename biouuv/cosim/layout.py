"""The stepping loop's data: one flat buffer of values, each FMU's slices of it, and its ports.

The loop state is a flat buffer ``values`` (a ctypes array of doubles, :func:`new_values`) holding every
signal a run needs — first the Float64 outputs that are connected or recorded (so one finiteness test
covers them all), then the connected Float64 inputs, then the recorded signals that are neither
(parameters, locals, unconnected inputs, outputs of other types: read through their own getters at each
recorded point, grouped by instance and type). Connections of other types are :class:`SlowLink` objects.
Each FMU's outputs and connected inputs are contiguous, and its Float64 ports
(:class:`~biouuv.cosim.fmu.ValuePort`) are bound to those slices (:meth:`Node.bind`): a get of all of an
FMU's outputs is one C call writing straight into the buffer, a set of all its inputs one gather inside the
buffer (identity connections copied, only the others converted) and one C call reading from it — no
per-step allocation, dictionary lookup or per-variable Python. The other types go through one port per FMU,
type and direction too.

:func:`lay_out` computes the slots from a bound system (plain data, no FMU needed); :func:`build_nodes`
gives each instance its :class:`Node` — ports, feeds and slices — once the instances exist.
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from operator import itemgetter
from typing import TYPE_CHECKING, Any

from biouuv.cosim.fmu import FmuInstance, ValuePort, coerce_value

if TYPE_CHECKING:
    from biouuv.cosim.binding import BoundSystem
    from biouuv.cosim.fmu import RealPort, VariableInfo
    from biouuv.cosim.graph import Connection

#: the loop's buffer: a ctypes array of doubles (indexable and sliceable like a list of floats)
Values = Any


def new_values(initial: Sequence[float]) -> Values:
    """The loop's buffer holding ``initial``: ports bind to its slices, numpy can view it without a copy."""
    return (ctypes.c_double * len(initial))(*initial)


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
    """A connection that is not Float64 (Float32, the integers, Enumeration, Boolean, String, Binary). The
    source's value is read with its FMU's other outputs of that type, in one call when its outputs are read
    (:attr:`cache`, :attr:`index`: where), and set with the target's other inputs of that type in one call.
    A Real (Float32) value is converted like an :class:`InputFeed` (factor, offset, an event's bias); a
    Boolean or integer one goes through its ``mapping`` table, if any (a value it does not list passes
    unchanged); ``override`` is a ``set`` event's constant."""

    source: Node
    source_var: VariableInfo
    target_var: VariableInfo
    factor: float = 1.0
    offset: float = 0.0
    bias: float = 0.0
    override: Any = None
    mapping: dict[Any, Any] = field(default_factory=dict)
    cache: list[Any] | None = None  # the source's values of this type as last read (None: read it now)
    index: int = 0

    def value(self) -> Any:
        if self.override is not None:
            return self.override
        cache = self.cache
        value = cache[self.index] if cache is not None else self.source.instance.get_value(self.source_var)
        if self.target_var.type == "Real":
            if self.factor == 1.0 and self.offset == 0.0 and self.bias == 0.0:
                return value  # an identity connection is a copy, as for Float64
            return value * self.factor + self.offset + self.bias
        if self.source_var.type == "Boolean":
            value = bool(value)  # an FMI 2 Boolean port reads C ints
        if self.mapping:
            return self.mapping.get(value, value)
        return value


def _is_identity(feed: InputFeed) -> bool:
    return feed.override is None and feed.factor == 1.0 and feed.offset == 0.0 and feed.bias == 0.0


@dataclass
class Node:
    """One FMU instance in the loop: its ports and its slices of ``values``.

    :meth:`set_inputs` and :meth:`get_outputs` work with any ports (a proxy's, a test's); once
    :meth:`bind` has bound plain :class:`~biouuv.cosim.fmu.ValuePort` objects to the loop's buffer, both are
    replaced by closures specialised for this node's feeds (again after an event changes a feed,
    :meth:`rebuild_feed`), which then read and write that buffer whatever ``values`` they are given."""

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
    feed: Callable[[Values], Sequence[float]] = field(default=lambda values: ())
    #: the non-Float64 connections into this node, one setter (a port, or per variable) per target type
    slow_setters: list[tuple[Callable[[list[Any]], None], list[SlowLink]]] = field(default_factory=list)
    #: what this node's non-Float64 connected outputs are read with (one per type) and the list they fill
    slow_getters: list[tuple[Callable[[], list[Any]], list[Any]]] = field(default_factory=list)
    buffer: Values | None = None  # the loop's buffer the ports are bound to (None: not bound)
    #: called after every :meth:`rebuild_feed` (an algorithm that specialised its step for the feeds, such as
    #: Gauss-Seidel's C chain, biouuv/cosim/chain.py, drops that specialisation)
    on_change: list[Callable[[], None]] = field(default_factory=list)

    def advance(self, t: float, h: float, values: Values) -> str | None:
        """Set the inputs, step from ``t`` over ``h``, read the outputs (a Gauss-Seidel step of this node);
        returns the step's termination request, if any. A bound node of a plain instance does it in one
        closure that calls the C functions itself (:meth:`bind`)."""
        self.set_inputs(values)
        said = self.instance.do_step(t, h)
        self.get_outputs(values)
        return said

    def rebuild_feed(self) -> None:
        """Specialise :attr:`feed` (and a bound node's :meth:`set_inputs`) for the current feeds (called at
        set-up and after events). An identity connection (factor 1, offset 0, no bias) is a copy; only the
        others are converted, factor·x + (offset + bias)."""
        feeds = self.feeds
        if not feeds:
            self.feed = lambda values: ()
        elif all(_is_identity(f) for f in feeds):
            if len(feeds) == 1:
                s = feeds[0].source
                self.feed = lambda values: (values[s],)
            else:
                self.feed = itemgetter(*[f.source for f in feeds])  # type: ignore[assignment]
        else:
            terms = [(f.source, f.factor, f.offset + f.bias, f.override, _is_identity(f)) for f in feeds]
            self.feed = lambda values: [
                c if c is not None else (values[s] if same else values[s] * k + o) for s, k, o, c, same in terms
            ]
        if self.buffer is not None:
            self.set_inputs = self._bound_set_inputs()  # type: ignore[method-assign]
            stepped = self._bound_advance()
            if stepped is not None:
                self.advance = stepped  # type: ignore[method-assign]
            else:  # a wrapped instance: the generic advance, through its do_step
                vars(self).pop("advance", None)
        for changed in self.on_change:
            changed()

    def wrap_instance(self, wrapper: Callable[[Any], Any]) -> None:
        """Step through ``wrapper(instance)`` from now on — an instance whose do_step does more than the C
        call, such as :class:`~biouuv.cosim.algorithms.base.Restepping`, which saves the state before each
        step. The ports stay (they reach the same FMU); a bound node's :meth:`advance`, which would call the
        C doStep itself and bypass the wrapper, goes back to the wrapper's do_step."""
        self.instance = wrapper(self.instance)
        self.rebuild_feed()

    def set_inputs(self, values: Values) -> None:
        if self.in_port is not None:
            vals = self.feed(values)
            values[self.in_start : self.in_stop] = vals
            self.in_port.set(vals)
        if self.slow_inputs:
            self._set_slow_inputs()

    def get_outputs(self, values: Values) -> None:
        if self.out_port is not None:
            values[self.out_start : self.out_stop] = self.out_port.get()
        if self.slow_getters:
            self._get_slow_outputs()

    def _set_slow_inputs(self) -> None:
        for setter, links in self.slow_setters:
            setter([link.value() for link in links])

    def _get_slow_outputs(self) -> None:
        for getter, cache in self.slow_getters:
            cache[:] = getter()

    # ---- bound to the loop's buffer ----------------------------------------------------------------------
    def bind(self, buffer: Values) -> None:
        """Bind plain Float64 ports to their slices of ``buffer`` and specialise :meth:`set_inputs` and
        :meth:`get_outputs` (see the class docstring); ports of another kind (a proxy's, a watched
        instance's, a test's) stay as they are, and so does the node."""
        ports = [p for p in (self.out_port, self.in_port) if p is not None]
        if not all(type(p) is ValuePort for p in ports):
            return
        if self.out_port is not None:
            self.out_port.bind(buffer, self.out_start)
        if self.in_port is not None:
            self.in_port.bind(buffer, self.in_start)
        self.buffer = buffer
        self.get_outputs = self._bound_get_outputs()  # type: ignore[method-assign]
        self.rebuild_feed()

    def _bound_advance(self) -> Callable[[float, float, Values], str | None] | None:
        """:meth:`advance` in one frame for a plain :class:`~biouuv.cosim.fmu.FmuInstance` (None for a
        wrapped one: its do_step does more than the C call): the identity gathers and the Float64 calls
        inline, the other cases through :meth:`set_inputs`/:meth:`get_outputs`, and the instance's own
        status handling (:meth:`~biouuv.cosim.fmu.FmuInstance.step_ended`) whenever a step does not simply
        succeed."""
        inst = self.instance
        parts = inst.raw_step() if type(inst) is FmuInstance else None
        if parts is None:
            return None
        major, raw, component, refs, flags = parts
        fmi3 = major == 3
        r0, r1, r2, r3 = refs if fmi3 else (None,) * 4
        event, terminate, early = (flags[0], flags[1], flags[2]) if fmi3 else (None, None, None)
        buf = self.buffer
        feeds = self.feeds
        simple_in = not self.slow_inputs and all(_is_identity(f) for f in feeds)
        # inputs: one copied (copy_to/copy_from), several copied (gather), or the specialised set_inputs
        copy_to, copy_from = (self.in_start, feeds[0].source) if simple_in and len(feeds) == 1 else (-1, -1)
        gather = itemgetter(*[f.source for f in feeds]) if simple_in and len(feeds) > 1 else None
        i0, i1 = self.in_start, self.in_stop
        in_call = self.in_port.call if simple_in and self.in_port is not None else None
        in_error = self.in_port.error if self.in_port is not None else None
        set_inputs = self.set_inputs if not simple_in else None
        out_call = self.out_port.call if self.out_port is not None and not self.slow_getters else None
        out_error = self.out_port.error if self.out_port is not None else None
        get_outputs = self.get_outputs if self.slow_getters else None
        ended = inst.step_ended

        def advance(t: float, h: float, values: Values) -> str | None:
            if in_call is not None:
                if gather is None:
                    buf[copy_to] = buf[copy_from]
                else:
                    buf[i0:i1] = gather(buf)
                status = in_call()
                if status > 1:
                    raise in_error(status)
            elif set_inputs is not None:
                set_inputs(buf)
            if fmi3:
                status = raw(component, t, h, True, r0, r1, r2, r3)
                done = status < 2 and not (event.value or terminate.value or early.value)
            else:
                status = raw(component, t, h, 1)
                done = status < 2
            said = None
            if done:
                inst.time = t + h
            else:
                said = ended(t, h, status)
            if out_call is not None:
                status = out_call()
                if status > 1:
                    raise out_error(status)
            elif get_outputs is not None:
                get_outputs(buf)
            return said

        return advance

    def _bound_get_outputs(self) -> Callable[[Values], None]:
        port = self.out_port
        slow = self._get_slow_outputs if self.slow_getters else None
        if port is None:
            return (lambda values: slow()) if slow is not None else (lambda values: None)
        call, error = port.call, port.error

        if slow is None:

            def get_outputs(values: Values) -> None:
                status = call()
                if status > 1:
                    raise error(status)

            return get_outputs

        def get_outputs_and_slow(values: Values) -> None:
            status = call()
            if status > 1:
                raise error(status)
            slow()

        return get_outputs_and_slow

    def _bound_set_inputs(self) -> Callable[[Values], None]:
        """The gather of this node's inputs inside the buffer and the one C call that sets them."""
        port, buf = self.in_port, self.buffer
        slow = self._set_slow_inputs if self.slow_inputs else None
        if port is None:
            return (lambda values: slow()) if slow is not None else (lambda values: None)
        call, error = port.call, port.error
        i0, i1 = self.in_start, self.in_stop
        feeds = self.feeds
        if slow is None and all(_is_identity(f) for f in feeds):
            if len(feeds) == 1:
                i, s = i0, feeds[0].source

                def set_one(values: Values) -> None:
                    buf[i] = buf[s]
                    status = call()
                    if status > 1:
                        raise error(status)

                return set_one
            gather = itemgetter(*[f.source for f in feeds])

            def set_copies(values: Values) -> None:
                buf[i0:i1] = gather(buf)
                status = call()
                if status > 1:
                    raise error(status)

            return set_copies
        gather_all = itemgetter(*[f.source for f in feeds]) if len(feeds) > 1 else None
        s0 = feeds[0].source
        converted = [
            (i0 + j, f.source, f.factor, f.offset + f.bias)
            for j, f in enumerate(feeds)
            if f.override is None and not _is_identity(f)
        ]
        constants = [(i0 + j, float(f.override)) for j, f in enumerate(feeds) if f.override is not None]

        def set_inputs(values: Values) -> None:
            if gather_all is not None:  # every input copied, then the converted and overridden ones replaced
                buf[i0:i1] = gather_all(buf)
            else:
                buf[i0] = buf[s0]
            for i, s, k, o in converted:
                buf[i] = buf[s] * k + o
            for i, c in constants:
                buf[i] = c
            status = call()
            if status > 1:
                raise error(status)
            if slow is not None:
                slow()

        return set_inputs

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


def build_nodes(
    system: BoundSystem, layout: Layout, instances: Mapping[str, Any], values: Values | None = None
) -> dict[str, Node]:
    """Each instance's :class:`Node`: ports over its slots, feeds from its sources' slots; the non-Float64
    connections grouped into one getter per source and type and one setter per target and type; with
    ``values`` (the loop's buffer, :func:`new_values`), the Float64 ports bound to it (:meth:`Node.bind`)."""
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
    _group_slow_links(nodes)
    if values is not None:
        for node in nodes.values():
            node.bind(values)
    return nodes


def _group_slow_links(nodes: Mapping[str, Node]) -> None:
    """The non-Float64 connections' getters (one per source instance and type, filling the list the links
    read) and setters (one per target instance and type)."""
    sources: dict[tuple[str, str], list[VariableInfo]] = {}
    for node in nodes.values():
        for link in node.slow_inputs:
            read = sources.setdefault((link.source.name, link.source_var.fmi_type), [])
            if link.source_var not in read:
                read.append(link.source_var)
            link.index = read.index(link.source_var)
    caches: dict[tuple[str, str], list[Any]] = {}
    for (name, fmi_type), read in sources.items():
        cache = caches[(name, fmi_type)] = [None] * len(read)
        nodes[name].slow_getters.append((reader(nodes[name].instance, fmi_type, read), cache))
    for node in nodes.values():
        by_type: dict[str, list[SlowLink]] = {}
        for link in node.slow_inputs:
            link.cache = caches[(link.source.name, link.source_var.fmi_type)]
            by_type.setdefault(link.target_var.fmi_type, []).append(link)
        for fmi_type, links in by_type.items():
            node.slow_setters.append((writer(node.instance, fmi_type, [link.target_var for link in links]), links))


def _has_port(instance: Any, fmi_type: str) -> bool:
    return fmi_type not in ("String", "Binary") and callable(getattr(instance, "value_port", None))


def reader(instance: Any, fmi_type: str, variables: Sequence[VariableInfo]) -> Callable[[], list[Any]]:
    """Read ``variables`` (all declared ``fmi_type``) of ``instance``: one vectorised call, or per variable
    where the instance has no ports of that type (strings, binaries, a worker process's instance)."""
    if _has_port(instance, fmi_type):
        return instance.value_port(fmi_type, [v.value_reference for v in variables], setter=False).get
    return lambda: [instance.get_value(v) for v in variables]


def writer(instance: Any, fmi_type: str, variables: Sequence[VariableInfo]) -> Callable[[list[Any]], None]:
    """Write ``variables`` (all declared ``fmi_type``) of ``instance``, converted as
    :meth:`~biouuv.cosim.fmu.FmuInstance.set_value` converts them: like :func:`reader`."""
    if _has_port(instance, fmi_type):
        port = instance.value_port(fmi_type, [v.value_reference for v in variables], setter=True)
        return lambda values: port.set([coerce_value(v, x) for v, x in zip(variables, values, strict=True)])

    def per_variable(values: list[Any]) -> None:
        for var, value in zip(variables, values, strict=True):
            instance.set_value(var, value)

    return per_variable
