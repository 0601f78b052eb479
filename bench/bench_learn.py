"""Benchmark of the compiled learning engine; prints ONE JSON line.

    python bench/bench_learn.py            # speed (warm numba cache)
    python bench/bench_learn.py --cold     # also measure a cold JIT compile
    python bench/bench_learn.py --learning # learning figures of docs/learning.md instead

Speed: agent-transitions per second for ``tlearn`` and ``sarsa`` on pick_place with 100
trials and metrics checkpointed every 200 transitions (20,000 transitions per trial, best
and median of ``--repeat`` runs), and the end-to-end wall time of the full high-failure
experiment (100 trials x 150,000 transitions, checkpoints every 1000) per learner.
JIT time (first call: compile or cache load) is reported separately, never included.
Targets (issue 2): >= 20 M transitions/s, < 5 s per learner for the high-failure run.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path


def _args() -> argparse.Namespace:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cold", action="store_true", help="compile into an empty numba cache")
    ap.add_argument("--learning", action="store_true", help="measure learning, not speed")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--seed", type=int, default=0)
    return ap.parse_args()


ARGS = _args()
if ARGS.cold:  # must happen before numba is imported
    import atexit
    import shutil

    _cache_dir = tempfile.mkdtemp(prefix="dftseq-numba-")
    os.environ["NUMBA_CACHE_DIR"] = _cache_dir
    atexit.register(shutil.rmtree, _cache_dir, ignore_errors=True)

import numpy as np  # noqa: E402

from dftseq.learn.engine import Results, run_trials  # noqa: E402
from dftseq.learn.metrics import first_correct_transition  # noqa: E402
from dftseq.learn.params import KINDS, LearnerParams  # noqa: E402
from dftseq.worlds.abstract.examples import chain_world  # noqa: E402
from dftseq.worlds.abstract.model import WorldModel  # noqa: E402

TASKS = Path(__file__).resolve().parents[1] / "tasks"


def _task(name: str, sets: list[str]) -> tuple[WorldModel, LearnerParams, int]:
    """World, learner and run length of a shipped task file with ``--set`` overrides."""
    from dftseq.build import learner_params, world_model
    from dftseq.spec import load_task

    spec = load_task(TASKS / f"{name}.yaml", sets).spec
    return world_model(spec), learner_params(spec), spec.run.transitions


def speed() -> dict:
    world, _, _ = _task("pick_place", [])
    out: dict = {"bench": "learn", "trials": ARGS.trials, "threads": _threads()}
    t0, c0 = time.perf_counter(), time.process_time()
    for kind in ("tlearn", "sarsa"):
        run_trials(world, LearnerParams(kind=KINDS[kind]), 0, 2, 400, 200)
    out["jit_first_call_s"] = round(time.perf_counter() - t0, 2)
    out["jit_first_call_cpu_s"] = round(time.process_time() - c0, 2)
    out["jit_cache"] = "cold" if ARGS.cold else "default"
    n = 20_000
    for kind in ("tlearn", "sarsa"):
        p = LearnerParams(kind=KINDS[kind])
        times, cpu = [], []
        for r in range(ARGS.repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            run_trials(world, p, ARGS.seed + r, ARGS.trials, n, 200)
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        total = ARGS.trials * n
        out[f"{kind}_Mtps_best"] = round(total / min(times) / 1e6, 2)
        out[f"{kind}_Mtps_median"] = round(total / float(np.median(times)) / 1e6, 2)
        # CPU time per transition: what the cores would give without other load
        out[f"{kind}_cpu_ns_per_transition"] = round(float(np.median(cpu)) / total * 1e9, 1)
    for kind in ("tlearn", "sarsa"):
        t0 = time.perf_counter()  # end to end: load and validate the task, build, run, metrics
        hf, params, n = _task("pick_place_high_failure", [f"learner.kind={kind}"])
        res = run_trials(hf, params, ARGS.seed, ARGS.trials, n, 1000)
        _ = res.convergence_transition
        out[f"high_failure_{kind}_s"] = round(time.perf_counter() - t0, 2)
    out["load_average_1min"] = round(os.getloadavg()[0], 2)  # other jobs on the machine
    out["target_Mtps"] = 20.0
    out["target_high_failure_s"] = 5.0
    return out


def _threads() -> int:
    import numba

    return int(numba.get_num_threads())


def _censored_stats(x: np.ndarray) -> dict:
    """Median and quartiles of a transition count where −1 means "never" (treated as +inf)."""
    v = np.where(x < 0, np.inf, x.astype(float))
    q = np.percentile(v, [25, 50, 75], method="inverted_cdf")  # an actual sample, no inf-inf
    return {
        "found": round(float(np.mean(x >= 0)), 3),
        "q25": None if np.isinf(q[0]) else float(q[0]),
        "median": None if np.isinf(q[1]) else float(q[1]),
        "q75": None if np.isinf(q[2]) else float(q[2]),
    }


def _summary(res: Results) -> dict:
    final = res.policy_correctness[:, -1]
    return {
        "discovery": _censored_stats(res.discovery_transition),
        "first_correct": _censored_stats(
            first_correct_transition(res.policy_correctness, res.transitions)),
        "convergence": _censored_stats(res.convergence_transition),
        "final_correctness_mean": round(float(final.mean()), 4),
        "final_all_correct": round(float(np.mean(final >= 1.0)), 3),
        "final_min_margin_median": round(float(np.median(res.margins[:, -1].min(axis=1))), 4),
        "discovery_time_step": _censored_stats(res.discovery_time_step),
    }


DEPOSIT_ANYWHERE = ["failure.anywhere.approach_deposit=0.1",
                    "failure.anywhere.open_gripper=0.05"]
CONDITIONS = {
    # name: (task file, --set overrides, checkpoint_every); None = chain-only hand-built world
    "shaping": ("pick_place", [], 200),
    "shaping_50k": ("pick_place", ["run.transitions=50000"], 500),
    "no_shaping": ("pick_place", ["reward.shaping.enabled=false", "run.transitions=150000"],
                   1000),
    "shaping_no_trace": ("pick_place", ["learner.lambda=0"], 200),
    "shaping_no_trace_50k": ("pick_place", ["learner.lambda=0", "run.transitions=50000"], 500),
    "high_failure": ("pick_place_high_failure", [], 1000),
    "deposit_anywhere/shaping": ("pick_place", DEPOSIT_ANYWHERE, 200),
    "deposit_anywhere/shaping_50k": ("pick_place", [*DEPOSIT_ANYWHERE, "run.transitions=50000"],
                                     500),
    "deposit_anywhere/high_failure": ("pick_place_high_failure", DEPOSIT_ANYWHERE, 1000),
    "chain_only/shaping": (None, [], 200),
}
# the other learners on the high-failure task (name suffix -> --set overrides)
BASELINES = {"tmax": ["learner.bootstrap=max"], "qlambda": ["learner.kind=qlambda"]}


def learning() -> dict:
    """Every condition for both learners from the shipped task files (100 trials, seed 0)."""
    out: dict = {"bench": "learning", "trials": ARGS.trials, "seed": ARGS.seed}
    for name, (task, sets, every) in CONDITIONS.items():
        for kind in ("tlearn", "sarsa"):
            if task is None:  # learning.md §6: only the correct transition is possible
                world, n = chain_world(7, p_fail=0.05), 20_000
                params = LearnerParams(kind=KINDS[kind])
            else:
                world, params, n = _task(task, [*sets, f"learner.kind={kind}"])
            res = run_trials(world, params, ARGS.seed, ARGS.trials, n, every)
            out[f"{name}/{kind}"] = _summary(res)
    for label, sets in BASELINES.items():
        world, params, n = _task("pick_place_high_failure", sets)
        res = run_trials(world, params, ARGS.seed, ARGS.trials, n, 1000)
        out[f"high_failure/{label}"] = _summary(res)
    return out


if __name__ == "__main__":
    result = learning() if ARGS.learning else speed()
    json.dump(result, sys.stdout, separators=(",", ":"))
    sys.stdout.write("\n")
