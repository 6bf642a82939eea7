"""FMI 3 Event Mode through a real FMU: ``HeldGain3`` (tools/c_fmus), y = K·u, whose getters return the output
of the last step in Step Mode, as FMI 3.0 co-simulation allows, and recompute it only in Initialization and
Event Mode. A master that re-read it after a set in Step Mode would read a stale y; these results depend on
the master entering Event Mode (fmi3EnterEventMode … fmi3UpdateDiscreteStates … fmi3EnterStepMode)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from biouuv.cli import main
from biouuv.cosim.recorder import read_results


def _run(capsys, *args: str) -> tuple[int, str, str]:
    code = main(["run", *args, "--no-plot", "--no-progress"])
    out, err = capsys.readouterr()
    return code, out, err


def _write(folder: Path, scenario: dict) -> Path:
    path = folder / f"{scenario['name']}.yaml"
    path.write_text(json.dumps(scenario))
    return path


@pytest.mark.parametrize("refresh", [None, False], ids=["event-mode", "opted-out"])
def test_an_event_reaches_through_an_fmi3_fmu_in_event_mode(c_fixtures, fmu_dir, tmp_path, capsys, refresh):
    """g.u is set from 0 to 1 at t = 0.5 s; g.y = 2·g.u feeds ctrl (ours: u = kp·(setpoint − y) = −y with
    kp = 1, setpoint 0). In Event Mode g.y = 2 and ctrl.u = −2 at the event point itself; opted out
    (``refresh_outputs: false``) g is not re-read and both change one step later."""
    g: dict = {"fmu": str(c_fixtures["HeldGain3"]), "parameters": {"K": 2.0}}
    if refresh is not None:
        g["refresh_outputs"] = refresh
    scenario = _write(
        tmp_path,
        {
            "name": "held_chain",
            "experiment": {"stop": 1.0, "step": 0.1},
            "components": {"ctrl": {"fmu": "PidController", "parameters": {"kp": 1.0}}, "g": g},
            "connections": ["g.y -> ctrl.y"],
            "record": ["g.y", "ctrl.u"],
            "events": [{"time": 0.5, "set": {"g.u": 1.0}}],
        },
    )
    code, plan, err = _run(capsys, str(scenario), "--plan", "--fmu-dir", str(fmu_dir))
    assert code == 0, err
    if refresh is None:
        assert "g: outputs re-read at once — an FMI 3 FMU with Event Mode (hasEventMode)" in plan
    else:
        assert "g: sees the change through its next step — refresh_outputs: false" in plan
    code, _, err = _run(capsys, str(scenario), "--out", str(tmp_path / "out"), "--fmu-dir", str(fmu_dir))
    assert code == 0, err
    r = read_results(tmp_path / "out" / "results.csv")
    switch = 5 if refresh is None else 6
    np.testing.assert_array_equal(r["g.y"], np.where(np.arange(11) >= switch, 2.0, 0.0))
    np.testing.assert_array_equal(r["ctrl.u"], -r["g.y"])


@pytest.mark.parametrize("isolate", [False, True], ids=["in-process", "isolated"])
def test_a_loop_through_an_fmi3_fmu_is_iterated_in_event_mode(c_fixtures, fmu_dir, tmp_path, capsys, isolate):
    """ctrl (ours, u = 0.5·(r − y)) and g (y = u) in a real algebraic loop: iterated in g's Event Mode at every
    communication point, u = r/3 — 0.5 for r = 1.5, then 1.0 from the point after the event that sets
    r = 3 at 0.5 s. (Re-read in Step Mode, g would answer its held y and the loop would stall one step
    behind: u(0.6) = 0.5·(3 − 1.25) = 0.875.)"""
    g: dict = {"fmu": str(c_fixtures["HeldGain3"])}
    if isolate:
        g["isolate"] = True
    scenario = _write(
        tmp_path,
        {
            "name": "held_loop",
            "experiment": {"stop": 1.0, "step": 0.1, "tolerance": 1e-12, "max_iterations": 200},
            "components": {
                "ctrl": {"fmu": "PidController", "parameters": {"kp": 0.5}, "start": {"setpoint": 1.5}},
                "g": g,
            },
            "connections": ["ctrl.u -> g.u", "g.y -> ctrl.y"],
            "record": ["ctrl.u", "g.y"],
            "events": [{"time": 0.5, "set": {"ctrl.setpoint": 3.0}}],
        },
    )
    code, plan, err = _run(capsys, str(scenario), "--plan", "--fmu-dir", str(fmu_dir))
    assert code == 0, err
    assert "real algebraic loops (iterated to tolerance at every communication point):" in plan
    code, _, err = _run(capsys, str(scenario), "--out", str(tmp_path / "out"), "--fmu-dir", str(fmu_dir))
    assert code == 0, err
    r = read_results(tmp_path / "out" / "results.csv")
    solved = np.abs(r["time"] - 0.5) > 1e-9  # at the event point the refresh passes are bounded
    expected = np.where(r["time"] < 0.45, 0.5, 1.0)
    np.testing.assert_allclose(r["ctrl.u"][solved], expected[solved], rtol=1e-11)
    np.testing.assert_allclose(r["g.y"][solved], expected[solved], rtol=1e-11)
