"""``run.lock``: an advisory lock the process driving a run holds until it ends or dies.

The kernel releases an ``flock`` exactly when the last descriptor of the holder closes,
which a killed process does as it exits, so "is the lock held?" answers "is a process
still driving this run?" without racing the process's death (a pid can still look alive
while a killed process exits, and can be reused afterwards). The file is created already
locked (locked under a temporary name, then renamed), so nobody ever sees it unheld
while its run is live. Without ``fcntl`` (not POSIX) every function is a no-op.
"""

from __future__ import annotations

import os
from pathlib import Path

from dftseq.record import manifest as M

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None  # type: ignore[assignment]

LOCK_FILE = "run.lock"


class RunLock:
    """An exclusive lock on ``<run_dir>/run.lock``; :meth:`release` is idempotent."""

    def __init__(self, fd: int | None):
        self.fd = fd

    @classmethod
    def take(cls, run_dir: Path) -> RunLock | None:
        """Lock ``run_dir``'s lock file (creating it locked); ``None`` if another live
        process holds it."""
        if fcntl is None:
            return cls(None)
        path = Path(run_dir) / LOCK_FILE
        if path.exists():
            fd = os.open(path, os.O_RDWR)
            if not _lock(fd, fcntl.LOCK_EX):
                os.close(fd)
                return None
            return cls(fd)
        tmp = path.with_name(f".{LOCK_FILE}.{os.getpid()}")
        fd = os.open(tmp, os.O_CREAT | os.O_WRONLY | os.O_TRUNC, 0o644)
        fcntl.flock(fd, fcntl.LOCK_EX)  # a fresh file: nobody else can hold it
        os.write(fd, f"{os.getpid()}\n".encode())
        os.replace(tmp, path)
        return cls(fd)

    def release(self) -> None:
        if self.fd is not None:
            os.close(self.fd)  # closing the descriptor releases the flock
            self.fd = None

    def __del__(self) -> None:
        self.release()


def still_running(run_dir: Path, status: str) -> bool:
    """Whether a run whose :func:`~dftseq.record.manifest.effective_status` is ``status``
    is really still driven by a process: its lock decides when it has one."""
    return status == M.RUNNING and held(run_dir) is not False


def held(run_dir: Path) -> bool | None:
    """``True`` if a live process holds ``run_dir``'s lock, ``False`` if its holder is
    gone, ``None`` if the run has no lock file (made before locks, or no ``fcntl``)."""
    if fcntl is None:
        return None
    try:
        fd = os.open(Path(run_dir) / LOCK_FILE, os.O_RDONLY)
    except FileNotFoundError:
        return None
    try:
        free = _lock(fd, fcntl.LOCK_SH)
        return not free
    finally:
        os.close(fd)  # also drops the shared lock just taken


def _lock(fd: int, kind: int) -> bool:
    try:
        fcntl.flock(fd, kind | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    return True
