"""tools/vcuuv_swim_plots.py: the x–y path and the top view from a run's results, and the turn metrics it prints."""

from __future__ import annotations

import math

import numpy as np
import pytest
from support import load_tool

from biouuv.cosim.recorder import read_results


def _write_results(path, t, columns):
    names = ["time", *columns]
    rows = np.column_stack([t, *columns.values()])
    header = ",".join(names)
    np.savetxt(path, rows, delimiter=",", header=header, comments="")


def test_plots_of_a_synthetic_turn(tmp_path):
    """A steady turn at r = 0.3 rad/s and 1 m/s after a command step at 2 s: both pictures written, and the
    tool's turn metrics are the closed form (π/r to 180°, radius 1/r)."""
    tool = load_tool("vcuuv_swim_plots")
    h, r, speed = 0.01, 0.3, 1.0
    t = np.arange(0.0, 14.0, h)
    turning = t >= 2.0
    psi = np.where(turning, r * (t - 2.0), 0.0)
    x = np.where(turning, 2.0 + np.sin(psi) / r, t)
    y = np.where(turning, (1.0 - np.cos(psi)) / r, 0.0)
    cols = {
        "hull.x": x,
        "hull.y": y,
        "hull.psi": psi,
        "hull.r": np.where(turning, r, 0.0),
        "hull.u": np.full_like(t, speed),
        "heading.psi_ref": np.where(turning, math.pi, 0.0),
    }
    for i in range(1, 5):
        cols[f"plant.q[{i}]"] = 0.1 * np.sin(2 * np.pi * t + i)
    run = tmp_path / "turn"
    run.mkdir()
    _write_results(run / "results.csv", t, cols)
    assert tool.main([str(run), "--every", "2"]) == 0
    assert (run / "plots" / "path.png").stat().st_size > 10_000
    assert (run / "plots" / "top_view.png").stat().st_size > 10_000
    state = tool.turn_metrics(read_results(run / "results.csv"))
    assert state.reached
    assert state.time == pytest.approx(math.pi / r, abs=2 * h)
    assert state.radius == pytest.approx(speed / r, rel=1e-3)


def test_a_run_without_the_hull_is_refused_with_the_missing_signal(tmp_path, capsys):
    tool = load_tool("vcuuv_swim_plots")
    run = tmp_path / "tail_only"
    run.mkdir()
    _write_results(run / "results.csv", np.arange(3.0), {"plant.q[1]": np.zeros(3)})
    assert tool.main([str(run)]) == 2
    assert "hull.x" in capsys.readouterr().err
    assert tool.main([str(tmp_path / "missing")]) == 2
