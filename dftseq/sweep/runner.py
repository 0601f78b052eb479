"""Plan a sweep (or reopen one) and drive its cells through an executor.

Every cell uses the sweep's root seed (common random numbers): trial ``i`` of each cell
draws from ``SeedSequence(root, spawn_key=(i,))``, exactly as ``dftseq train`` with the
cell's ``--set`` options would, so each cell equals its stand-alone run. To vary seeds,
sweep them: ``--grid run.seed=0,1,2``.
"""

from __future__ import annotations

import hashlib
import shutil
import time
from collections.abc import Callable
from concurrent.futures import Future, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dftseq.errors import SpecError, UserError
from dftseq.record.manifest import utc_now
from dftseq.record.rundir import safe_component
from dftseq.run.executors import default_workers, open_executor
from dftseq.spec import dump_resolved, load_task, spec_from_text
from dftseq.sweep import layout
from dftseq.sweep.grid import Cell, expand, grid_mapping, parse_grid
from dftseq.sweep.work import CellJob, run_cell, train_command

if TYPE_CHECKING:
    from dftseq.run.cluster import SchedulerLike

SEED_POLICY = ("every cell uses the root seed: trial i draws from "
               "SeedSequence(root, spawn_key=(i,)); sweep run.seed to vary it")


@dataclass
class SweepPlan:
    """A sweep directory and the jobs of all its cells."""

    path: Path
    config: dict[str, Any]
    jobs: list[CellJob]
    created: bool = False

    @property
    def grid_keys(self) -> list[str]:
        return list(self.config["grid"])


@dataclass
class SweepOutcome:
    """What a call of :func:`run_sweep` did; ``results`` are all cells in index order."""

    path: Path
    results: list[dict[str, Any]]
    ran: list[int] = field(default_factory=list)
    reused: list[int] = field(default_factory=list)
    wall_s: float = 0.0

    @property
    def failed(self) -> list[dict[str, Any]]:
        return [r for r in self.results if r.get("status") != "completed"]


def _cell_key(text: str, filename: str, overrides: list[str]) -> str:
    spec = spec_from_text(text, filename, overrides)
    return hashlib.sha256(dump_resolved(spec).encode()).hexdigest()


def _base_overrides(overrides: list[str], trials: int | None, seed: int | None) -> list[str]:
    out = list(overrides)
    if trials is not None:
        out.append(f"run.trials={int(trials)}")
    if seed is not None:
        out.append(f"run.seed={int(seed)}")
    return out


def _jobs(config: dict[str, Any], path: Path, cells: list[dict[str, Any]]) -> list[CellJob]:
    task = config["task"]["path"]
    base = list(config["base_overrides"])
    jobs = []
    for c in cells:
        overrides = tuple(base + list(c["overrides"]))
        values = tuple((o.split("=", 1)[0], o.split("=", 1)[1]) for o in c["overrides"])
        jobs.append(CellJob(
            index=int(c["index"]), label=str(c["label"]), key=str(c["key"]), values=values,
            task_path=task, task_text=config["spec_text"], overrides=overrides,
            runs_dir=str((path / layout.RUNS).resolve()),
            argv=tuple(train_command(task, overrides)),
        ))
    return jobs


def plan_sweep(
    task: str | Path,
    grid: list[str],
    overrides: list[str] | None = None,
    trials: int | None = None,
    seed: int | None = None,
    sweeps_dir: str | Path = "sweeps",
    name: str | None = None,
) -> SweepPlan:
    """Create (or reopen, if the same sweep exists) the sweep directory of a grid.

    Every cell's spec is validated before anything is written. Without ``name`` the
    directory is ``<task>-<hash of spec, overrides, grid>``, so rerunning the same
    command resumes the same sweep.
    """
    base = _base_overrides(overrides or [], trials, seed)
    loaded = load_task(task, base)
    axes = parse_grid(grid)
    if not axes:
        raise UserError("a sweep needs at least one --grid KEY=V1,V2,...",
                        hint="for example --grid learner.alpha=0.05,0.1")
    set_keys = {o.split("=", 1)[0].strip() for o in base}
    for a in axes:
        if a.key in set_keys:
            raise UserError(f"{a.key} is both swept (--grid) and fixed (--set/--trials/--seed)")
    cells = expand(axes)
    config: dict[str, Any] = {
        "schema": layout.SCHEMA,
        "created_utc": utc_now(),
        "task": {"path": str(task), "name": loaded.spec.name, "sha256": loaded.sha256},
        "base_overrides": base,
        "grid": grid_mapping(axes),
        "seeds": {"root": int(loaded.spec.run.seed), "policy": SEED_POLICY},
        "trials": int(loaded.spec.run.trials),
        "spec_text": loaded.text,
    }
    config["cells"] = [_cell_entry(c, loaded.text, str(task), base) for c in cells]
    default = f"{loaded.spec.name}-{layout.config_hash(config)}"
    path = Path(sweeps_dir) / safe_component(name or default)
    if layout.is_sweep_dir(path):
        old = layout.read_config(path)
        if layout.config_hash(old) != layout.config_hash(config):
            raise UserError(f"{path} holds a different sweep (other task, overrides or grid)",
                            hint="choose another --name, or `--resume` that directory as it is")
        return SweepPlan(path, old, _jobs(old, path, old["cells"]))
    if path.exists() and any(path.iterdir()):
        raise UserError(f"{path} exists and is not a sweep directory")
    path.mkdir(parents=True, exist_ok=True)
    layout.write_config(path, config)
    return SweepPlan(path, config, _jobs(config, path, config["cells"]), created=True)


def _cell_entry(cell: Cell, text: str, filename: str, base: list[str]) -> dict[str, Any]:
    try:
        key = _cell_key(text, filename, base + cell.overrides)
    except SpecError as exc:  # name the --grid option the bad value came from
        if exc.file and exc.file.removeprefix("--set ") in cell.overrides:
            exc.file = "--grid " + exc.file.removeprefix("--set ")
        raise
    return {"index": cell.index, "label": cell.label, "overrides": cell.overrides, "key": key}


def open_sweep(sweep_dir: str | Path) -> SweepPlan:
    """Reopen an existing sweep directory (for ``--resume``)."""
    path = Path(sweep_dir)
    config = layout.read_config(path)
    return SweepPlan(path, config, _jobs(config, path, config["cells"]))


ResultFn = Callable[[dict[str, Any]], None]


def run_sweep(
    plan: SweepPlan,
    workers: int | None = None,
    scheduler: SchedulerLike | None = None,
    on_result: ResultFn | None = None,
    on_plan: Callable[[int, int], None] | None = None,
) -> SweepOutcome:
    """Run every cell that is not done yet; a failing cell is recorded, the rest go on.

    ``on_plan(n_total, n_done)`` is called once before any cell runs, ``on_result``
    after each finished cell (on the calling process). Unfinished attempts of earlier
    calls are moved to ``stale/`` first.
    """
    t0 = time.perf_counter()
    try:
        todo, results = _run_locked(plan, workers, scheduler, on_result, on_plan)
    except UserError:  # e.g. an unreachable --scheduler: leave no empty sweep behind
        if plan.created and not _has_runs(plan.path):
            shutil.rmtree(plan.path, ignore_errors=True)
        raise
    ordered = [results[j.index] for j in plan.jobs if j.index in results]
    return SweepOutcome(plan.path, ordered, ran=[j.index for j in todo],
                        reused=sorted(i for i, r in results.items() if r.get("reused")),
                        wall_s=time.perf_counter() - t0)


def _has_runs(path: Path) -> bool:
    runs = path / layout.RUNS
    return runs.is_dir() and any(runs.iterdir())


def _run_locked(plan: SweepPlan, workers: int | None, scheduler: SchedulerLike | None,
                on_result: ResultFn | None, on_plan: Callable[[int, int], None] | None
                ) -> tuple[list[CellJob], dict[int, dict[str, Any]]]:
    with layout.SweepLock(plan.path):
        keys = {j.key for j in plan.jobs}
        done = layout.done_cells(plan.path, keys)
        layout.set_aside(plan.path, keep={a.path for a in done.values()})
        results: dict[int, dict[str, Any]] = {}
        for job in plan.jobs:
            if job.key in done:
                results[job.index] = {**_strip(done[job.key].cell), "reused": True}
        todo = [j for j in plan.jobs if j.key not in done]
        if on_plan is not None:
            on_plan(len(plan.jobs), len(results))
        layout.write_results(plan.path, list(results.values()))
        if todo:
            _drive(plan, todo, results, workers, scheduler, on_result)
    return todo, results


def warm_kernels(todo: list[CellJob]) -> None:
    """Compile each kind of kernel the cells use here, once, before the local workers
    start (on a cold cache they would all compile the same kernels at once;
    :mod:`dftseq.run.warmup`). The cells' data do not depend on it."""
    from dftseq.run.warmup import ENTRY, kind_of, warm_up

    seen: set[str] = set()
    for job in todo:
        spec = spec_from_text(job.task_text, job.task_path, list(job.overrides))
        kind = kind_of(spec)
        if kind not in seen:
            seen.add(kind)
            warm_up(spec)
        if seen == set(ENTRY):
            return


def _drive(plan: SweepPlan, todo: list[CellJob], results: dict[int, dict[str, Any]],
           workers: int | None, scheduler: SchedulerLike | None,
           on_result: ResultFn | None) -> None:
    if workers is not None and workers < 1:
        raise UserError(f"--workers must be at least 1, got {workers}")
    n = None if scheduler else min(len(todo), default_workers() if workers is None else workers)
    if scheduler is None and n > 1:
        warm_kernels(todo)
    with open_executor(n, scheduler) as pool:
        futures: dict[Future, CellJob] = {}
        try:
            for job in todo:
                futures[pool.executor.submit(run_cell, job)] = job
            for fut in as_completed(futures):
                job = futures[fut]
                res = cell_result(fut, job)
                results[job.index] = res
                layout.write_results(plan.path, list(results.values()))
                if on_result is not None:
                    on_result(res)
        except BaseException:  # Ctrl-C, SIGTERM: stop running cells, start no others
            pool.stop()
            for fut in futures:
                fut.cancel()
            raise


def cell_result(fut: Future, job: CellJob) -> dict[str, Any]:
    """The cell's result, or a failure record if its worker died."""
    try:
        return fut.result()
    except Exception as exc:
        return {"index": job.index, "label": job.label, "key": job.key,
                "values": dict(job.values), "status": "failed", "run_dir": None,
                "error": f"worker lost: {type(exc).__name__}: {exc}"}


def _strip(marker: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in marker.items() if k != "schema"}
