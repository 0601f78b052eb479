"""Sweep wall time: a 2 x 2 x 2 grid on pick_place (100 trials x 20,000 transitions per
cell), on local processes and on a Dask LocalCluster with the same worker count.
Prints one JSON line.

    python bench/bench_sweep.py [--workers 2] [--trials 100] [--no-dask]
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

TASK = Path(__file__).resolve().parents[1] / "tasks" / "pick_place.yaml"
GRID = ["learner.alpha=0.05,0.1", "reward.shaping.enabled=true,false",
        "learner.kind=tlearn,sarsa"]


def _sweep(root: Path, trials: int, workers: int, scheduler: str | None) -> dict:
    from dftseq.sweep.runner import plan_sweep, run_sweep

    plan = plan_sweep(TASK, GRID, ["run.transitions=20000"], trials=trials, sweeps_dir=root)
    t0 = time.perf_counter()
    out = run_sweep(plan, workers=workers, scheduler=scheduler)
    wall = time.perf_counter() - t0
    assert not out.failed, out.failed
    return {"wall_s": round(wall, 2),
            "cell_s_sum": round(sum(r["wall_s"] for r in out.results), 2),
            "final_pc": [round(r["summary"]["final_policy_correctness_mean"], 4)
                         for r in out.results]}


def _warm_up() -> None:
    """Compile (or load from numba's cache) the kernels once, before anything is timed."""
    from dftseq.build import learner_params, world_model
    from dftseq.learn.engine import run_trials
    from dftseq.spec import load_task

    for kind in ("tlearn", "sarsa"):
        spec = load_task(TASK, [f"learner.kind={kind}"]).spec
        run_trials(world_model(spec), learner_params(spec), 0, 2, 10, 5)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--no-dask", action="store_true")
    args = ap.parse_args()
    result = {"bench": "sweep", "cells": 8, "trials": args.trials, "transitions": 20000,
              "workers": args.workers}
    _warm_up()
    with tempfile.TemporaryDirectory() as tmp:
        local = _sweep(Path(tmp) / "local", args.trials, args.workers, None)
        result["local"] = {k: v for k, v in local.items() if k != "final_pc"}
        if not args.no_dask:
            from distributed import LocalCluster

            t0 = time.perf_counter()
            with LocalCluster(n_workers=args.workers, processes=True, threads_per_worker=1,
                              dashboard_address=None) as cluster:
                start = time.perf_counter() - t0
                dask = _sweep(Path(tmp) / "dask", args.trials, args.workers,
                              cluster.scheduler_address)
            result["dask"] = {"cluster_start_s": round(start, 2),
                              **{k: v for k, v in dask.items() if k != "final_pc"}}
            result["identical_results"] = dask["final_pc"] == local["final_pc"]
    print(json.dumps(result))


if __name__ == "__main__":
    main()
