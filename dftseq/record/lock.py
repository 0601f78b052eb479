"""``run.lock``: one advisory lock per run directory, held by the process writing it.

``flock`` on a file inside the run directory, whatever HDF5's own file locking does
(``HDF5_USE_FILE_LOCKING=FALSE`` on NFS turns that off): a second ``train --resume`` of
the same run fails at once instead of writing the same ``data.h5``. The lock dies with
its process, so a killed run is never locked.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

from dftseq.errors import UserError

FILENAME = "run.lock"

try:
    import fcntl
except ImportError:  # not POSIX: no advisory locks
    fcntl = None  # type: ignore[assignment]


class RunLock:
    """An exclusive, non-blocking lock on ``run_dir/run.lock`` (created if missing)."""

    def __init__(self, run_dir: Path):
        self.path = Path(run_dir) / FILENAME
        self.fd: int | None = None

    def acquire(self) -> RunLock:
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        if fcntl is not None:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(fd)
                raise UserError(f"{self.path.parent}: another dftseq process is writing this "
                                "run", hint="wait for it to finish, or stop it") from None
        self.fd = fd
        return self

    def release(self) -> None:
        if self.fd is not None:
            with contextlib.suppress(OSError):
                os.close(self.fd)  # closing releases the flock
            self.fd = None

    def __enter__(self) -> RunLock:
        return self.acquire()

    def __exit__(self, *exc: object) -> None:
        self.release()


def is_locked(run_dir: Path) -> bool:
    """Whether a live process holds the run's lock (``False`` without a lock file)."""
    path = Path(run_dir) / FILENAME
    if fcntl is None or not path.is_file():
        return False
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except OSError:
        return True
    finally:
        os.close(fd)
    return False
