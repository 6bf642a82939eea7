"""Unit conversions at the edges: the documents use feet, inches and pounds; every model is SI inside.

Factors are exact by definition (international foot/inch/pound) except ``LBF``, which uses standard
gravity g0 = 9.80665 m/s².
"""

INCH = 0.0254  # m per in
FOOT = 0.3048  # m per ft
POUND_MASS = 0.45359237  # kg per lb
G0 = 9.80665  # m/s², standard gravity
POUND_FORCE = POUND_MASS * G0  # N per lbf (4.448222 N)
INCH_POUND_FORCE = INCH * POUND_FORCE  # N·m per in·lbf (0.112985 N·m)
DEG = 3.141592653589793 / 180.0  # rad per degree


def to_inch_pound(torque_newton_metre: float) -> float:
    """Convert a torque from N·m to in·lbf (the documents' unit)."""
    return torque_newton_metre / INCH_POUND_FORCE


# ---- unit strings: SI base-unit exponents, used for FMI UnitDefinitions and connection checks --------
#: The FMI 2.0 BaseUnit exponents, in this order.
BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")

# symbol → (exponents over BASE_UNITS, factor to SI): value_SI = factor · value (offsets are not needed)
_SYMBOLS: dict[str, tuple[tuple[int, ...], float]] = {
    "1": ((0, 0, 0, 0, 0, 0, 0, 0), 1.0),
    "kg": ((1, 0, 0, 0, 0, 0, 0, 0), 1.0),
    "g": ((1, 0, 0, 0, 0, 0, 0, 0), 1e-3),
    "lb": ((1, 0, 0, 0, 0, 0, 0, 0), POUND_MASS),
    "m": ((0, 1, 0, 0, 0, 0, 0, 0), 1.0),
    "mm": ((0, 1, 0, 0, 0, 0, 0, 0), 1e-3),
    "cm": ((0, 1, 0, 0, 0, 0, 0, 0), 1e-2),
    "km": ((0, 1, 0, 0, 0, 0, 0, 0), 1e3),
    "in": ((0, 1, 0, 0, 0, 0, 0, 0), INCH),
    "ft": ((0, 1, 0, 0, 0, 0, 0, 0), FOOT),
    "s": ((0, 0, 1, 0, 0, 0, 0, 0), 1.0),
    "ms": ((0, 0, 1, 0, 0, 0, 0, 0), 1e-3),
    "min": ((0, 0, 1, 0, 0, 0, 0, 0), 60.0),
    "h": ((0, 0, 1, 0, 0, 0, 0, 0), 3600.0),
    "A": ((0, 0, 0, 1, 0, 0, 0, 0), 1.0),
    "K": ((0, 0, 0, 0, 1, 0, 0, 0), 1.0),
    "mol": ((0, 0, 0, 0, 0, 1, 0, 0), 1.0),
    "cd": ((0, 0, 0, 0, 0, 0, 1, 0), 1.0),
    "rad": ((0, 0, 0, 0, 0, 0, 0, 1), 1.0),
    "deg": ((0, 0, 0, 0, 0, 0, 0, 1), DEG),
    "N": ((1, 1, -2, 0, 0, 0, 0, 0), 1.0),
    "kN": ((1, 1, -2, 0, 0, 0, 0, 0), 1e3),
    "lbf": ((1, 1, -2, 0, 0, 0, 0, 0), POUND_FORCE),
    "J": ((1, 2, -2, 0, 0, 0, 0, 0), 1.0),
    "W": ((1, 2, -3, 0, 0, 0, 0, 0), 1.0),
    "Pa": ((1, -1, -2, 0, 0, 0, 0, 0), 1.0),
    "bar": ((1, -1, -2, 0, 0, 0, 0, 0), 1e5),
    "Hz": ((0, 0, -1, 0, 0, 0, 0, 0), 1.0),
    "L": ((0, 3, 0, 0, 0, 0, 0, 0), 1e-3),
    "V": ((1, 2, -3, -1, 0, 0, 0, 0), 1.0),
}


class UnitError(ValueError):
    """A unit string that cannot be parsed."""


def parse_unit(unit: str) -> tuple[tuple[int, ...], float]:
    """Exponents over :data:`BASE_UNITS` and the factor to SI of a unit string.

    Grammar (Modelica style): factors joined by ``.``, one optional ``/`` for the denominator, an integer
    exponent glued to a symbol: ``N.m``, ``m/s2``, ``kg.m2``, ``rad/s``, ``1/s``, ``in.lbf``.
    """
    text = unit.strip() or "1"
    parts = text.split("/")
    if len(parts) > 2:
        raise UnitError(f"unit {unit!r}: at most one '/'")
    exponents = [0] * len(BASE_UNITS)
    factor = 1.0
    for sign, part in zip((1, -1), parts, strict=False):
        for token in part.split("."):
            symbol = token.rstrip("-0123456789")
            power_text = token[len(symbol) :]
            if not symbol:
                if token == "1":
                    continue
                raise UnitError(f"unit {unit!r}: empty symbol in {token!r}")
            if symbol not in _SYMBOLS:
                raise UnitError(f"unit {unit!r}: unknown symbol {symbol!r}")
            try:
                power = int(power_text) if power_text else 1
            except ValueError as exc:
                raise UnitError(f"unit {unit!r}: bad exponent in {token!r}") from exc
            base, scale = _SYMBOLS[symbol]
            for i, e in enumerate(base):
                exponents[i] += sign * power * e
            factor *= scale ** (sign * power)
    return tuple(exponents), factor


def conversion_factor(from_unit: str, to_unit: str) -> float | None:
    """Factor f such that value_in_to_unit = f · value_in_from_unit, or None if the units differ in kind."""
    e_from, f_from = parse_unit(from_unit)
    e_to, f_to = parse_unit(to_unit)
    if e_from != e_to:
        return None
    return f_from / f_to
