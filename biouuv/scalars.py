"""The one number parser, and the range checks of values given to FMU variables.

Every number biouuv reads from text is parsed here: scenario files (YAML), ``--set`` values, ``biouuv sweep``
ranges and values, and SSP annotations (which are validated by the scenario loader). The rules are those of
the YAML 1.2 core schema, not PyYAML's YAML 1.1 defaults:

- integers: ``[-+]?[0-9]+`` (decimal, so ``010`` is ten), ``0o17``, ``0x1F``;
- floats: ``1.5``, ``.5``, ``1e-3`` (no dot needed before the exponent), ``1.0E+16``, ``.inf``, ``.nan``;
- no sexagesimal numbers (YAML 1.1 reads ``1:30`` as 90), no ``_`` digit separators: such text is a string.

A number must also be one a float can hold: an integer beyond ±1.8e308 is refused (:func:`number_problem`)
rather than overflowing later. :func:`check_integer_range` and :func:`string_problem` check what an FMU
variable of a given FMI type can hold (FMI 2.0 §2.2.7: ``fmi2Integer`` is a C ``int``, 32 bits; strings are
NUL-terminated C strings).
"""

from __future__ import annotations

import math
import re
import sys
from collections.abc import Sequence
from typing import Any

INT_PATTERN = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
FLOAT_PATTERN = re.compile(
    r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"
)
#: longer integers are refused before Python converts them (its own limit is 4300 digits)
MAX_INTEGER_DIGITS = 4000

#: the range of each FMI integer type (inclusive); FMI 3.0's widths are added here as they are supported
INTEGER_RANGES: dict[str, tuple[int, int]] = {
    "Integer": (-(2**31), 2**31 - 1),  # FMI 2.0 fmi2Integer (C int)
    "Int32": (-(2**31), 2**31 - 1),  # FMI 3.0 fmi3Int32
    "Int8": (-(2**7), 2**7 - 1),  # FMI 3.0 fmi3Int8 … fmi3UInt64 (FMI 3.0 §2.4.7.3)
    "UInt8": (0, 2**8 - 1),
    "Int16": (-(2**15), 2**15 - 1),
    "UInt16": (0, 2**16 - 1),
    "UInt32": (0, 2**32 - 1),
    "Int64": (-(2**63), 2**63 - 1),
    "UInt64": (0, 2**64 - 1),
}


class NumberError(ValueError):
    """Text that looks like a number but is not one biouuv can hold."""


def parse_number(text: str) -> int | float | None:
    """The number ``text`` spells under the YAML 1.2 core schema (see the module docstring), None if it
    spells none; :class:`NumberError` for an integer with more than :data:`MAX_INTEGER_DIGITS` digits."""
    if INT_PATTERN.match(text):
        digits = len(text.lstrip("+-"))
        if digits > MAX_INTEGER_DIGITS:
            raise NumberError(f"an integer of {digits} digits is too large for any number biouuv or an FMU can hold")
        if text.startswith(("0o", "0x")):
            return int(text, 0)
        return int(text, 10)
    if FLOAT_PATTERN.match(text):
        lowered = text.lower()
        if lowered.endswith(".inf"):
            return -math.inf if lowered.startswith("-") else math.inf
        if lowered == ".nan":
            return math.nan
        return float(text)
    return None


def number_problem(value: int | float) -> str | None:
    """What is wrong with ``value`` as a number biouuv computes with (not finite, or an integer no float can
    hold), or None."""
    if isinstance(value, bool):
        return None
    if isinstance(value, int):
        if abs(value) > sys.float_info.max:
            return f"the integer {short(value)} is too large (more than {sys.float_info.max:.3g})"
        return None
    if not math.isfinite(value):
        return f"expected a finite number, found {value}"
    return None


def check_integer_range(value: int, fmi_type: str) -> str | None:
    """What is wrong with ``value`` for an FMU variable of ``fmi_type`` (out of its range), or None; types not
    in :data:`INTEGER_RANGES` are not checked here."""
    bounds = INTEGER_RANGES.get(fmi_type)
    if bounds is None:
        return None
    lo, hi = bounds
    if not lo <= value <= hi:
        return f"{short(value)} is outside the range of {fmi_type} ({lo} to {hi})"
    return None


def enumeration_problem(value: int, items: Sequence[tuple[str, int]]) -> str | None:
    """What is wrong with ``value`` for an Enumeration variable whose type declares ``items`` — (name, value)
    pairs, FMI 2.0 ``TypeDefinitions/SimpleType/Enumeration/Item``, FMI 3.0 ``EnumerationType/Item``: a
    value must be one of the items' values — or None."""
    if any(value == item for _, item in items):
        return None
    allowed = ", ".join(f"{item} ({name!r})" for name, item in items)
    return f"{short(value)} is not one of the items its type declares: {allowed}"


def enumeration_value(text: str, items: Sequence[tuple[str, int]]) -> int | None:
    """The value of the item named ``text``, or None (an Enumeration value may be given by its item's name)."""
    return next((value for name, value in items if name == text), None)


def string_problem(value: str) -> str | None:
    """What an FMU cannot receive in a String value (a C string ends at its first NUL), or None."""
    if "\x00" in value:
        return "a string value cannot contain a NUL character (an FMU would see only the text before it)"
    return None


def short(value: int) -> str:
    """An integer as text, abbreviated when it is long (``1000…000 (401 digits)``)."""
    text = str(value)
    return text if len(text) <= 24 else f"{text[:8]}…{text[-4:]} ({len(text.lstrip('-'))} digits)"


def yaml_1_2_numbers(loader: Any) -> None:
    """Make the SafeLoader subclass ``loader`` resolve and build integers and floats by :func:`parse_number`
    (YAML 1.2 core) instead of PyYAML's YAML 1.1 rules."""
    import yaml

    int_tag, float_tag = "tag:yaml.org,2002:int", "tag:yaml.org,2002:float"
    loader.yaml_implicit_resolvers = {
        first: [(tag, regexp) for tag, regexp in resolvers if tag not in (int_tag, float_tag)]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }
    loader.add_implicit_resolver(int_tag, INT_PATTERN, list("-+0123456789"))
    loader.add_implicit_resolver(float_tag, FLOAT_PATTERN, list("-+0123456789."))

    def construct_number(self: Any, node: Any) -> int | float:
        try:
            value = parse_number(self.construct_scalar(node))
        except NumberError as exc:
            raise yaml.constructor.ConstructorError(None, None, str(exc), node.start_mark) from None
        if value is None:  # an explicit !!int / !!float tag on text that is no such number
            raise yaml.constructor.ConstructorError(
                None, None, f"'{self.construct_scalar(node)}' is not a number", node.start_mark
            )
        return value

    loader.add_constructor(int_tag, construct_number)
    loader.add_constructor(float_tag, construct_number)
