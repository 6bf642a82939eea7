"""Shared fixtures: the project's FMUs (built once per session, skipped when up to date), the C fixtures,
and the third-party test data beside the project.

Prerequisites are errors, not skips: when gcc is missing, a run that selects any test needing the C
fixtures stops before the first test and says what to install. Only an explicit subset
(``-m "not c_fixtures"``) runs without them. Tests of ``../shared/thirdparty`` (test data written by other
tools, beside the project in CI but not in users' clones) skip with the reason when that folder is absent.
"""

from __future__ import annotations

import contextlib
import fcntl
import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest
from support import FIXTURES, ROOT, THIRDPARTY, load_tool

#: fixtures that need gcc: the C FMUs, and the module that compiles them (their tests get the marker ``c_fixtures``)
C_FIXTURE_NAMES = {"c_fixtures", "c_fmus", "crasher", "build_module", "native_fmus"}
GCC_MISSING = (
    "gcc is not installed, and {n} selected tests need the C test fixtures it builds (tools/c_fmus): "
    "install it (Debian/Ubuntu: apt install gcc; Fedora: dnf install gcc; macOS: xcode-select --install), "
    "or run the explicit subset without them: pytest -m 'not c_fixtures'"
)


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "c_fixtures: needs the C FMU fixtures (gcc)")
    config.addinivalue_line("markers", "thirdparty: reads ../shared/thirdparty (skipped where it is absent)")


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark the tests that need gcc, before ``-m`` deselects."""
    for item in items:
        if C_FIXTURE_NAMES & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.c_fixtures)


@pytest.hookimpl(trylast=True)
def pytest_collection_finish(session: pytest.Session) -> None:
    """After selection: stop with one clear message if a selected test needs gcc and there is none."""
    needing = [item for item in session.items if item.get_closest_marker("c_fixtures")]
    if needing and shutil.which("gcc") is None:
        raise pytest.UsageError(GCC_MISSING.format(n=len(needing)))


@contextlib.contextmanager
def _exclusive(folder: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``folder`` (pytest-xdist workers build the same FMUs: one builds, the others
    then find them up to date)."""
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / ".build.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


@pytest.fixture(scope="session")
def fmu_dir() -> Path:
    """The project's fmus/ folder with every component built from the current sources."""
    from biouuv.build import build

    with _exclusive(ROOT / "fmus"):
        build(None, ROOT / "fmus")
    return ROOT / "fmus"


@pytest.fixture(scope="session")
def native_fmus(fmu_dir: Path) -> dict[str, Path]:
    """The native twins (biouuv build --native) in fmus/native/, built from the current sources: {name: path}."""
    if shutil.which("gcc") is None:
        pytest.fail(GCC_MISSING.format(n="these"), pytrace=False)
    from biouuv.native.build import build_native

    with _exclusive(fmu_dir / "native"):
        return {name: path for name, path, _ in build_native(None, fmu_dir / "native")}


@pytest.fixture(scope="session")
def c_fixtures() -> dict[str, Path]:
    """The C FMUs of tools/c_fmus, built into build/fixtures (where the scenarios expect them)."""
    if shutil.which("gcc") is None:
        pytest.fail(GCC_MISSING.format(n="these"), pytrace=False)
    with _exclusive(FIXTURES):
        return load_tool("build_c_fmus").build_c_fmus(FIXTURES)


@pytest.fixture(scope="session")
def thirdparty() -> Path:
    """``../shared/thirdparty``: FMUs and SSPs written by other tools (its README says what each exercises)."""
    if not THIRDPARTY.is_dir():
        pytest.skip(f"{THIRDPARTY} is absent: the third-party test data lies beside the project in CI only")
    return THIRDPARTY
