"""Old vs new node arithmetic of the neural agent: are the learning statistics unchanged?

The SIMD kernel (branch-free sigmoid, 8-lane Box-Muller node noise: docs/neural.md) changes
the neural agent's data for a given seed. This study runs ``tasks/pick_place_neural.yaml``
(node-only, egreedy) with the same seeds under the code checked out at ``--old-src`` (e.g.
``git archive d85d7c7 | tar -x -C /tmp/old``) and under the importable (new) code, and
compares per trial: the first solve (transition of the first completed sequence), the
policy correctness at the end, and the time steps per transition, by Mann-Whitney U
(two-sided) and medians. Prints one JSON line. Not a test: a record for docs/neural.md.

    python tools/neural_numerics_study.py --old-src /tmp/old --trials 40 --transitions 4000
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TASK = ROOT / "tasks" / "pick_place_neural.yaml"


def run_here(trials: int, transitions: int, seed: int,
             overrides: list[str]) -> dict[str, list[float]]:
    """Per-trial statistics of the importable dftseq (batched runner, all trials one block)."""
    from dftseq import build
    from dftseq.behavior.batched import BatchedNeuralRunner
    from dftseq.behavior.neural_agent import C_TICKS
    from dftseq.spec import load_task

    spec = load_task(TASK, overrides=overrides).spec
    world, params = build.world_model(spec), build.learner_params(spec)
    r = BatchedNeuralRunner(world, params, seed, np.arange(trials), spec.neural)
    r.advance(transitions)
    snap = r.snapshot()
    return {"first_solve": r.summary().discovery_transition.astype(float).tolist(),
            "final_policy_correctness": np.asarray(snap.policy_correctness, float).tolist(),
            "time_steps_per_transition": (r.counters[:, C_TICKS] / transitions).tolist()}


def run_old(src: str, trials: int, transitions: int, seed: int,
            overrides: list[str]) -> dict[str, list[float]]:
    """:func:`run_here` in a subprocess importing dftseq from ``src``."""
    env = {**os.environ, "PYTHONPATH": str(Path(src).resolve()), "PYTHONWARNINGS": "ignore"}
    cmd = [sys.executable, __file__, "--worker", "--trials", str(trials), "--transitions",
           str(transitions), "--seed", str(seed), *(f"--set={o}" for o in overrides)]
    out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True, cwd=src)
    return json.loads(out.stdout.strip().splitlines()[-1])


def compare(old: dict[str, list[float]], new: dict[str, list[float]],
            transitions: int) -> dict[str, dict]:
    """Mann-Whitney p (two-sided), medians and IQRs per statistic; a trial that never
    solved counts as solving at ``transitions + 1`` (censored: ranked last)."""
    from scipy.stats import mannwhitneyu

    res = {}
    for k in old:
        a, b = np.asarray(old[k], float), np.asarray(new[k], float)
        extra = {}
        if k == "first_solve":  # -1: never solved
            extra = {"unsolved_old": int((a < 0).sum()), "unsolved_new": int((b < 0).sum())}
            a, b = (np.where(x < 0, transitions + 1.0, x) for x in (a, b))
        p = float(mannwhitneyu(a, b, alternative="two-sided").pvalue)
        res[k] = {"median_old": float(np.median(a)), "median_new": float(np.median(b)),
                  "iqr_old": np.percentile(a, [25, 75]).tolist(),
                  "iqr_new": np.percentile(b, [25, 75]).tolist(),
                  "mann_whitney_p": round(p, 4), **extra}
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--old-src", help="a checkout of the old code (its repository root)")
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--transitions", type=int, default=4000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--set", action="append", default=[], help="a task override, e.g. "
                    "neural.selection=competitive (repeatable)")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        print(json.dumps(run_here(a.trials, a.transitions, a.seed, a.set)))
        return
    if not a.old_src:
        ap.error("--old-src is required")
    old = run_old(a.old_src, a.trials, a.transitions, a.seed, a.set)
    new = run_here(a.trials, a.transitions, a.seed, a.set)
    same = int(np.sum(np.asarray(old["first_solve"]) == np.asarray(new["first_solve"])))
    print(json.dumps({"study": "neural_numerics", "task": TASK.name, "overrides": a.set,
                      "trials": a.trials, "transitions": a.transitions, "seed": a.seed,
                      "trials_with_the_same_first_solve": same,
                      "stats": compare(old, new, a.transitions)}))


if __name__ == "__main__":
    main()
