"""Every scenario shipped in scenarios/ runs through the master (as `biouuv run` does) and passes its checks;
every vehicle scenario (the VCUUV tail ``vcuuv_*`` and the NRL vehicle ``nrl_*``) also runs with its native
twins (`biouuv run --native`), passes the same checks and agrees with the pythonfmu run on every recorded
signal over the whole scenario by issue 18's criterion (tests/support.py: ``native_disagreements``)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from support import SCENARIOS, native_disagreements, read_results_table, run_cli

ALL = sorted(SCENARIOS.glob("*.yaml"))
#: the scenarios made of vehicle components only, each of which has a native twin
VEHICLE = {p.stem for p in ALL if p.stem.startswith(("vcuuv_", "nrl_"))}


def _run(path, out, *extra: str) -> dict:
    result = run_cli("run", str(path), "--out", str(out), "--no-plot", "--no-progress", *extra)
    assert result.returncode == 0, result.stdout + result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok"
    assert all(c["passed"] for c in summary["checks"] if c["required"])
    return summary


@pytest.mark.parametrize("path", ALL, ids=[p.stem for p in ALL])
def test_scenario_passes_its_checks(path, fmu_dir, c_fixtures, native_fmus, tmp_path):
    summary = _run(path, tmp_path / path.stem)
    assert summary["checks"], "a shipped scenario states what its design achieves in checks"
    if path.stem not in VEHICLE:
        return
    native = _run(path, tmp_path / "native", "--native", "--no-build")
    assert [(c["name"], c["passed"]) for c in native["checks"]] == [(c["name"], c["passed"]) for c in summary["checks"]]
    header, a = read_results_table(tmp_path / path.stem / "results.csv")
    header_native, b = read_results_table(tmp_path / "native" / "results.csv")
    assert header == header_native and a.shape == b.shape
    failures = native_disagreements(header, a, b)
    assert not failures, f"native differs from pythonfmu beyond the criterion (tests/support.py): {failures}"
    assert np.array_equal(a[:, 0], b[:, 0])
