"""Physics models (pure numpy) and their thin FMU wrappers. This folder, ``components/``, is installed as the
subpackage ``biouuv.components`` (pyproject.toml maps it), so its modules are imported as
``biouuv.components.<vehicle>.<module>``.

One folder per system: ``demo`` (mass-spring-damper + PID, the platform's proof), ``tail`` (VCUUV robot
tuna tail), ``nrl`` (NRL pectoral-fin UUV), ``testing`` (an FMU that fails on purpose). Inside each vehicle one
name per role:

- ``*_fmu.py``          the FMU wrappers, one class each (the class name is the FMU name);
- ``fmu_variables.py``  the variable rows several of its wrappers share;
- ``reference.py``      the monolithic reference simulation (the co-simulations' yardstick);
- ``report.py``         its numbers beside the documents (the ``tools/`` scripts are thin command lines over it).

``integrators.py`` holds the fixed-step integration every wrapper that integrates uses.
"""
