"""Physics models (pure numpy) and their thin FMU wrappers, installed as ``biouuv.components``.

One folder per system: ``demo`` (mass-spring-damper + PID, the platform's proof), ``tail`` (VCUUV robot
tuna tail), ``nrl`` (NRL pectoral-fin UUV). FMU wrappers are the modules named ``*_fmu.py``.
"""
