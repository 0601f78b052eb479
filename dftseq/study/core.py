"""What every study shares: where it writes, how it plans its sweeps, and the section of
``beyond.md`` it produces.

A study plans ordinary sweeps (one per task, each with a small ``--grid``), runs all
their missing cells through one executor (:mod:`dftseq.study.execute`), reads the cells
back from their run directories and renders a Markdown section with figures.
"""

from __future__ import annotations

import shlex
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from dftseq.errors import UserError
from dftseq.study.execute import CellData, Cost, read_cells
from dftseq.sweep.runner import SweepPlan, plan_sweep

FIG_DIR = "beyond"  # figures beside beyond.md


@dataclass(frozen=True)
class Context:
    """Where a study reads and writes, and how big it is."""

    quick: bool
    out: Path  # beyond.md and beyond/ go here
    sweeps_dir: Path  # the study's sweeps (and generated tasks) go under here
    workers: int | None = None
    scheduler: str | None = None
    seed: int = 0

    @property
    def fig_dir(self) -> Path:
        return self.out / FIG_DIR

    def study_dir(self, study: str) -> Path:
        return self.sweeps_dir / f"study-{study}{'-quick' if self.quick else ''}"


@dataclass
class Planned:
    """One sweep of a study with what it stands for (e.g. n, B, shaping)."""

    meta: dict[str, Any]
    plan: SweepPlan
    command: str
    cells: list[CellData] = field(default_factory=list)

    def load(self) -> None:
        self.cells = read_cells(self.plan)


def plan(ctx: Context, study: str, task: Path, grid: dict[str, list[str]],
         sets: dict[str, Any], meta: dict[str, Any]) -> Planned:
    """A sweep of ``task`` over ``grid`` with ``sets`` fixed, in the study's directory."""
    task = _relative(task)
    grid_opts = [f"{k}={','.join(str(v) for v in vs)}" for k, vs in grid.items()]
    set_opts = [f"{k}={_text(v)}" for k, v in sets.items()]
    sweeps = ctx.study_dir(study) / "sweeps"
    p = plan_sweep(task, grid_opts, set_opts, seed=ctx.seed, sweeps_dir=sweeps)
    words = ["dftseq", "sweep", str(task)]
    for g in grid_opts:
        words += ["--grid", g]
    for s in set_opts:
        words += ["--set", s]
    words += ["--seed", str(ctx.seed), "--sweeps-dir", str(sweeps)]
    return Planned(meta, p, shlex.join(words))


def _relative(path: Path) -> Path:
    """``path`` relative to the working directory when it lies below it (shorter
    commands in the docs), else as given."""
    try:
        return Path(path).resolve().relative_to(Path.cwd().resolve())
    except ValueError:
        return Path(path)


def _text(v: Any) -> str:
    return ("true" if v else "false") if isinstance(v, bool) else str(v)


@dataclass
class Section:
    """A study's Markdown section (figure links relative to ``beyond.md``)."""

    name: str
    markdown: str
    figures: list[Path]
    data: dict[str, Any]


class Study(Protocol):
    """A study: plans its sweeps, then analyses the finished cells into a section."""

    name: str
    title: str
    summary: str

    def plans(self, ctx: Context) -> list[Planned]: ...

    def analyse(self, ctx: Context, planned: list[Planned], cost: Cost) -> Section: ...


def check_out(out: Path) -> None:
    """``--out`` must be a directory (new or existing), never a file."""
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: not a directory",
                        hint="give a directory; beyond.md and beyond/ are written into it")


def cost_line(ctx: Context, cost: Cost, study: str) -> str:
    """How long the study took, honestly labelled."""
    where = f"Dask scheduler {ctx.scheduler}" if ctx.scheduler else "local worker processes"
    return (f"Cost of this run: {cost.wall_s:.0f} s wall, {cost.cpu_s:.0f} s CPU "
            f"(this process and its {where}; measured while other jobs shared the 2 cores, "
            f"so wall time is inflated, CPU time much less), {cost.cells_run} cells run, "
            f"{cost.cells_reused} reused from an earlier run. Rerun: "
            f"`dftseq study {study}{' --quick' if ctx.quick else ''}`.")
