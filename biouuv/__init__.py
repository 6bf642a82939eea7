"""biouuv — FMI co-simulation components for bio-inspired underwater vehicles.

Sub-packages:
- ``biouuv.slave``       the base class every component FMU derives from;
- ``biouuv.build``       components/ → fmus/*.fmu (pythonfmu) with modelDescription post-processing;
- ``biouuv.cosim``       the master algorithm (fmpy);
- ``biouuv.scenario``    scenario files: schema, loader, error messages;
- ``biouuv.components``  the physics (pure numpy) and thin FMU wrappers (folder ``components/``).
"""

__version__ = "0.1.0"
