"""Scenario files (YAML): schema, loader and error messages with file, line and key path.

A scenario names its components (an FMU name from ``fmus/`` or a path to any ``.fmu``), their parameters,
the connections, the experiment, timed events, what to record, checks (pass/fail assertions on recorded
signals) and optional plots. The format is documented in the README; :data:`TOP_LEVEL_KEYS` and the
``_KEYS`` tables below are its schema.

This module checks everything that can be checked without opening an FMU (syntax, keys, types, values,
references between sections). What needs the FMUs' model descriptions (unknown variables, units,
causality) is checked by :mod:`biouuv.cosim.engine`, which reports through the same
:class:`ScenarioError` with the line of the offending entry.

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

ALGORITHMS = ("gauss-seidel", "jacobi")
MAX_STEPS = 1e10  # base steps in one run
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
    "description": "str",
}
MAX_RETRY_HALVINGS = 30
CONNECTION_KEYS = {"from": "str", "to": "str"}
EVENT_KEYS = {"time": "number", "set": "map", "bias": "map", "description": "str"}
#: Check metrics: key → what it limits. Exactly one per check.
CHECK_METRICS = {
    "max_abs_error": "max |signal − reference| ≤ limit",
    "mean_abs_error": "mean |signal − reference| ≤ limit",
    "rms_error": "root-mean-square of (signal − reference) ≤ limit",
    "max_abs": "max |signal| ≤ limit",
    "mean_abs": "mean |signal| ≤ limit",
    "final": "|signal(end) − final| ≤ tolerance",
    "min": "min(signal) ≥ limit",
    "max": "max(signal) ≤ limit",
    "mean_between": "lo ≤ mean(signal) ≤ hi",
    "ratio_between": "lo ≤ mean(signal) / mean(denominator) ≤ hi",
    "overshoot": "step response overshoot past `reference`, relative to the step size, ≤ limit",
    "settling_time": "time after which |signal − reference| stays within `tolerance` ≤ limit",
}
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
    **{k: ("pair" if k.endswith("_between") else "number") for k in CHECK_METRICS},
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


# YAML 1.1 (PyYAML) reads 1e-9 as a string; accept YAML 1.2 floats (no dot needed before the exponent).
_LineLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)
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
    step: float | None = None
    timeout: float | None = None  # seconds per FMI call
    isolate: bool = False  # run in a worker process
    retry_on_discard: int | None = None  # halvings of a discarded step
    description: str = ""
    key_lines: dict[str, int] = field(default_factory=dict)


@dataclass
class ConnectionSpec:
    source: SignalRef
    target: SignalRef
    line: int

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

    def fail(self, message: str, line: int | None, key: str) -> ScenarioError:
        return ScenarioError(message, self.file, line, key)

    def expect_map(self, value: Any, key: str, line: int | None) -> Located:
        if not isinstance(value, dict):
            raise self.fail(f"expected a mapping (key: value), found {_describe(value)}", line, key)
        return value  # type: ignore[return-value]

    def expect_list(self, value: Any, key: str, line: int | None) -> LocatedList:
        if not isinstance(value, list):
            raise self.fail(f"expected a list, found {_describe(value)}", line, key)
        return value  # type: ignore[return-value]

    def check_keys(self, mapping: Located, allowed: dict[str, str], key: str, required: tuple[str, ...] = ()) -> None:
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
        if kind == "number":
            if not math.isfinite(value):
                raise self.fail(f"expected a finite number, found {value}", line, path)
            return float(value)
        if kind == "pair":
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
            if not math.isfinite(item):
                raise ScenarioError(f"expected a finite number for 'value', found {item}", file, line, key)
        if not isinstance(unit, str) or not unit.strip():
            raise ScenarioError(f"expected a unit name for 'unit', found {_describe(unit)}", file, line, key)
        return {"value": list(number) if isinstance(number, list) else number, "unit": unit}
    if isinstance(value, list):
        if not value:
            raise ScenarioError("an empty list sets nothing (a list sets the elements of a vector)", file, line, key)
        for item in value:
            if not isinstance(item, (int, float, bool, str)):
                raise ScenarioError(f"list items must be scalars, found {_describe(item)}", file, line, key)
            if isinstance(item, float) and not math.isfinite(item):
                raise ScenarioError(f"expected finite numbers, found {item}", file, line, key)
        return list(value)
    if value is None or not isinstance(value, (int, float, bool, str)):
        raise ScenarioError(f"expected a number, boolean or string, found {_describe(value)}", file, line, key)
    if isinstance(value, float) and not math.isfinite(value):
        raise ScenarioError(f"expected a finite number, found {value}", file, line, key)
    return value


def load_scenario(path: Path | str, overrides: list[str] | None = None) -> Scenario:
    """Read and validate a scenario file; ``overrides`` are ``INSTANCE.VAR=VALUE`` strings (``--set``)."""
    path = Path(path)
    try:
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
    r.check_keys(top, TOP_LEVEL_KEYS, "", REQUIRED_TOP_LEVEL)
    values = {k: r.typed(top, k, kind, "") for k, kind in TOP_LEVEL_KEYS.items() if k in top}
    name = values["name"]
    if not name.strip():
        raise r.fail("must not be empty", top.key_lines["name"], "name")
    if not re.match(r"^[A-Za-z0-9_.\-]+$", name):
        raise r.fail(f"'{name}' may contain only letters, digits, '_', '-' and '.'", top.key_lines["name"], "name")

    # experiment
    exp: Located = top["experiment"]
    r.check_keys(exp, EXPERIMENT_KEYS, "experiment", ("stop", "step"))
    e = {k: r.typed(exp, k, kind, "experiment") for k, kind in EXPERIMENT_KEYS.items() if k in exp}
    start = e.get("start", 0.0)
    stop, step = e["stop"], e["step"]
    if step <= 0:
        raise r.fail(f"the step must be positive, found {step}", exp.key_lines["step"], "experiment.step")
    if stop <= start:
        raise r.fail(f"stop ({stop}) must be after start ({start})", exp.key_lines["stop"], "experiment.stop")
    n_steps = (stop - start) / step
    if not math.isfinite(n_steps) or n_steps > MAX_STEPS:
        raise r.fail(
            f"{n_steps:.3g} steps of {step:g} s from {start:g} to {stop:g} s is more than the {MAX_STEPS:.0e} a run "
            "may take",
            exp.key_lines["step"],
            "experiment.step",
        )
    if round(n_steps) < 1:
        raise r.fail(
            f"the step {step:g} s is longer than the experiment ({start:g} to {stop:g} s)",
            exp.key_lines["step"],
            "experiment.step",
        )
    algorithm = e.get("algorithm", "gauss-seidel")
    if algorithm not in ALGORITHMS:
        raise r.fail(
            f"unknown algorithm '{algorithm}'{did_you_mean(algorithm, ALGORITHMS)}; use one of {ALGORITHMS}",
            exp.key_lines["algorithm"],
            "experiment.algorithm",
        )
    record_interval = e.get("record_interval")
    if record_interval is not None and not _is_multiple(record_interval, step):
        raise r.fail(
            f"{record_interval} is not a whole multiple of the step {step}",
            exp.key_lines["record_interval"],
            "experiment.record_interval",
        )
    tolerance = e.get("tolerance", 1e-10)
    max_iterations = e.get("max_iterations", 50)
    if tolerance <= 0:
        raise r.fail("must be positive", exp.key_lines["tolerance"], "experiment.tolerance")
    if max_iterations < 1:
        raise r.fail("must be at least 1", exp.key_lines["max_iterations"], "experiment.max_iterations")

    # components
    comps_map: Located = top["components"]
    if not comps_map:
        raise r.fail("a scenario needs at least one component", top.key_lines["components"], "components")
    components: dict[str, ComponentSpec] = {}
    for inst, body in comps_map.items():
        key = f"components.{inst}"
        line = comps_map.key_lines[inst]
        if not _INSTANCE_NAME.match(inst):
            raise r.fail("instance names are identifiers (letters, digits, '_', not starting with a digit)", line, key)
        cm = r.expect_map(body, key, line)
        r.check_keys(cm, COMPONENT_KEYS, key, ("fmu",))
        c = {k: r.typed(cm, k, kind, key) for k, kind in COMPONENT_KEYS.items() if k in cm}
        spec = ComponentSpec(inst, c["fmu"], line, description=c.get("description", ""), key_lines=dict(cm.key_lines))
        if not c["fmu"].strip():
            raise r.fail("names no FMU (a name in fmus/ or a path to a .fmu file)", cm.key_lines["fmu"], f"{key}.fmu")
        for section in ("parameters", "start"):
            if section in cm:
                target = getattr(spec, section)
                lines = getattr(spec, f"{'parameter' if section == 'parameters' else 'start'}_lines")
                sub = cm[section]
                for var, value in sub.items():
                    vline = sub.key_lines[var]
                    target[var] = _parse_value(value, path, vline, f"{key}.{section}.{var}")
                    lines[var] = vline
        if "step" in c:
            if c["step"] <= 0 or not _is_multiple(c["step"], step):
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
        if "retry_on_discard" in c:
            n = c["retry_on_discard"]
            if not 1 <= n <= MAX_RETRY_HALVINGS:
                raise r.fail(
                    f"the number of halvings of a discarded step must be 1 to {MAX_RETRY_HALVINGS}, found {n}",
                    cm.key_lines["retry_on_discard"],
                    f"{key}.retry_on_discard",
                )
            spec.retry_on_discard = n
        components[inst] = spec

    def signal(text: Any, line: int | None, key: str, must_exist: bool = True) -> SignalRef:
        ref = parse_signal(text, path, line, key)
        if must_exist and ref.instance not in components:
            raise ScenarioError(
                f"unknown component '{ref.instance}' in '{text}'{did_you_mean(ref.instance, components)}",
                path,
                line,
                key,
            )
        return ref

    # connections
    connections: list[ConnectionSpec] = []
    conn_list = top.get("connections", LocatedList())
    for i, item in enumerate(conn_list):
        line = conn_list.item_lines[i]
        key = f"connections[{i}]"
        if isinstance(item, str):
            m = _ARROW.match(item)
            if not m:
                raise r.fail(f"expected 'source.output -> target.input', found '{item}'", line, key)
            src_text, dst_text = m.group(1), m.group(2)
        elif isinstance(item, dict):
            r.check_keys(item, CONNECTION_KEYS, key, ("from", "to"))
            src_text = r.typed(item, "from", "str", key)
            dst_text = r.typed(item, "to", "str", key)
        else:
            raise r.fail(f"expected 'a.x -> b.y' or {{from: a.x, to: b.y}}, found {_describe(item)}", line, key)
        connections.append(ConnectionSpec(signal(src_text, line, key), signal(dst_text, line, key), line))

    # record
    record: list[str] | None = None
    record_line = top.key_lines.get("record", 0)
    if "record" in top:
        rec = top["record"]
        record = []
        for i, item in enumerate(rec):
            signal(item, rec.item_lines[i], f"record[{i}]")
            record.append(item)

    # events
    events: list[EventSpec] = []
    ev_list = top.get("events", LocatedList())
    for i, item in enumerate(ev_list):
        line = ev_list.item_lines[i]
        key = f"events[{i}]"
        em = r.expect_map(item, key, line)
        r.check_keys(em, EVENT_KEYS, key, ("time",))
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
            ref = signal(name_text, vline, f"{key}.{action}.{name_text}")
            value = _parse_value(value, path, vline, f"{key}.{action}.{name_text}")
            if action == "bias" and (isinstance(value, bool) or not isinstance(value, (int, float))):
                raise r.fail("a bias must be a number", vline, f"{key}.{action}.{name_text}")
            vals[ref] = value
            vlines[ref] = vline
        events.append(EventSpec(t, action, vals, line, vlines))
    events.sort(key=lambda ev: ev.time)

    # checks
    checks: list[CheckSpec] = []
    seen_checks: dict[str, int] = {}
    ck_list = top.get("checks", LocatedList())
    for i, item in enumerate(ck_list):
        line = ck_list.item_lines[i]
        key = f"checks[{i}]"
        cm = r.expect_map(item, key, line)
        r.check_keys(cm, CHECK_KEYS, key, ("name", "signal"))
        c = {k: r.typed(cm, k, kind, key) for k, kind in CHECK_KEYS.items() if k in cm}
        metrics = [k for k in CHECK_METRICS if k in cm]
        if len(metrics) != 1:
            raise r.fail(
                f"a check names exactly one metric, found {metrics or 'none'}; metrics: {', '.join(CHECK_METRICS)}",
                line,
                key,
            )
        metric = metrics[0]
        if c["name"] in seen_checks:
            raise r.fail(f"duplicate check name '{c['name']}' (first at line {seen_checks[c['name']]})", line, key)
        seen_checks[c["name"]] = line
        signal(c["signal"], cm.key_lines["signal"], f"{key}.signal")
        ref = c.get("reference")
        if isinstance(ref, str):
            signal(ref, cm.key_lines["reference"], f"{key}.reference")
        elif ref is not None:
            ref = float(ref)
        if metric in ("overshoot", "settling_time") and ref is None:
            raise r.fail(f"'{metric}' needs a 'reference' (the step's target)", line, key)
        if metric == "settling_time" and "tolerance" not in cm:
            raise r.fail("'settling_time' needs a 'tolerance' (the settling band)", line, key)
        if metric == "final" and "tolerance" not in cm:
            raise r.fail("'final' needs a 'tolerance'", line, key)
        if metric == "ratio_between":
            if "denominator" not in cm:
                raise r.fail("'ratio_between' needs a 'denominator' signal", line, key)
            signal(c["denominator"], cm.key_lines["denominator"], f"{key}.denominator")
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

    # plots
    plots: list[PlotSpec] = []
    pl_list = top.get("plots", LocatedList())
    for i, item in enumerate(pl_list):
        line = pl_list.item_lines[i]
        key = f"plots[{i}]"
        pm = r.expect_map(item, key, line)
        r.check_keys(pm, PLOT_KEYS, key, ("title", "signals"))
        p = {k: r.typed(pm, k, kind, key) for k, kind in PLOT_KEYS.items() if k in pm}
        sigs = p["signals"]
        for j, s in enumerate(sigs):
            signal(s, sigs.item_lines[j], f"{key}.signals[{j}]")
        if "x" in p:
            signal(p["x"], line, f"{key}.x")
        optional = {k: p[k] for k in ("ylabel", "file", "scale", "x", "xlabel") if k in p}
        plots.append(PlotSpec(p["title"], list(sigs), line, **optional))

    scenario = Scenario(
        path=path,
        name=name,
        description=values.get("description", ""),
        start=start,
        stop=stop,
        step=step,
        algorithm=algorithm,
        tolerance=tolerance,
        max_iterations=max_iterations,
        record_interval=record_interval,
        components=components,
        connections=connections,
        record=record,
        record_line=record_line,
        events=events,
        checks=checks,
        plots=plots,
        sha256=hashlib.sha256(raw_bytes).hexdigest(),
        lines={"experiment": top.key_lines["experiment"], "components": top.key_lines["components"]},
    )
    for text in overrides or []:
        apply_override(scenario, text)
    return scenario


def apply_override(scenario: Scenario, text: str) -> None:
    """``INSTANCE.VAR=VALUE`` from the command line: a parameter (or input start value) override."""
    if "=" not in text:
        raise ScenarioError(f"--set expects INSTANCE.VAR=VALUE, found '{text}'", "--set")
    target, value_text = text.split("=", 1)
    ref = parse_signal(target.strip(), Path("--set"), None, "")
    if ref.instance not in scenario.components:
        raise ScenarioError(
            f"unknown component '{ref.instance}'{did_you_mean(ref.instance, scenario.components)}", "--set"
        )
    try:
        value = yaml.safe_load(value_text)
    except yaml.YAMLError:
        value = value_text
    value = _parse_value(value, Path("--set"), None, target)
    comp = scenario.components[ref.instance]
    if ref.variable in comp.start:
        comp.start[ref.variable] = value
    else:
        comp.parameters[ref.variable] = value
        comp.parameter_lines.setdefault(ref.variable, 0)


def _is_multiple(value: float, base: float) -> bool:
    ratio = value / base
    if not math.isfinite(ratio) or ratio > 1e15:
        return False
    return ratio >= 1 - 1e-9 and abs(ratio - round(ratio)) < 1e-9 * max(1.0, ratio)
