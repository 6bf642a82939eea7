"""Failure handling: how a run ends when something goes wrong — exit codes, outcomes, signals, the watchdog.

- :func:`outcome_of` turns an exception from initialisation or stepping into an :class:`Outcome`: the
  summary's ``status``, ``error`` and ``failure`` entries and the exit code (2 during initialisation, 3 while
  stepping). Only :data:`RUN_FAILURES` are expected; anything else is a bug and propagates.
- :class:`Supervisor` (a context manager around the run) routes SIGINT/SIGTERM to the execution, which
  stops after the current step (exit 130/143), and runs the :class:`~biouuv.cosim.guards.Watchdog` when a
  component has an in-process ``timeout`` or signals must be escalated. The watchdog thread's way out —
  the main thread stuck inside an FMU call — is :meth:`Supervisor.emergency`: flush the results, write
  the summary, kill the workers and end the process with the run's exit code.
"""

from __future__ import annotations

import contextlib
import re
import signal
import sys
import threading
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from biouuv.cosim.algorithms import LoopNotConvergedError
from biouuv.cosim.fmu import FmuCallError, FmuError
from biouuv.cosim.guards import SIGNAL_GRACE_S, CallInfo, Watchdog, hard_exit
from biouuv.outputs import OutputWriteError, write_json_atomic

if TYPE_CHECKING:
    from biouuv.cosim.binding import BoundSystem

EXIT_OK, EXIT_CHECK_FAILED, EXIT_BAD_INPUT, EXIT_SIM_FAILED = 0, 1, 2, 3
EXIT_SIGNAL = {signal.SIGINT: 130, signal.SIGTERM: 143}


class NonFiniteOutputError(Exception):
    """An FMU output became NaN or Inf (``detail`` names it: ``y = nan``)."""

    def __init__(self, component: str, detail: str, t: float, log: list[str]):
        super().__init__(detail)
        self.component = component
        self.detail = detail
        self.time = t
        self.log = log


#: the exceptions that end a run with a summary (anything else is a bug in biouuv: it propagates)
RUN_FAILURES = (FmuCallError, FmuError, NonFiniteOutputError, LoopNotConvergedError, OutputWriteError)


@dataclass
class Outcome:
    """How a run ended: the summary's status, error and failure entries, and the exit code."""

    status: str
    exit_code: int
    error: str | None = None
    failure: dict | None = None
    termination: dict | None = None  # an FMU asked to end the simulation: who, when, what it said


def completed(interrupted: int | None, t: float, termination: str | None = None) -> Outcome:
    """The loop ran to the end, stopped because an FMU asked it to (``termination``: what it said, from
    :meth:`biouuv.cosim.fmu.FmuInstance.do_step`) at ``t``, or stopped for a signal at ``t``."""
    if termination is not None:
        named = re.match(r"component '([^']*)'", termination)
        return Outcome("terminated", EXIT_OK, termination=terminated_record(named and named[1], t, termination))
    if interrupted is None:
        return Outcome("ok", EXIT_OK)
    name = signal.Signals(interrupted).name
    return Outcome("interrupted", EXIT_SIGNAL[interrupted], f"interrupted by {name} at t = {t:.9g} s")


def outcome_of(exc: BaseException, stage: str, t: float, interrupted: int | None, system: BoundSystem) -> Outcome:
    """The outcome of one of :data:`RUN_FAILURES` raised in ``stage`` ("initialisation" or "stepping") with
    the run at ``t``."""
    if stage == "initialisation":
        return _initialisation_failure(exc, interrupted)
    if isinstance(exc, FmuCallError):
        error = f"simulation failed: {exc}{hint(exc, system)}" + log_tail(exc.log)
        return Outcome("error", EXIT_SIM_FAILED, error, failure_record(exc, "stepping"))
    if isinstance(exc, NonFiniteOutputError):
        error = f"simulation failed: component '{exc.component}' produced {exc.detail} at t = {exc.time:.9g} s"
        failure = {
            "component": exc.component,
            "time": exc.time,
            "status": "nonfinite",
            "function": "getReal",
            "phase": "stepping",
            "message": exc.detail,
            "log": exc.log,
        }
        return Outcome("error", EXIT_SIM_FAILED, error, failure)
    if isinstance(exc, OutputWriteError):
        failure = {"component": None, "time": t, "status": "write", "phase": "stepping", "message": str(exc), "log": []}
        error = (
            f"simulation stopped at t = {t:.9g} s: {exc}; the rows written before are kept whole "
            "(free some space, or choose another --out, and run again)"
        )
        return Outcome("error", EXIT_SIM_FAILED, error, failure)
    if isinstance(exc, LoopNotConvergedError):
        failure = {"component": None, "time": t, "status": "loop", "phase": "stepping", "message": str(exc), "log": []}
        return Outcome("error", EXIT_SIM_FAILED, f"simulation failed at t = {t:.9g} s: {exc}", failure)
    failure = {"component": None, "time": t, "status": "error", "message": str(exc), "log": []}
    return Outcome("error", EXIT_SIM_FAILED, f"simulation failed at t = {t:.9g} s: {exc}", failure)


def _initialisation_failure(exc: BaseException, interrupted: int | None) -> Outcome:
    """Exit 2: the FMUs could not be initialised (or, interrupted meanwhile without an FMU failure, 130/143)."""
    failure = None
    if isinstance(exc, FmuCallError):
        failure = failure_record(exc, "initialisation")
        error = f"initialisation failed: {exc}" + log_tail(exc.log)
    elif isinstance(exc, LoopNotConvergedError):
        error = str(exc)
    else:
        error = f"initialisation failed: {exc}"
    if interrupted is not None and failure is None:
        return Outcome("interrupted", EXIT_SIGNAL[interrupted], error)
    return Outcome("error", EXIT_BAD_INPUT, error, failure)


def terminated_record(component: str | None, t: float | None, message: str) -> dict:
    """The summary's ``termination`` entry: the run ended early because an FMU asked it to (FMI 2
    fmi2Terminated, FMI 3 terminateSimulation), which is not a failure."""
    return {"component": component, "time": t, "message": message}


def failure_record(exc: FmuCallError, phase: str) -> dict:
    """The summary's ``failure`` entry for a failed FMI call."""
    return {
        "component": exc.instance,
        "time": exc.time,
        "status": exc.status,
        "function": exc.function,
        "phase": phase,
        "message": str(exc),
        "log": exc.log,
        **exc.extra,
    }


def hint(exc: FmuCallError, system: BoundSystem) -> str:
    """What the user can do about a failed call (appended to the error message)."""
    comp = system.scenario.components.get(exc.instance)
    desc = system.descriptions.get(exc.instance)
    if comp is None or desc is None:
        return ""
    if exc.status == "discard" and "retry" not in exc.extra:
        if desc.can_get_set_state and desc.can_handle_variable_step:
            return (
                f" (the step was not completed; 'retry_on_discard: N' under components.{exc.instance} retries "
                "it with up to N halvings of the step)"
            )
        return " (the step was not completed; this FMU cannot save its state, so the step cannot be retried)"
    if exc.status == "crashed":
        return "; the master is unharmed (the component runs isolated) and the results so far are kept"
    return ""


def log_tail(log: list[str]) -> str:
    """The FMU's last log lines, indented under the error message."""
    if not log:
        return ""
    return "\nthe FMU's log:\n  " + "\n  ".join(line.replace("\n", "\n  ") for line in log[-8:])


class Supervisor:
    """Signals and the watchdog of one run (see the module docstring).

    ``run`` is the :class:`biouuv.cosim.engine.Run` whose shared state the watchdog thread reads when the
    main thread is stuck: ``phase`` (prepared → initialisation → stepping → finishing → written → done),
    ``summary``, ``recorder``, ``checks``, ``execution``, ``system``, ``out_dir``, ``exit_code``, ``t0``,
    ``retries`` and ``warnings``.
    """

    def __init__(self, run: Any, escalate_signals: bool):
        self.run = run
        self.escalate_signals = escalate_signals
        self.watchdog: Watchdog | None = None
        self._lock = threading.Lock()
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> Supervisor:
        in_main_thread = threading.current_thread() is threading.main_thread()
        if in_main_thread:
            for signum in EXIT_SIGNAL:
                self._previous[signum] = signal.signal(signum, self._on_signal)
        components = self.run.system.components.values()
        timed = any(c.timeout and not c.isolate for c in components)
        if timed or (in_main_thread and self.escalate_signals):
            self.watchdog = Watchdog(
                self._on_call_timeout,
                self._on_unanswered_signal,
                answered=lambda: self.run.phase in ("finishing", "done"),
                catch_signals=in_main_thread and self.escalate_signals,
            )
            self.watchdog.start()
        return self

    def __exit__(self, *exc_info: Any) -> None:
        if self.watchdog is not None:
            self.watchdog.stop()
        self.run.phase = "done"
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)

    def finishing(self) -> None:
        """The main thread is finishing the run itself: from now on the watchdog's emergency exit stands down.
        When an emergency exit is already under way this blocks until it ends the process, so its summary
        (an interrupted run, say) is not overwritten by what the main thread saw next (the worker it killed)."""
        with self._lock:
            self.run.phase = "finishing"

    def _on_signal(self, signum: int, frame: Any) -> None:
        self.run.execution.interrupted = signum

    # ---- the watchdog thread ----------------------------------------------------------------------------
    def _on_call_timeout(self, call: CallInfo) -> None:
        """An in-process FMI call overran its ``timeout``."""
        inst = call.instance
        at = f" at t = {call.time:.9g} s" if call.time is not None else ""
        message = (
            f"component '{inst.name}': {call.function} did not return within {call.timeout:g} s{at} (timeout). "
            "A call into an FMU cannot be abandoned inside the master process, so the master saved the results "
            "and the summary and exited; 'isolate: true' runs the component in a process of its own"
        )
        phase = self.run.phase
        if phase not in ("initialisation", "stepping"):
            self._late_hang(message)
            return
        failure = {
            "component": inst.name,
            "time": call.time,
            "status": "timeout",
            "function": call.function,
            "phase": phase,
            "message": message,
            "log": list(inst.log[-20:]),
            "timeout": call.timeout,
            "isolated": False,
        }
        prefix = "initialisation failed" if phase == "initialisation" else "simulation failed"
        code = EXIT_BAD_INPUT if phase == "initialisation" else EXIT_SIM_FAILED
        self.emergency("error", code, f"{prefix}: {message}" + log_tail(failure["log"]), failure)

    def _on_unanswered_signal(self, signum: int) -> None:
        """SIGINT/SIGTERM not answered by the main thread (stuck inside an FMU)."""
        name = signal.Signals(signum).name
        phase = self.run.phase
        if phase in ("initialisation", "stepping"):
            if self.run.recorder is not None:
                with contextlib.suppress(Exception):
                    self.run.recorder.flush()
            self.emergency(
                "interrupted",
                EXIT_SIGNAL[signum],
                f"interrupted by {name} at t = {self._time_on_disk():.9g} s: the master was inside an FMU call "
                f"that did not return within {SIGNAL_GRACE_S:g} s, so it saved the results and the summary and "
                "exited",
                None,
            )
        elif phase == "written":
            self._late_hang(f"interrupted by {name} while freeing the FMUs")

    def _time_on_disk(self) -> float:
        recorder = self.run.recorder
        if recorder is not None and recorder.last_written is not None:
            return recorder.last_written
        return self.run.system.experiment.start

    def _late_hang(self, message: str) -> None:
        """The summary is written but freeing an FMU hangs: note it and end with the run's exit code."""
        run = self.run
        with self._lock:
            if run.phase == "written":
                run.warnings.append(message)
                with contextlib.suppress(Exception):
                    write_json_atomic(run.out_dir / "summary.json", run.summary)
                with contextlib.suppress(Exception):
                    print(f"warning: {message}", file=sys.stderr)
                self._kill_workers()
                hard_exit(run.exit_code)

    def emergency(self, status: str, exit_code: int, error: str, failure: dict | None) -> None:
        """The main thread is stuck inside an FMU: flush the results, write the summary, exit."""
        run = self.run
        with self._lock:
            if run.phase not in ("initialisation", "stepping"):
                return  # the main thread is finishing the run itself
            run.phase = "emergency"
            self._write_emergency_summary(status, error, failure)
            summary = run.summary
            for text, stream in (
                (
                    f"{run.system.scenario.name}: {status} — {summary['steps']} steps to t = "
                    f"{summary['time_reached']:g} s",
                    sys.stdout,
                ),
                (f"error: {error}", sys.stderr),
                (f"results: {run.out_dir / 'results.csv'}  summary: {run.out_dir / 'summary.json'}", sys.stdout),
            ):
                with contextlib.suppress(Exception):  # a closed pipe must not stop the exit
                    print(text, file=stream)
            self._kill_workers()
            with contextlib.suppress(Exception):
                run.system.close()
            hard_exit(exit_code)

    def _write_emergency_summary(self, status: str, error: str, failure: dict | None) -> None:
        run = self.run
        summary = run.summary
        recorder = run.recorder
        if recorder is not None:
            with contextlib.suppress(Exception):
                recorder.flush()
            summary["rows"] = recorder.rows_written
        reached = self._time_on_disk()
        exp = run.system.experiment
        summary["status"] = status
        summary["error"] = error
        summary["failure"] = failure
        summary["time_reached"] = reached
        summary["steps"] = round((reached - exp.start) / exp.step)
        summary["timing"]["step_s"] = max(0.0, time.perf_counter() - run.t0 - summary["timing"]["init_s"])
        with contextlib.suppress(Exception):
            summary["checks"] = [check.result().as_dict() for check in run.checks]
        run.retries.report(run.warnings)
        try:
            run.write_summary(summary)
        except Exception as exc:  # pragma: no cover - disk full even after releasing the reserve
            print(f"error: cannot write {run.out_dir / 'summary.json'}: {exc}", file=sys.stderr)

    def _kill_workers(self) -> None:
        for inst in self.run.execution.instances.values():
            kill = getattr(inst, "kill", None)
            if kill is not None:
                with contextlib.suppress(Exception):
                    kill()
