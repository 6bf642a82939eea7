"""The master's entry points: bind a scenario to its FMUs, then run it — results, checks, summary, plots.

1. **Bind** (:func:`bind_scenario`; exit 2 on any problem) — locate each component's FMU (a name in the FMU
   folder, rebuilt from ``components/`` when its sources changed, or a path relative to the scenario file;
   :mod:`biouuv.cosim.locate`), load the model descriptions, and :func:`biouuv.cosim.binding.bind` them
   with the scenario into a :class:`~biouuv.cosim.binding.BoundSystem`: plain data, which SSP and container
   export read too.
2. **Run** (:func:`run_bound`; :class:`Run`) — the :class:`~biouuv.cosim.execution.Execution` initialises
   and steps the system with its algorithm; the observers record ``results.csv``, feed the checks, move the
   progress bar and rewrite the status file; the event manipulator applies timed events. Whatever happens —
   success, failure (exit 3; 2 during initialisation) or interruption (exit 130/143) — the results are
   flushed, the instances freed, the checks evaluated and ``summary.json`` written atomically
   (:mod:`biouuv.cosim.failure` turns exceptions, signals and watchdog timeouts into that summary), then
   plots are drawn.

:class:`Simulation` keeps the older two-call API (``prepare()`` then ``run()``) for scripts and tests.
"""

from __future__ import annotations

import contextlib
import json
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from biouuv.checks import CheckResult, Metric
from biouuv.cosim import chain
from biouuv.cosim.binding import BoundComponent, BoundSystem, bind, bind_experiment, expand
from biouuv.cosim.execution import Execution
from biouuv.cosim.failure import (
    EXIT_BAD_INPUT,
    EXIT_CHECK_FAILED,
    EXIT_OK,
    EXIT_SIGNAL,
    EXIT_SIM_FAILED,
    RUN_FAILURES,
    Outcome,
    Supervisor,
    completed,
    outcome_of,
)
from biouuv.cosim.graph import Plan
from biouuv.cosim.guards import guarded_instance
from biouuv.cosim.locate import default_fmu_dir, find_project_root, load_descriptions, resolve_fmu_paths
from biouuv.cosim.manipulators import EventManipulator
from biouuv.cosim.observers import ChecksObserver, ProgressObserver, ResultsObserver, StatusObserver
from biouuv.cosim.recorder import TEXT_TYPES, CsvRecorder
from biouuv.cosim.summary import RetryLog, new_summary, package_versions, running_summary
from biouuv.output_lock import OutputLock
from biouuv.outputs import OutputWriteError, output_folder, output_path, write_json_atomic
from biouuv.scenario import MAX_STEPS, Scenario

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_CHECK_FAILED",
    "EXIT_OK",
    "EXIT_SIGNAL",
    "EXIT_SIM_FAILED",
    "MAX_STEPS",
    "Run",
    "RunOptions",
    "RunResult",
    "Simulation",
    "bind_scenario",
    "default_fmu_dir",
    "expand",
    "find_project_root",
    "package_versions",
    "run_bound",
    "run_scenario",
    "write_json_atomic",
]


@dataclass
class RunOptions:
    """How to run a scenario (the ``biouuv run`` flags)."""

    out_dir: Path | None = None
    fmu_dir: Path | None = None
    stop: float | None = None
    step: float | None = None
    algorithm: str | None = None
    plot: bool = True
    progress: bool | None = None  # None: when stderr is a terminal
    build: bool = True
    #: named components run as their native twins (fmus/native/, biouuv.native); results go to <name>_native/
    native: bool = False
    #: step a chain of plain FMI 2 FMUs in one C call (biouuv/cosim/chain.py): None (default) with ``native``,
    #: True always (any FMI 2 FMUs), False never: the Python loop, FMU by FMU (the same calls; for comparison)
    chain: bool | None = None
    log: Any = None  # callable(str) for progress messages; default: stderr
    #: rewrite summary.json with status "running" at most this often while stepping [s]; None: never
    status_interval: float | None = 2.0
    #: SIGINT/SIGTERM not answered within SIGNAL_GRACE_S (main thread stuck in an FMU) end the process
    #: after saving results and summary (only when run from the main thread)
    escalate_signals: bool = True


@dataclass
class RunResult:
    status: str
    exit_code: int
    out_dir: Path
    summary: dict
    checks: list[CheckResult] = field(default_factory=list)


def _say(options: RunOptions, message: str) -> None:
    (options.log or (lambda m: print(m, file=sys.stderr)))(message)


def bind_scenario(scenario: Scenario, options: RunOptions | None = None) -> BoundSystem:
    """Locate and load the scenario's FMUs (building our own when stale) and bind them; raises
    :class:`~biouuv.scenario.ScenarioError` (exit 2) for every problem found before an FMU runs."""
    options = options or RunOptions()
    experiment = bind_experiment(scenario, options.step, options.stop, options.algorithm)
    fmu_dir = options.fmu_dir or default_fmu_dir(scenario.path)
    paths = resolve_fmu_paths(
        scenario, fmu_dir, options.build, lambda message: _say(options, message), native=options.native
    )
    _choose_stepping(fmu_dir, options)
    descriptions = load_descriptions(scenario, paths)
    try:
        return bind(scenario, descriptions, experiment)
    except BaseException:
        for desc in {id(d): d for d in descriptions.values()}.values():
            desc.close()
        raise


def _choose_stepping(fmu_dir: Path, options: RunOptions) -> None:
    """Native runs (and ``chain=True``) step eligible chains in one C call (biouuv/cosim/chain.py), building
    its library beside the native FMUs; other runs, and ``chain=False``, the Python loop."""
    if not (options.chain if options.chain is not None else options.native):
        chain.stop_using_library()
        return
    folder = fmu_dir / "native"
    if options.build:
        from biouuv.native.build import build_chain_library

        build_chain_library(folder)
    chain.use_library(folder)


def run_bound(system: BoundSystem, options: RunOptions | None = None) -> RunResult:
    """Run a bound system to the end (or the first failure) and write every output file."""
    return Run(system, options or RunOptions()).execute()


def run_scenario(scenario: Scenario, options: RunOptions | None = None) -> RunResult:
    """Bind and run ``scenario``; raises ScenarioError (exit 2) for problems found before stepping."""
    options = options or RunOptions()
    return run_bound(bind_scenario(scenario, options), options)


class Run:
    """One run of a bound system (see the module docstring). Its attributes are the state the watchdog
    thread reads (:class:`~biouuv.cosim.failure.Supervisor`)."""

    def __init__(self, system: BoundSystem, options: RunOptions):
        self.system = system
        self.options = options
        default = system.scenario.name + ("_native" if options.native else "")
        self.out_dir = options.out_dir or Path("results") / default
        self.warnings = list(system.warnings)
        self.retries = RetryLog()
        self.events_applied: list[dict] = []
        self.execution = Execution(system, self._make_instance)
        self.supervisor = Supervisor(self, options.escalate_signals)
        self.phase = "prepared"  # → initialisation → stepping → finishing → written → done
        self.summary: dict[str, Any] = {}
        self.recorder: CsvRecorder | None = None
        self.checks: list[Metric] = []
        self.exit_code = EXIT_SIM_FAILED
        self.t0 = 0.0
        self.lock = OutputLock(self.out_dir)
        self.summary_path = self.out_dir / "summary.json"
        self.results_path = self.out_dir / "results.csv"

    def _make_instance(self, component: BoundComponent) -> Any:
        return guarded_instance(component, self.supervisor.watchdog, self.retries.record)

    def execute(self) -> RunResult:
        """Initialise, step, and write every output file (see the module docstring)."""
        try:  # exit 2 before anything runs: a folder that is in use, read-only, full, or a file that escapes it
            output_folder(self.out_dir)
            self.summary_path = output_path(self.out_dir, "summary.json")
            self.results_path = output_path(self.out_dir, "results.csv")
            self.summary = new_summary(self.system, self.events_applied, self.warnings, self.retries.entries)
            self.lock.reserve = summary_reserve(self.summary, self.system)
            self.lock.acquire()
        except BaseException:
            self.system.close()
            raise
        try:
            with self.supervisor, self._freed():
                outcome = self._initialise_and_step()
                status, exit_code, checks = self._finish(outcome)
            disk_full = outcome.failure is not None and outcome.failure.get("status") == "write"
            if self.options.plot and self.recorder is not None and self.recorder.rows_written > 1 and not disk_full:
                self._plot()
        finally:
            self.lock.release()
        return RunResult(status, exit_code, self.out_dir, self.summary, checks)

    def write_summary(self, summary: dict[str, Any]) -> None:
        """Write ``summary.json`` atomically; on a full disk, release the lock's reserve and try once more."""
        try:
            write_json_atomic(self.summary_path, summary)
        except OSError:
            self.lock.release_reserve()
            write_json_atomic(self.summary_path, summary)

    @contextmanager
    def _freed(self) -> Iterator[None]:
        """Free the instances and the extracted FMUs on the way out (still watched: freeing may hang)."""
        try:
            yield
        finally:
            self.execution.free()
            self.system.close()

    def _initialise_and_step(self) -> Outcome:
        execution = self.execution
        timing = self.summary["timing"]
        stage = self.phase = "initialisation"
        self.t0 = time.perf_counter()
        try:
            execution.initialise()
            timing["init_s"] = time.perf_counter() - self.t0
            stage = "stepping"
            self._attach()
            self.phase = "stepping"
            t_loop = time.perf_counter()
            execution.run()
            timing["step_s"] = time.perf_counter() - t_loop
            return completed(execution.interrupted, execution.time, execution.termination)
        except RUN_FAILURES as exc:
            t = execution.time
            if isinstance(exc, OutputWriteError):  # the rows on disk end at the last one written
                t = self.recorder.last_written if self.recorder and self.recorder.last_written is not None else t
            return outcome_of(exc, stage, t, execution.interrupted, self.system)
        finally:
            self.supervisor.finishing()
            if timing["step_s"] == 0.0 and execution.steps_done:
                timing["step_s"] = time.perf_counter() - self.t0 - timing["init_s"]
            execution.close_observers()
            if self.recorder is not None:
                self.summary["rows"] = self.recorder.rows_written

    def _attach(self) -> None:
        """The event manipulator and the observers of the run (after initialisation: they need the values)."""
        system, execution, options = self.system, self.execution, self.options
        exp, layout = system.experiment, execution.layout
        texts = [i for i, text in enumerate(system.record) if system.variable(text)[1].type in TEXT_TYPES]
        recorder = self.recorder = CsvRecorder(self.results_path, system.record, text_columns=texts)
        execution.manipulators.append(
            EventManipulator(system, execution.nodes, execution.values, layout.slots, self.events_applied)
        )
        slow = [(col, slot, execution.instances[name], var) for col, slot, name, var in layout.slow_records]
        observers = execution.observers
        observers.append(
            ResultsObserver(recorder, execution.values, layout.record_slots, slow, exp.record_every, exp.n_steps)
        )
        checks = ChecksObserver(system.checks, system.record, recorder)
        self.checks = checks.checks
        observers.append(checks)
        if ProgressObserver.wanted(options.progress):
            observers.append(ProgressObserver(exp.n_steps, system.scenario.name))
        if options.status_interval is not None:
            observers.append(StatusObserver(exp.n_steps, options.status_interval, self._write_running))

    def _write_running(self, steps: int, t: float) -> None:
        """Flush the results recorded so far, then write ``summary.json`` with status ``running`` and the
        progress (atomically, like every write): even if the process dies now, both agree."""
        assert self.recorder is not None
        self.recorder.flush()
        summary = running_summary(self.summary, steps, t, self.recorder.rows_written)
        try:
            write_json_atomic(self.summary_path, summary)
        except OSError as exc:
            raise OutputWriteError(self.summary_path, exc) from None

    def _finish(self, outcome: Outcome) -> tuple[str, int, list[CheckResult]]:
        """Complete and write the summary (status, steps, checks, retries); returns the verdict."""
        summary = self.summary
        steps = self.execution.steps_done
        summary["steps"] = steps
        summary["time_reached"] = self.execution.time
        checks = [check.result() for check in self.checks]
        summary["checks"] = [c.as_dict() for c in checks]
        status, exit_code = outcome.status, outcome.exit_code
        if status in ("ok", "terminated") and any(c.required and not c.passed for c in checks):
            status, exit_code = "check_failed", EXIT_CHECK_FAILED
        summary["status"] = status
        summary["error"] = outcome.error
        summary["failure"] = outcome.failure
        summary["termination"] = outcome.termination
        if outcome.failure is not None and outcome.failure.get("time") is None:
            outcome.failure["time"] = summary["time_reached"]
        if outcome.failure is not None and outcome.failure.get("status") == "write":
            summary["time_reached"] = outcome.failure["time"]  # the last row on disk
        self.retries.report(self.warnings)
        try:
            self.write_summary(summary)
        except OSError as exc:  # even the reserve did not make room: no summary rather than a stale one
            with contextlib.suppress(OSError):
                self.summary_path.unlink()
            status, exit_code = "error", max(exit_code, EXIT_SIM_FAILED)
            summary["status"], summary["error"] = status, f"cannot write {self.summary_path} ({exc.strerror})"
        self.exit_code = exit_code
        self.phase = "written"
        return status, exit_code, checks

    def _plot(self) -> None:
        summary = self.summary
        try:
            from biouuv.plots import plot_results

            numeric = [text for text in self.system.record if self.system.variable(text)[1].type not in TEXT_TYPES]
            unit_of = {text: self.system.variable(text)[1].unit or "" for text in numeric}
            drawn = plot_results(self.out_dir, numeric, self.system.plots, self.system.scenario.name, unit_of)
            summary["plots"] = [str(p) for p in drawn]
        except Exception as exc:
            self.warnings.append(f"plotting failed: {exc}")
        with contextlib.suppress(OSError):  # the summary written before the plots stays
            self.write_summary(summary)


def summary_reserve(summary: dict[str, Any], system: BoundSystem) -> int:
    """Bytes of disk kept for the final ``summary.json`` (:mod:`biouuv.output_lock`): twice the summary as it
    starts, plus room for each check's and event's entry and for the error and warnings."""
    start = len(json.dumps(summary, default=str))
    return 2 * start + 512 * (len(system.checks) + len(system.events)) + 8192


class Simulation:
    """The two-call API of earlier versions — ``prepare()`` (bind; returns the plan) then ``run()`` — kept for
    scripts and tests; new code calls :func:`bind_scenario` and :func:`run_bound`."""

    def __init__(self, scenario: Scenario, options: RunOptions):
        self.scenario = scenario
        self.options = options
        self.experiment = bind_experiment(scenario, options.step, options.stop, options.algorithm)
        self.system: BoundSystem | None = None

    base_step = property(lambda self: self.experiment.step)
    stop_time = property(lambda self: self.experiment.stop)
    algorithm_name = property(lambda self: self.experiment.algorithm)
    n_steps = property(lambda self: self.experiment.n_steps)

    def prepare(self) -> Plan:
        """Bind the scenario to its FMUs (every pre-run error, exit 2); returns the coupling plan."""
        self.system = bind_scenario(self.scenario, self.options)
        return self.system.plan

    def _bound(self) -> BoundSystem:
        if self.system is None:
            self.prepare()
        assert self.system is not None
        return self.system

    plan = property(lambda self: self._bound().plan)
    descriptions = property(lambda self: self._bound().descriptions)
    connections = property(lambda self: self._bound().connections)
    parameter_values = property(lambda self: self._bound().parameter_values)
    record_names = property(lambda self: self._bound().record)

    def run(self) -> RunResult:
        """Run the (prepared) scenario to the end (or the first failure) and write every output file."""
        return run_bound(self._bound(), self.options)
