"""``dftseq demo`` and ``dftseq calibrate``: the youBot world's commands (thin wrappers).

pybullet is imported only when one of these runs (inside ``dftseq.worlds.bullet``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dftseq.cli.console import guard, print_note
from dftseq.errors import UserError

DEMO_EPILOG = (
    "Examples\n\n  dftseq demo runs/<id>\n\n  dftseq demo runs/<id> --out demo/ --seed 3"
)
CALIBRATE_EPILOG = (
    "Examples\n\n  dftseq calibrate tasks/pick_place_bullet.yaml\n\n"
    "  dftseq calibrate tasks/pick_place_bullet.yaml --attempts 10 --out tasks/mine.yaml\n\n"
    "  dftseq train tasks/mine.yaml   # fast abstract experiments on measured probabilities"
)


def demo(
    run_dir: Annotated[Path, typer.Argument(metavar="RUN_DIR", help="A run directory.")],
    out: Annotated[Path | None, typer.Option(help="Directory for the GIF and timeline "
                                             "(default: the run directory).")] = None,
    seed: Annotated[int, typer.Option(min=0, help="Seed of the replayed scene.")] = 0,
) -> None:
    """Replay the run's learned policy in the youBot world: GIF, timeline and field log."""
    with guard():
        from dftseq.worlds.bullet import demo as run_demo

        gif = run_demo(run_dir, out=out, seed=seed)
        print_note(f"wrote {gif}")
        typer.echo(str(gif))


def calibrate(
    task: Annotated[Path, typer.Argument(metavar="TASK.yaml", help="A task with world: bullet.")],
    attempts: Annotated[int, typer.Option(min=1, help="Attempts per (state, behaviour).")] = 4,
    out: Annotated[Path | None, typer.Option(
        help="Where to write the abstract task (default: TASK_calibrated.yaml beside it).")] = None,
    seed: Annotated[int, typer.Option(min=0, help="Root seed of the staged scenes.")] = 0,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing file.")] = False,
) -> None:
    """Measure the failure model in physics and write it as an abstract task.

    Each behaviour is attempted from each stable state; the success rates become the
    abstract task's failure probabilities.
    """
    with guard():
        out = out or task.with_name(f"{task.stem}_calibrated.yaml")
        if out.exists() and not force:
            raise UserError(f"{out} exists", hint="pass --out elsewhere, or --force to replace it")
        from dftseq.worlds.bullet import calibrate as run_calibration

        path = run_calibration(task, attempts, out, seed=seed)
        print_note(f"wrote {path}")
        typer.echo(str(path))


def register(app: typer.Typer) -> None:
    """Add ``demo`` and ``calibrate`` to ``app``."""
    app.command("demo", epilog=DEMO_EPILOG)(demo)
    app.command("calibrate", epilog=CALIBRATE_EPILOG)(calibrate)
