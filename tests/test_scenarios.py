"""Every scenario shipped in scenarios/ runs through the master (as `biouuv run` does) and passes its checks."""

from __future__ import annotations

import json

import pytest
from support import SCENARIOS, run_cli

ALL = sorted(SCENARIOS.glob("*.yaml"))


@pytest.mark.parametrize("path", ALL, ids=[p.stem for p in ALL])
def test_scenario_passes_its_checks(path, fmu_dir, c_fixtures, tmp_path):
    out = tmp_path / path.stem
    result = run_cli("run", str(path), "--out", str(out), "--no-plot", "--no-progress")
    assert result.returncode == 0, result.stdout + result.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok"
    assert all(c["passed"] for c in summary["checks"] if c["required"])
    assert summary["checks"], "a shipped scenario states what its design achieves in checks"
