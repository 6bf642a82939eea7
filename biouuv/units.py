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
