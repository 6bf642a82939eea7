"""FMUs nobody here wrote (../shared/thirdparty: the Modelica Association's Reference FMUs for FMI 2 and 3,
OpenModelica exports) run by our master: alone (``biouuv run X.fmu``) against ``fmpy.simulate_fmu`` of the
same FMU at the same step and stop (the independent reference), every FMI type set, connected, recorded and
changed by events (``Feedthrough`` passes each input straight to its output, so the output must equal what
was set), termination requests (``Stair``), and the FMUs we refuse, with the reason."""

from __future__ import annotations

import csv
import json
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest

from biouuv.cli import main
from biouuv.cosim.recorder import read_results

pytestmark = pytest.mark.thirdparty

#: FMU (under ../shared/thirdparty) → (step, stop) for the comparison with fmpy. The stop is a whole number
#: of steps from the start (Roberts starts at 1e-5 s; fmpy shortens its last step to land on the stop, we do
#: not), and Roberts' step is a binary fraction: fmpy hands the FMU the step t_{n+1} − t_n, we hand it h, and
#: those differ in the last bit otherwise, which this stiff DAE's fixed-step integrator turns into 1e-6.
ALONE = {
    "reference-fmus-fmi2/BouncingBall": (0.01, 3.0),
    "reference-fmus-fmi2/Dahlquist": (0.1, 10.0),
    "reference-fmus-fmi2/Feedthrough": (0.1, 2.0),
    "reference-fmus-fmi2/Resource": (0.1, 1.0),
    "reference-fmus-fmi2/Stair": (0.2, 10.0),
    "reference-fmus-fmi2/VanDerPol": (0.01, 20.0),
    "reference-fmus-fmi3/BouncingBall": (0.01, 3.0),
    "reference-fmus-fmi3/Dahlquist": (0.1, 10.0),
    "reference-fmus-fmi3/Feedthrough": (0.1, 2.0),
    "reference-fmus-fmi3/Stair": (0.2, 10.0),
    "reference-fmus-fmi3/VanDerPol": (0.01, 20.0),
    "reference-fmus-fmi3/Roberts": (0.125, 10.00001),
    "openmodelica/Modelica.Blocks.Continuous.Integrator": (0.002, 1.0),
    "openmodelica/Modelica.Blocks.Math.Gain": (0.002, 1.0),
    "openmodelica/Modelica.Blocks.Nonlinear.Limiter": (0.002, 1.0),
    "openmodelica/Modelica.Blocks.Sources.Sine": (0.002, 1.0),
}


def _run(capsys, *args: str) -> tuple[int, str, str]:
    code = main(["run", *args, "--no-plot", "--no-progress"])
    out, err = capsys.readouterr()
    return code, out, err


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.parametrize("key", sorted(ALONE))
def test_alone_gives_what_fmpy_gives(thirdparty, tmp_path, capsys, key):
    """Every FMU with a linux64 co-simulation binary: the same times and, for every output fmpy records,
    the same values to 1e-9 relative (measured: 0 for all but Sine, 3.5e-15)."""
    path = thirdparty / f"{key}.fmu"
    step, stop = ALONE[key]
    code, _, err = _run(capsys, str(path), "--step", str(step), "--stop-time", str(stop), "--out", str(tmp_path))
    assert code == 0, err
    ours = read_results(tmp_path / "results.csv")
    theirs = fmpy.simulate_fmu(str(path), stop_time=stop, output_interval=step, fmi_type="CoSimulation")
    np.testing.assert_allclose(ours["time"], theirs["time"], rtol=1e-12, atol=0)
    assert theirs.dtype.names[1:], key
    for name in theirs.dtype.names[1:]:
        (column,) = [c for c in ours if c.split(".", 1)[-1] == name]
        if theirs[name].dtype.kind in "USO":
            assert [str(v) for v in ours[column]] == [str(v) for v in theirs[name]], name
        else:
            np.testing.assert_allclose(ours[column], theirs[name].astype(float), rtol=1e-9, atol=0, err_msg=name)


@pytest.mark.parametrize(
    ("key", "reason"),
    [
        ("reference-fmus-fmi3/StateSpace", "array variables (A, B, C, D, x0, u"),
        ("reference-fmus-fmi3/Clocks", "only scheduled execution is declared"),
    ],
)
def test_unsupported_fmus_refused_with_the_reason(thirdparty, tmp_path, capsys, key, reason):
    code, _, err = _run(capsys, str(thirdparty / f"{key}.fmu"), "--out", str(tmp_path))
    assert code == 2
    assert reason in err, err
    assert not (tmp_path / "results.csv").exists()


def test_fmu_without_a_binary_for_this_platform_refused(thirdparty, tmp_path, capsys):
    """A copy of BouncingBall without its linux64 folder (as an FMU exported on Windows only)."""
    source = thirdparty / "reference-fmus-fmi2" / "BouncingBall.fmu"
    target = tmp_path / "WindowsOnly.fmu"
    with zipfile.ZipFile(source) as src, zipfile.ZipFile(target, "w") as dst:
        for info in src.infolist():
            if not info.filename.startswith("binaries/linux64"):
                dst.writestr(info, src.read(info))
    code, _, err = _run(capsys, str(target), "--out", str(tmp_path / "out"))
    assert code == 2
    assert "WindowsOnly.fmu has no co-simulation binary for this platform (linux64" in err, err


# ---- every FMI 3 type: set, connected, recorded, changed by an event -----------------------------------------
FMI3_VALUES = {  # input → (start value, value set by the event at t = 0.5 s), each at the edge of its type
    "Float32_continuous_input": (1.5, 3.25),
    "Float64_continuous_input": (2.25, -1e300),
    "Int8_input": (-128, 127),
    "UInt8_input": (255, 0),
    "Int16_input": (-32768, 32767),
    "UInt16_input": (65535, 1),
    "Int32_input": (-2147483648, 2147483647),
    "UInt32_input": (4294967295, 7),
    "Int64_input": (-(2**53), 2**53),
    "UInt64_input": (2**53, 3),
    "Boolean_input": (True, False),
    "String_input": ('a "quoted", text', "after"),
    "Binary_input": ("deadbeef", "00ff"),
    "Enumeration_input": (2, 1),
}
FMI2_VALUES = {
    "Float64_continuous_input": (2.25, -1e300),
    "Int32_input": (-2147483648, 2147483647),
    "Boolean_input": (True, False),
    "String_input": ('a "quoted", text', "after"),
    "Enumeration_input": (2, 1),
}


def _feedthrough_chain(folder: Path, fmu: Path, values: dict, tmp_path: Path) -> Path:
    """a → b, every typed input of ``a`` set, every output of ``a`` connected to ``b``'s input, an event."""
    outputs = {name: name.replace("_input", "_output") for name in values}
    scenario = {
        "name": "feedthrough_chain",
        "experiment": {"stop": 1.0, "step": 0.1},
        "components": {
            "a": {"fmu": str(fmu), "start": {name: start for name, (start, _) in values.items()}},
            "b": {"fmu": str(fmu)},
        },
        "connections": [f"a.{out} -> b.{name}" for name, out in outputs.items()],
        "record": [f"b.{out}" for out in outputs.values()] + ["a.Float64_tunable_parameter"],
        "events": [
            {
                "time": 0.5,
                "set": {
                    **{f"a.{name}": after for name, (_, after) in values.items()},
                    "a.Float64_tunable_parameter": 4.0,
                },
            }
        ],
        "checks": [
            {"name": "int", "signal": "b.Int32_output", "after": 0.6, "reference": 2147483647, "max_abs_error": 0}
        ],
    }
    path = tmp_path / "chain.yaml"
    path.write_text(json.dumps(scenario))  # JSON is YAML
    return path


@pytest.mark.parametrize(("version", "values"), [(3, FMI3_VALUES), (2, FMI2_VALUES)], ids=["fmi3", "fmi2"])
def test_feedthrough_every_type_set_connected_recorded_evented(thirdparty, tmp_path, capsys, version, values):
    """The FMU passes each input to its output, so b's outputs are a's inputs: the start values up to the
    event at 0.5 s, the event's values after; strings quoted in the CSV, binaries as hexadecimal text,
    integers exact (2**53 included), the check on an Int32 passes. FMI 3 ``Feedthrough`` has Event Mode:
    a and b are refreshed in it at 0.5 s, so b's outputs change at 0.5 s; FMI 2 gives no new outputs
    without a step, so there they change at the communication point after the event."""
    fmu = thirdparty / f"reference-fmus-fmi{version}" / "Feedthrough.fmu"
    scenario = _feedthrough_chain(tmp_path, fmu, values, tmp_path)
    code, _, err = _run(capsys, str(scenario), "--out", str(tmp_path / "out"))
    assert code == 0, err
    rows = _rows(tmp_path / "out" / "results.csv")
    assert len(rows) == 11
    text = (tmp_path / "out" / "results.csv").read_text()
    assert '"a ""quoted"", text"' in text  # RFC 4180 quoting
    for row in rows:
        t = float(row["time"])
        assert float(row["a.Float64_tunable_parameter"]) == (4.0 if t >= 0.5 - 1e-9 else 0.0)
        for name, (start, after) in values.items():
            expected = start if t < (0.45 if version == 3 else 0.55) else after
            cell = row[f"b.{name.replace('_input', '_output')}"]
            if isinstance(expected, str):
                assert cell == expected, (t, name)
            elif isinstance(expected, bool):
                assert float(cell) == float(expected), (t, name)
            else:
                assert float(cell) == pytest.approx(expected, rel=1e-7 if "Float32" in name else 0), (t, name)


def test_enumeration_connects_only_to_an_enumeration(thirdparty, tmp_path, capsys):
    fmu = thirdparty / "reference-fmus-fmi3" / "Feedthrough.fmu"
    scenario = {
        "name": "enum",
        "experiment": {"stop": 1.0, "step": 0.1},
        "components": {"a": {"fmu": str(fmu)}, "b": {"fmu": str(fmu)}},
        "connections": ["a.Enumeration_output -> b.Int64_input"],
    }
    (tmp_path / "s.yaml").write_text(json.dumps(scenario))
    code, _, err = _run(capsys, str(tmp_path / "s.yaml"), "--out", str(tmp_path / "out"))
    assert code == 2
    assert "type mismatch: a.Enumeration_output is Enumeration, b.Int64_input is Int64" in err


def test_binary_values_are_hexadecimal_text(thirdparty, tmp_path, capsys):
    fmu = thirdparty / "reference-fmus-fmi3" / "Feedthrough.fmu"
    code, _, err = _run(capsys, str(fmu), "--set", "Feedthrough.Binary_input=xyz", "--out", str(tmp_path))
    assert code == 2
    assert "Binary_input is Binary; 'xyz' (str) is not a valid value (a Binary value is hexadecimal text" in err


def test_set_on_one_fmu_alone_sets_parameters_and_input_start_values(thirdparty, tmp_path, capsys):
    fmu = thirdparty / "reference-fmus-fmi3" / "Feedthrough.fmu"
    code, _, err = _run(
        capsys,
        str(fmu),
        "--set",
        "Feedthrough.Int8_input=-5",
        "--set",
        "Feedthrough.String_input=hi",
        "--out",
        str(tmp_path),
    )
    assert code == 0, err
    assert "stepping at (stop − start)/500 = 0.004 s" in err  # no stepSize in its DefaultExperiment
    rows = _rows(tmp_path / "results.csv")
    assert len(rows) == 501 and float(rows[-1]["time"]) == pytest.approx(2.0)  # DefaultExperiment stopTime
    assert {row["Feedthrough.Int8_output"] for row in rows} == {"-5.0"}
    assert {row["Feedthrough.String_output"] for row in rows} == {"hi"}


def test_the_independent_variable_is_not_recorded(thirdparty, tmp_path, capsys):
    fmu = thirdparty / "reference-fmus-fmi3" / "Dahlquist.fmu"
    scenario = {"name": "t", "experiment": {"stop": 1.0, "step": 0.1}, "components": {"d": {"fmu": str(fmu)}}}
    (tmp_path / "s.yaml").write_text(json.dumps({**scenario, "record": ["d.time"]}))
    code, _, err = _run(capsys, str(tmp_path / "s.yaml"), "--out", str(tmp_path / "out"))
    assert code == 2
    assert "d.time is the independent variable" in err


# ---- termination requests ----------------------------------------------------------------------------------
@pytest.mark.parametrize("version", [2, 3])
def test_stair_asks_to_end_and_the_run_ends_cleanly(thirdparty, tmp_path, capsys, version):
    """Stair counts up every second and asks to end at 9 s (FMI 2: fmi2Discard + fmi2Terminated, FMI 3:
    terminateSimulation); fmpy.simulate_fmu ends there too. A required check on what was simulated passes:
    exit 0, status ``terminated``, the FMU and the time named, the results kept up to 9 s."""
    fmu = thirdparty / f"reference-fmus-fmi{version}" / "Stair.fmu"
    scenario = {
        "name": "stair",
        "experiment": {"stop": 10.0, "step": 0.2},
        "components": {"stair": {"fmu": str(fmu)}},
        "checks": [{"name": "counts", "signal": "stair.counter", "final": 10.0, "tolerance": 0.0}],
    }
    (tmp_path / "s.yaml").write_text(json.dumps(scenario))
    code, out, err = _run(capsys, str(tmp_path / "s.yaml"), "--out", str(tmp_path / "out"))
    assert code == 0, err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["status"] == "terminated"
    assert summary["termination"]["component"] == "stair"
    assert summary["termination"]["time"] == pytest.approx(9.0)
    assert "component 'stair' asked to end the simulation" in out
    rows = _rows(tmp_path / "out" / "results.csv")
    assert float(rows[-1]["time"]) == pytest.approx(9.0) and len(rows) == 46
    reference = fmpy.simulate_fmu(str(fmu), stop_time=10.0, output_interval=0.2, fmi_type="CoSimulation")
    assert reference["time"][-1] == pytest.approx(9.0)
    assert [float(r["stair.counter"]) for r in rows] == [float(v) for v in reference["counter"]]

    scenario["checks"][0]["final"] = 11.0  # a required check that fails on what was simulated: exit 1
    (tmp_path / "s.yaml").write_text(json.dumps(scenario))
    code, _, err = _run(capsys, str(tmp_path / "s.yaml"), "--out", str(tmp_path / "out2"))
    assert code == 1
    assert json.loads((tmp_path / "out2" / "summary.json").read_text())["termination"]["time"] == pytest.approx(9.0)


# ---- locals and parameters recorded as their values -----------------------------------------------------------
def test_openmodelica_locals_and_parameters_recorded_as_their_values(thirdparty, tmp_path, capsys):
    """OpenModelica's Integrator, y = k·∫u dt with u held at 2 and k = 3: its output alias (a local), the
    derivative (a local), the calculated parameter ``initType`` (an Enumeration without a start value: the
    MSL default InitialState, item 3), the parameters ``k`` and ``use_reset`` — each read through its own
    getter at every recorded point, none NaN. y = 6 t exactly for this constant input."""
    fmu = thirdparty / "openmodelica" / "Modelica.Blocks.Continuous.Integrator.fmu"
    record = ["i.y", "i._D_outputAlias_y", "i.der(_D_outputAlias_y)", "i.initType", "i.k", "i.use_reset", "i.u"]
    scenario = {
        "name": "om_locals",
        "experiment": {"stop": 1.0, "step": 0.1},
        "components": {"i": {"fmu": str(fmu), "parameters": {"k": 3.0}, "start": {"u": 2.0}}},
        "record": record,
    }
    (tmp_path / "s.yaml").write_text(json.dumps(scenario))
    code, _, err = _run(capsys, str(tmp_path / "s.yaml"), "--out", str(tmp_path / "out"))
    assert code == 0, err
    data = read_results(tmp_path / "out" / "results.csv")
    assert len(data["time"]) == 11
    np.testing.assert_allclose(data["i.y"], 6.0 * data["time"], rtol=1e-12, atol=1e-14)
    np.testing.assert_array_equal(data["i._D_outputAlias_y"], data["i.y"])
    np.testing.assert_array_equal(data["i.der(_D_outputAlias_y)"], 6.0)
    np.testing.assert_array_equal(data["i.initType"], 3.0)
    np.testing.assert_array_equal(data["i.k"], 3.0)
    np.testing.assert_array_equal(data["i.use_reset"], 0.0)
    np.testing.assert_array_equal(data["i.u"], 2.0)


# ---- events through feedthrough -----------------------------------------------------------------------------
def _spring_pid_with_gain(thirdparty: Path, folder: Path, gain_first: bool, opt_in: bool | None) -> Path:
    """spring_pid (set point 0 → 0.5 m at 1 s) with OpenModelica's Gain (k = 1) between ctrl.u and plant.F."""
    fmu = thirdparty / "openmodelica" / "Modelica.Blocks.Math.Gain.fmu"
    gain = {"fmu": str(fmu), "parameters": {"k": 1.0}}
    if opt_in is not None:
        gain["refresh_outputs"] = opt_in
    ours = {
        "plant": {"fmu": "MassSpringDamper", "parameters": {"m": 1.0, "c": 0.5, "k": 4.0}},
        "ctrl": {"fmu": "PidController", "parameters": {"kp": 40.0, "ki": 30.0, "kd": 8.0, "tf": 0.01}},
    }
    components = {"gain": gain, **ours} if gain_first else {**ours, "gain": gain}
    scenario = {
        "name": f"gain_{'first' if gain_first else 'last'}",
        "experiment": {"stop": 2.0, "step": 0.001},
        "components": components,
        "connections": ["plant.x -> ctrl.y", "ctrl.u -> gain.u", "gain.y -> plant.F"],
        "record": ["plant.x", "ctrl.u", "gain.y"],
        "events": [{"time": 1.0, "set": {"ctrl.setpoint": 0.5}}],
    }
    path = folder / f"{scenario['name']}_{opt_in}.yaml"
    path.write_text(json.dumps(scenario))
    return path


def test_event_reaches_the_feedthrough_chain_whatever_the_component_order(thirdparty, fmu_dir, tmp_path, capsys):
    """With the third-party gain opted in (``refresh_outputs: true``: OpenModelica's CS FMUs compute their
    outputs on demand), the set-point event refreshes ctrl.u *and* gain.y at t = 1 s, so the run gives the
    same plant.x whether the gain is listed first or last (measured: identical; before, 1.48e-3 m apart)."""
    results = []
    for first in (True, False):
        scenario = _spring_pid_with_gain(thirdparty, tmp_path, first, True)
        out = tmp_path / scenario.stem
        code, _, err = _run(capsys, str(scenario), "--out", str(out), "--fmu-dir", str(fmu_dir))
        assert code == 0, err
        results.append(read_results(out / "results.csv"))
    np.testing.assert_array_equal(results[0]["plant.x"], results[1]["plant.x"])
    at_event = round(1.0 / 0.001)
    assert results[0]["gain.y"][at_event] == results[0]["ctrl.u"][at_event]  # refreshed at the event point
    assert results[0]["ctrl.u"][at_event] != results[0]["ctrl.u"][at_event - 1]


def test_without_the_opt_in_the_listing_order_still_never_changes_the_result(thirdparty, fmu_dir, tmp_path, capsys):
    """The gain not re-read (no opt-in): the stepping order no longer follows the listing (the FMU-level
    cycle plant -> ctrl -> gain is broken at plant, whose output to it is a state), so plant.x is the same
    to the bit whether the gain is listed first or last (before: 1.48e-3 m apart)."""
    results = []
    for first in (True, False):
        scenario = _spring_pid_with_gain(thirdparty, tmp_path, first, None)
        code, plan, err = _run(capsys, str(scenario), "--plan", "--fmu-dir", str(fmu_dir))
        assert code == 0, err
        assert "1. plant" in plan and "2. ctrl" in plan and "3. gain" in plan
        out = tmp_path / scenario.stem
        code, _, err = _run(capsys, str(scenario), "--out", str(out), "--fmu-dir", str(fmu_dir))
        assert code == 0, err
        results.append(read_results(out / "results.csv"))
    np.testing.assert_array_equal(results[0]["plant.x"], results[1]["plant.x"])
    np.testing.assert_array_equal(results[0]["gain.y"], results[1]["gain.y"])


def test_plan_says_which_fmus_are_re_read_at_events(thirdparty, fmu_dir, tmp_path, capsys):
    """Without the opt-in the gain (FMI 2: no get after set without a step) sees the change through its next
    step: gain.y at the event point still holds the value from before it, and ``--plan`` says so."""
    scenario = _spring_pid_with_gain(thirdparty, tmp_path, False, None)
    code, out, err = _run(capsys, str(scenario), "--plan", "--fmu-dir", str(fmu_dir))
    assert code == 0, err
    assert "ctrl: outputs re-read at once — a biouuv FMU (computes its outputs on demand)" in out
    assert "gain: sees the change through its next step — a third-party FMU" in out
    code, _, err = _run(capsys, str(scenario), "--out", str(tmp_path / "out"), "--fmu-dir", str(fmu_dir))
    assert code == 0, err
    data = read_results(tmp_path / "out" / "results.csv")
    at_event = round(1.0 / 0.001)
    assert data["ctrl.u"][at_event] != data["gain.y"][at_event]


# ---- algebraic loops through third-party FMUs ---------------------------------------------------------------
def _p_loop(thirdparty: Path, folder: Path, fmu: str, inp: str, out: str, isolate: bool = False) -> Path:
    """ctrl (ours, u = 0.5·(setpoint − y): a P controller) in a real algebraic loop with a third-party FMU
    whose output equals its input: u = 0.5·(r − u), so u = r/3 where the loop is solved. r = 1.5, then 3.0
    from t = 0.5 s."""
    extra: dict = {"parameters": {"k": 1.0}} if "Gain" in fmu else {}
    if isolate:
        extra["isolate"] = True
    scenario = {
        "name": "p_loop",
        "experiment": {"stop": 1.0, "step": 0.1, "tolerance": 1e-12, "max_iterations": 200},
        "components": {
            "ctrl": {"fmu": "PidController", "parameters": {"kp": 0.5}, "start": {"setpoint": 1.5}},
            "x": {"fmu": str(thirdparty / fmu), **extra},
        },
        "connections": [f"ctrl.u -> x.{inp}", f"x.{out} -> ctrl.y"],
        "record": ["ctrl.u", f"x.{out}"],
        "events": [{"time": 0.5, "set": {"ctrl.setpoint": 3.0}}],
    }
    path = folder / "p_loop.yaml"
    path.write_text(json.dumps(scenario))
    return path


FT_IN, FT_OUT = "Float64_continuous_input", "Float64_continuous_output"


@pytest.mark.parametrize(
    ("version", "isolate"),
    [(2, False), (3, False), (2, True), (3, True)],
    ids=["fmi2-restep", "fmi3-event-mode", "fmi2-restep-isolated", "fmi3-event-mode-isolated"],
)
def test_a_loop_through_a_reference_fmu_is_solved_by_the_fmi_rules(
    thirdparty, fmu_dir, tmp_path, capsys, version, isolate
):
    """FMI 2 ``Feedthrough`` may not be re-read after a set but can get and set its state: its step is
    repeated from the saved state until the loop converges. FMI 3 ``Feedthrough`` has Event Mode: the loop
    is iterated in it. Either way u = r/3 at every communication point but the event's (where only ctrl
    is refreshed at once): 0.5, then 1.0 from 0.6 s. The same in a worker process (``isolate: true``)."""
    fmu = f"reference-fmus-fmi{version}/Feedthrough.fmu"
    scenario = _p_loop(thirdparty, tmp_path, fmu, FT_IN, FT_OUT, isolate)
    code, plan, err = _run(capsys, str(scenario), "--plan", "--fmu-dir", str(fmu_dir))
    assert code == 0, err
    if version == 2:
        assert "repeating the step of x from its saved state" in plan
    else:
        assert "x: outputs re-read at once — an FMI 3 FMU with Event Mode" in plan
        assert "ctrl.u -> x.Float64_continuous_input -> x.Float64_continuous_output -> ctrl.y\n" in plan + "\n"
    code, _, err = _run(capsys, str(scenario), "--out", str(tmp_path / "out"), "--fmu-dir", str(fmu_dir))
    assert code == 0, err
    r = read_results(tmp_path / "out" / "results.csv")
    expected = np.where(r["time"] < 0.45, 0.5, 1.0)
    solved = np.abs(r["time"] - 0.5) > 1e-9
    np.testing.assert_allclose(r["ctrl.u"][solved], expected[solved], rtol=1e-11)
    np.testing.assert_allclose(r[f"x.{FT_OUT}"][solved], expected[solved], rtol=1e-11)


def test_a_loop_through_an_fmu_that_cannot_save_its_state_carries_a_one_step_delay(
    thirdparty, fmu_dir, tmp_path, capsys
):
    """OpenModelica's Gain may not be re-read and cannot get and set its state (canGetAndSetFMUstate
    false): the loop is broken with a one-step delay on gain.y -> ctrl.y, which ``--plan`` names and the
    run warns about. The run is then the recurrence u[n+1] = 0.5·(r − y[n]), y[n+1] = u[n+1] (y[5] still
    0.5 when the event refreshes ctrl at t = 0.5 s)."""
    scenario = _p_loop(thirdparty, tmp_path, "openmodelica/Modelica.Blocks.Math.Gain.fmu", "u", "y")
    code, plan, err = _run(capsys, str(scenario), "--plan", "--fmu-dir", str(fmu_dir))
    assert code == 0, err
    assert "x.y -> ctrl.y: value at the start of the step: the source steps later  ONE-STEP DELAY" in plan
    assert "ONE-STEP DELAY on x.y -> ctrl.y: not iterated, as x may not be re-read" in plan
    code, _, err = _run(capsys, str(scenario), "--out", str(tmp_path / "out"), "--fmu-dir", str(fmu_dir))
    assert code == 0, err
    assert "is not iterated" in err and "one-step delay on x.y -> ctrl.y" in err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert any("one-step delay on x.y -> ctrl.y" in w for w in summary["warnings"])
    r = read_results(tmp_path / "out" / "results.csv")
    u, y = [0.5], [0.5]  # initialisation solves the loop: u = 1.5/3
    for n in range(10):
        setpoint = 3.0 if n >= 5 else 1.5
        u.append(0.5 * (setpoint - y[-1]))
        y.append(u[-1])
        if n == 4:  # the event at t = 0.5 s refreshes ctrl (ours) with gain.y held
            u[-1] = 0.5 * (3.0 - y[-1])
    # initialisation iterates the loop to the tolerance 1e-12 (measured: 2.8e-14 off 0.5), later points exact
    np.testing.assert_allclose(r["ctrl.u"], u, rtol=1e-12)
    np.testing.assert_allclose(r["x.y"], y, rtol=1e-12)
    np.testing.assert_allclose(r["ctrl.u"][5:], u[5:], rtol=1e-14)


# ---- Enumeration values are items of their type -------------------------------------------------------------
@pytest.mark.parametrize("version", [2, 3], ids=["fmi2", "fmi3"])
def test_an_enumeration_value_must_be_an_item_of_its_type(thirdparty, tmp_path, capsys, version):
    """``Enumeration_input`` has the type ``Option`` with items 1 ('Option 1') and 2 ('Option 2') (FMI 2
    ``SimpleType/Enumeration``, FMI 3 ``EnumerationType``): a start value, a ``--set`` or an event value
    outside them is refused before the run (exit 2) naming the variable, the value and the items; an item's
    name stands for its value."""
    fmu = thirdparty / f"reference-fmus-fmi{version}" / "Feedthrough.fmu"
    items = "1 ('Option 1'), 2 ('Option 2')"

    def scenario(start: object, event: object) -> Path:
        text = {
            "name": "enum_items",
            "experiment": {"stop": 0.5, "step": 0.1},
            "components": {"a": {"fmu": str(fmu), "start": {"Enumeration_input": start}}},
            "record": ["a.Enumeration_output"],
            "events": [{"time": 0.25, "set": {"a.Enumeration_input": event}}],
        }
        path = tmp_path / "enum.yaml"
        path.write_text(json.dumps(text, indent=1))
        return path

    code, _, err = _run(capsys, str(scenario(3, 1)), "--out", str(tmp_path / "o1"))
    assert code == 2
    assert "components.a.start.Enumeration_input" in err and "enum.yaml:" in err
    assert f"Enumeration_input is Enumeration: 3 is not one of the items its type declares: {items}" in err
    code, _, err = _run(capsys, str(scenario(1, 0)), "--out", str(tmp_path / "o2"))
    assert code == 2
    assert "events[0].set.a.Enumeration_input" in err and f"0 is not one of the items its type declares: {items}" in err
    code, _, err = _run(capsys, str(scenario(1, 2)), "--out", str(tmp_path / "o3"), "--set", "a.Enumeration_input=7")
    assert code == 2
    assert "--set" in err and "7 is not one of the items" in err
    code, _, err = _run(capsys, str(scenario(1, "Option 3")), "--out", str(tmp_path / "o4"))
    assert code == 2
    assert "'Option 3' (str) is not a valid value (an Enumeration takes an item's value or name" in err
    code, _, err = _run(capsys, str(scenario("Option 2", 1)), "--out", str(tmp_path / "o5"))
    assert code == 0, err
    r = read_results(tmp_path / "o5" / "results.csv")
    assert list(r["a.Enumeration_output"][:3]) == [2.0, 2.0, 2.0]
    assert r["a.Enumeration_output"][-1] == 1.0
