"""Shared fixtures: the project's FMUs (built once per session, skipped when up to date) and the C fixtures."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from support import FIXTURES, ROOT, load_tool


@pytest.fixture(scope="session")
def fmu_dir() -> Path:
    """The project's fmus/ folder with every component built from the current sources."""
    from biouuv.build import build

    build(None, ROOT / "fmus")
    return ROOT / "fmus"


@pytest.fixture(scope="session")
def c_fixtures() -> dict[str, Path]:
    """The C FMUs of tools/c_fmus, built into build/fixtures (where the scenarios expect them)."""
    if shutil.which("gcc") is None:
        pytest.skip("gcc is not installed")
    return load_tool("build_c_fmus").build_c_fmus(FIXTURES)
