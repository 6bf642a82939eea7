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
    type: str  # "Real", "Integer", "Boolean" or "String" (FMI 3 types folded onto these)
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

    @property
    def is_tunable(self) -> bool:
        return self.causality == "parameter" and self.variability == "tunable"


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
    if fmi_type in ("Boolean", "String"):
        return fmi_type
    return fmi_type  # Binary, Clock: not connectable here


def _parse_start(value: str | None, kind: str) -> Any:
    if value is None:
        return None
    if kind == "Real":
        return float(value)
    if kind == "Integer":
        return int(value)
    if kind == "Boolean":
        return value in ("true", "1", True)
    return value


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
            raise FmuError(f"{path}: not a co-simulation FMU (only model exchange is declared)")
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
                start=_parse_start(var.start, kind),
                unit=unit if kind == "Real" else None,
                unit_base=_unit_base(unit, unit_table) if kind == "Real" else None,
                min=_float_or_none(var.min),
                max=_float_or_none(var.max),
                description=var.description or "",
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
            _tmp=tmp,
        )

    def close(self) -> None:
        """Remove the extracted files."""
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None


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

    def __init__(self, description: FmuDescription, instance_name: str, logging: bool = True):
        self.description = description
        self.name = instance_name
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
        self._guard("ExitInitializationMode", self.fmu.exitInitializationMode)

    def do_step(self, t: float, h: float) -> None:
        """fmi2DoStep / fmi3DoStep; raises :class:`FmuCallError` unless OK/Warning."""
        raw = self._raw_do_step
        if raw is not None:  # FMI 2.0: the C function directly, without fmpy's per-call wrapper
            status = raw(self._component, t, h, 1)
            if status > 1:
                self.time = t
                raise self.call_error("fmi2DoStep", status)
            self.time = t + h
            return
        try:
            if self.description.fmi_major == 2:
                self.fmu.doStep(t, h)
            else:
                _, terminate, early, last = self.fmu.doStep(t, h)
                if terminate:
                    raise FmuCallError(self.name, "fmi3DoStep", "terminateSimulation", t, self.log[-20:])
                if early and not math.isclose(last, t + h, rel_tol=0, abs_tol=1e-12):
                    raise FmuCallError(self.name, "fmi3DoStep", f"early return at {last}", t, self.log[-20:])
        except FMICallException as exc:
            self.time = t
            raise self.call_error("doStep", exc.status) from exc
        self.time = t + h

    def real_port(self, value_references: Sequence[int], setter: bool) -> RealPort:
        return RealPort(self, value_references, setter)

    def set_value(self, var: VariableInfo, value: Any) -> None:
        """Set one variable of any type (used at initialisation and for events, not in the loop)."""
        vr = [var.value_reference]
        fmu = self.fmu
        v3 = self.description.fmi_major == 3
        if var.type == "Real":
            fn = fmu.setFloat64 if v3 else fmu.setReal
            self._guard("setReal", fn, vr, [float(value)])
        elif var.type == "Integer":
            fn = (fmu.setInt32 if var.fmi_type in ("Int32", "Enumeration") else fmu.setInt64) if v3 else fmu.setInteger
            self._guard("setInteger", fn, vr, [int(value)])
        elif var.type == "Boolean":
            self._guard("setBoolean", fmu.setBoolean, vr, [bool(value)])
        elif var.type == "String":
            self._guard("setString", fmu.setString, vr, [str(value)])
        else:
            raise FmuError(f"{self.name}.{var.name}: type {var.fmi_type} cannot be set")

    def get_value(self, var: VariableInfo) -> Any:
        """Get one variable of any type."""
        vr = [var.value_reference]
        fmu = self.fmu
        v3 = self.description.fmi_major == 3
        if var.type == "Real":
            return self._guard("getReal", fmu.getFloat64 if v3 else fmu.getReal, vr)[0]
        if var.type == "Integer":
            fn = (fmu.getInt32 if var.fmi_type in ("Int32", "Enumeration") else fmu.getInt64) if v3 else fmu.getInteger
            return self._guard("getInteger", fn, vr)[0]
        if var.type == "Boolean":
            return bool(self._guard("getBoolean", fmu.getBoolean, vr)[0])
        if var.type == "String":
            value = self._guard("getString", fmu.getString, vr)[0]
            return value.decode("utf-8") if isinstance(value, bytes) else value
        raise FmuError(f"{self.name}.{var.name}: type {var.fmi_type} cannot be read")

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
