"""Run several sweeps' cells through one executor, then read their cells back.

A study is a batch of ordinary sweeps (``dftseq.sweep``: planned and validated by
:func:`~dftseq.sweep.runner.plan_sweep`, each cell a normal run directory, resumable).
Running them one after another would start a process pool per sweep; here every missing
cell of every sweep goes to one executor (local processes or Dask) and each finished
cell is recorded in its own sweep's ``results.json`` exactly as ``run_sweep`` does.
"""

from __future__ import annotations

import resource
import time
from concurrent.futures import Future, as_completed
from contextlib import ExitStack
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from dftseq.run.executors import default_workers, open_executor
from dftseq.sweep import layout
from dftseq.sweep.runner import SweepPlan, cell_result, warm_kernels
from dftseq.sweep.work import CellJob, run_cell

if TYPE_CHECKING:
    from dftseq.run.cluster import SchedulerLike


@dataclass(frozen=True)
class Cost:
    """What running a batch cost: wall time and CPU time (this process plus its workers)."""

    wall_s: float
    cpu_s: float
    cells_run: int
    cells_reused: int


def _cpu() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def run_plans(plans: list[SweepPlan], workers: int | None = None,
              scheduler: SchedulerLike | None = None) -> Cost:
    """Run every cell that is not done yet; a failing cell is recorded, the rest go on.

    CPU time counts local workers (reaped when the pool closes), not Dask workers.
    """
    t0, c0 = time.perf_counter(), _cpu()
    with ExitStack() as locks:
        results: dict[Path, dict[int, dict[str, Any]]] = {}
        todo: list[tuple[SweepPlan, CellJob]] = []
        for plan in plans:
            locks.enter_context(layout.SweepLock(plan.path))
            results[plan.path] = _reuse(plan, todo)
        reused = sum(len(r) for r in results.values())
        if todo:
            _drive(todo, results, workers, scheduler)
    return Cost(time.perf_counter() - t0, _cpu() - c0, len(todo), reused)


def _reuse(plan: SweepPlan, todo: list[tuple[SweepPlan, CellJob]]) -> dict[int, dict[str, Any]]:
    """The plan's done cells (others' attempts set aside); its missing ones join ``todo``."""
    done = layout.done_cells(plan.path, {j.key for j in plan.jobs})
    layout.set_aside(plan.path, keep={a.path for a in done.values()})
    results = {}
    for job in plan.jobs:
        if job.key in done:
            results[job.index] = {k: v for k, v in done[job.key].cell.items() if k != "schema"}
        else:
            todo.append((plan, job))
    layout.write_results(plan.path, list(results.values()))
    return results


def _drive(todo: list[tuple[SweepPlan, CellJob]], results: dict[Path, dict[int, dict]],
           workers: int | None, scheduler: SchedulerLike | None) -> None:
    n = None if scheduler else min(len(todo), workers or default_workers())
    if scheduler is None and n > 1:  # compiled once here, not in every worker at once
        warm_kernels([job for _, job in todo])
    with open_executor(n, scheduler) as pool:
        futures: dict[Future, tuple[SweepPlan, CellJob]] = {}
        try:
            for plan, job in todo:
                futures[pool.executor.submit(run_cell, job)] = (plan, job)
            for fut in as_completed(futures):
                plan, job = futures[fut]
                results[plan.path][job.index] = cell_result(fut, job)
                layout.write_results(plan.path, list(results[plan.path].values()))
        except BaseException:  # Ctrl-C, SIGTERM: stop running cells, start no others
            pool.stop()
            for fut in futures:
                fut.cancel()
            raise



@dataclass(frozen=True)
class CellData:
    """One finished cell's per-trial results (``-1`` = never)."""

    values: dict[str, str]  # the cell's grid values
    run_dir: Path
    discovery: np.ndarray  # (T,) transition of the first completed sequence
    convergence: np.ndarray  # (T,) transition from which the policy stays fully correct:
    #   exact (trials/learned_transition) when the run recorded it, else the checkpoint
    checkpoint_convergence: np.ndarray  # (T,) the same at checkpoint resolution
    final_pc: np.ndarray  # (T,) policy correctness at the end of the run
    transitions: int  # the run's budget per trial


def read_cells(plan: SweepPlan) -> list[CellData]:
    """Every completed cell of a sweep, in cell order, read from its run directory."""
    from dftseq.record.reader import read_run

    out = []
    for r in sorted(layout.read_results(plan.path), key=lambda r: r["index"]):
        if r.get("status") != "completed":
            continue
        rec = read_run(plan.path / layout.RUNS / r["run_dir"], values=False)
        pc = rec.policy_correctness
        out.append(CellData(
            values=dict(r["values"]), run_dir=rec.path,
            discovery=np.asarray(rec.trials["discovery_transition"]),
            convergence=np.asarray(rec.trials.get("learned_transition",
                                                  rec.trials["convergence_transition"])),
            checkpoint_convergence=np.asarray(rec.trials["convergence_transition"]),
            final_pc=pc[:, -1] if pc.shape[1] else np.zeros(rec.n_trials),
            transitions=int(rec.transitions[-1]) if rec.n_checkpoints else 0))
    return out
