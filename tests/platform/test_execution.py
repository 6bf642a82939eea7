"""The execution with synthetic FMUs (biouuv.cosim.execution, .manipulators, .observers, .failure): events at
communication points, what is recorded when, a NaN output stopping the run with the results kept."""

from __future__ import annotations

import math

import numpy as np
import pytest
from synthetic import H, bound, clock, gain, run

from biouuv.cosim.manipulators import first_point_reached
from biouuv.cosim.recorder import read_results


def _gain_system(tmp_path, extra: str, bias=lambda t: 0.0, connected: bool = True):
    parts = {"clock": clock("clock"), "g": gain("g", 2.0, bias)}
    text = f"""\
name: events
experiment: {{stop: 1.0, step: {H}}}
components: {{clock: {{fmu: X}}, g: {{fmu: X}}}}
connections: [{"clock.y -> g.u" if connected else ""}]
{extra}"""
    system = bound(tmp_path, text, {n: d for n, (d, _) in parts.items()})
    blocks = {n: b for n, (_, b) in parts.items()}
    return system, blocks


def test_an_event_applies_at_the_first_communication_point_at_or_after_its_time(tmp_path):
    """set g.u = 1.5 at 0.25 s (between points): in effect at 0.3 s — recorded there, held after."""
    system, blocks = _gain_system(tmp_path, "events: [{time: 0.25, set: {g.u: 1.5}}]\n", connected=False)
    result = run(system, blocks, tmp_path / "out")
    r = read_results(tmp_path / "out" / "results.csv")
    expected = np.where(r["time"] >= 0.3 - 1e-9, 3.0, 0.0)
    np.testing.assert_array_equal(r["g.y"], expected)
    assert result.summary["events"] == [
        {"time": pytest.approx(0.3), "scheduled": 0.25, "action": "set", "target": "g.u", "value": 1.5}
    ]


def test_set_overrides_a_connection_and_bias_adds_to_it(tmp_path):
    """Gauss-Seidel: g.y = 2·clock from the start, 2·(clock + 0.5) from 0.4 s, 2·4 = 8 from 0.7 s."""
    extra = "record: [g.y, g.u]\nevents: [{time: 0.4, bias: {g.u: 0.5}}, {time: 0.7, set: {g.u: 4.0}}]\n"
    system, blocks = _gain_system(tmp_path, extra)
    run(system, blocks, tmp_path / "out")
    r = read_results(tmp_path / "out" / "results.csv")
    t = r["time"]
    expected = np.where(t >= 0.7 - 1e-9, 8.0, np.where(t >= 0.4 - 1e-9, 2 * (t + 0.5), 2 * t))
    np.testing.assert_allclose(r["g.y"], expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(r["g.u"], expected / 2, rtol=1e-12, atol=1e-15)  # the input as fed


def test_the_due_step_of_an_event_is_the_rule_checked_at_every_step():
    """The event manipulator computes once what the loop used to test at every step: the first n with
    time ≤ start + n·h + 1e-9·h — exactly, on and beside the grid."""
    for start, h in ((0.0, 0.1), (2.5, 1e-3), (-1.0, 0.3)):
        for k in (0, 1, 3, 7, 50):
            point = start + k * h
            for time in (
                point,
                point + 1e-12 * h,
                point - 1e-12 * h,
                point + 2e-9 * h,
                point - 2e-9 * h,
                point + h / 2,
            ):
                if time < start:
                    continue
                brute = next(n for n in range(200) if time <= start + n * h + 1e-9 * h)
                assert first_point_reached(time, start, h) == brute, (start, h, time)


def test_a_nonfinite_output_stops_the_run_and_keeps_the_rows_before_it(tmp_path):
    system, blocks = _gain_system(tmp_path, "", bias=lambda t: math.nan if t > 0.45 else 0.0)
    result = run(system, blocks, tmp_path / "out")
    assert result.exit_code == 3 and result.status == "error"
    failure = result.summary["failure"]
    assert failure["status"] == "nonfinite" and failure["component"] == "g" and failure["message"] == "y = nan"
    assert failure["time"] == pytest.approx(0.5)
    assert "component 'g' produced y = nan at t = 0.5 s" in result.summary["error"]
    r = read_results(tmp_path / "out" / "results.csv")
    assert r["time"][-1] == pytest.approx(0.4) and np.isfinite(r["g.y"]).all()
    assert result.summary["steps"] == 4 and result.summary["time_reached"] == pytest.approx(0.4)


@pytest.mark.parametrize(("interval", "stop", "rows"), [(0.3, 1.0, [0.0, 0.3, 0.6, 0.9, 1.0]), (0.2, 1.0, None)])
def test_rows_every_record_interval_and_at_the_end(tmp_path, interval, stop, rows):
    system, blocks = _gain_system(tmp_path, "")
    system = bound(
        tmp_path,
        f"name: r\nexperiment: {{stop: {stop}, step: {H}, record_interval: {interval}}}\n"
        "components: {clock: {fmu: X}, g: {fmu: X}}\nconnections: [clock.y -> g.u]\n",
        system.descriptions,
    )
    run(system, blocks, tmp_path / "out")
    t = read_results(tmp_path / "out" / "results.csv")["time"]
    np.testing.assert_allclose(t, rows if rows is not None else np.arange(0.0, 1.05, interval), atol=1e-12)


def test_checks_see_exactly_the_recorded_rows(tmp_path):
    """A check of g.y = 2t over 0.2 ≤ t ≤ 0.6: mean 0.8 from the five rows there, max 1.2."""
    extra = """checks:
  - {name: mean, signal: g.y, after: 0.2, before: 0.6, mean_between: [0.79, 0.81]}
  - {name: peak, signal: g.y, after: 0.2, before: 0.6, max: 1.2}
"""
    system, blocks = _gain_system(tmp_path, extra)
    result = run(system, blocks, tmp_path / "out")
    checks = {c["name"]: c for c in result.summary["checks"]}
    assert checks["mean"]["value"] == pytest.approx(0.8) and checks["mean"]["samples"] == 5
    assert checks["peak"]["value"] == pytest.approx(1.2) and checks["peak"]["passed"]
    assert result.status == "ok"
