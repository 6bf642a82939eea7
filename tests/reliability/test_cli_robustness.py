"""The command line as part of a pipeline (``biouuv … | head``), and nothing from a scenario executed as code."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest
from support import ROOT, SCENARIOS

import biouuv


def _into_closed_pipe(*args: str) -> subprocess.CompletedProcess:
    """Run ``biouuv ARGS`` with stdout a pipe whose reader is already gone (as ``| head`` leaves it)."""
    read, write = os.pipe()
    os.close(read)
    try:
        return subprocess.run(
            [sys.executable, "-m", "biouuv", *args],
            cwd=ROOT,
            stdout=write,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
            check=False,
        )
    finally:
        os.close(write)


@pytest.mark.parametrize(
    ("args", "code"),
    [
        (["info", "fmus/FaultInjector.fmu", "--all"], 0),
        (["validate", "fmus/FaultInjector.fmu", "fmus/MassSpringDamper.fmu"], 0),
        (["run", str(SCENARIOS / "spring_pid.yaml"), "--plan", "--no-build"], 0),
    ],
)
def test_a_closed_pipe_ends_quietly(args, code, fmu_dir):
    result = _into_closed_pipe(*args)
    assert result.returncode == code, result.stderr
    assert result.stderr == "", result.stderr  # no "internal error: BrokenPipeError", no "Exception ignored"


def test_a_run_into_a_closed_pipe_keeps_its_exit_code_and_results(fmu_dir, tmp_path):
    out = tmp_path / "out"
    result = _into_closed_pipe("run", str(SCENARIOS / "spring_pid.yaml"), "--out", str(out), "--no-plot", "--no-build")
    assert result.returncode == 0, result.stderr
    assert "BrokenPipe" not in result.stderr and "internal error" not in result.stderr
    assert (out / "summary.json").is_file() and (out / "results.csv").is_file()


_FORBIDDEN_CALLS = {"eval", "exec", "compile", "__import__", "breakpoint"}
_FORBIDDEN_ATTRIBUTES = {
    ("os", "system"),
    ("os", "popen"),
    ("yaml", "unsafe_load"),
    ("yaml", "full_load"),
    ("marshal", "loads"),
    ("pickle", "load"),
    ("pickle", "loads"),
}
# The FMU base class deserialises its *own* FMU state (bytes the importing tool got from it) — never scenario data.
_ALLOWED = {("slave.py", "pickle", "loads")}


def _package_files() -> list[Path]:
    root = Path(biouuv.__file__).parent
    return sorted(p for p in root.rglob("*.py") if "components" not in p.parts)


def test_nothing_in_the_package_evaluates_text_as_code():
    """Static check: no eval/exec/compile, no os.system, no shell=True, no unsafe YAML or unpickling of
    input, and yaml.load only with our safe loader. (A scenario names FMUs, which run as code by design —
    that is what the user asks for; the scenario text itself is data only.)"""
    problems = []
    for path in _package_files():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        for node in ast.walk(tree):
            if not isinstance(node, ast.Call):
                continue
            func = node.func
            where = f"{path.relative_to(ROOT)}:{node.lineno}"
            if isinstance(func, ast.Name) and func.id in _FORBIDDEN_CALLS:
                problems.append(f"{where}: {func.id}()")
            if isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name):
                pair = (func.value.id, func.attr)
                if pair in _FORBIDDEN_ATTRIBUTES and (path.name, *pair) not in _ALLOWED:
                    problems.append(f"{where}: {pair[0]}.{pair[1]}()")
                if pair == ("yaml", "load"):
                    loader = next((k.value for k in node.keywords if k.arg == "Loader"), None)
                    if not (isinstance(loader, ast.Name) and loader.id == "_LineLoader"):
                        problems.append(f"{where}: yaml.load without the safe loader")
            for keyword in node.keywords:
                if keyword.arg == "shell" and not (isinstance(keyword.value, ast.Constant) and not keyword.value.value):
                    problems.append(f"{where}: shell=True")
    assert problems == []


def test_the_scenario_loader_is_a_safe_loader():
    import yaml

    from biouuv.scenario import _LineLoader

    assert issubclass(_LineLoader, yaml.SafeLoader)
    assert "tag:yaml.org,2002:python/object/apply" not in _LineLoader.yaml_multi_constructors
