"""Property-based tests: mutated scenarios never crash the master.

Starting from a valid scenario, hypothesis deletes and renames keys, replaces values by values of other
types (and by random numbers, NaN, infinities), truncates the text and inserts garbage. Whatever comes
out, ``biouuv run`` must end with an error message or a result — never a traceback or an internal error:
exit 2 for anything found before stepping, 0/1 for a run that went through. A mutation can make a valid
but unstable model (m = 1e-300); such a run may fail while stepping, which must then be exit 3 with the
failure recorded in summary.json. Runs longer than a few thousand steps are only prepared (``--plan``).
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
    st.integers(min_value=-(10**20), max_value=10**20),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1e-300, 1e300, 0.0, -0.0, 1e-9]),
    st.text(max_size=12),
    st.sampled_from(["plant.x", "ctrl.u", "plant", "MassSpringDamper", "jacobi", "x -> y", "[*]", "a.b.c"]),
    st.sampled_from(["a\x00b", "x" * 300, "../../x.fmu", "/dev/null", "/", ".", "plant.q[*]", "~/x.fmu", "ümlaut"]),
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


@st.composite
def structural_mutation(draw) -> str:
    """Delete a key or item, rename a key, or replace a value (1–3 times), then write the YAML back."""
    data = copy.deepcopy(BASE_DATA)
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(data)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent, last = _parent(data, path), path[-1]
        op = draw(st.sampled_from(["delete", "rename", "replace", "replace"]))
        if op == "delete":
            del parent[last]
        elif op == "rename" and isinstance(parent, dict):
            new = draw(st.one_of(st.text(min_size=1, max_size=10), st.just(str(last)[:-1] or "x"), st.just(f"{last}s")))
            parent[new] = parent.pop(last)
        else:
            parent[last] = draw(values)
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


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


def _check(text: str) -> None:
    """Run the mutated scenario as the CLI does; assert a clean outcome."""
    if "timeout" in text:  # an in-process timeout ends the process (by design): not in this process
        return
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
        err = io.StringIO()
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            code = main(args)
        message = err.getvalue()
        assert "Traceback" not in message and "internal error" not in message, (text, message)
        assert code in (0, 1, 2, 3), (code, text, message)
        if code == 2:
            assert message.startswith("error: "), (text, message)
        if code == 3:  # stepping failed (e.g. a mutation made the model blow up): recorded, not a crash
            summary = json.loads((out / "summary.json").read_text())
            assert summary["failure"] is not None and summary["status"] == "error", summary
            assert summary["failure"]["status"] in ("nonfinite", "loop", "discard", "error"), summary["failure"]


def test_the_base_scenario_is_valid(fmu_dir):
    sc = load_scenario_text(BASE)
    assert math.isclose(sc.stop, 0.05)


def load_scenario_text(text: str):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "base.yaml"
        path.write_text(text)
        return load_scenario(path)


@SETTINGS
@given(text=structural_mutation())
def test_structural_mutations_never_crash(fmu_dir, text):
    _check(text)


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
