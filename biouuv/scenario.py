"""Scenario files (YAML): schema, loader and error messages with file, line and key path.

A scenario names its components (an FMU name from ``fmus/`` or a path to any ``.fmu``), their parameters,
the connections, the experiment, timed events, what to record, checks (pass/fail assertions on recorded
signals) and optional plots. The format is documented in the README; :data:`TOP_LEVEL_KEYS` and the
``_KEYS`` tables below are its schema; the algorithm names come from the registry of
:mod:`biouuv.cosim.algorithms`, the check metrics (one key each, and the keys each needs) from that of
:mod:`biouuv.checks`.

This module validates everything that can be validated without opening an FMU (syntax, keys, types, values,
references between sections). What needs the FMUs' model descriptions (unknown variables, units,
causality) is checked when the scenario is bound to them (:mod:`biouuv.cosim.binding`), which reports
through the same :class:`ScenarioError` with the line of the offending entry.

YAML is loaded with a safe loader: no object construction, nothing in a scenario is ever executed.
"""

from __future__ import annotations

import difflib
import hashlib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from biouuv.outputs import plot_file_problem
from biouuv.scalars import NumberError, number_problem, parse_number, short, yaml_1_2_numbers

MAX_STEPS = 1e10  # base steps in one run
#: the largest scenario file read (YAML is parsed in pure Python: about 1 MB in 10 s); longer lists of values
#: over time belong in an FMU (a trajectory or a table component)
MAX_SCENARIO_BYTES = 1 << 20
MAX_ENTRIES = 10_000  # items of one list (events, connections, checks, plots, record) or one mapping
MIN_STEP_ULPS = 1000  # a step spans at least this many floating-point spacings of the run's times
TOP_LEVEL_KEYS = {
    "name": "str",
    "description": "str",
    "experiment": "map",
    "components": "map",
    "connections": "list",
    "record": "list",
    "events": "list",
    "checks": "list",
    "plots": "list",
}
REQUIRED_TOP_LEVEL = ("name", "experiment", "components")
EXPERIMENT_KEYS = {
    "start": "number",
    "stop": "number",
    "step": "number",
    "algorithm": "str",
    "tolerance": "number",
    "max_iterations": "int",
    "record_interval": "number",
}
COMPONENT_KEYS = {
    "fmu": "str",
    "parameters": "map",
    "start": "map",
    "step": "number",
    "timeout": "number",
    "isolate": "bool",
    "retry_on_discard": "int",
    "refresh_outputs": "bool",
    "description": "str",
}
MAX_RETRY_HALVINGS = 30
MAX_ITERATIONS = 100_000  # passes of an algebraic loop per communication point
CONNECTION_KEYS = {
    "from": "str",
    "to": "str",
    "factor": "number",
    "offset": "number",
    "convert_units": "bool",
    "map": "list",
}
EVENT_KEYS = {"time": "number", "set": "map", "bias": "map", "description": "str"}
#: keys every check may have; each metric adds its own key (the limit) from :data:`biouuv.checks.METRICS`
CHECK_KEYS = {
    "name": "str",
    "signal": "str",
    "reference": "ref",
    "denominator": "str",
    "after": "number",
    "before": "number",
    "tolerance": "number",
    "initial": "number",
    "required": "bool",
    "description": "str",
}
PLOT_KEYS = {
    "title": "str",
    "signals": "list",
    "ylabel": "str",
    "file": "str",
    "scale": "number",
    "x": "str",
    "xlabel": "str",
}
_INSTANCE_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_ARROW = re.compile(r"^\s*(\S+)\s*->\s*(\S+)\s*$")


class ScenarioError(Exception):
    """A problem in a scenario found before stepping (exit code 2).

    The message reads ``FILE:LINE: KEY.PATH: what is wrong`` and, for misspellings, the closest valid name.
    """

    def __init__(self, message: str, file: Path | str | None = None, line: int | None = None, key: str = ""):
        where = ""
        if file is not None:
            where = f"{file}:{line}: " if line else f"{file}: "
        if key:
            where += f"{key}: "
        super().__init__(where + message)
        self.file = file
        self.line = line
        self.key = key
        self.detail = message


def did_you_mean(name: str, choices: Any) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``choices``, or an empty string."""
    matches = difflib.get_close_matches(str(name), [str(c) for c in choices], n=1, cutoff=0.6)
    return f" (did you mean '{matches[0]}'?)" if matches else ""


# ---- YAML with line numbers ---------------------------------------------------------------------------
class Located(dict):
    """A mapping that remembers the line of each key (1-based) and its own line."""

    line: int = 0
    key_lines: dict[str, int]


class LocatedList(list):
    """A sequence that remembers the line of each item and its own line."""

    line: int = 0
    item_lines: list[int]


class _LineLoader(yaml.SafeLoader):
    """SafeLoader that records lines and refuses duplicate keys."""


def _construct_mapping(loader: _LineLoader, node: yaml.MappingNode) -> Located:
    loader.flatten_mapping(node)
    result = Located()
    result.line = node.start_mark.line + 1
    result.key_lines = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        if not isinstance(key, (str, int, float, bool)):
            raise yaml.constructor.ConstructorError(
                None,
                None,
                f"mapping keys must be plain scalars, found {type(key).__name__}",
                key_node.start_mark,
            )
        key = str(key)
        if key in result:
            raise yaml.constructor.ConstructorError(
                None,
                None,
                f"duplicate key '{key}' (first at line {result.key_lines[key]})",
                key_node.start_mark,
            )
        result[key] = loader.construct_object(value_node, deep=True)
        result.key_lines[key] = key_node.start_mark.line + 1
    return result


def _construct_sequence(loader: _LineLoader, node: yaml.SequenceNode) -> LocatedList:
    result = LocatedList(loader.construct_object(child, deep=True) for child in node.value)
    result.line = node.start_mark.line + 1
    result.item_lines = [child.start_mark.line + 1 for child in node.value]
    return result


# numbers by the YAML 1.2 core schema (1e-9 is a float, 1:30 is no sexagesimal 90): biouuv.scalars
yaml_1_2_numbers(_LineLoader)
_LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
_LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _construct_sequence)


_TAG_PROBLEM = re.compile(r"could not determine a constructor for the tag '([^']*)'")


def load_yaml(text: str, file: Path | str) -> Any:
    """Parse YAML safely, turning every parser error into a :class:`ScenarioError` with its line.

    Only plain data is built (mappings, lists, strings, numbers, booleans, null): a tag that asks for an
    object (``!!python/object/apply:os.system``, ``!!python/name:…``) is refused with its line."""
    try:
        return yaml.load(text, Loader=_LineLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        problem = exc.problem or str(exc)
        tag = _TAG_PROBLEM.search(problem)
        if tag:
            name = tag.group(1).replace("tag:yaml.org,2002:", "!!")
            raise ScenarioError(
                f"the YAML tag '{name}' is not allowed: a scenario is plain data (mappings, lists, numbers, "
                "strings, booleans); nothing in it is constructed or executed",
                file,
                line,
            ) from None
        context = f" ({exc.context})" if exc.context and exc.problem else ""
        began = exc.context_mark
        if exc.context and began is not None and mark is not None and began.line != mark.line:
            context = f" ({exc.context} that starts at line {began.line + 1})"
        hint = ""
        source_line = text.splitlines()[line - 1] if line and line <= len(text.splitlines()) else ""
        if "[" in source_line and ("{" in source_line or source_line.count("[") > 1):
            hint = (
                " — inside {...} or [...] a name with brackets must be quoted ('plant.q[1]'),"
                " or use the block style (one '- item' or 'key: value' per line)"
            )
        raise ScenarioError(f"YAML syntax error: {problem}{context}{hint}", file, line) from None
    except yaml.YAMLError as exc:
        raise ScenarioError(f"YAML error: {exc}", file) from None
    except RecursionError:
        raise ScenarioError("YAML error: the document is nested too deeply", file) from None


# ---- the scenario objects -----------------------------------------------------------------------------
@dataclass(frozen=True)
class SignalRef:
    """``instance.variable`` (variable names may themselves contain dots and brackets)."""

    instance: str
    variable: str

    def __str__(self) -> str:
        return f"{self.instance}.{self.variable}"


@dataclass
class ComponentSpec:
    name: str
    fmu: str
    line: int
    parameters: dict[str, Any] = field(default_factory=dict)
    parameter_lines: dict[str, int] = field(default_factory=dict)
    start: dict[str, Any] = field(default_factory=dict)
    start_lines: dict[str, int] = field(default_factory=dict)
    #: ``--set`` values: a parameter or an input's start value (bound after ``parameters`` and ``start``)
    overrides: dict[str, Any] = field(default_factory=dict)
    step: float | None = None
    timeout: float | None = None  # seconds per FMI call
    isolate: bool = False  # run in a worker process
    retry_on_discard: int | None = None  # halvings of a discarded step
    refresh_outputs: bool | None = None  # outputs may be re-read after a set at a communication point
    description: str = ""
    key_lines: dict[str, int] = field(default_factory=dict)


@dataclass
class ConnectionSpec:
    source: SignalRef
    target: SignalRef
    line: int
    #: a linear transformation (SSP's ssc:LinearTransformation): target = factor·u + offset, where u is the
    #: source value converted to the target's unit (or the source value itself when not ``convert_units``)
    factor: float = 1.0
    offset: float = 0.0
    convert_units: bool = True
    #: a mapping transformation (SSP's ssc:BooleanMappingTransformation / IntegerMappingTransformation):
    #: (source value, target value) pairs for a Boolean or integer (Enumeration) connection (YAML:
    #: ``map: [[0, 2], [1, 3]]``); a value the table does not list passes unchanged
    mapping: tuple[tuple[Any, Any], ...] = ()

    def __str__(self) -> str:
        return f"{self.source} -> {self.target}"


@dataclass
class EventSpec:
    time: float
    action: str  # "set" or "bias"
    values: dict[SignalRef, Any]
    line: int
    value_lines: dict[SignalRef, int]


@dataclass
class CheckSpec:
    name: str
    signal: str
    metric: str
    limit: Any
    line: int
    reference: float | str | None = None
    denominator: str | None = None
    after: float | None = None
    before: float | None = None
    tolerance: float | None = None
    initial: float | None = None
    required: bool = True
    description: str = ""


@dataclass
class PlotSpec:
    title: str
    signals: list[str]
    line: int
    ylabel: str = ""
    file: str | None = None
    scale: float = 1.0
    x: str | None = None  # a signal for the horizontal axis (a path in a plane, equal axes) instead of time
    xlabel: str = ""


@dataclass
class Scenario:
    path: Path
    name: str
    description: str
    start: float
    stop: float
    step: float
    algorithm: str
    tolerance: float
    max_iterations: int
    record_interval: float | None
    components: dict[str, ComponentSpec]
    connections: list[ConnectionSpec]
    record: list[str] | None
    record_line: int
    events: list[EventSpec]
    checks: list[CheckSpec]
    plots: list[PlotSpec]
    sha256: str
    lines: dict[str, int] = field(default_factory=dict)

    def error(self, message: str, line: int | None = None, key: str = "") -> ScenarioError:
        return ScenarioError(message, self.path, line, key)


# ---- validation helpers -------------------------------------------------------------------------------
class _Reader:
    """Typed access to a located mapping, raising ScenarioError with the line and key path."""

    def __init__(self, file: Path):
        self.file = file
        self.components: dict[str, ComponentSpec] = {}  # once read: signal() checks instance names

    def signal(self, text: Any, line: int | None, key: str) -> SignalRef:
        """``instance.variable`` of a component of the scenario, or a ScenarioError."""
        ref = parse_signal(text, self.file, line, key)
        if ref.instance not in self.components:
            raise ScenarioError(
                f"unknown component '{ref.instance}' in '{text}'{did_you_mean(ref.instance, self.components)}",
                self.file,
                line,
                key,
            )
        return ref

    def fail(self, message: str, line: int | None, key: str) -> ScenarioError:
        return ScenarioError(message, self.file, line, key)

    def expect_map(self, value: Any, key: str, line: int | None) -> Located:
        if not isinstance(value, dict):
            raise self.fail(f"expected a mapping (key: value), found {_describe(value)}", line, key)
        self.expect_size(value, key, line)
        return value  # type: ignore[return-value]

    def expect_list(self, value: Any, key: str, line: int | None) -> LocatedList:
        if not isinstance(value, list):
            raise self.fail(f"expected a list, found {_describe(value)}", line, key)
        self.expect_size(value, key, line)
        return value  # type: ignore[return-value]

    def expect_size(self, value: Any, key: str, line: int | None) -> None:
        if len(value) > MAX_ENTRIES:
            raise self.fail(
                f"{len(value)} entries, more than the {MAX_ENTRIES} one list or mapping may have", line, key
            )

    def expect_keys(self, mapping: Located, allowed: dict[str, str], key: str, required: tuple[str, ...] = ()) -> None:
        for name in mapping:
            if name not in allowed:
                raise self.fail(
                    f"unknown key '{name}'{did_you_mean(name, allowed)}; allowed: {', '.join(allowed)}",
                    mapping.key_lines.get(name, mapping.line),
                    f"{key}.{name}" if key else name,
                )
        for name in required:
            if name not in mapping:
                raise self.fail(f"missing required key '{name}'", mapping.line, key or "(top level)")

    def typed(self, mapping: Located, name: str, kind: str, key: str) -> Any:
        value = mapping[name]
        line = mapping.key_lines.get(name, mapping.line)
        path = f"{key}.{name}" if key else name
        ok = {
            "str": isinstance(value, str),
            "number": isinstance(value, (int, float)) and not isinstance(value, bool),
            "int": isinstance(value, int) and not isinstance(value, bool),
            "bool": isinstance(value, bool),
            "map": isinstance(value, dict),
            "list": isinstance(value, list),
            "ref": isinstance(value, (str, int, float)) and not isinstance(value, bool),
            "pair": isinstance(value, list)
            and len(value) == 2
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value),
        }[kind]
        if not ok:
            expected = {
                "str": "a string",
                "number": "a number",
                "int": "an integer",
                "bool": "true or false",
                "map": "a mapping",
                "list": "a list",
                "ref": "a number or a signal name",
                "pair": "a list of two numbers [lo, hi]",
            }[kind]
            raise self.fail(f"expected {expected}, found {_describe(value)}", line, path)
        if kind in ("map", "list"):
            self.expect_size(value, path, line)
        numbers = (
            value if kind == "pair" else [value] if kind in ("number", "ref") and not isinstance(value, str) else []
        )
        for number in numbers:
            if (problem := number_problem(number)) is not None:
                raise self.fail(problem, line, path)
        if kind == "number":
            return float(value)
        if kind == "pair":
            if value[0] > value[1]:
                raise self.fail(
                    f"[lo, hi] with lo ≤ hi, found [{value[0]}, {value[1]}] (it could never pass)", line, path
                )
            return (float(value[0]), float(value[1]))
        return value


def _describe(value: Any) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"a boolean ({value})"
    if isinstance(value, (int, float)):
        return f"a number ({value})"
    if isinstance(value, str):
        return f"a string ('{value}')"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return type(value).__name__


def parse_signal(text: str, file: Path, line: int | None, key: str) -> SignalRef:
    """``instance.variable`` → SignalRef, or a ScenarioError."""
    if not isinstance(text, str) or "." not in text:
        raise ScenarioError(f"expected 'instance.variable', found {_describe(text)}", file, line, key)
    instance, variable = text.split(".", 1)
    if not _INSTANCE_NAME.match(instance) or not variable:
        raise ScenarioError(f"expected 'instance.variable', found '{text}'", file, line, key)
    return SignalRef(instance, variable)


def expand_values(values: dict[str, Any]) -> dict[str, Any]:
    """A list value sets an indexed vector: ``{a: [1, 2]}`` → ``{"a[1]": 1, "a[2]": 2}`` (also with a unit:
    ``{a: {value: [1, 2], unit: m}}``)."""
    out: dict[str, Any] = {}
    for name, value in values.items():
        if isinstance(value, list):
            for i, item in enumerate(value, start=1):
                out[f"{name}[{i}]"] = item
        elif isinstance(value, dict) and isinstance(value.get("value"), list):
            for i, item in enumerate(value["value"], start=1):
                out[f"{name}[{i}]"] = {"value": item, "unit": value["unit"]}
        else:
            out[name] = value
    return out


def _parse_value(value: Any, file: Path, line: int | None, key: str) -> Any:
    """A parameter value: scalar, list of scalars, or ``{value: V, unit: U}``."""
    if isinstance(value, dict):
        if set(value) != {"value", "unit"}:
            raise ScenarioError("a value with a unit is written {value: NUMBER, unit: UNIT}", file, line, key)
        number, unit = value["value"], value["unit"]
        numbers = number if isinstance(number, list) else [number]
        for item in numbers:
            if isinstance(item, bool) or not isinstance(item, (int, float)):
                raise ScenarioError(f"expected a number for 'value', found {_describe(item)}", file, line, key)
            if (problem := number_problem(item)) is not None:
                raise ScenarioError(f"{problem} for 'value'", file, line, key)
        if not isinstance(unit, str) or not unit.strip():
            raise ScenarioError(f"expected a unit name for 'unit', found {_describe(unit)}", file, line, key)
        return {"value": list(number) if isinstance(number, list) else number, "unit": unit}
    if isinstance(value, list):
        if not value:
            raise ScenarioError("an empty list sets nothing (a list sets the elements of a vector)", file, line, key)
        for item in value:
            if not isinstance(item, (int, float, bool, str)):
                raise ScenarioError(f"list items must be scalars, found {_describe(item)}", file, line, key)
            if isinstance(item, (int, float)) and (problem := number_problem(item)) is not None:
                raise ScenarioError(problem, file, line, key)
        return list(value)
    if value is None or not isinstance(value, (int, float, bool, str)):
        raise ScenarioError(f"expected a number, boolean or string, found {_describe(value)}", file, line, key)
    if isinstance(value, (int, float)) and (problem := number_problem(value)) is not None:
        raise ScenarioError(problem, file, line, key)
    return value


def experiment_problem(start: float, stop: float, step: float) -> tuple[str, str] | None:
    """The first thing wrong with a time grid — ``("step" | "stop" | "grid", message)`` — or None. The one
    rule for the scenario's experiment and for the command line's ``--step`` / ``--stop-time``."""
    if not (math.isfinite(start) and math.isfinite(stop) and math.isfinite(step)):
        return "grid", "the stop time and the step must be finite numbers"
    if step <= 0:
        return "step", f"the step must be positive, found {step}"
    if stop <= start:
        return "stop", f"stop ({stop}) must be after start ({start})"
    n_steps = (stop - start) / step
    if not math.isfinite(n_steps) or n_steps > MAX_STEPS:
        return "grid", (
            f"{n_steps:.3g} steps of {step:g} s from {start:g} to {stop:g} s is more than the {MAX_STEPS:.0e} a run "
            "may take"
        )
    if round(n_steps) < 1:
        return "step", f"the step {step:g} s is longer than the experiment ({start:g} to {stop:g} s)"
    spacing = math.ulp(max(abs(start), abs(stop)))
    if step < MIN_STEP_ULPS * spacing:
        return "step", (
            f"the step {step:g} s is below the time resolution of the run: near t = {max(abs(start), abs(stop)):g} s "
            f"floating-point times are {spacing:.3g} s apart, and a step must span at least {MIN_STEP_ULPS} of them "
            f"({MIN_STEP_ULPS * spacing:.3g} s); use a longer step or a start time nearer 0"
        )
    return None


def load_scenario(path: Path | str, overrides: list[str] | None = None) -> Scenario:
    """Read and validate a scenario file; ``overrides`` are ``INSTANCE.VAR=VALUE`` strings (``--set``)."""
    path = Path(path)
    try:
        size = path.stat().st_size if path.is_file() else 0
        if size > MAX_SCENARIO_BYTES:
            raise ScenarioError(
                f"the scenario file has {size} bytes, more than the {MAX_SCENARIO_BYTES} a scenario may have "
                "(long schedules of values belong in an FMU: a trajectory or table component)",
                path,
            )
        raw_bytes = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"cannot read the scenario file ({exc.strerror})", path) from None
    try:
        text = raw_bytes.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"the file is not UTF-8 text (byte {exc.start})", path) from None
    data = load_yaml(text, path)
    r = _Reader(path)
    if data is None:
        raise ScenarioError("the scenario file is empty", path, 1)
    top = r.expect_map(data, "", 1)
    r.expect_keys(top, TOP_LEVEL_KEYS, "", REQUIRED_TOP_LEVEL)
    values = {k: r.typed(top, k, kind, "") for k, kind in TOP_LEVEL_KEYS.items() if k in top}
    name = values["name"]
    if not name.strip():
        raise r.fail("must not be empty", top.key_lines["name"], "name")
    if not re.match(r"^[A-Za-z0-9_][A-Za-z0-9_.\-]*$", name):
        raise r.fail(
            f"'{name}' may contain only letters, digits, '_', '-' and '.', and starts with a letter, digit or '_' "
            "(it names the results folder)",
            top.key_lines["name"],
            "name",
        )
    exp = _read_experiment(r, top["experiment"])
    r.components = _read_components(r, top["components"], top.key_lines["components"], exp["step"])
    connections = _read_connections(r, top.get("connections", LocatedList()))
    record = None
    if "record" in top:
        record = []
        for i, item in enumerate(top["record"]):
            r.signal(item, top["record"].item_lines[i], f"record[{i}]")
            record.append(item)
    events = _read_events(r, top.get("events", LocatedList()), exp["start"], exp["stop"])
    checks = _read_checks(r, top.get("checks", LocatedList()))
    plots = _read_plots(r, top.get("plots", LocatedList()))
    lines = {"experiment": top.key_lines["experiment"], "components": top.key_lines["components"]}
    if "record_interval" in exp["lines"]:
        lines["record_interval"] = exp["lines"]["record_interval"]
    scenario = Scenario(
        path=path,
        name=name,
        description=values.get("description", ""),
        start=exp["start"],
        stop=exp["stop"],
        step=exp["step"],
        algorithm=exp["algorithm"],
        tolerance=exp["tolerance"],
        max_iterations=exp["max_iterations"],
        record_interval=exp["record_interval"],
        components=r.components,
        connections=connections,
        record=record,
        record_line=top.key_lines.get("record", 0),
        events=events,
        checks=checks,
        plots=plots,
        sha256=hashlib.sha256(raw_bytes).hexdigest(),
        lines=lines,
    )
    for text in overrides or []:
        apply_override(scenario, text)
    return scenario


def _read_experiment(r: _Reader, exp: Located) -> dict[str, Any]:
    """``experiment:``: the time grid (:func:`experiment_problem`), the algorithm, the loop settings."""
    r.expect_keys(exp, EXPERIMENT_KEYS, "experiment", ("stop", "step"))
    e = {k: r.typed(exp, k, kind, "experiment") for k, kind in EXPERIMENT_KEYS.items() if k in exp}
    start = e.get("start", 0.0)
    stop, step = e["stop"], e["step"]
    problem = experiment_problem(start, stop, step)
    if problem is not None:
        which, message = problem
        key = {"stop": "stop", "step": "step"}.get(which, "")  # "grid": the stop, the step or both
        raise r.fail(message, exp.key_lines.get(key, exp.line), f"experiment.{key}" if key else "experiment")
    from biouuv.cosim.algorithms import DEFAULT_ALGORITHM, unknown_algorithm

    algorithm = e.get("algorithm", DEFAULT_ALGORITHM)
    if (message := unknown_algorithm(algorithm)) is not None:
        raise r.fail(message, exp.key_lines["algorithm"], "experiment.algorithm")
    record_interval = e.get("record_interval")
    if record_interval is not None and not is_multiple(record_interval, step):
        raise r.fail(
            f"{record_interval} is not a whole multiple of the step {step}",
            exp.key_lines["record_interval"],
            "experiment.record_interval",
        )
    tolerance = e.get("tolerance", 1e-10)
    max_iterations = e.get("max_iterations", 50)
    if tolerance <= 0:
        raise r.fail("must be positive", exp.key_lines["tolerance"], "experiment.tolerance")
    if not 1 <= max_iterations <= MAX_ITERATIONS:
        raise r.fail(
            f"must be 1 to {MAX_ITERATIONS}, found {short(max_iterations)}",
            exp.key_lines["max_iterations"],
            "experiment.max_iterations",
        )
    return {
        "start": start,
        "stop": stop,
        "step": step,
        "algorithm": algorithm,
        "tolerance": tolerance,
        "max_iterations": max_iterations,
        "record_interval": record_interval,
        "lines": exp.key_lines,
    }


def _read_components(r: _Reader, comps_map: Located, line: int, step: float) -> dict[str, ComponentSpec]:
    """``components:``: each instance's FMU, values, communication step and guard options."""
    if not comps_map:
        raise r.fail("a scenario needs at least one component", line, "components")
    components: dict[str, ComponentSpec] = {}
    for inst, body in comps_map.items():
        key = f"components.{inst}"
        line = comps_map.key_lines[inst]
        if not _INSTANCE_NAME.match(inst):
            raise r.fail("instance names are identifiers (letters, digits, '_', not starting with a digit)", line, key)
        cm = r.expect_map(body, key, line)
        r.expect_keys(cm, COMPONENT_KEYS, key, ("fmu",))
        c = {k: r.typed(cm, k, kind, key) for k, kind in COMPONENT_KEYS.items() if k in cm}
        spec = ComponentSpec(inst, c["fmu"], line, description=c.get("description", ""), key_lines=dict(cm.key_lines))
        if not c["fmu"].strip():
            raise r.fail("names no FMU (a name in fmus/ or a path to a .fmu file)", cm.key_lines["fmu"], f"{key}.fmu")
        for section, target, lines in (
            ("parameters", spec.parameters, spec.parameter_lines),
            ("start", spec.start, spec.start_lines),
        ):
            sub = cm.get(section, {})
            for var, value in sub.items():
                lines[var] = vline = sub.key_lines[var]
                target[var] = _parse_value(value, r.file, vline, f"{key}.{section}.{var}")
        _read_component_options(r, spec, c, cm, step)
        components[inst] = spec
    return components


def _read_component_options(r: _Reader, spec: ComponentSpec, c: dict, cm: Located, step: float) -> None:
    """A component's ``step``, ``timeout``, ``isolate`` and ``retry_on_discard``."""
    key = f"components.{spec.name}"
    if "step" in c:
        if c["step"] <= 0 or not is_multiple(c["step"], step):
            raise r.fail(
                f"a component step must be a positive whole multiple of the base step {step}, found {c['step']}",
                cm.key_lines["step"],
                f"{key}.step",
            )
        spec.step = c["step"]
    if "timeout" in c:
        if c["timeout"] <= 0:
            raise r.fail("the timeout must be positive (seconds)", cm.key_lines["timeout"], f"{key}.timeout")
        spec.timeout = c["timeout"]
    spec.isolate = c.get("isolate", False)
    spec.refresh_outputs = c.get("refresh_outputs")
    if "retry_on_discard" in c:
        n = c["retry_on_discard"]
        if not 1 <= n <= MAX_RETRY_HALVINGS:
            raise r.fail(
                f"the number of halvings of a discarded step must be 1 to {MAX_RETRY_HALVINGS}, found {n}",
                cm.key_lines["retry_on_discard"],
                f"{key}.retry_on_discard",
            )
        spec.retry_on_discard = n


def _read_connections(r: _Reader, conn_list: LocatedList) -> list[ConnectionSpec]:
    """``connections:``: ``a.x -> b.y`` or ``{from: a.x, to: b.y}`` (with optional ``factor``, ``offset``,
    ``convert_units``: a linear transformation; or ``map``: a mapping transformation; see :class:`ConnectionSpec`)."""
    connections: list[ConnectionSpec] = []
    for i, item in enumerate(conn_list):
        line = conn_list.item_lines[i]
        key = f"connections[{i}]"
        transform: dict[str, Any] = {}
        if isinstance(item, str):
            m = _ARROW.match(item)
            if not m:
                raise r.fail(f"expected 'source.output -> target.input', found '{item}'", line, key)
            src_text, dst_text = m.group(1), m.group(2)
        elif isinstance(item, dict):
            r.expect_keys(item, CONNECTION_KEYS, key, ("from", "to"))
            src_text = r.typed(item, "from", "str", key)
            dst_text = r.typed(item, "to", "str", key)
            transform = {k: r.typed(item, k, CONNECTION_KEYS[k], key) for k in CONNECTION_KEYS if k in item}
            transform = {k: v for k, v in transform.items() if k not in ("from", "to")}
            if "map" in transform:
                transform["mapping"] = _read_value_map(r, transform.pop("map"), item.key_lines["map"], f"{key}.map")
        else:
            raise r.fail(f"expected 'a.x -> b.y' or {{from: a.x, to: b.y}}, found {_describe(item)}", line, key)
        src, dst = r.signal(src_text, line, key), r.signal(dst_text, line, key)
        connections.append(ConnectionSpec(src, dst, line, **transform))
    return connections


def _read_value_map(r: _Reader, table: list, line: int, key: str) -> tuple[tuple[Any, Any], ...]:
    """A connection's ``map: [[source value, target value], ...]``: Booleans to Booleans or integers to
    integers, each source value once."""
    pairs = tuple(tuple(pair) for pair in table if isinstance(pair, list) and len(pair) == 2)
    values = [v for pair in pairs for v in pair]
    if not pairs or len(pairs) != len(table) or not all(isinstance(v, int) for v in values):
        raise r.fail("a map is a list of [source value, target value] pairs of Booleans or of integers", line, key)
    if len({isinstance(v, bool) for v in values}) != 1:
        raise r.fail("a map takes Booleans to Booleans or integers to integers, not a mix", line, key)
    sources = [a for a, _ in pairs]
    if len(set(sources)) != len(sources):
        raise r.fail("a map lists a source value twice", line, key)
    return pairs


def _read_events(r: _Reader, ev_list: LocatedList, start: float, stop: float) -> list[EventSpec]:
    """``events:``: each a time and exactly one of ``set`` / ``bias``; sorted by time."""
    events: list[EventSpec] = []
    for i, item in enumerate(ev_list):
        line = ev_list.item_lines[i]
        key = f"events[{i}]"
        em = r.expect_map(item, key, line)
        r.expect_keys(em, EVENT_KEYS, key, ("time",))
        t = r.typed(em, "time", "number", key)
        actions = [a for a in ("set", "bias") if a in em]
        if len(actions) != 1:
            raise r.fail("an event has exactly one of 'set' or 'bias'", line, key)
        action = actions[0]
        body = r.expect_map(em[action], f"{key}.{action}", em.key_lines[action])
        if not body:
            raise r.fail("names no variable", em.key_lines[action], f"{key}.{action}")
        if t < start or t > stop:
            raise r.fail(f"time {t} is outside the experiment [{start}, {stop}]", em.key_lines["time"], f"{key}.time")
        vals: dict[SignalRef, Any] = {}
        vlines: dict[SignalRef, int] = {}
        for name_text, value in body.items():
            vline = body.key_lines[name_text]
            ref = r.signal(name_text, vline, f"{key}.{action}.{name_text}")
            value = _parse_value(value, r.file, vline, f"{key}.{action}.{name_text}")
            if action == "bias" and (isinstance(value, bool) or not isinstance(value, (int, float))):
                raise r.fail("a bias must be a number", vline, f"{key}.{action}.{name_text}")
            vals[ref] = value
            vlines[ref] = vline
        events.append(EventSpec(t, action, vals, line, vlines))
    events.sort(key=lambda ev: ev.time)
    return events


def _read_checks(r: _Reader, ck_list: LocatedList) -> list[CheckSpec]:
    """``checks:``: each names exactly one metric of :data:`biouuv.checks.METRICS` and the keys it requires."""
    from biouuv.checks import METRICS

    keys = {**CHECK_KEYS, **{name: metric.limit_kind for name, metric in METRICS.items()}}
    checks: list[CheckSpec] = []
    seen: dict[str, int] = {}
    for i, item in enumerate(ck_list):
        line = ck_list.item_lines[i]
        key = f"checks[{i}]"
        cm = r.expect_map(item, key, line)
        r.expect_keys(cm, keys, key, ("name", "signal"))
        c = {k: r.typed(cm, k, kind, key) for k, kind in keys.items() if k in cm}
        metrics = [k for k in METRICS if k in cm]
        if len(metrics) != 1:
            raise r.fail(
                f"a check names exactly one metric, found {metrics or 'none'}; metrics: {', '.join(METRICS)}",
                line,
                key,
            )
        metric = metrics[0]
        if c["name"] in seen:
            raise r.fail(f"duplicate check name '{c['name']}' (first at line {seen[c['name']]})", line, key)
        seen[c["name"]] = line
        r.signal(c["signal"], cm.key_lines["signal"], f"{key}.signal")
        ref = c.get("reference")
        if isinstance(ref, str):
            r.signal(ref, cm.key_lines["reference"], f"{key}.reference")
        elif ref is not None:
            ref = float(ref)
        for needed, why in METRICS[metric].requires.items():
            if needed not in cm:
                raise r.fail(f"'{metric}' needs a '{needed}'{why}", line, key)
        if "denominator" in c:
            r.signal(c["denominator"], cm.key_lines["denominator"], f"{key}.denominator")
        if "after" in c and "before" in c and c["before"] <= c["after"]:
            raise r.fail("'before' must be later than 'after'", cm.key_lines["before"], f"{key}.before")
        checks.append(
            CheckSpec(
                name=c["name"],
                signal=c["signal"],
                metric=metric,
                limit=c[metric],
                line=line,
                reference=ref,
                denominator=c.get("denominator"),
                after=c.get("after"),
                before=c.get("before"),
                tolerance=c.get("tolerance"),
                initial=c.get("initial"),
                required=c.get("required", True),
                description=c.get("description", ""),
            )
        )
    return checks


def _read_plots(r: _Reader, pl_list: LocatedList) -> list[PlotSpec]:
    """``plots:``: a title and the signals of each figure."""
    plots: list[PlotSpec] = []
    for i, item in enumerate(pl_list):
        line = pl_list.item_lines[i]
        key = f"plots[{i}]"
        pm = r.expect_map(item, key, line)
        r.expect_keys(pm, PLOT_KEYS, key, ("title", "signals"))
        p = {k: r.typed(pm, k, kind, key) for k, kind in PLOT_KEYS.items() if k in pm}
        if "file" in p and (problem := plot_file_problem(p["file"])) is not None:
            raise r.fail(problem, pm.key_lines["file"], f"{key}.file")
        sigs = p["signals"]
        for j, s in enumerate(sigs):
            r.signal(s, sigs.item_lines[j], f"{key}.signals[{j}]")
        if "x" in p:
            r.signal(p["x"], line, f"{key}.x")
        optional = {k: p[k] for k in ("ylabel", "file", "scale", "x", "xlabel") if k in p}
        plots.append(PlotSpec(p["title"], list(sigs), line, **optional))
    return plots


def apply_override(scenario: Scenario, text: str) -> None:
    """``INSTANCE.VAR=VALUE`` from the command line: a parameter or an input's start value (which of the two
    the binding decides from the FMU; its errors name ``--set``)."""
    if "=" not in text:
        raise ScenarioError(f"--set expects INSTANCE.VAR=VALUE, found '{text}'", "--set")
    target, value_text = text.split("=", 1)
    ref = parse_signal(target.strip(), Path("--set"), None, "")
    if ref.instance not in scenario.components:
        raise ScenarioError(
            f"unknown component '{ref.instance}'{did_you_mean(ref.instance, scenario.components)}", "--set"
        )
    try:
        value = parse_number(value_text.strip())  # the scenario loader's rules for numbers
    except NumberError as exc:
        raise ScenarioError(str(exc), "--set", None, target) from None
    if value is None:
        try:
            value = load_yaml(value_text, "--set")  # a list, {value, unit}, a boolean, a string
        except ScenarioError:
            value = value_text
    value = _parse_value(value, Path("--set"), None, target)
    scenario.components[ref.instance].overrides[ref.variable] = value


def is_multiple(value: float, base: float) -> bool:
    """``value`` is a whole multiple (≥ 1) of ``base``, to 1e-9 relative."""
    ratio = value / base
    if not math.isfinite(ratio) or ratio > 1e15:
        return False
    return ratio >= 1 - 1e-9 and abs(ratio - round(ratio)) < 1e-9 * max(1.0, ratio)
