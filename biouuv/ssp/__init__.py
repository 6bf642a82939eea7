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
files must stay inside the archive. Annotations of other types are ignored with a warning. Nested systems
are flattened (:mod:`.hierarchy`: instances ``system__component``, connections followed through system
connectors, bindings on every level with the enclosing one winning); transformations on connections and in
parameter mappings (linear, Boolean, integer, enumeration) are applied (:mod:`.transforms`). Features
biouuv cannot honour stop with a :class:`SspError` (exit 2) that names them with the file and line: signal
dictionaries, non-FMU components, model-exchange-only components, a component connector whose unit differs
from its FMU variable's, connections that join two sources or feed one input twice.

Modules: :mod:`.common` (namespaces, annotation types, :class:`SspError`, XML helpers), :mod:`.export`
(writing a bound system), :mod:`.load` (reading one SSD part at a time), :mod:`.hierarchy` (nested systems
flattened), :mod:`.transforms` (SSP transformations).
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

from biouuv.scenario import Scenario, load_scenario
from biouuv.ssp.common import (
    BIOUUV,
    BIOUUV_COMPONENT_TYPE,
    BIOUUV_TYPE,
    FMU_TYPE,
    NSMAP,
    OSP,
    OSP_TYPE,
    PARAMETER_SET_TYPE,
    SSB,
    SSC,
    SSD,
    SSM,
    SSV,
    SspError,
    Warn,
    warn_stderr,
    warning_collector,
)
from biouuv.ssp.export import SspExport, export_ssp, scenario_extras, write_ssp
from biouuv.ssp.load import NothingToSimulateError, load_ssp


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


__all__ = [
    "BIOUUV",
    "BIOUUV_COMPONENT_TYPE",
    "BIOUUV_TYPE",
    "FMU_TYPE",
    "NSMAP",
    "OSP",
    "OSP_TYPE",
    "PARAMETER_SET_TYPE",
    "SSB",
    "SSC",
    "SSD",
    "SSM",
    "SSV",
    "NothingToSimulateError",
    "SspError",
    "SspExport",
    "export_ssp",
    "fmpy_parameter_set",
    "is_ssp",
    "load_any",
    "load_ssp",
    "scenario_extras",
    "warn_stderr",
    "warning_collector",
    "write_ssp",
]
