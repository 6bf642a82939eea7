"""A Gauss-Seidel step of FMI 2.0 FMUs in one C call (issue 18: a master that keeps up with native FMUs).

With native FMUs a step's physics takes a few µs and the master's Python around the FMI calls becomes the
cost: three ctypes calls and a Python frame per FMU (``Node.advance``, biouuv/cosim/layout.py). When every
node of a single-rate Gauss-Seidel step is a plain FMI 2.0 instance bound to the loop's buffer whose inputs
are all identity connections of Real variables, the step is made by ``biouuv_chain_step``
(biouuv/native/runtime/biouuv_chain.c): the same copies and calls in the same order, one call for the whole
chain. Anything else (unit conversions, non-Real connections, FMI 3, multi-rate, algebraic loops, a wrapped
instance) keeps the Python path, node by node.

The library is built by ``biouuv build --native`` into ``fmus/native/`` (it needs the C compiler the native
FMUs need anyway) and used by ``biouuv run --native`` (:func:`use_library`). A call that does not succeed
(status Discard, Error, Fatal or Pending) returns to Python at that FMU and call: the master handles it as the
Python loop does (:meth:`~biouuv.cosim.fmu.FmuInstance.step_ended` for a step; the port's error for a get or
set), then the chain goes on with the next FMU. ``tests/platform/test_chain.py`` runs scenarios and failing
FMUs both ways and compares the results and errors.
"""

from __future__ import annotations

import ctypes
import hashlib
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from biouuv.cosim.fmu import FmuInstance, ValuePort

if TYPE_CHECKING:
    from biouuv.cosim.layout import Node

SOURCE = Path(__file__).resolve().parents[1] / "native" / "runtime" / "biouuv_chain.c"
SET, STEP, GET = 0, 1, 2


def library_name() -> str:
    """The library's file name, which carries a digest of its source (a stale one is never loaded)."""
    return f"biouuv_chain-{hashlib.sha256(SOURCE.read_bytes()).hexdigest()[:12]}.so"


class _ChainNode(ctypes.Structure):
    _fields_ = [
        ("component", ctypes.c_void_p),
        ("set_real", ctypes.c_void_p),
        ("in_vrs", ctypes.c_void_p),
        ("n_in", ctypes.c_size_t),
        ("in_start", ctypes.c_size_t),
        ("sources", ctypes.c_void_p),
        ("do_step", ctypes.c_void_p),
        ("get_real", ctypes.c_void_p),
        ("out_vrs", ctypes.c_void_p),
        ("n_out", ctypes.c_size_t),
        ("out_start", ctypes.c_size_t),
    ]


_library: Any = None


def use_library(folder: Path) -> bool:
    """Load the chain library from ``folder`` (``fmus/native``) if it is there and built from this source;
    returns whether the master now steps eligible chains in C."""
    global _library
    path = folder / library_name()
    if not path.is_file():
        _library = None
        return False
    lib = ctypes.CDLL(str(path))
    lib.biouuv_chain_step.restype = ctypes.c_int
    lib.biouuv_chain_step.argtypes = [
        ctypes.c_void_p,
        ctypes.c_int,
        ctypes.c_int,
        ctypes.c_double,
        ctypes.c_double,
        ctypes.c_void_p,
        ctypes.POINTER(ctypes.c_int),
        ctypes.POINTER(ctypes.c_int),
    ]
    _library = lib
    return True


def stop_using_library() -> None:
    global _library
    _library = None


def _address(function: Any) -> int:
    return ctypes.cast(function, ctypes.c_void_p).value or 0


def _eligible(node: Node) -> bool:
    inst = node.instance
    ports = [p for p in (node.in_port, node.out_port) if p is not None]
    return (
        type(inst) is FmuInstance
        and inst.description.fmi_major == 2
        and inst.raw_step() is not None
        and isinstance(node.buffer, ctypes.Array)  # the loop's ctypes buffer (not a test's list)
        and node.rate == 1
        and not node.slow_inputs
        and not node.slow_getters
        and all(type(p) is ValuePort for p in ports)
        and all(f.override is None and f.factor == 1.0 and f.offset == 0.0 and f.bias == 0.0 for f in node.feeds)
        and not any(node.in_start <= f.source < node.in_stop for f in node.feeds)
    )


class ChainStep:
    """The Gauss-Seidel step of ``nodes`` through ``biouuv_chain_step`` (module docstring); call it as
    ``step(t, h)``, it returns the first termination request, as the algorithm's step does."""

    def __init__(self, nodes: Sequence[Node], library: Any):
        self.nodes = list(nodes)
        self._step = library.biouuv_chain_step
        self._table = (_ChainNode * len(self.nodes))()
        self._keep: list[Any] = []  # the arrays the table points into
        buffer = self.nodes[0].buffer
        for entry, node in zip(self._table, self.nodes, strict=True):
            _, do_step, component, _, _ = node.instance.raw_step()  # type: ignore[misc]
            entry.component = component.value if isinstance(component, ctypes.c_void_p) else component
            entry.do_step = _address(do_step)
            if node.in_port is not None and node.in_port.count:
                sources = (ctypes.c_size_t * len(node.feeds))(*[f.source for f in node.feeds])
                self._keep += [sources, node.in_port]
                entry.set_real = _address(node.in_port._function)
                entry.in_vrs = ctypes.addressof(node.in_port._vrs)
                entry.n_in, entry.in_start, entry.sources = node.in_port.count, node.in_start, ctypes.addressof(sources)
            if node.out_port is not None and node.out_port.count:
                self._keep.append(node.out_port)
                entry.get_real = _address(node.out_port._function)
                entry.out_vrs = ctypes.addressof(node.out_port._vrs)
                entry.n_out, entry.out_start = node.out_port.count, node.out_start
        self._buffer = ctypes.addressof(buffer)
        self._phase, self._status = ctypes.c_int(), ctypes.c_int()
        self._phase_ref, self._status_ref = ctypes.byref(self._phase), ctypes.byref(self._status)
        self._instances = [node.instance for node in self.nodes]

    def __call__(self, t: float, h: float) -> str | None:
        count = len(self.nodes)
        done = self._step(self._table, 0, count, t, h, self._buffer, self._phase_ref, self._status_ref)
        if done == count:
            for inst in self._instances:
                inst.time = t + h
            return None
        return self._after_failure(done, t, h)

    def _after_failure(self, k: int, t: float, h: float) -> str | None:
        """Node ``k``'s call did not succeed: handle it as Node.advance does, then step the rest (again in
        C, from the next node); the nodes before ``k`` have stepped."""
        request = None
        first, count = 0, len(self.nodes)
        while k < count:
            for inst in self._instances[first:k]:
                inst.time = t + h
            node, phase, status = self.nodes[k], self._phase.value, self._status.value
            if phase == SET:
                raise node.in_port.error(status)  # type: ignore[union-attr]
            if phase == GET:
                node.instance.time = t + h
                raise node.out_port.error(status)  # type: ignore[union-attr]
            request = request or node.instance.step_ended(t, h, status)
            if node.out_port is not None and node.out_port.count:
                got = node.out_port.call()
                if got > 1:
                    raise node.out_port.error(got)
            first = k + 1
            k = self._step(self._table, first, count, t, h, self._buffer, self._phase_ref, self._status_ref)
        for inst in self._instances[first:]:
            inst.time = t + h
        return request


def chain_for(nodes: Sequence[Node]) -> ChainStep | None:
    """The C chain for ``nodes`` if the library is loaded and every node is eligible, else None."""
    if _library is None or not nodes or not all(_eligible(n) for n in nodes):
        return None
    return ChainStep(nodes, _library)
