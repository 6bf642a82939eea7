"""SSP export (``biouuv export-ssp``): a bound system written as an SSP 1.0 archive (see :mod:`biouuv.ssp`)."""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

from lxml import etree

from biouuv import __version__
from biouuv.outputs import atomic_output
from biouuv.ssp.common import (
    BIOUUV,
    BIOUUV_COMPONENT_TYPE,
    BIOUUV_TYPE,
    COMPONENT_EXTRAS,
    FMU_TYPE,
    NSMAP,
    OSP,
    OSP_TYPE,
    PARAMETER_SET_TYPE,
    SSC,
    SSD,
    SSV,
    SspError,
    Warn,
    num,
    q,
    warning_collector,
)

if TYPE_CHECKING:
    from biouuv.cosim.binding import BoundEvent, BoundSystem
    from biouuv.scenario import Scenario


@dataclass
class SspExport:
    """What :func:`export_ssp` wrote."""

    path: Path
    fmus: dict[str, str]  # instance → archive member of its FMU
    parameter_files: dict[str, str]  # instance → archive member of its .ssv
    record: list[str] = field(default_factory=list)  # the recorded Real signals (instance.variable)
    warnings: list[str] = field(default_factory=list)


def export_ssp(scenario: Scenario, out: Path | str, options: Any = None, warn: Warn | None = None) -> SspExport:
    """Write ``scenario`` as the SSP 1.0 archive ``out`` (see :mod:`biouuv.ssp`).

    ``options`` is a :class:`biouuv.cosim.engine.RunOptions` (FMU folder, build, step/stop/algorithm
    overrides). The scenario is bound to its FMUs first, exactly as ``biouuv run`` binds it, so an exported
    archive holds only consistent systems. Raises :class:`~biouuv.scenario.ScenarioError` for a bad scenario.
    """
    from biouuv.cosim.engine import RunOptions, bind_scenario

    warnings: list[str] = []
    system = bind_scenario(scenario, options or RunOptions(plot=False, progress=False))
    try:
        return write_ssp(system, Path(out), warning_collector(warnings, warn), warnings)
    finally:
        system.close()


def write_ssp(system: BoundSystem, out: Path, note: Warn, warnings: list[str]) -> SspExport:
    """The archive of ``system``: ``SystemStructure.ssd``, the FMUs and one ``.ssv`` per instance with values."""
    sc = system.scenario
    values, events = start_values_with_events(system)
    if events:
        listed = "; ".join(
            f"t = {ev.time:g} s {ev.action} {', '.join(str(t.ref) for t in ev.targets)}" for ev in events[:5]
        )
        note(
            f"{len(events)} timed event(s) ({listed}{'; ...' if len(events) > 5 else ''}) are kept "
            "only in the org.biouuv.scenario annotation: SSP has no timed events, so other tools (libcosim, "
            "fmpy) run the system WITHOUT them (events at the start time on unconnected variables are "
            "written as start values)"
        )
    for name, desc in system.descriptions.items():
        if desc.fmi_major != 2:
            note(f"component '{name}' is an FMI {desc.fmi_major}.0 FMU: SSP tools limited to FMI 2.0 cannot load it")
    members = _fmu_members(system)
    root = etree.Element(q(SSD, "SystemStructureDescription"), nsmap=NSMAP)
    root.set("version", "1.0")
    root.set("name", sc.name)
    root.set("generationTool", f"biouuv {__version__}")
    root.set("generationDateAndTime", datetime.now(UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z"))
    ssd_system = etree.SubElement(root, q(SSD, "System"), name=sc.name)
    if sc.description:
        ssd_system.set("description", " ".join(sc.description.split()))
    units: dict[str, tuple] = {}
    ssv_files = _components(system, etree.SubElement(ssd_system, q(SSD, "Elements")), members, units, values)
    _connections(system, ssd_system)
    if units:
        unit_list = etree.SubElement(root, q(SSD, "Units"))
        for unit_name, base in sorted(units.items()):
            _unit_element(unit_list, unit_name, base)
    _experiment(system, root, events)
    ssd_bytes = etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)
    with atomic_output(out) as partial, zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", ssd_bytes)
        written: set[str] = set()
        for name, member in members.items():
            if member not in written:
                zf.write(system.descriptions[name].path, member, compress_type=zipfile.ZIP_STORED)
                written.add(member)
        for member, (_, data) in ssv_files.items():
            zf.writestr(member, data)
    record = [t for t in system.record if system.variable(t)[1].type == "Real"]
    parameter_files = {instance: member for member, (instance, _) in ssv_files.items()}
    return SspExport(out, members, parameter_files, record, warnings)


def start_values_with_events(system: BoundSystem) -> tuple[dict[str, dict[str, Any]], list[BoundEvent]]:
    """Each instance's values with the events due at the start folded in, and the events that remain.

    An event at the start time (applied at the first communication point, t = start) on a variable no
    connection feeds (an unconnected input, a tunable parameter) is the same experiment as a start value: a
    ``set`` becomes that value, a ``bias`` is added to the value the variable starts with. Events on
    connected inputs, and later events, remain (SSP has no place for them)."""
    from biouuv.cosim.binding import BoundEvent
    from biouuv.cosim.manipulators import first_point_reached

    exp = system.experiment
    fed = {(c.target_instance, c.target.name) for c in system.connections}
    values = {name: dict(comp.values) for name, comp in system.components.items()}
    remaining: list[BoundEvent] = []
    for event in system.events:
        if first_point_reached(event.time, exp.start, exp.step) > 0:
            remaining.append(event)
            continue
        kept = []
        for target in event.targets:
            instance, var = target.ref.instance, target.variable
            current = values[instance].get(var.name, var.start)
            if (instance, var.name) in fed or (event.action == "bias" and current is None):
                kept.append(target)
            elif event.action == "set":
                values[instance][var.name] = target.value
            else:
                values[instance][var.name] = float(current) + float(target.value)
        if kept:
            remaining.append(BoundEvent(event.time, event.action, tuple(kept)))
    return values, remaining


def _fmu_members(system: BoundSystem) -> dict[str, str]:
    """Instance → archive member of its FMU (one member per distinct file)."""
    members: dict[str, str] = {}
    by_digest: dict[str, str] = {}
    used: set[str] = set()
    for name, desc in system.descriptions.items():
        member = by_digest.get(desc.sha256)
        if member is None:
            stem, n = desc.path.stem, 1
            member = f"resources/{desc.path.name}"
            while member in used:
                n += 1
                member = f"resources/{stem}_{n}.fmu"
            used.add(member)
            by_digest[desc.sha256] = member
        members[name] = member
    return members


def _components(
    system: BoundSystem,
    elements: etree._Element,
    members: dict[str, str],
    units: dict[str, tuple],
    values: dict[str, dict[str, Any]],
) -> dict[str, tuple[str, bytes]]:
    """One ``ssd:Component`` per instance (connectors, parameter binding, annotations); returns the ``.ssv``
    files (member → (instance, bytes)) and collects the units the connectors use."""
    connected: dict[str, set[str]] = {name: set() for name in system.descriptions}
    for c in system.connections:
        connected[c.source_instance].add(c.source.name)
        connected[c.target_instance].add(c.target.name)
    recorded: dict[str, set[str]] = {name: set() for name in system.descriptions}
    for text in system.record:
        inst, var = text.split(".", 1)
        recorded[inst].add(var)
    ssv_files: dict[str, tuple[str, bytes]] = {}
    for name, desc in system.descriptions.items():
        comp = system.scenario.components[name]
        el = etree.SubElement(elements, q(SSD, "Component"), name=name, type=FMU_TYPE, source=members[name])
        el.set("implementation", "CoSimulation")
        if comp.description:
            el.set("description", comp.description)
        connectors = etree.SubElement(el, q(SSD, "Connectors"))
        for var in desc.variables.values():
            # Only connected inputs: an unconnected input connector would be driven (with 0) by some tools.
            keep = (var.causality == "input" and var.name in connected[name]) or (
                var.causality == "output" and (var.name in connected[name] or var.name in recorded[name])
            )
            if not keep:
                continue
            con = etree.SubElement(connectors, q(SSD, "Connector"), name=var.name, kind=var.causality)
            if var.description:
                con.set("description", var.description)
            _type_element(con, var)
            if var.type == "Real" and var.unit and var.unit_base is not None:
                units.setdefault(var.unit, var.unit_base)
        if len(connectors) == 0:
            el.remove(connectors)
        if values[name]:
            member = f"resources/{name}.ssv"
            ssv_files[member] = (name, _parameter_set(system, name, values[name]))
            bindings = etree.SubElement(el, q(SSD, "ParameterBindings"))
            etree.SubElement(bindings, q(SSD, "ParameterBinding"), type=PARAMETER_SET_TYPE, source=member)
        _component_annotations(system, name, el)
    return ssv_files


def _parameter_set(system: BoundSystem, name: str, values: dict[str, Any]) -> bytes:
    """The ``.ssv`` of instance ``name``: its ``values`` (bound, in the FMU variables' own units)."""
    desc = system.descriptions[name]
    pset = etree.Element(q(SSV, "ParameterSet"), nsmap={"ssv": SSV, "ssc": SSC})
    pset.set("version", "1.0")
    pset.set("name", name)
    params = etree.SubElement(pset, q(SSV, "Parameters"))
    set_units: dict[str, tuple] = {}
    for var_name, value in values.items():
        var = desc.variables[var_name]
        p = etree.SubElement(params, q(SSV, "Parameter"), name=var_name)
        _value_element(p, var, value)
        if var.type == "Real" and var.unit and var.unit_base is not None:
            set_units.setdefault(var.unit, var.unit_base)
    if set_units:
        unit_list = etree.SubElement(pset, q(SSV, "Units"))
        for unit_name, base in sorted(set_units.items()):
            _unit_element(unit_list, unit_name, base)
    return etree.tostring(pset, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def _component_annotations(system: BoundSystem, name: str, el: etree._Element) -> None:
    """OSP's ``StepSizeHint`` for a multi-rate component; ours for the guard options."""
    bound = system.components[name]
    if bound.rate > 1:
        osp = _annotation(el, OSP_TYPE)
        etree.SubElement(osp, q(OSP, "StepSizeHint"), value=num(bound.rate * system.experiment.step))
    comp = system.scenario.components[name]
    extra = {}
    for key in COMPONENT_EXTRAS:  # how biouuv runs the component (not the system's meaning)
        value = getattr(comp, key, None)
        if value not in (None, False):
            extra[key] = value
    if extra:
        ann = _annotation(el, BIOUUV_COMPONENT_TYPE)
        etree.SubElement(ann, q(BIOUUV, "Component"), nsmap={"biouuv": BIOUUV}).text = json.dumps(extra)


def _connections(system: BoundSystem, ssd_system: etree._Element) -> None:
    """The connections; a unit conversion our master applies is written out as a linear transformation."""
    if not system.connections:
        return
    conns = etree.SubElement(ssd_system, q(SSD, "Connections"))
    for c in system.connections:
        con = etree.SubElement(
            conns,
            q(SSD, "Connection"),
            startElement=c.source_instance,
            startConnector=c.source.name,
            endElement=c.target_instance,
            endConnector=c.target.name,
        )
        if c.converts:
            # the conversion our master derives from the FMUs' units, made explicit for every tool
            con.set("suppressUnitConversion", "true")
            etree.SubElement(con, q(SSC, "LinearTransformation"), factor=num(c.factor), offset=num(c.offset))
        if c.mapping:  # SSP 1.0 §5.3.3 mapping transformations (Boolean, or integer values of Integer/Enumeration)
            kind = "BooleanMappingTransformation" if c.source.type == "Boolean" else "IntegerMappingTransformation"
            table = etree.SubElement(con, q(SSC, kind))
            for a, b in c.mapping:
                text = (lambda v: str(v).lower()) if kind.startswith("Boolean") else str
                etree.SubElement(table, q(SSC, "MapEntry"), source=text(a), target=text(b))


def _experiment(system: BoundSystem, root: etree._Element, events: list[BoundEvent]) -> None:
    """``DefaultExperiment`` with OSP's base step, and our ``org.biouuv.scenario`` annotation."""
    exp = system.experiment
    experiment = etree.SubElement(root, q(SSD, "DefaultExperiment"), startTime=num(exp.start), stopTime=num(exp.stop))
    osp = _annotation(experiment, OSP_TYPE)
    algorithm = etree.SubElement(osp, q(OSP, "Algorithm"))
    etree.SubElement(algorithm, q(OSP, "FixedStepAlgorithm"), baseStepSize=num(exp.step))
    ann = _annotation(root, BIOUUV_TYPE)
    payload = etree.SubElement(ann, q(BIOUUV, "Scenario"), nsmap={"biouuv": BIOUUV})
    payload.text = json.dumps(scenario_extras(system.scenario, exp.algorithm, events), indent=1)


def scenario_extras(scenario: Scenario, algorithm: str, events: list[BoundEvent] | None = None) -> dict[str, Any]:
    """The parts of a scenario SSP 1.0 cannot express, as plain JSON data (the ``org.biouuv.scenario``
    annotation): experiment settings beyond start/stop/step, record list, events (the bound ones, with
    values in the variables' units, when given), checks, plots."""
    if events is None:
        event_items = [
            {"time": ev.time, ev.action: {str(ref): value for ref, value in ev.values.items()}}
            for ev in scenario.events
        ]
    else:
        event_items = [{"time": ev.time, ev.action: {str(t.ref): t.value for t in ev.targets}} for ev in events]
    checks = []
    for c in scenario.checks:
        item = {"name": c.name, "signal": c.signal, c.metric: list(c.limit) if isinstance(c.limit, tuple) else c.limit}
        for key in ("reference", "denominator", "after", "before", "tolerance", "initial"):
            value = getattr(c, key)
            if value is not None:
                item[key] = value
        if not c.required:
            item["required"] = False
        if c.description:
            item["description"] = c.description
        checks.append(item)
    plots = []
    for p in scenario.plots:
        item = {"title": p.title, "signals": list(p.signals)}
        if p.ylabel:
            item["ylabel"] = p.ylabel
        if p.file:
            item["file"] = p.file
        if p.scale != 1.0:
            item["scale"] = p.scale
        if p.x:
            item["x"] = p.x
        if p.xlabel:
            item["xlabel"] = p.xlabel
        plots.append(item)
    experiment: dict[str, Any] = {
        "algorithm": algorithm,
        "tolerance": scenario.tolerance,
        "max_iterations": scenario.max_iterations,
    }
    if scenario.record_interval is not None:
        experiment["record_interval"] = scenario.record_interval
    extras: dict[str, Any] = {"format": 1, "name": scenario.name, "experiment": experiment}
    if scenario.record is not None:
        extras["record"] = list(scenario.record)
    for key, value in (("events", event_items), ("checks", checks), ("plots", plots)):
        if value:
            extras[key] = value
    return extras


# ---- typed elements ------------------------------------------------------------------------------------
def _type_element(parent: etree._Element, var: Any) -> None:
    """The connector type (``ssc:Real unit=…`` …) of an FMU variable (FMI 3 types folded onto SSP 1.0's)."""
    kind = var.type
    if kind == "Real":
        el = etree.SubElement(parent, q(SSC, "Real"))
        if var.unit:
            el.set("unit", var.unit)
    elif kind in ("Integer", "Boolean", "String"):
        etree.SubElement(parent, q(SSC, kind))
    else:
        raise SspError(f"variable '{var.name}' of type {var.fmi_type} has no SSP 1.0 connector type")


def _unit_element(parent: etree._Element, name: str, base: tuple) -> None:
    from biouuv.units import BASE_UNITS

    exps, factor, offset = base
    unit = etree.SubElement(parent, q(SSC, "Unit"), name=name)
    b = etree.SubElement(unit, q(SSC, "BaseUnit"))
    for symbol, e in zip(BASE_UNITS, exps, strict=True):
        if e:
            b.set(symbol, str(int(e)))
    if factor != 1.0:
        b.set("factor", num(factor))
    if offset != 0.0:
        b.set("offset", num(offset))


def _value_element(parent: etree._Element, var: Any, value: Any) -> None:
    kind = var.type
    if kind == "Real":
        el = etree.SubElement(parent, q(SSV, "Real"), value=num(value))
        if var.unit:
            el.set("unit", var.unit)
    elif kind == "Integer":
        etree.SubElement(parent, q(SSV, "Integer"), value=str(int(value)))
    elif kind == "Boolean":
        etree.SubElement(parent, q(SSV, "Boolean"), value="true" if value else "false")
    elif kind == "String":
        etree.SubElement(parent, q(SSV, "String"), value=str(value))
    else:
        raise SspError(f"parameter '{var.name}' of type {var.fmi_type} cannot be written to an .ssv file")


def _annotation(parent: etree._Element, kind: str) -> etree._Element:
    annotations = parent.find(q(SSD, "Annotations"))
    if annotations is None:
        annotations = etree.SubElement(parent, q(SSD, "Annotations"))
    return etree.SubElement(annotations, q(SSC, "Annotation"), type=kind)
