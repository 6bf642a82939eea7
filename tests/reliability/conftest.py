"""Fixtures of the reliability tests: FMUs that misbehave in each way (built once per session)."""

from __future__ import annotations

from pathlib import Path

import pytest
from reliability_support import build_raw_pythonfmu


@pytest.fixture(scope="session")
def raw_pythonfmu(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A plain pythonfmu FMU whose do_step raises at fail_time (→ fmi2Fatal), without FMU state."""
    return build_raw_pythonfmu(tmp_path_factory.mktemp("raw_pythonfmu"))


@pytest.fixture(scope="session")
def crasher(c_fixtures: dict[str, Path]) -> Path:
    """The C Crasher FMU (mode 0 segfault, 1 hang, 2 Discard, 3 Error, 4 Fatal, 5 NaN at crash_time)."""
    return c_fixtures["Crasher"]
