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


class CsvRecorder:
    """``time`` plus one column per recorded signal, streamed to ``path``."""

    def __init__(self, path: Path, columns: Sequence[str], block_rows: int = 512):
        self.path = Path(path)
        self.columns = list(columns)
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

    def append(self, t: float, row: Sequence[float]) -> None:
        """Buffer one row (``row`` in column order)."""
        i = self.rows
        self.times[i] = t
        self.block[i] = row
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
            text = "".join(
                repr(float(t)) + "," + ",".join(map(repr, r)) + "\n" if len(r) else repr(float(t)) + "\n"
                for t, r in zip(times.tolist(), block.tolist(), strict=True)
            )
            self._file.write(text)
            self._file.flush()
            self.rows_written += n
            self.last_written = float(times[-1])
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
        """Flush what is buffered and close the file (safe to call twice)."""
        if self._file.closed:
            return
        try:
            self.flush()
            self._feed_listeners(self.times[:0], self.block[:0], final=True)
        finally:
            self._file.close()


def read_results(path: Path, columns: Sequence[str] | None = None) -> dict[str, np.ndarray]:
    """Read ``results.csv`` back: {"time": array, column: array, ...} (only ``columns`` if given)."""
    with open(path, encoding="utf-8", newline="") as fh:
        header = next(csv.reader(fh))
    wanted = header if columns is None else ["time", *columns]
    missing = [c for c in wanted if c not in header]
    if missing:
        raise KeyError(f"{path}: no column(s) {missing}")
    usecols = [header.index(c) for c in wanted]
    data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=usecols, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(wanted)}
