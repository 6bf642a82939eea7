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
from biouuv.scenario import COMPONENT_KEYS, Scenario, ScenarioError, load_scenario
from biouuv.ssp.common import (
    BIOUUV_COMPONENT_TYPE,
    BIOUUV_TYPE,
    COMPONENT_EXTRAS,
    FMU_TYPE,
    IDENTIFIER,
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

_EXTRACTED: list[tempfile.TemporaryDirectory] = []  # kept until the process exits: the FMUs run from here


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
    reader = _SspReader(Path(path), warn or (lambda message: None))
    try:
        reader.read_components()
        reader.check_connectors()
        reader.read_parameters()
        reader.read_connections()
        reader.read_experiment(step, stop)
    finally:
        reader.close()
    return _to_scenario(reader.document(), reader, list(overrides or []))


@dataclass
class _Where:
    """Where things are in the SSD, for error messages that point at it."""

    file: str
    components: dict[str, int] = field(default_factory=dict)
    connections: list[int] = field(default_factory=list)
    experiment: int = 0
    annotation: int = 0


class _SspReader:
    """One SSP being read (see the module docstring); ``close()`` removes the FMUs' extracted descriptions."""

    def __init__(self, path: Path, say: Warn):
        self.path = path
        self.say = say
        self._open(path)
        self.ssd = parse_xml(self.ssd_path.read_bytes(), self.label)
        self._check_root()
        self.where = _Where(self.label)
        self.system = self._flat_system()
        self.units_by_name: dict[str, Any] = {
            u.get("name"): u for u in self.ssd.iterfind(f"{q(SSD, 'Units')}/{q(SSC, 'Unit')}")
        }
        self.components: dict[str, dict[str, Any]] = {}  # instance → its scenario entry
        self.rename: dict[str, str] = {}  # SSP component name → instance name
        self.descriptions: dict[str, Any] = {}
        self.elements: dict[str, etree._Element] = {}
        self.values: dict[str, dict[str, tuple[Any, str]]] = {}  # instance → variable → (value, causality)
        self.connections: list[dict[str, str]] = []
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

    def _flat_system(self) -> etree._Element:
        """The one ``ssd:System``; nested systems and signal dictionaries are refused."""
        label = self.label
        system = self.ssd.find(q(SSD, "System"))
        if system is None:
            raise SspError(f"{label}: no ssd:System element")
        unsupported = []
        for el in system.iter(q(SSD, "System")):
            if el is not system:
                unsupported.append(f"nested system '{el.get('name')}' (line {el.sourceline})")
        for tag in ("SignalDictionaryReference", "SignalDictionaries"):
            for el in system.iter(q(SSD, tag)):
                unsupported.append(f"signal dictionaries (<ssd:{tag}>, line {el.sourceline})")
        if unsupported:
            raise SspError(
                f"{label}: unsupported SSP feature(s): {'; '.join(unsupported)}. biouuv runs one flat system of "
                "FMU components: flatten the system in the authoring tool"
            )
        system_connectors = system.find(q(SSD, "Connectors"))
        if system_connectors is not None and len(system_connectors):
            self.say(
                f"{label}: line {system_connectors.sourceline}: the system's own connectors are ignored (no inputs "
                "from outside the system)"
            )
        return system

    # ---- components --------------------------------------------------------------------------------------
    def read_components(self) -> None:
        """Each ``ssd:Component``: an FMU (co-simulation) inside the archive, named as an identifier."""
        elements = self.system.find(q(SSD, "Elements"))
        for el in [] if elements is None else [c for c in elements if isinstance(c.tag, str)]:
            name = self._component_name(el)
            source = el.get("source")
            at = f"{self.label}: line {el.sourceline}"
            if not source:
                raise SspError(f"{at}: component '{el.get('name') or ''}' has no source")
            fmu_path = _inside(self.ssd_path.parent, source, at, "component source")
            self.descriptions[name] = _load_description(fmu_path, at, el.get("name") or "")
            self.elements[name] = el
            self.where.components[name] = el.sourceline
            self.components[name] = self._component_entry(el, fmu_path)
        if not self.components:
            raise SspError(f"{self.label}: the system has no components")
        self.values = {n: {} for n in self.components}

    def _component_name(self, el: etree._Element) -> str:
        """The instance name of component ``el`` (renamed, with a warning, when not an identifier)."""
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
        taken = set(self.rename.values())
        name = ssp_name if IDENTIFIER.match(ssp_name) and ssp_name not in taken else None
        if name is None:
            name = _sanitise(ssp_name, taken)
            self.say(f"{at}: component '{ssp_name}' is called '{name}' here (biouuv instance names are identifiers)")
        if ssp_name in self.rename:
            raise SspError(f"{at}: a second component named '{ssp_name}'")
        self.rename[ssp_name] = name
        return name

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
        """Parameter bindings on the system (``component.variable`` names) and on components: ``.ssv`` files
        and inline parameter values, with a ``prefix`` and units. SSP 1.0 §5.3.4: a binding on an enclosing
        element takes precedence over one on the element inside it, so the system's are applied last."""
        for owner, el in [*self.elements.items(), (None, self.system)]:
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
                    items = _mapped(_parameter_set(pset, at), mapping)
                    self._bind(owner, items, prefix, at, self._units_with(pset))

    def _mapping(self, binding: etree._Element, at: str) -> dict[str, list[tuple[str, float, float]]] | None:
        """The binding's ``ssd:ParameterMapping`` (SSP 1.0 §5.3.5; an ``.ssm`` file or inline): parameter name
        → [(target name, factor, offset)], a linear transformation per entry; None without a mapping."""
        el = binding.find(q(SSD, "ParameterMapping"))
        if el is None:
            return None
        if el.get("source"):
            ssm_path = _inside(self.ssd_path.parent, el.get("source"), at, "parameter mapping")
            label = f"{self.label.rsplit('!', 1)[0]}!{el.get('source')}" if "!" in self.label else str(ssm_path)
            root = parse_xml(ssm_path.read_bytes(), label)
        else:
            label, root = at, el.find(q(SSM, "ParameterMapping"))
            if root is None:
                raise SspError(f"{at}: a ParameterMapping without a source needs an inline ssm:ParameterMapping")
        entries: dict[str, list[tuple[str, float, float]]] = {}
        for entry in root.iterfind(q(SSM, "MappingEntry")):
            source, target = entry.get("source"), entry.get("target")
            if not source or not target:
                raise SspError(f"{label}: line {entry.sourceline}: a mapping entry needs a source and a target")
            factor, offset = 1.0, 0.0
            for t in entry:
                if not isinstance(t.tag, str) or local_name(t) == "Annotations":
                    continue
                if local_name(t) != "LinearTransformation":
                    raise SspError(
                        f"{label}: line {t.sourceline}: mapping transformation <{local_name(t)}> is not supported "
                        "(linear transformations are)"
                    )
                factor = xml_float(t, "factor", label, 1.0)
                offset = xml_float(t, "offset", label, 0.0)
            entries.setdefault(source, []).append((target, factor, offset))
        return entries

    def _bind_file(self, owner: str | None, source: str, prefix: str, at: str, mapping: dict | None = None) -> None:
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

    def _bind(self, target: str | None, items: list, prefix: str, at: str, set_units: dict) -> None:
        """Record each parameter value for its variable (names matching nothing are ignored, as SSP allows)."""
        for pname, _kind, value, unit, _line in items:
            if prefix and not pname.startswith(prefix):
                continue
            full = pname[len(prefix) :]
            inst, var_name = target, full
            if inst is None:  # a binding on the system: names are component.variable
                head, _, var_name = full.partition(".")
                inst = self.rename.get(head)
                if inst is None or not var_name:
                    self.say(f"{at}: parameter '{pname}' names no component of the system: ignored")
                    continue
            var = self.descriptions[inst].variables.get(var_name)
            if var is None:
                self.say(f"{at}: component '{inst}' has no variable '{var_name}': parameter ignored (as SSP allows)")
                continue
            if var.causality not in ("parameter", "input"):
                self.say(f"{at}: {inst}.{var_name} is {var.causality}, not a parameter or input: value ignored")
                continue
            if unit and var.type == "Real" and unit != var.unit:
                conversion = _ssd_unit_factor(unit, var, set_units)
                if conversion is None:
                    raise SspError(
                        f"{at}: parameter '{pname}' is given in '{unit}', which cannot be converted to "
                        f"{inst}.{var_name}'s unit '{var.unit}'"
                    )
                value = conversion[0] * value + conversion[1]
            self.values[inst][var_name] = (value, var.causality)

    # ---- connections ------------------------------------------------------------------------------------
    def read_connections(self) -> None:
        """Each connection, either direction; a transformation must equal the conversion biouuv derives."""
        conns = self.system.find(q(SSD, "Connections"))
        for con in [] if conns is None else conns.findall(q(SSD, "Connection")):
            at = f"{self.label}: line {con.sourceline}"
            s_el, e_el = con.get("startElement"), con.get("endElement")
            s_con, e_con = con.get("startConnector"), con.get("endConnector")
            if s_el is None or e_el is None:
                raise SspError(
                    f"{at}: a connection to the system's own connector '{s_con if s_el is None else e_con}'"
                    " is not supported (no system-level inputs/outputs)"
                )
            for element_name in (s_el, e_el):
                if element_name not in self.rename:
                    raise SspError(f"{at}: the connection names no component '{element_name}'")
            src_i, dst_i = self.rename[s_el], self.rename[e_el]
            src = self.descriptions[src_i].variables.get(s_con)
            dst = self.descriptions[dst_i].variables.get(e_con)
            if src is None or dst is None:
                missing = f"{s_el}.{s_con}" if src is None else f"{e_el}.{e_con}"
                raise SspError(f"{at}: the connection names no variable {missing}")
            if src.causality == "input" and dst.causality != "input":  # start/end do not imply direction
                src_i, dst_i, src, dst = dst_i, src_i, dst, src
            transform = self._transformation(con, at, (src_i, src), (dst_i, dst))
            self.connections.append({"from": f"{src_i}.{src.name}", "to": f"{dst_i}.{dst.name}", **transform})
            self.where.connections.append(con.sourceline)

    def _transformation(
        self, con: etree._Element, at: str, source: tuple[str, Any], target: tuple[str, Any]
    ) -> dict[str, Any]:
        """The connection's ``ssc:LinearTransformation`` (SSP 1.0 §5.3.3: factor and offset; unless
        ``suppressUnitConversion``, applied to the value converted to the target's unit, as our export writes
        it) as the scenario's ``factor``/``offset``/``convert_units``; other transformations are refused."""
        from biouuv.cosim.graph import unit_conversion

        (src_i, src), (dst_i, dst) = source, target
        transforms = [c for c in con if isinstance(c.tag, str) and namespace(c) == SSC]
        suppress = con.get("suppressUnitConversion", "false") in ("true", "1")
        if not suppress and src.type == "Real" and unit_conversion(src, dst) is None:
            raise SspError(
                f"{at}: {src_i}.{src.name} is in '{src.unit}', {dst_i}.{dst.name} in '{dst.unit}': "
                "the units measure different quantities"
            )
        result: dict[str, Any] = {"convert_units": False} if suppress else {}
        if transforms:
            t = transforms[0]
            if local_name(t) != "LinearTransformation":
                raise SspError(
                    f"{at}: connection transformation <{local_name(t)}> is not supported (linear transformations are)"
                )
            if src.type != "Real":
                raise SspError(f"{at}: a linear transformation on a {src.fmi_type} connection is not supported")
            result["factor"] = xml_float(t, "factor", self.label, 1.0)
            result["offset"] = xml_float(t, "offset", self.label, 0.0)
        return result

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


def _sanitise(name: str, taken: set[str]) -> str:
    base = re.sub(r"[^A-Za-z0-9_]", "_", name) or "c"
    if base[0].isdigit():
        base = f"c_{base}"
    candidate, n = base, 1
    while candidate in taken:
        n += 1
        candidate = f"{base}_{n}"
    return candidate


#: SSV value types biouuv reads → how the text becomes a value (None: not a valid value)
_SSV_VALUES = {
    "Real": lambda text: v if math.isfinite(v := float(text)) else None,
    "Integer": int,
    "Boolean": lambda text: {"true": True, "1": True, "false": False, "0": False}.get(text),
    "String": str,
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
                "Integer, Boolean and String parameter values (unsupported feature)"
            )
        try:
            value = _SSV_VALUES[kind](text)
        except ValueError:
            value = None
        if value is None:
            raise SspError(f"{where}: line {t.sourceline}: parameter '{name}': '{text}' is not a valid {kind}")
        result.append((name, kind, value, t.get("unit") if kind == "Real" else None, p.sourceline))
    return result


def _mapped(items: list, mapping: dict[str, list[tuple[str, float, float]]] | None) -> list:
    """Parameter set ``items`` renamed by a parameter mapping: each mapped parameter goes to every target of
    its entries (a Real through the entry's linear transformation); unmapped ones keep their names."""
    if mapping is None:
        return items
    result = []
    for name, kind, value, unit, line in items:
        for target, factor, offset in mapping.get(name, [(name, 1.0, 0.0)]):
            mapped = value * factor + offset if kind == "Real" and (factor, offset) != (1.0, 0.0) else value
            result.append((target, kind, mapped, unit, line))
    return result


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
