"""Property-based tests: mutated scenarios never crash the master.

Starting from a valid scenario, hypothesis deletes and renames keys, replaces values by values of other
types (and by random numbers of any size, NaN, infinities), truncates the text and inserts garbage. Whatever
comes out, ``biouuv run`` must end with an error message or a result — never a traceback or an internal
error (exit 4): exit 2 for anything found before stepping, 0/1 for a run that went through. A mutation can
make a valid but unstable model (m = 1e-300); such a run may fail while stepping, which must then be exit 3
with the failure recorded in summary.json. Runs longer than a few thousand steps are only prepared
(``--plan``); a scenario with a ``timeout`` runs in a subprocess (an in-process timeout ends the process).

A mutation whose last change can only be caught at load time must give exit 2 exactly: a value replaced by
one of another type where the schema takes one type, a number no float holds (NaN, ±Inf, an integer beyond
±1.8e308), a key renamed to an unknown one in a map whose keys the schema lists.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import tempfile
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from reliability_support import cli

from biouuv.cli import main
from biouuv.scenario import ScenarioError, load_scenario

BASE = """\
name: fuzz
experiment: {start: 0.0, stop: 0.05, step: 0.01, algorithm: gauss-seidel}
components:
  plant: {fmu: MassSpringDamper, parameters: {m: 1.0, k: 4.0, x0: 0.1}}
  ctrl:  {fmu: PidController, parameters: {kp: 20.0}, step: 0.02, start: {setpoint: 0.0}}
connections:
  - plant.x -> ctrl.y
  - {from: ctrl.u, to: plant.F}
record: [plant.x, ctrl.u]
events:
  - {time: 0.02, set: {ctrl.setpoint: 0.1}}
  - {time: 0.03, bias: {plant.F: 1.0}}
checks:
  - {name: small, signal: plant.x, max_abs: 1.0}
  - {name: tracks, signal: plant.x, reference: 0.1, after: 0.03, max_abs_error: 1.0}
plots:
  - {title: Position, signals: [plant.x]}
"""
BASE_DATA = yaml.safe_load(BASE)
MAX_RUN_STEPS = 3000
SETTINGS = settings(
    max_examples=60,
    deadline=None,
    derandomize=True,  # the same examples on every run: a failure is reproducible, the duration bounded
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    st.sampled_from([10**400, -(10**400), 2**31, 2**32 + 1, -(2**31) - 1, 2**63, 10**20]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1e-300, 1e300, 0.0, -0.0, 1e-9]),
    st.text(max_size=12),
    st.sampled_from(["plant.x", "ctrl.u", "plant", "MassSpringDamper", "jacobi", "x -> y", "[*]", "a.b.c"]),
    st.sampled_from(["a\x00b", "x" * 300, "../../x.fmu", "/dev/null", "/", ".", "plant.q[*]", "~/x.fmu", "ümlaut"]),
    st.sampled_from(["1:30", "1e-3", "..", "../../victim.pdf", "noext", "x\ny"]),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=3), st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=6,
)


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path to a node of the parsed scenario (keys and list indices)."""
    found = [prefix] if prefix else []
    if isinstance(node, dict):
        for key, child in node.items():
            found += _paths(child, (*prefix, key))
    elif isinstance(node, list):
        for i, child in enumerate(node):
            found += _paths(child, (*prefix, i))
    return found


def _parent(data: Any, path: tuple) -> Any:
    for part in path[:-1]:
        data = data[part]
    return data


#: maps whose keys the schema lists (an unknown key there is refused at load time), by their path's shape
_SCHEMA_MAPS = ((), ("experiment",), ("components", None), ("checks", None), ("events", None), ("plots", None))
#: values the schema takes in more than one type (a number or a signal; 'a.x -> b.y' or {from, to})
_EITHER_TYPE = ("reference",)


def _kind(value: Any) -> str:
    if value is None or isinstance(value, bool):
        return repr(value) if value is None else "bool"
    if isinstance(value, (int, float)):
        return "number"
    return type(value).__name__


def _unholdable(value: Any) -> bool:
    """``value`` holds a number no float can (NaN, ±Inf, an integer beyond ±1.8e308)."""
    if isinstance(value, bool):
        return False
    if isinstance(value, float):
        return not math.isfinite(value)
    if isinstance(value, int):
        return abs(value) > 1.8e308
    if isinstance(value, list):
        return any(_unholdable(v) for v in value)
    if isinstance(value, dict):
        return any(_unholdable(v) for v in value.values())
    return False


def _in_schema_map(path: tuple) -> bool:
    parent = path[:-1]
    return any(
        len(parent) == len(shape) and all(s is None or s == p for s, p in zip(shape, parent, strict=True))
        for shape in _SCHEMA_MAPS
    )


@st.composite
def structural_mutation(draw) -> tuple[str, bool]:
    """Delete a key or item, rename a key, or replace a value (1–3 times), then write the YAML back; also
    whether the last change must be refused at load time (see the module docstring)."""
    data = copy.deepcopy(BASE_DATA)
    refuse = False
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(data)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, last = _parent(data, path), path[-1]
        op = draw(st.sampled_from(["delete", "rename", "replace", "replace"]))
        refuse = False
        if op == "delete":
            del parent[last]
        elif op == "rename" and isinstance(parent, dict):
            new = draw(
                st.one_of(
                    st.text(min_size=1, max_size=10),
                    st.just(str(last)[:-1] or "x"),
                    st.just(f"{last}s"),
                    st.just("timeout"),
                )
            )
            refuse = new == f"{last}s" and new not in parent and _in_schema_map(path)
            parent[new] = parent.pop(last)
        else:
            old = parent[last]
            parent[last] = value = draw(values)
            either = last in _EITHER_TYPE or (len(path) == 2 and path[0] == "connections")
            refuse = _unholdable(value) or (_kind(value) != _kind(old) and not either)
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True), refuse


@st.composite
def text_mutation(draw) -> str:
    """Truncate the text, insert garbage, delete a slice or duplicate a line."""
    text = BASE
    op = draw(st.sampled_from(["truncate", "insert", "delete", "duplicate"]))
    at = draw(st.integers(0, len(text)))
    if op == "truncate":
        return text[:at]
    if op == "insert":
        garbage = draw(
            st.one_of(st.text(max_size=20), st.sampled_from(["{", "]", ": :", "\t", "- ", "&a *a", "!!", "%"]))
        )
        return text[:at] + garbage + text[at:]
    if op == "delete":
        return text[:at] + text[at + draw(st.integers(1, 40)) :]
    lines = text.splitlines(keepends=True)
    i = draw(st.integers(0, len(lines) - 1))
    return "".join(lines[: i + 1] + lines[i:])


def _check(text: str, must_refuse: bool = False) -> None:
    """Run the mutated scenario as the CLI does; assert a clean outcome (exit 2 when ``must_refuse``)."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fuzz.yaml"
        path.write_text(text, encoding="utf-8")
        out = Path(tmp) / "out"
        args = ["run", str(path), "--out", str(out), "--no-plot", "--no-build", "--no-progress"]
        full_run = True
        try:
            sc = load_scenario(path)
            full_run = (sc.stop - sc.start) / sc.step <= MAX_RUN_STEPS and not any(
                c.isolate for c in sc.components.values()
            )
        except ScenarioError:
            pass
        if not full_run:
            args.append("--plan")
        if "timeout" in text:  # an in-process timeout ends its process (by design): not this one
            result = cli(*args, timeout=120)
            code, message = result.returncode, result.stderr
        else:
            err = io.StringIO()
            with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
                code = main(args)
            message = err.getvalue()
        assert "Traceback" not in message and "internal error" not in message, (text, message)
        assert code in (0, 1, 2, 3), (code, text, message)
        if must_refuse:
            assert code == 2, ("a load-time problem was not refused", code, text, message)
        if code == 2:
            assert message.startswith("error: "), (text, message)
            assert not (out / "results.csv").exists()
        if code == 3:  # stepping failed (e.g. a mutation made the model blow up): recorded, not a crash
            summary = json.loads((out / "summary.json").read_text())
            assert summary["failure"] is not None and summary["status"] == "error", summary
            assert summary["failure"]["status"] in ("nonfinite", "loop", "discard", "error", "timeout"), summary
        if code in (0, 1) and full_run:  # the verdict on disk matches the exit code
            summary = json.loads((out / "summary.json").read_text())
            assert summary["status"] == ("ok" if code == 0 else "check_failed"), summary


def test_the_base_scenario_is_valid(fmu_dir):
    sc = load_scenario_text(BASE)
    assert math.isclose(sc.stop, 0.05)


def load_scenario_text(text: str):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "base.yaml"
        path.write_text(text)
        return load_scenario(path)


@SETTINGS
@given(mutation=structural_mutation())
def test_structural_mutations_never_crash(fmu_dir, mutation):
    _check(*mutation)


@SETTINGS
@given(text=text_mutation())
def test_text_mutations_never_crash(fmu_dir, text):
    _check(text)


@settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(key=st.sampled_from(["m", "k", "x0", "kp"]), value=st.floats(allow_nan=False, allow_infinity=False))
def test_random_parameter_values_run_or_fail_cleanly(fmu_dir, key, value):
    data = copy.deepcopy(BASE_DATA)
    target = "ctrl" if key == "kp" else "plant"
    data["components"][target]["parameters"][key] = value
    _check(yaml.safe_dump(data, sort_keys=False))


@settings(max_examples=30, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(
    place=st.sampled_from([("experiment", "stop"), ("experiment", "step"), ("components", "plant", "parameters", "m")]),
    value=st.one_of(
        st.integers(min_value=10**309), st.integers(max_value=-(10**309)), st.sampled_from([math.nan, math.inf])
    ),
)
def test_numbers_no_float_holds_are_refused_at_load(fmu_dir, place, value):
    """An out-of-range number anywhere is a load-time error: exit 2 exactly (was OverflowError, exit 4)."""
    data = copy.deepcopy(BASE_DATA)
    _parent(data, place)[place[-1]] = value
    _check(yaml.safe_dump(data, sort_keys=False), must_refuse=True)
