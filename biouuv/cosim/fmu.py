"""One FMU over fmpy: its description (variables, units, dependencies) and a running instance.

Works for FMI 2.0 and FMI 3.0 co-simulation FMUs, ours or third-party. The stepping loop uses
:class:`RealPort` objects — value-reference and value arrays allocated once — so a get or set of all of an
FMU's connected reals costs one C call, with no per-step allocation or dictionary lookup.
"""

from __future__ import annotations

import hashlib
import math
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fmpy.fmi1 import FMICallException
from fmpy.model_description import ModelDescription, read_model_description

from biouuv import units
from biouuv.archive import ArchiveError, check_model_description_xml, safe_extract, unsupported_fmi_version

STATUS_NAMES = ("ok", "warning", "discard", "error", "fatal", "pending")
REAL_TYPES = ("Real", "Float64", "Float32")
#: declared types the stepping loop moves in one vectorised C call (:class:`RealPort`); every other type
#: goes through :meth:`FmuInstance.get_value`/:meth:`FmuInstance.set_value`
FAST_TYPES = ("Real", "Float64")
INTEGER_TYPES = (
    "Integer",
    "Enumeration",
    "Int8",
    "UInt8",
    "Int16",
    "UInt16",
    "Int32",
    "UInt32",
    "Int64",
    "UInt64",
)
#: the fmpy getter/setter suffix (``getFloat32``/``setFloat32``) of each declared type. FMI 2.0 §2.2.7:
#: an Enumeration is read and written as an Integer; FMI 3.0 §2.4.7.6: as an Int64.
ACCESSORS = {
    2: {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean", "String": "String"},
    3: {
        **{name: name for name in ("Float32", "Float64", "Boolean", "String", "Binary")},
        **{name: name for name in INTEGER_TYPES if name.startswith(("Int", "UInt"))},
        "Enumeration": "Int64",
    },
}
#: the folded types a value of which can be recorded (strings and hex-coded binaries are quoted in the CSV)
RECORDABLE_TYPES = ("Real", "Integer", "Boolean", "String", "Binary")


class FmuError(Exception):
    """An FMU that cannot be loaded or used (the message names the file and the cause)."""


class FmuCallError(Exception):
    """An FMI call that failed: returned Discard, Error or Fatal, raised, did not return in time
    (``status`` "timeout") or took its worker process down (``status`` "crashed").

    ``extra`` holds details for the run summary (e.g. ``signal`` of a crashed worker, ``retries``).
    """

    def __init__(
        self,
        instance: str,
        function: str,
        status: str,
        time: float | None,
        log: Sequence[str],
        message: str | None = None,
        extra: dict | None = None,
    ):
        at = f" at t = {time:.9g} s" if time is not None else ""
        super().__init__(message or f"component '{instance}': {function} returned {status}{at}")
        self.instance = instance
        self.function = function
        self.status = status
        self.time = time
        self.log = list(log)
        self.extra = dict(extra or {})


@dataclass(frozen=True)
class VariableInfo:
    """What the master needs to know of one FMU variable."""

    name: str
    value_reference: int
    type: str  # "Real", "Integer", "Boolean", "String" or "Binary" (FMI 3 types folded onto these); "Clock"
    fmi_type: str  # the type as declared (e.g. "Float64")
    causality: str
    variability: str
    initial: str | None
    start: Any
    unit: str | None
    unit_base: tuple[tuple[int, ...], float, float] | None  # SI exponents, factor, offset
    min: float | None
    max: float | None
    description: str
    dependencies: tuple[str, ...] | None = None  # for outputs; None = not declared (all inputs)
    dimensions: int = 0  # FMI 3 array dimensions (0: a scalar)
    #: an Enumeration's declared items as (name, value), from its type (FMI 2 ``TypeDefinitions/SimpleType/
    #: Enumeration``, FMI 3 ``TypeDefinitions/EnumerationType``); None for every other type
    items: tuple[tuple[str, int], ...] | None = None

    @property
    def is_tunable(self) -> bool:
        return self.causality == "parameter" and self.variability == "tunable"

    @property
    def is_fast(self) -> bool:
        """Moved by the loop's vectorised Float64 ports (FMI 2 Real, FMI 3 Float64)."""
        return self.fmi_type in FAST_TYPES


def missing_file(path: Path, what: str) -> str:
    """Why ``path`` cannot be read as a ``what``: it does not exist, or it is no regular file."""
    try:
        exists = path.exists()
    except (OSError, ValueError):
        exists = False
    return f"{what} not found: {path}" if not exists else f"{path} is not a regular file (a folder, a device, a pipe)"


def model_description_problem(model: ModelDescription, xml_path: Path) -> str | None:
    """The first thing wrong in a model description that fmpy reads without complaint, or None: no GUID
    (instantiation token), a variable name used twice or holding a control character (a newline would split
    the results header), a ModelStructure ``index`` outside 1..n (fmpy would take index 0 for the last
    variable)."""
    if not model.guid:
        token = "guid" if str(model.fmiVersion).startswith("2") else "instantiationToken"
        return f"modelDescription.xml has no {token} attribute (the FMU cannot be instantiated without it)"
    seen: set[str] = set()
    for var in model.modelVariables:
        if var.name in seen:
            return f"modelDescription.xml declares the variable '{var.name}' twice (names must be unique)"
        if any(ord(c) < 32 or ord(c) == 127 for c in var.name):
            return f"the variable name {var.name!r} contains a control character"
        seen.add(var.name)
    if str(model.fmiVersion).startswith("2"):
        from lxml import etree

        n = len(model.modelVariables)
        root = etree.parse(str(xml_path), etree.XMLParser(resolve_entities=False, no_network=True)).getroot()
        for el in root.iterfind("ModelStructure/*/Unknown"):
            indices = [el.get("index", ""), *(el.get("dependencies") or "").split()]
            for text in indices:
                if not (text.isdigit() and 1 <= int(text) <= n):
                    return (
                        f"line {el.sourceline}: ModelStructure index '{text}' is not a variable "
                        f"(indices count the ModelVariables from 1 to {n})"
                    )
    return None


def _fold_type(fmi_type: str) -> str:
    if fmi_type in REAL_TYPES:
        return "Real"
    if fmi_type in INTEGER_TYPES:
        return "Integer"
    return fmi_type  # Boolean, String, Binary; Clock (refused by the master)


def _parse_start(value: str | None, kind: str) -> Any:
    if value is None:
        return None
    if kind == "Real":
        return float(value)
    if kind == "Integer":
        return int(value)
    if kind == "Boolean":
        return value in ("true", "1", True)
    if kind == "Binary":
        return value.strip().lower()  # hexadecimal (FMI 3.0 §2.4.7.5): kept as text, like every Binary value here
    return value


def _enumeration_items(var: Any) -> tuple[tuple[str, int], ...] | None:
    """(name, value) of each item of an Enumeration variable's declared type (None: no type declared, which
    a valid model description does not do — then no check is made)."""
    declared = getattr(var, "declaredType", None)
    if declared is None or not declared.items:
        return None
    items = []
    for item in declared.items:
        try:
            items.append((str(item.name), int(item.value)))
        except (TypeError, ValueError):
            return None  # an item without an integer value: nothing to check against
    return tuple(items)


def _float_or_none(value: str | None) -> float | None:
    try:
        return None if value is None else float(value)
    except ValueError:
        return None


@dataclass
class FmuDescription:
    """A loaded (not yet instantiated) FMU: its model description, variables and extracted files."""

    path: Path
    model: ModelDescription
    fmi_major: int
    model_identifier: str
    variables: dict[str, VariableInfo]
    sha256: str
    unzip_dir: Path
    can_get_set_state: bool
    can_serialize_state: bool
    can_handle_variable_step: bool
    default_step: float | None
    default_tolerance: float | None = None  # DefaultExperiment tolerance: given to the FMU at initialisation
    generation_tool: str = ""
    #: FMI 3 ``hasEventMode``: the FMU can enter Event Mode, where it recomputes outputs after inputs are set
    has_event_mode: bool = False
    _tmp: Any = field(default=None, repr=False)

    @classmethod
    def load(cls, path: Path) -> FmuDescription:
        """Read, validate (a safe archive, a sound model description) and extract ``path``; raises
        :class:`FmuError` with a clear message."""
        path = Path(path)
        if not path.is_file():
            raise FmuError(missing_file(path, "FMU file"))
        try:
            with open(path, "rb") as fh:
                digest = hashlib.file_digest(fh, "sha256").hexdigest()  # in chunks: the file may be huge
        except OSError as exc:
            raise FmuError(f"{path}: cannot read the file ({exc.strerror})") from exc
        tmp = tempfile.TemporaryDirectory(prefix=f"biouuv_{path.stem}_")
        unzip_dir = Path(tmp.name)
        try:
            safe_extract(path, unzip_dir)
            check_model_description_xml(unzip_dir / "modelDescription.xml", path)
            if (problem := unsupported_fmi_version(unzip_dir / "modelDescription.xml")) is not None:
                raise FmuError(f"{path}: {problem}")
            return cls.from_directory(path, unzip_dir, digest, tmp)
        except ArchiveError as exc:
            tmp.cleanup()
            raise FmuError(str(exc)) from exc
        except FmuError:
            tmp.cleanup()
            raise
        except Exception as exc:
            tmp.cleanup()
            raise FmuError(f"{path}: not a readable FMU ({type(exc).__name__}: {exc})") from exc

    @classmethod
    def from_directory(cls, path: Path, unzip_dir: Path, sha256: str = "", tmp: Any = None) -> FmuDescription:
        """The description of an FMU already extracted (and checked) into ``unzip_dir`` (the isolated
        worker process uses the master's extraction); ``tmp`` owns the folder, if anyone does."""
        path = Path(path)
        model = read_model_description(str(Path(unzip_dir) / "modelDescription.xml"), validate=False)
        if model.coSimulation is None:
            declared = "scheduled execution" if getattr(model, "scheduledExecution", None) else "model exchange"
            raise FmuError(f"{path}: not a co-simulation FMU (only {declared} is declared); biouuv runs co-simulation")
        try:
            fmi_major = int(str(model.fmiVersion).split(".")[0])
        except ValueError:
            fmi_major = 0
        if fmi_major not in (2, 3):
            raise FmuError(f"{path}: FMI {model.fmiVersion} is not supported (FMI 2.0 and 3.0 are)")
        if (problem := model_description_problem(model, Path(unzip_dir) / "modelDescription.xml")) is not None:
            raise FmuError(f"{path}: {problem}")
        unit_table = {u.name: u for u in (model.unitDefinitions or [])}
        variables: dict[str, VariableInfo] = {}
        for var in model.modelVariables:
            kind = _fold_type(var.type)
            unit = var.unit or (var.declaredType.unit if var.declaredType is not None else None)
            variables[var.name] = VariableInfo(
                name=var.name,
                value_reference=var.valueReference,
                type=kind,
                fmi_type=var.type,
                causality=var.causality or "local",
                variability=var.variability or ("continuous" if kind == "Real" else "discrete"),
                initial=var.initial,
                start=var.start if getattr(var, "dimensions", None) else _parse_start(var.start, kind),
                unit=unit if kind == "Real" else None,
                unit_base=_unit_base(unit, unit_table) if kind == "Real" else None,
                min=_float_or_none(var.min),
                max=_float_or_none(var.max),
                description=var.description or "",
                dimensions=len(getattr(var, "dimensions", None) or ()),
                items=_enumeration_items(var) if var.type == "Enumeration" else None,
            )
        for unknown in model.outputs:
            if unknown.variable is None or unknown.variable.name not in variables:
                raise FmuError(f"{path}: ModelStructure/Outputs names a variable that does not exist")
            info = variables[unknown.variable.name]
            deps = None if unknown.dependencies is None else tuple(d.name for d in unknown.dependencies)
            variables[info.name] = VariableInfo(**{**info.__dict__, "dependencies": deps})
        cs = model.coSimulation
        experiment = model.defaultExperiment
        return cls(
            path=path,
            model=model,
            fmi_major=fmi_major,
            model_identifier=cs.modelIdentifier,
            variables=variables,
            sha256=sha256,
            unzip_dir=Path(unzip_dir),
            can_get_set_state=bool(cs.canGetAndSetFMUstate),
            can_serialize_state=bool(cs.canSerializeFMUstate),
            can_handle_variable_step=bool(getattr(cs, "canHandleVariableCommunicationStepSize", True)),
            default_step=_float_or_none(experiment.stepSize) if experiment is not None else None,
            default_tolerance=_float_or_none(experiment.tolerance) if experiment is not None else None,
            generation_tool=model.generationTool or "",
            has_event_mode=fmi_major == 3 and bool(getattr(cs, "hasEventMode", False)),
            _tmp=tmp,
        )

    def unsupported(self) -> str | None:
        """Why the master cannot run this FMU (None: it can): no binary for this platform, FMI 3 arrays or
        clocks. ``biouuv info`` and ``validate`` still read such an FMU; binding refuses it."""
        binary = binary_path(self.unzip_dir, self.fmi_major, self.model_identifier)
        if not binary.is_file():
            found = sorted(p.name for p in (self.unzip_dir / "binaries").glob("*") if p.is_dir())
            return (
                f"{self.path.name} has no co-simulation binary for this platform ({binary.parent.name}: "
                f"binaries/{binary.parent.name}/{binary.name} is missing; it has {', '.join(found) or 'no binaries'})"
            )
        arrays = [v.name for v in self.variables.values() if v.dimensions]
        if arrays:
            return (
                f"{self.path.name} has FMI 3 array variables ({', '.join(arrays[:6])}"
                f"{', ...' if len(arrays) > 6 else ''}), which biouuv does not support (scalar variables only)"
            )
        clocks = [v.name for v in self.variables.values() if v.type == "Clock"]
        if clocks:
            return (
                f"{self.path.name} has clocks ({', '.join(clocks[:6])}), which biouuv does not support "
                "(clocked co-simulation and scheduled execution)"
            )
        return None

    def close(self) -> None:
        """Remove the extracted files."""
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None


def binary_path(unzip_dir: Path, fmi_major: int, model_identifier: str) -> Path:
    """Where the FMU's shared library for this platform lies (FMI 2.0 §2.4 ``linux64``, FMI 3.0 §2.5
    ``x86_64-linux``; fmpy names both)."""
    from fmpy import platform as fmi2_platform
    from fmpy import platform_tuple, sharedLibraryExtension

    folder = fmi2_platform if fmi_major == 2 else platform_tuple
    return Path(unzip_dir) / "binaries" / folder / f"{model_identifier}{sharedLibraryExtension}"


def _unit_base(unit: str | None, table: dict) -> tuple[tuple[int, ...], float, float] | None:
    """SI exponents, factor and offset of ``unit``: from the FMU's UnitDefinitions, else our own table."""
    if not unit:
        return None
    definition = table.get(unit)
    if definition is not None and definition.baseUnit is not None:
        b = definition.baseUnit
        exps = tuple(int(getattr(b, n)) for n in units.BASE_UNITS)
        return exps, float(b.factor), float(b.offset)
    try:
        exps, factor = units.parse_unit(unit)
    except units.UnitError:
        return None
    return exps, factor, 0.0


class RealPort:
    """Preallocated ctypes arrays for one vectorised get or set of Real variables of one instance."""

    __slots__ = ("_function", "_values", "_vrs", "component", "count", "instance", "name")

    def __init__(self, instance: FmuInstance, value_references: Sequence[int], setter: bool):
        self.instance = instance
        self.count = len(value_references)
        fmu = instance.fmu
        if instance.description.fmi_major == 2:
            from fmpy.fmi2 import fmi2Real, fmi2ValueReference

            self.name = "fmi2SetReal" if setter else "fmi2GetReal"
            self._vrs = (fmi2ValueReference * self.count)(*value_references)
            self._values = (fmi2Real * self.count)()
        else:
            from fmpy.fmi3 import fmi3Float64, fmi3ValueReference

            self.name = "fmi3SetFloat64" if setter else "fmi3GetFloat64"
            self._vrs = (fmi3ValueReference * self.count)(*value_references)
            self._values = (fmi3Float64 * self.count)()
        self._function = fmu._functions[self.name]
        self.component = fmu.component

    def get(self) -> list[float]:
        """Read the values (one C call)."""
        if self.count:
            status = self._function(self.component, self._vrs, self.count, self._values, self.count)
            if status > 1:
                raise self.instance.call_error(self.name, status)
        return self._values[:]

    def set(self, values: Sequence[float]) -> None:
        """Write the values (one C call)."""
        if self.count:
            self._values[:] = values
            status = self._function(self.component, self._vrs, self.count, self._values, self.count)
            if status > 1:
                raise self.instance.call_error(self.name, status)


class FmuInstance:
    """An instantiated FMU: lifecycle, typed get/set, doStep with status handling, state save/restore."""

    def __init__(self, description: FmuDescription, instance_name: str, logging: bool = True, event_mode: bool = False):
        self.description = description
        self.name = instance_name
        #: FMI 3 ``eventModeUsed``: instantiated to use Event Mode (:meth:`enter_event_mode`); the FMU is then in
        #: Event Mode after initialisation and after a step that reports ``eventHandlingNeeded``
        self.event_mode = event_mode and description.fmi_major == 3 and description.has_event_mode
        self.log: list[str] = []
        self.log_total = 0  # lines ever logged (``log`` keeps the last 200)
        self.time: float | None = None
        self.dead = False  # after Error or Fatal only freeing the instance is allowed
        self.fatal = False  # after Fatal not even that (pythonfmu has already freed it)
        md = description.model
        kwargs = dict(
            guid=md.guid,
            unzipDirectory=str(description.unzip_dir),
            modelIdentifier=description.model_identifier,
            instanceName=instance_name,
        )
        try:
            if description.fmi_major == 2:
                from fmpy.fmi2 import FMU2Slave

                self.fmu = FMU2Slave(**kwargs)
            else:
                from fmpy.fmi3 import FMU3Slave

                self.fmu = FMU3Slave(**kwargs)
        except Exception as exc:
            raise FmuError(f"{description.path}: cannot load the binary ({exc})") from exc
        self._logging = logging
        self._callbacks: Any = None
        self._raw_do_step: Any = None
        self._component: Any = None

    # ---- logging -------------------------------------------------------------------------------------
    def _record_log(self, status: int, category: bytes | None, message: bytes | None) -> None:
        text = message.decode("utf-8", "replace") if isinstance(message, bytes) else str(message)
        cat = category.decode("utf-8", "replace") if isinstance(category, bytes) else (category or "")
        label = STATUS_NAMES[status] if 0 <= status < len(STATUS_NAMES) else str(status)
        self.log.append(f"[{label}{'/' + cat if cat else ''}] {text.rstrip()}")
        self.log_total += 1
        del self.log[:-200]  # keep the last 200 lines

    def note(self, line: str) -> None:
        """Add a line of the master's own to this instance's log."""
        self.log.append(line)
        self.log_total += 1
        del self.log[:-200]

    def call_error(self, function: str, status: int) -> FmuCallError:
        label = STATUS_NAMES[status] if 0 <= status < len(STATUS_NAMES) else f"status {status}"
        if status >= 3:
            self.dead = True
        if status == 4:
            self.fatal = True
        return FmuCallError(self.name, function, label, self.time, self.log[-20:])

    def _guard(self, function: str, call: Any, *args: Any) -> Any:
        try:
            return call(*args)
        except FMICallException as exc:
            raise self.call_error(function, exc.status) from exc
        except FmuCallError:
            raise
        except Exception as exc:
            self.dead = True
            raise FmuCallError(self.name, function, f"an exception ({exc})", self.time, self.log[-20:]) from exc

    # ---- lifecycle -----------------------------------------------------------------------------------
    def instantiate(self) -> None:
        if self.description.fmi_major == 2:
            from fmpy import calloc, free
            from fmpy.fmi2 import (
                fmi2CallbackAllocateMemoryTYPE,
                fmi2CallbackFreeMemoryTYPE,
                fmi2CallbackFunctions,
                fmi2CallbackLoggerTYPE,
            )

            callbacks = fmi2CallbackFunctions()
            callbacks.logger = fmi2CallbackLoggerTYPE(
                lambda env, name, status, category, message: self._record_log(status, category, message)
            )
            callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
            callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
            self._callbacks = callbacks
            self._guard("fmi2Instantiate", self.fmu.instantiate, False, callbacks, self._logging)
            self._raw_do_step = self.fmu._functions["fmi2DoStep"]
            self._component = self.fmu.component
        else:
            self._guard(
                "fmi3InstantiateCoSimulation",
                lambda: self.fmu.instantiate(
                    loggingOn=self._logging,
                    eventModeUsed=self.event_mode,
                    logMessage=lambda env, status, category, message: self._record_log(status, category, message),
                ),
            )

    def enter_initialization(self, start: float, stop: float | None, tolerance: float | None = None) -> None:
        self.time = start
        if self.description.fmi_major == 2:
            self._guard("fmi2SetupExperiment", self.fmu.setupExperiment, tolerance, start, stop)
            self._guard("fmi2EnterInitializationMode", self.fmu.enterInitializationMode)
        else:
            self._guard("fmi3EnterInitializationMode", self.fmu.enterInitializationMode, tolerance, start, stop)

    def exit_initialization(self) -> None:
        """Leave initialisation. An FMU instantiated with :attr:`event_mode` is then in Event Mode (FMI 3.0
        co-simulation with ``eventModeUsed``): the caller ends it with :meth:`leave_event_mode` before the
        first step."""
        self._guard("ExitInitializationMode", self.fmu.exitInitializationMode)

    # ---- FMI 3 Event Mode ----------------------------------------------------------------------------
    def enter_event_mode(self) -> None:
        """fmi3EnterEventMode (only for an instance with :attr:`event_mode`): from here on the FMU recomputes
        its outputs after its inputs are set, until :meth:`leave_event_mode`."""
        self._guard("fmi3EnterEventMode", self.fmu.enterEventMode)

    def update_discrete_states(self) -> str | None:
        """fmi3UpdateDiscreteStates until ``discreteStatesNeedUpdate`` is false (at most 100 times), in Event
        Mode. Returns a termination request (``terminateSimulation``) if the FMU made one."""
        for _ in range(100):
            update, terminate, *_ = self._guard("fmi3UpdateDiscreteStates", self.fmu.updateDiscreteStates)
            if terminate:
                at = f" at t = {self.time:.9g} s" if self.time is not None else ""
                said = (
                    f"component '{self.name}' asked to end the simulation: fmi3UpdateDiscreteStates returned "
                    f"terminateSimulation = true{at}"
                )
                self.note(f"[master] {said}")
                return said
            if not update:
                return None
        raise FmuCallError(
            self.name,
            "fmi3UpdateDiscreteStates",
            "an event iteration that never ends",
            self.time,
            self.log[-20:],
            message=f"component '{self.name}': discreteStatesNeedUpdate was still true after 100 "
            "fmi3UpdateDiscreteStates calls",
        )

    def enter_step_mode(self) -> None:
        self._guard("fmi3EnterStepMode", self.fmu.enterStepMode)

    def leave_event_mode(self) -> str | None:
        """:meth:`update_discrete_states`, then fmi3EnterStepMode; returns a termination request, if any."""
        request = self.update_discrete_states()
        self.enter_step_mode()
        return request

    def do_step(self, t: float, h: float) -> str | None:
        """fmi2DoStep / fmi3DoStep; raises :class:`FmuCallError` unless OK/Warning.

        A request to end the simulation from a step that reached t + h is not a failure: the method
        returns what the FMU said (FMI 3 ``terminateSimulation``; FMI 2 fmi2Discard with ``fmi2Terminated``
        true and ``fmi2LastSuccessfulTime`` = t + h), else None. A step that stopped short stays a failure
        even with the request (a discard, which ``retry_on_discard`` may retry): pythonfmu reports
        ``fmi2Terminated`` for every exception in a Python FMU, which must not end a run as a success."""
        raw = self._raw_do_step
        if raw is not None:  # FMI 2.0: the C function directly, without fmpy's per-call wrapper
            status = raw(self._component, t, h, 1)
            if status > 1:
                self.time = t
                if status == 2:
                    return self._fmi2_discard(t, h)
                raise self.call_error("fmi2DoStep", status)
            self.time = t + h
            return None
        try:
            if self.description.fmi_major == 2:
                self.fmu.doStep(t, h)
            else:
                event, terminate, early, last = self.fmu.doStep(t, h)
                reached = not early or math.isclose(last, t + h, rel_tol=0, abs_tol=1e-12 * max(1.0, abs(t + h)))
                if terminate:
                    return self._terminated("fmi3DoStep", "returned terminateSimulation = true", t, h, reached, last)
                if not reached:
                    raise FmuCallError(self.name, "fmi3DoStep", f"early return at {last}", t, self.log[-20:])
                if event and self.event_mode:  # eventHandlingNeeded: the FMU's event is handled at t + h
                    self.time = t + h
                    self._guard("fmi3EnterEventMode", self.fmu.enterEventMode)
                    return self.leave_event_mode()
        except FMICallException as exc:
            self.time = t
            raise self.call_error("doStep", exc.status) from exc
        self.time = t + h
        return None

    def _fmi2_discard(self, t: float, h: float) -> str | None:
        """fmi2Discard from fmi2DoStep: a termination request (FMI 2.0 §4.2.3: fmi2GetBooleanStatus
        (fmi2Terminated)) or a step not completed."""
        from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated

        try:
            terminated = self.fmu.getBooleanStatus(fmi2Terminated)
        except Exception:  # the status functions are optional in practice: no answer is no request
            terminated = False
        if terminated:
            try:
                last = self.fmu.getRealStatus(fmi2LastSuccessfulTime)
            except Exception:
                last = t
            if math.isclose(last, t + h, rel_tol=0, abs_tol=1e-12 * max(1.0, abs(t + h))):
                said = "returned fmi2Discard with fmi2Terminated = true"
                return self._terminated("fmi2DoStep", said, t, h, True, last)
            self.note(f"[master] fmi2Terminated is true, but the step ended at {last:.9g} s, short of {t + h:.9g} s")
        raise self.call_error("fmi2DoStep", 2)

    def _terminated(self, function: str, said: str, t: float, h: float, reached: bool, last: float) -> str:
        if not reached:
            self.time = t
            message = (
                f"component '{self.name}': {function} {said} at t = {last:.9g} s, short of the communication "
                f"point {t + h:.9g} s: the step was not completed"
            )
            raise FmuCallError(self.name, function, "terminated", t, self.log[-20:], message=message)
        self.time = t + h
        return f"component '{self.name}' asked to end the simulation: {function} {said} at t = {t + h:.9g} s"

    def real_port(self, value_references: Sequence[int], setter: bool) -> RealPort:
        return RealPort(self, value_references, setter)

    def _accessor(self, var: VariableInfo, what: str) -> str:
        suffix = ACCESSORS[self.description.fmi_major].get(var.fmi_type)
        if suffix is None:
            raise FmuError(f"{self.name}.{var.name}: type {var.fmi_type} cannot be {what}")
        return suffix

    def set_value(self, var: VariableInfo, value: Any) -> None:
        """Set one variable of any type through its own setter (used at initialisation, for events and for
        the connections that are not Float64, not in the Float64 ports). A Binary value is hexadecimal text."""
        suffix = self._accessor(var, "set")
        if var.type == "Real":
            value = float(value)
        elif var.type == "Integer":
            value = int(value)
        elif var.type == "Boolean":
            value = bool(value)
        elif var.type == "Binary":
            value = bytes.fromhex(value) if isinstance(value, str) else bytes(value)
        else:
            value = str(value)
        self._guard(f"set{suffix}", getattr(self.fmu, f"set{suffix}"), [var.value_reference], [value])

    def get_value(self, var: VariableInfo) -> Any:
        """Get one variable of any type through its own getter (a Binary value as hexadecimal text)."""
        suffix = self._accessor(var, "read")
        value = self._guard(f"get{suffix}", getattr(self.fmu, f"get{suffix}"), [var.value_reference])[0]
        if var.type == "Boolean":
            return bool(value)
        if isinstance(value, bytes):
            return value.hex() if var.type == "Binary" else value.decode("utf-8", "replace")
        return value

    # ---- state ---------------------------------------------------------------------------------------
    def get_state(self) -> Any:
        return self._guard("getFMUstate", self.fmu.getFMUState)

    def set_state(self, state: Any) -> None:
        self._guard("setFMUstate", self.fmu.setFMUState, state)

    def free_state(self, state: Any) -> None:
        self._guard("freeFMUstate", self.fmu.freeFMUState, state)

    def terminate_and_free(self) -> None:
        """Terminate (if alive) and free the instance; never raises (it runs on every exit path)."""
        fmu = self.fmu
        if getattr(fmu, "component", None) is None:
            return
        try:
            if not self.dead:
                fmu.terminate()
        except Exception as exc:
            self.note(f"[terminate] {exc}")
        try:
            if self.fatal:
                fmu.freeLibrary()  # after Fatal the instance may already be gone: do not free it twice
            else:
                fmu.freeInstance()
        except Exception as exc:
            self.note(f"[free] {exc}")
        fmu.component = None
