"""Everything biouuv writes goes through here: the output folder, atomic files, atomic JSON.

A reader never sees half a file: :func:`write_json_atomic` and :func:`atomic_output` write beside the
target and rename. (Issue 14 adds the one path check for writes and the output-folder lock here.)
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
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(data, fh, indent=2, sort_keys=False, default=_json_default)
        fh.write("\n")
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def _json_default(obj: Any) -> Any:
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "tolist"):
        return obj.tolist()
    return str(obj)
