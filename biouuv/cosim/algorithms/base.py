"""What a coupling algorithm is: its plan semantics, its macro step, and how it treats algebraic loops.

An algorithm is one subclass of :class:`Algorithm`, registered with :func:`register_algorithm` in a module of
this package (every module here is imported when the package is). Its class methods say, before any FMU
runs, in which order the FMUs step and how each connection is sampled (:func:`biouuv.cosim.graph.make_plan`
asks them); an instance takes the macro steps of a run. The scenario schema (``experiment.algorithm``), the
``--algorithm`` choices of the command line and SSP import all read the names from :data:`ALGORITHMS`.

The loop state is the flat list ``values`` of :mod:`biouuv.cosim.layout`; each
:class:`~biouuv.cosim.layout.Node` owns contiguous slices of it. A macro step goes from t_n to t_{n+1} = t_n + h.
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
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from biouuv.registry import Registry

if TYPE_CHECKING:
    from biouuv.cosim.graph import Connection, Plan
    from biouuv.cosim.layout import Node

#: every registered algorithm by name (filled when the modules of this package are imported)
ALGORITHMS = Registry("algorithm")


class LoopNotConvergedError(Exception):
    """A real algebraic loop did not converge (the message names its variables)."""


@dataclass(frozen=True)
class PlanContext:
    """What an algorithm knows when it says how a connection is sampled."""

    position: dict[str, int]  # instance → its place in the stepping order
    inputs_from: dict[tuple[str, str], Connection]  # (instance, input) → the connection that feeds it


class Algorithm:
    """A coupling algorithm (see the module docstring). Subclasses set :attr:`name` and :attr:`summary`,
    implement :meth:`sampling` and :meth:`step`, and may override :meth:`stepping_order` and
    :attr:`iterates_loops`."""

    #: the name in scenarios (``experiment.algorithm``) and on the command line (``--algorithm``)
    name: ClassVar[str] = ""
    #: one line for ``--help`` and error messages
    summary: ClassVar[str] = ""
    #: re-solve real algebraic loops to the tolerance at every communication point (False: each loop then
    #: carries a one-step delay, as in OSP libcosim)
    iterates_loops: ClassVar[bool] = True

    # ---- plan semantics (class level: no FMU is needed) -----------------------------------------------
    @classmethod
    def stepping_order(
        cls, instances: Sequence[str], connections: Sequence[Connection], feedthrough: dict[str, set[str] | None]
    ) -> tuple[list[str], list[list[str]]]:
        """(order, FMU-level cycles broken): by default the topological order of the feedthrough graph."""
        from biouuv.cosim.graph import stepping_order

        return stepping_order(instances, connections, feedthrough)

    @classmethod
    def sampling(cls, conn: Connection, context: PlanContext) -> tuple[str, bool]:
        """How ``conn``'s value reaches its target: (a sentence for ``--plan``, whether it is one step late)."""
        raise NotImplementedError

    # ---- the run ---------------------------------------------------------------------------------------
    def __init__(self, nodes: Mapping[str, Node], plan: Plan, base_step: float, tolerance: float, max_iterations: int):
        self.nodes = [nodes[name] for name in plan.order]
        self.h = base_step
        self.tolerance = tolerance
        self.max_iterations = max_iterations
        self.loops = plan.loops
        modes = plan.loop_modes or [("iterate", "")] * len(plan.loops)
        solved = [loop for loop, (mode, _) in zip(plan.loops, modes, strict=True) if mode != "delay"]
        in_loops = {v.split(".", 1)[0] for loop in solved for v in loop}
        #: the nodes re-solved at every communication point (empty: nothing to do); a loop broken with a
        #: one-step delay (:func:`biouuv.cosim.graph.classify_loops`) is not among them
        self.loop_nodes = [node for node in self.nodes if node.name in in_loops] if self.iterates_loops else []
        #: loop nodes re-read in FMI 3 Event Mode, and those whose step is repeated from a saved state
        self._event_nodes = [node for node in self.loop_nodes if getattr(node.instance, "event_mode", False)]
        self._restep = frozenset(name for name in plan.restep if name in in_loops)
        for node in self.loop_nodes:
            if node.name in self._restep:
                node.instance = Restepping(node.instance)

    def step(self, n: int, t: float, values: list[float]) -> str | None:
        """Take base step ``n`` from ``t`` to ``t + h``: set inputs, step, read outputs. Returns the first
        termination request an FMU's step returned (:meth:`biouuv.cosim.fmu.FmuInstance.do_step`), if any:
        the run then ends at t + h."""
        raise NotImplementedError

    def settle(self, values: list[float]) -> int:
        """Consistent values where every FMU may have changed (initialisation); returns the passes taken."""
        return propagate(self.nodes, values, self.tolerance, self.max_iterations, self.loops)

    def solve_loops(self, values: list[float], t: float | None = None) -> str | None:
        """Re-solve the real algebraic loops after the step that reached ``t`` (called only when
        :attr:`loop_nodes` is not empty): FMI 3 FMUs with Event Mode are re-read in Event Mode, FMUs that may
        not be re-read but can save their state repeat their step to ``t``. Returns a termination request
        an FMU made on leaving Event Mode, if any."""
        events = self._event_nodes
        for node in events:
            node.instance.enter_event_mode()
        propagate(self.loop_nodes, values, self.tolerance, self.max_iterations, self.loops, self._restep, t)
        request = None
        for node in events:
            request = node.instance.leave_event_mode() or request
            node.get_outputs(values)
        return request


class Restepping:
    """An instance whose step can be repeated: the state before each step is saved (``fmi2GetFMUstate`` /
    ``fmi3GetFMUState``); :meth:`rewind` restores it and :meth:`redo` takes the same step again with the
    inputs set in between — how a loop through an FMU that may not be re-read after a set is solved
    (:func:`biouuv.cosim.graph.classify_loops`)."""

    def __init__(self, inner: Any):
        self.inner = inner
        self._state: Any = None
        self._last: tuple[float, float] | None = None

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def do_step(self, t: float, h: float) -> str | None:
        inner = self.inner
        if self._state is not None:
            inner.free_state(self._state)
            self._state = None
        self._state = inner.get_state()
        self._last = (t, h)
        return inner.do_step(t, h)

    def rewind(self, t: float | None) -> bool:
        """Restore the state saved before the last step if that step ended at ``t`` (a multi-rate FMU's step
        may end later: then nothing) and say whether it did. The FMU state holds the inputs too (FMI 2.0
        ``fmi2SetFMUstate``): set the new inputs after this, then :meth:`redo`."""
        if self._last is None or self._state is None:
            return False
        start, h = self._last
        if t is not None and abs(start + h - t) > 1e-9 * h:
            return False
        self.inner.set_state(self._state)
        return True

    def redo(self) -> None:
        """Take the last step again (after :meth:`rewind` and the new inputs)."""
        assert self._last is not None
        self.inner.do_step(*self._last)


#: class decorator: make an :class:`Algorithm` subclass available by its :attr:`~Algorithm.name`
register_algorithm = ALGORITHMS.register


def has_feedthrough(out: Any) -> bool:
    """The output depends on some input (no ``dependencies`` declared: on all of them)."""
    return out.dependencies is None or len(out.dependencies) > 0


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
    nodes: Sequence[Node],
    values: list[float],
    tolerance: float,
    max_iterations: int,
    loops: Sequence[Any],
    restep: frozenset[str] = frozenset(),
    t: float | None = None,
) -> int:
    """Set-inputs/get-outputs passes until no value changes by more than ``tolerance`` (relative to
    max(1, |value|)); returns the number of passes. The nodes named in ``restep`` take their step to ``t``
    again from the state saved before it, with the inputs of the pass (:class:`Restepping`). Raises
    :class:`LoopNotConvergedError` naming the loops."""
    previous = list(values)
    for iteration in range(1, max_iterations + 1):
        for node in nodes:
            if node.name in restep:
                if not node.instance.rewind(t):
                    continue  # a multi-rate FMU between its communication points: its outputs are held
                node.set_inputs(values)
                node.instance.redo()
            else:
                node.set_inputs(values)
            node.get_outputs(values)
        if iteration > 1 and _largest_change(values, previous) <= tolerance:
            return iteration
        previous = list(values)
    names = "; ".join(" -> ".join(loop) for loop in loops) or "(no loop found: an FMU's outputs never settle)"
    raise LoopNotConvergedError(
        f"the algebraic loop did not converge to {tolerance:g} in {max_iterations} iterations: {names}"
    )
