"""SSP 1.0 (System Structure and Parameterization): export a scenario as an ``.ssp`` archive, read one back.

**Export** (:func:`export_ssp`, ``biouuv export-ssp``) writes

- ``SystemStructure.ssd`` — one flat ``System``: a ``Component`` per instance (``source`` =
  ``resources/<file>.fmu``) with typed connectors (``ssc:Real unit=…``) for every connected variable and every
  recorded output, the ``Connections`` (a unit conversion our master would apply is written as an explicit
  ``ssc:LinearTransformation`` with ``suppressUnitConversion="true"``, so tools that ignore units — libcosim
  — and tools that convert them agree), the ``Units`` used, and the ``DefaultExperiment`` (start, stop);
- ``resources/*.fmu`` — the FMUs, byte for byte;
- ``resources/<instance>.ssv`` — each instance's parameter and input start values (in the FMU variable's
  own unit), bound to the component with a ``ParameterBinding``.

SSP 1.0 has no place for a step size, timed events, checks or plots. They go into annotations, which other
tools ignore: ``com.opensimulationplatform`` (OSP's ``FixedStepAlgorithm baseStepSize`` on the default
experiment and ``StepSizeHint`` on a multi-rate component: libcosim reads both) and ``org.biouuv.scenario``
(algorithm, loop tolerance, record list, events, checks, plots — JSON inside one element), so that
``biouuv run FILE.ssp`` reproduces the scenario exactly. Events are therefore seen only by biouuv.

**Import** (:func:`load_ssp`, ``biouuv run FILE.ssp``) turns an SSP archive (ours or another tool's; also a
bare ``SystemStructure.ssd`` with its files beside it) into a :class:`~biouuv.scenario.Scenario` that the
unchanged engine runs. The archive is untrusted input: it is extracted with
:func:`biouuv.archive.safe_extract`, XML with a DTD or entities is refused, component sources and parameter
files must stay inside the archive. Annotations of other types are ignored with a warning. Features biouuv
cannot honour stop with a :class:`SspError` (exit 2) that names them: nested systems, signal dictionaries,
system-level connectors used in connections, parameter mappings, non-FMU components, model-exchange-only
components, connection transformations other than linear, linear transformations or connector units that
ask for a conversion different from the one biouuv derives from the FMUs' own units.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import tempfile
import urllib.parse
import zipfile
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path, PurePosixPath
from typing import Any

import yaml
from lxml import etree

from biouuv import __version__
from biouuv.archive import ArchiveError, check_xml_text, safe_extract
from biouuv.scenario import COMPONENT_KEYS, Scenario, ScenarioError, load_scenario

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
SSM = "http://ssp-standard.org/SSP1/SystemStructureParameterMapping"
SSB = "http://ssp-standard.org/SSP1/SystemStructureSignalDictionary"
OSP = "http://opensimulationplatform.com/SSP/OSPAnnotations"
BIOUUV = "urn:x-biouuv:ssp:scenario:1"
OSP_TYPE = "com.opensimulationplatform"
BIOUUV_TYPE = "org.biouuv.scenario"
BIOUUV_COMPONENT_TYPE = "org.biouuv.component"
FMU_TYPE = "application/x-fmu-sharedlibrary"
PARAMETER_SET_TYPE = "application/x-ssp-parameter-set"
# libcosim parses with boost::property_tree, which matches prefixed names literally: keep these prefixes.
NSMAP = {"ssd": SSD, "ssc": SSC, "ssv": SSV, "osp": OSP}
_IDENT = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_COMPONENT_EXTRAS = ("timeout", "isolate", "retry_on_discard")  # kept in the org.biouuv.component annotation

Warn = Callable[[str], None]


class SspError(ScenarioError):
    """An SSP archive that cannot be read or uses a feature biouuv does not support (exit 2)."""


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


def _num(value: float) -> str:
    """Shortest round-trip text of a float (valid xs:double)."""
    return repr(float(value))


# ==== export ==============================================================================================
@dataclass
class SspExport:
    """What :func:`export_ssp` wrote."""

    path: Path
    fmus: dict[str, str]  # instance → archive member of its FMU
    parameter_files: dict[str, str]  # instance → archive member of its .ssv
    record: list[str] = field(default_factory=list)  # the recorded Real signals (instance.variable)
    warnings: list[str] = field(default_factory=list)


def _type_element(parent: etree._Element, var: Any) -> None:
    """The connector type (``ssc:Real unit=…`` …) of an FMU variable (FMI 3 types folded onto SSP 1.0's)."""
    kind = var.type
    if kind == "Real":
        el = etree.SubElement(parent, _q(SSC, "Real"))
        if var.unit:
            el.set("unit", var.unit)
    elif kind in ("Integer", "Boolean", "String"):
        etree.SubElement(parent, _q(SSC, kind))
    else:
        raise SspError(f"variable '{var.name}' of type {var.fmi_type} has no SSP 1.0 connector type")


def _unit_element(parent: etree._Element, name: str, base: tuple) -> None:
    from biouuv.units import BASE_UNITS

    exps, factor, offset = base
    unit = etree.SubElement(parent, _q(SSC, "Unit"), name=name)
    b = etree.SubElement(unit, _q(SSC, "BaseUnit"))
    for symbol, e in zip(BASE_UNITS, exps, strict=True):
        if e:
            b.set(symbol, str(int(e)))
    if factor != 1.0:
        b.set("factor", _num(factor))
    if offset != 0.0:
        b.set("offset", _num(offset))


def _value_element(parent: etree._Element, var: Any, value: Any) -> None:
    kind = var.type
    if kind == "Real":
        el = etree.SubElement(parent, _q(SSV, "Real"), value=_num(value))
        if var.unit:
            el.set("unit", var.unit)
    elif kind == "Integer":
        etree.SubElement(parent, _q(SSV, "Integer"), value=str(int(value)))
    elif kind == "Boolean":
        etree.SubElement(parent, _q(SSV, "Boolean"), value="true" if value else "false")
    elif kind == "String":
        etree.SubElement(parent, _q(SSV, "String"), value=str(value))
    else:
        raise SspError(f"parameter '{var.name}' of type {var.fmi_type} cannot be written to an .ssv file")


def _annotation(parent: etree._Element, kind: str) -> etree._Element:
    annotations = parent.find(_q(SSD, "Annotations"))
    if annotations is None:
        annotations = etree.SubElement(parent, _q(SSD, "Annotations"))
    return etree.SubElement(annotations, _q(SSC, "Annotation"), type=kind)


def scenario_extras(scenario: Scenario, algorithm: str) -> dict[str, Any]:
    """The parts of a scenario SSP 1.0 cannot express, as plain JSON data (the ``org.biouuv.scenario``
    annotation): experiment settings beyond start/stop/step, record list, events, checks, plots."""
    events = []
    for ev in scenario.events:
        item: dict[str, Any] = {"time": ev.time, ev.action: {str(ref): value for ref, value in ev.values.items()}}
        events.append(item)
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
    for key, value in (("events", events), ("checks", checks), ("plots", plots)):
        if value:
            extras[key] = value
    return extras


def export_ssp(scenario: Scenario, out: Path | str, options: Any = None, warn: Warn | None = None) -> SspExport:
    """Write ``scenario`` as the SSP 1.0 archive ``out`` (see the module docstring).

    ``options`` is a :class:`biouuv.cosim.engine.RunOptions` (FMU folder, build, step/stop/algorithm
    overrides). The scenario is checked against its FMUs first, exactly as ``biouuv run`` would, so an
    exported archive holds only consistent systems. Raises :class:`ScenarioError` for a bad scenario.
    """
    from biouuv.cosim.engine import RunOptions, Simulation

    out = Path(out)
    warnings: list[str] = []

    note = warning_collector(warnings, warn)

    options = options or RunOptions(plot=False, progress=False)
    sim = Simulation(scenario, options)
    sim.prepare()
    try:
        return _write_ssp(sim, out, note, warnings)
    finally:
        for desc in {id(d): d for d in sim.descriptions.values()}.values():
            desc.close()


def _write_ssp(sim: Any, out: Path, note: Warn, warnings: list[str]) -> SspExport:
    sc: Scenario = sim.scenario
    descriptions = sim.descriptions
    if sc.events:
        note(
            f"{len(sc.events)} timed event(s) are kept only in the org.biouuv.scenario annotation: SSP has no "
            "timed events, so other tools (libcosim, fmpy) run the system without them"
        )
    for name, desc in descriptions.items():
        if desc.fmi_major != 2:
            note(f"component '{name}' is an FMI {desc.fmi_major}.0 FMU: SSP tools limited to FMI 2.0 cannot load it")
    # FMU files: one archive member per distinct file
    members: dict[str, str] = {}
    by_digest: dict[str, str] = {}
    used: set[str] = set()
    for name, desc in descriptions.items():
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

    root = etree.Element(_q(SSD, "SystemStructureDescription"), nsmap=NSMAP)
    root.set("version", "1.0")
    root.set("name", sc.name)
    root.set("generationTool", f"biouuv {__version__}")
    root.set("generationDateAndTime", datetime.now(UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z"))
    system = etree.SubElement(root, _q(SSD, "System"), name=sc.name)
    if sc.description:
        system.set("description", " ".join(sc.description.split()))
    elements = etree.SubElement(system, _q(SSD, "Elements"))

    connected: dict[str, set[str]] = {name: set() for name in descriptions}
    for c in sim.connections:
        connected[c.source_instance].add(c.source.name)
        connected[c.target_instance].add(c.target.name)
    recorded: dict[str, set[str]] = {name: set() for name in descriptions}
    for text in sim.record_names:
        inst, var = text.split(".", 1)
        recorded[inst].add(var)
    units: dict[str, tuple] = {}
    parameter_files: dict[str, str] = {}
    ssv_files: dict[str, bytes] = {}
    for name, desc in descriptions.items():
        comp = sc.components[name]
        el = etree.SubElement(elements, _q(SSD, "Component"), name=name, type=FMU_TYPE, source=members[name])
        el.set("implementation", "CoSimulation")
        if comp.description:
            el.set("description", comp.description)
        connectors = etree.SubElement(el, _q(SSD, "Connectors"))
        for var in desc.variables.values():
            # Only connected inputs: an unconnected input connector would be driven (with 0) by some tools.
            keep = (var.causality == "input" and var.name in connected[name]) or (
                var.causality == "output" and (var.name in connected[name] or var.name in recorded[name])
            )
            if not keep:
                continue
            con = etree.SubElement(connectors, _q(SSD, "Connector"), name=var.name, kind=var.causality)
            if var.description:
                con.set("description", var.description)
            _type_element(con, var)
            if var.type == "Real" and var.unit and var.unit_base is not None:
                units.setdefault(var.unit, var.unit_base)
        if len(connectors) == 0:
            el.remove(connectors)
        values = sim.parameter_values[name]
        if values:
            member = f"resources/{name}.ssv"
            pset = etree.Element(_q(SSV, "ParameterSet"), nsmap={"ssv": SSV, "ssc": SSC})
            pset.set("version", "1.0")
            pset.set("name", name)
            params = etree.SubElement(pset, _q(SSV, "Parameters"))
            set_units: dict[str, tuple] = {}
            for var_name, value in values.items():
                var = desc.variables[var_name]
                p = etree.SubElement(params, _q(SSV, "Parameter"), name=var_name)
                _value_element(p, var, value)
                if var.type == "Real" and var.unit and var.unit_base is not None:
                    set_units.setdefault(var.unit, var.unit_base)
            if set_units:
                unit_list = etree.SubElement(pset, _q(SSV, "Units"))
                for unit_name, base in sorted(set_units.items()):
                    _unit_element(unit_list, unit_name, base)
            ssv_files[member] = etree.tostring(pset, xml_declaration=True, encoding="UTF-8", pretty_print=True)
            parameter_files[name] = member
            bindings = etree.SubElement(el, _q(SSD, "ParameterBindings"))
            etree.SubElement(bindings, _q(SSD, "ParameterBinding"), type=PARAMETER_SET_TYPE, source=member)
        k = sim.plan.steps.get(name, 1)
        if k > 1:
            osp = _annotation(el, OSP_TYPE)
            etree.SubElement(osp, _q(OSP, "StepSizeHint"), value=_num(k * sim.base_step))
        extra = {}
        for key in _COMPONENT_EXTRAS:  # how biouuv runs the component (not the system's meaning)
            value = getattr(comp, key, None)
            if value not in (None, False):
                extra[key] = value
        if extra:
            ann = _annotation(el, BIOUUV_COMPONENT_TYPE)
            etree.SubElement(ann, _q(BIOUUV, "Component"), nsmap={"biouuv": BIOUUV}).text = json.dumps(extra)

    if sim.connections:
        conns = etree.SubElement(system, _q(SSD, "Connections"))
        for c in sim.connections:
            con = etree.SubElement(
                conns,
                _q(SSD, "Connection"),
                startElement=c.source_instance,
                startConnector=c.source.name,
                endElement=c.target_instance,
                endConnector=c.target.name,
            )
            if c.converts:
                # the conversion our master derives from the FMUs' units, made explicit for every tool
                con.set("suppressUnitConversion", "true")
                etree.SubElement(con, _q(SSC, "LinearTransformation"), factor=_num(c.factor), offset=_num(c.offset))

    if units:
        unit_list = etree.SubElement(root, _q(SSD, "Units"))
        for unit_name, base in sorted(units.items()):
            _unit_element(unit_list, unit_name, base)
    experiment = etree.SubElement(
        root, _q(SSD, "DefaultExperiment"), startTime=_num(sc.start), stopTime=_num(sim.stop_time)
    )
    osp = _annotation(experiment, OSP_TYPE)
    algorithm = etree.SubElement(osp, _q(OSP, "Algorithm"))
    etree.SubElement(algorithm, _q(OSP, "FixedStepAlgorithm"), baseStepSize=_num(sim.base_step))
    ann = _annotation(root, BIOUUV_TYPE)
    payload = etree.SubElement(ann, _q(BIOUUV, "Scenario"), nsmap={"biouuv": BIOUUV})
    payload.text = json.dumps(scenario_extras(sc, sim.algorithm_name), indent=1)

    ssd_bytes = etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(f".{out.name}.partial")
    with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", ssd_bytes)
        written: set[str] = set()
        for name, member in members.items():
            if member not in written:
                zf.write(descriptions[name].path, member, compress_type=zipfile.ZIP_STORED)
                written.add(member)
        for member, data in ssv_files.items():
            zf.writestr(member, data)
    partial.replace(out)
    record = [
        t for t in sim.record_names if descriptions[t.split(".", 1)[0]].variables[t.split(".", 1)[1]].type == "Real"
    ]
    return SspExport(out, members, parameter_files, record, warnings)


# ==== import ==============================================================================================
_EXTRACTED: list[tempfile.TemporaryDirectory] = []  # kept until the process exits: the FMUs run from here


@dataclass
class _Where:
    """Where things are in the SSD, for error messages that point at it."""

    file: str
    components: dict[str, int] = field(default_factory=dict)
    connections: list[int] = field(default_factory=list)
    experiment: int = 0
    annotation: int = 0


def _local(el: etree._Element) -> str:
    return etree.QName(el).localname if isinstance(el.tag, str) else ""


def _ns(el: etree._Element) -> str:
    return etree.QName(el).namespace or ""


def _parse_xml(data: bytes, where: str) -> etree._Element:
    try:
        check_xml_text(data, where)
    except ArchiveError as exc:
        raise SspError(str(exc)) from None
    parser = etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False)
    try:
        return etree.fromstring(data, parser)
    except etree.XMLSyntaxError as exc:
        raise SspError(f"{where}: not well-formed XML ({exc})") from None


def _schema_problems(root: etree._Element, schema_file: str) -> list[str]:
    """Problems against fmpy's copy of the SSP 1.0 XML schema (empty list when valid or unavailable)."""
    try:
        import fmpy.ssp.ssd as fmpy_ssd

        path = Path(fmpy_ssd.__file__).parent / "schema" / schema_file
        schema = etree.XMLSchema(etree.parse(str(path)))
    except Exception:  # pragma: no cover - fmpy ships the schema
        return []
    if schema.validate(root):
        return []
    return [f"line {e.line}: {e.message}" for e in list(schema.error_log)[:3]]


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


def _sanitise(name: str, taken: set[str]) -> str:
    base = re.sub(r"[^A-Za-z0-9_]", "_", name) or "c"
    if base[0].isdigit():
        base = f"c_{base}"
    candidate, n = base, 1
    while candidate in taken:
        n += 1
        candidate = f"{base}_{n}"
    return candidate


def _parameter_set(el: etree._Element, where: str) -> list[tuple[str, str, Any, str | None, int]]:
    """[(name, type, value, unit, line)] of an ``ssv:ParameterSet`` element."""
    if _local(el) != "ParameterSet" or _ns(el) != SSV:
        raise SspError(f"{where}: expected an ssv:ParameterSet, found <{_local(el)}>")
    result = []
    params = el.find(_q(SSV, "Parameters"))
    for p in [] if params is None else params.findall(_q(SSV, "Parameter")):
        name = p.get("name")
        typed = [c for c in p if isinstance(c.tag, str) and _ns(c) == SSV and _local(c) != "Annotations"]
        if not name or len(typed) != 1:
            raise SspError(f"{where}: line {p.sourceline}: a parameter needs a name and exactly one typed value")
        t = typed[0]
        kind, text = _local(t), t.get("value")
        if text is None:
            raise SspError(f"{where}: line {t.sourceline}: parameter '{name}' has no value")
        try:
            if kind == "Real":
                value: Any = float(text)
                if not math.isfinite(value):
                    raise ValueError
            elif kind == "Integer":
                value = int(text)
            elif kind == "Boolean":
                if text not in ("true", "false", "1", "0"):
                    raise ValueError
                value = text in ("true", "1")
            elif kind == "String":
                value = text
            else:
                raise SspError(
                    f"{where}: line {t.sourceline}: parameter '{name}' is of type {kind}; biouuv supports Real, "
                    "Integer, Boolean and String parameter values (unsupported feature)"
                )
        except ValueError:
            raise SspError(
                f"{where}: line {t.sourceline}: parameter '{name}': '{text}' is not a valid {kind}"
            ) from None
        result.append((name, kind, value, t.get("unit") if kind == "Real" else None, p.sourceline))
    return result


def _annotations(el: etree._Element) -> list[etree._Element]:
    box = el.find(_q(SSD, "Annotations"))
    if box is None:
        box = el.find(_q(SSV, "Annotations"))
    return [] if box is None else list(box.findall(_q(SSC, "Annotation")))


def _biouuv_payload(annotation: etree._Element, where: str) -> dict:
    children = [c for c in annotation if isinstance(c.tag, str)]
    if len(children) != 1 or (children[0].text or "").strip() == "":
        raise SspError(f"{where}: line {annotation.sourceline}: empty {annotation.get('type')} annotation")
    try:
        data = json.loads(children[0].text)
    except json.JSONDecodeError as exc:
        raise SspError(
            f"{where}: line {annotation.sourceline}: the {annotation.get('type')} annotation is not JSON ({exc})"
        ) from None
    if not isinstance(data, dict):
        raise SspError(f"{where}: line {annotation.sourceline}: the {annotation.get('type')} annotation is not a map")
    return data


def load_ssp(
    path: Path | str,
    overrides: Iterable[str] | None = None,
    warn: Warn | None = None,
    step: float | None = None,
    stop: float | None = None,
) -> Scenario:
    """Read an SSP archive (``.ssp``), a ``SystemStructure.ssd`` file or a folder holding one, as a Scenario.

    ``overrides`` are ``INSTANCE.VAR=VALUE`` strings (``--set``); ``step``/``stop`` are used only when the
    SSP names none (``--step``/``--stop-time``). Warnings (ignored annotations, parameters without a
    matching variable, …) go to ``warn``. Raises :class:`SspError` / :class:`ScenarioError` (exit 2).
    """
    from biouuv.cosim.fmu import FmuDescription, FmuError
    from biouuv.cosim.graph import unit_conversion

    path = Path(path)
    say = warn or (lambda message: None)
    if not path.exists():
        raise SspError(f"SSP file not found: {path}")
    digest_source = path
    if path.is_dir():
        root_dir, ssd_path, label = path, path / "SystemStructure.ssd", str(path / "SystemStructure.ssd")
        digest_source = ssd_path
    elif path.suffix.lower() == ".ssd":
        root_dir, ssd_path, label = path.parent, path, str(path)
    else:
        tmp = tempfile.TemporaryDirectory(prefix=f"biouuv_ssp_{path.stem}_")
        _EXTRACTED.append(tmp)
        root_dir = Path(tmp.name)
        try:
            safe_extract(path, root_dir)
        except ArchiveError as exc:
            raise SspError(str(exc)) from None
        ssd_path, label = root_dir / "SystemStructure.ssd", f"{path}!SystemStructure.ssd"
    if not ssd_path.is_file():
        raise SspError(f"{path}: no SystemStructure.ssd at the top of the archive — not an SSP")
    ssd = _parse_xml(ssd_path.read_bytes(), label)
    if _local(ssd) != "SystemStructureDescription" or _ns(ssd) != SSD:
        raise SspError(f"{label}: the root element is <{ssd.tag}>, not ssd:SystemStructureDescription (SSP 1.0)")
    version = ssd.get("version", "")
    if not version.startswith("1."):
        say(f"{label}: SSP version '{version}' read as SSP 1.0 (unsupported parts are refused)")
    for problem in _schema_problems(ssd, "SystemStructureDescription.xsd"):
        say(f"{label}: not valid against the SSP 1.0 schema: {problem}")
    where = _Where(label)

    # ---- annotations: ours and OSP's are understood, every other type is ignored with a warning ----------
    known = {OSP_TYPE, BIOUUV_TYPE, BIOUUV_COMPONENT_TYPE}
    for ann in ssd.iter(_q(SSC, "Annotation")):
        if ann.get("type") not in known:
            say(f"{label}: line {ann.sourceline}: ignored annotation of type '{ann.get('type')}'")

    # ---- the system --------------------------------------------------------------------------------------
    system = ssd.find(_q(SSD, "System"))
    if system is None:
        raise SspError(f"{label}: no ssd:System element")
    unsupported = []
    for el in system.iter(_q(SSD, "System")):
        if el is not system:
            unsupported.append(f"nested system '{el.get('name')}' (line {el.sourceline})")
    for tag in ("SignalDictionaryReference", "SignalDictionaries"):
        for el in system.iter(_q(SSD, tag)):
            unsupported.append(f"signal dictionaries (<ssd:{tag}>, line {el.sourceline})")
    if unsupported:
        raise SspError(
            f"{label}: unsupported SSP feature(s): {'; '.join(unsupported)}. biouuv runs one flat system of "
            "FMU components: flatten the system in the authoring tool"
        )
    system_connectors = system.find(_q(SSD, "Connectors"))
    if system_connectors is not None and len(system_connectors):
        say(
            f"{label}: line {system_connectors.sourceline}: the system's own connectors are ignored (no inputs "
            "from outside the system)"
        )

    units_by_name: dict[str, Any] = {}
    elements = system.find(_q(SSD, "Elements"))
    components: dict[str, dict[str, Any]] = {}
    rename: dict[str, str] = {}
    descriptions: dict[str, Any] = {}
    comp_elements: dict[str, etree._Element] = {}
    try:
        for el in [] if elements is None else [c for c in elements if isinstance(c.tag, str)]:
            if _local(el) != "Component":
                raise SspError(f"{label}: line {el.sourceline}: unsupported element <{_local(el)}> in the system")
            ssp_name = el.get("name") or ""
            kind = el.get("type", FMU_TYPE)
            if kind != FMU_TYPE:
                raise SspError(
                    f"{label}: line {el.sourceline}: component '{ssp_name}' is of type '{kind}'; biouuv supports "
                    f"only FMU components ({FMU_TYPE}) — unsupported feature"
                )
            if el.get("implementation", "any") == "ModelExchange":
                raise SspError(
                    f"{label}: line {el.sourceline}: component '{ssp_name}' asks for the model-exchange "
                    "implementation; biouuv runs co-simulation FMUs only — unsupported feature"
                )
            name = ssp_name if _IDENT.match(ssp_name) and ssp_name not in rename.values() else None
            if name is None:
                name = _sanitise(ssp_name, set(rename.values()))
                say(
                    f"{label}: line {el.sourceline}: component '{ssp_name}' is called '{name}' here (biouuv instance "
                    "names are identifiers)"
                )
            if ssp_name in rename:
                raise SspError(f"{label}: line {el.sourceline}: a second component named '{ssp_name}'")
            rename[ssp_name] = name
            source = el.get("source")
            if not source:
                raise SspError(f"{label}: line {el.sourceline}: component '{ssp_name}' has no source")
            fmu_path = _inside(ssd_path.parent, source, f"{label}: line {el.sourceline}", "component source")
            try:
                desc = FmuDescription.load(fmu_path)
            except FmuError as exc:
                raise SspError(f"{label}: line {el.sourceline}: component '{ssp_name}': {exc}") from None
            descriptions[name] = desc
            comp_elements[name] = el
            where.components[name] = el.sourceline
            spec: dict[str, Any] = {"fmu": str(fmu_path)}
            if el.get("description"):
                spec["description"] = el.get("description")
            for ann in _annotations(el):
                if ann.get("type") == OSP_TYPE:
                    hint = ann.find(_q(OSP, "StepSizeHint"))
                    if hint is not None and hint.get("value"):
                        spec["step"] = _float(hint, "value", label)
                elif ann.get("type") == BIOUUV_COMPONENT_TYPE:
                    extra = _biouuv_payload(ann, label)
                    for key in _COMPONENT_EXTRAS:
                        if key in extra and key in COMPONENT_KEYS:
                            spec[key] = extra[key]
            components[name] = spec
        if not components:
            raise SspError(f"{label}: the system has no components")
        for u in ssd.iterfind(f"{_q(SSD, 'Units')}/{_q(SSC, 'Unit')}"):
            units_by_name[u.get("name")] = u

        # ---- connectors: types and units must match the FMUs (no unit conversion defined in the SSD) ---
        for name, el in comp_elements.items():
            desc = descriptions[name]
            for con in el.iterfind(f"{_q(SSD, 'Connectors')}/{_q(SSD, 'Connector')}"):
                cname = con.get("name")
                var = desc.variables.get(cname)
                at = f"{label}: line {con.sourceline}: connector {name}.{cname}"
                if var is None:
                    raise SspError(f"{at}: the FMU {desc.path.name} has no variable '{cname}'")
                typed = [c for c in con if isinstance(c.tag, str) and _ns(c) == SSC]
                if typed:
                    kind = _local(typed[0])
                    if kind != var.type:
                        raise SspError(f"{at} is declared {kind} but the FMU variable is {var.fmi_type}")
                    unit = typed[0].get("unit")
                    if kind == "Real" and unit and var.unit and unit != var.unit:
                        factor = _ssd_unit_factor(unit, var, units_by_name)
                        if factor != (1.0, 0.0):
                            raise SspError(
                                f"{at} declares unit '{unit}' but the FMU variable is in '{var.unit}': unit "
                                "conversion defined in the SSD is not supported; declare the FMU's unit"
                            )

        # ---- parameters ------------------------------------------------------------------------------
        values: dict[str, dict[str, tuple[Any, str]]] = {n: {} for n in components}

        def bind(target: str | None, items: list, prefix: str, at: str, set_units: dict) -> None:
            for pname, _kind, value, unit, _line in items:
                if prefix and not pname.startswith(prefix):
                    continue
                full = pname[len(prefix) :]
                inst = target
                var_name = full
                if inst is None:  # a binding on the system: names are component.variable
                    head, _, tail = full.partition(".")
                    inst = rename.get(head)
                    var_name = tail
                    if inst is None or not tail:
                        say(f"{at}: parameter '{pname}' names no component of the system: ignored")
                        continue
                var = descriptions[inst].variables.get(var_name)
                if var is None:
                    say(f"{at}: component '{inst}' has no variable '{var_name}': parameter ignored (as SSP allows)")
                    continue
                if var.causality not in ("parameter", "input"):
                    say(f"{at}: {inst}.{var_name} is {var.causality}, not a parameter or input: value ignored")
                    continue
                if unit and var.type == "Real" and unit != var.unit:
                    conversion = _ssd_unit_factor(unit, var, set_units)
                    if conversion is None:
                        raise SspError(
                            f"{at}: parameter '{pname}' is given in '{unit}', which cannot be converted to "
                            f"{inst}.{var_name}'s unit '{var.unit}'"
                        )
                    value = conversion[0] * value + conversion[1]
                values[inst][var_name] = (value, var.causality)

        for owner, el in [(None, system), *comp_elements.items()]:
            for b in el.iterfind(f"{_q(SSD, 'ParameterBindings')}/{_q(SSD, 'ParameterBinding')}"):
                at = f"{label}: line {b.sourceline}"
                if b.get("type", PARAMETER_SET_TYPE) != PARAMETER_SET_TYPE:
                    raise SspError(
                        f"{at}: parameter binding of type '{b.get('type')}': only SSV parameter sets are supported"
                    )
                if b.find(_q(SSD, "ParameterMapping")) is not None:
                    raise SspError(
                        f"{at}: parameter mappings (.ssm) are not supported: bind parameters by the FMU variable names"
                    )
                if b.get("sourceBase", "SSD") != "SSD":
                    raise SspError(f"{at}: sourceBase='{b.get('sourceBase')}' is not supported (only 'SSD')")
                prefix = b.get("prefix", "")
                source = b.get("source")
                if source:
                    ssv_path = _inside(ssd_path.parent, source, at, "parameter file")
                    ssv_label = f"{label.rsplit('!', 1)[0]}!{source}" if "!" in label else str(ssv_path)
                    ssv = _parse_xml(ssv_path.read_bytes(), ssv_label)
                    for problem in _schema_problems(ssv, "SystemStructureParameterValues.xsd"):
                        say(f"{ssv_label}: not valid against the SSP 1.0 schema: {problem}")
                    for ann in ssv.iter(_q(SSC, "Annotation")):
                        say(f"{ssv_label}: line {ann.sourceline}: ignored annotation of type '{ann.get('type')}'")
                    ssv_units = {
                        **units_by_name,
                        **{u.get("name"): u for u in ssv.iterfind(f"{_q(SSV, 'Units')}/{_q(SSC, 'Unit')}")},
                    }
                    bind(owner, _parameter_set(ssv, ssv_label), prefix, ssv_label, ssv_units)
                inline = b.find(_q(SSD, "ParameterValues"))
                if inline is not None:
                    for pset in inline.findall(_q(SSV, "ParameterSet")):
                        pset_units = {
                            **units_by_name,
                            **{u.get("name"): u for u in pset.iterfind(f"{_q(SSV, 'Units')}/{_q(SSC, 'Unit')}")},
                        }
                        bind(owner, _parameter_set(pset, at), prefix, at, pset_units)

        # ---- connections -----------------------------------------------------------------------------
        connections = []
        conns = system.find(_q(SSD, "Connections"))
        for con in [] if conns is None else conns.findall(_q(SSD, "Connection")):
            at = f"{label}: line {con.sourceline}"
            s_el, e_el = con.get("startElement"), con.get("endElement")
            s_con, e_con = con.get("startConnector"), con.get("endConnector")
            if s_el is None or e_el is None:
                raise SspError(
                    f"{at}: a connection to the system's own connector '{s_con if s_el is None else e_con}'"
                    " is not supported (no system-level inputs/outputs)"
                )
            for element_name in (s_el, e_el):
                if element_name not in rename:
                    raise SspError(f"{at}: the connection names no component '{element_name}'")
            src_i, dst_i = rename[s_el], rename[e_el]
            src = descriptions[src_i].variables.get(s_con)
            dst = descriptions[dst_i].variables.get(e_con)
            if src is None or dst is None:
                missing = f"{s_el}.{s_con}" if src is None else f"{e_el}.{e_con}"
                raise SspError(f"{at}: the connection names no variable {missing}")
            if src.causality == "input" and dst.causality != "input":  # start/end do not imply direction
                src_i, dst_i, src, dst = dst_i, src_i, dst, src
            transforms = [c for c in con if isinstance(c.tag, str) and _ns(c) == SSC]
            suppress = con.get("suppressUnitConversion", "false") in ("true", "1")
            ours = unit_conversion(src, dst) if src.type == "Real" else (1.0, 0.0)
            if ours is None:
                raise SspError(
                    f"{at}: {src_i}.{src.name} is in '{src.unit}', {dst_i}.{dst.name} in '{dst.unit}': "
                    "the units measure different quantities"
                )
            if transforms:
                t = transforms[0]
                if _local(t) != "LinearTransformation":
                    raise SspError(
                        f"{at}: connection transformation <{_local(t)}> is not supported (only linear "
                        "transformations equal to the unit conversion)"
                    )
                wanted = (_float(t, "factor", label, 1.0), _float(t, "offset", label, 0.0))
                total = wanted if suppress else (wanted[0] * ours[0], wanted[0] * ours[1] + wanted[1])
                if not _close(total, ours):
                    raise SspError(
                        f"{at}: the connection {s_el}.{s_con} -> {e_el}.{e_con} asks for the transformation "
                        f"y = {total[0]:g}·x + {total[1]:g}, but biouuv converts '{src.unit}' to '{dst.unit}' as "
                        f"y = {ours[0]:g}·x + {ours[1]:g}: unit conversion defined in the SSD is not supported"
                    )
            elif suppress and not _close(ours, (1.0, 0.0)):
                raise SspError(
                    f"{at}: suppressUnitConversion='true' between '{src.unit}' and '{dst.unit}': biouuv "
                    "always converts connected units — not supported"
                )
            connections.append({"from": f"{src_i}.{src.name}", "to": f"{dst_i}.{dst.name}"})
            where.connections.append(con.sourceline)

        # ---- experiment ------------------------------------------------------------------------------
        exp_el = ssd.find(_q(SSD, "DefaultExperiment"))
        experiment: dict[str, Any] = {}
        base_step = None
        if exp_el is not None:
            where.experiment = exp_el.sourceline
            if exp_el.get("startTime") is not None:
                experiment["start"] = _float(exp_el, "startTime", label)
            if exp_el.get("stopTime") is not None:
                experiment["stop"] = _float(exp_el, "stopTime", label)
            for ann in _annotations(exp_el):
                if ann.get("type") != OSP_TYPE:
                    continue
                for alg in ann.iterfind(f"{_q(OSP, 'Algorithm')}/*"):
                    if _local(alg) == "FixedStepAlgorithm" and alg.get("baseStepSize"):
                        base_step = _float(alg, "baseStepSize", label)
                    else:
                        say(
                            f"{label}: line {alg.sourceline}: OSP algorithm <{_local(alg)}> ignored (biouuv steps "
                            "with a fixed base step)"
                        )
        extras: dict[str, Any] = {}
        for ann in _annotations(ssd):
            if ann.get("type") == BIOUUV_TYPE:
                extras = _biouuv_payload(ann, label)
                where.annotation = ann.sourceline
        fmu_steps = [d.default_step for d in descriptions.values() if d.default_step]
        if base_step is None:
            base_step = step
        if base_step is None and fmu_steps:
            base_step = min(fmu_steps)
            say(f"{label}: the SSP names no step size: using {base_step:g} s, the smallest default step of its FMUs")
        if base_step is None:
            raise SspError(
                f"{label}: the SSP names no step size (no OSP FixedStepAlgorithm annotation, no FMU "
                "default): give one with --step"
            )
        experiment["step"] = base_step
        if "stop" not in experiment:
            fmu_stops = [
                float(d.model.defaultExperiment.stopTime)
                for d in descriptions.values()
                if d.model.defaultExperiment is not None and d.model.defaultExperiment.stopTime
            ]
            if stop is not None:
                experiment["stop"] = stop
            elif fmu_stops:
                experiment["stop"] = max(fmu_stops)
                say(f"{label}: the SSP names no stop time: using {experiment['stop']:g} s from its FMUs")
            else:
                raise SspError(f"{label}: the SSP names no stop time: give one with --stop-time")
    finally:
        for desc in descriptions.values():
            desc.close()

    # ---- our annotation: everything else a scenario has -----------------------------------------------
    exp_extra = extras.get("experiment", {})
    for key in ("algorithm", "tolerance", "max_iterations", "record_interval"):
        if key in exp_extra:
            experiment[key] = exp_extra[key]
    for name, vals in values.items():
        params = {k: v for k, (v, c) in vals.items() if c == "parameter"}
        starts = {k: v for k, (v, c) in vals.items() if c == "input"}
        if params:
            components[name]["parameters"] = params
        if starts:
            components[name]["start"] = starts
    raw_name = str(extras.get("name") or ssd.get("name") or path.stem)
    doc: dict[str, Any] = {
        "name": raw_name if re.match(r"^[A-Za-z0-9_.\-]+$", raw_name) else re.sub(r"[^A-Za-z0-9_.\-]", "_", raw_name),
        "description": system.get("description") or "",
        "experiment": experiment,
        "components": components,
        "connections": connections,
    }
    for key in ("record", "events", "checks", "plots"):
        if key in extras:
            doc[key] = extras[key]
    return _to_scenario(doc, path, digest_source, label, where, list(overrides or []))


def _float(el: etree._Element, attribute: str, label: str, default: float | None = None) -> float:
    """A finite number from an XML attribute, or an SspError naming the line."""
    text = el.get(attribute)
    if text is None and default is not None:
        return default
    try:
        value = float(text)
    except (TypeError, ValueError):
        value = math.nan
    if not math.isfinite(value):
        raise SspError(f"{label}: line {el.sourceline}: {attribute}='{text}' is not a finite number")
    return value


def _close(a: tuple[float, float], b: tuple[float, float]) -> bool:
    return math.isclose(a[0], b[0], rel_tol=1e-12, abs_tol=1e-15) and math.isclose(
        a[1], b[1], rel_tol=1e-12, abs_tol=1e-12
    )


def _ssd_unit_factor(unit: str, var: Any, units_by_name: dict[str, Any]) -> tuple[float, float] | None:
    """(factor, offset) from an SSD connector unit to the FMU variable's unit (None: not comparable)."""
    from biouuv import units

    el = units_by_name.get(unit)
    if el is not None and el.find(_q(SSC, "BaseUnit")) is not None:
        b = el.find(_q(SSC, "BaseUnit"))
        exps = tuple(int(b.get(s, 0)) for s in units.BASE_UNITS)
        f_src, o_src = _float(b, "factor", "unit definition", 1.0), _float(b, "offset", "unit definition", 0.0)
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


def _to_scenario(
    doc: dict, path: Path, digest_source: Path, label: str, where: _Where, overrides: list[str]
) -> Scenario:
    """Validate ``doc`` with the scenario loader (one schema for YAML and SSP), then point the scenario's
    file and lines at the SSD."""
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
    scenario.sha256 = hashlib.sha256(digest_source.read_bytes()).hexdigest()
    for name, comp in scenario.components.items():
        line = where.components.get(name, 0)
        comp.line = line
        comp.parameter_lines = dict.fromkeys(comp.parameter_lines, line)
        comp.start_lines = dict.fromkeys(comp.start_lines, line)
        if hasattr(comp, "key_lines"):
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


# ==== helpers for other tools ===============================================================================
def warning_collector(warnings: list[str], warn: Any = None) -> Any:
    """``note(message)``: append to ``warnings`` and pass it on to ``warn`` (if given) as well."""

    def note(message: str) -> None:
        warnings.append(message)
        if warn is not None:
            warn(message)

    return note


def warn_stderr(message: str) -> None:
    """Print a warning for people (the ``warn`` callback of the command line)."""
    import sys

    print(f"warning: {message}", file=sys.stderr)


def is_ssp(path: Path | str) -> bool:
    """True for an ``.ssp`` archive, a ``.ssd`` file or a folder holding ``SystemStructure.ssd``."""
    p = Path(path)
    return p.suffix.lower() in (".ssp", ".ssd") or (p.is_dir() and (p / "SystemStructure.ssd").is_file())


def load_any(path: Path | str, overrides: Iterable[str] | None = None, warn: Warn | None = None) -> Scenario:
    """A scenario from a YAML file or an SSP (``.ssp``/``.ssd``/folder)."""
    if is_ssp(path):
        return load_ssp(path, overrides, warn=warn)
    return load_scenario(Path(path), list(overrides or []))


def fmpy_parameter_set(ssp: Path | str) -> Any:
    """The parameter values bound in an SSP as one ``fmpy.ssp.ssd.ParameterSet`` with ``component.variable``
    names — what ``fmpy.ssp.simulation.simulate_ssp(..., parameter_set=...)`` expects (fmpy 0.3.32 reads
    ParameterBindings but does not apply them)."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssd

    ssd = read_ssd(str(ssp))
    result = ParameterSet(name="bindings")
    for comp in ssd.system.elements:
        for binding in getattr(comp, "parameterBindings", []):
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    result.parameters.append(Parameter(name=f"{comp.name}.{p.name}", type=p.type, value=p.value))
    return result
