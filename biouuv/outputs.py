"""Everything biouuv writes goes through here: the output folder, atomic files, atomic JSON.

A reader never sees half a file: :func:`write_json_atomic` and :func:`atomic_output` write beside the
target and rename (and remove their temporary file when the write fails, a full disk for instance).
Nothing is written outside the output folder: every file a run writes is named through
:func:`output_path`, which refuses a name that leaves the folder (``..``, an absolute path, a symbolic link
pointing out), and a scenario's plot file names are checked by :func:`plot_file_problem` when it is loaded.
The exclusive lock on an output folder is :mod:`biouuv.output_lock`.
"""

from __future__ import annotations

import contextlib
import json
import os
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any


def output_folder(path: Path, flag: str = "--out") -> Path:
    """Create the results folder ``path`` (and its parents); a ScenarioError (exit 2) naming ``flag`` if the
    OS refuses."""
    from biouuv.scenario import ScenarioError

    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ScenarioError(f"cannot create the results folder {path} ({exc.strerror})", flag) from None
    return path


class OutputWriteError(Exception):
    """A results file could not be written while the run went (a full disk, a file-size limit): the run
    stops (exit 3) with the rows written so far, each whole."""

    def __init__(self, path: Path, exc: OSError):
        self.path = Path(path)
        self.strerror = exc.strerror or str(exc)
        super().__init__(f"cannot write {self.path} ({self.strerror})")


#: the formats a plot may be written in (matplotlib's own names; a plot ``file`` must end in one)
PLOT_SUFFIXES = (".png", ".pdf", ".svg")


def output_path(folder: Path, name: str | Path, flag: str = "--out") -> Path:
    """``folder / name`` for a file biouuv writes, or a ScenarioError (exit 2) naming ``flag`` when that path
    (with every symbolic link followed) lies outside ``folder``, or exists as something other than a regular
    file or a folder (a FIFO, a device)."""
    from biouuv.scenario import ScenarioError

    path = Path(folder) / name
    try:
        inside = path.resolve().is_relative_to(Path(folder).resolve())
    except (OSError, RuntimeError) as exc:  # a symbolic link loop, a name the OS refuses
        raise ScenarioError(f"cannot write {path} ({exc})", flag) from None
    if not inside:
        raise ScenarioError(f"refused to write {path}: it lies outside the results folder {folder}", flag)
    if path.exists() and not (path.is_file() or path.is_dir()):  # a FIFO would block the run, a device…
        raise ScenarioError(f"refused to write {path}: it exists and is not a regular file", flag)
    return path


def plot_file_problem(name: str) -> str | None:
    """What is wrong with a scenario's ``plots[].file`` (a plain file name in ``plots/`` with a known format),
    or None."""
    if not name or name in (".", "..") or any(c in name for c in "/\\\x00") or name.startswith("."):
        return f"'{name}' must be a plain file name (it is written into the results folder's plots/)"
    if not name.lower().endswith(PLOT_SUFFIXES):
        return f"'{name}' must end in one of {', '.join(PLOT_SUFFIXES)} (the format it is written in)"
    return None


@contextlib.contextmanager
def atomic_output(out: Path) -> Iterator[Path]:
    """Yield a temporary path beside ``out``; when the block succeeds it replaces ``out`` (else it is removed)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    partial = out.with_name(f".{out.name}.partial")
    try:
        yield partial
        partial.replace(out)
    finally:
        with contextlib.suppress(FileNotFoundError):
            partial.unlink()


def write_json_atomic(path: Path, data: Any) -> None:
    """Write JSON to a temporary file beside ``path``, then rename: readers never see half a file."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")  # the watchdog writes too
    text = json.dumps(data, indent=2, sort_keys=False, default=_json_default) + "\n"
    try:
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()  # gone already when the rename succeeded; a failed write leaves nothing behind


def _json_default(obj: Any) -> Any:
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "tolist"):
        return obj.tolist()
    return str(obj)
