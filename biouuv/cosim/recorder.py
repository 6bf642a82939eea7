"""Streamed results: ``results.csv`` written in blocks while the run goes (an observer of the loop).

Rows are buffered in a preallocated numpy block; a full block is formatted, written and flushed, so the
file on disk always holds every row up to the last completed block, and memory does not grow with the
run's length. Numbers are written with Python's shortest round-trip ``repr``, so the same run gives a
byte-identical file. Block listeners (the checks) receive each block as arrays before it is written.

Rows are appended only for completed communication points, so after a failure the file holds every
recorded row up to the last good one. A flush holds a lock: the watchdog thread may flush what is
buffered while the main thread is stuck inside an FMU (:meth:`CsvRecorder.flush` is safe to call from
there; :meth:`append` is only ever called by the stepping loop).
"""

from __future__ import annotations

import csv
import io
import threading
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

BlockListener = Callable[[np.ndarray, np.ndarray], None]  # (times, block[rows, columns])
#: the (folded) FMI types recorded as text: quoted in the CSV, NaN in the numeric blocks the checks see
TEXT_TYPES = ("String", "Binary")


class CsvRecorder:
    """``time`` plus one column per recorded signal, streamed to ``path``; ``text_columns`` (indices into
    ``columns``) hold strings, written quoted (RFC 4180, as the csv module writes them)."""

    def __init__(self, path: Path, columns: Sequence[str], block_rows: int = 512, text_columns: Sequence[int] = ()):
        self.path = Path(path)
        self.columns = list(columns)
        self.text_columns = list(text_columns)
        self._texts: list[dict[int, str] | None] = [None] * block_rows
        self.block = np.empty((block_rows, len(self.columns)))
        self.times = np.empty(block_rows)
        self.rows = 0
        self.rows_written = 0
        self.last_time: float | None = None
        self.last_written: float | None = None  # time of the last row on disk
        self.listeners: list[BlockListener] = []
        self._pending_times: list[np.ndarray] = []  # rows written but not yet given to the listeners
        self._pending_block: list[np.ndarray] = []
        self._pending_rows = 0
        self._lock = threading.Lock()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "w", encoding="utf-8", newline="")  # noqa: SIM115 - closed in close()
        header = io.StringIO()
        csv.writer(header, lineterminator="\n").writerow(["time", *self.columns])
        self._file.write(header.getvalue())
        self._file.flush()

    def append(self, t: float, row: Sequence[float], texts: dict[int, str] | None = None) -> None:
        """Buffer one row (``row`` in column order; ``texts``: the text columns' values by column)."""
        i = self.rows
        self.times[i] = t
        self.block[i] = row
        if self.text_columns:
            self._texts[i] = texts
        self.rows = i + 1
        self.last_time = t
        if self.rows == len(self.times):
            self.flush()

    def flush(self) -> None:
        """Hand the buffered rows to the listeners, then write and flush them (to the OS)."""
        with self._lock:
            n = self.rows
            if n == 0 or self._file.closed:
                return
            times, block = self.times[:n], self.block[:n]
            self._feed_listeners(times, block, final=False)
            if self.text_columns:
                text = self._format_with_texts(times.tolist(), block.tolist())
            else:
                text = "".join(
                    repr(float(t)) + "," + ",".join(map(repr, r)) + "\n" if len(r) else repr(float(t)) + "\n"
                    for t, r in zip(times.tolist(), block.tolist(), strict=True)
                )
            self._file.write(text)
            self._file.flush()
            self.rows_written += n
            self.last_written = float(times[-1])
            self.rows = 0

    def _format_with_texts(self, times: list[float], rows: list[list[float]]) -> str:
        """Rows with text columns: numbers as ``repr``, texts quoted by the csv module."""
        lines = []
        for i, (t, row) in enumerate(zip(times, rows, strict=True)):
            cells = [repr(float(t)), *map(repr, row)]
            texts = self._texts[i] or {}
            for column in self.text_columns:
                value = texts.get(column)
                cells[column + 1] = "" if value is None else _quoted(str(value))
            lines.append(",".join(cells) + "\n")
        return "".join(lines)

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
        """Flush what is buffered and close the file (safe to call twice)."""
        if self._file.closed:
            return
        try:
            self.flush()
            self._feed_listeners(self.times[:0], self.block[:0], final=True)
        finally:
            self._file.close()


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
