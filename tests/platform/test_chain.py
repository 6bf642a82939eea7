"""The master's one-call Gauss-Seidel step (biouuv/cosim/chain.py, biouuv/native/runtime/biouuv_chain.c).

Independent reference: the master's Python loop (``Node.advance``, FMU by FMU), which makes the same FMI calls.
Every case runs both ways on C FMUs (tools/c_fmus) and must give the same results.csv bytes and the same
outcome in summary.json (status, error, failure), including FMUs failing in the middle of the chain (Discard
Error, Fatal, NaN), an event that overrides a connected input (the chain is dropped for the Python loop)
and a unit conversion (no chain: the Python loop).
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from biouuv.cosim import chain
from biouuv.cosim.engine import RunOptions, run_scenario
from biouuv.scenario import load_scenario


def _chain_scenario(fixtures: dict[str, Path], mode: int, extra: str = "", crash: float = 0.5) -> str:
    lag, crasher = fixtures["FirstOrderLag"], fixtures["Crasher"]
    return f"""\
name: chain_{mode}
experiment: {{start: 0.0, stop: 1.0, step: 0.01}}
components:
  lag1: {{fmu: {lag}, parameters: {{y0: 1.0, T: 0.2}}, start: {{u: 2.0}}}}
  c: {{fmu: {crasher}, parameters: {{mode: {mode}, crash_time: {crash}, T: 0.05}}{extra}}}
  lag2: {{fmu: {lag}, parameters: {{T: 0.1, K: 3.0}}}}
connections:  # the lag is in N, the Crasher in 1: taken as they are
  - {{from: lag1.y, to: c.u, convert_units: false}}
  - {{from: c.y, to: lag2.u, convert_units: false}}
record: [lag1.y, c.y, lag2.y]
"""


def _run_both(tmp: Path, text: str, fmu_dir: Path, monkeypatch: pytest.MonkeyPatch) -> dict[str, tuple]:
    """Run ``text`` with the chain and with the Python loop; returns {way: (summary, results bytes, chain calls)}."""
    path = tmp / "scenario.yaml"
    path.write_text(text)
    calls = {"n": 0}
    original = chain.ChainStep.__call__

    def counted(self: chain.ChainStep, t: float, h: float) -> str | None:
        calls["n"] += 1
        return original(self, t, h)

    monkeypatch.setattr(chain.ChainStep, "__call__", counted)
    got = {}
    for way, use in (("chain", True), ("python", False)):
        calls["n"] = 0
        out = tmp / way
        options = RunOptions(out_dir=out, plot=False, progress=False, chain=use, fmu_dir=fmu_dir)
        run_scenario(load_scenario(path), options)
        summary = json.loads((out / "summary.json").read_text())
        got[way] = (summary, (out / "results.csv").read_bytes(), calls["n"])
    chain.stop_using_library()
    return got


def _outcome(summary: dict) -> dict:
    failure = dict(summary.get("failure") or {})
    failure.pop("wall_time", None)
    return {"status": summary["status"], "error": summary["error"], "failure": failure, "rows": summary["rows"]}


@pytest.mark.parametrize(
    ("mode", "extra", "crash", "status"),
    [
        (3, "", 2.0, "ok"),  # never fails: the plain chain
        (2, "", 0.555, "error"),  # Discard in the middle (no retry_on_discard: a guarded instance is not chained)
        (3, "", 0.5, "error"),  # fmi2Error
        (4, "", 0.5, "error"),  # fmi2Fatal
        (5, "", 0.5, "error"),  # a NaN output after an OK step
    ],
    ids=["ok", "discard", "error", "fatal", "nan"],
)
def test_chain_and_python_loop_agree(mode, extra, crash, status, c_fixtures, fmu_dir, tmp_path, monkeypatch):
    got = _run_both(tmp_path, _chain_scenario(c_fixtures, mode, extra, crash), fmu_dir, monkeypatch)
    (s_chain, csv_chain, n_chain), (s_py, csv_py, n_py) = got["chain"], got["python"]
    assert n_chain > 0 and n_py == 0, "the chain run must step in C and the other in Python"
    assert s_chain["status"] == status
    assert _outcome(s_chain) == _outcome(s_py)
    assert csv_chain == csv_py
    if status == "ok":
        assert s_chain["rows"] == 101 and n_chain == 100


def test_event_on_a_connected_input_drops_the_chain(c_fixtures, fmu_dir, tmp_path, monkeypatch):
    """An override of c.u from t = 0.3 s changes its feed: the chain is dropped at the event (an overridden
    input is not a copy, so the Python loop takes over) and the rows agree."""
    text = _chain_scenario(c_fixtures, 3, crash=2.0) + "events:\n  - {time: 0.3, set: {c.u: -1.0}}\n"
    got = _run_both(tmp_path, text, fmu_dir, monkeypatch)
    assert got["chain"][1] == got["python"][1]
    assert got["chain"][2] == 30  # the 30 steps before the event in C, the rest in Python
    assert _outcome(got["chain"][0]) == _outcome(got["python"][0])


def test_a_unit_conversion_keeps_the_python_loop(c_fixtures, fmu_dir, tmp_path, monkeypatch):
    """A connection with a factor is not a copy: no chain, and the result is the Python loop's."""
    text = _chain_scenario(c_fixtures, 3, crash=2.0).replace(
        "to: lag2.u, convert_units: false}", "to: lag2.u, convert_units: false, factor: 2.0}"
    )
    got = _run_both(tmp_path, text, fmu_dir, monkeypatch)
    assert got["chain"][2] == 0
    assert got["chain"][1] == got["python"][1]
