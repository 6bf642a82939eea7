"""A whole wired scenario as one FMI 2.0 co-simulation FMU (``biouuv export-fmu``), for tools that import a
single FMU (Simulink, Dymola, OpenModelica, …).

The FMU is a *container*: fmpy's prebuilt container binary (``fmpy/container_fmu/binaries``, fmpy 0.3.32)
drives the scenario's component FMUs, which it carries unpacked under ``resources/<name>/``, from the
configuration ``resources/container.json``. We write the configuration and ``modelDescription.xml``
ourselves (units, ``ModelStructure`` dependencies, ``InitialUnknowns``, ``DefaultExperiment``), because fmpy's
own writer (``fmpy.container_fmu.write_configuration``) emits FMI 2 type names for connections, which the
binary rejects, and leaves value reference 0 (time, for the binary) to the first variable — see
``../shared/FMI-NOTES.md``.

The container's interface (each name is ``instance.variable`` of the scenario):

- **inputs**: every component input the scenario leaves unconnected (start: the scenario's start value or
  the FMU's) — drive them from the importing tool, e.g. a set-point step instead of a scenario event;
- **parameters**: every parameter value the scenario sets (start: that value, variability as declared);
- **outputs**: the scenario's recorded outputs (its ``record`` list, check and plot signals; by default every
  output), or the ``outputs`` given.

What the container cannot do is refused with a :class:`ContainerError` naming it: a connection that converts
units (the binary copies values), a component with its own communication step (one fixed step for all), a
real algebraic loop (the binary does not iterate). Timed events are dropped with a warning (expose the input
instead).

Stepping inside the container (measured with fmpy 0.3.32's binary, ``tests/interop/test_container.py``): each
``fmi2DoStep`` of the container takes whole internal steps of the scenario's base step; in each, every
component steps from the same communication point, then the binary copies the connections one by one
(also once after initialisation). We order that list (:func:`_transfer_order`) so the values passed on
are exactly those of ``biouuv run --algorithm jacobi``: the trajectories agree to the last bit. What the
importing tool *reads* differs for outputs with direct feedthrough: the container is sampled after its
copies, so such an output reflects the inputs of the *next* step (our master records it before).
"""

from __future__ import annotations

import json
import shutil
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from biouuv import __version__, units
from biouuv.archive import safe_extract
from biouuv.cosim.binding import expand
from biouuv.outputs import atomic_output
from biouuv.scenario import Scenario, ScenarioError

if TYPE_CHECKING:
    from biouuv.cosim.binding import BoundSystem

CONTAINER_VERSION = "0.1.0"  # the configuration format fmpy 0.3.32's container binary expects
_FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}
_PLATFORMS = (  # (folder in fmpy, FMI 2 platform folder, library)
    ("x86_64-linux", "linux64", "container_fmu.so"),
    ("x86_64-windows", "win64", "container_fmu.dll"),
    ("x86_64-darwin", "darwin64", "container_fmu.dylib"),
)


class ContainerError(ScenarioError):
    """A scenario the container FMU cannot represent (exit 2)."""


@dataclass
class _Port:
    name: str  # instance.variable
    instance: str
    var: Any  # VariableInfo
    causality: str  # of the container variable
    start: Any = None


@dataclass
class ContainerExport:
    """What :func:`export_fmu` wrote."""

    path: Path
    inputs: list[str]
    parameters: list[str]
    outputs: list[str]
    step: float
    warnings: list[str] = field(default_factory=list)


def container_binaries() -> Path:
    """fmpy's folder of prebuilt container binaries."""
    import fmpy.container_fmu

    return Path(fmpy.container_fmu.__file__).parent / "binaries"


def export_fmu(
    scenario: Scenario,
    out: Path | str,
    options: Any = None,
    outputs: list[str] | None = None,
    parallel: bool = False,
    warn: Any = None,
) -> ContainerExport:
    """Write ``scenario`` as the container FMU ``out`` (see the module docstring)."""
    from biouuv.cosim.engine import RunOptions, bind_scenario
    from biouuv.ssp import warning_collector

    warnings: list[str] = []
    system = bind_scenario(scenario, options or RunOptions(plot=False, progress=False))
    try:
        return write_container(system, Path(out), outputs, parallel, warning_collector(warnings, warn), warnings)
    finally:
        system.close()


def _refuse(system: BoundSystem) -> None:
    """What the container binary cannot do: unit conversion, own component steps, algebraic loops."""
    problems = []
    for c in system.connections:
        if c.converts:
            problems.append(
                f"connection {c} converts '{c.source.unit}' to '{c.target.unit}' (×{c.factor:g}): the container "
                "copies values without conversion — give both ends the same unit"
            )
        if c.mapping:
            problems.append(f"connection {c} maps its values through a table: the container copies values unchanged")
    for name, comp in system.components.items():
        if comp.rate != 1:
            problems.append(
                f"component '{name}' steps every {comp.rate} base steps: the container steps all at one step"
            )
    for loop in system.plan.loops:
        problems.append(f"real algebraic loop {' -> '.join(loop)}: the container does not iterate loops")
    if problems:
        raise ContainerError("cannot export as a container FMU: " + "; ".join(problems), system.scenario.path)


def write_container(
    system: BoundSystem, out: Path, wanted_outputs: list[str] | None, parallel: bool, note: Any, warnings: list
) -> ContainerExport:
    """The container FMU of ``system``: its components unpacked, ``container.json``, ``modelDescription.xml``."""
    sc = system.scenario
    _refuse(system)
    if sc.events:
        note(
            f"{len(sc.events)} timed event(s) dropped: a container FMU has no scenario events; drive the inputs "
            "from the importing tool instead"
        )
    ports = _ports(system, wanted_outputs, note)
    folders = _component_folders(system)
    guid = "{" + str(uuid.uuid4()) + "}"
    config = _configuration(system, ports, folders, guid, parallel)
    xml = _model_description(system, ports, guid)
    with tempfile.TemporaryDirectory(prefix="biouuv_container_") as tmp:
        root = Path(tmp)
        for name, desc in system.descriptions.items():
            target = root / "resources" / folders[name]
            if not target.exists():
                safe_extract(desc.path, target)
        (root / "resources" / "container.json").write_text(json.dumps(config, indent=2) + "\n", encoding="utf-8")
        (root / "modelDescription.xml").write_bytes(xml)
        _copy_binaries(system, root, folders)
        with atomic_output(out) as partial, zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
            for file in sorted(root.rglob("*")):
                if file.is_file():
                    info = zipfile.ZipInfo(file.relative_to(root).as_posix(), date_time=(2020, 1, 1, 0, 0, 0))
                    info.compress_type = zipfile.ZIP_DEFLATED
                    info.external_attr = (0o755 if file.suffix in (".so", ".dylib", ".dll") else 0o644) << 16
                    zf.writestr(info, file.read_bytes())
    return ContainerExport(
        out,
        [p.name for p in ports if p.causality == "input"],
        [p.name for p in ports if p.causality == "parameter"],
        [p.name for p in ports if p.causality == "output"],
        system.experiment.step,
        warnings,
    )


def _ports(system: BoundSystem, wanted_outputs: list[str] | None, note: Any) -> list[_Port]:
    """The container's interface: unconnected inputs, the parameters the scenario sets, the outputs."""
    sc, descriptions = system.scenario, system.descriptions
    connected = {(c.target_instance, c.target.name) for c in system.connections}
    ports: list[_Port] = []
    for name, desc in descriptions.items():
        values = system.components[name].values
        for var in desc.variables.values():
            if var.causality == "input" and (name, var.name) not in connected:
                ports.append(_Port(f"{name}.{var.name}", name, var, "input", values.get(var.name, var.start)))
            elif var.causality == "parameter" and var.name in values:
                ports.append(_Port(f"{name}.{var.name}", name, var, "parameter", values[var.name]))
    if wanted_outputs is None:
        names = list(system.record)
    else:
        names = []
        for text in wanted_outputs:
            found = expand(text, descriptions)
            if not found:
                raise ContainerError(f"--outputs: '{text}' matches no variable", sc.path)
            names.extend(full for _, full in found)
    taken = {p.name for p in ports}
    for text in dict.fromkeys(names):
        inst, var_name = text.split(".", 1)
        if inst not in descriptions or var_name not in descriptions[inst].variables:
            raise ContainerError(f"--outputs: no variable {text}", sc.path)
        var = descriptions[inst].variables[var_name]
        if var.causality != "output":
            if text not in taken:
                note(
                    f"{text} is {'an' if var.causality[0] in 'aeiou' else 'a'} {var.causality}, not an output: not "
                    "exposed"
                )
            continue
        ports.append(_Port(text, inst, var, "output"))
    if not any(p.causality == "output" for p in ports):
        raise ContainerError("the container would have no outputs (record some signals or give --outputs)", sc.path)
    return ports


def _component_folders(system: BoundSystem) -> dict[str, str]:
    """Instance → its folder under ``resources/`` (one unpacked folder per distinct FMU file)."""
    folders: dict[str, str] = {}
    by_digest: dict[str, str] = {}
    for name, desc in system.descriptions.items():
        folder = by_digest.get(desc.sha256)
        if folder is None:
            folder, n = desc.path.stem, 1
            while folder in by_digest.values():
                n += 1
                folder = f"{desc.path.stem}_{n}"
            by_digest[desc.sha256] = folder
        folders[name] = folder
    return folders


def _configuration(
    system: BoundSystem, ports: list[_Port], folders: dict[str, str], guid: str, parallel: bool
) -> dict[str, Any]:
    """``resources/container.json`` for fmpy's container binary."""
    descriptions = system.descriptions
    comp_index = {name: i for i, name in enumerate(descriptions)}
    config: dict[str, Any] = {
        "containerVersion": CONTAINER_VERSION,
        "instantiationToken": guid,
        "fixedStepSize": system.experiment.step,
        "parallelDoStep": bool(parallel),
        "components": [
            {
                "fmiMajorVersion": str(desc.fmi_major),
                "name": name,
                "instantiationToken": desc.model.guid if desc.fmi_major == 2 else desc.model.instantiationToken,
                "modelIdentifier": desc.model_identifier,
                "path": folders[name],
            }
            for name, desc in descriptions.items()
        ],
        "variables": [],
        "connections": [],
    }
    for p in ports:
        entry: dict[str, Any] = {
            "variableType": _FMI3_TYPES[p.var.type],
            "mappings": [[comp_index[p.instance], p.var.value_reference]],
        }
        if p.causality != "output" and p.start is not None:
            entry["start"] = [_fmt(p.start)]  # the binary parses start values from strings
        config["variables"].append(entry)
    for c in _transfer_order(system.connections):
        config["connections"].append(
            {
                "variableType": _FMI3_TYPES[c.source.type],
                "srcComponent": comp_index[c.source_instance],
                "dstComponent": comp_index[c.target_instance],
                "srcValueReferences": [c.source.value_reference],
                "dstValueReferences": [c.target.value_reference],
                "size": 1,
            }
        )
    return config


def _copy_binaries(system: BoundSystem, root: Path, folders: dict[str, str]) -> None:
    """fmpy's container binary for each platform every component has a binary for (Linux is required)."""
    binaries = container_binaries()
    for folder, platform_dir, library in _PLATFORMS:
        src = binaries / folder / library
        # only for platforms every component has a binary for (pythonfmu FMUs built here: Linux only)
        ready = all(
            (root / "resources" / folders[n] / "binaries" / (platform_dir if d.fmi_major == 2 else folder)).is_dir()
            for n, d in system.descriptions.items()
        )
        if src.is_file() and ready:
            (root / "binaries" / platform_dir).mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, root / "binaries" / platform_dir / library)
    if not (root / "binaries" / "linux64" / "container_fmu.so").is_file():
        raise ContainerError(
            f"no Linux binary for the container: fmpy's is missing from {binaries}, or a component FMU has "
            "no binaries/linux64 (FMI 2) or binaries/x86_64-linux (FMI 3)",
            system.scenario.path,
        )


def _transfer_order(connections: list) -> list:
    """Connections in the order the container must copy them for Jacobi coupling.

    The binary copies the connections one after the other at the end of each internal step (and once after
    initialisation). Reading a feedthrough output after an earlier copy has already changed one of the
    inputs it depends on would pass on a value computed from the *new* input; so a connection is copied
    before every connection that writes an input its source output depends on. With that order the
    container reproduces ``biouuv run --algorithm jacobi`` exactly. A cycle is a real algebraic loop (refused
    before).
    """
    remaining = list(connections)
    ordered = []
    while remaining:
        for c in remaining:
            # c must wait while another pending connection reads an output that depends on c's target
            blocked = any(
                o is not c
                and o.source_instance == c.target_instance
                and (o.source.dependencies is None or c.target.name in o.source.dependencies)
                for o in remaining
            )
            if not blocked:
                ordered.append(c)
                remaining.remove(c)
                break
        else:  # pragma: no cover - a cycle is an algebraic loop, refused in _refuse
            ordered.extend(remaining)
            break
    return ordered


def _fmt(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _model_description(system: BoundSystem, ports: list[_Port], guid: str) -> bytes:
    """The container's ``modelDescription.xml``: units, ports, ``ModelStructure`` (see the module docstring)."""
    sc, exp = system.scenario, system.experiment
    root = ET.Element(
        "fmiModelDescription",
        fmiVersion="2.0",
        modelName=sc.name,
        guid=guid,
        description=" ".join((sc.description or f"scenario {sc.name}").split()),
        generationTool=f"biouuv {__version__} export-fmu (fmpy container binary)",
        variableNamingConvention="structured",
        numberOfEventIndicators="0",
    )
    ET.SubElement(
        root,
        "CoSimulation",
        modelIdentifier="container_fmu",
        canHandleVariableCommunicationStepSize="false",
        canInterpolateInputs="false",
        maxOutputDerivativeOrder="0",
        canGetAndSetFMUstate="false",
        canSerializeFMUstate="false",
        providesDirectionalDerivative="false",
    )
    _unit_definitions(root, ports)
    ET.SubElement(
        root,
        "DefaultExperiment",
        startTime=repr(float(exp.start)),
        stopTime=repr(float(exp.stop)),
        stepSize=repr(float(exp.step)),
    )
    index_of = _model_variables(root, ports)
    _model_structure(root, ports, index_of)
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def _unit_definitions(root: ET.Element, ports: list[_Port]) -> None:
    """Every unit of a Real port (from the FMU's definition, else our table), and seconds for time."""
    unit_table: dict[str, tuple | None] = {}
    for p in ports:
        if p.var.type == "Real":
            unit = p.var.unit or "1"
            base = p.var.unit_base
            if base is None:
                try:
                    exps, factor = units.parse_unit(unit)
                    base = (exps, factor, 0.0)
                except units.UnitError:
                    base = None
            unit_table.setdefault(unit, base)
    unit_table.setdefault("s", ((0, 0, 1, 0, 0, 0, 0, 0), 1.0, 0.0))
    defs = ET.SubElement(root, "UnitDefinitions")
    for name, base in sorted(unit_table.items()):
        u = ET.SubElement(defs, "Unit", name=name)
        b = ET.SubElement(u, "BaseUnit")
        if base is not None:
            exps, factor, offset = base
            for symbol, e in zip(units.BASE_UNITS, exps, strict=True):
                if e:
                    b.set(symbol, str(int(e)))
            if factor != 1.0:
                b.set("factor", repr(float(factor)))
            if offset != 0.0:
                b.set("offset", repr(float(offset)))


def _variability(p: _Port) -> str:
    """The container variable's variability (what FMI 2.0 allows for its causality and type)."""
    var = p.var
    if p.causality == "parameter":
        return var.variability if var.variability in ("fixed", "tunable") else "fixed"
    variability = (
        var.variability
        if var.variability in ("continuous", "discrete")
        else ("continuous" if var.type == "Real" else "discrete")
    )
    return "discrete" if var.type != "Real" and variability == "continuous" else variability


def _model_variables(root: ET.Element, ports: list[_Port]) -> dict[str, int]:
    """``ModelVariables``: time (value reference 0), then one variable per port; returns each port's index."""
    variables = ET.SubElement(root, "ModelVariables")
    sv = ET.SubElement(
        variables,
        "ScalarVariable",
        name="time",
        valueReference="0",
        causality="independent",
        variability="continuous",
        description="simulation time (value reference 0 is time for the container binary)",
    )
    ET.SubElement(sv, "Real", unit="s")
    index_of: dict[str, int] = {}
    for vr, p in enumerate(ports, start=1):
        var = p.var
        attrs = {
            "name": p.name,
            "valueReference": str(vr),
            "description": f"{var.description} ({p.instance}.{var.name})".strip(),
            "causality": p.causality,
            "variability": _variability(p),
        }
        if p.causality == "parameter":
            attrs["initial"] = "exact"
        elif p.causality == "output":
            attrs["initial"] = "calculated"
        sv = ET.SubElement(variables, "ScalarVariable", **attrs)
        typed = ET.SubElement(sv, var.type)
        if var.type == "Real":
            typed.set("unit", var.unit or "1")
            if var.min is not None:
                typed.set("min", repr(float(var.min)))
            if var.max is not None:
                typed.set("max", repr(float(var.max)))
        if p.causality != "output":
            start = p.start
            if start is None:
                start = {"Real": 0.0, "Integer": 0, "Boolean": False, "String": ""}[var.type]
            typed.set("start", _fmt(start))
        index_of[p.name] = vr + 1  # 1-based index in ModelVariables (time is 1)
    return index_of


def _model_structure(root: ET.Element, ports: list[_Port], index_of: dict[str, int]) -> None:
    """``Outputs`` with their dependencies on the container's inputs, and ``InitialUnknowns``."""
    structure = ET.SubElement(root, "ModelStructure")
    outs = ET.SubElement(structure, "Outputs")
    inputs_by_instance: dict[str, list[_Port]] = {}
    for p in ports:
        if p.causality == "input":
            inputs_by_instance.setdefault(p.instance, []).append(p)
    for p in ports:
        if p.causality != "output":
            continue
        # Within one instant only the component's own feedthrough reaches an output: the container copies
        # connections only inside doStep.
        deps = [
            index_of[i.name]
            for i in inputs_by_instance.get(p.instance, [])
            if p.var.dependencies is None or i.var.name in p.var.dependencies
        ]
        ET.SubElement(outs, "Unknown", index=str(index_of[p.name]), dependencies=" ".join(map(str, sorted(deps))))
    initial = ET.SubElement(structure, "InitialUnknowns")
    for p in ports:
        if p.causality == "output":
            ET.SubElement(initial, "Unknown", index=str(index_of[p.name]))
