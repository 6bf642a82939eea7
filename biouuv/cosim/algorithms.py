"""Co-simulation algorithms: how one macro step is taken, and how consistent values are found.

The loop state is a flat list ``values`` holding every signal the run needs (outputs, fed inputs,
recorded parameters); each :class:`Node` owns contiguous slices of it. A macro step from t_n to
t_{n+1} = t_n + h:

- **Gauss-Seidel** (default): FMUs in the plan's order; each one's inputs are set from the newest values
  (so an FMU later in the order sees the t_{n+1} outputs of those before it), then it steps, then its
  outputs are read. With state-type sources first, a feedthrough controller sees the plant at t_{n+1} and
  its output is held by the plant over the next step — a zero-order hold sampled at each communication
  point.
- **Jacobi**: every FMU's inputs are set from the values at t_n, all step, then all outputs are read (as
  OSP libcosim does). A feedthrough output therefore reaches its consumers one step late.

Multi-rate: a node with ``rate`` k steps when n is a multiple of k, over k·h, with its inputs sampled at
that point; its outputs are read at the end of that interval (after base step n + k − 1), so the value it
reaches at t_n + k·h becomes visible at t_n + k·h and is held until its next communication point — the
sample-and-hold of the DESIGN, and OSP libcosim's semantics.

:func:`propagate` finds consistent values at one communication point by repeated set-inputs/get-outputs
passes (no stepping): one pass suffices without feedthrough cycles, real algebraic loops are iterated
until the largest change is below the tolerance.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from operator import itemgetter
from typing import Any

from biouuv.cosim.fmu import FmuInstance, RealPort, VariableInfo


class LoopNotConvergedError(Exception):
    """A real algebraic loop did not converge (the message names its variables)."""


@dataclass
class InputFeed:
    """How one connected Real input is computed from ``values``: factor·values[source] + offset + bias,
    or a constant once a ``set`` event has overridden the connection."""

    source: int
    factor: float = 1.0
    offset: float = 0.0
    bias: float = 0.0
    override: float | None = None


@dataclass
class SlowLink:
    """A non-Real connection (Integer, Boolean, String): get and set one value per step."""

    source: Node
    source_var: VariableInfo
    target_var: VariableInfo


@dataclass
class Node:
    """One FMU instance in the loop."""

    name: str
    instance: FmuInstance
    rate: int
    out_port: RealPort | None
    out_start: int
    out_stop: int
    out_names: list[str]
    in_port: RealPort | None
    in_start: int
    in_stop: int
    feeds: list[InputFeed]
    slow_inputs: list[SlowLink] = field(default_factory=list)
    feed: Callable[[list[float]], Sequence[float]] = field(default=lambda values: ())

    def rebuild_feed(self) -> None:
        """Specialise :attr:`feed` for the current feeds (called at set-up and after events)."""
        feeds = self.feeds
        if not feeds:
            self.feed = lambda values: ()
        elif all(f.factor == 1.0 and f.offset == 0.0 and f.bias == 0.0 and f.override is None for f in feeds):
            if len(feeds) == 1:
                s = feeds[0].source
                self.feed = lambda values: (values[s],)
            else:
                self.feed = itemgetter(*[f.source for f in feeds])  # type: ignore[assignment]
        else:
            terms = [(f.source, f.factor, f.offset + f.bias, f.override) for f in feeds]
            self.feed = lambda values: [c if c is not None else values[s] * k + o for s, k, o, c in terms]

    def set_inputs(self, values: list[float]) -> None:
        if self.in_port is not None:
            vals = self.feed(values)
            values[self.in_start : self.in_stop] = vals
            self.in_port.set(vals)
        for link in self.slow_inputs:
            self.instance.set_value(link.target_var, link.source.instance.get_value(link.source_var))

    def get_outputs(self, values: list[float]) -> None:
        if self.out_port is not None:
            values[self.out_start : self.out_stop] = self.out_port.get()


def nonfinite_output(node: Node, values: list[float]) -> str | None:
    """Name of the first NaN/Inf output of ``node``, or None (sum is finite iff every term is)."""
    chunk = values[node.out_start : node.out_stop]
    total = sum(chunk)
    if total - total == 0.0:
        return None
    for name, value in zip(node.out_names, chunk, strict=True):
        if not math.isfinite(value):
            return f"{name} = {value}"
    return None  # overflow of a finite sum: not an error


class Algorithm:
    """Interface of a stepping algorithm."""

    name = ""

    def __init__(self, nodes: Sequence[Node], order: Sequence[str], base_step: float):
        by_name = {n.name: n for n in nodes}
        self.nodes = [by_name[name] for name in order]
        self.h = base_step

    def step(self, n: int, t: float, values: list[float]) -> None:
        raise NotImplementedError


class GaussSeidel(Algorithm):
    name = "gauss-seidel"

    def step(self, n: int, t: float, values: list[float]) -> None:
        h = self.h
        for node in self.nodes:
            k = node.rate
            if k == 1:
                node.set_inputs(values)
                node.instance.do_step(t, h)
                node.get_outputs(values)
                continue
            if n % k == 0:
                node.set_inputs(values)
                node.instance.do_step(t, k * h)
            if (n + 1) % k == 0:
                node.get_outputs(values)


class Jacobi(Algorithm):
    name = "jacobi"

    def step(self, n: int, t: float, values: list[float]) -> None:
        h = self.h
        nodes = self.nodes
        starting = [node for node in nodes if node.rate == 1 or n % node.rate == 0]
        for node in starting:
            node.set_inputs(values)
        for node in starting:
            node.instance.do_step(t, node.rate * h)
        for node in nodes:
            if node.rate == 1 or (n + 1) % node.rate == 0:
                node.get_outputs(values)


ALGORITHMS: dict[str, type[Algorithm]] = {"gauss-seidel": GaussSeidel, "jacobi": Jacobi}


def _largest_change(values: list[float], previous: list[float]) -> float:
    """Largest change relative to max(1, |value|); NaN → NaN counts as no change, NaN ↔ number as inf."""
    largest = 0.0
    for a, b in zip(values, previous, strict=True):
        if a == b or (a != a and b != b):
            continue
        change = abs(a - b) / max(1.0, abs(a))
        largest = change if change == change and change > largest else (math.inf if change != change else largest)
    return largest


def propagate(
    nodes: Sequence[Node], values: list[float], tolerance: float, max_iterations: int, loops: Sequence[Any]
) -> int:
    """Set-inputs/get-outputs passes until no value changes by more than ``tolerance`` (relative to
    max(1, |value|)); returns the number of passes. Raises :class:`LoopNotConvergedError` naming the loops."""
    previous = list(values)
    for iteration in range(1, max_iterations + 1):
        for node in nodes:
            node.set_inputs(values)
            node.get_outputs(values)
        if iteration > 1 and _largest_change(values, previous) <= tolerance:
            return iteration
        previous = list(values)
    names = "; ".join(" -> ".join(loop) for loop in loops) or "(no loop found: an FMU's outputs never settle)"
    raise LoopNotConvergedError(
        f"the algebraic loop did not converge to {tolerance:g} in {max_iterations} iterations: {names}"
    )
