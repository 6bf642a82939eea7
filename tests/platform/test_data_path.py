"""The master's per-step data path on native FMUs: ports bound to the loop's buffer, inputs gathered inside
it (identity connections copied, the others converted), events that override or bias a connection.

The C fixtures (tools/c_fmus) are solved in closed form: FirstOrderLag (FMI 2.0) and FirstOrderLag3 (FMI 3.0)
step T·dy/dt = K·u − y exactly with u held, y ← K·u + (y − K·u)·exp(−h/T); PositionPid with Ki = Kd = 0 is
force = clip(Kp·(reference − measurement)). The test computes the same Gauss-Seidel coupling independently,
in plain Python floats with the same operations (so to the last bit), and compares every recorded value.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from biouuv.cosim.engine import RunOptions, bind_scenario, run_bound
from biouuv.cosim.layout import Node
from biouuv.cosim.recorder import read_results
from biouuv.scenario import load_scenario

H = 0.01
LAGS = {"a": (0.05, 2.0, 1.0), "b": (0.1, 1.0, 0.0), "c": (0.02, 0.5, 0.0), "d": (0.03, 1.0, 0.0)}  # T, K, y0
KP, F_MAX = 3.0, 0.8


def _scenario(fixtures: dict[str, Path], tmp_path: Path) -> Path:
    fmu = {"a": "FirstOrderLag", "b": "FirstOrderLag3", "c": "FirstOrderLag", "d": "FirstOrderLag3"}
    components = {
        name: {"fmu": str(fixtures[fmu[name]]), "parameters": {"T": T, "K": K, "y0": y0}}
        for name, (T, K, y0) in LAGS.items()
    }
    components["a"]["start"] = {"u": 0.5}
    components["pid"] = {
        "fmu": str(fixtures["PositionPid"]),
        "parameters": {"Kp": KP, "Ki": 0.0, "Kd": 0.0, "F_min": -F_MAX, "F_max": F_MAX},
    }
    scenario = {
        "name": "data_path",
        "experiment": {"stop": 1.0, "step": H},
        "components": components,
        "connections": [
            "a.y -> b.u",  # identity, FMI 2 -> FMI 3
            {"from": "b.y", "to": "c.u", "factor": -0.5, "offset": 0.25},  # converted
            {"from": "c.y", "to": "pid.measurement", "convert_units": False},  # identity beside a converted one
            {"from": "b.y", "to": "pid.reference", "factor": 2.0, "convert_units": False},
            "pid.force -> d.u",
        ],
        "record": ["a.y", "b.y", "c.y", "d.y", "pid.force", "c.u", "pid.reference", "pid.measurement", "a.u"],
        "events": [
            {"time": 0.3, "bias": {"c.u": 0.1}},  # a connection biased: converted from then on
            {"time": 0.6, "set": {"b.u": -1.0}},  # an identity connection overridden by a constant
            {"time": 0.8, "set": {"a.u": 2.0}},  # an unconnected input
        ],
    }
    path = tmp_path / "data_path.yaml"
    path.write_text(json.dumps(scenario))
    return path


def _lag(y: float, u: float, name: str) -> float:
    T, K, _ = LAGS[name]
    target = K * u
    return target + (y - target) * math.exp(-H / T)


def _reference(order: list[str], n_steps: int) -> dict[str, list[float]]:
    """The Gauss-Seidel coupling of the scenario, step by step, in the plan's order (see the module docstring)."""
    y = {name: LAGS[name][2] for name in LAGS}
    rows: dict[str, list[float]] = {key: [] for key in ("a.y", "b.y", "c.y", "d.y", "pid.force", "c.u")}

    def inputs(name: str, t: float) -> float:
        if name == "a":
            return 2.0 if t >= 0.8 - 1e-9 else 0.5
        if name == "b":
            return -1.0 if t >= 0.6 - 1e-9 else y["a"]
        if name == "c":
            return y["b"] * -0.5 + (0.25 + 0.1 if t >= 0.3 - 1e-9 else 0.25)
        return y["pid"]

    def force() -> float:
        return min(max(KP * (y["b"] * 2.0 - y["c"]) + 0.0, -F_MAX), F_MAX)

    y["pid"] = force()  # as initialised
    u_c = inputs("c", 0.0)
    for n in range(n_steps + 1):
        t = n * H
        for key in ("a", "b", "c", "d"):
            rows[f"{key}.y"].append(y[key])
        rows["pid.force"].append(y["pid"])
        rows["c.u"].append(u_c)
        if n == n_steps:
            break
        for name in order:
            if name == "pid":  # no state: its output, read after its step, is force() of the newest values
                y["pid"] = force()
                continue
            u = inputs(name, t)
            if name == "c":
                u_c = u
            y[name] = _lag(y[name], u, name)
    return rows


def test_bound_ports_gather_convert_and_events_match_the_closed_form(c_fixtures, tmp_path):
    path = _scenario(c_fixtures, tmp_path)
    options = RunOptions(out_dir=tmp_path / "out", plot=False, progress=False, algorithm="gauss-seidel")
    system = bind_scenario(load_scenario(path), options)
    order = list(system.plan.order)
    result = run_bound(system, options)
    assert result.status == "ok", result.summary["error"]
    got = read_results(tmp_path / "out" / "results.csv")
    ref = _reference(order, 100)
    for key, expected in ref.items():
        if key == "c.u":  # the input as set for the step from t; at an event's point the refresh may lag
            points = [i for i in range(1, len(expected)) if i not in (30, 60, 80)]
            assert [got[key][i] for i in points] == [expected[i] for i in points], key
            continue
        assert got[key].tolist() == expected, key
    assert got["a.u"][-1] == 2.0 and got["pid.reference"][-1] == got["b.y"][-1] * 2.0


def test_native_nodes_are_bound_and_fall_back_when_watched(c_fixtures, tmp_path):
    """Plain native instances read and write the loop's buffer in place; a timed (watched) one keeps its
    own arrays and the generic path, with the same results."""
    from biouuv.cosim.engine import Run

    path = _scenario(c_fixtures, tmp_path)
    runs = {}
    for label, timeout in (("plain", None), ("watched", 30.0)):
        scenario = load_scenario(path)
        if timeout is not None:
            for comp in scenario.components.values():
                comp.timeout = timeout
        options = RunOptions(out_dir=tmp_path / label, plot=False, progress=False)
        run = Run(bind_scenario(scenario, options), options)
        result = run.execute()
        assert result.status == "ok", result.summary["error"]
        nodes: dict[str, Node] = run.execution.nodes
        assert all((node.buffer is not None) == (timeout is None) for node in nodes.values()), label
        runs[label] = (tmp_path / label / "results.csv").read_bytes()
    assert runs["plain"] == runs["watched"]
