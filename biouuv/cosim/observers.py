"""Observers: what watches a run at its communication points — results, checks, progress, the status file.

The execution (:mod:`biouuv.cosim.execution`) calls an observer — like a manipulator
(:mod:`biouuv.cosim.manipulators`), a :class:`Scheduled` part of the run — only at the communication points
it asks for: :meth:`Scheduled.at_point` returns the next step index at which it wants to be called again,
so a step where nothing is due costs one integer comparison. ``at_point(0, start)`` comes after the
initialisation and the start's events; ``at_point(n, t)`` after base step n (the loop re-solved, events
applied). :meth:`Scheduled.close` ends the run for it, whatever happened.

- :class:`ResultsObserver` — a row of ``results.csv`` every ``record_every`` steps and at the last step
  (:class:`~biouuv.cosim.recorder.CsvRecorder` streams them in blocks);
- :class:`ChecksObserver` — the scenario's checks; it watches the recorder's blocks, not the steps (the
  checks see exactly the recorded rows);
- :class:`ProgressObserver` — the progress bar (tqdm), 200 ticks a run;
- :class:`StatusObserver` — ``summary.json`` with status ``running``, at most every ``status_interval`` s.
"""

from __future__ import annotations

import ctypes
import math
import sys
import time
from collections.abc import Callable, Sequence
from operator import itemgetter
from typing import Any

import numpy as np

from biouuv.checks import Metric, start_check
from biouuv.cosim.layout import reader
from biouuv.cosim.recorder import TEXT_TYPES, CsvRecorder

#: "never again", as the next step index due
NEVER = 1 << 62


class Scheduled:
    """A part of the run the execution calls at the communication points it asks for (an observer or a
    manipulator)."""

    #: the next step index at which :meth:`at_point` is due (the execution keeps it up to date)
    due: int = 0

    def at_point(self, steps: int, t: float) -> int:
        """After ``steps`` base steps, at time ``t``: do the work; returns the next step index due."""
        return NEVER

    def close(self) -> None:
        """The run has ended (completed, failed or interrupted)."""


class Observer(Scheduled):
    """Watches the run (records, checks, reports); changes nothing in it."""


class ResultsObserver(Observer):
    """One row of ``results.csv`` at the start, every ``every`` steps and at the last step.

    The row is taken from the loop's buffer in one C call (an ``itemgetter`` of the recorded slots: what the
    ports read is already there). What the ports do not read (``slow``: parameters, locals, unconnected
    inputs, outputs that are not Float64) is read when recorded, with one call per instance and type
    (:func:`~biouuv.cosim.layout.reader`) scattered into the buffer in one numpy assignment; strings and
    binaries go to the recorder's text columns, one by one."""

    def __init__(
        self,
        recorder: CsvRecorder,
        values: Any,
        slots: Sequence[int],
        slow: Sequence[tuple[int, int, Any, Any]],
        every: int,
        n_steps: int,
    ):
        self.recorder = recorder
        self.values = values
        # (column, slot, instance, variable): what the ports do not read (layout.slow_records), read when
        # recorded; strings and binaries go to the recorder's text columns, numbers into ``values``
        groups: dict[tuple[int, str], tuple[Any, list[Any], list[int]]] = {}
        for _, slot, instance, var in slow:
            if var.type not in TEXT_TYPES:
                group = groups.setdefault((id(instance), var.fmi_type), (instance, [], []))
                group[1].append(var)
                group[2].append(slot)
        self.slow = [
            (reader(instance, variables[0].fmi_type, variables), np.array(slots, dtype=np.intp), variables[0].type)
            for instance, variables, slots in groups.values()
        ]
        self._numbers = np.ctypeslib.as_array(values) if self.slow and not isinstance(values, list) else None
        self.texts = [(column, instance, var) for column, _, instance, var in slow if var.type in TEXT_TYPES]
        self.every = every
        self.n_steps = n_steps
        # the row in one call: numpy's gather from the loop's ctypes buffer (0.7 µs for 49 slots against 5.3 µs
        # for an itemgetter's tuple of floats copied into the block); a plain list (tests): the itemgetter (it
        # returns a scalar for one slot: numpy broadcasts it into the row)
        self.row: Callable[[Any], Any]
        if slots and isinstance(values, ctypes.Array):
            view, where = np.ctypeslib.as_array(values), np.array(slots, dtype=np.intp)
            self.row = lambda _values: view[where]
        else:
            self.row = itemgetter(*slots) if slots else (lambda values: ())

    def _read_slow(self) -> None:
        numbers = self._numbers
        for read, slots, kind in self.slow:
            got = read()
            if kind == "Boolean":
                got = np.not_equal(got, 0)  # any nonzero C int is true (an FMI 2 Boolean port reads ints)
            if numbers is not None:
                numbers[slots] = got  # float(x) of every value (numpy converts ints and bools as float does)
            else:  # a plain list (tests)
                for slot, x in zip(slots.tolist(), got, strict=True):
                    self.values[slot] = float(x)

    def at_point(self, steps: int, t: float) -> int:
        if self.slow:
            self._read_slow()
        texts = {column: instance.get_value(var) for column, instance, var in self.texts} if self.texts else None
        self.recorder.append(t, self.row(self.values), texts)
        due = (steps // self.every + 1) * self.every
        if due <= self.n_steps:
            return due
        return self.n_steps if steps < self.n_steps else NEVER

    def close(self) -> None:
        self.recorder.close()


class ChecksObserver(Observer):
    """The scenario's checks, fed the recorded rows block by block (never due at a step)."""

    def __init__(self, specs: Sequence[Any], columns: Sequence[str], recorder: CsvRecorder):
        column = {name: i for i, name in enumerate(columns)}
        self.checks: list[Metric] = []
        self._feeds: list[tuple[Metric, int, int | None, float, int | None]] = []
        for spec in specs:
            check = start_check(spec)
            ref = column[spec.reference] if isinstance(spec.reference, str) else None
            const = float(spec.reference) if isinstance(spec.reference, (int, float)) else 0.0
            den = column[spec.denominator] if spec.denominator else None
            self.checks.append(check)
            self._feeds.append((check, column[spec.signal], ref, const, den))
        self.due = NEVER
        recorder.listeners.append(self._block)

    def _block(self, times: np.ndarray, block: np.ndarray) -> None:
        for check, sig, ref, const, den in self._feeds:
            reference = block[:, ref] if ref is not None else np.full(len(times), const)
            denominator = block[:, den] if den is not None else np.ones(len(times))
            check.add_block(times, block[:, sig], reference, denominator)


class ProgressObserver(Observer):
    """A tqdm progress bar on stderr (shown after 2 s), advanced 200 times a run."""

    def __init__(self, n_steps: int, name: str):
        from tqdm import tqdm

        self.tick = max(1, n_steps // 200)
        self.due = self.tick
        self.bar = tqdm(total=n_steps, desc=name, unit="step", delay=2.0, mininterval=0.5, leave=False, file=sys.stderr)

    def at_point(self, steps: int, t: float) -> int:
        self.bar.update(self.tick)
        return steps + self.tick

    def close(self) -> None:
        self.bar.close()

    @staticmethod
    def wanted(enabled: bool | None) -> bool:
        """``--no-progress``: False; None: when stderr is a terminal."""
        return enabled is True or (enabled is None and sys.stderr.isatty())


class StatusObserver(Observer):
    """``write(steps, t)`` at the start and then at most every ``interval`` seconds (checked 200 times a run)."""

    def __init__(self, n_steps: int, interval: float, write: Callable[[int, float], None]):
        self.tick = max(1, n_steps // 200)
        self.interval = interval
        self.write = write
        self.next_write = -math.inf  # the start, and the first tick

    def at_point(self, steps: int, t: float) -> int:
        if steps == 0:
            self.write(0, t)
            return self.tick
        if (now := time.monotonic()) >= self.next_write:
            self.next_write = now + self.interval
            self.write(steps, t)
        return steps + self.tick
