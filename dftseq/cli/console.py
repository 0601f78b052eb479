"""Consoles and error reporting: one ``error:`` line (plus ``hint:``) on stderr.

Exit codes (uv / ruff / Click convention): 0 ok, 1 a failed run or an internal error,
2 bad input (spec, override, path, corrupt file), 130 interrupted.
"""

from __future__ import annotations

import difflib
import io
import signal
import sys
import traceback
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from typing import NoReturn, TextIO

import typer
from rich.console import Console
from rich.markup import escape

from dftseq.errors import (
    RunInterrupted,
    SpecError,
    StorageError,
    UserError,
    is_filesystem_error,
)

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130


class State:
    """Global options set by the app callback."""

    debug: bool = False
    quiet: bool = False


UNLIMITED = 100_000  # piped (or --wide): tables as wide as their content, never squeezed


class _StrippedLines(io.TextIOBase):
    """A text stream that drops trailing spaces from each line it passes on (piped output
    is not padded to the width of a table or its title)."""

    def __init__(self, target: TextIO) -> None:
        super().__init__()
        self._target, self._pending = target, ""

    def isatty(self) -> bool:
        return False

    def write(self, text: str) -> int:
        self._pending += text
        *lines, self._pending = self._pending.split("\n")
        for line in lines:
            self._target.write(line.rstrip(" ") + "\n")
        return len(text)

    def flush(self) -> None:
        if self._pending:
            self._target.write(self._pending.rstrip(" "))
            self._pending = ""
        self._target.flush()


def out(wide: bool = False) -> Console:
    """Console on stdout: tables and results at the terminal's width; when piped, plain
    text as wide as its content with no trailing spaces. ``wide``: never squeeze."""
    if sys.stdout.isatty():
        console = Console(file=sys.stdout, highlight=False, soft_wrap=False)
    else:
        console = Console(file=_StrippedLines(sys.stdout), highlight=False, soft_wrap=False)
    if wide or not console.is_terminal:
        console.width = UNLIMITED
    return console


def err() -> Console:
    """Console on stderr (progress, errors)."""
    return Console(file=sys.stderr, highlight=False)


def reflow(text: str) -> str:
    """Join the lines of each prose paragraph of a help text, so rich wraps it to the terminal.

    Paragraphs with an indented line (examples) keep their line breaks.
    """
    paragraphs = text.strip("\n").split("\n\n")
    return "\n\n".join(p if any(line[:1].isspace() for line in p.splitlines())
                       else " ".join(line.strip() for line in p.splitlines())
                       for p in paragraphs)


def did_you_mean(word: str, choices: Iterable[str]) -> str | None:
    """``did you mean 'tlearn'?`` for a close match among ``choices`` (difflib), else None."""
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'?" if close else None


@contextmanager
def in_user_words(typed: dict[str, str]) -> Iterator[None]:
    """Blame a spec error on what the user typed: ``typed`` maps an override dftseq made
    (``run.trials=0``) to the user's words (``--trials 0``); the internal key path is
    then left out of the message."""
    try:
        yield
    except SpecError as exc:
        made = (exc.file or "").removeprefix("--set ")
        if exc.file and exc.file.startswith("--set ") and made in typed:
            exc.file, exc.key = typed[made], None
        raise


def print_error(message: str, hint: str | None = None) -> None:
    console = err()
    console.print(f"[bold red]error:[/] {escape(message)}", soft_wrap=True)
    if hint:
        console.print(f"[bold cyan]hint:[/] {escape(hint)}", soft_wrap=True)


def print_note(message: str) -> None:
    err().print(escape(message), soft_wrap=True)


@contextmanager
def python_interrupts() -> Iterator[None]:
    """Ctrl-C raises KeyboardInterrupt inside this block (Python's default handler), for
    commands whose work stops gracefully on it (a study's or report's cells end
    ``interrupted``); outside, the CLI's start-up handler exits at once
    (:mod:`dftseq.cli`)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@contextmanager
def guard() -> Iterator[None]:
    """Turn a UserError into ``error:``/``hint:`` and exit 2; other errors into exit 1.

    With ``--debug`` the traceback is printed as well.
    """
    try:
        yield
    except (typer.Exit, typer.Abort):
        raise
    except UserError as exc:
        if State.debug:
            traceback.print_exc()
        print_error(str(exc), exc.hint)
        raise typer.Exit(EXIT_BAD_INPUT) from None
    except KeyboardInterrupt:
        print_error("interrupted")
        raise typer.Exit(EXIT_INTERRUPTED) from None
    except RunInterrupted as exc:  # a run stopped on a signal; the message says how to go on
        print_error(str(exc), exc.hint)
        raise typer.Exit(EXIT_INTERRUPTED) from None
    except OSError as exc:
        if State.debug:
            traceback.print_exc()
        if not is_filesystem_error(exc):
            _internal_error(exc)
        storage = StorageError.from_os_error(exc)
        print_error(str(storage), storage.hint)
        raise typer.Exit(EXIT_BAD_INPUT) from None
    except Exception as exc:
        if State.debug:
            traceback.print_exc()
        if _from_hdf5(exc):  # a read that no checked path covered: still the file's fault
            print_error(f"cannot read an HDF5 file: {_first_line(exc)}",
                        "the file is damaged or was changed after it was written")
            raise typer.Exit(EXIT_BAD_INPUT) from None
        _internal_error(exc)


def _from_hdf5(exc: BaseException) -> bool:
    """An HDF5 library error raised inside h5py (a damaged file), not a bug of dftseq."""
    if not isinstance(exc, OSError | RuntimeError | KeyError | ValueError):
        return False
    frames = traceback.extract_tb(exc.__traceback__)
    return bool(frames) and "h5py" in frames[-1].filename


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return (text.splitlines()[0] if text else type(exc).__name__)[:200]


def _internal_error(exc: Exception) -> NoReturn:
    print_error(f"internal error: {type(exc).__name__}: {exc}",
                None if State.debug else "rerun with --debug for the traceback")
    raise typer.Exit(EXIT_FAILED) from None
