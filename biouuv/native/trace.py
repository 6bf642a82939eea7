"""Trace a component's own Python (its wrapper's ``setup``/``step``/``compute_outputs`` and the physics they call)
with CasADi SX symbols, giving the three functions a native FMU evaluates.

The component class is instantiated without pythonfmu; its ``get`` returns symbols — the vector ``v`` of every
variable's value, indexed by value reference (Reals, and Integers and Booleans as 0/1 doubles) — and its ``set``
records the expressions the outputs receive. The physics runs unchanged on them (:mod:`biouuv.components.backend`):

- ``init(v) -> (x0, window durations)``: the state after :meth:`~biouuv.slave.BiouuvSlave.setup`;
- ``step(t, h, x, v) -> (x_next, window samples)``: :meth:`~biouuv.slave.BiouuvSlave.step` on the state ``x``;
- ``outputs(t, x, v, window means, window amplitudes) -> y``: :meth:`~biouuv.slave.BiouuvSlave.compute_outputs`,
  one entry per output variable in value-reference order; if ``compute_outputs`` writes state attributes (the
  Kalman filter's posterior, latched when its outputs are computed) also ``x_out``, the state after it, which
  the runtime stores each time it computes the outputs (as the pythonfmu FMU keeps the attributes).

The state is every attribute ``setup`` creates that is not in ``STATIC_ATTRIBUTES``: numbers and arrays are
flattened into ``x`` (sorted by name); a :class:`~biouuv.components.tail.window.RunningWindow` is a primitive of
the C runtime (its sample is a result of ``step``, its mean and amplitude arguments of ``outputs``); ``None``
(a memo such as a cache) is not state. Every parameter is an argument, so a user can change any of them before
initialisation, exactly as in the pythonfmu FMU; the derived quantities (the rigid coefficients, the strip
integrals, the LQR gains) are recomputed from them inside the generated functions. Parameters a component lists
in ``NATIVE_STRUCTURAL`` (a loop count, a switch to a model that is not traced, the inputs of work done at build
time) are taken at their default, and the native FMU refuses another value at initialisation; a vector whose
elements are all listed (``JointKalmanFilter``'s tail parameters) reads as a float array.
"""

from __future__ import annotations

import contextlib
import types
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from biouuv.components import backend
from biouuv.components.tail.window import RunningWindow
from biouuv.slave import BiouuvSlave, Var

backend.register_symbolic(
    ca.SX, cos=ca.cos, sin=ca.sin, sqrt=ca.sqrt, if_else=ca.if_else, fmax=ca.fmax, exp=ca.exp, log=ca.log
)


@dataclass
class DrawRequest:
    """One call of :func:`backend.unit_uniforms` on symbols: ``count`` draws of ``stream`` from ``first`` on.

    A primitive of the C runtime (``counter_rng.h``): the traced outputs receive the draws as the input
    ``draws``; the runtime fills them first, from the seed and first index that the function ``draws`` of the
    native FMU computes (from t, x, v; they must not depend on draws themselves).
    """

    seed: Any
    stream: int
    first: Any
    count: int
    symbols: ca.SX


_DRAWS: list[DrawRequest] = []


def _draw(seed: Any, stream: int, first: Any, count: int) -> np.ndarray:
    symbols = ca.SX.sym(f"draw{len(_DRAWS)}", count)
    _DRAWS.append(DrawRequest(seed, stream, first, count, symbols))
    return np.array([symbols[i] for i in range(count)], dtype=object)


backend.register_discrete(floor=ca.floor, fmin=ca.fmin, copysign=ca.copysign, fmod=ca.fmod, draws=_draw)


@dataclass
class Refusal:
    """One call of :func:`backend.refuse` on symbols in ``setup``: the native FMU's initialisation evaluates
    ``condition`` (a function of the parameters) and, if it holds, fails logging ``message`` (and ``value``)."""

    condition: Any
    message: str
    value: Any = None


_REFUSALS: list[Refusal] = []
backend.register_refusal(lambda condition, message, value: _REFUSALS.append(Refusal(condition, message, value)))

_CASADI_UFUNC = ca.SX.__array_ufunc__


def _elementwise_ufunc(self: ca.SX, ufunc: np.ufunc, method: str, *inputs: Any, **kwargs: Any) -> Any:
    """numpy meeting a scalar SX: stay a numpy (object) array, element by element.

    CasADi's own dispatch turns ``array * sx`` into an SX matrix; the physics is numpy code, so an array times a
    symbol must remain an array of symbols (``h[:, 0] * base_alpha``). Non-scalar SX keep CasADi's behaviour.
    """
    if method == "__call__" and self.is_scalar() and any(isinstance(i, np.ndarray) for i in inputs):
        wrapped = []
        for item in inputs:
            if isinstance(item, ca.SX):
                cell = np.empty((), dtype=object)
                cell[()] = item
                wrapped.append(cell)
            elif isinstance(item, np.ndarray):
                wrapped.append(item.astype(object))
            else:
                wrapped.append(item)
        return ufunc(*wrapped, **kwargs)
    return _CASADI_UFUNC(self, ufunc, method, *inputs, **kwargs)


def _cell(item: ca.SX) -> np.ndarray:
    cell = np.empty((), dtype=object)
    cell[()] = item
    return cell


def _array_aware(op: str, ufunc: np.ufunc, reflected: bool) -> Any:
    original = getattr(ca.SX, op)

    def method(self: ca.SX, other: Any) -> Any:
        if isinstance(other, np.ndarray) and self.is_scalar():
            args = (other.astype(object), _cell(self)) if reflected else (_cell(self), other.astype(object))
            return ufunc(*args)
        return original(self, other)

    return method


_CASADI_FLOAT = ca.SX.__float__


def _strict_float(self: ca.SX) -> float:
    """``float()`` of a symbol is an error (CasADi returns NaN): the physics must use ``backend.scalar``."""
    if not self.is_constant():
        raise TraceError(f"float() of the symbolic expression {str(self)[:80]}: use components.backend.scalar")
    return _CASADI_FLOAT(self)


# only in the generator's process (this module is never bundled into an FMU)
ca.SX.__float__ = _strict_float
ca.SX.__array_ufunc__ = _elementwise_ufunc
for _op, _ufunc in (
    ("add", np.add),
    ("sub", np.subtract),
    ("mul", np.multiply),
    ("truediv", np.true_divide),
    ("pow", np.power),
):
    setattr(ca.SX, f"__{_op}__", _array_aware(f"__{_op}__", _ufunc, reflected=False))
    setattr(ca.SX, f"__r{_op}__", _array_aware(f"__r{_op}__", _ufunc, reflected=True))
with contextlib.suppress(AttributeError):  # older CasADi has no numpy mode
    ca.GlobalOptions.setNumpyMode(-1)  # the legacy behaviour, without its notice
# CasADi simplifies expressions as it builds them ((a + b) − a → b, 0 + a → a), which is algebra, not IEEE
# arithmetic: a changed link length then moved the stations' differences by an ulp from Python's. Off: the
# graph holds the operations Python made, in its order.
ca.GlobalOptions.setSimplificationOnTheFly(False)


class TraceError(Exception):
    """A component whose Python cannot be traced (the message names it and the cause)."""


class SymbolicChoice(ca.SX):
    """A String parameter with ``choices``, traced: the index of the chosen text, a symbol (an ``SX`` itself).

    ``choice == "text"`` (and ``!=``) compare the index with that text's (an unknown text is a
    :class:`TraceError`); compared with a number, or in arithmetic, it is the index. The native FMU stores the
    index (``fmi2SetString`` maps the text; an unknown one is refused).
    """

    __hash__ = None  # type: ignore[assignment]

    def __init__(self, name: str, index: ca.SX, choices: tuple[str, ...]) -> None:
        super().__init__(index)
        self.choice_name, self.choices = name, choices

    def _index_of(self, text: object) -> object:
        if not isinstance(text, str):
            return text
        if text not in self.choices:
            raise TraceError(f"{self.choice_name} compared with {text!r}, not one of its choices {self.choices}")
        return self.choices.index(text)

    def __eq__(self, other: object) -> ca.SX:  # type: ignore[override]
        return ca.SX.__eq__(ca.SX(self), self._index_of(other))

    def __ne__(self, other: object) -> ca.SX:  # type: ignore[override]
        return ca.SX.__ne__(ca.SX(self), self._index_of(other))


@dataclass
class StateSlot:
    """One state attribute: its name, its shape (``()`` for a scalar) and its offset in ``x``."""

    name: str
    shape: tuple[int, ...]
    offset: int
    is_tuple: bool = False
    kind: type = tuple  # a tuple's type (a NamedTuple is rebuilt with its fields)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape, dtype=int)) if self.shape else 1


@dataclass
class WindowSlot:
    """A :class:`RunningWindow` state attribute (a C runtime primitive) and its width."""

    name: str
    width: int


@dataclass
class Trace:
    """The traced functions of one component and the layout of their arguments."""

    cls: type[BiouuvSlave]
    states: list[StateSlot]
    windows: list[WindowSlot]
    structural: dict[str, Any]  # parameter name -> the value the functions were traced for
    init: ca.Function
    step: ca.Function
    outputs: ca.Function
    #: the seeded draws of ``outputs`` (a runtime primitive) and ``requests(t, x, v)`` -> (seed, first) each
    draws: list[DrawRequest] = field(default_factory=list)
    requests: ca.Function | None = None
    #: the refusals of ``setup`` with their reasons and ``refusals(v)`` -> (flag, value) each
    refusals: list[Refusal] = field(default_factory=list)
    refusal_check: ca.Function | None = None
    #: ``step`` reads its windows' mean/amplitude after adding its sample: then ``step(t, h, x, v, mean, amp)``
    #: and ``sample(t, h, x, v)`` gives the sample alone (the runtime adds it first, then steps with the means)
    step_means: bool = False
    sample: ca.Function | None = None
    #: ``outputs`` also returns the state (``x_out``): compute_outputs writes some of it (the runtime stores it)
    outputs_write_state: bool = False

    @property
    def name(self) -> str:
        return self.cls.__name__

    @property
    def n_states(self) -> int:
        return sum(s.size for s in self.states)

    @property
    def output_refs(self) -> list[int]:
        return [ref for ref, var in enumerate(self.cls.VARIABLES) if var.causality == "output"]


def _flatten(value: Any) -> list[Any]:
    if isinstance(value, np.ndarray):
        return list(value.ravel())
    return [value]


def _sx(values: list[Any]) -> ca.SX:
    """A column of SX from numbers and SX scalars."""
    if not values:
        return ca.SX(0, 1)
    return ca.vertcat(*[ca.SX(v) if not isinstance(v, ca.SX) else v for v in values])


class _Tracer:
    def __init__(self, cls: type[BiouuvSlave]) -> None:
        self.cls = cls
        self.variables: tuple[Var, ...] = cls.VARIABLES
        self.n = len(self.variables)
        self.index = {var.name: ref for ref, var in enumerate(self.variables)}
        self.slices: dict[str, tuple[int, int]] = {}
        for ref, var in enumerate(self.variables):
            if "[" in var.name:
                base = var.name.split("[", 1)[0]
                start, _ = self.slices.get(base, (ref, ref))
                self.slices[base] = (start, ref + 1)
        self.structural = {
            name: self.variables[self.index[name]].start for name in getattr(cls, "NATIVE_STRUCTURAL", ())
        }

    # -- a symbolic instance
    def instance(self, v: ca.SX) -> tuple[BiouuvSlave, dict[int, Any]]:
        cls = self.cls
        obj = cls.__new__(cls)
        values = [v[i] for i in range(self.n)]
        recorded: dict[int, Any] = {}
        index, slices, structural = self.index, self.slices, self.structural

        def get(_self: Any, name: str) -> Any:
            if name in structural:
                return structural[name]
            ref = index.get(name)
            if ref is not None and self.variables[ref].type == "String":
                if not self.variables[ref].choices:
                    raise TraceError(f"{cls.__name__}: String variable {name} has no choices (not traceable)")
                return SymbolicChoice(name, values[ref], self.variables[ref].choices)
            if ref is not None:
                return values[ref]
            start, stop = slices[name]
            names = [self.variables[r].name for r in range(start, stop)]
            if all(n in structural for n in names):  # a structural vector: its numbers
                return np.array([structural[n] for n in names], dtype=float)
            return np.array(
                [structural.get(n, values[r]) for n, r in zip(names, range(start, stop), strict=True)], dtype=object
            )

        def set_(_self: Any, name: str, value: Any) -> None:
            ref = index.get(name)
            if ref is not None:
                recorded[ref] = value
                return
            start, stop = slices[name]
            flat = list(np.ravel(np.asarray(value, dtype=object)))
            if len(flat) != stop - start:
                raise TraceError(f"{cls.__name__}: {name} receives {len(flat)} values for {stop - start} elements")
            for ref, item in zip(range(start, stop), flat, strict=True):
                recorded[ref] = item

        obj.get = types.MethodType(get, obj)  # type: ignore[method-assign]
        obj.set = types.MethodType(set_, obj)  # type: ignore[method-assign]
        obj.values = values
        obj._index = dict(index)
        obj.time = 0.0
        obj.resources = None  # RESOURCES are read beside the wrapper module, at build time (compiled in)
        return obj, recorded

    def setup(self, v: ca.SX) -> tuple[BiouuvSlave, dict[int, Any], dict[str, Any]]:
        obj, recorded = self.instance(v)
        before = set(obj.__dict__)
        try:
            obj.setup()
        except Exception as exc:
            raise TraceError(f"{self.cls.__name__}.setup cannot be traced: {type(exc).__name__}: {exc}") from exc
        static = set(self.cls.STATIC_ATTRIBUTES)
        state = {k: obj.__dict__[k] for k in sorted(set(obj.__dict__) - before - static)}
        return obj, recorded, state

    def layout(self, state: dict[str, Any]) -> tuple[list[StateSlot], list[WindowSlot]]:
        slots: list[StateSlot] = []
        windows: list[WindowSlot] = []
        offset = 0
        for name, value in state.items():
            if value is None:
                continue
            if isinstance(value, RunningWindow):
                windows.append(WindowSlot(name, value.width))
            elif isinstance(value, np.ndarray | tuple) or backend.is_symbolic(value) or isinstance(value, int | float):
                shape = (
                    tuple(np.shape(np.asarray(value, dtype=object))) if isinstance(value, np.ndarray | tuple) else ()
                )
                slot = StateSlot(name, shape, offset, isinstance(value, tuple), type(value))
                slots.append(slot)
                offset += slot.size
            else:
                raise TraceError(
                    f"{self.cls.__name__}: state attribute {name!r} ({type(value).__name__}) cannot be traced; "
                    "list it in STATIC_ATTRIBUTES if setup() alone sets it"
                )
        return slots, windows

    @staticmethod
    def load_state(obj: BiouuvSlave, slots: list[StateSlot], x: ca.SX) -> None:
        for slot in slots:
            items = [x[slot.offset + i] for i in range(slot.size)]
            if slot.is_tuple:
                setattr(obj, slot.name, slot.kind(*items) if hasattr(slot.kind, "_fields") else tuple(items))
            elif slot.shape:
                setattr(obj, slot.name, np.array(items, dtype=object).reshape(slot.shape))
            else:
                setattr(obj, slot.name, items[0])

    @staticmethod
    def read_state(obj: BiouuvSlave, slots: list[StateSlot]) -> list[Any]:
        out: list[Any] = []
        for slot in slots:
            value = getattr(obj, slot.name)
            flat = list(value) if slot.is_tuple else _flatten(np.asarray(value, dtype=object) if slot.shape else value)
            if len(flat) != slot.size:
                raise TraceError(f"state {slot.name!r} changed size from {slot.size} to {len(flat)}")
            out.extend(flat)
        return out


def _read_windows_as(obj: Any, windows: list[Any], mean: Any, amp: Any) -> None:
    """Make each of ``obj``'s running windows report the symbols ``mean``/``amp`` (one entry per window element,
    in the order of ``windows``) as its mean and amplitude: the runtime passes the windows' values there."""
    offset = 0
    for w in windows:
        win = getattr(obj, w.name)
        means = np.array([mean[offset + i] for i in range(w.width)], dtype=object)
        amps = np.array([amp[offset + i] for i in range(w.width)], dtype=object)
        win.mean = lambda means=means: means  # type: ignore[method-assign]
        win.amplitude = lambda amps=amps: amps  # type: ignore[method-assign]
        offset += w.width


def trace_component(cls: type[BiouuvSlave]) -> Trace:
    """Trace ``cls`` into its init/step/outputs CasADi functions (see the module docstring)."""
    tracer = _Tracer(cls)
    name = cls.__name__
    v = ca.SX.sym("v", tracer.n)
    t = ca.SX.sym("t")
    h = ca.SX.sym("h")

    # init
    _DRAWS.clear()
    _REFUSALS.clear()
    obj, _, state = tracer.setup(v)
    refusals = list(_REFUSALS)
    slots, windows = tracer.layout(state)
    x0 = tracer.read_state(obj, slots)
    durations = [getattr(obj, w.name).duration for w in windows]
    f_init = ca.Function(f"{name}_init", [v], [_sx(x0), _sx(durations)], ["v"], ["x0", "window_duration"])
    nx = sum(s.size for s in slots)
    x = ca.SX.sym("x", nx)

    # step (a window's mean or amplitude read in step is the one after this step's sample is added)
    width = sum(w.width for w in windows)
    smean = ca.SX.sym("smean", width)
    samp = ca.SX.sym("samp", width)
    obj, _, _ = tracer.setup(v)
    tracer.load_state(obj, slots, x)
    _read_windows_as(obj, windows, smean, samp)
    try:
        obj.step(t, h)
    except Exception as exc:
        raise TraceError(f"{name}.step cannot be traced: {type(exc).__name__}: {exc}") from exc
    x1 = tracer.read_state(obj, slots)
    if _DRAWS:
        raise TraceError(f"{name}: seeded draws are supported in compute_outputs only (not in setup or step)")
    samples: list[Any] = []
    for w in windows:
        win = getattr(obj, w.name)
        sample = getattr(win, "traced_sample", None)
        if sample is None:
            raise TraceError(f"{name}.step does not add a sample to its window {w.name!r} every step")
        samples.extend(_flatten(sample))
    x1_sx, sample_sx = _sx(x1), _sx(samples)
    means_sx = ca.vertcat(smean, samp)
    step_means = bool(width) and ca.depends_on(x1_sx, means_sx)
    sample_fn = None
    if step_means:
        if ca.depends_on(sample_sx, means_sx):
            raise TraceError(f"{name}.step: a window's sample depends on that window's mean or amplitude")
        f_step = ca.Function(
            f"{name}_step",
            [t, h, x, v, smean, samp],
            [x1_sx, sample_sx],
            ["t", "h", "x", "v", "smean", "samp"],
            ["x1", "sample"],
        )
        sample_fn = ca.Function(f"{name}_sample", [t, h, x, v], [sample_sx], ["t", "h", "x", "v"], ["sample"])
    else:
        f_step = ca.Function(f"{name}_step", [t, h, x, v], [x1_sx, sample_sx], ["t", "h", "x", "v"], ["x1", "sample"])

    # outputs
    wmean = ca.SX.sym("wmean", width)
    wamp = ca.SX.sym("wamp", width)
    obj, recorded, _ = tracer.setup(v)
    tracer.load_state(obj, slots, x)
    _read_windows_as(obj, windows, wmean, wamp)
    try:
        obj.compute_outputs(t)
    except Exception as exc:
        raise TraceError(f"{name}.compute_outputs cannot be traced: {type(exc).__name__}: {exc}") from exc
    refs = [ref for ref, var in enumerate(cls.VARIABLES) if var.causality == "output"]
    missing = [cls.VARIABLES[r].name for r in refs if r not in recorded]
    if missing:
        raise TraceError(f"{name}.compute_outputs does not set {', '.join(missing)}")
    y = [recorded[r] for r in refs]
    # state that compute_outputs writes (a latched value, e.g. the Kalman filter's posterior): an output too
    x_out = _sx(tracer.read_state(obj, slots))
    writes_state = any(not ca.is_equal(x_out[i], x[i]) for i in range(nx))
    draws = list(_DRAWS)
    _DRAWS.clear()
    u = ca.vertcat(*[d.symbols for d in draws]) if draws else ca.SX(0, 1)
    f_out = ca.Function(
        f"{name}_outputs",
        [t, x, v, wmean, wamp, u],
        [_sx(y), *([x_out] if writes_state else [])],
        ["t", "x", "v", "wmean", "wamp", "draws"],
        ["y", *(["x_out"] if writes_state else [])],
    )
    requests = None
    if draws:
        req = _sx([item for d in draws for item in (d.seed, d.first)])
        if ca.depends_on(req, u):
            raise TraceError(f"{name}: the seed or index of a draw depends on another draw")
        requests = ca.Function(f"{name}_draws", [t, x, v], [req], ["t", "x", "v"], ["request"])
    _REFUSALS.clear()  # step and outputs re-ran setup: the same refusals again
    refusal_check = None
    if refusals:
        flags = _sx(
            [
                item
                for r in refusals
                for item in (ca.if_else(r.condition, 1.0, 0.0), np.nan if r.value is None else r.value)
            ]
        )
        refusal_check = ca.Function(f"{name}_refusals", [v], [flags], ["v"], ["flags"])
    return Trace(
        cls,
        slots,
        windows,
        tracer.structural,
        f_init,
        f_step,
        f_out,
        draws,
        requests,
        refusals,
        refusal_check,
        step_means,
        sample_fn,
        writes_state,
    )
