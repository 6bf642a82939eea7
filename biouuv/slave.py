"""The one base class every biouuv component FMU derives from.

A component declares its interface in one table, ``VARIABLES``, of :class:`Var` rows (name, causality,
variability, unit, start, description, min/max and, for outputs, which inputs each output depends on), and
implements the model in three hooks:

- :meth:`BiouuvSlave.setup` — build derived objects from the parameters and set the initial state
  (called once, lazily, after the parameters are known: at the first output request in initialisation
  mode or at ``exitInitializationMode``);
- :meth:`BiouuvSlave.step` — advance the internal state from ``t`` to ``t + h`` with the inputs held;
- :meth:`BiouuvSlave.compute_outputs` — write the outputs from the state and the current inputs
  (``y = g(x, u)``). It is called after every step, and again lazily when an input that some output
  depends on (direct feedthrough) changes, so ``getReal`` after ``setReal`` sees consistent values, as
  FMI 2.0 requires.

The base class provides what pythonfmu 0.7.0 gets wrong by default (see ``FMI-NOTES.md``):

- FMU state get/set/serialise covers *all* instance state — every attribute of the instance except the
  declared ``STATIC_ATTRIBUTES`` (objects that never change after :meth:`setup`) is deep-copied and
  pickled, so integrator memory, random generators and latched commands round-trip exactly;
- no exception escapes ``do_step``: the traceback is logged (category ``logStatusError``) and the step
  returns ``False``, which pythonfmu reports as ``fmi2Discard``;
- values live in one list indexed by value reference, so ``getReal``/``setReal`` cost one list
  comprehension, not one Python call per variable.

This module must import nothing of ours but itself: the builder bundles it into every FMU under a module
name unique to that FMU.
"""

from __future__ import annotations

import copy
import math
import pickle
import sys
import traceback
from abc import abstractmethod
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Causality, Fmi2Status, Fmi2Variability
from pythonfmu.variables import Boolean, Integer, Real, String

#: FMI 2.0 causalities and variabilities a component may declare.
CAUSALITIES = ("parameter", "input", "output", "local")
VARIABILITIES = ("constant", "fixed", "tunable", "discrete", "continuous")


@dataclass(frozen=True)
class Var:
    """One row of a component's variable table.

    ``depends`` is meaningful for outputs only: the names of the inputs the output depends on *directly*
    (feedthrough within a communication point). ``()`` means the output is a function of the state alone;
    the builder writes it to ``ModelStructure/Outputs`` so masters can tell real algebraic loops from
    false ones. ``type`` is inferred from ``start`` when not given (float → Real, bool → Boolean, int →
    Integer, str → String).
    """

    name: str
    causality: str
    start: float | int | bool | str = 0.0
    unit: str = "1"
    description: str = ""
    variability: str | None = None
    depends: tuple[str, ...] = ()
    min: float | None = None
    max: float | None = None
    type: str | None = None
    choices: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        if self.causality not in CAUSALITIES:
            raise ValueError(f"variable {self.name!r}: causality must be one of {CAUSALITIES}")
        if self.variability is not None and self.variability not in VARIABILITIES:
            raise ValueError(f"variable {self.name!r}: variability must be one of {VARIABILITIES}")
        if self.type is None:
            inferred = {bool: "Boolean", int: "Integer", float: "Real", str: "String"}[type(self.start)]
            object.__setattr__(self, "type", inferred)
        if self.variability is None:
            default = "fixed" if self.causality == "parameter" else "continuous"
            if self.type != "Real" and default == "continuous":
                default = "discrete"
            object.__setattr__(self, "variability", default)

    @property
    def fmi_initial(self) -> str | None:
        """The ``initial`` attribute the builder declares (FMI 2.0 table of combinations)."""
        if self.causality == "parameter":
            return "exact"
        if self.causality == "output":
            return "calculated"
        if self.causality == "local":
            return "calculated"
        return None  # inputs carry no initial attribute


def vector(
    name: str,
    size: int,
    causality: str,
    *,
    start: float | Sequence[float] = 0.0,
    unit: str = "1",
    description: str = "",
    depends: Iterable[str] = (),
    variability: str | None = None,
    min: float | None = None,
    max: float | None = None,
) -> tuple[Var, ...]:
    """Rows ``name[1]`` … ``name[size]`` (FMI structured naming). ``{i}`` in ``description`` is the index."""
    starts = [float(start)] * size if np.isscalar(start) else [float(s) for s in start]  # type: ignore[arg-type]
    if len(starts) != size:
        raise ValueError(f"vector {name!r}: {len(starts)} start values for size {size}")
    return tuple(
        Var(
            f"{name}[{i}]",
            causality,
            start=starts[i - 1],
            unit=unit,
            description=description.format(i=i),
            depends=tuple(depends),
            variability=variability,
            min=min,
            max=max,
        )
        for i in range(1, size + 1)
    )


def matrix(
    name: str, rows: int, cols: int, causality: str, *, unit: str = "1", description: str = "", **kw: Any
) -> tuple[Var, ...]:
    """Rows ``name[i,j]`` in row-major order. ``{i}``/``{j}`` in ``description`` are the indices."""
    return tuple(
        Var(f"{name}[{i},{j}]", causality, unit=unit, description=description.format(i=i, j=j), **kw)
        for i in range(1, rows + 1)
        for j in range(1, cols + 1)
    )


_CAUSALITY = {
    "parameter": Fmi2Causality.parameter,
    "input": Fmi2Causality.input,
    "output": Fmi2Causality.output,
    "local": Fmi2Causality.local,
}
_VARIABILITY = {v: getattr(Fmi2Variability, v) for v in VARIABILITIES}
_PYTHONFMU_TYPE = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
_CAST = {"Real": float, "Integer": int, "Boolean": bool, "String": str}

# Attributes of the base classes that are not model state (never copied into an FMU state).
_BASE_ATTRIBUTES = frozenset(
    {
        "vars",
        "instance_name",
        "resources",
        "visible",
        "log_queue",
        "guid",
        "author",
        "license",
        "version",
        "copyright",
        "modelName",
        "description",
        "default_experiment",
        "_index",
        "_vector_index",
        "_vector_slice",
        "_feedthrough_inputs",
        "_parameter_refs",
        "_set_kinds",
    }
)


# what setting a variable implies (see BiouuvSlave._set)
_PLAIN, _FEEDTHROUGH_INPUT, _PARAMETER = 0, 1, 2


class ComponentError(Exception):
    """A problem with a component's parameters or inputs, reported to the importer's log."""


class BiouuvSlave(Fmi2Slave):
    """Base class of every biouuv component FMU (see the module docstring for the contract)."""

    #: The interface: one :class:`Var` per FMI variable, in value-reference order.
    VARIABLES: ClassVar[tuple[Var, ...]] = ()
    #: One-line model description written to ``modelDescription.xml``.
    DESCRIPTION: ClassVar[str] = ""
    #: Suggested experiment (start, stop, step) for ``DefaultExperiment``.
    DEFAULT_EXPERIMENT: ClassVar[tuple[float, float, float]] = (0.0, 10.0, 0.001)
    #: Files (relative to the wrapper module's folder) the FMU needs at run time; the builder bundles them.
    RESOURCES: ClassVar[tuple[str, ...]] = ()
    #: Attributes that never change after :meth:`setup` (large precomputed tables): not part of FMU state.
    STATIC_ATTRIBUTES: ClassVar[tuple[str, ...]] = ()

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.description = self.DESCRIPTION or (self.__class__.__doc__ or "").strip().splitlines()[0]
        self._index: dict[str, int] = {}
        self._vector_index: dict[str, list[int]] = {}
        self.values: list[Any] = []
        self.time = 0.0
        self._needs_setup = True
        self._outputs_stale = True
        self._initialised = False
        feedthrough: set[str] = set()
        for var in self.VARIABLES:
            feedthrough.update(var.depends)
        self._feedthrough_inputs = frozenset(feedthrough)
        for ref, var in enumerate(self.VARIABLES):
            self._index[var.name] = ref
            base = var.name.split("[", 1)[0]
            if "[" in var.name:
                self._vector_index.setdefault(base, []).append(ref)
            self.values.append(_CAST[var.type](var.start))
            self._register(ref, var)
        # vector elements are declared consecutively (vector()/matrix()), so each vector is a slice
        self._vector_slice: dict[str, tuple[int, int]] = {}
        for base, refs in self._vector_index.items():
            if refs != list(range(refs[0], refs[0] + len(refs))):
                raise ValueError(f"{type(self).__name__}: the elements of vector '{base}' must be declared together")
            self._vector_slice[base] = (refs[0], refs[0] + len(refs))
        self._parameter_refs = frozenset(ref for ref, var in enumerate(self.VARIABLES) if var.causality == "parameter")
        self._set_kinds = [
            _PARAMETER if var.causality == "parameter" else _FEEDTHROUGH_INPUT if var.name in feedthrough else _PLAIN
            for var in self.VARIABLES
        ]

    def _register(self, ref: int, var: Var) -> None:
        """Declare the variable to pythonfmu (it writes the XML; the builder completes it)."""
        values = self.values
        pyvar = _PYTHONFMU_TYPE[var.type](
            var.name,
            causality=_CAUSALITY[var.causality],
            variability=_VARIABILITY[var.variability],
            description=var.description or None,
            getter=lambda: values[ref],
            setter=None,
        )
        self.register_variable(pyvar, nested=False)
        if pyvar.value_reference != ref:  # pragma: no cover - guards the index/ref identity we rely on
            raise RuntimeError("value references must follow the VARIABLES order")

    # ---- hooks for components -------------------------------------------------------------------------
    def setup(self) -> None:
        """Build derived objects from the parameters and set the initial state (default: nothing)."""

    @abstractmethod
    def step(self, t: float, h: float) -> None:
        """Advance the internal state from ``t`` to ``t + h`` with the inputs held constant."""

    @abstractmethod
    def compute_outputs(self, t: float) -> None:
        """Write every output from the state and the current inputs at time ``t``."""

    # ---- value access for components ------------------------------------------------------------------
    def get(self, name: str) -> Any:
        """Value of scalar ``name``, or a float array for a vector/matrix base name (``"q"`` → q[1..n])."""
        ref = self._index.get(name)
        if ref is not None:
            return self.values[ref]
        start, stop = self._vector_slice[name]
        return np.array(self.values[start:stop], dtype=float)

    def set(self, name: str, value: Any) -> None:
        """Set scalar ``name`` or every element of vector ``name`` (row-major for matrices)."""
        ref = self._index.get(name)
        if ref is not None:
            self.values[ref] = value
            return
        start, stop = self._vector_slice[name]
        flat = value.ravel().tolist() if isinstance(value, np.ndarray) else [float(v) for v in np.ravel(value)]
        if len(flat) != stop - start:
            raise ValueError(f"{name}: {len(flat)} values for {stop - start} elements")
        self.values[start:stop] = flat

    def resource_path(self, relative: str) -> Path:
        """Path of a file declared in ``RESOURCES``, inside this instance's own extracted FMU.

        pythonfmu gives each instance its FMU's resources folder; the builder bundles the file beside the
        wrapper module there. The module's ``__file__`` is not used: a process shares one module between all
        instances of an FMU, and the folder it was first loaded from may already be gone. Outside an FMU (the
        class used directly) the file is found beside the wrapper module.
        """
        module = type(self).__module__
        if self.resources:
            root = Path(str(self.resources).removeprefix("file://"))
            candidate = root.joinpath(*module.split(".")[:-1], relative)
            if candidate.is_file():
                return candidate
        return Path(sys.modules[module].__file__).resolve().parent / relative  # type: ignore[arg-type]

    def log_error(self, message: str) -> None:
        """Log ``message`` with status Error (shown by importers with logging on)."""
        self.log(message, Fmi2Status.error, "logStatusError")

    def log_warning(self, message: str) -> None:
        """Log ``message`` with status Warning."""
        self.log(message, Fmi2Status.warning, "logStatusWarning")

    def check_parameters(self) -> None:
        """Raise :class:`ComponentError` for a parameter outside its declared min/max or choices."""
        for ref in sorted(self._parameter_refs):
            var = self.VARIABLES[ref]
            value = self.values[ref]
            if var.type == "Real" and not math.isfinite(value):
                raise ComponentError(f"parameter {var.name} = {value} is not finite")
            if var.min is not None and value < var.min:
                raise ComponentError(f"parameter {var.name} = {value} is below its minimum {var.min}")
            if var.max is not None and value > var.max:
                raise ComponentError(f"parameter {var.name} = {value} is above its maximum {var.max}")
            if var.choices and value not in var.choices:
                raise ComponentError(f"parameter {var.name} = {value!r} is not one of {var.choices}")

    # ---- FMI plumbing (pythonfmu callbacks) -----------------------------------------------------------
    def _ensure_setup(self) -> None:
        if self._needs_setup:
            self.check_parameters()
            self.setup()
            self._needs_setup = False
            self._outputs_stale = True

    def _refresh_outputs(self) -> None:
        self._ensure_setup()
        if self._outputs_stale:
            self.compute_outputs(self.time)
            self._outputs_stale = False

    def setup_experiment(self, start_time: float, stop_time: float | None, tolerance: float | None) -> None:
        self.time = float(start_time)

    def exit_initialization_mode(self) -> None:
        try:
            self._refresh_outputs()
        except Exception as exc:
            self.log_error(f"{self.instance_name}: initialisation failed: {exc}\n{traceback.format_exc()}")
            raise
        self._initialised = True

    def do_step(self, current_time: float, step_size: float) -> bool:
        try:
            self._ensure_setup()
            self.step(current_time, step_size)
            self.time = current_time + step_size
            self.compute_outputs(self.time)
            self._outputs_stale = False
        except Exception as exc:  # never let an exception escape: it would be fmi2Fatal
            self.log_error(
                f"{self.instance_name}: step at t={current_time:.9g} (h={step_size:.3g}) failed: "
                f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"
            )
            return False
        return True

    def _get(self, vrs: Sequence[int]) -> list[Any]:
        if self._outputs_stale or self._needs_setup:
            self._refresh_outputs()
        values = self.values
        return [values[vr] for vr in vrs]

    def _set(self, vrs: Sequence[int], new: Sequence[Any], cast: type) -> None:
        values = self.values
        kinds = self._set_kinds
        stale = False
        for vr, value in zip(vrs, new, strict=False):
            kind = kinds[vr]
            if kind == _PARAMETER:
                var = self.VARIABLES[vr]
                if var.variability == "fixed" and self._initialised:
                    raise ComponentError(f"fixed parameter {var.name} cannot change after initialisation")
                self._needs_setup = self._needs_setup or not self._initialised
            values[vr] = cast(value)
            stale = stale or kind != _PLAIN
        if stale:
            self._outputs_stale = True

    def get_real(self, vrs: Sequence[int]) -> list[float]:
        return self._get(vrs)

    def get_integer(self, vrs: Sequence[int]) -> list[int]:
        return self._get(vrs)

    def get_boolean(self, vrs: Sequence[int]) -> list[bool]:
        return self._get(vrs)

    def get_string(self, vrs: Sequence[int]) -> list[str]:
        return self._get(vrs)

    def set_real(self, vrs: Sequence[int], values: Sequence[float]) -> None:
        self._set(vrs, values, float)

    def set_integer(self, vrs: Sequence[int], values: Sequence[int]) -> None:
        self._set(vrs, values, int)

    def set_boolean(self, vrs: Sequence[int], values: Sequence[bool]) -> None:
        self._set(vrs, values, bool)

    def set_string(self, vrs: Sequence[int], values: Sequence[str]) -> None:
        self._set(vrs, values, str)

    # ---- FMU state: everything but the static attributes ----------------------------------------------
    def _state_keys(self) -> list[str]:
        static = _BASE_ATTRIBUTES.union(self.STATIC_ATTRIBUTES)
        return [k for k in self.__dict__ if k not in static]

    def _get_fmu_state(self) -> dict[str, Any]:
        return copy.deepcopy({k: self.__dict__[k] for k in self._state_keys()})

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        restored = copy.deepcopy(state)
        values = restored.pop("values")
        self.values[:] = values  # keep the list object: the pythonfmu getters close over it
        self.__dict__.update(restored)

    @staticmethod
    def _fmu_state_to_bytes(state: dict[str, Any]) -> bytes:
        return pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)

    @staticmethod
    def _fmu_state_from_bytes(state: bytes) -> dict[str, Any]:
        return pickle.loads(state)
