"""SSP 1.0 transformations (``ssc:GTransformationChoice``, SSP 1.0 §5.3.3), on connections and in parameter
mappings: read, applied to one value, composed along a chain of connections.

- ``ssc:LinearTransformation factor offset``: target = factor·source + offset (the source already converted to
  the target's unit unless ``suppressUnitConversion``); for Real values.
- ``ssc:BooleanMappingTransformation``, ``ssc:IntegerMappingTransformation``,
  ``ssc:EnumerationMappingTransformation``: a table of ``ssc:MapEntry source target`` — Booleans, integers
  (valid for Integer and Enumeration values) or enumeration item names. The standard says what a listed
  value becomes; for a value no entry lists biouuv passes the value unchanged (an enumeration: the item of the
  same name).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from lxml import etree

from biouuv.ssp.common import SSC, SspError, local_name, namespace, xml_float

KINDS = {
    "LinearTransformation": "linear",
    "BooleanMappingTransformation": "boolean",
    "IntegerMappingTransformation": "integer",
    "EnumerationMappingTransformation": "enumeration",
}
#: which parameter-value / connector types each transformation is valid for (SSP 1.0 §5.3.3)
VALID_FOR = {
    "linear": ("Real",),
    "boolean": ("Boolean",),
    "integer": ("Integer", "Enumeration"),
    "enumeration": ("Enumeration",),
}
_BOOLEANS = {"true": True, "1": True, "false": False, "0": False}


@dataclass(frozen=True)
class Transform:
    """One transformation as read: ``kind`` (linear, boolean, integer, enumeration), the linear ``factor`` and
    ``offset`` or the mapping ``table`` ((source, target) pairs), and where it was written."""

    kind: str
    factor: float = 1.0
    offset: float = 0.0
    table: tuple[tuple[Any, Any], ...] = ()
    where: str = ""

    def apply(self, value: Any) -> Any:
        """The transformed value (a mapping passes a value its table does not list unchanged)."""
        if self.kind == "linear":
            return self.factor * value + self.offset
        return dict(self.table).get(value, value)

    def describe(self) -> str:
        if self.kind == "linear":
            return f"y = {self.factor:g}·x + {self.offset:g}"
        return f"{self.kind} map " + ", ".join(f"{a}→{b}" for a, b in self.table)


def _entry_value(kind: str, text: str | None, el: etree._Element, label: str, attribute: str) -> Any:
    if text is None:
        raise SspError(f"{label}: line {el.sourceline}: a MapEntry needs '{attribute}'")
    if kind == "boolean":
        if text.strip() not in _BOOLEANS:
            raise SspError(f"{label}: line {el.sourceline}: {attribute}='{text}' is not a Boolean")
        return _BOOLEANS[text.strip()]
    if kind == "integer":
        try:
            return int(text.strip())
        except ValueError:
            raise SspError(f"{label}: line {el.sourceline}: {attribute}='{text}' is not an integer") from None
    return text


def read_transformation(el: etree._Element, label: str) -> Transform:
    """One ``ssc:*Transformation`` element; anything else is refused, naming the file and line."""
    name = local_name(el)
    if namespace(el) != SSC or name not in KINDS:
        raise SspError(
            f"{label}: line {el.sourceline}: transformation <{name}> is not supported (SSP 1.0 defines "
            f"{', '.join(KINDS)})"
        )
    kind = KINDS[name]
    where = f"{label}: line {el.sourceline}"
    if kind == "linear":
        return Transform(kind, xml_float(el, "factor", label, 1.0), xml_float(el, "offset", label, 0.0), where=where)
    table: dict[Any, Any] = {}
    for entry in el:
        if not isinstance(entry.tag, str) or local_name(entry) == "Annotations":
            continue
        if local_name(entry) != "MapEntry":
            raise SspError(f"{label}: line {entry.sourceline}: <{local_name(entry)}> in a {name} (MapEntry expected)")
        source = _entry_value(kind, entry.get("source"), entry, label, "source")
        target = _entry_value(kind, entry.get("target"), entry, label, "target")
        if source in table:
            raise SspError(f"{label}: line {entry.sourceline}: the {name} maps source '{source}' twice")
        table[source] = target
    if not table:
        raise SspError(f"{label}: line {el.sourceline}: <{name}> has no MapEntry element")
    return Transform(kind, table=tuple(table.items()), where=where)


def transformation_of(parent: etree._Element, label: str) -> Transform | None:
    """The one transformation inside ``parent`` (a Connection or a MappingEntry), or None."""
    found = [c for c in parent if isinstance(c.tag, str) and namespace(c) == SSC]
    if not found:
        return None
    if len(found) > 1:
        raise SspError(f"{label}: line {found[1].sourceline}: more than one transformation on one element")
    return read_transformation(found[0], label)


def check_valid_for(t: Transform, value_type: str, what: str) -> None:
    """Refuse a transformation on a value type it is not defined for (e.g. a linear one on a Boolean)."""
    if value_type not in VALID_FOR[t.kind]:
        raise SspError(
            f"{t.where}: a {t.kind} transformation on {what}, which is {value_type} (it is valid for "
            f"{' and '.join(VALID_FOR[t.kind])} values)"
        )


def compose_tables(tables: list[tuple[tuple[Any, Any], ...]]) -> tuple[tuple[Any, Any], ...]:
    """One table doing what ``tables`` do one after the other (unlisted values pass each unchanged)."""
    keys: list[Any] = []
    for table in tables:
        keys.extend(a for a, _ in table if a not in keys)
    result = []
    for key in keys:
        value = key
        for table in tables:
            value = dict(table).get(value, value)
        if value != key:
            result.append((key, value))
    return tuple(result)
