"""Parallel efficiency of trials on workers: 1 vs 2 local worker processes vs a Dask
LocalCluster of 2 workers, for the neural agent (pick_place_neural) or the youBot task.

Prints ONE JSON line. Targets (issue 10): 2 workers >= 1.8x the throughput of 1 worker,
Dask LocalCluster (2 workers) >= 1.6x. Each setup builds its blocks and runs a warm-up
advance first (worker start-up and loading compiled code are not timed), then times
``advance(n)``. Throughput is given per wall second (the machine is shared: measured
under load) and per CPU second of the workers (their ``time.process_time``), whose ratio
to 1 worker shows the cost of splitting independently of the load.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from dftseq.run.parallel import block_runners
from dftseq.spec import load_task

ROOT = Path(__file__).resolve().parents[1]
TASKS = {"neural": "pick_place_neural.yaml", "bullet": "pick_place_bullet.yaml"}


def measure(spec, trials: int, n: int, **where) -> dict[str, float]:
    with block_runners(**where) as factory:
        runner = factory(spec, np.arange(trials))
        runner.advance(2)  # start the workers, build the blocks, load compiled code
        cpu0, w = runner.worker_cpu_s, time.perf_counter()
        runner.advance(n)
        wall, cpu = time.perf_counter() - w, runner.worker_cpu_s - cpu0
    total = trials * n
    return {"transitions_per_s": total / wall, "transitions_per_worker_cpu_s": total / cpu,
            "wall_s": wall}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--level", choices=sorted(TASKS), default="neural")
    ap.add_argument("--trials", type=int, default=8)
    ap.add_argument("--transitions", type=int, default=2000)
    ap.add_argument("--no-dask", action="store_true")
    a = ap.parse_args()
    spec = load_task(ROOT / "tasks" / TASKS[a.level],
                     [f"run.trials={a.trials}", "run.checkpoint_every=1000000"]).spec
    one = measure(spec, a.trials, a.transitions, workers=1)
    two = measure(spec, a.trials, a.transitions, workers=2)
    out = {"benchmark": "parallel", "level": a.level, "trials": a.trials,
           "transitions": a.transitions, "one_worker": one, "two_workers": two,
           "speedup_2_workers": two["transitions_per_s"] / one["transitions_per_s"],
           "cpu_efficiency_2_workers": (two["transitions_per_worker_cpu_s"]
                                        / one["transitions_per_worker_cpu_s"]),
           "target_speedup_2_workers": 1.8, "target_speedup_dask": 1.6}
    if not a.no_dask:
        from distributed import LocalCluster

        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None) as cluster:
            dask = measure(spec, a.trials, a.transitions, scheduler=cluster.scheduler_address)
        out["dask_2_workers"] = dask
        out["speedup_dask"] = dask["transitions_per_s"] / one["transitions_per_s"]
        out["cpu_efficiency_dask"] = (dask["transitions_per_worker_cpu_s"]
                                      / one["transitions_per_worker_cpu_s"])
    print(json.dumps({k: (round(v, 3) if isinstance(v, float) else
                          {kk: round(vv, 2) for kk, vv in v.items()} if isinstance(v, dict)
                          else v) for k, v in out.items()}))


if __name__ == "__main__":
    main()
