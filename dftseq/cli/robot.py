"""``dftseq demo``, ``dftseq evaluate`` and ``dftseq calibrate``: the youBot world's commands
(thin wrappers).

pybullet is imported only when one of these runs (inside ``dftseq.bullet``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from dftseq.cli.console import State, err, guard, out, print_note
from dftseq.errors import UserError

DEMO_EPILOG = (
    "Examples\n\n  dftseq demo runs/<id>\n\n  dftseq demo runs/<id> --out demo/ --seed 3\n\n"
    "  dftseq demo runs/<id> --perturb floor --reset none\n\n  dftseq demo runs/<id> --gui"
)
EVALUATE_EPILOG = (
    "Examples\n\n  dftseq evaluate runs/<id>\n\n"
    "  dftseq evaluate runs/<id> --perturb all --episodes 50 --seed 1\n\n"
    "  dftseq evaluate pick_place_bullet --scripted --episodes 10"
)
CALIBRATE_EPILOG = (
    "Examples\n\n  dftseq calibrate pick_place_bullet\n\n"
    "  dftseq calibrate pick_place_bullet --attempts 10 --out mine.yaml\n\n"
    "  dftseq train mine   # fast abstract experiments on measured probabilities"
)


def demo(
    run_dir: Annotated[Path, typer.Argument(metavar="RUN_DIR", help="A run directory.")],
    out: Annotated[Path | None, typer.Option(help="Directory for the GIF and timeline "
                                             "(default: the run directory).")] = None,
    seed: Annotated[int, typer.Option(min=0, help="Seed of the replayed scene.")] = 0,
    video: Annotated[bool, typer.Option(
        help="Also write demo.mp4 (needs imageio-ffmpeg or ffmpeg).")] = True,
    gui: Annotated[bool, typer.Option(
        "--gui", help="Watch the replay in pybullet's window instead (needs a display).")] = False,
    perturb: Annotated[str, typer.Option(
        help="Perturb the replay as `dftseq evaluate` does: none, push, drop, noise, "
        "container, slip, blackout, distractor, floor or all.")] = "none",
    reset: Annotated[str | None, typer.Option(
        help="What a failure puts back: scene (the paper's), robot or none \\[default: the "
        "run's bullet.reset].")] = None,
    trial: Annotated[int, typer.Option(min=0, help="Whose learned values: the run's trial N "
                                       "(its seed stream N).")] = 0,
) -> None:
    """Replay the run's learned policy in the youBot world: a multi-panel GIF (scene, robot
    camera with the perceptual peak, perceptual field, EB node outputs), MP4, timeline and
    field log."""
    with guard():
        if gui:
            if not os.environ.get("DISPLAY"):  # before pybullet starts
                raise UserError("--gui: no display to open pybullet's window on (DISPLAY is "
                                "not set)", hint="run `dftseq demo RUN_DIR` without --gui to "
                                "write the GIF")
            from dftseq.bullet.replay import gui as run_gui

            deposited = run_gui(run_dir, seed=seed, trial=trial)
            print_note("target deposited" if deposited else "no deposit")
            return
        from dftseq.bullet import demo as run_demo

        gif = run_demo(run_dir, out=out, seed=seed, video=video, perturb=perturb,
                       reset=reset, trial=trial)
        mp4 = gif.with_suffix(".mp4")
        print_note(f"wrote {gif}" + (f" and {mp4.name}" if video and mp4.is_file() else ""))
        if video and not mp4.is_file():
            print_note("no MP4: install imageio-ffmpeg (pip install 'dftseq[video]') or ffmpeg")
        typer.echo(str(gif))


def evaluate(
    run_dir: Annotated[Path, typer.Argument(
        metavar="RUN_DIR", help="A physics run directory (or, with --scripted, a task file).")],
    episodes: Annotated[int, typer.Option(help="Episodes, each on a fresh random scene.")] = 50,
    perturb: Annotated[str, typer.Option(
        help="none, push (the block moves during approach), drop (the block is pulled out "
        "during transport), noise (camera, depth and IR noise, odometry drift), container "
        "(moved late, near the deposit), slip (the block's friction drops mid-carry), "
        "blackout (camera dark for 2 s), distractor (a second block of the target colour), "
        "floor (the block knocked to the floor mid-approach) or all.")] = "none",
    reset: Annotated[str | None, typer.Option(
        help="What a failure puts back: scene (the paper's), robot or none \\[default: the "
        "task's bullet.reset].")] = None,
    seed: Annotated[int, typer.Option(min=0, help="Root seed of the episodes' scenes.")] = 0,
    scripted: Annotated[bool, typer.Option(
        "--scripted", help="Run the task's sequence instead of a learned policy.")] = False,
    max_restarts: Annotated[int, typer.Option(
        min=0, help="Failures allowed per episode before it ends (each one a restart).")] = 3,
    out_dir: Annotated[Path | None, typer.Option(
        "--out", help="Where the evaluate/ results go (default: RUN_DIR/evaluate, or "
        "./evaluate for a task file).")] = None,
    trial: Annotated[int, typer.Option(min=0, help="Whose learned values: the run's trial N "
                                       "(its seed stream N).")] = 0,
) -> None:
    """Measure a policy's robustness in physics: deposit rate, episode time, failures and
    recoveries, with Wilson 95 % intervals; writes summary.json and events.h5."""
    with guard():
        from dftseq.bullet.evaluate import evaluate as run_evaluation

        with EpisodeProgress(episodes) as bar:
            path, summary = run_evaluation(run_dir, episodes, perturb, seed, scripted,
                                           out_dir, max_restarts, progress=bar, reset=reset,
                                           trial=trial)
        out().print(evaluation_table(summary))
        print_note(f"wrote {path}")
        typer.echo(str(path))


class EpisodeProgress:
    """Episodes done (with deposits so far) on stderr, when it is a terminal."""

    def __init__(self, total: int) -> None:
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
        )

        console = err()
        self.bar = Progress(TextColumn("[bold]evaluate"), BarColumn(bar_width=24),
                            MofNCompleteColumn(), TimeElapsedColumn(),
                            TextColumn("deposits [bold]{task.fields[dep]}"), console=console,
                            disable=State.quiet or not console.is_terminal)
        self.task = self.bar.add_task("evaluate", total=total, dep=0)
        self.deposits = 0

    def __enter__(self) -> EpisodeProgress:
        self.bar.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.bar.stop()

    def __call__(self, episode) -> None:
        self.deposits += int(episode.deposited)
        self.bar.update(self.task, advance=1, dep=self.deposits)


def _rate(r: dict) -> str:
    if r["rate"] is None:
        return "-"
    lo, hi = r["ci95"]
    return f"{r['count']}/{r['of']} = {100 * r['rate']:.0f} %  [{100 * lo:.0f}, {100 * hi:.0f}]"


def evaluation_table(s: dict) -> Table:
    """The figures of one evaluation (rates with Wilson 95 % intervals)."""
    whose = f" (trial {s['trial']})" if s.get("trial") else ""
    title = (f"evaluate {s['policy']} policy{whose}, perturb {s['perturb']}, reset "
             f"{s.get('reset', 'scene')}, {s['episodes']} episodes, seed {s['seed']}")
    table = Table(title=title, show_header=False, title_justify="left")
    table.add_column("", style="bold")
    table.add_column("")
    n = s["max_restarts"]
    table.add_row(f"deposit within {n} restarts [95 % CI]", _rate(s["deposit"]))
    table.add_row("deposit without restart", _rate(s["deposit_without_restart"]))
    if "deposit_first_try" in s:
        table.add_row("  with no failure", _rate(s["deposit_first_try"]))
        table.add_row("  after failures, no reset", _rate(s["deposit_recovered_without_reset"]))
        table.add_row("  after a reset", _rate(s["deposit_after_reset"]))
        table.add_row("silent failures (no deposit, no CoD)", str(s["silent"]["count"]))
    t = s["episode_time_s"]
    table.add_row("episode time (simulated, mean ± sd)", f"{t['mean']:.1f} ± {t['sd']:.1f} s")
    f = s["failures"]
    table.add_row("failures occurred (episodes)",
                  f"{f['occurred']} ({f['episodes_with_failure']} episodes)")
    causes = ", ".join(f"{k} {v}" for k, v in f.get("by_cause", {}).items())
    table.add_row("failures by cause", causes or "-")
    table.add_row("episodes recovered after a failure", _rate(f["recovered"]))
    r = s["restarts"]
    table.add_row("restarts (total, max per episode)", f"{r['total']}, {r['max']}")
    applied = ", ".join(f"{k} {v}" for k, v in s["perturbations_applied"].items() if v)
    table.add_row("perturbations applied", applied or "-")
    table.add_row("wall / CPU time", f"{s['wall_s']:.0f} s / {s['cpu_s']:.0f} s")
    return table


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
        from dftseq.bullet import calibrate as run_calibration

        path = run_calibration(task, attempts, out, seed=seed)
        print_note(f"wrote {path}")
        typer.echo(str(path))


def register(app: typer.Typer) -> None:
    """Add ``demo``, ``evaluate`` and ``calibrate`` to ``app``."""
    app.command("demo", epilog=DEMO_EPILOG)(demo)
    app.command("evaluate", epilog=EVALUATE_EPILOG)(evaluate)
    app.command("calibrate", epilog=CALIBRATE_EPILOG)(calibrate)
