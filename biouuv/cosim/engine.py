"""The master: resolve and check a scenario against its FMUs, initialise, step, record, check, summarise.

Phases (each error names the scenario file and line, or the component, time and the FMU's log):

1. **Resolve** — each component's FMU (a name in the FMU folder, rebuilt from ``components/`` when its
   sources changed, or a path relative to the scenario file); load every model description.
2. **Check** (exit 2 on failure) — parameters and start values exist, have the right type and lie within
   the declared min/max; connections (:mod:`biouuv.cosim.graph`); every unconnected input has a start
   value; events name inputs or tunable parameters; checks, records and plots name existing signals.
3. **Initialise** — instantiate, set parameters and start values, enter initialisation mode, propagate
   outputs to inputs to a fixed point (real algebraic loops iterated to tolerance), exit.
4. **Step** — the algorithm of :mod:`biouuv.cosim.algorithms` at the fixed base step; timed events are
   applied at the first communication point at or after their time; real loops are re-solved at every
   communication point; NaN/Inf outputs stop the run.
5. **Finish** — on success, failure (exit 3) or interruption (exit 130/143) alike: results flushed,
   instances freed, checks evaluated, ``summary.json`` written atomically, plots drawn.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import platform
import re
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

from biouuv import units
from biouuv.checks import CheckAccumulator, CheckResult
from biouuv.cosim.algorithms import (
    ALGORITHMS,
    InputFeed,
    LoopNotConvergedError,
    Node,
    SlowLink,
    nonfinite_output,
    propagate,
)
from biouuv.cosim.fmu import FmuCallError, FmuDescription, FmuError, FmuInstance, VariableInfo
from biouuv.cosim.graph import Connection, Plan, expand_indices, make_plan, resolve_connections
from biouuv.cosim.guards import (
    SIGNAL_GRACE_S,
    CallInfo,
    DiscardRetry,
    RetryRecord,
    Watchdog,
    WatchedInstance,
    hard_exit,
)
from biouuv.cosim.recorder import CsvRecorder
from biouuv.scenario import CheckSpec, PlotSpec, Scenario, ScenarioError, SignalRef, did_you_mean

EXIT_OK, EXIT_CHECK_FAILED, EXIT_BAD_INPUT, EXIT_SIM_FAILED = 0, 1, 2, 3
EXIT_SIGNAL = {signal.SIGINT: 130, signal.SIGTERM: 143}
MAX_STEPS = 1e10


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


# ---- phase 1: resolve the FMUs ------------------------------------------------------------------------
def find_project_root(start: Path) -> Path | None:
    """The nearest folder at or above ``start`` with a ``pyproject.toml`` and a ``components`` folder."""
    for folder in [start, *start.parents]:
        if (folder / "pyproject.toml").is_file() and (folder / "components").is_dir():
            return folder
    return None


def default_fmu_dir(scenario_path: Path) -> Path:
    root = find_project_root(scenario_path.resolve().parent) or find_project_root(Path.cwd())
    return (root or Path.cwd()) / "fmus"


def resolve_fmu_paths(scenario: Scenario, fmu_dir: Path, build: bool, options: RunOptions) -> dict[str, Path]:
    """Instance → FMU file; builds our own components into ``fmu_dir`` when missing or stale."""
    from biouuv.build import BuildError, build_component, discover_components, is_up_to_date

    components = None
    paths: dict[str, Path] = {}
    for name, comp in scenario.components.items():
        ref = comp.fmu
        key = f"components.{name}.fmu"
        if "\x00" in ref:
            raise scenario.error("an FMU name or path cannot contain a NUL character", comp.line, key)
        if ref.endswith(".fmu") or "/" in ref or os.sep in ref:
            path = Path(ref)
            if not path.is_absolute():
                path = scenario.path.parent / path
            if not _is_file(path):
                raise scenario.error(f"FMU file not found: {path}", comp.line, key)
            paths[name] = path.resolve()
            continue
        if components is None:
            try:
                components = discover_components()
            except BuildError as exc:
                raise scenario.error(str(exc), comp.line, key) from exc
        path = fmu_dir / f"{ref}.fmu"
        if ref in components and build:
            try:
                if not is_up_to_date(components[ref], path):
                    _say(options, f"building {ref} -> {path}")
                    build_component(components[ref], fmu_dir)
            except BuildError as exc:
                raise scenario.error(f"cannot build component {ref}: {exc}", comp.line, key) from exc
        if not _is_file(path):
            known = sorted(set(components) | {p.stem for p in fmu_dir.glob("*.fmu")})
            raise scenario.error(
                f"unknown FMU '{ref}'{did_you_mean(ref, known)}: no {path} and no component of that name "
                f"(known: {', '.join(known) or 'none'}; a path to a .fmu file also works)",
                comp.line,
                key,
            )
        paths[name] = path
    return paths


def _is_file(path: Path) -> bool:
    """``path.is_file()``, False also for names the OS refuses (too long, …)."""
    try:
        return path.is_file()
    except (OSError, ValueError):
        return False


# ---- signals and wildcards ----------------------------------------------------------------------------
def expand(text: str, descriptions: dict[str, FmuDescription]) -> list[tuple[str, str]]:
    """``inst.q[*]`` → [("1", "inst.q[1]"), ...] over the variables that exist (``"1,2"`` for matrices);
    no wildcard → [("", text)]. Shares :func:`biouuv.cosim.graph.expand_indices` with the connections."""
    if "[*]" not in text or "." not in text:
        return [("", text)]
    instance, variable = text.split(".", 1)
    if instance not in descriptions:
        return [("", text)]
    found = expand_indices(SignalRef(instance, variable), descriptions)
    return sorted(((k, str(ref)) for k, ref in found.items()), key=lambda kv: [int(x) for x in re.split("[,;]", kv[0])])


class Simulation:
    """One run of a scenario (see the module docstring for the phases)."""

    def __init__(self, scenario: Scenario, options: RunOptions):
        self.scenario = scenario
        self.options = options
        self.base_step = options.step if options.step is not None else scenario.step
        self.stop_time = options.stop if options.stop is not None else scenario.stop
        self.algorithm_name = options.algorithm or scenario.algorithm
        if self.stop_time <= scenario.start:
            raise ScenarioError(f"stop time {self.stop_time} must be after start {scenario.start}", "--stop-time")
        if self.base_step <= 0:
            raise ScenarioError(f"step must be positive, found {self.base_step}", "--step")
        if self.algorithm_name not in ALGORITHMS:
            raise ScenarioError(f"unknown algorithm '{self.algorithm_name}'", "--algorithm")
        if not (math.isfinite(self.base_step) and math.isfinite(self.stop_time)):
            raise ScenarioError("the stop time and the step must be finite numbers", "--stop-time/--step")
        ratio = (self.stop_time - scenario.start) / self.base_step
        if not math.isfinite(ratio) or ratio > MAX_STEPS:
            raise ScenarioError(
                f"{ratio:.3g} steps of {self.base_step:g} s from {scenario.start:g} to {self.stop_time:g} s is more "
                f"than the {MAX_STEPS:.0e} a run may take",
                "--stop-time/--step",
            )
        self.n_steps = round(ratio)
        if self.n_steps < 1:
            raise ScenarioError(
                f"the step {self.base_step:g} s is longer than the experiment ({scenario.start:g} to "
                f"{self.stop_time:g} s)",
                "--step",
            )
        self.out_dir = options.out_dir or Path("results") / scenario.name
        self.fmu_dir = options.fmu_dir or default_fmu_dir(scenario.path)
        self.descriptions: dict[str, FmuDescription] = {}
        self.instances: dict[str, FmuInstance] = {}
        self.nodes: dict[str, Node] = {}
        self.values: list[float] = []
        self.interrupted: int | None = None
        self.warnings: list[str] = []
        self.events_applied: list[dict] = []
        self.plan: Plan | None = None
        self._current_values: dict[tuple[str, str], Any] = {}
        self.retries: dict[str, dict] = {}  # component → recovered discarded steps (summary "discard_retries")
        self._retries_reported: set[str] = set()
        # failure handling (see _emergency): what the watchdog thread may need while the main thread is stuck
        self._phase = "prepared"  # → initialisation → stepping → finishing → written → done
        self._emergency_lock = threading.Lock()
        self._summary: dict[str, Any] = {}
        self._recorder: CsvRecorder | None = None
        self._accumulators: list = []
        self._watchdog: Watchdog | None = None
        self._exit_code = EXIT_SIM_FAILED
        self._t0 = 0.0
        end = scenario.start + self.n_steps * self.base_step
        if abs(end - self.stop_time) > 1e-9 * max(1.0, abs(self.stop_time)):
            self.warnings.append(
                f"the stop time {self.stop_time:g} s is not a whole number of steps of {self.base_step:g} s from "
                f"{scenario.start:g} s: the run ends at {end:.9g} s"
            )

    # ---- phase 1 + 2 ----------------------------------------------------------------------------------
    def prepare(self) -> Plan:
        """Resolve FMUs, check everything against their model descriptions, make the plan."""
        sc = self.scenario
        paths = resolve_fmu_paths(sc, self.fmu_dir, self.options.build, self.options)
        loaded: dict[Path, FmuDescription] = {}
        for name, path in paths.items():
            if path not in loaded:
                try:
                    loaded[path] = FmuDescription.load(path)
                except FmuError as exc:
                    comp = sc.components[name]
                    raise sc.error(str(exc), comp.line, f"components.{name}.fmu") from exc
            self.descriptions[name] = loaded[path]
        for name, comp in sc.components.items():
            desc = self.descriptions[name]
            k = round((comp.step or self.base_step) / self.base_step)
            if comp.step and abs(k * self.base_step - comp.step) > 1e-9 * comp.step:
                raise sc.error(
                    f"step {comp.step} is not a whole multiple of the base step {self.base_step}",
                    comp.line,
                    f"components.{name}.step",
                )
            self._check_options(name, comp, desc)
            fixed_step = desc.default_step if not desc.can_handle_variable_step else None
            if fixed_step is not None and abs(fixed_step - k * self.base_step) > 1e-12:
                self.warnings.append(
                    f"{name}: the FMU declares a fixed communication step {fixed_step} s; it runs at "
                    f"{k * self.base_step} s"
                )
        self.parameter_values = {name: self._check_values(name) for name in sc.components}
        self.connections = resolve_connections(sc, self.descriptions)
        self.plan = make_plan(sc, self.descriptions, self.connections, self.algorithm_name, self.base_step)
        self._check_unconnected_inputs()
        self.event_targets = self._check_events()
        self.record_names = self._record_list()
        self.check_specs = self._expand_checks()
        self.plot_specs = self._expand_plots()
        plotted = [p for spec in self.plot_specs for p in [*spec.signals, *([spec.x] if spec.x else [])]]
        for text in [c.signal for c in self.check_specs] + plotted:
            if text not in self.record_names:
                self.record_names.append(text)
        for c in self.check_specs:
            for extra in (c.reference, c.denominator):
                if isinstance(extra, str) and extra not in self.record_names:
                    self.record_names.append(extra)
        return self.plan

    def _check_options(self, name: str, comp: Any, desc: FmuDescription) -> None:
        """``retry_on_discard`` needs FMU state and variable steps; say so before anything runs."""
        if not comp.retry_on_discard:
            return
        key = f"components.{name}.retry_on_discard"
        line = comp.key_lines.get("retry_on_discard", comp.line)
        if not desc.can_get_set_state:
            raise self.scenario.error(
                f"{desc.path.name} cannot get and set its FMU state (canGetAndSetFMUstate is not true), which "
                "retrying a discarded step needs (the state before the step is restored); remove the option",
                line,
                key,
            )
        if not desc.can_handle_variable_step:
            raise self.scenario.error(
                f"{desc.path.name} cannot handle a variable communication step "
                "(canHandleVariableCommunicationStepSize is false), which retrying with smaller steps needs",
                line,
                key,
            )

    def _var(self, ref: SignalRef, line: int | None, key: str) -> VariableInfo:
        desc = self.descriptions.get(ref.instance)
        if desc is None:
            raise self.scenario.error(
                f"unknown component '{ref.instance}'{did_you_mean(ref.instance, self.descriptions)}",
                line,
                key,
            )
        var = desc.variables.get(ref.variable)
        if var is None:
            raise self.scenario.error(
                f"component '{ref.instance}' ({desc.path.name}) has no variable '{ref.variable}'"
                f"{did_you_mean(ref.variable, desc.variables)}",
                line,
                key,
            )
        return var

    def _coerce(self, var: VariableInfo, value: Any, line: int | None, key: str) -> Any:
        """A scenario value as ``var``'s type (with unit conversion for {value, unit}); min/max checked."""
        sc = self.scenario
        if isinstance(value, dict):
            if isinstance(value["value"], list):
                raise sc.error(f"{var.name} is a scalar; a list sets the elements of a vector 'name[i]'", line, key)
            if var.type != "Real":
                raise sc.error(f"{var.name} is {var.fmi_type}: a unit makes no sense here", line, key)
            target_unit = var.unit or "1"
            try:
                factor = units.conversion_factor(value["unit"], target_unit)
            except units.UnitError as exc:
                raise sc.error(str(exc), line, key) from exc
            if factor is None:
                raise sc.error(
                    f"unit mismatch: '{value['unit']}' cannot be converted to {var.name}'s unit '{target_unit}'",
                    line,
                    key,
                )
            value = value["value"] * factor
        if isinstance(value, list):
            raise sc.error(f"{var.name} is a scalar; a list sets the elements of a vector 'name[i]'", line, key)
        kind = var.type
        ok = (
            (kind == "Real" and isinstance(value, (int, float)) and not isinstance(value, bool))
            or (kind == "Integer" and isinstance(value, int) and not isinstance(value, bool))
            or (kind == "Boolean" and isinstance(value, bool))
            or (kind == "String" and isinstance(value, str))
        )
        if not ok:
            raise sc.error(
                f"{var.name} is {var.fmi_type}; {value!r} ({type(value).__name__}) is not a valid value",
                line,
                key,
            )
        if kind == "Real":
            value = float(value)
        if kind in ("Real", "Integer"):
            if var.min is not None and value < var.min:
                raise sc.error(f"{var.name} = {value} is below its minimum {var.min:g}", line, key)
            if var.max is not None and value > var.max:
                raise sc.error(f"{var.name} = {value} is above its maximum {var.max:g}", line, key)
        return value

    def _check_values(self, name: str) -> dict[str, Any]:
        from biouuv.scenario import expand_values

        comp = self.scenario.components[name]
        desc = self.descriptions[name]
        result: dict[str, Any] = {}
        for section, values, lines in (
            ("parameters", comp.parameters, comp.parameter_lines),
            ("start", comp.start, comp.start_lines),
        ):
            for raw_name, raw_value in values.items():
                line = lines.get(raw_name)
                key = f"components.{name}.{section}.{raw_name}"
                items = raw_value.get("value") if isinstance(raw_value, dict) else raw_value
                if isinstance(items, list) and raw_name not in desc.variables:
                    expanded = expand_values({raw_name: raw_value})
                    if not all(n in desc.variables for n in expanded):
                        raise self.scenario.error(
                            f"component '{name}' has no vector '{raw_name}' with {len(items)} elements "
                            f"({raw_name}[1]..{raw_name}[{len(items)}])"
                            f"{did_you_mean(raw_name, {v.split('[')[0] for v in desc.variables})}",
                            line,
                            key,
                        )
                else:
                    expanded = {raw_name: raw_value}
                for var_name, value in expanded.items():
                    var = desc.variables.get(var_name)
                    if var is None:
                        kinds = "parameter" if section == "parameters" else "input"
                        choices = [v.name for v in desc.variables.values() if v.causality == kinds] or desc.variables
                        raise self.scenario.error(
                            f"component '{name}' ({desc.path.name}) has no {kinds} '{var_name}'"
                            f"{did_you_mean(var_name, choices)}",
                            line,
                            key,
                        )
                    if section == "parameters" and var.causality != "parameter":
                        hint = " — give inputs' initial values under 'start:'" if var.causality == "input" else ""
                        raise self.scenario.error(
                            f"'{var_name}' is not a parameter but {_a(var.causality)}{hint}", line, key
                        )
                    if section == "start" and var.causality not in ("input", "parameter"):
                        raise self.scenario.error(
                            f"'{var_name}' is {_a(var.causality)}; only inputs and parameters take start values",
                            line,
                            key,
                        )
                    if var.variability == "constant":
                        raise self.scenario.error(f"'{var_name}' is a constant and cannot be set", line, key)
                    result[var_name] = self._coerce(var, value, line, key)
        return result

    def _check_unconnected_inputs(self) -> None:
        connected = {(c.target_instance, c.target.name) for c in self.connections}
        for name, desc in self.descriptions.items():
            for var in desc.variables.values():
                unconnected = var.causality == "input" and (name, var.name) not in connected
                if unconnected and var.start is None and var.name not in self.parameter_values[name]:
                    raise self.scenario.error(
                        f"input {name}.{var.name} is not connected and has no start value: connect it or give "
                        f"one under components.{name}.start",
                        self.scenario.components[name].line,
                        f"components.{name}",
                    )

    def _check_events(self) -> dict[tuple[int, SignalRef], VariableInfo]:
        targets: dict[tuple[int, SignalRef], VariableInfo] = {}
        for i, event in enumerate(self.scenario.events):
            for ref, value in event.values.items():
                key = f"events[{i}].{event.action}.{ref}"
                line = event.value_lines[ref]
                var = self._var(ref, line, key)
                if not (var.causality == "input" or var.is_tunable):
                    what = (
                        "a fixed parameter (only tunable ones change during a run)"
                        if var.causality == "parameter"
                        else _a(var.causality)
                    )
                    raise self.scenario.error(f"{ref} is {what}; events set inputs and tunable parameters", line, key)
                if event.action == "bias" and var.type != "Real":
                    raise self.scenario.error(f"{ref} is {var.fmi_type}: only Real variables take a bias", line, key)
                event.values[ref] = self._coerce(var, value, line, key) if event.action == "set" else float(value)
                targets[(i, ref)] = var
        return targets

    def _record_list(self) -> list[str]:
        sc = self.scenario
        if sc.record is None:
            names = []
            for name, desc in self.descriptions.items():
                for var in desc.variables.values():
                    if var.causality == "output" and var.type in ("Real", "Integer", "Boolean"):
                        names.append(f"{name}.{var.name}")
            return names
        names = []
        for text in sc.record:
            expanded = expand(text, self.descriptions)
            if not expanded:
                raise sc.error(f"'{text}' matches no variable", sc.record_line, "record")
            for _, full in expanded:
                ref = SignalRef(*full.split(".", 1))
                var = self._var(ref, sc.record_line, "record")
                if var.type not in ("Real", "Integer", "Boolean"):
                    raise sc.error(f"{full} is {var.fmi_type}; only numbers can be recorded", sc.record_line, "record")
                if full not in names:
                    names.append(full)
        return names

    def _signal_var(self, text: str, line: int, key: str) -> VariableInfo:
        ref = SignalRef(*text.split(".", 1))
        var = self._var(ref, line, key)
        if var.type not in ("Real", "Integer", "Boolean"):
            raise self.scenario.error(f"{text} is {var.fmi_type}; checks and plots need numbers", line, key)
        return var

    def _expand_checks(self) -> list[CheckSpec]:
        specs: list[CheckSpec] = []
        for i, check in enumerate(self.scenario.checks):
            key = f"checks[{i}]"
            signals = expand(check.signal, self.descriptions)
            if not signals:
                raise self.scenario.error(f"'{check.signal}' matches no variable", check.line, f"{key}.signal")
            refs: dict[str, str] | None = None
            if isinstance(check.reference, str) and "[*]" in check.reference:
                refs = dict(expand(check.reference, self.descriptions))
            for index, sig in signals:
                self._signal_var(sig, check.line, f"{key}.signal")
                reference = check.reference
                if refs is not None:
                    if index not in refs:
                        raise self.scenario.error(
                            f"'{check.reference}' has no element [{index}] to pair with {sig}",
                            check.line,
                            f"{key}.reference",
                        )
                    reference = refs[index]
                if isinstance(reference, str):
                    self._signal_var(reference, check.line, f"{key}.reference")
                if check.denominator:
                    self._signal_var(check.denominator, check.line, f"{key}.denominator")
                name = f"{check.name}[{index}]" if index else check.name
                specs.append(CheckSpec(**{**check.__dict__, "name": name, "signal": sig, "reference": reference}))
        return specs

    def _expand_plots(self) -> list[PlotSpec]:
        specs = []
        for i, plot in enumerate(self.scenario.plots):
            signals = []
            for text in plot.signals:
                expanded = expand(text, self.descriptions)
                if not expanded:
                    raise self.scenario.error(f"'{text}' matches no variable", plot.line, f"plots[{i}].signals")
                for _, full in expanded:
                    self._signal_var(full, plot.line, f"plots[{i}].signals")
                    signals.append(full)
            x = plot.x
            if x is not None:
                expanded = expand(x, self.descriptions)
                if len(expanded) != 1:
                    raise self.scenario.error(f"'{x}' must name one variable", plot.line, f"plots[{i}].x")
                x = expanded[0][1]
                self._signal_var(x, plot.line, f"plots[{i}].x")
            specs.append(PlotSpec(**{**plot.__dict__, "signals": signals, "x": x}))
        return specs

    # ---- phase 3: the loop's data layout and initialisation -------------------------------------------
    def _layout(self) -> None:
        """Assign slots in ``values`` and build the nodes with their ports and feeds."""
        assert self.plan is not None
        needed_outputs: dict[str, list[VariableInfo]] = {name: [] for name in self.descriptions}
        recorded = set(self.record_names)
        for name, desc in self.descriptions.items():
            sources = {c.source.name for c in self.connections if c.source_instance == name}
            for var in desc.variables.values():
                if (
                    var.causality == "output"
                    and var.type == "Real"
                    and (var.name in sources or f"{name}.{var.name}" in recorded)
                ):
                    needed_outputs[name].append(var)
        self.slots: dict[str, int] = {}
        values: list[float] = []
        for name in self.descriptions:
            for var in needed_outputs[name]:
                self.slots[f"{name}.{var.name}"] = len(values)
                values.append(math.nan)
        self.n_output_slots = len(values)  # outputs come first: one finiteness check covers them all
        real_inputs: dict[str, list[Connection]] = {name: [] for name in self.descriptions}
        slow: dict[str, list[Connection]] = {name: [] for name in self.descriptions}
        for conn in self.connections:
            (real_inputs if conn.target.type == "Real" else slow)[conn.target_instance].append(conn)
        for name in self.descriptions:
            for conn in real_inputs[name]:
                self.slots[f"{name}.{conn.target.name}"] = len(values)
                values.append(math.nan)
        # recorded signals that are neither outputs nor connected inputs: kept in their own slots
        for text in self.record_names:
            if text not in self.slots:
                inst, var_name = text.split(".", 1)
                var = self.descriptions[inst].variables[var_name]
                self.slots[text] = len(values)
                values.append(math.nan if var.causality == "output" else float(self._initial_value(inst, var)))
        self.values = values
        for name in self.scenario.components:
            inst = self.instances[name]
            outs = needed_outputs[name]
            o0 = self.slots[f"{name}.{outs[0].name}"] if outs else 0
            ins = real_inputs[name]
            i0 = self.slots[f"{name}.{ins[0].target.name}"] if ins else 0
            node = Node(
                name=name,
                instance=inst,
                rate=self.plan.steps[name],
                out_port=inst.real_port([v.value_reference for v in outs], setter=False) if outs else None,
                out_start=o0,
                out_stop=o0 + len(outs),
                out_names=[v.name for v in outs],
                in_port=inst.real_port([c.target.value_reference for c in ins], setter=True) if ins else None,
                in_start=i0,
                in_stop=i0 + len(ins),
                feeds=[InputFeed(self.slots[f"{c.source_instance}.{c.source.name}"], c.factor, c.offset) for c in ins],
            )
            node.rebuild_feed()
            self.nodes[name] = node
        for name, conns in slow.items():
            for conn in conns:
                self.nodes[name].slow_inputs.append(
                    SlowLink(self.nodes[conn.source_instance], conn.source, conn.target)
                )
        # non-Real recorded outputs are read through the slow path each recording
        self.slow_records = [
            (self.slots[text], self.nodes[text.split(".", 1)[0]], var)
            for text in self.record_names
            if (var := self._record_var(text)).type != "Real" and var.causality == "output"
        ]

    def _record_var(self, text: str) -> VariableInfo:
        inst, var_name = text.split(".", 1)
        return self.descriptions[inst].variables[var_name]

    def _initial_value(self, inst: str, var: VariableInfo) -> Any:
        value = self.parameter_values[inst].get(var.name, var.start)
        return math.nan if value is None else value

    def _make_instance(self, name: str, comp: Any) -> Any:
        """The instance of component ``name``, with only the guards its options ask for."""
        desc = self.descriptions[name]
        inst: Any
        if comp.isolate:
            from biouuv.cosim.worker import IsolatedInstance

            inst = IsolatedInstance(desc, name, timeout=comp.timeout)
        else:
            inst = FmuInstance(desc, name)
            if comp.timeout:
                assert self._watchdog is not None
                inst = WatchedInstance(inst, self._watchdog, comp.timeout)
        if comp.retry_on_discard:
            inst = DiscardRetry(inst, comp.retry_on_discard, self._record_retry)
        return inst

    def initialise(self) -> int:
        """Instantiate, set values, initialise with output propagation; returns the number of passes."""
        sc = self.scenario
        for name, comp in sc.components.items():
            inst = self._make_instance(name, comp)
            self.instances[name] = inst
            inst.instantiate()
        self._layout()
        for name, values in self.parameter_values.items():
            inst = self.instances[name]
            for var_name, value in values.items():
                inst.set_value(self.descriptions[name].variables[var_name], value)
        for inst in self.instances.values():
            inst.enter_initialization(sc.start, self.stop_time)
        order = [self.nodes[n] for n in self.plan.order]  # type: ignore[union-attr]
        for node in order:  # seed every output with what the FMU reports for its start values
            node.get_outputs(self.values)
        passes = propagate(order, self.values, sc.tolerance, sc.max_iterations, self.plan.loops)  # type: ignore[union-attr]
        for inst in self.instances.values():
            inst.exit_initialization()
        passes += propagate(order, self.values, sc.tolerance, sc.max_iterations, self.plan.loops)  # type: ignore[union-attr]
        return passes

    # ---- events ---------------------------------------------------------------------------------------
    def _apply_event(self, index: int, t: float) -> set[str]:
        """Apply event ``index`` at communication point ``t``; returns the instances it touched."""
        event = self.scenario.events[index]
        for ref, value in event.values.items():
            var = self.event_targets[(index, ref)]
            node = self.nodes[ref.instance]
            feed_index = next(
                (j for j, c in enumerate(self._real_input_connections(ref.instance)) if c.target.name == var.name),
                None,
            )
            if feed_index is not None:
                feed = node.feeds[feed_index]
                if event.action == "set":
                    feed.override = float(value)
                else:
                    feed.bias += float(value)
                node.rebuild_feed()
            else:
                current = self._current_values.get((ref.instance, var.name), self._initial_value(ref.instance, var))
                new = value if event.action == "set" else float(current) + float(value)
                node.instance.set_value(var, new)
                self._current_values[(ref.instance, var.name)] = new
                slot = self.slots.get(str(ref))
                if slot is not None:
                    self.values[slot] = float(new)
            self.events_applied.append(
                {
                    "time": t,
                    "scheduled": event.time,
                    "action": event.action,
                    "target": str(ref),
                    "value": value,
                }
            )
        return {ref.instance for ref in event.values}

    def _apply_events_due(self, t: float, pending: list[int]) -> None:
        """Apply every pending event scheduled at or before ``t`` (``pending`` is consumed in time order),
        then refresh the touched FMUs' outputs: the new values are in effect from ``t`` on — recorded at
        ``t`` and seen by every FMU stepping from ``t``."""
        touched: set[str] = set()
        while pending and self.scenario.events[pending[0]].time <= t + 1e-9 * self.base_step:
            touched |= self._apply_event(pending.pop(0), t)
        for name in self.plan.order:  # type: ignore[union-attr]
            if name in touched:
                self.nodes[name].set_inputs(self.values)
                self.nodes[name].get_outputs(self.values)

    def _real_input_connections(self, instance: str) -> list[Connection]:
        return [c for c in self.connections if c.target_instance == instance and c.target.type == "Real"]

    # ---- phase 4 + 5 ----------------------------------------------------------------------------------
    def _on_signal(self, signum: int, frame: Any) -> None:
        self.interrupted = signum

    def _new_summary(self) -> dict[str, Any]:
        sc = self.scenario
        assert self.plan is not None
        return {
            "scenario": sc.name,
            "scenario_file": str(sc.path),
            "status": "error",
            "error": None,
            "failure": None,
            "algorithm": self.algorithm_name,
            "start": sc.start,
            "stop": self.stop_time,
            "step": self.base_step,
            "steps": 0,
            "time_reached": sc.start,
            "timing": {"init_s": 0.0, "step_s": 0.0},
            "checks": [],
            "events": self.events_applied,
            "warnings": self.warnings,
            "discard_retries": self.retries,
            "plan": {"order": self.plan.order, "loops": self.plan.loops, "delayed": self.plan.delayed},
            "sha256": {
                "scenario": sc.sha256,
                "fmus": {name: d.sha256 for name, d in self.descriptions.items()},
            },
            "versions": package_versions(),
        }

    def run(self) -> RunResult:
        """Run the prepared scenario to the end (or the first failure) and write every output file."""
        if self.plan is None:
            self.prepare()
        assert self.plan is not None
        sc = self.scenario
        try:
            self.out_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ScenarioError(f"cannot create the results folder {self.out_dir} ({exc.strerror})", "--out") from None
        summary = self._summary = self._new_summary()
        recorder: CsvRecorder | None = None
        accumulators: list[tuple[CheckAccumulator, int, int | None, float, int | None]] = []
        exit_code = EXIT_SIM_FAILED
        status = "error"
        previous_handlers = {}
        in_main_thread = threading.current_thread() is threading.main_thread()
        self._phase = "initialisation"
        if in_main_thread:
            for signum in EXIT_SIGNAL:
                previous_handlers[signum] = signal.signal(signum, self._on_signal)
        self._t0 = t0 = time.perf_counter()
        self._watchdog = self._make_watchdog(in_main_thread)
        steps_done = 0
        t = sc.start
        try:
            try:
                try:
                    self.initialise()
                except FmuCallError as exc:
                    summary["failure"] = _failure(exc, "initialisation")
                    raise _InitError(f"initialisation failed: {exc}" + _log_tail(exc.log)) from exc
                except FmuError as exc:
                    raise _InitError(f"initialisation failed: {exc}") from exc
                except LoopNotConvergedError as exc:
                    raise _InitError(str(exc)) from exc
                summary["timing"]["init_s"] = time.perf_counter() - t0
                recorder = self._recorder = CsvRecorder(self.out_dir / "results.csv", self.record_names)
                accumulators = self._accumulators = self._make_accumulators(recorder)
                record_slots = [self.slots[n] for n in self.record_names]
                record_every = round((sc.record_interval or self.base_step) / self.base_step)
                values = self.values
                pending = list(range(len(sc.events)))
                self._apply_events_due(sc.start, pending)
                self._read_slow_records()
                recorder.append(sc.start, [values[i] for i in record_slots])
                algorithm = ALGORITHMS[self.algorithm_name](list(self.nodes.values()), self.plan.order, self.base_step)
                in_loops = {v.split(".", 1)[0] for loop in self.plan.loops for v in loop}
                loop_nodes = [self.nodes[n] for n in self.plan.order if n in in_loops]
                n_outputs = self.n_output_slots
                n_steps = self.n_steps
                progress = _progress(n_steps, self.options.progress, sc.name)
                tick = max(1, n_steps // 200)
                status_interval = self.options.status_interval
                next_status = -math.inf if status_interval is not None else math.inf
                order_nodes = [self.nodes[n] for n in self.plan.order]
                finite_check = _FiniteCheck(values, n_outputs)
                self._phase = "stepping"
                t_loop = time.perf_counter()
                self._write_running(0, sc.start, recorder)
                for n in range(n_steps if self.interrupted is None else 0):
                    t = sc.start + n * self.base_step
                    algorithm.step(n, t, values)
                    if loop_nodes:
                        propagate(loop_nodes, values, sc.tolerance, sc.max_iterations, self.plan.loops)
                    if not finite_check():
                        for node in order_nodes:
                            bad = nonfinite_output(node, values)
                            if bad is not None:
                                raise _NonFiniteError(node.name, bad, sc.start + (n + 1) * self.base_step)
                    steps_done = n + 1
                    t = sc.start + steps_done * self.base_step
                    if pending and sc.events[pending[0]].time <= t + 1e-9 * self.base_step:
                        self._apply_events_due(t, pending)
                    if steps_done % record_every == 0 or steps_done == n_steps:
                        if self.slow_records:
                            self._read_slow_records()
                        recorder.append(t, [values[i] for i in record_slots])
                    if steps_done % tick == 0:
                        if progress is not None:
                            progress.update(tick)
                        if (now := time.monotonic()) >= next_status:
                            next_status = now + status_interval  # type: ignore[operator]
                            self._write_running(steps_done, t, recorder)
                    if self.interrupted is not None:
                        break
                summary["timing"]["step_s"] = time.perf_counter() - t_loop
                if progress is not None:
                    progress.close()
                if self.interrupted is not None:
                    status = "interrupted"
                    exit_code = EXIT_SIGNAL[self.interrupted]
                    summary["error"] = f"interrupted by {signal.Signals(self.interrupted).name} at t = {t:.9g} s"
                else:
                    status = "ok"
                    exit_code = EXIT_OK
            except _InitError as exc:
                summary["error"] = str(exc)
                status, exit_code = "error", EXIT_BAD_INPUT
                if self.interrupted is not None and summary["failure"] is None:
                    status, exit_code = "interrupted", EXIT_SIGNAL[self.interrupted]
            except FmuCallError as exc:
                summary["error"] = f"simulation failed: {exc}{self._hint(exc)}" + _log_tail(exc.log)
                summary["failure"] = _failure(exc, "stepping")
            except FmuError as exc:
                summary["error"] = f"simulation failed at t = {t:.9g} s: {exc}"
                summary["failure"] = {"component": None, "time": t, "status": "error", "message": str(exc), "log": []}
            except _NonFiniteError as exc:
                summary["error"] = (
                    f"simulation failed: component '{exc.component}' produced {exc.detail} at t = {exc.time:.9g} s"
                )
                summary["failure"] = {
                    "component": exc.component,
                    "time": exc.time,
                    "status": "nonfinite",
                    "function": "getReal",
                    "phase": "stepping",
                    "message": exc.detail,
                    "log": self.instances[exc.component].log[-20:],
                }
            except LoopNotConvergedError as exc:
                summary["error"] = f"simulation failed at t = {t:.9g} s: {exc}"
                summary["failure"] = {
                    "component": None,
                    "time": t,
                    "status": "loop",
                    "phase": "stepping",
                    "message": str(exc),
                    "log": [],
                }
            finally:
                self._phase = "finishing"
                if summary["timing"]["step_s"] == 0.0 and steps_done:
                    summary["timing"]["step_s"] = time.perf_counter() - t0 - summary["timing"]["init_s"]
                if recorder is not None:
                    recorder.close()
                    summary["rows"] = recorder.rows_written
            summary["steps"] = steps_done
            summary["time_reached"] = sc.start + steps_done * self.base_step
            checks = [acc.result() for acc, *_ in accumulators]
            summary["checks"] = [c.as_dict() for c in checks]
            if status == "ok" and any(c.required and not c.passed for c in checks):
                status, exit_code = "check_failed", EXIT_CHECK_FAILED
            summary["status"] = status
            if summary["failure"] is not None and summary["failure"].get("time") is None:
                summary["failure"]["time"] = summary["time_reached"]
            self._summarise_retries()
            write_json_atomic(self.out_dir / "summary.json", summary)
            self._exit_code = exit_code
            self._phase = "written"
        finally:
            for inst in self.instances.values():
                inst.terminate_and_free()
            for desc in {id(d): d for d in self.descriptions.values()}.values():
                desc.close()
            if self._watchdog is not None:
                self._watchdog.stop()
            self._phase = "done"
            for signum, handler in previous_handlers.items():
                signal.signal(signum, handler)
        if self.options.plot and recorder is not None and recorder.rows_written > 1:
            try:
                from biouuv.plots import plot_results

                unit_of = {n: self._record_var(n).unit or "" for n in self.record_names}
                drawn = plot_results(self.out_dir, self.record_names, self.plot_specs, sc.name, unit_of)
                summary["plots"] = [str(p) for p in drawn]
                write_json_atomic(self.out_dir / "summary.json", summary)
            except Exception as exc:
                self.warnings.append(f"plotting failed: {exc}")
                write_json_atomic(self.out_dir / "summary.json", summary)
        return RunResult(status, exit_code, self.out_dir, summary, checks)

    # ---- failure handling: hints, retries, the running summary, the watchdog's way out ------------------
    def _hint(self, exc: FmuCallError) -> str:
        """What the user can do about a failed call (appended to the error message)."""
        comp = self.scenario.components.get(exc.instance)
        desc = self.descriptions.get(exc.instance)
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

    def _record_retry(self, record: RetryRecord) -> None:
        entry = self.retries.setdefault(record.component, {"count": 0, "max_halvings": 0, "first": []})
        entry["count"] += 1
        entry["max_halvings"] = max(entry["max_halvings"], record.halvings)
        if len(entry["first"]) < 20:
            entry["first"].append(record.as_dict())

    def _summarise_retries(self) -> None:
        for name, entry in self.retries.items():
            if name in self._retries_reported:
                continue
            self._retries_reported.add(name)
            first = entry["first"][0]
            self.warnings.append(
                f"{name}: {entry['count']} discarded step(s) recovered by retrying with smaller steps (first at "
                f"t = {first['time']:.9g} s; at most {entry['max_halvings']} halving(s))"
            )

    def _write_running(self, steps_done: int, t: float, recorder: CsvRecorder) -> None:
        """Flush the results recorded so far, then write ``summary.json`` with status ``running`` and the
        progress (atomically, like every write): even if the process dies now, both agree."""
        if self.options.status_interval is None:
            return
        recorder.flush()
        running = {**self._summary, "status": "running", "steps": steps_done, "time_reached": t}
        running["rows"] = recorder.rows_written
        write_json_atomic(self.out_dir / "summary.json", running)

    def _make_watchdog(self, in_main_thread: bool) -> Watchdog | None:
        timed = any(c.timeout and not c.isolate for c in self.scenario.components.values())
        if not (timed or (in_main_thread and self.options.escalate_signals)):
            return None
        watchdog = Watchdog(
            self._on_call_timeout,
            self._on_unanswered_signal,
            answered=lambda: self._phase in ("finishing", "done"),
            catch_signals=in_main_thread and self.options.escalate_signals,
        )
        watchdog.start()
        return watchdog

    def _on_call_timeout(self, call: CallInfo) -> None:
        """Watchdog thread: an in-process FMI call overran its ``timeout``."""
        inst = call.instance
        at = f" at t = {call.time:.9g} s" if call.time is not None else ""
        message = (
            f"component '{inst.name}': {call.function} did not return within {call.timeout:g} s{at} (timeout). "
            "A call into an FMU cannot be abandoned inside the master process, so the master saved the results "
            "and the summary and exited; 'isolate: true' runs the component in a process of its own"
        )
        phase = self._phase
        if phase in ("initialisation", "stepping"):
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
            self._emergency("error", code, f"{prefix}: {message}" + _log_tail(failure["log"]), failure)
        else:
            self._late_hang(message)

    def _on_unanswered_signal(self, signum: int) -> None:
        """Watchdog thread: SIGINT/SIGTERM not answered by the main thread (stuck inside an FMU)."""
        name = signal.Signals(signum).name
        phase = self._phase
        if phase in ("initialisation", "stepping"):
            if self._recorder is not None:
                with contextlib.suppress(Exception):
                    self._recorder.flush()
            reached = self._time_on_disk()
            self._emergency(
                "interrupted",
                EXIT_SIGNAL[signum],
                f"interrupted by {name} at t = {reached:.9g} s: the master was inside an FMU call that did not "
                f"return within {SIGNAL_GRACE_S:g} s, so it saved the results and the summary and exited",
                None,
            )
        elif phase == "written":
            self._late_hang(f"interrupted by {name} while freeing the FMUs")

    def _time_on_disk(self) -> float:
        recorder = self._recorder
        if recorder is not None and recorder.last_written is not None:
            return recorder.last_written
        return self.scenario.start

    def _late_hang(self, message: str) -> None:
        """The summary is written but freeing an FMU hangs: note it and end with the run's exit code."""
        with self._emergency_lock:
            if self._phase == "written":
                self.warnings.append(message)
                with contextlib.suppress(Exception):
                    write_json_atomic(self.out_dir / "summary.json", self._summary)
                with contextlib.suppress(Exception):
                    print(f"warning: {message}", file=sys.stderr)
                self._kill_workers()
                hard_exit(self._exit_code)

    def _emergency(self, status: str, exit_code: int, error: str, failure: dict | None) -> None:
        """Watchdog thread, main thread stuck inside an FMU: flush the results, write the summary, exit."""
        with self._emergency_lock:
            if self._phase not in ("initialisation", "stepping"):
                return  # the main thread is finishing the run itself
            self._phase = "emergency"
            sc = self.scenario
            summary = self._summary
            recorder = self._recorder
            if recorder is not None:
                with contextlib.suppress(Exception):
                    recorder.flush()
                summary["rows"] = recorder.rows_written
            reached = self._time_on_disk()
            summary["status"] = status
            summary["error"] = error
            summary["failure"] = failure
            summary["time_reached"] = reached
            summary["steps"] = round((reached - sc.start) / self.base_step)
            summary["timing"]["step_s"] = max(0.0, time.perf_counter() - self._t0 - summary["timing"]["init_s"])
            with contextlib.suppress(Exception):
                summary["checks"] = [acc.result().as_dict() for acc, *_ in self._accumulators]
            self._summarise_retries()
            try:
                write_json_atomic(self.out_dir / "summary.json", summary)
            except Exception as exc:  # pragma: no cover - disk full or similar
                print(f"error: cannot write {self.out_dir / 'summary.json'}: {exc}", file=sys.stderr)
            for text, stream in (
                (f"{sc.name}: {status} — {summary['steps']} steps to t = {reached:g} s", sys.stdout),
                (f"error: {error}", sys.stderr),
                (f"results: {self.out_dir / 'results.csv'}  summary: {self.out_dir / 'summary.json'}", sys.stdout),
            ):
                with contextlib.suppress(Exception):  # a closed pipe must not stop the exit
                    print(text, file=stream)
            self._kill_workers()
            for desc in {id(d): d for d in self.descriptions.values()}.values():
                with contextlib.suppress(Exception):
                    desc.close()
            hard_exit(exit_code)

    def _kill_workers(self) -> None:
        for inst in self.instances.values():
            kill = getattr(inst, "kill", None)
            if kill is not None:
                with contextlib.suppress(Exception):
                    kill()

    def _read_slow_records(self) -> None:
        for slot, node, var in self.slow_records:
            self.values[slot] = float(node.instance.get_value(var))

    def _make_accumulators(self, recorder: CsvRecorder) -> list:
        column = {name: i for i, name in enumerate(self.record_names)}
        accumulators = []
        for spec in self.check_specs:
            acc = CheckAccumulator(spec)
            sig = column[spec.signal]
            ref = column[spec.reference] if isinstance(spec.reference, str) else None
            const = float(spec.reference) if isinstance(spec.reference, (int, float)) else 0.0
            den = column[spec.denominator] if spec.denominator else None
            accumulators.append((acc, sig, ref, const, den))

        def listener(times: Any, block: Any) -> None:
            import numpy as np

            for acc, sig, ref, const, den in accumulators:
                reference = block[:, ref] if ref is not None else np.full(len(times), const)
                denominator = block[:, den] if den is not None else np.ones(len(times))
                acc.add_block(times, block[:, sig], reference, denominator)

        recorder.listeners.append(listener)
        return accumulators


class _InitError(Exception):
    pass


class _FiniteCheck:
    """True while the first ``n`` values are all finite (their sum is finite iff every term is)."""

    __slots__ = ("n", "values")

    def __init__(self, values: list[float], n: int):
        self.values = values
        self.n = n

    def __call__(self) -> bool:
        total = sum(self.values[: self.n])
        return total - total == 0.0


class _NonFiniteError(Exception):
    def __init__(self, component: str, detail: str, t: float):
        super().__init__(detail)
        self.component = component
        self.detail = detail
        self.time = t


def _a(word: str) -> str:
    return ("an " if word[:1] in "aeiou" else "a ") + word


def _failure(exc: FmuCallError, phase: str) -> dict:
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


def _log_tail(log: list[str]) -> str:
    if not log:
        return ""
    return "\nthe FMU's log:\n  " + "\n  ".join(line.replace("\n", "\n  ") for line in log[-8:])


def _progress(total: int, enabled: bool | None, name: str) -> Any:
    if enabled is False:
        return None
    if enabled is None and not sys.stderr.isatty():
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is a dependency
        return None
    return tqdm(total=total, desc=name, unit="step", delay=2.0, mininterval=0.5, leave=False, file=sys.stderr)


def package_versions() -> dict[str, str]:
    versions = {"python": platform.python_version(), "platform": platform.platform()}
    for pkg in ("biouuv", "fmpy", "pythonfmu", "numpy", "scipy", "control", "matplotlib", "pyyaml"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = "not installed"
    return versions


def write_json_atomic(path: Path, data: Any) -> None:
    """Write JSON to a temporary file beside ``path``, then rename: readers never see half a file."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")  # the watchdog writes too
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(data, fh, indent=2, sort_keys=False, default=_json_default)
        fh.write("\n")
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _json_default(obj: Any) -> Any:
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "tolist"):
        return obj.tolist()
    return str(obj)


def run_scenario(scenario: Scenario, options: RunOptions | None = None) -> RunResult:
    """Prepare and run ``scenario``; raises ScenarioError (exit 2) for problems found before stepping."""
    sim = Simulation(scenario, options or RunOptions())
    sim.prepare()
    return sim.run()
