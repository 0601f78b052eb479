"""``dftseq tasks``: the tasks bundled with dftseq, each with its one-line description."""

from __future__ import annotations

from typing import Annotated

import typer

from dftseq.cli.console import guard

TASKS_EPILOG = (
    "Examples\n\n  dftseq tasks\n\n  dftseq tasks --paths\n\n  dftseq train pick_place\n\n"
    "  cp \"$(dftseq tasks --paths | grep '/pick_place.yaml$')\" mine.yaml"
)


def tasks(
    paths: Annotated[bool, typer.Option("--paths", help="Print the files' paths only.")] = False,
) -> None:
    """List the bundled tasks: a name works wherever a TASK.yaml path does.

    `dftseq train pick_place` reads the bundled pick_place.yaml (an existing file of that
    name in the working directory takes precedence).
    """
    from dftseq.spec.bundled import bundled_tasks

    with guard():
        found = bundled_tasks()
        if paths:
            for task in found:
                typer.echo(str(task.path))
            return
        width = max(len(t.name) for t in found)
        for task in found:
            typer.echo(f"{task.name:<{width}}  {task.description}")


def register(app: typer.Typer) -> None:
    """Add ``tasks`` to ``app``."""
    app.command("tasks", epilog=TASKS_EPILOG)(tasks)
