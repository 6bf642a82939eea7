"""The connection graph: connections resolved, stepping order, algebraic loops, the plan.

Definitions used throughout the master:

- An output has **direct feedthrough** from an input if the FMU's ``ModelStructure/Outputs`` lists the input
  in the output's ``dependencies`` (a missing attribute means "depends on every input", as FMI 2.0 says).
- A **real algebraic loop** is a cycle in the variable-level graph: connection edges (output → input) plus
  feedthrough edges inside each FMU (input → output). Cycles that exist only at the FMU level (A feeds B and
  B feeds A, but no output depends on the input that closes the cycle) are *false* loops and need no
  iteration.
- The **stepping order** (Gauss-Seidel) is a topological order of the FMU-level feedthrough graph
  (A → B when an output of A feeds an input of B that some output of B depends on) that never depends on
  the order of the scenario's ``components``: ties by name (an FMU fed by another free FMU's state output
  after it), a cycle broken where the variable-level dependencies say no chain runs through
  (:func:`stepping_order`).

The **plan** (:func:`make_plan`) is this graph read by one coupling algorithm: the algorithm class
(:mod:`biouuv.cosim.algorithms`) chooses the order and says how each connection is sampled and which carry a
one-step delay; the loops are the graph's.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from biouuv.scenario import ConnectionSpec, Scenario, ScenarioError, SignalRef, did_you_mean

if TYPE_CHECKING:
    from biouuv.cosim.binding import BoundComponent
    from biouuv.cosim.fmu import FmuDescription, VariableInfo

SOURCE_CAUSALITIES = ("output", "calculatedParameter", "parameter")


@dataclass(frozen=True)
class Connection:
    """A resolved connection: value_target = factor · value_source + offset (unit conversion), or, for a
    Boolean or integer connection with a ``mapping``, the table's target value (a value it does not list
    passes unchanged)."""

    source_instance: str
    source: VariableInfo
    target_instance: str
    target: VariableInfo
    factor: float
    offset: float
    line: int
    mapping: tuple[tuple[Any, Any], ...] = ()

    def __str__(self) -> str:
        return f"{self.source_instance}.{self.source.name} -> {self.target_instance}.{self.target.name}"

    @property
    def converts(self) -> bool:
        return self.factor != 1.0 or self.offset != 0.0


@dataclass
class Plan:
    """How the master couples the FMUs: order, loops, delays, and each FMU's communication step."""

    algorithm: str
    order: list[str]
    loops: list[list[str]]
    connections: list[Connection]
    timing: dict[str, str]  # connection text → how its value is sampled
    delayed: list[str]  # connections that carry a one-step delay
    steps: dict[str, int]  # instance → communication step as a multiple of the base step
    cycles_broken: list[list[str]] = field(default_factory=list)
    iterates_loops: bool = True  # the algorithm re-solves real loops at every communication point
    #: instance → whether and why its outputs are re-read after an event changes its inputs (filled by binding)
    refresh: dict[str, tuple[bool, str]] = field(default_factory=dict)
    #: how each of :attr:`loops` is solved while stepping (:func:`classify_loops`): "iterate", "restep" or
    #: "delay", and why (filled by binding; empty: every loop iterated)
    loop_modes: list[tuple[str, str]] = field(default_factory=list)
    #: instances whose step is repeated from a saved state while a loop through them is solved
    restep: list[str] = field(default_factory=list)

    def describe(self, base_step: float) -> str:
        """Human-readable coupling plan (``biouuv run --plan``)."""
        lines = [f"algorithm: {self.algorithm}", f"base step: {base_step:g} s", "stepping order:"]
        for i, name in enumerate(self.order, 1):
            k = self.steps.get(name, 1)
            rate = f"every {k} base steps ({k * base_step:g} s)" if k > 1 else f"every step ({base_step:g} s)"
            lines.append(f"  {i}. {name}  — {rate}")
        looped = [{v.split(".", 1)[0] for v in loop} for loop in self.loops]
        for cycle in self.cycles_broken:
            what = (
                "a real algebraic loop, below"
                if any(set(cycle) <= names for names in looped)
                else "not an algebraic loop"
            )
            lines.append(f"  FMU-level cycle {' -> '.join(cycle)} broken at {cycle[0]} ({what})")
        lines.append("connections:")
        for conn in self.connections:
            text = str(conn)
            conv = f"  [unit {conn.source.unit} → {conn.target.unit}, ×{conn.factor:g}]" if conn.converts else ""
            if conn.converts and conn.offset != 0.0:
                conv = f"  [y = {conn.factor:g}·x + {conn.offset:g}]"
            if conn.mapping:
                conv = "  [map " + ", ".join(f"{a}→{b}" for a, b in conn.mapping) + "]"
            mark = "  ONE-STEP DELAY" if text in self.delayed else ""
            lines.append(f"  {text}: {self.timing[text]}{conv}{mark}")
        if self.refresh:
            lines.append(
                "outputs after a set (at events a change reaches the FMUs behind the changed one through "
                "feedthrough; a loop is iterated through the FMUs re-read):"
            )
            for name in self.order:
                if name in self.refresh:
                    again, why = self.refresh[name]
                    what = "outputs re-read at once" if again else "sees the change through its next step"
                    lines.append(f"  {name}: {what} — {why}")
        if self.loops:
            how = (
                "iterated to tolerance at every communication point"
                if self.iterates_loops
                else "not iterated while stepping: each carries a one-step delay"
            )
            if self.iterates_loops and any(mode != "iterate" for mode, _ in self.loop_modes):
                how = "each solved as said"
            lines.append(f"real algebraic loops ({how}):")
            for i, loop in enumerate(self.loops):
                mode, why = self.loop_modes[i] if i < len(self.loop_modes) else ("iterate", "")
                said = "" if mode == "iterate" or not self.iterates_loops else f": {why}"
                lines.append("  " + " -> ".join(loop) + said)
        else:
            lines.append("real algebraic loops: none")
        return "\n".join(lines)


def with_article(word: str) -> str:
    """``word`` after "a" or "an" (for messages: "an output", "a parameter")."""
    return ("an " if word[:1].lower() in "aeiou" else "a ") + word


def _feeds_through(out: VariableInfo, input_name: str) -> bool:
    return out.dependencies is None or input_name in out.dependencies


def resolve_variable(
    scenario: Scenario, descriptions: dict[str, FmuDescription], ref: SignalRef, line: int | None, key: str
) -> VariableInfo:
    """The variable ``ref`` names, or a ScenarioError with the closest valid name."""
    desc = descriptions.get(ref.instance)
    if desc is None:
        raise scenario.error(f"unknown component '{ref.instance}'{did_you_mean(ref.instance, descriptions)}", line, key)
    var = desc.variables.get(ref.variable)
    if var is None:
        raise scenario.error(
            f"component '{ref.instance}' ({desc.path.name}) has no variable '{ref.variable}'"
            f"{did_you_mean(ref.variable, desc.variables)}",
            line,
            key,
        )
    return var


def unit_conversion(src: VariableInfo, dst: VariableInfo) -> tuple[float, float] | None:
    """(factor, offset) taking the source's unit to the target's, (1, 0) if either has none, None if
    the units measure different quantities."""
    if src.unit_base is None or dst.unit_base is None:
        return 1.0, 0.0
    (e_src, f_src, o_src), (e_dst, f_dst, o_dst) = src.unit_base, dst.unit_base
    if e_src != e_dst:
        return None
    # SI = f·v + o on both sides
    return f_src / f_dst, (o_src - o_dst) / f_dst


def expand_indices(ref: SignalRef, descriptions: dict[str, FmuDescription]) -> dict[str, SignalRef]:
    """``inst.q[*]`` → {"1": inst.q[1], "2": inst.q[2], ...} over the variables that exist ("i,j" for
    matrices); a name without ``[*]`` → {"": itself}."""
    if "[*]" not in ref.variable or ref.instance not in descriptions:
        return {"": ref}
    pattern = re.compile("^" + re.escape(ref.variable).replace(r"\[\*\]", r"\[([0-9, ]+)\]") + "$")
    found = {}
    for name in descriptions[ref.instance].variables:
        m = pattern.match(name)
        if m:
            found[";".join(g.replace(" ", "") for g in m.groups())] = SignalRef(ref.instance, name)
    return found


def _expand_connections(scenario: Scenario, descriptions: dict[str, FmuDescription]) -> list[ConnectionSpec]:
    """Connections with ``[*]`` on both ends become one connection per index present on both."""
    out: list[ConnectionSpec] = []
    for i, spec in enumerate(scenario.connections):
        if "[*]" not in spec.source.variable and "[*]" not in spec.target.variable:
            out.append(spec)
            continue
        sources = expand_indices(spec.source, descriptions)
        targets = expand_indices(spec.target, descriptions)
        if "" in sources or "" in targets:
            raise scenario.error("use [*] on both ends of a connection, or on neither", spec.line, f"connections[{i}]")
        if not sources or sorted(sources) != sorted(targets):
            raise scenario.error(
                f"{spec.source} and {spec.target} do not have the same indices "
                f"({len(sources)} and {len(targets)} elements)",
                spec.line,
                f"connections[{i}]",
            )
        out.extend(ConnectionSpec(sources[k], targets[k], spec.line) for k in sources)
    return out


def resolve_connections(scenario: Scenario, descriptions: dict[str, FmuDescription]) -> list[Connection]:
    """Resolve every connection of ``scenario``, refusing a wrong causality, type or unit and inputs fed twice;
    ``a.q[*] -> b.q[*]`` connects every index."""
    resolved: list[Connection] = []
    fed: dict[tuple[str, str], ConnectionSpec] = {}
    for i, spec in enumerate(_expand_connections(scenario, descriptions)):
        key = f"connections[{i}]"
        src = resolve_variable(scenario, descriptions, spec.source, spec.line, key)
        dst = resolve_variable(scenario, descriptions, spec.target, spec.line, key)
        if src.causality not in SOURCE_CAUSALITIES:
            hint = " (it is an input: connections run from an output to an input)" if src.causality == "input" else ""
            raise scenario.error(
                f"the source {spec.source} is not an output but {with_article(src.causality)}{hint}", spec.line, key
            )
        if dst.causality != "input":
            hint = " (connections run from an output to an input)" if dst.causality == "output" else ""
            raise scenario.error(
                f"the target {spec.target} is not an input but {with_article(dst.causality)}{hint}", spec.line, key
            )
        if src.type != dst.type or ("Enumeration" in (src.fmi_type, dst.fmi_type) and src.fmi_type != dst.fmi_type):
            raise scenario.error(
                f"type mismatch: {spec.source} is {src.fmi_type}, {spec.target} is {dst.fmi_type}",
                spec.line,
                key,
            )
        if spec.source.instance == spec.target.instance and _feeds_through(src, dst.name):
            pass  # a self-loop through feedthrough is an algebraic loop; reported by the plan
        conversion = unit_conversion(src, dst) if src.type == "Real" and spec.convert_units else (1.0, 0.0)
        if conversion is None:
            raise scenario.error(
                f"unit mismatch: {spec.source} is in '{src.unit}', {spec.target} is in '{dst.unit}' "
                "(different quantities; no conversion exists)",
                spec.line,
                key,
            )
        target_key = (spec.target.instance, dst.name)
        if target_key in fed:
            first = fed[target_key]
            raise scenario.error(
                f"the input {spec.target} is fed twice: by {first.source} (line {first.line}) and by {spec.source}",
                spec.line,
                key,
            )
        transformed = (spec.factor, spec.offset) != (1.0, 0.0)
        if transformed and src.type != "Real":
            raise scenario.error(
                f"a factor or offset needs Real variables; {spec.source} is {src.fmi_type}", spec.line, key
            )
        if spec.mapping:
            _check_mapping(scenario, spec, src, key, transformed)
        fed[target_key] = spec
        factor, offset = spec.factor * conversion[0], spec.factor * conversion[1] + spec.offset
        resolved.append(
            Connection(spec.source.instance, src, spec.target.instance, dst, factor, offset, spec.line, spec.mapping)
        )
    return resolved


def _check_mapping(scenario: Scenario, spec: ConnectionSpec, src: VariableInfo, key: str, linear: bool) -> None:
    """A mapping transformation needs a Boolean connection with a Boolean table or an integer (Enumeration)
    one with an integer table, and no factor or offset beside it."""
    booleans = isinstance(spec.mapping[0][0], bool)
    if linear:
        raise scenario.error("a connection has either a map or a factor/offset, not both", spec.line, key)
    if src.type not in ("Boolean", "Integer") or (src.type == "Boolean") != booleans:
        table = "Boolean" if booleans else "integer"
        raise scenario.error(
            f"a map of {table} values on {with_article(src.fmi_type)} connection ({spec.source}): a map takes "
            "Booleans to Booleans or integers (Enumeration values) to integers",
            spec.line,
            key,
        )


def _tarjan(nodes: Sequence[str], edges: dict[str, list[str]]) -> list[list[str]]:
    """Strongly connected components (iterative Tarjan), each in discovery order."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    result: list[list[str]] = []
    counter = 0
    for root in nodes:
        if root in index:
            continue
        work = [(root, iter(edges.get(root, ())))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, it = work[-1]
            advanced = False
            for nxt in it:
                if nxt not in index:
                    index[nxt] = low[nxt] = counter
                    counter += 1
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(edges.get(nxt, ()))))
                    advanced = True
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    top = stack.pop()
                    on_stack.discard(top)
                    component.append(top)
                    if top == node:
                        break
                result.append(component[::-1])
    return result


def algebraic_loops(descriptions: dict[str, FmuDescription], connections: Iterable[Connection]) -> list[list[str]]:
    """Real algebraic loops: cycles of the variable-level graph, as lists of ``instance.variable``."""
    edges: dict[str, list[str]] = {}
    nodes: list[str] = []
    connected_inputs: dict[str, set[str]] = {}
    for conn in connections:
        s = f"{conn.source_instance}.{conn.source.name}"
        t = f"{conn.target_instance}.{conn.target.name}"
        edges.setdefault(s, []).append(t)
        nodes.extend((s, t))
        connected_inputs.setdefault(conn.target_instance, set()).add(conn.target.name)
    for inst, inputs in connected_inputs.items():
        for var in descriptions[inst].variables.values():
            if var.causality != "output":
                continue
            for name in inputs:
                if _feeds_through(var, name):
                    edges.setdefault(f"{inst}.{name}", []).append(f"{inst}.{var.name}")
                    nodes.append(f"{inst}.{var.name}")
    unique = list(dict.fromkeys(nodes))
    loops = []
    for comp in _tarjan(unique, edges):
        if len(comp) > 1 or comp[0] in edges.get(comp[0], []):
            loops.append(comp)
    return loops


def stepping_order(
    instances: Sequence[str], connections: Iterable[Connection], feedthrough: dict[str, set[str] | None]
) -> tuple[list[str], list[list[str]]]:
    """Topological order of the FMU-level feedthrough graph, the same whatever the order of ``instances``
    (the listing in the file); returns (order, FMU-level cycles broken, each starting at the FMU that steps
    first).

    ``feedthrough`` maps each instance to the inputs some output depends on (None: all of them). An edge
    A → B (A's output feeds an input of B that an output of B depends on) puts A before B. Among the FMUs
    free to step, one that no other FMU free to step feeds from a state output (an output without
    dependencies) goes first, so that such a connection carries the newest value where it can; then by
    name. A cycle of edges is broken in
    the first (by name) strongly connected component that no other remaining FMU feeds, at an FMU through
    which no chain of variables runs into the others of the cycle (ModelStructure dependencies: what it
    passes on are states, or read by inputs that no connected output depends on), and of those at the one
    with the fewest outputs with direct feedthrough into the cycle, then by name: stepped first with its
    inputs from the start of the step it is exact, and the others then see its newest outputs."""
    names = sorted(instances)
    preds: dict[str, set[str]] = {name: set() for name in names}  # feedthrough edges
    fed_by: dict[str, set[str]] = {name: set() for name in names}  # fed by a state output (no dependencies)
    #: the FMUs an FMU feeds from an output that depends on its inputs, into an input that a connected output
    #: of the target depends on: a chain of variables runs through both (ModelStructure dependencies)
    direct: dict[str, set[str]] = {name: set() for name in names}
    #: the inputs ("instance\0input") an FMU feeds from outputs with direct feedthrough
    fed_through: dict[str, set[str]] = {name: set() for name in names}
    onward: dict[str, set[str] | None] = {name: set() for name in names}  # inputs a connected output depends on
    for conn in connections:
        known = onward[conn.source_instance]
        deps = conn.source.dependencies if conn.source.causality == "output" else ()
        if known is not None:
            onward[conn.source_instance] = None if deps is None else known | set(deps)
    for conn in connections:
        src, dst = conn.source_instance, conn.target_instance
        if src == dst:
            continue
        if conn.source.causality == "output" and conn.source.dependencies == ():
            fed_by[dst].add(src)  # a state output: its consumer should see its newest value
        inputs = feedthrough.get(dst)
        if inputs is None or conn.target.name in inputs:
            preds[dst].add(src)
        deps = conn.source.dependencies if conn.source.causality == "output" else ()
        if deps is None or len(deps) > 0:
            fed_through[src].add(f"{dst}\0{conn.target.name}")
            if onward[dst] is None or conn.target.name in onward[dst]:  # type: ignore[operator]
                direct[src].add(dst)  # src's inputs reach dst's connected outputs: a chain of variables
    order: list[str] = []
    broken: list[list[str]] = []
    alive = set(names)
    while alive:
        remaining = [n for n in names if n in alive]
        ready = [n for n in remaining if not (preds[n] & alive)]
        if ready:
            free = set(ready)
            pick = next((n for n in ready if not (fed_by[n] & free)), ready[0])
        else:
            pick = _break_cycle(remaining, preds, direct, fed_through, alive)
            broken.append(_cycle_from(pick, preds, alive))
        order.append(pick)
        alive.discard(pick)
    return order, broken


def _break_cycle(
    remaining: list[str],
    preds: dict[str, set[str]],
    direct: dict[str, set[str]],
    fed_through: dict[str, set[str]],
    alive: set[str],
) -> str:
    """Where to break the feedthrough cycles among ``remaining`` (see :func:`stepping_order`): in the first
    source component, the FMU with no chain of variables through it into the component, then with the fewest
    outputs with direct feedthrough feeding the component, then by name."""
    succ = {n: sorted(m for m in remaining if n in preds[m]) for n in remaining}
    components = _tarjan(remaining, succ)
    member = {n: i for i, comp in enumerate(components) for n in comp}
    sources = [
        sorted(comp)
        for i, comp in enumerate(components)
        if len(comp) > 1 and not any(member[p] != i for n in comp for p in preds[n] & alive)
    ]
    first = min(sources) if sources else sorted(remaining)
    cycle = set(first)

    def key(name: str) -> tuple[bool, int, str]:
        feeding = [t for t in fed_through[name] if t.split("\0")[0] in cycle]
        return bool(direct[name] & cycle), len(feeding), name

    return min(first, key=key)


def _cycle_from(start: str, preds: dict[str, set[str]], alive: set[str]) -> list[str]:
    """The shortest cycle of feedthrough edges through ``start`` among ``alive`` (breadth first, names in
    order), in the stepping direction and starting at ``start``; ``[start]`` if there is none."""
    succ = {n: sorted(m for m in alive if n in preds[m]) for n in alive}
    previous: dict[str, str] = {}
    frontier = [start]
    while frontier:
        nxt: list[str] = []
        for node in frontier:
            for m in succ[node]:
                if m == start:
                    path = [node]
                    while path[-1] != start:
                        path.append(previous[path[-1]])
                    return path[::-1]
                if m not in previous:
                    previous[m] = node
                    nxt.append(m)
        frontier = nxt
    return [start]


def classify_loops(plan: Plan, components: dict[str, BoundComponent]) -> list[str]:
    """How each real algebraic loop of ``plan`` is solved at a communication point, following the rule for
    re-reading outputs after a set (:func:`biouuv.cosim.binding.rereadable`); fills :attr:`Plan.loop_modes`,
    :attr:`Plan.restep` and, for broken loops, :attr:`Plan.delayed`; returns a warning per broken loop.

    - every FMU in the loop may be re-read: **iterate** — inputs set, outputs read, to the tolerance;
    - the others can save and restore their state (``canGetAndSetFMUstate``): **restep** — their step to this
      point is repeated from the state saved before it, with the loop's newest inputs held over the step,
      until the loop's values converge (the loop is solved at t + h with the inputs at t + h);
    - else **delay**: the loop is not iterated; the connections in it that run against the stepping order
      carry a one-step delay (named in ``--plan``)."""
    warnings: list[str] = []
    plan.loop_modes = []
    plan.restep = []
    position = {name: i for i, name in enumerate(plan.order)}
    for loop in plan.loops:
        names = list(dict.fromkeys(v.split(".", 1)[0] for v in loop))
        if not plan.iterates_loops:
            plan.loop_modes.append(("delay", "not iterated by this algorithm"))
            continue
        fixed = [n for n in names if not components[n].refresh_outputs]
        if not fixed:
            plan.loop_modes.append(("iterate", "every FMU in it may be re-read after a set"))
            continue
        stateless = [n for n in fixed if not components[n].description.can_get_set_state]
        if not stateless:
            plan.loop_modes.append(
                (
                    "restep",
                    f"iterated, repeating the step of {', '.join(fixed)} from its saved state (it may not be "
                    "re-read after a set, but can get and set its FMU state)",
                )
            )
            plan.restep += [n for n in fixed if n not in plan.restep]
            continue
        members = set(loop)
        late = [
            str(c)
            for c in plan.connections
            if f"{c.source_instance}.{c.source.name}" in members
            and f"{c.target_instance}.{c.target.name}" in members
            and position[c.source_instance] >= position[c.target_instance]
        ]
        plan.delayed += [text for text in late if text not in plan.delayed]
        why = (
            f"{', '.join(stateless)} may not be re-read after a set and cannot get and set its FMU state "
            "(canGetAndSetFMUstate is not true)"
        )
        plan.loop_modes.append(("delay", f"ONE-STEP DELAY on {', '.join(late)}: not iterated, as {why}"))
        warnings.append(
            f"the algebraic loop {' -> '.join(loop)} is not iterated: {why}; it is broken with a one-step delay "
            f"on {', '.join(late)}"
        )
    return warnings


def feedthrough_inputs(desc: FmuDescription) -> set[str] | None:
    """Inputs of ``desc`` that some output depends on; None if an output declares no dependencies."""
    result: set[str] = set()
    for var in desc.variables.values():
        if var.causality == "output":
            if var.dependencies is None:
                return None
            result.update(var.dependencies)
    return result


def make_plan(
    descriptions: dict[str, FmuDescription], connections: list[Connection], algorithm: str, steps: dict[str, int]
) -> Plan:
    """Order, loops, per-connection timing and one-step delays of ``algorithm`` (a registered name);
    ``steps`` gives each instance's communication step as a multiple of the base step, in scenario order."""
    from biouuv.cosim.algorithms import ALGORITHMS, PlanContext

    semantics = ALGORITHMS[algorithm]
    feedthrough = {name: feedthrough_inputs(desc) for name, desc in descriptions.items()}
    order, broken = semantics.stepping_order(list(steps), connections, feedthrough)
    context = PlanContext(
        position={name: i for i, name in enumerate(order)},
        inputs_from={(c.target_instance, c.target.name): c for c in connections},
    )
    timing: dict[str, str] = {}
    delayed: list[str] = []
    for conn in connections:
        text = str(conn)
        timing[text], late = semantics.sampling(conn, context)
        if late:
            delayed.append(text)
    return Plan(
        algorithm=algorithm,
        order=order,
        loops=algebraic_loops(descriptions, connections),
        connections=connections,
        timing=timing,
        delayed=delayed,
        steps=dict(steps),
        cycles_broken=broken,
        iterates_loops=semantics.iterates_loops,
    )


__all__ = [
    "Connection",
    "Plan",
    "ScenarioError",
    "algebraic_loops",
    "classify_loops",
    "make_plan",
    "resolve_connections",
    "resolve_variable",
    "stepping_order",
    "unit_conversion",
]
