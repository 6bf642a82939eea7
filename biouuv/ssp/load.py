"""SSP import (``biouuv run FILE.ssp``): an SSP archive, ours or another tool's, read as a Scenario.

:class:`_SspReader` reads one SSD part per method — the archive, the system, the components, their
connectors, the parameter bindings, the connections, the experiment — and what they give becomes a scenario
document that the scenario loader validates like a YAML file (one schema for both). The archive is untrusted
input (:mod:`biouuv.ssp` lists what is refused).
"""

from __future__ import annotations

import hashlib
import math
import re
import tempfile
import urllib.parse
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Any

import yaml
from lxml import etree

from biouuv.archive import ArchiveError, safe_extract
from biouuv.cosim.graph import with_article
from biouuv.scenario import COMPONENT_KEYS, Scenario, ScenarioError, load_scenario
from biouuv.ssp.common import (
    BIOUUV_COMPONENT_TYPE,
    BIOUUV_TYPE,
    COMPONENT_EXTRAS,
    FMU_TYPE,
    OSP,
    OSP_TYPE,
    PARAMETER_SET_TYPE,
    SSC,
    SSD,
    SSM,
    SSV,
    SspError,
    Warn,
    annotations_of,
    biouuv_payload,
    local_name,
    namespace,
    parse_xml,
    q,
    schema_problems,
    xml_float,
)
from biouuv.ssp.hierarchy import Edge, Node, Tree, chains, fold_type, reaches, read_edges, read_tree, resolve_name
from biouuv.ssp.transforms import Transform, check_valid_for, compose_tables, transformation_of

_EXTRACTED: list[tempfile.TemporaryDirectory] = []  # kept until the process exits: the FMUs run from here


def load_ssp(
    path: Path | str,
    overrides: Iterable[str] | None = None,
    warn: Warn | None = None,
    step: float | None = None,
    stop: float | None = None,
    report: list[str] | None = None,
) -> Scenario:
    """Read an SSP archive (``.ssp``), a ``SystemStructure.ssd`` file or a folder holding one, as a Scenario.

    ``overrides`` are ``INSTANCE.VAR=VALUE`` strings (``--set``); ``step``/``stop`` are used only when the
    SSP names none (``--step``/``--stop-time``). Warnings (ignored annotations, parameters without a
    matching variable, …) go to ``warn``; the start values resolved (each with its source) are appended to
    ``report`` (``biouuv run --plan``). Raises :class:`SspError` / :class:`ScenarioError` (exit 2), and
    :class:`NothingToSimulateError` (an SspError) for an SSP without components, after filling ``report``.
    """
    reader = _SspReader(Path(path), warn or (lambda message: None))
    try:
        reader.read_components()
        reader.check_connectors()
        reader.read_parameters()
        reader.read_connections()
        if reader.components:  # without any, there is no experiment to run
            reader.read_experiment(step, stop)
    finally:
        reader.close()
    lines = reader.describe_start_values()
    if report is not None:
        report.extend(lines)
    if not reader.components:
        raise NothingToSimulateError(
            f"{reader.label}: line {reader.system.sourceline}: the system '{reader.system.get('name')}' and the "
            "systems inside it hold no component (no FMU): there is nothing to simulate; `biouuv run "
            f"{path} --plan` lists the start values it resolves",
            lines,
        )
    return _to_scenario(reader.document(), reader, list(overrides or []))


class NothingToSimulateError(SspError):
    """An SSP that holds systems, connectors and parameter values but no component; ``report`` lists its start
    values."""

    def __init__(self, message: str, report: list[str]):
        super().__init__(message)
        self.report = report


@dataclass
class _Where:
    """Where things are in the SSD, for error messages that point at it."""

    file: str
    components: dict[str, int] = field(default_factory=dict)
    connections: list[int] = field(default_factory=list)
    experiment: int = 0
    annotation: int = 0


@dataclass
class _Value:
    """A value bound to a system connector or a component variable, and where it came from."""

    value: Any
    kind: str  # the SSV type: Real, Integer, Boolean, String, Enumeration
    unit: str | None
    units: dict[str, Any]  # the unit definitions the value's unit is read with
    source: str  # "resources/x.ssv line 4, bound on system 'root' (level 0)"
    overridden: list[str] = field(default_factory=list)  # what it replaced


class _SspReader:
    """One SSP being read (see the module docstring); ``close()`` removes the FMUs' extracted descriptions."""

    def __init__(self, path: Path, say: Warn):
        self.path = path
        self.say = say
        self._open(path)
        self.ssd = parse_xml(self.ssd_path.read_bytes(), self.label)
        self._check_root()
        self.where = _Where(self.label)
        self.system = self._root_system()
        self.units_by_name: dict[str, Any] = {
            u.get("name"): u for u in self.ssd.iterfind(f"{q(SSD, 'Units')}/{q(SSC, 'Unit')}")
        }
        self.tree: Tree | None = None
        self.components: dict[str, dict[str, Any]] = {}  # instance → its scenario entry
        self.descriptions: dict[str, Any] = {}
        self.elements: dict[str, etree._Element] = {}
        self.values: dict[str, dict[str, tuple[Any, str]]] = {}  # instance → variable → (value, causality)
        self.bound: dict[Node, _Value] = {}  # every value bound, by node (system connector or variable)
        self.unfed: list[str] = []  # component variables connected to a system connector nothing sets
        self.edges: list[Edge] = []
        self.connections: list[dict[str, Any]] = []
        self.experiment: dict[str, Any] = {}
        self.extras: dict[str, Any] = {}

    def close(self) -> None:
        for desc in self.descriptions.values():
            desc.close()

    # ---- the archive and the system --------------------------------------------------------------------
    def _open(self, path: Path) -> None:
        """``.ssp`` (extracted safely), ``.ssd``, or a folder holding ``SystemStructure.ssd``."""
        if not path.exists():
            raise SspError(f"SSP file not found: {path}")
        self.digest_source = path
        if path.is_dir():
            self.ssd_path, self.label = path / "SystemStructure.ssd", str(path / "SystemStructure.ssd")
            self.digest_source = self.ssd_path
        elif path.suffix.lower() == ".ssd":
            self.ssd_path, self.label = path, str(path)
        else:
            tmp = tempfile.TemporaryDirectory(prefix=f"biouuv_ssp_{path.stem}_")
            _EXTRACTED.append(tmp)
            root_dir = Path(tmp.name)
            try:
                safe_extract(path, root_dir)
            except ArchiveError as exc:
                raise SspError(str(exc)) from None
            self.ssd_path, self.label = root_dir / "SystemStructure.ssd", f"{path}!SystemStructure.ssd"
        if not self.ssd_path.is_file():
            raise SspError(f"{path}: no SystemStructure.ssd at the top of the archive — not an SSP")

    def _check_root(self) -> None:
        """SSP 1.0's root element; schema problems and unknown annotation types are warnings."""
        ssd, label = self.ssd, self.label
        if local_name(ssd) != "SystemStructureDescription" or namespace(ssd) != SSD:
            raise SspError(f"{label}: the root element is <{ssd.tag}>, not ssd:SystemStructureDescription (SSP 1.0)")
        version = ssd.get("version", "")
        if not version.startswith("1."):
            self.say(f"{label}: SSP version '{version}' read as SSP 1.0 (unsupported parts are refused)")
        for problem in schema_problems(ssd, "SystemStructureDescription.xsd"):
            self.say(f"{label}: not valid against the SSP 1.0 schema: {problem}")
        known = {OSP_TYPE, BIOUUV_TYPE, BIOUUV_COMPONENT_TYPE}  # every other annotation type is ignored
        for ann in ssd.iter(q(SSC, "Annotation")):
            if ann.get("type") not in known:
                self.say(f"{label}: line {ann.sourceline}: ignored annotation of type '{ann.get('type')}'")

    def _root_system(self) -> etree._Element:
        """The root ``ssd:System`` (nested systems are flattened, :mod:`.hierarchy`); signal dictionaries are
        refused."""
        label = self.label
        system = self.ssd.find(q(SSD, "System"))
        if system is None:
            raise SspError(f"{label}: no ssd:System element")
        unsupported = []
        for tag in ("SignalDictionaryReference", "SignalDictionaries"):
            for el in self.ssd.iter(q(SSD, tag)):
                unsupported.append(f"signal dictionaries (<ssd:{tag}>, line {el.sourceline})")
        if unsupported:
            raise SspError(
                f"{label}: unsupported SSP feature(s): {'; '.join(unsupported)}. biouuv reads systems of FMU "
                "components connected directly or through system connectors"
            )
        return system

    # ---- components --------------------------------------------------------------------------------------
    def read_components(self) -> None:
        """Each ``ssd:Component`` of the system and of every system nested in it: an FMU (co-simulation)
        inside the archive, named as an identifier (:func:`.hierarchy.read_tree`)."""
        tree = self.tree = read_tree(self.system, self.label, self._check_component)
        for message in tree.renamed:
            self.say(message)
        for path, system in tree.systems.items():
            inner = [ref for kind, ref in tree.members[path].values() if kind == "component"]
            if path and inner:
                self.say(
                    f"{self.label}: line {system.sourceline}: nested system '{tree.system_name(path)}' flattened: "
                    f"its components are the instances {', '.join(inner)}"
                )
        for name, el in tree.component_elements.items():
            at = f"{self.label}: line {el.sourceline}"
            source = el.get("source")
            if not source:
                raise SspError(f"{at}: component '{el.get('name') or ''}' has no source")
            fmu_path = _inside(self.ssd_path.parent, source, at, "component source")
            self.descriptions[name] = _load_description(fmu_path, at, el.get("name") or "")
            self.elements[name] = el
            self.where.components[name] = el.sourceline
            self.components[name] = self._component_entry(el, fmu_path)
        self.values = {n: {} for n in self.components}

    def _check_component(self, el: etree._Element) -> None:
        """Refuse an element biouuv cannot run: not a Component, not an FMU, model exchange only."""
        at = f"{self.label}: line {el.sourceline}"
        if local_name(el) != "Component":
            raise SspError(f"{at}: unsupported element <{local_name(el)}> in the system")
        ssp_name = el.get("name") or ""
        kind = el.get("type", FMU_TYPE)
        if kind != FMU_TYPE:
            raise SspError(
                f"{at}: component '{ssp_name}' is of type '{kind}'; biouuv supports only FMU components "
                f"({FMU_TYPE}) — unsupported feature"
            )
        if el.get("implementation", "any") == "ModelExchange":
            raise SspError(
                f"{at}: component '{ssp_name}' asks for the model-exchange implementation; biouuv runs "
                "co-simulation FMUs only — unsupported feature"
            )

    def _component_entry(self, el: etree._Element, fmu_path: Path) -> dict[str, Any]:
        """The scenario's ``components.<name>`` entry: FMU, description, OSP step hint, our guard options."""
        spec: dict[str, Any] = {"fmu": str(fmu_path)}
        if el.get("description"):
            spec["description"] = el.get("description")
        for ann in annotations_of(el):
            if ann.get("type") == OSP_TYPE:
                hint = ann.find(q(OSP, "StepSizeHint"))
                if hint is not None and hint.get("value"):
                    spec["step"] = xml_float(hint, "value", self.label)
            elif ann.get("type") == BIOUUV_COMPONENT_TYPE:
                extra = biouuv_payload(ann, self.label)
                for key in COMPONENT_EXTRAS:
                    if key in extra and key in COMPONENT_KEYS:
                        spec[key] = extra[key]
        return spec

    def check_connectors(self) -> None:
        """Connector types and units must match the FMUs (no unit conversion defined in the SSD)."""
        for name, el in self.elements.items():
            desc = self.descriptions[name]
            for con in el.iterfind(f"{q(SSD, 'Connectors')}/{q(SSD, 'Connector')}"):
                cname = con.get("name")
                var = desc.variables.get(cname)
                at = f"{self.label}: line {con.sourceline}: connector {name}.{cname}"
                if var is None:
                    raise SspError(f"{at}: the FMU {desc.path.name} has no variable '{cname}'")
                typed = [c for c in con if isinstance(c.tag, str) and namespace(c) == SSC]
                if not typed:
                    continue
                kind = local_name(typed[0])
                if not connector_matches(kind, var):
                    raise SspError(f"{at} is declared {kind} but the FMU variable is {var.fmi_type}")
                unit = typed[0].get("unit")
                converts = kind == "Real" and unit and var.unit and unit != var.unit
                if converts and _ssd_unit_factor(unit, var, self.units_by_name) != (1.0, 0.0):
                    raise SspError(
                        f"{at} declares unit '{unit}' but the FMU variable is in '{var.unit}': unit "
                        "conversion defined in the SSD is not supported; declare the FMU's unit"
                    )

    # ---- parameters ---------------------------------------------------------------------------------------
    def read_parameters(self) -> None:
        """Parameter bindings on systems and components, at every level: ``.ssv`` files and inline parameter
        values, with a ``prefix``, a parameter mapping and units. SSP 1.0 §5.3.4: a binding on an enclosing
        element takes precedence over one on an element inside it, so the bindings are applied inside out —
        a component's before its system's, a nested system's before the system holding it; on one element,
        in the order written (a later binding wins)."""
        self._bind_system(())

    def _bind_system(self, path: tuple[str, ...]) -> None:
        tree = self._tree
        for kind, ref in tree.members[path].values():
            if kind == "component":
                self._bindings_of(self.elements[ref], ("c", ref))
            else:
                self._bind_system(ref)
        self._bindings_of(tree.systems[path], ("s", path))

    def _owner_text(self, owner: tuple) -> str:
        tree = self._tree
        if owner[0] == "c":
            return f"component '{tree.component_name(owner[1])}' (level {len(tree.component_system[owner[1]]) + 1})"
        return f"system '{tree.system_name(owner[1])}' (level {len(owner[1])})"

    def _bindings_of(self, el: etree._Element, owner: tuple) -> None:
        for b in el.iterfind(f"{q(SSD, 'ParameterBindings')}/{q(SSD, 'ParameterBinding')}"):
            at = f"{self.label}: line {b.sourceline}"
            if b.get("type", PARAMETER_SET_TYPE) != PARAMETER_SET_TYPE:
                raise SspError(
                    f"{at}: parameter binding of type '{b.get('type')}': only SSV parameter sets are supported"
                )
            if b.get("sourceBase", "SSD") != "SSD":
                raise SspError(f"{at}: sourceBase='{b.get('sourceBase')}' is not supported (only 'SSD')")
            prefix = b.get("prefix", "")
            mapping = self._mapping(b, at)
            if b.get("source"):
                self._bind_file(owner, b.get("source"), prefix, at, mapping)
            inline = b.find(q(SSD, "ParameterValues"))
            for pset in [] if inline is None else inline.findall(q(SSV, "ParameterSet")):
                items = _mapped(_parameter_set(pset, self.label), mapping)
                self._bind(owner, items, prefix, self.label, self._units_with(pset))

    def _mapping(self, binding: etree._Element, at: str) -> dict[str, list[tuple[str, Transform | None]]] | None:
        """The binding's ``ssd:ParameterMapping`` (SSP 1.0 §5.3.5; an ``.ssm`` file or inline): parameter name
        → [(target name, transformation or None)] (linear, Boolean, integer or enumeration mapping,
        :mod:`.transforms`); None without a mapping."""
        el = binding.find(q(SSD, "ParameterMapping"))
        if el is None:
            return None
        if el.get("source"):
            ssm_path = _inside(self.ssd_path.parent, el.get("source"), at, "parameter mapping")
            label = f"{self.label.rsplit('!', 1)[0]}!{el.get('source')}" if "!" in self.label else str(ssm_path)
            root = parse_xml(ssm_path.read_bytes(), label)
        else:
            label, root = self.label, el.find(q(SSM, "ParameterMapping"))
            if root is None:
                raise SspError(f"{at}: a ParameterMapping without a source needs an inline ssm:ParameterMapping")
        entries: dict[str, list[tuple[str, Transform | None]]] = {}
        for entry in root.iterfind(q(SSM, "MappingEntry")):
            source, target = entry.get("source"), entry.get("target")
            if not source or not target:
                raise SspError(f"{label}: line {entry.sourceline}: a mapping entry needs a source and a target")
            entries.setdefault(source, []).append((target, transformation_of(entry, label)))
        return entries

    def _bind_file(self, owner: tuple, source: str, prefix: str, at: str, mapping: dict | None = None) -> None:
        """The parameter values of the ``.ssv`` file ``source`` (through ``mapping``, if the binding has one)."""
        ssv_path = _inside(self.ssd_path.parent, source, at, "parameter file")
        label = f"{self.label.rsplit('!', 1)[0]}!{source}" if "!" in self.label else str(ssv_path)
        ssv = parse_xml(ssv_path.read_bytes(), label)
        for problem in schema_problems(ssv, "SystemStructureParameterValues.xsd"):
            self.say(f"{label}: not valid against the SSP 1.0 schema: {problem}")
        for ann in ssv.iter(q(SSC, "Annotation")):
            self.say(f"{label}: line {ann.sourceline}: ignored annotation of type '{ann.get('type')}'")
        self._bind(owner, _mapped(_parameter_set(ssv, label), mapping), prefix, label, self._units_with(ssv))

    def _units_with(self, pset: etree._Element) -> dict[str, Any]:
        """The SSD's unit definitions, overridden by those of a parameter set."""
        return {
            **self.units_by_name,
            **{u.get("name"): u for u in pset.iterfind(f"{q(SSV, 'Units')}/{q(SSC, 'Unit')}")},
        }

    def _bind(self, owner: tuple, items: list, prefix: str, label: str, set_units: dict) -> None:
        """Record each parameter value for what it names: a component variable, or a system connector (names
        matching nothing are ignored with a warning, as SSP allows)."""
        tree = self._tree
        for pname, kind, value, unit, line in items:
            if prefix and not pname.startswith(prefix):
                continue
            full = pname[len(prefix) :]
            at = f"{label}: line {line}"
            node = ("c", owner[1], full) if owner[0] == "c" else resolve_name(tree, owner[1], full)
            if node is None:
                where = tree.system_name(owner[1])
                self.say(f"{at}: parameter '{pname}' names nothing in system '{where}': ignored (as SSP allows)")
                continue
            source = f"{label.rsplit('!', 1)[-1]} line {line}, bound on {self._owner_text(owner)}"
            bound = _Value(value, kind, unit, set_units, source)
            if node[0] == "c":
                self._set_variable(node[1], node[2], bound, at, pname)
                continue
            connector = tree.connectors[(node[1], node[2])]
            if connector.kind in ("output", "calculatedParameter"):
                self.say(f"{at}: {tree.node_name(node)} is an {connector.kind} connector: value ignored")
                continue
            declared = fold_type(connector.type)
            if declared and declared != kind and not (declared == "Real" and kind == "Integer"):
                raise SspError(
                    f"{at}: parameter '{pname}' is {with_article(kind)} value, but the connector "
                    f"{tree.node_name(node)} (line {connector.line}) is declared {connector.type}"
                )
            old = self.bound.get(node)
            if old is not None:
                bound.overridden = [*old.overridden, f"{old.value} ({old.source})"]
            self.bound[node] = bound

    def _set_variable(self, inst: str, var_name: str, bound: _Value, at: str, pname: str) -> bool:
        """Set ``inst.var_name`` to ``bound`` (converted to the variable's unit; an enumeration item name to its
        value); a variable the FMU lacks, or that is neither a parameter nor an input, is ignored with a
        warning."""
        var = self.descriptions[inst].variables.get(var_name)
        if var is None:
            self.say(f"{at}: component '{inst}' has no variable '{var_name}': parameter ignored (as SSP allows)")
            return False
        if var.causality not in ("parameter", "input"):
            self.say(f"{at}: {inst}.{var_name} is {var.causality}, not a parameter or input: value ignored")
            return False
        value = bound.value
        if bound.kind == "Enumeration":
            items = _enum_items(self.descriptions[inst], var)
            if items is None:
                raise SspError(f"{at}: parameter '{pname}' is an enumeration item, {inst}.{var_name} is {var.fmi_type}")
            if value not in items:
                raise SspError(
                    f"{at}: parameter '{pname}': '{value}' is no item of {inst}.{var_name}'s enumeration "
                    f"({', '.join(items)})"
                )
            value = items[value]
        unit = bound.unit
        if unit and var.type == "Real" and unit != var.unit:
            conversion = _ssd_unit_factor(unit, var, bound.units)
            if conversion is None:
                raise SspError(
                    f"{at}: parameter '{pname}' is given in '{unit}', which cannot be converted to "
                    f"{inst}.{var_name}'s unit '{var.unit}'"
                )
            value = conversion[0] * value + conversion[1]
        node = ("c", inst, var_name)
        if node in self.bound:
            old = self.bound[node]
            bound.overridden = [*old.overridden, f"{old.value} ({old.source})"]
        self.bound[node] = _Value(value, bound.kind, None, bound.units, bound.source, bound.overridden)
        self.values[inst][var_name] = (value, var.causality)
        return True

    # ---- connections ------------------------------------------------------------------------------------
    @property
    def _tree(self) -> Tree:
        assert self.tree is not None, "read_components first"
        return self.tree

    def read_connections(self) -> None:
        """Every connection of every system (either direction), followed through system connectors
        (:func:`.hierarchy.chains`): a chain from a component's output is a connection of the flat system
        (its transformations and unit conversions composed); one from a system connector gives the variable
        it reaches the connector's bound value (which wins over a binding on the variable itself: the
        connection says what the variable is)."""
        tree = self._tree

        def causality_of(inst: str, var_name: str, at: str) -> str:
            var = self.descriptions[inst].variables.get(var_name)
            if var is None:
                raise SspError(f"{at}: the connection names no variable {inst}.{var_name}")
            return var.causality

        self.edges = read_edges(tree, causality_of)
        for edge in self.edges:
            self._check_edge_types(edge)
        fed = {e.target: e for e in self.edges}
        for node, bound in self.bound.items():
            if node[0] == "s" and node in fed:
                self.say(
                    f"{fed[node].at}: {tree.node_name(node)} is fed by {tree.node_name(fed[node].source)}: the value "
                    f"{bound.value} bound to it ({bound.source}) is not used"
                )
        for chain in chains(tree, self.edges):
            if chain[0].source[0] == "c":
                self._component_connection(chain)
            else:
                self._connector_value(chain)
        reached = reaches(self.edges)
        for node, bound in self.bound.items():
            if node[0] == "s" and node not in fed and not reached.get(node):
                self.say(
                    f"{self.label}: line {tree.connectors[(node[1], node[2])].line}: {tree.node_name(node)} = "
                    f"{bound.value} ({bound.source}) reaches no component: the value is not used"
                )

    def _var(self, node: Node) -> Any:
        return self.descriptions[node[1]].variables[node[2]]

    def _check_edge_types(self, edge: Edge) -> None:
        """A system connector's declared type must fit what it is connected to (SSP 1.0 §5.2.4)."""
        tree = self._tree
        ends = [(n, tree.connectors[(n[1], n[2])] if n[0] == "s" else None) for n in (edge.source, edge.target)]
        (a, ca), (b, cb) = ends
        if ca is not None and cb is not None:
            if ca.type and cb.type and fold_type(ca.type) != fold_type(cb.type):
                raise SspError(
                    f"{edge.at}: {tree.node_name(a)} is declared {ca.type} but {tree.node_name(b)} {cb.type}"
                )
            return
        for (n, c), (m, _) in ((ends[0], ends[1]), (ends[1], ends[0])):
            if c is not None and c.type and m[0] == "c" and not connector_matches(c.type, self._var(m)):
                raise SspError(
                    f"{edge.at}: system connector {tree.node_name(n)} is declared {c.type} but {m[1]}.{m[2]} is "
                    f"{self._var(m).fmi_type}"
                )

    def _component_connection(self, chain: list[Edge]) -> None:
        """A chain from a component's variable to another's: one connection of the flat system."""
        first, last = chain[0], chain[-1]
        src_i, dst_i = first.source[1], last.target[1]
        src, dst = self._var(first.source), self._var(last.target)
        if len(chain) == 1:
            transform = self._transformation(first, (src_i, src), (dst_i, dst))
        elif src.type == "Real":
            factor, offset = self._affine(chain, src.unit_base, f"{src_i}.{src.name}")
            transform = {"convert_units": False}
            if (factor, offset) != (1.0, 0.0):
                transform.update(factor=factor, offset=offset)
        else:
            transforms = [e.transform for e in chain if e.transform is not None]
            table = self._table(transforms, (src_i, src), (dst_i, dst)) if transforms else []
            transform = {"map": table} if table else {}
        self.connections.append({"from": f"{src_i}.{src.name}", "to": f"{dst_i}.{dst.name}", **transform})
        self.where.connections.append(last.line)

    def _transformation(self, edge: Edge, source: tuple[str, Any], target: tuple[str, Any]) -> dict[str, Any]:
        """A direct connection's transformation (SSP 1.0 §5.3.3) as the scenario's keys: a linear one as
        ``factor``/``offset`` (unless ``suppressUnitConversion``, applied to the value converted to the target's
        unit, as our export writes it), a mapping one as ``map``."""
        from biouuv.cosim.graph import unit_conversion

        (src_i, src), (dst_i, dst) = source, target
        if not edge.suppress_units and src.type == "Real" and unit_conversion(src, dst) is None:
            raise SspError(
                f"{edge.at}: {src_i}.{src.name} is in '{src.unit}', {dst_i}.{dst.name} in '{dst.unit}': "
                "the units measure different quantities"
            )
        result: dict[str, Any] = {"convert_units": False} if edge.suppress_units else {}
        t = edge.transform
        if t is None:
            return result
        check_valid_for(t, _value_type(src), f"the connection from {src_i}.{src.name}")
        if t.kind == "linear":
            result["factor"], result["offset"] = t.factor, t.offset
            return result
        table = self._table([t], source, target)
        return {**result, "map": table} if table else result

    def _table(self, transforms: list[Transform], source: tuple[str, Any], target: tuple[str, Any]) -> list:
        """The mapping transformations of a chain as one table of values ([[source, target], ...]); an
        enumeration mapping goes from item names to values through both FMUs' enumeration types."""
        (src_i, src), (dst_i, dst) = source, target
        kind = _value_type(src)
        for t in transforms:
            check_valid_for(t, kind, f"the connection from {src_i}.{src.name}")
        if {t.kind for t in transforms} == {"linear"}:
            raise SspError(f"{transforms[0].where}: a linear transformation on a {src.fmi_type} connection")
        kinds = {t.kind for t in transforms}
        if "enumeration" not in kinds:
            if len(kinds) > 1:
                raise SspError(f"{transforms[0].where}: different kinds of mapping along one chain of connections")
            return [list(pair) for pair in compose_tables([t.table for t in transforms])]
        if kinds != {"enumeration"}:
            raise SspError(f"{transforms[0].where}: an enumeration mapping and an integer one along one chain")
        src_items = _enum_items(self.descriptions[src_i], src)
        dst_items = _enum_items(self.descriptions[dst_i], dst)
        if src_items is None or dst_items is None:
            which = f"{src_i}.{src.name}" if src_items is None else f"{dst_i}.{dst.name}"
            raise SspError(f"{transforms[0].where}: an enumeration mapping needs enumerations; {which} is none")
        names = dict(compose_tables([t.table for t in transforms]))
        for name, mapped in names.items():
            if name not in src_items or mapped not in dst_items:
                wrong, where = (name, src) if name not in src_items else (mapped, dst)
                raise SspError(f"{transforms[0].where}: '{wrong}' is no item of {where.name}'s enumeration")
        table = []
        for name, value in src_items.items():
            mapped = names.get(name, name)
            if mapped in dst_items and dst_items[mapped] != value:
                table.append([value, dst_items[mapped]])
        return table

    def _node_base(self, node: Node) -> tuple | None:
        """The unit (SI exponents, factor, offset) of a connection end, None when it declares none."""
        if node[0] == "c":
            return self._var(node).unit_base
        unit = self._tree.connectors[(node[1], node[2])].unit
        return _unit_base(unit, self.units_by_name) if unit else None

    def _affine(self, chain: list[Edge], base: tuple | None, what: str) -> tuple[float, float]:
        """(factor, offset) of a chain of Real connections: at each end, the value is converted to that end's
        unit (unless the connection suppresses it; an end without a unit keeps the unit it gets), then the
        connection's linear transformation applied (SSP 1.0 §5.3.3)."""
        a, b = 1.0, 0.0
        for edge in chain:
            end = self._node_base(edge.target)
            if not edge.suppress_units and base is not None and end is not None:
                conversion = _convert(base, end)
                if conversion is None:
                    raise SspError(
                        f"{edge.at}: {what} reaches {self._tree.node_name(edge.target)} in a unit of a different "
                        "quantity"
                    )
                a, b = conversion[0] * a, conversion[0] * b + conversion[1]
            if edge.transform is not None:
                check_valid_for(edge.transform, "Real", what)
                a, b = edge.transform.factor * a, edge.transform.factor * b + edge.transform.offset
            if end is not None:
                base = end
        return a, b

    def _connector_value(self, chain: list[Edge]) -> None:
        """A chain from a system connector nothing feeds: its bound value, through the chain's
        transformations, becomes the start value (input) or value (parameter) of the variable it reaches."""
        tree = self._tree
        start, last = chain[0].source, chain[-1]
        inst, var_name = last.target[1], last.target[2]
        bound = self.bound.get(start)
        if bound is None:
            self.unfed.append(f"{inst}.{var_name}")
            self.say(
                f"{last.at}: {inst}.{var_name} is connected to {tree.node_name(start)}, which nothing feeds and no "
                "binding sets: it keeps its own start value"
            )
            return
        value = bound.value
        if bound.kind == "Real":
            base = _unit_base(bound.unit, bound.units) if bound.unit else self._node_base(start)
            a, b = self._affine(chain, base, tree.node_name(start))
            value = a * value + b
        else:
            for edge in chain:
                if edge.transform is not None:
                    check_valid_for(edge.transform, bound.kind, tree.node_name(start))
                    if edge.transform.kind == "integer" and bound.kind == "Enumeration":
                        raise SspError(
                            f"{edge.transform.where}: an integer mapping on the enumeration value of "
                            f"{tree.node_name(start)} (an item name here): use an EnumerationMappingTransformation"
                        )
                    value = edge.transform.apply(value)
        lines = ", ".join(str(e.line) for e in chain)
        via = _Value(
            value,
            bound.kind,
            None,
            bound.units,
            f"{tree.node_name(start)} = {bound.value} ({bound.source}), through the connection(s) at "
            f"{self.label.rsplit('!', 1)[-1]} line {lines}",
        )
        node = ("c", inst, var_name)
        old = self.bound.get(node)
        changed = self._set_variable(inst, var_name, via, last.at, tree.node_name(start))
        if changed and old is not None and old.value != self.bound[node].value:
            self.say(
                f"{last.at}: {inst}.{var_name} = {self.bound[node].value} from {tree.node_name(start)} (connected) "
                f"replaces {old.value} ({old.source})"
            )

    def describe_start_values(self) -> list[str]:
        """The start values and parameter values the SSP binds, each with its source (``--plan``)."""
        tree = self.tree
        if tree is None:
            return []
        reached = reaches(self.edges)
        lines = [
            "start values from the SSP (SSP 1.0 §5.3.4: a binding on an enclosing element wins over one on an "
            "element inside it; a value reaching a variable through a connection wins over a binding on it):"
        ]
        for node, bound in self.bound.items():
            if node[0] == "s":
                kind = tree.connectors[(node[1], node[2])].kind
                targets = [f"{n[1]}.{n[2]}" for n in reached.get(node, [])]
                goes = f"reaches {', '.join(targets)}" if targets else "reaches no component"
                name = f"system connector {tree.node_name(node)} ({kind})"
            else:
                var = self._var(node)
                name = f"{node[1]}.{node[2]} ({var.causality}{', ' + var.unit if var.unit else ''})"
                goes = ""
            unit = f" {bound.unit}" if bound.unit else ""
            lines.append(f"  {name} = {bound.value!r}{unit}")
            lines.append(f"      from {bound.source}" + (f"; {goes}" if goes else ""))
            for old in bound.overridden:
                lines.append(f"      replaces {old}")
        for text in self.unfed:
            lines.append(f"  {text}: connected to a system connector nothing sets (keeps its own start value)")
        if len(lines) == 1:
            lines.append("  none")
        return lines

    # ---- experiment -------------------------------------------------------------------------------------
    def read_experiment(self, step: float | None, stop: float | None) -> None:
        """Start and stop from ``DefaultExperiment``, the base step from OSP's annotation (else ``step``, else
        the FMUs' smallest default step, else (stop − start)/500), the stop (else ``stop``, else the FMUs'
        largest), our annotation."""
        label, experiment = self.label, self.experiment
        exp_el = self.ssd.find(q(SSD, "DefaultExperiment"))
        base_step = None
        if exp_el is not None:
            self.where.experiment = exp_el.sourceline
            if exp_el.get("startTime") is not None:
                experiment["start"] = xml_float(exp_el, "startTime", label)
            if exp_el.get("stopTime") is not None:
                experiment["stop"] = xml_float(exp_el, "stopTime", label)
            base_step = self._osp_base_step(exp_el)
        for ann in annotations_of(self.ssd):
            if ann.get("type") == BIOUUV_TYPE:
                self.extras = biouuv_payload(ann, label)
                self.where.annotation = ann.sourceline
        descriptions = self.descriptions.values()
        fmu_steps = [d.default_step for d in descriptions if d.default_step]
        if base_step is None:
            base_step = step
        if base_step is None and fmu_steps:
            base_step = min(fmu_steps)
            self.say(
                f"{label}: the SSP names no step size: using {base_step:g} s, the smallest default step of its FMUs"
            )
        if "stop" not in experiment:
            fmu_stops = [
                float(d.model.defaultExperiment.stopTime)
                for d in descriptions
                if d.model.defaultExperiment is not None and d.model.defaultExperiment.stopTime
            ]
            if stop is not None:
                experiment["stop"] = stop
            elif fmu_stops:
                experiment["stop"] = max(fmu_stops)
                self.say(f"{label}: the SSP names no stop time: using {experiment['stop']:g} s from its FMUs")
            else:
                raise SspError(f"{label}: the SSP names no stop time: give one with --stop-time")
        if base_step is None:  # nothing names a step: as for one FMU alone (biouuv.cosim.single)
            from biouuv.cosim.single import DEFAULT_INTERVALS

            base_step = (experiment["stop"] - experiment.get("start", 0.0)) / DEFAULT_INTERVALS
            self.say(
                f"{label}: neither the SSP nor its FMUs name a step size: using (stop − start)/{DEFAULT_INTERVALS}"
                f" = {base_step:g} s (--step sets another)"
            )
        experiment["step"] = base_step

    def _osp_base_step(self, exp_el: etree._Element) -> float | None:
        """OSP's ``FixedStepAlgorithm baseStepSize`` (other OSP algorithms are ignored with a warning)."""
        base_step = None
        for ann in annotations_of(exp_el):
            if ann.get("type") != OSP_TYPE:
                continue
            for alg in ann.iterfind(f"{q(OSP, 'Algorithm')}/*"):
                if local_name(alg) == "FixedStepAlgorithm" and alg.get("baseStepSize"):
                    base_step = xml_float(alg, "baseStepSize", self.label)
                else:
                    self.say(
                        f"{self.label}: line {alg.sourceline}: OSP algorithm <{local_name(alg)}> ignored (biouuv "
                        "steps with a fixed base step)"
                    )
        return base_step

    # ---- the scenario document --------------------------------------------------------------------------
    def document(self) -> dict[str, Any]:
        """The scenario (as a YAML document would give it): the SSD's system plus our annotation's extras."""
        experiment, extras = dict(self.experiment), self.extras
        exp_extra = extras.get("experiment", {})
        for key in ("algorithm", "tolerance", "max_iterations", "record_interval"):
            if key in exp_extra:
                experiment[key] = exp_extra[key]
        components = {name: dict(spec) for name, spec in self.components.items()}
        for name, vals in self.values.items():
            params = {k: v for k, (v, c) in vals.items() if c == "parameter"}
            starts = {k: v for k, (v, c) in vals.items() if c == "input"}
            if params:
                components[name]["parameters"] = params
            if starts:
                components[name]["start"] = starts
        raw_name = str(extras.get("name") or self.ssd.get("name") or self.path.stem)
        doc: dict[str, Any] = {
            "name": raw_name
            if re.match(r"^[A-Za-z0-9_.\-]+$", raw_name)
            else re.sub(r"[^A-Za-z0-9_.\-]", "_", raw_name),
            "description": self.system.get("description") or "",
            "experiment": experiment,
            "components": components,
            "connections": self.connections,
        }
        for key in ("record", "events", "checks", "plots"):
            if key in extras:
                doc[key] = extras[key]
        return doc


def _load_description(fmu_path: Path, at: str, ssp_name: str) -> Any:
    from biouuv.cosim.fmu import FmuDescription, FmuError

    try:
        return FmuDescription.load(fmu_path)
    except FmuError as exc:
        raise SspError(f"{at}: component '{ssp_name}': {exc}") from None


def _inside(root: Path, reference: str, where: str, what: str) -> Path:
    """``reference`` (a relative URI from the SSD) as a file inside ``root``; refuses escapes and schemes."""
    parsed = urllib.parse.urlparse(reference)
    if parsed.scheme not in ("", "file") or parsed.netloc:
        raise SspError(f"{where}: {what} '{reference}' is not a file inside the archive (URI scheme/host refused)")
    rel = urllib.parse.unquote(parsed.path)
    pure = PurePosixPath(rel)
    if pure.is_absolute() or ".." in pure.parts or "\\" in rel:
        raise SspError(f"{where}: {what} '{reference}' points outside the archive (refused)")
    path = (root / Path(*pure.parts)).resolve()
    if not path.is_relative_to(root.resolve()):
        raise SspError(f"{where}: {what} '{reference}' points outside the archive (refused)")
    if not path.is_file():
        raise SspError(f"{where}: {what} '{reference}' is not in the archive")
    return path


#: SSV value types biouuv reads → how the text becomes a value (None: not a valid value)
_SSV_VALUES = {
    "Real": lambda text: v if math.isfinite(v := float(text)) else None,
    "Integer": int,
    "Boolean": lambda text: {"true": True, "1": True, "false": False, "0": False}.get(text),
    "String": str,
    "Enumeration": str,  # an item name, turned into the variable's value when bound
}


def _parameter_set(el: etree._Element, where: str) -> list[tuple[str, str, Any, str | None, int]]:
    """[(name, type, value, unit, line)] of an ``ssv:ParameterSet`` element."""
    if local_name(el) != "ParameterSet" or namespace(el) != SSV:
        raise SspError(f"{where}: expected an ssv:ParameterSet, found <{local_name(el)}>")
    result = []
    params = el.find(q(SSV, "Parameters"))
    for p in [] if params is None else params.findall(q(SSV, "Parameter")):
        name = p.get("name")
        typed = [c for c in p if isinstance(c.tag, str) and namespace(c) == SSV and local_name(c) != "Annotations"]
        if not name or len(typed) != 1:
            raise SspError(f"{where}: line {p.sourceline}: a parameter needs a name and exactly one typed value")
        t = typed[0]
        kind, text = local_name(t), t.get("value")
        if text is None:
            raise SspError(f"{where}: line {t.sourceline}: parameter '{name}' has no value")
        if kind not in _SSV_VALUES:
            raise SspError(
                f"{where}: line {t.sourceline}: parameter '{name}' is of type {kind}; biouuv supports Real, "
                "Integer, Boolean, String and Enumeration parameter values (unsupported feature)"
            )
        try:
            value = _SSV_VALUES[kind](text)
        except ValueError:
            value = None
        if value is None:
            raise SspError(f"{where}: line {t.sourceline}: parameter '{name}': '{text}' is not a valid {kind}")
        result.append((name, kind, value, t.get("unit") if kind == "Real" else None, p.sourceline))
    return result


def _mapped(items: list, mapping: dict[str, list[tuple[str, Transform | None]]] | None) -> list:
    """Parameter set ``items`` renamed by a parameter mapping: each mapped parameter goes to every target of
    its entries, through the entry's transformation (linear for Real, a table for Boolean, Integer and
    Enumeration values; :mod:`.transforms`); unmapped ones keep their names."""
    if mapping is None:
        return items
    result = []
    for name, kind, value, unit, line in items:
        for target, t in mapping.get(name, [(name, None)]):
            mapped = value
            if t is not None:
                check_valid_for(t, kind, f"parameter '{name}'")
                if t.kind == "integer" and kind == "Enumeration":
                    raise SspError(
                        f"{t.where}: an integer mapping on the enumeration parameter '{name}' (its value is an item "
                        "name): use an EnumerationMappingTransformation"
                    )
                mapped = t.apply(value)
            result.append((target, kind, mapped, unit, line))
    return result


def _value_type(var: Any) -> str:
    """The SSV/SSC value type of an FMU variable: Real, Integer, Boolean, String, Binary or Enumeration."""
    return "Enumeration" if var.fmi_type == "Enumeration" else var.type


def _enum_items(desc: Any, var: Any) -> dict[str, int] | None:
    """An Enumeration variable's items (name → value) from its FMU's type definition; None for others."""
    if var.fmi_type != "Enumeration":
        return None
    for v in desc.model.modelVariables:
        if v.name == var.name and v.declaredType is not None:
            return {item.name: int(item.value) for item in v.declaredType.items}
    return None


def _unit_base(unit: str, units_by_name: dict[str, Any]) -> tuple | None:
    """(SI exponents, factor, offset) of ``unit``: its ``ssc:Unit`` definition, else our table; None if
    unknown."""
    from biouuv import units

    el = units_by_name.get(unit)
    if el is not None and el.find(q(SSC, "BaseUnit")) is not None:
        b = el.find(q(SSC, "BaseUnit"))
        exps = tuple(int(b.get(s, 0)) for s in units.BASE_UNITS)
        return exps, xml_float(b, "factor", "unit definition", 1.0), xml_float(b, "offset", "unit definition", 0.0)
    try:
        exps, factor = units.parse_unit(unit)
    except units.UnitError:
        return None
    return tuple(exps), factor, 0.0


def _convert(source: tuple, target: tuple) -> tuple[float, float] | None:
    """(factor, offset) from a value in unit ``source`` to ``target`` (both (exponents, factor, offset), SI =
    factor·value + offset); None when they measure different quantities."""
    if tuple(source[0]) != tuple(target[0]):
        return None
    return source[1] / target[1], (source[2] - target[2]) / target[1]


def connector_matches(kind: str, var: Any) -> bool:
    """An ``ssc:`` connector type (SSP 1.0 §5.2.4: Real, Integer, Boolean, String, Enumeration, Binary; the
    FMI 3 names Float64, Int32, … that SSP 2.0 adds) fits the FMU variable: by its declared type, not the
    folded one, so that an Enumeration connector fits an Enumeration variable (and no plain integer)."""
    if kind == "Enumeration" or var.fmi_type == "Enumeration":
        return kind == var.fmi_type
    if kind in ("Real", "Integer"):
        return var.type == kind
    return kind == var.fmi_type or (kind in ("Boolean", "String", "Binary") and var.type == kind)


def _ssd_unit_factor(unit: str, var: Any, units_by_name: dict[str, Any]) -> tuple[float, float] | None:
    """(factor, offset) from an SSD connector unit to the FMU variable's unit (None: not comparable)."""
    from biouuv import units

    el = units_by_name.get(unit)
    if el is not None and el.find(q(SSC, "BaseUnit")) is not None:
        b = el.find(q(SSC, "BaseUnit"))
        exps = tuple(int(b.get(s, 0)) for s in units.BASE_UNITS)
        f_src, o_src = xml_float(b, "factor", "unit definition", 1.0), xml_float(b, "offset", "unit definition", 0.0)
    else:
        try:
            exps, f_src = units.parse_unit(unit)
        except units.UnitError:
            return None
        o_src = 0.0
    if var.unit_base is None:
        return None
    e_dst, f_dst, o_dst = var.unit_base
    if tuple(exps) != tuple(e_dst):
        return None
    return f_src / f_dst, (o_src - o_dst) / f_dst


def _to_scenario(doc: dict, reader: _SspReader, overrides: list[str]) -> Scenario:
    """Validate ``doc`` with the scenario loader (one schema for YAML and SSP), then point the scenario's
    file and lines at the SSD."""
    label, where = reader.label, reader.where
    tmp = tempfile.TemporaryDirectory(prefix="biouuv_ssp_scenario_")
    _EXTRACTED.append(tmp)
    yaml_path = Path(tmp.name) / "scenario.yaml"
    yaml_path.write_text(yaml.safe_dump(doc, sort_keys=False, allow_unicode=True), encoding="utf-8")
    try:
        scenario = load_scenario(yaml_path, overrides)
    except ScenarioError as exc:
        if exc.file == "--set" or str(exc.file) == "--set":
            raise
        raise SspError(exc.detail, label, _line_for(exc.key, where) or None, exc.key) from None
    scenario.path = Path(label)
    scenario.sha256 = hashlib.sha256(reader.digest_source.read_bytes()).hexdigest()
    for name, comp in scenario.components.items():
        line = where.components.get(name, 0)
        comp.line = line
        comp.parameter_lines = dict.fromkeys(comp.parameter_lines, line)
        comp.start_lines = dict.fromkeys(comp.start_lines, line)
        comp.key_lines = dict.fromkeys(comp.key_lines, line)
    for conn, line in zip(scenario.connections, where.connections, strict=False):
        conn.line = line
    for ev in scenario.events:
        ev.line = where.annotation
        ev.value_lines = dict.fromkeys(ev.value_lines, where.annotation)
    for item in (*scenario.checks, *scenario.plots):
        item.line = where.annotation
    scenario.record_line = where.annotation
    scenario.lines = {"experiment": where.experiment, "components": min(where.components.values(), default=0)}
    return scenario


def _line_for(key: str, where: _Where) -> int:
    if key.startswith("components."):
        return where.components.get(key.split(".")[1], 0)
    m = re.match(r"connections\[(\d+)\]", key)
    if m and int(m.group(1)) < len(where.connections):
        return where.connections[int(m.group(1))]
    if key.startswith("experiment"):
        return where.experiment
    return where.annotation
