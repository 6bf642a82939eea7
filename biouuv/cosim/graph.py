"""The connection graph: connections resolved, stepping order, algebraic loops, the plan.

Definitions used throughout the master:

- An output has **direct feedthrough** from an input if the FMU's ``ModelStructure/Outputs`` lists the input
  in the output's ``dependencies`` (a missing attribute means "depends on every input", as FMI 2.0 says).
- A **real algebraic loop** is a cycle in the variable-level graph: connection edges (output → input) plus
  feedthrough edges inside each FMU (input → output). Cycles that exist only at the FMU level (A feeds B and
  B feeds A, but no output depends on the input that closes the cycle) are *false* loops and need no
  iteration.
- The **stepping order** (Gauss-Seidel) is a topological order of the FMU-level feedthrough graph
  (A → B when an output of A feeds an input of B that some output of B depends on), ties broken by the
  order of the scenario's ``components``; cycles are broken at the first FMU of the cycle in that order.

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

    def describe(self, base_step: float) -> str:
        """Human-readable coupling plan (``biouuv run --plan``)."""
        lines = [f"algorithm: {self.algorithm}", f"base step: {base_step:g} s", "stepping order:"]
        for i, name in enumerate(self.order, 1):
            k = self.steps.get(name, 1)
            rate = f"every {k} base steps ({k * base_step:g} s)" if k > 1 else f"every step ({base_step:g} s)"
            lines.append(f"  {i}. {name}  — {rate}")
        if self.cycles_broken:
            for cycle in self.cycles_broken:
                lines.append(f"  FMU-level cycle {' -> '.join(cycle)} broken at {cycle[0]} (not an algebraic loop)")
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
            lines.append("at events (a change reaches the FMUs behind the changed one through feedthrough):")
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
            lines.append(f"real algebraic loops ({how}):")
            for loop in self.loops:
                lines.append("  " + " -> ".join(loop))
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
    """Topological order of the FMU-level feedthrough graph (ties and cycles by scenario order).

    ``feedthrough`` maps each instance to the inputs some output depends on (None: all of them).
    """
    preds: dict[str, set[str]] = {name: set() for name in instances}
    for conn in connections:
        inputs = feedthrough.get(conn.target_instance)
        if conn.source_instance != conn.target_instance and (inputs is None or conn.target.name in inputs):
            preds[conn.target_instance].add(conn.source_instance)
    order: list[str] = []
    broken: list[list[str]] = []
    remaining = list(instances)
    while remaining:
        alive = set(remaining)
        ready = [n for n in remaining if not (preds[n] & alive)]
        if not ready:
            broken.append(_cycle_from(remaining[0], preds, alive))
            ready = [remaining[0]]
        order.append(ready[0])
        remaining.remove(ready[0])
    return order, broken


def _cycle_from(start: str, preds: dict[str, set[str]], alive: set[str]) -> list[str]:
    path = [start]
    node = start
    while True:
        candidates = sorted(p for p in preds[node] if p in alive)
        if not candidates:
            return path
        node = candidates[0]
        if node in path:
            return path[path.index(node) :][::-1]
        path.append(node)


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
    "make_plan",
    "resolve_connections",
    "resolve_variable",
    "stepping_order",
    "unit_conversion",
]
