"""Consoles and error reporting: one ``error:`` line (plus ``hint:``) on stderr.

Exit codes (uv / ruff / Click convention): 0 ok, 1 a failed run or an internal error,
2 bad input (spec, override, path, corrupt file), 130 interrupted.
"""

from __future__ import annotations

import sys
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from typing import NoReturn

import typer
from rich.console import Console
from rich.markup import escape

from dftseq.errors import StorageError, UserError, is_filesystem_error

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130


class State:
    """Global options set by the app callback."""

    debug: bool = False
    quiet: bool = False


PIPE_WIDTH = 200  # tables are as wide as their content; do not squeeze them when piped


def out() -> Console:
    """Console on stdout (tables, results; plain text when piped)."""
    console = Console(file=sys.stdout, highlight=False, soft_wrap=False)
    if not console.is_terminal:
        console.width = PIPE_WIDTH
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


def print_error(message: str, hint: str | None = None) -> None:
    console = err()
    console.print(f"[bold red]error:[/] {escape(message)}", soft_wrap=True)
    if hint:
        console.print(f"[bold cyan]hint:[/] {escape(hint)}", soft_wrap=True)


def print_note(message: str) -> None:
    err().print(escape(message), soft_wrap=True)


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
        _internal_error(exc)


def _internal_error(exc: Exception) -> NoReturn:
    print_error(f"internal error: {type(exc).__name__}: {exc}",
                None if State.debug else "rerun with --debug for the traceback")
    raise typer.Exit(EXIT_FAILED) from None
