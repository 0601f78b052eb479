"""``dftseq sweep`` and ``dftseq reproduce``: thin typer commands over the sweep and
report functions. ``register(app)`` adds them to the main typer app."""

from __future__ import annotations

import signal
from pathlib import Path

import typer
from rich.markup import escape

from dftseq.cli.cluster import (
    DEFAULT_TIMEOUT_S,
    ConnectTimeoutOpt,
    TlsCaOpt,
    TlsCertOpt,
    TlsKeyOpt,
    scheduler_from,
)
from dftseq.cli.console import EXIT_INTERRUPTED, State, err, guard, in_user_words, python_interrupts
from dftseq.cli.console import out as out_console
from dftseq.errors import UserError

SWEEP_HELP = """Run a parameter grid: each combination of the --grid values is one cell.

Each cell is a normal run directory inside one sweep directory.

Cells run on all local cores by default, or on a Dask cluster with --scheduler.
Rerunning the same command (or --resume SWEEP_DIR) runs only the cells that are
missing or unfinished. Every cell uses the same root seed, so a cell equals
`dftseq train TASK --set KEY=VALUE ...` with its values.

Examples:

  dftseq sweep pick_place --grid learner.alpha=0.05,0.1 \\
      --grid reward.shaping.enabled=true,false \\
      --grid learner.kind=tlearn,sarsa --trials 100

  dftseq sweep pick_place --grid learner.lambda=0,0.5,0.95 \\
      --scheduler tcp://head:8786

  dftseq sweep --resume sweeps/pick_place-1a2b3c4d
"""

REPRODUCE_HELP = """Run the paper's experiments on the abstract world and write report.md.

For each claim of the paper the report gives the claim, the measured figure with its
95 % CI, and whether it held, with figures.

Examples:

  dftseq reproduce --quick            # fewer trials, under a minute

  dftseq reproduce --out report        # report.md and figures/ in ./report

  dftseq reproduce --level neural --trials 20   # the neural agent against the engine

  dftseq reproduce --level bullet --trials 8    # the youBot task, trials on all cores
"""


def sweep(
    task: Path | None = typer.Argument(None, metavar="TASK.yaml",
                                      help="Task YAML (not needed with --resume)."),
    grid: list[str] = typer.Option([], "--grid", "-g", metavar="KEY.PATH=V1,V2,...",
                                   help="A swept key path and its values (repeatable)."),
    set_: list[str] = typer.Option([], "--set", "-s", metavar="KEY.PATH=VALUE",
                                   help="Override for every cell (repeatable)."),
    trials: int | None = typer.Option(None, min=1, help="Trials per cell (run.trials)."),
    seed: int | None = typer.Option(None, min=0, help="Root seed of every cell (run.seed)."),
    transitions: int | None = typer.Option(
        None, min=1, help="Transitions per trial of every cell (run.transitions)."),
    workers: int | None = typer.Option(None, min=1,
                                       help="Local worker processes (default: all cores)."),
    scheduler: str | None = typer.Option(None, metavar="tcp://HOST:8786",
                                         help="Run the cells on this Dask scheduler "
                                         "(tcp:// or tls://)."),
    tls_ca: TlsCaOpt = None,
    tls_cert: TlsCertOpt = None,
    tls_key: TlsKeyOpt = None,
    connect_timeout: ConnectTimeoutOpt = DEFAULT_TIMEOUT_S,
    sweeps_dir: Path = typer.Option(Path("sweeps"), help="Where sweep directories go."),
    name: str | None = typer.Option(None, help="Sweep directory name (default: <task>-<hash>)."),
    resume: Path | None = typer.Option(None, metavar="SWEEP_DIR",
                                          help="Finish an existing sweep directory."),
) -> None:
    from dftseq.sweep.display import SweepDisplay, results_table
    from dftseq.sweep.runner import open_sweep, plan_sweep

    with guard():
        cluster = scheduler_from(scheduler, tls_ca, tls_cert, tls_key, connect_timeout,
                                 verify=True)
        if resume is not None:
            if task is not None or grid or set_ or transitions is not None:
                raise UserError("--resume takes the sweep as it is: give no TASK, --grid, "
                                "--set or --transitions")
            plan = open_sweep(resume)
        else:
            if task is None:
                raise UserError("missing TASK.yaml",
                                hint="dftseq sweep TASK.yaml --grid KEY=V1,V2")
            fixed = [*set_, f"run.transitions={transitions}"] if transitions is not None else set_
            typed = {f"run.{key}={value}": f"--{key} {value}" for key, value in
                     (("trials", trials), ("seed", seed), ("transitions", transitions))
                     if value is not None}
            with in_user_words(typed):
                plan = plan_sweep(task, grid, fixed, trials, seed, sweeps_dir, name)
    console = err()
    display = SweepDisplay(console, plan.grid_keys, enabled=console.is_terminal,
                           quiet=State.quiet)
    try:
        with guard():
            outcome = _run(plan, workers, cluster, display)
    except typer.Exit as exc:
        if exc.exit_code == EXIT_INTERRUPTED:
            console.print(f"to finish the sweep: dftseq sweep --resume {plan.path}")
        raise
    title = (f"{plan.config['task']['name']}: {len(outcome.results)} cells, "
             f"{len(outcome.ran)} run now, {len(outcome.reused)} reused, "
             f"{outcome.wall_s:.1f} s")
    out_console().print(results_table(outcome.results, plan.grid_keys, title))
    for r in outcome.failed:
        console.print(f"[red]cell {r['index']} ({escape(str(r['label']))}) {r.get('status')}:[/] "
                      f"{escape(str(r.get('error')))}")
    typer.echo(str(plan.path))
    if outcome.failed:
        raise typer.Exit(1)


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def _run(plan, workers, scheduler, display):  # noqa: ANN001, ANN202 - thin glue
    """Run the sweep; SIGINT and SIGTERM stop it (cells end ``interrupted``).

    Both handlers are installed explicitly, as ``dftseq train`` does: a process started
    with SIGINT ignored (e.g. from a shell script's background job) still stops on it."""
    from dftseq.sweep.runner import run_sweep

    previous = {sig: signal.signal(sig, _interrupt) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        return run_sweep(plan, workers, scheduler, display.on_result, display.on_plan)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        display.close()


RESETS = ("scene", "robot", "none")  # bullet.reset (dftseq.bullet.resets.MODES)


def reproduce(
    quick: bool = typer.Option(False, "--quick", help="Fewer trials and shorter runs (< 1 min)."),
    out: Path | None = typer.Option(
        None, help="Output directory (default: a new directory under --runs-dir)."),
    runs_dir: Path = typer.Option(Path("runs"), help="Where the new directory goes."),
    seed: int = typer.Option(0, help="Root seed of every experiment."),
    formats: str | None = typer.Option(None, "--format", metavar="png,svg,pdf",
                                       help="Figure formats, comma-separated "
                                       "\\[default: png,svg]."),
    dpi: int | None = typer.Option(None, metavar="N", help="Resolution of PNG figures in "
                                   "dots per inch \\[default: 300]."),
    level: str = typer.Option("transition", "--level", metavar="transition|neural|bullet",
                              help="transition: the paper's experiments on the transition "
                              "engine; neural: the abstract experiments by the neural agent, "
                              "compared with the transition level; bullet: the youBot task "
                              "for --trials seeds."),
    trials: int | None = typer.Option(None, "--trials", min=1, help="--level neural/bullet: "
                                      "trials per condition \\[default: the paper's; bullet 8]."),
    workers: int | None = typer.Option(None, "--workers", metavar="N", help="--level bullet: "
                                       "worker processes \\[default: all cores]."),
    scheduler: str | None = typer.Option(None, "--scheduler", metavar="tcp://HOST:8786",
                                         help="--level bullet: run the trials on this Dask "
                                         "cluster (tcp:// or tls://)."),
    tls_ca: TlsCaOpt = None,
    tls_cert: TlsCertOpt = None,
    tls_key: TlsKeyOpt = None,
    connect_timeout: ConnectTimeoutOpt = DEFAULT_TIMEOUT_S,
    resume: Path | None = typer.Option(
        None, "--resume", metavar="RUN_DIR", help="--level bullet: continue the interrupted "
        "physics run RUN_DIR (the one an interrupted reproduce names), then write the "
        "report."),
    reset: str | None = typer.Option(
        None, "--reset", metavar="scene|robot|none", help="--level bullet: what a failure "
        "puts back (bullet.reset) \\[default: the task's, scene]."),
) -> None:
    from dftseq.analysis import report_levels as RL
    from dftseq.analysis.report import reproduce as run_report
    from dftseq.analysis.style import Output

    log = None if State.quiet else err().print
    with guard():
        if level not in RL.LEVELS:
            raise UserError(f"--level {level!r}: expected one of {', '.join(RL.LEVELS)}")
        if level != "bullet" and (workers is not None or scheduler is not None):
            raise UserError("--workers and --scheduler apply to --level bullet")
        if level != "bullet" and reset is not None:
            raise UserError("--reset applies to --level bullet")
        if reset is not None and reset not in RESETS:
            raise UserError(f"--reset {reset!r}: expected one of {', '.join(RESETS)}")
        if resume is not None and (level != "bullet" or trials is not None
                                   or reset is not None):
            raise UserError("--resume applies to --level bullet, without --trials or --reset",
                            hint="the run directory holds its trials, seed and run length")
        cluster = scheduler_from(scheduler, tls_ca, tls_cert, tls_key, connect_timeout,
                                 verify=True)
        if level == "transition" and trials is not None:
            raise UserError("--trials applies to --level neural and bullet",
                            hint="the transition-level report uses the paper's trial counts")
        output = Output.parse(formats, dpi) if level == "transition" else None
        with python_interrupts():  # runs and cells stop gracefully on Ctrl-C
            if level == "neural":
                path = RL.reproduce_neural(out, quick, runs_dir, seed, trials, log)
            elif level == "bullet":
                path = RL.reproduce_bullet(out, quick, runs_dir, seed, trials, workers,
                                           cluster, log, resume=resume,
                                           reset=reset)
            else:
                path = run_report(out=out, quick=quick, runs_dir=runs_dir, seed=seed,
                                  log=log, output=output)
    typer.echo(str(path))


def register(app: typer.Typer) -> None:
    """Add ``sweep`` and ``reproduce`` to ``app``."""
    app.command("sweep", help=SWEEP_HELP)(sweep)
    app.command("reproduce", help=REPRODUCE_HELP)(reproduce)
