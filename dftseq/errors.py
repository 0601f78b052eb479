"""Project error types: user mistakes carry enough context for one clear CLI line.

The CLI turns a :class:`UserError` into ``error: <message>`` (plus ``hint: ...``) on
stderr and exit code 2. Programming errors are ordinary exceptions and keep their
tracebacks.
"""

from __future__ import annotations

from dataclasses import dataclass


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


class RunInterrupted(DftseqError):
    """Raised inside a run when SIGINT/SIGTERM asked it to stop (exit code 130)."""
