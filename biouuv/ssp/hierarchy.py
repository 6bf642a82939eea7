"""Nested SSP systems flattened into one bound system: names, system connectors, connections through them.

An SSD's ``ssd:System`` may hold, beside its components, further ``ssd:System`` elements, each with its own
connectors, parameter bindings and connections (SSP 1.0 §5.3: ``Elements`` is a choice of Component,
SignalDictionaryReference and System). biouuv runs one flat system, so the tree is flattened:

- **Names.** A component of a nested system is the instance ``<system>__<component>`` (the path below the
  root system joined with ``__``, e.g. ``foo__addP`` for the component ``addP`` of the system ``foo``): an
  identifier, as scenario instance names and ``results.csv`` columns (``instance.variable``) need. Root-level
  components keep their names. A name that is already taken (an SSP name may contain ``__`` itself) gets a
  ``_2``, ``_3``… suffix, with a warning: two components never share an instance name.
- **Connectors.** A connection end is a *node*: ``("c", instance, variable)`` for a component's variable, or
  ``("s", path, connector)`` for a system's connector (``path``: the system names below the root; ``()`` is
  the root system). Seen from inside its system, an input or parameter connector is a source and an output
  connector a sink; seen from the enclosing system, the other way round. A component parameter may be
  either (a system parameter connector feeds it; it feeds an input). A connection's ends are ordered from
  source to sink whatever their order in the file.
- **Chains.** Each sink is fed at most once. Following the feeds back from a component's variable through
  system connectors (any number of levels) ends at a component's output — a connection of the flat system,
  its transformations composed — or at a system connector that nothing feeds: its bound value (if any) is
  the variable's start value or parameter value (:func:`chains`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any

from lxml import etree

from biouuv.ssp.common import IDENTIFIER, SSC, SSD, SspError, local_name, namespace, q
from biouuv.ssp.transforms import Transform, transformation_of

Node = tuple  # ("c", instance, variable) | ("s", path, connector)
SEPARATOR = "__"
#: connector types of SSP 2.0 (the FMI 3 names) folded onto SSP 1.0's, to compare two system connectors
_FOLD = {
    **dict.fromkeys(("Float32", "Float64"), "Real"),
    **dict.fromkeys(("Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64"), "Integer"),
}


@dataclass
class SystemConnector:
    """One ``ssd:Connector`` of a system: its kind, its ``ssc:`` type and unit, its line."""

    path: tuple[str, ...]
    name: str
    kind: str
    type: str | None
    unit: str | None
    line: int


@dataclass
class Edge:
    """One ``ssd:Connection``, oriented from source to sink."""

    source: Node
    target: Node
    transform: Transform | None
    suppress_units: bool
    line: int
    at: str  # "file: line N" for messages


@dataclass
class Tree:
    """The system tree of one SSD: every system (by path), its members and connectors, every component."""

    label: str
    root: etree._Element
    systems: dict[tuple[str, ...], etree._Element] = field(default_factory=dict)
    #: path → SSP element name → ("component", instance) or ("system", subpath)
    members: dict[tuple[str, ...], dict[str, tuple[str, Any]]] = field(default_factory=dict)
    connectors: dict[tuple[tuple[str, ...], str], SystemConnector] = field(default_factory=dict)
    component_elements: dict[str, etree._Element] = field(default_factory=dict)  # instance → element
    component_system: dict[str, tuple[str, ...]] = field(default_factory=dict)  # instance → its system's path
    renamed: list[str] = field(default_factory=list)  # warnings

    def system_name(self, path: tuple[str, ...]) -> str:
        """``co_sim.foo``: the root system's name and the path (for messages)."""
        return ".".join((self.root.get("name") or "system", *path))

    def component_name(self, instance: str) -> str:
        """The component's full SSP name (``co_sim.foo.addP``)."""
        return f"{self.system_name(self.component_system[instance])}.{self.component_elements[instance].get('name')}"

    def node_name(self, node: Node) -> str:
        if node[0] == "c":
            return f"{node[1]}.{node[2]}"
        return f"{self.system_name(node[1])}.{node[2]}"


def read_tree(root_system: etree._Element, label: str, check_component) -> Tree:
    """The system tree under ``root_system``; ``check_component(el)`` refuses what biouuv cannot run (it is
    called for every ``ssd:Component``). Components are named level by level (the root's first), so a
    root-level name is never displaced by a flattened one."""
    tree = Tree(label, root_system)
    taken: set[str] = set()
    level = [((), root_system)]
    while level:
        deeper = []
        for path, system in level:
            tree.systems[path] = system
            tree.members[path] = {}
            _read_connectors(tree, path, system)
            elements = system.find(q(SSD, "Elements"))
            for el in [] if elements is None else [c for c in elements if isinstance(c.tag, str)]:
                ssp_name = el.get("name") or ""
                at = f"{label}: line {el.sourceline}"
                if ssp_name in tree.members[path]:
                    raise SspError(f"{at}: a second element named '{ssp_name}' in system '{tree.system_name(path)}'")
                if local_name(el) == "System" and namespace(el) == SSD:
                    tree.members[path][ssp_name] = ("system", (*path, ssp_name))
                    deeper.append(((*path, ssp_name), el))
                    continue
                check_component(el)
                instance = _instance_name(tree, path, ssp_name, taken, at)
                tree.members[path][ssp_name] = ("component", instance)
                tree.component_elements[instance] = el
                tree.component_system[instance] = path
        level = deeper
    return tree


def _instance_name(tree: Tree, path: tuple[str, ...], ssp_name: str, taken: set[str], at: str) -> str:
    """An identifier for the component: its name at the root, ``system__…__name`` below (see the module)."""
    wanted = SEPARATOR.join((*path, ssp_name))
    base = re.sub(r"[^A-Za-z0-9_]", "_", wanted) or "c"
    if base[0].isdigit():
        base = f"c_{base}"
    name, n = base, 1
    while name in taken:
        n += 1
        name = f"{base}_{n}"
    taken.add(name)
    if name != wanted or not IDENTIFIER.match(wanted):
        tree.renamed.append(
            f"{at}: component '{'.'.join((*path, ssp_name))}' is called '{name}' here (biouuv instance names are "
            "unique identifiers)"
        )
    return name


def _read_connectors(tree: Tree, path: tuple[str, ...], system: etree._Element) -> None:
    for con in system.iterfind(f"{q(SSD, 'Connectors')}/{q(SSD, 'Connector')}"):
        name = con.get("name") or ""
        if (path, name) in tree.connectors:
            raise SspError(f"{tree.label}: line {con.sourceline}: a second connector '{name}' on the same system")
        typed = [c for c in con if isinstance(c.tag, str) and namespace(c) == SSC]
        kind = con.get("kind", "")
        if kind not in ("input", "output", "parameter", "calculatedParameter", "inout"):
            raise SspError(
                f"{tree.label}: line {con.sourceline}: system connector '{name}' has kind '{kind}' (SSP 1.0: input, "
                "output, parameter, calculatedParameter, inout)"
            )
        tree.connectors[(path, name)] = SystemConnector(
            path,
            name,
            kind,
            local_name(typed[0]) if typed else None,
            typed[0].get("unit") if typed else None,
            con.sourceline,
        )


def resolve_name(tree: Tree, path: tuple[str, ...], name: str) -> Node | None:
    """What the name ``name`` in a binding on the system at ``path`` sets (SSP 1.0 §5.3.4: names are relative
    to the element the binding is on): one of the system's own connectors, ``component.variable`` of a
    component in it, or ``system.…`` resolved inside a nested system; None when it names nothing."""
    if (path, name) in tree.connectors:
        return ("s", path, name)
    members = tree.members[path]
    for head in sorted((m for m in members if name.startswith(f"{m}.")), key=len, reverse=True):
        kind, ref = members[head]
        rest = name[len(head) + 1 :]
        if kind == "component":
            return ("c", ref, rest)
        found = resolve_name(tree, ref, rest)
        if found is not None:
            return found
    return None


def connection_end(tree: Tree, path: tuple[str, ...], element: str | None, connector: str | None, at: str) -> Node:
    """The node one end of a connection in the system at ``path`` names (an empty or missing element: the
    system's own connector)."""
    if not connector:
        raise SspError(f"{at}: a connection end without a connector name")
    if not element:
        if (path, connector) not in tree.connectors:
            raise SspError(f"{at}: system '{tree.system_name(path)}' has no connector '{connector}'")
        return ("s", path, connector)
    member = tree.members[path].get(element)
    if member is None:
        raise SspError(f"{at}: the connection names no component or system '{element}' in '{tree.system_name(path)}'")
    kind, ref = member
    if kind == "component":
        return ("c", ref, connector)
    if (ref, connector) not in tree.connectors:
        raise SspError(f"{at}: system '{tree.system_name(ref)}' has no connector '{connector}'")
    return ("s", ref, connector)


def role(tree: Tree, node: Node, path: tuple[str, ...], causality: str | None) -> str:
    """``source``, ``sink`` or ``either`` for a connection end in the system at ``path`` (see the module)."""
    if node[0] == "c":
        return {"output": "source", "calculatedParameter": "source", "input": "sink"}.get(causality or "", "either")
    kind = tree.connectors[(node[1], node[2])].kind
    if kind == "inout":
        return "either"
    inward = kind in ("input", "parameter")  # the value comes from outside the system
    own = node[1] == path
    return "source" if inward == own else "sink"


def fold_type(kind: str | None) -> str | None:
    return _FOLD.get(kind or "", kind)


def read_edges(tree: Tree, causality_of) -> list[Edge]:
    """Every connection of every system, oriented; ``causality_of(instance, variable, at)`` gives a component
    variable's causality (and refuses a variable the FMU lacks)."""
    edges: list[Edge] = []
    for path, system in tree.systems.items():
        conns = system.find(q(SSD, "Connections"))
        for con in [] if conns is None else conns.findall(q(SSD, "Connection")):
            at = f"{tree.label}: line {con.sourceline}"
            start = connection_end(tree, path, con.get("startElement"), con.get("startConnector"), at)
            end = connection_end(tree, path, con.get("endElement"), con.get("endConnector"), at)
            rs = role(tree, start, path, causality_of(start[1], start[2], at) if start[0] == "c" else None)
            re_ = role(tree, end, path, causality_of(end[1], end[2], at) if end[0] == "c" else None)
            if rs != "sink" and re_ != "source":
                source, target = start, end
            elif rs != "source" and re_ != "sink":
                source, target = end, start
            else:
                both = "sources" if rs == "source" else "sinks"
                raise SspError(
                    f"{at}: the connection joins two {both} ({tree.node_name(start)} and {tree.node_name(end)})"
                )
            suppress = con.get("suppressUnitConversion", "false") in ("true", "1")
            edges.append(Edge(source, target, transformation_of(con, tree.label), suppress, con.sourceline, at))
    return edges


def chains(tree: Tree, edges: list[Edge]) -> list[list[Edge]]:
    """For every connection that ends at a component's variable, the chain of connections feeding it, from its
    first source (a component's variable or a system connector nothing feeds) to it."""
    feeding: dict[Node, Edge] = {}
    for e in edges:
        if e.target in feeding:
            first = feeding[e.target]
            raise SspError(
                f"{e.at}: {tree.node_name(e.target)} is fed twice: by {tree.node_name(first.source)} (line "
                f"{first.line}) and by {tree.node_name(e.source)}"
            )
        feeding[e.target] = e
    result = []
    for e in edges:
        if e.target[0] != "c":
            continue
        chain, node, seen = [e], e.source, {e.target}
        while node[0] == "s" and node in feeding:
            if node in seen:
                raise SspError(f"{e.at}: the connections through {tree.node_name(node)} form a cycle")
            seen.add(node)
            chain.insert(0, feeding[node])
            node = chain[0].source
        result.append(chain)
    return result


def reaches(edges: list[Edge]) -> dict[Node, list[Node]]:
    """Each node → the component variables its value reaches through connections (for the plan's report)."""
    out: dict[Node, list[Node]] = {}
    nexts: dict[Node, list[Node]] = {}
    for e in edges:
        nexts.setdefault(e.source, []).append(e.target)
    for start in nexts:
        found, stack, seen = [], [start], {start}
        while stack:
            node = stack.pop()
            for nxt in nexts.get(node, []):
                if nxt in seen:
                    continue
                seen.add(nxt)
                if nxt[0] == "c":
                    found.append(nxt)
                else:
                    stack.append(nxt)
        out[start] = found
    return out
