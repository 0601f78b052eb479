"""The ``dftseq`` command line (typer + rich): thin wrappers around the library.

train / plot / compare / validate / ls / schema. Errors are one ``error:`` line on
stderr (plus ``hint:``); exit codes 0 ok, 1 failed run, 2 bad input, 130 interrupted.
The last line ``train`` and ``compare`` print on stdout is the directory they wrote.
"""

from __future__ import annotations

import inspect
import json
import os
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from typer.core import TyperGroup

try:  # recent typer (0.27, 0.29) vendors Click as typer._click; older typer uses click
    from typer._click import exceptions as click_exceptions
except ImportError:  # pragma: no cover - depends on the installed typer
    from click import exceptions as click_exceptions

import dftseq
from dftseq.cli import cluster as cluster_opts
from dftseq.cli import tables
from dftseq.cli.console import (
    EXIT_BAD_INPUT,
    EXIT_FAILED,
    EXIT_INTERRUPTED,
    State,
    err,
    guard,
    in_user_words,
    out,
    print_error,
    print_note,
    reflow,
)
from dftseq.cli.progress import RunProgress
from dftseq.errors import UserError

if TYPE_CHECKING:
    from dftseq.run.cluster import Scheduler

DEFAULT_COMPARE_TASK = Path("pick_place_high_failure")  # a bundled task (`dftseq tasks`)

GLOBAL_OPTIONS = ("-q", "--quiet", "--debug", "--version")


@contextmanager
def _usage_errors() -> Iterator[None]:
    """Click's usage errors (bad option, missing argument) as one ``error:`` line."""
    try:
        yield
    except click_exceptions.NoArgsIsHelpError:  # `dftseq` alone: the help is shown
        raise
    except click_exceptions.UsageError as exc:
        command = exc.ctx.command_path if exc.ctx is not None else "dftseq"
        print_error(exc.format_message(), _usage_hint(exc, command))
        raise typer.Exit(EXIT_BAD_INPUT) from None


def _usage_hint(exc: click_exceptions.UsageError, command: str) -> str:
    """Where a global option goes when it was typed after the command."""
    name = getattr(exc, "option_name", None)
    if isinstance(exc, click_exceptions.NoSuchOption) and name in GLOBAL_OPTIONS and \
            command != "dftseq":
        sub = command.removeprefix("dftseq ")
        return (f"{name} is an option of dftseq itself: put it before the command, "
                f"`dftseq {name} {sub} ...`")
    return f"see `{command} --help`"


class _Group(TyperGroup):
    """The command group; usage errors get the same ``error:``/``hint:`` form as others."""

    def make_context(self, *args: Any, **kwargs: Any) -> Any:
        with _usage_errors():
            return super().make_context(*args, **kwargs)

    def invoke(self, ctx: Any) -> Any:
        with _usage_errors():
            return super().invoke(ctx)


app = typer.Typer(
    cls=_Group,
    name="dftseq",
    help="Learn behaviour sequences with neural dynamics: DFT elementary behaviours chained "
    "by T(lambda) / SARSA(lambda) with shaping rewards.",
    epilog="Examples\n\n  dftseq train pick_place\n\n  dftseq plot runs/<run>\n\n"
    "  dftseq compare sarsa tlearn --trials 20",
    rich_markup_mode="rich",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"dftseq {dftseq.__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                          help="Print the version and exit.")] = False,
    debug: Annotated[bool, typer.Option("--debug", help="Show tracebacks on errors.")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q",
                                        help="No progress bars.")] = False,
) -> None:
    State.debug = debug
    State.quiet = quiet


def _argv() -> list[str]:
    return ["dftseq", *sys.argv[1:]]


def _shorthands(trials: int | None, seed: int | None, transitions: int | None
                ) -> dict[str, str]:
    """The ``--set`` each shorthand option stands for, mapped to what the user typed."""
    return {f"run.{key}={value}": f"--{key} {value}" for key, value in
            (("trials", trials), ("seed", seed), ("transitions", transitions))
            if value is not None}


def _overrides(sets: list[str], trials: int | None, seed: int | None,
               transitions: int | None) -> list[str]:
    return [*sets, *_shorthands(trials, seed, transitions)]


SetOpt = Annotated[list[str], typer.Option(
    "--set", "-s", metavar="KEY.PATH=VALUE",
    help="Override a spec value (YAML scalar), e.g. learner.alpha=0.1; repeatable.")]
TrialsOpt = Annotated[int | None, typer.Option(min=1, help="Shorthand for --set run.trials=N.")]
SeedOpt = Annotated[int | None, typer.Option(min=0, help="Shorthand for --set run.seed=N.")]
TransOpt = Annotated[int | None, typer.Option(
    min=1, help="Shorthand for --set run.transitions=N.")]
RunsDirOpt = Annotated[Path, typer.Option("--runs-dir", help="Where run directories go.")]
FormatOpt = Annotated[str | None, typer.Option(
    "--format", metavar="png,svg,pdf",
    help="Figure formats, comma-separated \\[default: png,svg].")]
DpiOpt = Annotated[int | None, typer.Option(
    metavar="N", help="Resolution of PNG figures in dots per inch \\[default: 300].")]


# ---------------------------------------------------------------------------- train
@app.command(epilog="Examples\n\n  dftseq train pick_place\n\n"
             "  dftseq train pick_place --set learner.kind=sarsa --trials 20\n\n"
             "  dftseq train pick_place --set reward.shaping.enabled=false "
             "--set run.transitions=150000\n\n"
             "  dftseq train --resume runs/20261213-214005_pick_place_tlearn_a1b2c3\n\n"
             "  dftseq train pick_place_bullet --init-from runs/<calibrated run>\n\n"
             "  RUN=$(dftseq train pick_place | tail -n 1)")
def train(
    task: Annotated[Path | None, typer.Argument(metavar="TASK.yaml",
                                                help="Task spec (YAML).")] = None,
    set_: SetOpt = [],  # noqa: B006 - typer reads the default
    trials: TrialsOpt = None,
    seed: SeedOpt = None,
    transitions: TransOpt = None,
    runs_dir: RunsDirOpt = Path("runs"),
    name: Annotated[str | None, typer.Option(
        help="Name in the run directory instead of the task's name.")] = None,
    resume_dir: Annotated[Path | None, typer.Option(
        "--resume", metavar="RUN_DIR", help="Continue an interrupted run.")] = None,
    init_from: Annotated[Path | None, typer.Option(
        "--init-from", metavar="RUN_DIR",
        help="youBot tasks: start from the final values of another run (e.g. one on the "
        "calibrated abstract task); shorthand for --set bullet.init_values=RUN_DIR.")] = None,
    reset: Annotated[str | None, typer.Option(
        "--reset", metavar="scene|robot|none", help="youBot tasks: what a failure puts back; "
        "shorthand for --set bullet.reset=...")] = None,
    workers: Annotated[int | None, typer.Option(
        "--workers", metavar="N", help="Trials split over N worker processes (default: all "
        "cores for neural and physics runs; transition-level runs stay in this process "
        "unless N is given).")] = None,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", metavar="tcp://HOST:8786", help="Run the trials' blocks on this Dask "
        "cluster (one block per worker, or --workers blocks; tcp:// or tls://); run "
        "directories stay here.")
    ] = None,
    tls_ca: cluster_opts.TlsCaOpt = None,
    tls_cert: cluster_opts.TlsCertOpt = None,
    tls_key: cluster_opts.TlsKeyOpt = None,
    connect_timeout: cluster_opts.ConnectTimeoutOpt = cluster_opts.DEFAULT_TIMEOUT_S,
    progress_every: Annotated[float, typer.Option(
        "--progress-every", metavar="SECONDS", min=0.0, help="When stderr is not a terminal: "
        "a plain progress line this often (0: none).")] = 30.0,
) -> None:
    """Train a learner on a task; write a run directory with manifest.json and data.h5.

    Ctrl-C (or SIGTERM) stops within a second with everything up to the last
    checkpoint saved; `--resume` continues to exactly the uninterrupted result.
    Neural and physics runs put their trials on all cores (`--workers`) or on a Dask
    cluster (`--scheduler`); the data are the same whatever the split.
    """
    from dftseq import run as orchestration

    with guard():
        t0 = time.perf_counter()
        cluster = cluster_opts.scheduler_from(scheduler, tls_ca, tls_cert, tls_key,
                                              connect_timeout)
        if resume_dir is not None:
            if (task is not None or set_ or trials or seed is not None or transitions or name
                    or init_from or reset):
                raise UserError("--resume continues a run exactly as recorded; it takes no "
                                "TASK, --set, --trials, --seed, --transitions, --name, --reset or "
                                "--init-from")
            kind = _recorded_kind(resume_dir)
            with _runners(kind, workers, cluster) as factory, \
                    _progress("resume", progress_every, factory) as bar:
                outcome = orchestration.resume(resume_dir, argv=_argv(), progress=bar,
                                               runner_factory=factory,
                                               compile_notice=_compile_notice(bar))
        else:
            if task is None:
                raise UserError("missing TASK.yaml",
                                hint="e.g. `dftseq train pick_place`")
            sets = [*set_, f"bullet.init_values={init_from}"] if init_from else set_
            typed = _shorthands(trials, seed, transitions)
            if init_from:
                typed[f"bullet.init_values={init_from}"] = f"--init-from {init_from}"
            if reset:
                sets = [*sets, f"bullet.reset={reset}"]
                typed[f"bullet.reset={reset}"] = f"--reset {reset}"
            with in_user_words(typed):
                loaded = _load(task, _overrides(sets, trials, seed, transitions))
            if init_from and loaded.spec.world != "bullet":
                raise UserError("--init-from applies to tasks with world: bullet",
                                hint="abstract tasks always start from initial_value")
            if reset and loaded.spec.world != "bullet":
                raise UserError("--reset applies to tasks with world: bullet",
                                hint="the abstract world's failure state is its reset")
            label = loaded.spec.learner.kind
            kind = (loaded.spec.agent, loaded.spec.world)
            with _runners(kind, workers, cluster) as factory, \
                    _progress(label, progress_every, factory) as bar:
                outcome = orchestration.train(loaded, runs_dir, name=name, argv=_argv(),
                                              progress=bar, runner_factory=factory,
                                              compile_notice=_compile_notice(bar))
        out().print(tables.run_summary(outcome.path.name, outcome.status, outcome.result,
                                       _wall_time(outcome.path, time.perf_counter() - t0)))
        _finish(outcome)


def _compile_notice(bar: Any) -> Any:
    """Where the "compiling kernels (once)…" lines go: the progress display, if any."""
    return bar.compiling if bar is not None else None


def _wall_time(run_dir: Path, measured: float) -> float:
    """The run's wall time as its manifest records it (what `dftseq show` prints)."""
    try:
        data = json.loads((run_dir / "manifest.json").read_text(encoding="utf-8"))
        return float(data["duration_s"])
    except (OSError, ValueError, KeyError, TypeError):
        return measured


def _recorded_kind(run_dir: Path) -> tuple[str | None, str | None]:
    """(agent, world) from a run's manifest; (None, None) if unreadable (resume says why)."""
    try:
        data = json.loads((run_dir / "manifest.json").read_text(encoding="utf-8"))
        return str(data.get("agent")), str(data.get("world"))
    except (OSError, ValueError, AttributeError, RecursionError):
        return None, None


@contextmanager
def _runners(kind: tuple[str | None, str | None], workers: int | None,
             scheduler: Scheduler | None) -> Iterator[Any]:
    """Trials on workers (a runner factory) for neural and physics runs or when asked;
    None (trials in this process) for transition-level runs by default."""
    if workers is not None and workers < 1:
        raise UserError(f"--workers must be at least 1, got {workers}",
                        hint="give the number of worker processes, e.g. --workers 2")
    agent, world = kind
    if workers is None and scheduler is None and agent != "neural" and world != "bullet":
        yield None
        return
    from dftseq.run.parallel import block_runners

    with block_runners(workers, scheduler) as factory:
        yield factory


@contextmanager
def _progress(label: str, every: float, factory: Any) -> Iterator[Any]:
    """The progress bar on a terminal, else plain lines every ``every`` seconds."""
    from dftseq.cli.progress import PlainProgress

    time_steps = (lambda: factory.time_steps_done) if factory is not None else None
    if State.quiet:
        yield None
    elif err().is_terminal:
        with RunProgress(err(), label, True, time_steps) as bar:
            yield bar
    else:
        yield PlainProgress(err(), label, every, time_steps) if every > 0 else None


def _load(task: Path, overrides: list[str]):
    from dftseq.spec import load_task

    return load_task(task, overrides)


def _finish(outcome) -> None:
    """Print the run directory (last stdout line) and exit with the run's code."""
    typer.echo(str(outcome.path))
    if outcome.status == "interrupted":
        print_note(f"interrupted: continue with `dftseq train --resume {outcome.path}`")
        raise typer.Exit(EXIT_INTERRUPTED)
    if outcome.status == "failed":
        error = outcome.error or {}
        if error.get("storage"):  # disk full, no permission: the user's to fix
            print_error(error["storage"], f"the run is marked failed; what it flushed is "
                        f"kept in {outcome.path}")
            raise typer.Exit(EXIT_BAD_INPUT)
        print_error(f"run failed: {error.get('type')}: {error.get('message')}",
                    f"details in {outcome.path / 'manifest.json'}")
        if State.debug and error.get("traceback"):
            err().print(error["traceback"], markup=False, highlight=False)
        raise typer.Exit(EXIT_FAILED)


# ----------------------------------------------------------------------------- plot
@app.command(epilog="Examples\n\n  dftseq plot runs/20261213-214005_pick_place_tlearn_a1b2c3\n\n"
             "  dftseq plot runs/*/\n\n  dftseq plot runs/<run> --format pdf,png --dpi 600")
def plot(
    paths: Annotated[list[Path], typer.Argument(metavar="RUN_DIR...",
                                                help="Run, comparison or sweep directories.")],
    formats: FormatOpt = None,
    dpi: DpiOpt = None,
) -> None:
    """Draw a run's figures (PNG + SVG by default) into RUN_DIR/figures/ and print their paths.

    Policy correctness over transitions (mean, 95 % bootstrap band, single trials),
    the value graph (converged trials and the rest), the value table heat map, the
    histogram of discovery transitions, and the neural-dynamics timeline when the run
    logged fields.
    """
    from dftseq.analysis.plots import plot_path
    from dftseq.analysis.style import Output

    with guard():
        output = Output.parse(formats, dpi)
        for path in paths:
            for written in plot_path(path, output):
                typer.echo(str(written))


# -------------------------------------------------------------------------- compare
@app.command(epilog="Examples\n\n  dftseq compare sarsa tlearn\n\n"
             "  dftseq compare sarsa tlearn --task pick_place --trials 20\n\n"
             "  dftseq compare runs/<run a> runs/<run b>")
def compare(
    targets: Annotated[list[str], typer.Argument(metavar="LEARNER... | RUN_DIR...",
                                                 help="Learner names, or run directories.")],
    task: Annotated[Path, typer.Option(help="Task for learner names.")] = DEFAULT_COMPARE_TASK,
    set_: SetOpt = [],  # noqa: B006
    trials: TrialsOpt = None,
    seed: SeedOpt = None,
    transitions: TransOpt = None,
    runs_dir: RunsDirOpt = Path("runs"),
) -> None:
    """Run learners on one task with the same seeds (or read existing runs) and compare.

    Prints per learner the discovery rate, the median transitions to discovery with
    IQR, the convergence rate and the final policy correctness with a 95 % bootstrap
    CI; between learners the probability of improvement and a Mann-Whitney U test.
    Writes a comparison directory with each run inside and one figure of all curves.
    """
    from dftseq.cli import comparing

    with guard():
        paths = [t for t in targets if Path(t).is_dir() or "/" in t]
        if paths and len(paths) != len(targets):
            raise UserError("give either learner names or run directories, not both",
                            hint="e.g. `dftseq compare sarsa tlearn`")
        if paths:
            if set_ or trials or seed is not None or transitions:
                raise UserError("--set/--trials/--seed/--transitions apply to learner "
                                "names, not to existing runs")
            result = comparing.compare_existing([Path(p) for p in paths], runs_dir, _argv())
        else:
            overrides = _overrides(set_, trials, seed, transitions)
            with in_user_words(_shorthands(trials, seed, transitions)):
                result = comparing.compare_learners(targets, task, overrides, runs_dir,
                                                    _argv(), not State.quiet)
        code = result.exit_code
        for table in result.tables:
            out().print(table)
        for fig in result.figures:
            out().print(str(fig), highlight=False)
        typer.echo(str(result.path))
        if code:
            raise typer.Exit(code)


# ------------------------------------------------------------------------- validate
@app.command(epilog="Examples\n\n  dftseq validate pick_place\n\n"
             "  dftseq validate pick_place --set learner.alpha=0.1")
def validate(
    task: Annotated[Path, typer.Argument(metavar="TASK.yaml", help="Task spec (YAML).")],
    set_: SetOpt = [],  # noqa: B006
) -> None:
    """Check a task spec and print the resolved spec (defaults and overrides applied)."""
    from dftseq.spec import dump_resolved

    with guard():
        typer.echo(dump_resolved(_load(task, set_).spec).rstrip("\n"))


# ------------------------------------------------------------------------------- ls
@app.command(name="ls", epilog="Examples\n\n  dftseq ls\n\n  dftseq ls sweeps/ --status failed\n\n"
             "  dftseq ls --sort task --wide\n\n  dftseq ls --json | jq -r '.[].path'")
def ls(
    root: Annotated[Path, typer.Argument(metavar="[RUNS_DIR]",
                                         help="Directory to list.")] = Path("runs"),
    status: Annotated[str | None, typer.Option(
        help="Only runs with this status (completed, running, interrupted, failed, dead, "
        "damaged, unreadable, skipped).")
    ] = None,
    sort: Annotated[str, typer.Option(
        metavar="time|status|task", help="Order of the rows (then by start time).")] = "time",
    wide: Annotated[bool, typer.Option(
        "--wide", help="Every column in full (full run names), however wide the terminal.")
    ] = False,
    as_json: Annotated[bool, typer.Option(
        "--json", help="Print the runs as a JSON list (for scripts).")] = False,
) -> None:
    """List runs, one line each: run, start time, status, task, learner and result.

    No id is ever wrapped or cut: when the full run names do not fit the terminal, a
    short unique id (the end of each run's name) stands in for them, the task is
    shortened and the least useful columns are left out (`--wide` and `--json` show the
    full names). A run still marked running whose process is gone or whose heartbeat is
    stale is shown as dead?; one whose data.h5 is missing, damaged or short of what its
    manifest claims as damaged; a manifest that cannot be read as unreadable; a directory
    that cannot be entered, a symlink loop or a link out of RUNS_DIR as skipped (`--json`
    gives the reason).
    """
    from dftseq.cli.listing import list_runs

    with guard():
        list_runs(root, status, sort, wide, as_json)


# ----------------------------------------------------------------------------- show
@app.command(epilog="Examples\n\n  dftseq show runs/20261213-214005_pick_place_tlearn_a1b2c3\n\n"
             "  dftseq show runs/<run> --json | jq .result")
def show(
    run_dir: Annotated[Path, typer.Argument(metavar="RUN_DIR", help="A run directory.")],
    as_json: Annotated[bool, typer.Option(
        "--json", help="Print manifest.json as is, plus the effective status (for scripts).")
    ] = False,
) -> None:
    """Show a run: status, command, seed, versions and the result summary.

    data.h5 is checked as `ls` does: a run whose data.h5 is missing, damaged or short of
    what its manifest claims is shown as damaged, with the reason.
    """
    from dftseq.cli.listing import show_run

    with guard():
        show_run(run_dir, as_json)


# --------------------------------------------------------------------------- schema
@app.command(epilog="Examples\n\n  dftseq schema > dftseq-task.schema.json\n\n"
             "  # then, first line of a task file:\n"
             "  # yaml-language-server: $schema=./dftseq-task.schema.json")
def schema() -> None:
    """Print the JSON Schema (Draft 2020-12) of task files, for editors and validators.

    Write it beside your task files and start each with the line below (as the bundled
    tasks do, `dftseq tasks --paths`): editors then complete and check keys as you type.
    Setting up VS Code and PyCharm: docs/install.md, section "Editors"; every key:
    docs/task-reference.md.
    """
    from dftseq.spec import schema_text

    with guard():
        typer.echo(schema_text(), nl=False)


def _register_extensions() -> None:
    """Commands of other layers: ``sweep``/``reproduce`` and ``demo``/``calibrate``."""
    from dftseq.cli.robot import register as register_robot
    from dftseq.cli.study import register as register_study
    from dftseq.cli.tasks import register as register_tasks
    from dftseq.sweep.cli import register as register_sweep

    register_sweep(app)
    register_robot(app)
    register_study(app)
    register_tasks(app)


_register_extensions()


def _reflow_help(typer_app: typer.Typer) -> None:
    """Help texts flow to the terminal width (rich markup keeps the source's line breaks)."""
    for info in typer_app.registered_commands:
        text = info.help or inspect.getdoc(info.callback)
        if text:
            info.help = reflow(text)


_reflow_help(app)


def main() -> None:
    """Console-script entry point.

    Once the command has returned (every file closed, output flushed) the process ends
    with ``os._exit``: numba's parallel thread pool otherwise takes about a second to
    tear down, which would delay every command and the stop after Ctrl-C.
    ``DFTSEQ_SLOW_EXIT=1`` keeps the normal interpreter shutdown.
    """
    try:
        app()
        code: int = 0
    except KeyboardInterrupt:  # outside a command's own handling (e.g. parsing the options)
        print_error("interrupted")
        code = EXIT_INTERRUPTED
    except SystemExit as exc:
        if exc.code is None or isinstance(exc.code, int):
            code = exc.code or 0
        else:
            print(exc.code, file=sys.stderr)
            code = EXIT_FAILED
    sys.stdout.flush()
    sys.stderr.flush()
    if os.environ.get("DFTSEQ_SLOW_EXIT"):
        sys.exit(code)
    os._exit(code)


__all__ = ["EXIT_BAD_INPUT", "app", "main"]


if __name__ == "__main__":
    main()
