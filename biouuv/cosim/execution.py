"""The execution: a bound system's instances, stepped by its coupling algorithm from start to stop.

:meth:`Execution.initialise` instantiates every component (with the guards its options ask for), lays out
the loop's values (:mod:`biouuv.cosim.layout`), sets parameters and start values, and initialises: enter
initialisation mode, outputs propagated to inputs to a fixed point (real algebraic loops iterated to
tolerance), exit, propagate again. :meth:`Execution.run` takes the base steps with the algorithm
(:mod:`biouuv.cosim.algorithms`), re-solves real loops at every communication point, stops on a NaN/Inf
output, and calls the manipulators (:mod:`biouuv.cosim.manipulators`) and then the observers
(:mod:`biouuv.cosim.observers`) at the communication points they are due. Failures are exceptions:
turning them into a summary and an exit code is :mod:`biouuv.cosim.failure`'s job, not the loop's.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable, Sequence
from functools import partial
from typing import TYPE_CHECKING, Any

import numpy as np

from biouuv.cosim.algorithms import ALGORITHMS, Algorithm
from biouuv.cosim.failure import NonFiniteOutputError
from biouuv.cosim.layout import Layout, Node, Values, build_nodes, lay_out, new_values, nonfinite_output
from biouuv.cosim.observers import NEVER, Observer, Scheduled

if TYPE_CHECKING:
    from biouuv.cosim.binding import BoundComponent, BoundSystem
    from biouuv.cosim.manipulators import Manipulator


class Execution:
    """One run's FMU instances and loop state (see the module docstring). ``make_instance(component)``
    returns the (guarded) instance of a :class:`~biouuv.cosim.binding.BoundComponent`."""

    def __init__(self, system: BoundSystem, make_instance: Callable[[BoundComponent], Any]):
        self.system = system
        self.make_instance = make_instance
        self.layout: Layout = lay_out(system)
        self.instances: dict[str, Any] = {}
        self.nodes: dict[str, Node] = {}
        self.values: Values = new_values([])
        self.algorithm: Algorithm | None = None
        self.observers: list[Observer] = []
        self.manipulators: list[Manipulator] = []
        self.steps_done = 0
        #: what an FMU said when it asked to end the simulation (the run then ends where that step ended)
        self.termination: str | None = None
        #: set (to the signal number) by a SIGINT/SIGTERM handler: the loop stops after the current step
        self.interrupted: int | None = None

    @property
    def time(self) -> float:
        """The communication point reached."""
        exp = self.system.experiment
        return exp.start + self.steps_done * exp.step

    def initialise(self) -> int:
        """Instantiate, set values, initialise with output propagation; returns the number of passes."""
        system, exp = self.system, self.system.experiment
        for name, comp in system.components.items():
            inst = self.make_instance(comp)
            self.instances[name] = inst  # before instantiating: freed whatever happens next
            inst.instantiate()
        self.values = new_values(self.layout.initial)
        self.nodes = build_nodes(system, self.layout, self.instances, self.values)
        self.algorithm = ALGORITHMS[exp.algorithm](self.nodes, system.plan, exp.step, exp.tolerance, exp.max_iterations)
        for name, comp in system.components.items():
            inst = self.instances[name]
            for var_name, value in comp.values.items():
                inst.set_value(comp.description.variables[var_name], value)
        for name, inst in self.instances.items():  # each FMU's own DefaultExperiment tolerance, as fmpy does
            inst.enter_initialization(exp.start, exp.stop, system.components[name].description.default_tolerance)
        for node in self.algorithm.nodes:  # seed every output with what the FMU reports for its start values
            node.get_outputs(self.values)
        passes = self.algorithm.settle(self.values)
        for inst in self.instances.values():
            inst.exit_initialization()
        passes += self.algorithm.settle(self.values)
        for node in self.algorithm.nodes:  # FMI 3 eventModeUsed: initialisation ends in Event Mode
            if getattr(node.instance, "event_mode", False):
                if (request := node.instance.leave_event_mode()) is not None:
                    self.termination = request
                node.get_outputs(self.values)
        return passes

    def run(self) -> None:
        """Step to the stop time, or until :attr:`interrupted` is set (see the module docstring)."""
        assert self.algorithm is not None, "initialise() first"
        exp = self.system.experiment
        start, h = exp.start, exp.step
        values = self.values
        step = self.algorithm.step
        solve = self.algorithm.solve_loops if self.algorithm.loop_nodes else None
        n_outputs = self.layout.n_outputs
        # values[:n_outputs] are the outputs: checked finite after every step, in numpy on the loop's ctypes
        # buffer (1.8 µs for 150 outputs against 3.5 µs for the sum of their list), else by their sum (finite iff
        # every one is, or it overflowed: then the look finds nothing)
        outputs = np.ctypeslib.as_array(values)[:n_outputs] if isinstance(values, ctypes.Array) else None
        isfinite = np.isfinite
        act = partial(_call_due, self.manipulators)  # manipulators first: what they change at t is recorded at t
        observe = partial(_call_due, self.observers)
        next_act = act(0, start)
        next_look = observe(0, start)
        if self.interrupted is not None or self.termination is not None:
            return
        for n in range(exp.n_steps):
            request = step(n, start + n * h, values)
            if solve is not None:
                request = solve(values, start + (n + 1) * h) or request
            if outputs is not None:
                if not isfinite(outputs).all():
                    self._stop_on_nonfinite(start + (n + 1) * h)
            else:
                total = sum(values[:n_outputs])
                if total - total != 0.0:
                    self._stop_on_nonfinite(start + (n + 1) * h)
            done = self.steps_done = n + 1
            if request is not None:  # an FMU asked to end here: the point is complete, record it and stop
                self.termination = request
                observe(done, start + done * h, last=True)
                break
            if done >= next_act:
                next_act = act(done, start + done * h)
            if done >= next_look:
                next_look = observe(done, start + done * h)
            if self.interrupted is not None:
                break

    def _stop_on_nonfinite(self, t: float) -> None:
        """Raise for the first NaN/Inf output (an overflowing sum of finite outputs is no error)."""
        for node in self.algorithm.nodes:  # type: ignore[union-attr]
            bad = nonfinite_output(node, self.values)
            if bad is not None:
                raise NonFiniteOutputError(node.name, bad, t, self.instances[node.name].log[-20:])

    def close_observers(self) -> None:
        for observer in self.observers:
            observer.close()

    def free(self) -> None:
        """Terminate and free every instance (never raises: it runs on every way out)."""
        for inst in self.instances.values():
            inst.terminate_and_free()


def _call_due(parts: Sequence[Scheduled], steps: int, t: float, last: bool = False) -> int:
    """Call every part due after ``steps`` steps (every part when this is the ``last`` point of a run that
    ends early); returns the next step index any part is due."""
    upcoming = NEVER
    for part in parts:
        due = part.due
        if due <= steps or (last and part.due < NEVER):
            due = part.due = part.at_point(steps, t)
        if due < upcoming:
            upcoming = due
    return upcoming
