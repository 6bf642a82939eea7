"""Streamed results: ``results.csv`` written row by row while the run goes (an observer of the loop).

Each row is written to the operating system as soon as its communication point is complete (one
``write``), so whatever ends the process — a crash or ``os._exit`` inside an in-process FMU, SIGKILL — the
file holds every row up to the last completed point. A write that fails (a full disk, a file-size limit) is
undone to the last whole row (``ftruncate``) and raised as :class:`~biouuv.outputs.OutputWriteError`: the
file never ends in half a row.

Numbers are written as their shortest round-trip decimal (the fewest digits that read back to the same double,
the digits Python's ``repr`` gives), so the file holds every value exactly and the same run gives a
byte-identical file. The row is formatted by orjson's numpy writer in one call (≈ 2 µs for 50 numbers against
≈ 33 µs for ``repr`` of each, ``tools/bench_recorder.py --split``); its spelling differs from ``repr`` only in
the exponent (``1e-6``, not ``1e-06``) and in writing 1e-5 ≤ |x| < 1e-4 positionally (``0.00002143``);
``tests/platform/test_recorder_format.py`` checks exactness and that spelling. A row holding NaN or ±inf, which
JSON cannot spell, is written with ``repr`` (``nan``, ``inf``).

Rows are also buffered in a preallocated numpy block for the block listeners (the checks), which receive
each block as arrays; memory does not grow with the run's length. A flush (handing the buffered rows to the
listeners) holds a lock: the watchdog thread may flush while the main thread is stuck inside an FMU
(:meth:`CsvRecorder.flush` is safe to call from there; :meth:`append` is only ever called by the stepping
loop).
"""

from __future__ import annotations

import csv
import io
import os
import threading
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import orjson

from biouuv.outputs import OutputWriteError

BlockListener = Callable[[np.ndarray, np.ndarray], None]  # (times, block[rows, columns])
#: the (folded) FMI types recorded as text: quoted in the CSV, NaN in the numeric blocks the checks see
TEXT_TYPES = ("String", "Binary")
_NUMPY = orjson.OPT_SERIALIZE_NUMPY


def format_numbers(values: np.ndarray) -> bytes:
    """``values`` (a C-contiguous float64 vector) as comma-separated shortest round-trip decimals, no newline
    (module docstring: orjson's spelling; NaN and ±inf as ``repr`` spells them)."""
    text = orjson.dumps(values, option=_NUMPY)
    if b"null" in text:  # NaN or ±inf: JSON has no spelling for them
        return ",".join(map(repr, values.tolist())).encode("ascii")
    return text[1:-1]


class CsvRecorder:
    """``time`` plus one column per recorded signal, streamed to ``path``; ``text_columns`` (indices into
    ``columns``) hold strings, written quoted (RFC 4180, as the csv module writes them)."""

    def __init__(self, path: Path, columns: Sequence[str], block_rows: int = 512, text_columns: Sequence[int] = ()):
        self.path = Path(path)
        self.columns = list(columns)
        self.text_columns = list(text_columns)
        self._text_cells = [c + 1 for c in self.text_columns]  # in a line, after the time
        # one row of the file per row of _lines (time first), so a row is formatted in one call; times and block
        # are views of it for the listeners
        self._lines = np.empty((block_rows, 1 + len(self.columns)))
        self.times = self._lines[:, 0]
        self.block = self._lines[:, 1:]
        self.rows = 0
        self.rows_written = 0
        self.last_time: float | None = None
        self.last_written: float | None = None  # time of the last row on disk
        self.listeners: list[BlockListener] = []
        self._pending_times: list[np.ndarray] = []  # rows written but not yet given to the listeners
        self._pending_block: list[np.ndarray] = []
        self._pending_rows = 0
        self._lock = threading.Lock()
        self._size = 0  # bytes of whole rows on disk
        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self._fd: int | None = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_CLOEXEC, 0o644)
        except OSError as exc:
            raise OutputWriteError(self.path, exc) from None
        header = io.StringIO()
        csv.writer(header, lineterminator="\n").writerow(["time", *self.columns])
        self._write(header.getvalue().encode("utf-8"))

    @property
    def closed(self) -> bool:
        return self._fd is None

    def _write(self, data: bytes) -> None:
        """Write ``data`` whole, or undo it to the last whole row and raise OutputWriteError."""
        fd = self._fd
        if fd is None:
            return
        view = memoryview(data)
        try:
            while view:
                view = view[os.write(fd, view) :]
        except OSError as exc:
            try:
                os.ftruncate(fd, self._size)
                os.lseek(fd, self._size, os.SEEK_SET)
            except OSError:  # pragma: no cover - the file is gone or the disk is read-only now
                pass
            raise OutputWriteError(self.path, exc) from None
        self._size += len(data)

    def append(self, t: float, row: Sequence[float], texts: dict[int, str] | None = None) -> None:
        """Write one row (``row`` in column order; ``texts``: the text columns' values by column) and buffer
        it for the listeners."""
        with self._lock:
            i = self.rows
            self.times[i] = t
            self.block[i] = row
            if self.text_columns:  # their cells hold NaN in the block: format zeros there, then put the texts in
                numbers = self._lines[i].copy()
                numbers[self._text_cells] = 0.0
                cells = format_numbers(numbers).split(b",")
                for column in self.text_columns:
                    value = (texts or {}).get(column)
                    cells[column + 1] = b"" if value is None else _quoted(str(value)).encode("utf-8")
                line = b",".join(cells)
            else:
                line = format_numbers(self._lines[i])
            self._write(line + b"\n")  # raises before the row counts: not on disk
            self.rows = i + 1
            self.rows_written += 1
            self.last_time = self.last_written = float(t)
        if self.rows == len(self.times):
            self.flush()

    def flush(self) -> None:
        """Hand the buffered rows (already on disk) to the listeners."""
        with self._lock:
            n = self.rows
            if n == 0:
                return
            self._feed_listeners(self.times[:n], self.block[:n], final=False)
            self.rows = 0

    def _feed_listeners(self, times: np.ndarray, block: np.ndarray, final: bool) -> None:
        """Give the listeners the rows in chunks of exactly ``block_rows`` (and the remainder at the end),
        whatever the flushes were: the checks' sums then do not depend on when the file was flushed, so the
        same run gives the same check values to the last bit."""
        if not self.listeners:
            return
        if len(times):
            self._pending_times.append(times.copy())
            self._pending_block.append(block.copy())
            self._pending_rows += len(times)
        size = len(self.times)
        while self._pending_rows >= size or (final and self._pending_rows):
            all_times = np.concatenate(self._pending_times)
            all_block = np.concatenate(self._pending_block)
            take = min(size, len(all_times))
            for listener in self.listeners:
                listener(all_times[:take], all_block[:take])
            self._pending_times = [all_times[take:]]
            self._pending_block = [all_block[take:]]
            self._pending_rows = len(all_times) - take

    def close(self) -> None:
        """Hand the last rows to the listeners and close the file (safe to call twice)."""
        if self._fd is None:
            return
        try:
            self.flush()
            self._feed_listeners(self.times[:0], self.block[:0], final=True)
        finally:
            os.close(self._fd)
            self._fd = None


def _quoted(text: str) -> str:
    """``text`` as one quoted CSV field (RFC 4180: inner quotes doubled)."""
    return '"' + text.replace('"', '""') + '"'


def read_results(path: Path, columns: Sequence[str] | None = None) -> dict[str, np.ndarray]:
    """Read ``results.csv`` back: {"time": array, column: array, ...} (only ``columns`` if given); a text
    column (strings, binaries) comes back as an array of ``str``."""
    with open(path, encoding="utf-8", newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        wanted = header if columns is None else ["time", *columns]
        missing = [c for c in wanted if c not in header]
        if missing:
            raise KeyError(f"{path}: no column(s) {missing}")
        usecols = [header.index(c) for c in wanted]
        cells: list[list[str]] = [[] for _ in usecols]
        for row in reader:
            for j, i in enumerate(usecols):
                cells[j].append(row[i])
    result = {}
    for name, column in zip(wanted, cells, strict=True):
        try:
            result[name] = np.array(column, dtype=float)
        except ValueError:
            result[name] = np.array(column, dtype=str)
    return result
