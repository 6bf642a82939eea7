"""What SSP export and import share: the SSP 1.0 namespaces, the annotation types, the error, XML helpers."""

from __future__ import annotations

import json
import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

from lxml import etree

from biouuv.archive import ArchiveError, check_xml_text
from biouuv.scenario import ScenarioError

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
IDENTIFIER = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
COMPONENT_EXTRAS = (
    "timeout",
    "isolate",
    "retry_on_discard",
    "refresh_outputs",
)  # kept in the org.biouuv.component annotation

Warn = Callable[[str], None]


class SspError(ScenarioError):
    """An SSP archive that cannot be read or uses a feature biouuv does not support (exit 2)."""


def q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


def num(value: float) -> str:
    """Shortest round-trip text of a float (valid xs:double)."""
    return repr(float(value))


def local_name(el: etree._Element) -> str:
    return etree.QName(el).localname if isinstance(el.tag, str) else ""


def namespace(el: etree._Element) -> str:
    return etree.QName(el).namespace or ""


def parse_xml(data: bytes, where: str) -> etree._Element:
    try:
        check_xml_text(data, where)
    except ArchiveError as exc:
        raise SspError(str(exc)) from None
    parser = etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False)
    try:
        return etree.fromstring(data, parser)
    except etree.XMLSyntaxError as exc:
        raise SspError(f"{where}: not well-formed XML ({exc})") from None


def schema_problems(root: etree._Element, schema_file: str) -> list[str]:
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


def annotations_of(el: etree._Element) -> list[etree._Element]:
    box = el.find(q(SSD, "Annotations"))
    if box is None:
        box = el.find(q(SSV, "Annotations"))
    return [] if box is None else list(box.findall(q(SSC, "Annotation")))


def biouuv_payload(annotation: etree._Element, where: str) -> dict:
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


def xml_float(el: etree._Element, attribute: str, label: str, default: float | None = None) -> float:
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
