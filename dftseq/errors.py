"""Project error types: user mistakes carry enough context for one clear CLI line.

The CLI turns a :class:`UserError` into ``error: <message>`` (plus ``hint: ...``) on
stderr and exit code 2. Programming errors are ordinary exceptions and keep their
tracebacks.
"""

from __future__ import annotations

import errno
import os
import re
from dataclasses import dataclass

# an unwritable or full place is the user's to fix (exit 2), not an internal error
FILESYSTEM_ERRNOS = frozenset({errno.EACCES, errno.EPERM, errno.EROFS, errno.ENOSPC,
                               errno.EDQUOT, errno.EFBIG})
_H5_ERRNO = re.compile(r"errno = (\d+)")


class DftseqError(Exception):
    """Base class of every error dftseq raises on purpose."""


@dataclass(eq=False)  # exceptions compare and hash by identity
class UserError(DftseqError):
    """Bad input from the user (spec, override, path, corrupt file): exit code 2."""

    message: str
    hint: str | None = None

    def __post_init__(self) -> None:
        super().__init__(self.message)

    def __str__(self) -> str:
        return self.message


@dataclass(eq=False)  # exceptions compare and hash by identity
class SpecError(UserError):
    """A task spec problem, located at ``file:line:col`` and a dotted key path."""

    file: str | None = None
    line: int | None = None  # 1-based
    col: int | None = None  # 1-based
    key: str | None = None  # dotted key path, e.g. "learner.alpha"

    def __str__(self) -> str:
        where = ""
        if self.file:
            where = self.file
            if self.line is not None:
                where += f":{self.line}"
                if self.col is not None:
                    where += f":{self.col}"
            where += ": "
        key = f"{self.key}: " if self.key else ""
        return f"{where}{key}{self.message}"


def os_errno(exc: BaseException) -> int | None:
    """The errno of an OSError, also when h5py only names it in its message (h5py raises
    ``RuntimeError`` or ``OSError`` with ``errno = 28`` in the text for a failed write)."""
    if isinstance(exc, OSError) and exc.errno is not None:
        return exc.errno
    if not isinstance(exc, OSError | RuntimeError):
        return None
    match = _H5_ERRNO.search(str(exc))
    return int(match.group(1)) if match else None


def is_filesystem_error(exc: BaseException) -> bool:
    """A full disk, a quota, a size limit, no permission, a read-only file system."""
    return os_errno(exc) in FILESYSTEM_ERRNOS


@dataclass(eq=False)
class StorageError(UserError):
    """Writing failed for a reason of the file system (``path: errno text``): exit 2."""

    @classmethod
    def from_os_error(cls, exc: BaseException, path: str | os.PathLike[str] | None = None
                      ) -> UserError:
        """``path: errno text`` for a file-system error (an OSError, or h5py's wording)."""
        code = os_errno(exc)
        where = path or getattr(exc, "filename", None)
        text = getattr(exc, "strerror", None) or (os.strerror(code) if code is not None
                                                  else str(exc))
        message = f"{where}: {text}" if where else text
        return cls(message, hint="check the free space and permissions there, or write "
                   "elsewhere")


class RunInterrupted(DftseqError):
    """Raised inside a run when SIGINT/SIGTERM asked it to stop (exit code 130); ``hint``
    (optional) says how to continue."""

    def __init__(self, message: str, hint: str | None = None) -> None:
        super().__init__(message)
        self.hint = hint
