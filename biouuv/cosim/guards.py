"""Guards around FMU instances, installed only on the components whose scenario options ask for them.

- :class:`Watchdog` — one thread per run. It times the FMI calls of in-process components that have a
  ``timeout`` and escalates SIGINT/SIGTERM when the main thread does not answer them (it is stuck inside an
  FMU). A call into an FMU's C code cannot be abandoned from inside the process, so when a call overruns
  its timeout, or a signal is not answered within :data:`SIGNAL_GRACE_S`, the watchdog has the engine save
  the results recorded so far and ``summary.json`` and end the process (``os._exit``). Isolated components
  (``isolate: true``) are timed by their proxy instead, which kills the worker and lets the run finish
  normally.
- :class:`WatchedInstance` — an in-process instance whose every FMI call is timed by the watchdog.
- :class:`DiscardRetry` — ``retry_on_discard: N``: the FMU's state is saved before each of its steps; on
  fmi2Discard it is restored and the step is covered by sub-steps h/2, h/4, … (at most N halvings), with
  the inputs held — valid under Gauss-Seidel and Jacobi alike, since both hold inputs over a macro step.

Components without these options use a plain :class:`~biouuv.cosim.fmu.FmuInstance`: no per-step cost
(:func:`guarded_instance` builds each component's instance with exactly the guards it asks for).
"""

from __future__ import annotations

import contextlib
import os
import select
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

from biouuv.cosim.fmu import FmuCallError, FmuInstance

#: A signal the main thread has not answered within this many seconds ends the run from the watchdog.
SIGNAL_GRACE_S = 2.0
#: Instantiation loads the FMU's code (a Python FMU imports its libraries): it gets at least this long.
INSTANTIATE_TIMEOUT_S = 30.0
_POLL_S = 0.05


class CallInfo(NamedTuple):
    """An FMI call in progress (what the watchdog reports when it overruns)."""

    deadline: float
    instance: Any  # the guarded instance (its .name and .log are read)
    function: str
    time: float | None
    timeout: float


class Watchdog:
    """Times guarded FMI calls and escalates unanswered signals (see the module docstring).

    ``on_timeout(call)`` and ``on_signal(signum)`` run on the watchdog thread; they are expected to end
    the process. ``answered()`` tells whether the main thread has taken over after a signal (it is
    finishing the run). ``catch_signals`` (only from the main thread) routes SIGINT/SIGTERM through a
    wake-up socket, which the C-level handler writes even while the main thread is blocked in an FMU.
    """

    def __init__(
        self,
        on_timeout: Callable[[CallInfo], None],
        on_signal: Callable[[int], None],
        answered: Callable[[], bool],
        catch_signals: bool,
        grace: float = SIGNAL_GRACE_S,
    ):
        self._on_timeout = on_timeout
        self._on_signal = on_signal
        self._answered = answered
        self._grace = grace
        self._armed: CallInfo | None = None
        self._fired: CallInfo | None = None
        self._stop = threading.Event()
        self._signals: list[tuple[int, float]] = []
        self._reader: socket.socket | None = None
        self._writer: socket.socket | None = None
        self._previous_fd: int | None = None
        if catch_signals:
            self._reader, self._writer = socket.socketpair()
            self._reader.setblocking(False)
            self._writer.setblocking(False)
            self._previous_fd = signal.set_wakeup_fd(self._writer.fileno(), warn_on_full_buffer=False)
        self._thread = threading.Thread(target=self._run, name="biouuv-watchdog", daemon=True)

    # ---- main thread ---------------------------------------------------------------------------------
    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        """Stop the thread and give the signal wake-up fd back."""
        self._stop.set()
        if self._writer is not None:
            with contextlib.suppress(OSError):
                self._writer.send(b"\0")  # wake the thread from select() now
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=1.0)
        if self._writer is not None:
            with contextlib.suppress(ValueError):  # not the main thread any more: nothing to restore
                signal.set_wakeup_fd(self._previous_fd if self._previous_fd is not None else -1)
            self._writer.close()
            if self._reader is not None:
                self._reader.close()
            self._writer = self._reader = None

    def arm(self, instance: Any, function: str, t: float | None, timeout: float) -> None:
        """A guarded call starts (one attribute store: atomic for the watchdog thread)."""
        self._armed = CallInfo(time.monotonic() + timeout, instance, function, t, timeout)

    def disarm(self) -> None:
        self._armed = None

    # ---- watchdog thread -----------------------------------------------------------------------------
    def _run(self) -> None:
        while not self._stop.is_set():
            if self._reader is not None:
                try:
                    ready, _, _ = select.select([self._reader], [], [], _POLL_S)
                except (OSError, ValueError):  # closed by stop()
                    return
                if ready:
                    self._read_signals()
            else:
                self._stop.wait(_POLL_S)
            if self._stop.is_set():
                return
            call = self._armed
            if call is not None and call is not self._fired and time.monotonic() > call.deadline:
                self._fired = call
                self._on_timeout(call)
            if self._signals and not self._answered():
                signum, first = self._signals[0]
                if len(self._signals) > 1 or time.monotonic() - first > self._grace:
                    self._signals.clear()
                    self._on_signal(signum)

    def _read_signals(self) -> None:
        try:
            data = self._reader.recv(64) if self._reader is not None else b""
        except (BlockingIOError, OSError):
            return
        now = time.monotonic()
        for byte in data:
            if byte in (signal.SIGINT, signal.SIGTERM):
                self._signals.append((byte, now))


class WatchedPort:
    """A :class:`~biouuv.cosim.fmu.RealPort` whose calls are timed."""

    __slots__ = ("_owner", "_port", "count", "name")

    def __init__(self, port: Any, owner: WatchedInstance):
        self._port = port
        self._owner = owner
        self.count = port.count
        self.name = port.name

    def get(self) -> list[float]:
        return self._owner._timed(self.name, self._port.get)

    def set(self, values: Sequence[float]) -> None:
        self._owner._timed(self.name, self._port.set, values)


class WatchedInstance:
    """An in-process instance whose FMI calls are timed by a :class:`Watchdog` (``timeout`` seconds each)."""

    def __init__(self, inner: Any, watchdog: Watchdog, timeout: float):
        self.inner = inner
        self.watchdog = watchdog
        self.timeout = timeout
        self._fmi = f"fmi{inner.description.fmi_major}"

    def __getattr__(self, name: str) -> Any:  # name, description, log, dead, fatal, time, ...
        return getattr(self.inner, name)

    def _timed(self, function: str, call: Callable[..., Any], *args: Any) -> Any:
        wd = self.watchdog
        wd.arm(self, function, self.inner.time, self.timeout)
        try:
            return call(*args)
        finally:
            wd.disarm()

    def instantiate(self) -> None:
        wd = self.watchdog
        wd.arm(self, f"{self._fmi}Instantiate", None, max(self.timeout, INSTANTIATE_TIMEOUT_S))
        try:
            self.inner.instantiate()
        finally:
            wd.disarm()

    def enter_initialization(self, start: float, stop: float | None, tolerance: float | None = None) -> None:
        self.inner.time = start
        self._timed(f"{self._fmi}EnterInitializationMode", self.inner.enter_initialization, start, stop, tolerance)

    def exit_initialization(self) -> None:
        self._timed(f"{self._fmi}ExitInitializationMode", self.inner.exit_initialization)

    def enter_event_mode(self) -> None:
        self._timed("fmi3EnterEventMode", self.inner.enter_event_mode)

    def update_discrete_states(self) -> str | None:
        return self._timed("fmi3UpdateDiscreteStates", self.inner.update_discrete_states)

    def enter_step_mode(self) -> None:
        self._timed("fmi3EnterStepMode", self.inner.enter_step_mode)

    def leave_event_mode(self) -> str | None:
        return self._timed("fmi3UpdateDiscreteStates/EnterStepMode", self.inner.leave_event_mode)

    def do_step(self, t: float, h: float) -> str | None:
        wd = self.watchdog
        wd.arm(self, f"{self._fmi}DoStep", t, self.timeout)
        try:
            return self.inner.do_step(t, h)
        finally:
            wd.disarm()

    def real_port(self, value_references: Sequence[int], setter: bool) -> WatchedPort:
        return WatchedPort(self.inner.real_port(value_references, setter), self)

    def set_value(self, var: Any, value: Any) -> None:
        self._timed(f"{self._fmi}Set{var.type}", self.inner.set_value, var, value)

    def get_value(self, var: Any) -> Any:
        return self._timed(f"{self._fmi}Get{var.type}", self.inner.get_value, var)

    def get_state(self) -> Any:
        return self._timed(f"{self._fmi}GetFMUstate", self.inner.get_state)

    def set_state(self, state: Any) -> None:
        self._timed(f"{self._fmi}SetFMUstate", self.inner.set_state, state)

    def free_state(self, state: Any) -> None:
        self._timed(f"{self._fmi}FreeFMUstate", self.inner.free_state, state)

    def terminate_and_free(self) -> None:
        self._timed(f"{self._fmi}Terminate/FreeInstance", self.inner.terminate_and_free)


@dataclass
class RetryRecord:
    """One discarded step that was covered by smaller sub-steps."""

    component: str
    time: float
    step: float
    halvings: int  # deepest halving used
    substeps: int  # successful sub-steps taken

    def as_dict(self) -> dict:
        return {
            "component": self.component,
            "time": self.time,
            "step": self.step,
            "halvings": self.halvings,
            "substeps": self.substeps,
            "smallest_step": self.step / 2**self.halvings,
        }


class DiscardRetry:
    """``retry_on_discard: N`` (see the module docstring). ``record`` receives a :class:`RetryRecord` for
    every recovered step; a step still discarded after N halvings raises :class:`FmuCallError` (status
    ``discard``) with the details in ``extra["retry"]``."""

    def __init__(self, inner: Any, halvings: int, record: Callable[[RetryRecord], None]):
        self.inner = inner
        self.halvings = halvings
        self.record = record

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)

    def do_step(self, t: float, h: float) -> str | None:
        inner = self.inner
        state = inner.get_state()
        try:
            try:
                return inner.do_step(t, h)
            except FmuCallError as exc:
                if exc.status != "discard" or inner.dead:
                    raise
                first = exc
            inner.set_state(state)
            progress = _Progress(t)
            try:
                request = self._cover(t, h, 1, progress)
            except _RetriesExhaustedError as gave_up:
                raise FmuCallError(
                    inner.name,
                    first.function,
                    "discard",
                    t,
                    inner.log[-20:],
                    message=(
                        f"component '{inner.name}': {first.function} returned discard at t = {t:.9g} s and still "
                        f"did after {self.halvings} halving(s) of the step (sub-step {gave_up.step:.3g} s from "
                        f"t = {gave_up.time:.9g} s)"
                    ),
                    extra={
                        "retry": {
                            "halvings": self.halvings,
                            "smallest_step": gave_up.step,
                            "discarded_at": gave_up.time,
                            "substeps_completed": progress.substeps,
                        }
                    },
                ) from gave_up.error
            self.record(RetryRecord(inner.name, t, h, progress.depth, progress.substeps))
            return request
        finally:
            if not inner.dead:
                inner.free_state(state)

    def _cover(self, t0: float, span: float, depth: int, progress: _Progress) -> str | None:
        """Cover [t0, t0 + span] by two sub-steps of span/2 (the instance is at t0), halving again where
        a sub-step is discarded, down to ``depth`` = ``halvings``. Returns a termination request of the
        last sub-step; one before it ends the run at the macro step's start."""
        inner = self.inner
        half = span / 2
        progress.depth = max(progress.depth, depth)
        request = None
        for k in (0, 1):
            ts = t0 + k * half
            if request is not None:
                raise FmuCallError(inner.name, "doStep", "terminated", progress.time, inner.log[-20:], message=request)
            saved = inner.get_state()
            try:
                try:
                    request = inner.do_step(ts, half)
                    progress.substeps += 1
                    continue
                except FmuCallError as exc:
                    if exc.status != "discard" or inner.dead:
                        raise
                    if depth >= self.halvings:
                        raise _RetriesExhaustedError(ts, half, exc) from exc
                inner.set_state(saved)
                request = self._cover(ts, half, depth + 1, progress)
            finally:
                if not inner.dead:
                    inner.free_state(saved)
        return request


@dataclass
class _Progress:
    time: float
    depth: int = 0
    substeps: int = 0


class _RetriesExhaustedError(Exception):
    def __init__(self, t: float, step: float, error: FmuCallError):
        super().__init__(str(error))
        self.time = t
        self.step = step
        self.error = error


def guarded_instance(component: Any, watchdog: Watchdog | None, on_retry: Callable[[RetryRecord], None]) -> Any:
    """The instance of a bound component (:class:`biouuv.cosim.binding.BoundComponent`), with only the guards
    its options ask for: ``isolate`` (a worker process), ``timeout`` (timed by ``watchdog`` when in-process),
    ``retry_on_discard``."""
    desc = component.description
    inst: Any
    if component.isolate:
        from biouuv.cosim.worker import IsolatedInstance

        inst = IsolatedInstance(desc, component.name, timeout=component.timeout, event_mode=component.event_mode)
    else:
        inst = FmuInstance(desc, component.name, event_mode=component.event_mode)
        if component.timeout:
            assert watchdog is not None, "a timed in-process component needs the watchdog"
            inst = WatchedInstance(inst, watchdog, component.timeout)
    if component.retry_on_discard:
        inst = DiscardRetry(inst, component.retry_on_discard, on_retry)
    return inst


def hard_exit(code: int) -> None:
    """End the process now (after flushing stdout/stderr): used when an FMU call cannot be abandoned."""
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(Exception):
            stream.flush()
    os._exit(code)
