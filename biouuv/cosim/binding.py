"""Binding: a scenario plus its FMUs' model descriptions becomes a bound system — plain data, or exit 2.

:func:`bind` checks everything that needs the model descriptions and resolves it once: parameter and start
values exist, have the right type and lie within min/max, converted to the variable's unit; connections
(:func:`biouuv.cosim.graph.resolve_connections`: causality, type, unit factors, inputs fed once); every
unconnected input has a start value; events name inputs or tunable parameters, with converted values;
records, checks and plots name numeric signals, with ``[*]`` expanded; the coupling plan. Every problem is a
:class:`~biouuv.scenario.ScenarioError` naming the file, line and key (exit 2). What needs no FMU the scenario
loader has already validated; :func:`bind_experiment` applies the command line's ``--step``/``--stop-time``/
``--algorithm`` with the same rules.

The :class:`BoundSystem` is what every consumer reads: the run (:mod:`biouuv.cosim.engine`), SSP export
(:mod:`biouuv.ssp`), container export (:mod:`biouuv.container`) and the sweep (to vet its ``--param`` names). Nothing in
it runs an FMU.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from biouuv import units
from biouuv.cosim.fmu import RECORDABLE_TYPES
from biouuv.cosim.graph import (
    Connection,
    Plan,
    classify_loops,
    expand_indices,
    make_plan,
    resolve_connections,
    resolve_variable,
    with_article,
)
from biouuv.scalars import check_integer_range, enumeration_problem, enumeration_value, string_problem
from biouuv.scenario import (
    CheckSpec,
    ComponentSpec,
    PlotSpec,
    Scenario,
    ScenarioError,
    SignalRef,
    did_you_mean,
    expand_values,
    experiment_problem,
    is_multiple,
)

if TYPE_CHECKING:
    from biouuv.cosim.fmu import FmuDescription, VariableInfo

#: FMI types (folded, :func:`biouuv.cosim.fmu._fold_type`) that can be recorded, checked and plotted
NUMERIC_TYPES = ("Real", "Integer", "Boolean")


@dataclass(frozen=True)
class Experiment:
    """The time grid and the coupling of a run: the scenario's, with the command line's overrides."""

    start: float
    stop: float
    step: float  # the base communication step [s]
    n_steps: int
    algorithm: str
    tolerance: float
    max_iterations: int
    record_every: int  # record every n-th base step
    warnings: tuple[str, ...] = ()

    @property
    def end(self) -> float:
        """The time the last step reaches (the stop time rounded to whole steps)."""
        return self.start + self.n_steps * self.step


@dataclass
class BoundComponent:
    """One instance: its FMU, its communication step, its values and the guards it asks for."""

    name: str
    description: FmuDescription
    rate: int  # communication step as a multiple of the base step
    values: dict[str, Any]  # parameter and start values by variable name, in the variable's type and unit
    timeout: float | None = None
    isolate: bool = False
    retry_on_discard: int | None = None
    #: its outputs may be re-read after its inputs are set at a communication point (see :func:`rereadable`)
    refresh_outputs: bool = False
    #: FMI 3 ``eventModeUsed``: re-read through Event Mode, which this scenario needs (see :func:`needs_event_mode`)
    event_mode: bool = False


@dataclass(frozen=True)
class EventTarget:
    ref: SignalRef
    variable: VariableInfo
    value: Any  # "set": in the variable's type and unit; "bias": a float


@dataclass(frozen=True)
class BoundEvent:
    """A timed ``set`` or ``bias`` (applied at the first communication point at or after ``time``)."""

    time: float
    action: str  # "set" or "bias"
    targets: tuple[EventTarget, ...]


@dataclass
class BoundSystem:
    """A scenario bound to its FMUs (see the module docstring). ``close()`` removes the extracted FMUs."""

    scenario: Scenario
    experiment: Experiment
    descriptions: dict[str, FmuDescription]
    components: dict[str, BoundComponent]
    connections: list[Connection]
    plan: Plan
    events: list[BoundEvent]
    record: list[str]  # every recorded column: the scenario's records, then check and plot signals
    checks: list[CheckSpec]  # one per signal ([*] expanded)
    plots: list[PlotSpec]  # signals expanded
    warnings: list[str] = field(default_factory=list)

    @property
    def parameter_values(self) -> dict[str, dict[str, Any]]:
        return {name: comp.values for name, comp in self.components.items()}

    def variable(self, text: str) -> tuple[str, VariableInfo]:
        """(instance, variable) of ``instance.variable`` (a name this system has resolved)."""
        instance, name = text.split(".", 1)
        return instance, self.descriptions[instance].variables[name]

    def initial_value(self, instance: str, var: VariableInfo) -> Any:
        """The value the scenario gives ``var``, else its start value, else NaN."""
        value = self.components[instance].values.get(var.name, var.start)
        return math.nan if value is None else value

    def close(self) -> None:
        for desc in {id(d): d for d in self.descriptions.values()}.values():
            desc.close()


# ---- the experiment -------------------------------------------------------------------------------------
def bind_experiment(
    scenario: Scenario, step: float | None = None, stop: float | None = None, algorithm: str | None = None
) -> Experiment:
    """The scenario's experiment with the command line's ``--step``, ``--stop-time`` and ``--algorithm``
    (each checked like the scenario's own value)."""
    from biouuv.cosim.algorithms import unknown_algorithm

    base_step = scenario.step if step is None else step
    stop_time = scenario.stop if stop is None else stop
    name = algorithm or scenario.algorithm
    problem = experiment_problem(scenario.start, stop_time, base_step)
    if problem is not None:
        which, message = problem
        raise ScenarioError(message, {"step": "--step", "stop": "--stop-time"}.get(which, "--stop-time/--step"))
    if (message := unknown_algorithm(name)) is not None:
        raise ScenarioError(message, "--algorithm")
    if scenario.record_interval is not None and not is_multiple(scenario.record_interval, base_step):
        raise scenario.error(
            f"{scenario.record_interval:g} s is not a whole multiple of the step {base_step:g} s (--step)",
            scenario.lines.get("record_interval"),
            "experiment.record_interval",
        )
    n_steps = round((stop_time - scenario.start) / base_step)
    warnings = []
    end = scenario.start + n_steps * base_step
    if abs(end - stop_time) > 1e-9 * max(1.0, abs(stop_time)):
        warnings.append(
            f"the stop time {stop_time:g} s is not a whole number of steps of {base_step:g} s from "
            f"{scenario.start:g} s: the run ends at {end:.9g} s"
        )
    return Experiment(
        start=scenario.start,
        stop=stop_time,
        step=base_step,
        n_steps=n_steps,
        algorithm=name,
        tolerance=scenario.tolerance,
        max_iterations=scenario.max_iterations,
        record_every=round((scenario.record_interval or base_step) / base_step),
        warnings=tuple(warnings),
    )


# ---- the system -----------------------------------------------------------------------------------------
def bind(scenario: Scenario, descriptions: dict[str, FmuDescription], experiment: Experiment) -> BoundSystem:
    """Bind ``scenario`` to the model descriptions of its components (see the module docstring)."""
    warnings = list(experiment.warnings)
    for name, desc in descriptions.items():
        if (why := desc.unsupported()) is not None:
            comp = scenario.components[name]
            raise scenario.error(f"component '{name}': {why}", comp.line, f"components.{name}.fmu")
    components = {
        name: _bind_component(scenario, comp, descriptions[name], experiment.step, warnings)
        for name, comp in scenario.components.items()
    }
    for name, comp in components.items():
        comp.values = _bind_values(scenario, scenario.components[name], comp.description)
    connections = resolve_connections(scenario, descriptions)
    plan = make_plan(descriptions, connections, experiment.algorithm, {n: c.rate for n, c in components.items()})
    for name, comp in components.items():
        plan.refresh[name] = rereadable(scenario.components[name], comp.description)
        comp.refresh_outputs = plan.refresh[name][0]
    needed = needs_event_mode(scenario, descriptions, connections, plan)
    for name, comp in components.items():
        desc = comp.description
        comp.event_mode = comp.refresh_outputs and desc.fmi_major == 3 and desc.has_event_mode and name in needed
        if comp.refresh_outputs and desc.fmi_major == 3 and desc.has_event_mode and name not in needed:
            plan.refresh[name] = (True, plan.refresh[name][1] + "; not needed by this scenario, so not used")
    warnings += classify_loops(plan, components)
    _require_input_values(scenario, components, connections)
    events = [_bind_event(scenario, descriptions, i) for i in range(len(scenario.events))]
    record = _record_list(scenario, descriptions)
    checks = _expand_checks(scenario, descriptions)
    plots = _expand_plots(scenario, descriptions)
    extra = [c.signal for c in checks] + [s for p in plots for s in [*p.signals, *([p.x] if p.x else [])]]
    extra += [x for c in checks for x in (c.reference, c.denominator) if isinstance(x, str)]
    record += [text for text in dict.fromkeys(extra) if text not in record]
    return BoundSystem(
        scenario, experiment, descriptions, components, connections, plan, events, record, checks, plots, warnings
    )


def _bind_component(
    scenario: Scenario, comp: ComponentSpec, desc: FmuDescription, base_step: float, warnings: list[str]
) -> BoundComponent:
    """The component's rate and guard options (values are bound after every component's rate)."""
    name = comp.name
    k = round((comp.step or base_step) / base_step)
    if comp.step and abs(k * base_step - comp.step) > 1e-9 * comp.step:
        raise scenario.error(
            f"step {comp.step} is not a whole multiple of the base step {base_step}",
            comp.line,
            f"components.{name}.step",
        )
    if comp.retry_on_discard:
        _require_retry_support(scenario, comp, desc)
    fixed_step = desc.default_step if not desc.can_handle_variable_step else None
    if fixed_step is not None and abs(fixed_step - k * base_step) > 1e-12:
        warnings.append(
            f"{name}: the FMU declares a fixed communication step {fixed_step} s; it runs at {k * base_step} s"
        )
    return BoundComponent(name, desc, max(1, k), {}, comp.timeout, comp.isolate, comp.retry_on_discard)


def rereadable(comp: ComponentSpec, desc: FmuDescription) -> tuple[bool, str]:
    """Whether the master may set this FMU's inputs at a communication point and read its outputs again
    without a step (at events), and why — for ``--plan``.

    FMI 2.0 co-simulation forbids ``fmi2Get*`` after ``fmi2Set*`` without ``fmi2DoStep`` outside
    initialisation (§4.2.4), and FMI 3.0 Step Mode returns the outputs of the last step, so by default a
    third-party FMU sees a change through its next step. Ours compute outputs on demand and say so (their
    ``generationTool`` is biouuv); ``refresh_outputs: true`` on a component opts a third-party FMU known to
    do the same in, ``refresh_outputs: false`` opts out."""
    ours = desc.generation_tool.startswith("biouuv ")
    event_mode = desc.fmi_major == 3 and desc.has_event_mode
    if comp.refresh_outputs is not None:
        said = "true" if comp.refresh_outputs else "false"
        through = " (through Event Mode)" if comp.refresh_outputs and event_mode and not ours else ""
        return comp.refresh_outputs, f"refresh_outputs: {said} (the scenario's choice){through}"
    if ours:
        return True, "a biouuv FMU (computes its outputs on demand)"
    if event_mode:
        return True, (
            "an FMI 3 FMU with Event Mode (hasEventMode): inputs set and outputs read in Event Mode "
            "(fmi3EnterEventMode … fmi3UpdateDiscreteStates … fmi3EnterStepMode)"
        )
    if desc.fmi_major == 3:
        return False, (
            "an FMI 3 FMU without Event Mode (Step Mode returns the outputs of the last step; "
            "'refresh_outputs: true' opts in)"
        )
    return False, "a third-party FMU (FMI: no get after set without a step; 'refresh_outputs: true' opts in)"


def needs_event_mode(
    scenario: Scenario, descriptions: dict[str, FmuDescription], connections: list[Connection], plan: Plan
) -> set[str]:
    """The instances this scenario may re-read at a communication point — the targets of its events, every
    instance behind them through feedthrough, and the instances in real algebraic loops that the algorithm
    iterates: an FMI 3 FMU with Event Mode among them is instantiated with ``eventModeUsed`` (the others
    need not pay for it)."""
    from biouuv.cosim.graph import feedthrough_inputs

    feedthrough = {name: feedthrough_inputs(desc) for name, desc in descriptions.items()}
    behind: dict[str, set[str]] = {}
    for conn in connections:
        inputs = feedthrough[conn.target_instance]
        if inputs is None or conn.target.name in inputs:
            behind.setdefault(conn.source_instance, set()).add(conn.target_instance)
    reached = {ref.instance for event in scenario.events for ref in event.values}
    todo = list(reached)
    while todo:
        for nxt in behind.get(todo.pop(), ()):
            if nxt not in reached:
                reached.add(nxt)
                todo.append(nxt)
    if plan.iterates_loops:
        reached |= {v.split(".", 1)[0] for loop in plan.loops for v in loop}
    return reached


def _require_retry_support(scenario: Scenario, comp: ComponentSpec, desc: FmuDescription) -> None:
    """``retry_on_discard`` needs FMU state and variable steps; say so before anything runs."""
    key = f"components.{comp.name}.retry_on_discard"
    line = comp.key_lines.get("retry_on_discard", comp.line)
    if not desc.can_get_set_state:
        raise scenario.error(
            f"{desc.path.name} cannot get and set its FMU state (canGetAndSetFMUstate is not true), which "
            "retrying a discarded step needs (the state before the step is restored); remove the option",
            line,
            key,
        )
    if not desc.can_handle_variable_step:
        raise scenario.error(
            f"{desc.path.name} cannot handle a variable communication step "
            "(canHandleVariableCommunicationStepSize is false), which retrying with smaller steps needs",
            line,
            key,
        )


# ---- values ---------------------------------------------------------------------------------------------
#: what a scenario value must be for each (folded) FMI type
_ACCEPTS = {
    "Real": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool),
    "Integer": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "Boolean": lambda v: isinstance(v, bool),
    "String": lambda v: isinstance(v, str),
    "Binary": lambda v: isinstance(v, str) and _is_hex(v),  # hexadecimal text, as in FMI 3 start values
}


def _is_hex(text: str) -> bool:
    try:
        bytes.fromhex(text)
    except ValueError:
        return False
    return True


def coerce_value(scenario: Scenario, var: VariableInfo, value: Any, line: int | None, key: str) -> Any:
    """A scenario value as ``var``'s type (with unit conversion for {value, unit}), within min/max; an
    integer within its type's range; an Enumeration value one of the items its type declares (given by
    value, or by the item's name)."""
    if isinstance(value, dict):
        if isinstance(value["value"], list):
            raise scenario.error(f"{var.name} is a scalar; a list sets the elements of a vector 'name[i]'", line, key)
        value = _convert_unit(scenario, var, value, line, key)
    if isinstance(value, list):
        raise scenario.error(f"{var.name} is a scalar; a list sets the elements of a vector 'name[i]'", line, key)
    if var.items and isinstance(value, str) and (named := enumeration_value(value, var.items)) is not None:
        value = named  # an Enumeration value given by its item's name
    accepts = _ACCEPTS.get(var.type)
    if accepts is None or not accepts(value):
        what = " (a Binary value is hexadecimal text, e.g. '666f6f')" if var.type == "Binary" else ""
        if var.items:
            what = f" (an Enumeration takes an item's value or name: {', '.join(f'{v} ({n!r})' for n, v in var.items)})"
        raise scenario.error(
            f"{var.name} is {var.fmi_type}; {value!r} ({type(value).__name__}) is not a valid value{what}", line, key
        )
    if var.type == "Real":
        value = float(value)
    problem = check_integer_range(value, var.fmi_type) if var.type == "Integer" else None
    problem = string_problem(value) if var.type == "String" else problem
    if var.items and problem is None:
        problem = enumeration_problem(value, var.items)
    if problem is not None:
        raise scenario.error(f"{var.name} is {var.fmi_type}: {problem}", line, key)
    if var.type in ("Real", "Integer"):
        if var.min is not None and value < var.min:
            raise scenario.error(f"{var.name} = {value} is below its minimum {var.min:g}", line, key)
        if var.max is not None and value > var.max:
            raise scenario.error(f"{var.name} = {value} is above its maximum {var.max:g}", line, key)
    return value


def _convert_unit(scenario: Scenario, var: VariableInfo, value: dict, line: int | None, key: str) -> Any:
    """``{value: V, unit: U}`` in ``var``'s unit."""
    if var.type != "Real":
        raise scenario.error(f"{var.name} is {var.fmi_type}: a unit makes no sense here", line, key)
    target_unit = var.unit or "1"
    try:
        factor = units.conversion_factor(value["unit"], target_unit)
    except units.UnitError as exc:
        raise scenario.error(str(exc), line, key) from exc
    if factor is None:
        raise scenario.error(
            f"unit mismatch: '{value['unit']}' cannot be converted to {var.name}'s unit '{target_unit}'", line, key
        )
    return value["value"] * factor


def _bind_values(scenario: Scenario, comp: ComponentSpec, desc: FmuDescription) -> dict[str, Any]:
    """The component's ``parameters`` and ``start`` values, each checked against its variable."""
    result: dict[str, Any] = {}
    for section, values, lines in (
        ("parameters", comp.parameters, comp.parameter_lines),
        ("start", comp.start, comp.start_lines),
        ("--set", comp.overrides, {}),
    ):
        for raw_name, raw_value in values.items():
            line = lines.get(raw_name)
            key = f"components.{comp.name}.{section}.{raw_name}"
            try:
                for var_name, value in _vector_items(scenario, comp.name, desc, raw_name, raw_value, line, key).items():
                    var = _settable(scenario, comp.name, desc, section, var_name, line, key)
                    result[var_name] = coerce_value(scenario, var, value, line, key)
            except ScenarioError as exc:
                if section != "--set":
                    raise
                raise ScenarioError(exc.detail, "--set", None, f"{comp.name}.{raw_name}") from None
    return result


def _vector_items(
    scenario: Scenario, name: str, desc: FmuDescription, raw_name: str, raw_value: Any, line: int | None, key: str
) -> dict[str, Any]:
    """``{q: [1, 2]}`` → ``{"q[1]": 1, "q[2]": 2}`` when ``q`` is a vector of the FMU; else the item itself."""
    items = raw_value.get("value") if isinstance(raw_value, dict) else raw_value
    if not isinstance(items, list) or raw_name in desc.variables:
        return {raw_name: raw_value}
    expanded = expand_values({raw_name: raw_value})
    if not all(n in desc.variables for n in expanded):
        raise scenario.error(
            f"component '{name}' has no vector '{raw_name}' with {len(items)} elements "
            f"({raw_name}[1]..{raw_name}[{len(items)}])"
            f"{did_you_mean(raw_name, {v.split('[')[0] for v in desc.variables})}",
            line,
            key,
        )
    return expanded


def _settable(
    scenario: Scenario, name: str, desc: FmuDescription, section: str, var_name: str, line: int | None, key: str
) -> VariableInfo:
    """The variable a ``parameters``/``start`` entry sets, if that section may set it."""
    var = desc.variables.get(var_name)
    if var is None:
        kinds = {"parameters": "parameter", "start": "input"}.get(section, "parameter or input")
        choices = [v.name for v in desc.variables.values() if v.causality == kinds] or desc.variables
        raise scenario.error(
            f"component '{name}' ({desc.path.name}) has no {kinds} '{var_name}'{did_you_mean(var_name, choices)}",
            line,
            key,
        )
    if section == "parameters" and var.causality != "parameter":
        hint = " — give inputs' initial values under 'start:'" if var.causality == "input" else ""
        raise scenario.error(f"'{var_name}' is not a parameter but {with_article(var.causality)}{hint}", line, key)
    if section in ("start", "--set") and var.causality not in ("input", "parameter"):
        raise scenario.error(
            f"'{var_name}' is {with_article(var.causality)}; only inputs and parameters take start values", line, key
        )
    if var.variability == "constant":
        raise scenario.error(f"'{var_name}' is a constant and cannot be set", line, key)
    return var


def _require_input_values(
    scenario: Scenario, components: dict[str, BoundComponent], connections: list[Connection]
) -> None:
    """Every input is connected or has a start value (the scenario's or the FMU's)."""
    connected = {(c.target_instance, c.target.name) for c in connections}
    for name, comp in components.items():
        for var in comp.description.variables.values():
            unconnected = var.causality == "input" and (name, var.name) not in connected
            if unconnected and var.start is None and var.name not in comp.values:
                raise scenario.error(
                    f"input {name}.{var.name} is not connected and has no start value: connect it or give "
                    f"one under components.{name}.start",
                    scenario.components[name].line,
                    f"components.{name}",
                )


def _bind_event(scenario: Scenario, descriptions: dict[str, FmuDescription], index: int) -> BoundEvent:
    """Event ``index``: each target an input or tunable parameter; ``set`` values coerced, biases floats."""
    event = scenario.events[index]
    targets = []
    for ref, value in event.values.items():
        key = f"events[{index}].{event.action}.{ref}"
        line = event.value_lines[ref]
        var = resolve_variable(scenario, descriptions, ref, line, key)
        if not (var.causality == "input" or var.is_tunable):
            what = (
                "a fixed parameter (only tunable ones change during a run)"
                if var.causality == "parameter"
                else with_article(var.causality)
            )
            raise scenario.error(f"{ref} is {what}; events set inputs and tunable parameters", line, key)
        if event.action == "bias" and var.type != "Real":
            raise scenario.error(f"{ref} is {var.fmi_type}: only Real variables take a bias", line, key)
        bound = coerce_value(scenario, var, value, line, key) if event.action == "set" else float(value)
        targets.append(EventTarget(ref, var, bound))
    return BoundEvent(event.time, event.action, tuple(targets))


# ---- what is recorded, checked and plotted ----------------------------------------------------------------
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


def _numeric(
    scenario: Scenario,
    descriptions: dict[str, FmuDescription],
    text: str,
    line: int,
    key: str,
    what: str,
    types: tuple[str, ...] = NUMERIC_TYPES,
) -> VariableInfo:
    """The variable ``text`` names, if it is a number — or of ``types`` — and can be read at every recorded
    point (``what`` says who needs it)."""
    var = resolve_variable(scenario, descriptions, SignalRef(*text.split(".", 1)), line, key)
    if var.type not in types:
        raise scenario.error(f"{text} is {var.fmi_type}; {what}", line, key)
    if var.causality == "independent":
        raise scenario.error(
            f"{text} is the independent variable, which FMI does not let a master read: the 'time' column records it",
            line,
            key,
        )
    return var


def _record_list(scenario: Scenario, descriptions: dict[str, FmuDescription]) -> list[str]:
    """The scenario's ``record`` list expanded, or every output when it has none (each read through its own
    getter; strings and binaries are written quoted)."""
    if scenario.record is None:
        return [
            f"{name}.{var.name}"
            for name, desc in descriptions.items()
            for var in desc.variables.values()
            if var.causality == "output" and var.type in RECORDABLE_TYPES
        ]
    names: list[str] = []
    for text in scenario.record:
        expanded = expand(text, descriptions)
        if not expanded:
            raise scenario.error(f"'{text}' matches no variable", scenario.record_line, "record")
        for _, full in expanded:
            _numeric(
                scenario,
                descriptions,
                full,
                scenario.record_line,
                "record",
                "it has no value to record",
                RECORDABLE_TYPES,
            )
            if full not in names:
                names.append(full)
    return names


def _expand_checks(scenario: Scenario, descriptions: dict[str, FmuDescription]) -> list[CheckSpec]:
    """One check per signal of ``[*]`` (``name[i]``), its reference paired by index."""
    specs: list[CheckSpec] = []
    need = "checks and plots need numbers"
    for i, check in enumerate(scenario.checks):
        key = f"checks[{i}]"
        signals = expand(check.signal, descriptions)
        if not signals:
            raise scenario.error(f"'{check.signal}' matches no variable", check.line, f"{key}.signal")
        refs: dict[str, str] | None = None
        if isinstance(check.reference, str) and "[*]" in check.reference:
            refs = dict(expand(check.reference, descriptions))
        for index, sig in signals:
            _numeric(scenario, descriptions, sig, check.line, f"{key}.signal", need)
            reference = check.reference
            if refs is not None:
                if index not in refs:
                    raise scenario.error(
                        f"'{check.reference}' has no element [{index}] to pair with {sig}",
                        check.line,
                        f"{key}.reference",
                    )
                reference = refs[index]
            if isinstance(reference, str):
                _numeric(scenario, descriptions, reference, check.line, f"{key}.reference", need)
            if check.denominator:
                _numeric(scenario, descriptions, check.denominator, check.line, f"{key}.denominator", need)
            name = f"{check.name}[{index}]" if index else check.name
            specs.append(CheckSpec(**{**check.__dict__, "name": name, "signal": sig, "reference": reference}))
    return specs


def _expand_plots(scenario: Scenario, descriptions: dict[str, FmuDescription]) -> list[PlotSpec]:
    specs = []
    for i, plot in enumerate(scenario.plots):
        signals = []
        for text in plot.signals:
            expanded = expand(text, descriptions)
            if not expanded:
                raise scenario.error(f"'{text}' matches no variable", plot.line, f"plots[{i}].signals")
            for _, full in expanded:
                _numeric(
                    scenario, descriptions, full, plot.line, f"plots[{i}].signals", "checks and plots need numbers"
                )
                signals.append(full)
        x = plot.x
        if x is not None:  # the horizontal axis: exactly one numeric signal
            expanded = expand(x, descriptions)
            if len(expanded) != 1:
                raise scenario.error(f"'{x}' must name one variable", plot.line, f"plots[{i}].x")
            x = expanded[0][1]
            _numeric(scenario, descriptions, x, plot.line, f"plots[{i}].x", "checks and plots need numbers")
        specs.append(PlotSpec(**{**plot.__dict__, "signals": signals, "x": x}))
    return specs
