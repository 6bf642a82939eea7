"""``summary.json``: what a run was (scenario, FMUs, plan, versions) and how it went (status, failure, checks).

The summary is one dict for the whole run, created before initialisation and completed at the end; while
stepping it is rewritten with status ``running`` (:func:`running_summary`), and on a watchdog exit by
:class:`biouuv.cosim.failure.Supervisor`. Every write is atomic (:func:`biouuv.outputs.write_json_atomic`).
"""

from __future__ import annotations

import platform
from importlib import metadata
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from biouuv.cosim.binding import BoundSystem
    from biouuv.cosim.guards import RetryRecord


def new_summary(system: BoundSystem, events: list[dict], warnings: list[str], retries: dict) -> dict[str, Any]:
    """The summary before the run starts (status ``error`` until the run says otherwise); ``events``,
    ``warnings`` and ``retries`` are the run's own lists, filled as it goes."""
    sc = system.scenario
    exp = system.experiment
    plan = system.plan
    return {
        "scenario": sc.name,
        "scenario_file": str(sc.path),
        "status": "error",
        "error": None,
        "failure": None,
        "termination": None,
        "algorithm": exp.algorithm,
        "start": exp.start,
        "stop": exp.stop,
        "step": exp.step,
        "steps": 0,
        "time_reached": exp.start,
        "timing": {"init_s": 0.0, "step_s": 0.0},
        "checks": [],
        "events": events,
        "warnings": warnings,
        "discard_retries": retries,
        "plan": {"order": plan.order, "loops": plan.loops, "delayed": plan.delayed},
        "sha256": {
            "scenario": sc.sha256,
            "fmus": {name: d.sha256 for name, d in system.descriptions.items()},
        },
        "versions": package_versions(),
    }


def running_summary(summary: dict[str, Any], steps: int, t: float, rows: int) -> dict[str, Any]:
    """The summary as written while stepping: status ``running`` and the progress so far."""
    return {**summary, "status": "running", "steps": steps, "time_reached": t, "rows": rows}


class RetryLog:
    """Discarded steps recovered by ``retry_on_discard`` (the summary's ``discard_retries``), per component."""

    def __init__(self) -> None:
        self.entries: dict[str, dict] = {}
        self._reported: set[str] = set()

    def record(self, record: RetryRecord) -> None:
        entry = self.entries.setdefault(record.component, {"count": 0, "max_halvings": 0, "first": []})
        entry["count"] += 1
        entry["max_halvings"] = max(entry["max_halvings"], record.halvings)
        if len(entry["first"]) < 20:
            entry["first"].append(record.as_dict())

    def report(self, warnings: list[str]) -> None:
        """One warning per component with recoveries (once per component, however often it is called)."""
        for name, entry in self.entries.items():
            if name in self._reported:
                continue
            self._reported.add(name)
            first = entry["first"][0]
            warnings.append(
                f"{name}: {entry['count']} discarded step(s) recovered by retrying with smaller steps (first at "
                f"t = {first['time']:.9g} s; at most {entry['max_halvings']} halving(s))"
            )


def package_versions() -> dict[str, str]:
    versions = {"python": platform.python_version(), "platform": platform.platform()}
    for pkg in ("biouuv", "fmpy", "pythonfmu", "numpy", "scipy", "control", "matplotlib", "pyyaml"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = "not installed"
    return versions
