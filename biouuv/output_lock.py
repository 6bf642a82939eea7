"""The exclusive lock on an output folder: one run writes a results folder at a time.

``OUT/.biouuv.lock`` is locked with ``flock(LOCK_EX | LOCK_NB)`` for the whole run and names its owner (pid,
host, start time, command line); a second run on the same folder is refused before it writes anything (exit
2) with that owner in the message. The operating system releases the lock when the process ends, however it
ends (a crash, ``os._exit``, SIGKILL), so a lock file left behind never blocks a later run; the file is kept
(removing it would let two runs lock two different files of the same name).

The lock file also holds a reserve of disk space (:data:`RESERVE_BYTES` of zeros after the owner's line):
when the disk fills while stepping, :meth:`OutputLock.release_reserve` truncates it so that the final,
honest ``summary.json`` still fits. Creating the lock is also the first write into the folder: a read-only
or full folder is refused here, before the FMUs run.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import socket
import sys
import time
from pathlib import Path

LOCK_NAME = ".biouuv.lock"
#: disk space kept for the final summary.json by default (a run sizes it from its summary)
RESERVE_BYTES = 64 * 1024


class OutputLock:
    """The lock on one output folder (a context manager; see the module docstring)."""

    def __init__(self, folder: Path, flag: str = "--out", reserve: int = RESERVE_BYTES):
        self.folder = Path(folder)
        self.flag = flag
        self.reserve = reserve
        self._fd: int | None = None
        self._owner = b""

    def acquire(self) -> OutputLock:
        """Lock the folder, or raise a ScenarioError (exit 2) naming the run that holds it, or what the OS
        refused (a read-only folder, no space)."""
        from biouuv.outputs import output_path
        from biouuv.scenario import ScenarioError

        path = output_path(self.folder, LOCK_NAME, self.flag)
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o644)
        except OSError as exc:
            raise ScenarioError(
                f"cannot write in the results folder {self.folder} ({exc.strerror})", self.flag
            ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            owner = os.pread(fd, 4096, 0).split(b"\0", 1)[0].decode("utf-8", "replace").strip()
            os.close(fd)
            raise ScenarioError(
                f"the results folder {self.folder} is in use by another run ({owner or 'owner unknown'}); "
                "wait for it to finish or choose another --out",
                self.flag,
            ) from None
        self._owner = (
            f"pid {os.getpid()} on {socket.gethostname()}, started {time.strftime('%Y-%m-%d %H:%M:%S')}: "
            f"{' '.join(sys.argv)[:300]}\n"
        ).encode()
        try:
            os.ftruncate(fd, 0)
            _write_all(fd, self._owner + b"\0" * self.reserve)
            os.fsync(fd)
        except OSError as exc:
            with contextlib.suppress(OSError):
                os.ftruncate(fd, 0)
            os.close(fd)
            raise ScenarioError(
                f"cannot write in the results folder {self.folder} ({exc.strerror}; a run needs at least "
                f"{-(-self.reserve // 1024)} kB free)",
                self.flag,
            ) from None
        self._fd = fd
        return self

    def release_reserve(self) -> None:
        """Give the reserved space back to the file system (for the final summary on a full disk)."""
        if self._fd is not None:
            with contextlib.suppress(OSError):
                os.ftruncate(self._fd, len(self._owner))

    def release(self) -> None:
        """Unlock (the file stays, holding only its last owner's line)."""
        if self._fd is not None:
            self.release_reserve()
            os.close(self._fd)  # closing the last descriptor releases the flock
            self._fd = None

    def __enter__(self) -> OutputLock:
        return self.acquire()

    def __exit__(self, *exc_info: object) -> None:
        self.release()


def _write_all(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view) :]
