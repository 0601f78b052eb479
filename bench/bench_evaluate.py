"""Robustness targets of the youBot world, checked on a trained run; prints ONE JSON line.

    python bench/bench_evaluate.py RUN_DIR [--episodes 50] [--seed 0] [--scripted]
        [--reset scene|robot|none] [--max-restarts 3]

Runs ``dftseq evaluate`` twice on fresh randomised scenes (results also land in
``RUN_DIR/evaluate/``): without perturbation, target >= 90 % of the episodes deposit (within
3 restarts; the rate without any restart is reported too); with ``--perturb all`` (every
perturbation together: push, drop and noise, and since issue 19 container, slip, blackout,
distractor and floor), target >= 70 % deposit within 3 restarts. ``--reset`` is what a failure
puts back (default: the task's ``bullet.reset``); the issue-19 targets are for ``none`` with
``--max-restarts 5``. Rates come with Wilson
95 % intervals; ``wall_s`` is measured on a shared machine, ``cpu_s`` is process CPU time.
"""

from __future__ import annotations

import argparse
import json
import time

from dftseq.bullet.evaluate import evaluate

TARGETS = {"none": 0.90, "all": 0.70}


def figures(summary: dict) -> dict:
    d, d0 = summary["deposit"], summary["deposit_without_restart"]
    f = summary["failures"]
    return {"deposit_rate": d["rate"], "deposit_ci95": d["ci95"],
            "deposit_without_restart_rate": d0["rate"],
            "episode_time_s_mean": round(summary["episode_time_s"]["mean"], 2),
            "failures": f["occurred"], "failures_by_cause": f["by_cause"],
            "episodes_with_failure": f["episodes_with_failure"],
            "recovered": f["recovered"]["count"], "restarts_max": summary["restarts"]["max"],
            "deposit_first_try": summary["deposit_first_try"]["count"],
            "deposit_recovered_without_reset":
                summary["deposit_recovered_without_reset"]["count"],
            "deposit_after_reset": summary["deposit_after_reset"]["count"],
            "silent": summary["silent"]["count"],
            "perturbations_applied": summary["perturbations_applied"],
            "wall_s": round(summary["wall_s"], 1), "cpu_s": round(summary["cpu_s"], 1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir")
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scripted", action="store_true")
    ap.add_argument("--perturb", nargs="+", default=list(TARGETS), choices=list(TARGETS))
    ap.add_argument("--reset", choices=("scene", "robot", "none"), default=None)
    ap.add_argument("--max-restarts", type=int, default=3)
    args = ap.parse_args()
    out: dict = {"bench": "evaluate", "run": args.run_dir, "episodes": args.episodes,
                 "seed": args.seed, "policy": "scripted" if args.scripted else "greedy",
                 "reset": args.reset, "max_restarts": args.max_restarts}
    t0 = time.perf_counter()
    for perturb in args.perturb:
        path, summary = evaluate(args.run_dir, args.episodes, perturb, args.seed,
                                 args.scripted, max_restarts=args.max_restarts,
                                 reset=args.reset)
        fig = figures(summary)
        fig["target"] = TARGETS[perturb]
        fig["met"] = fig["deposit_rate"] >= TARGETS[perturb]
        fig["results"] = str(path)
        out[perturb] = fig
    out["wall_s"] = round(time.perf_counter() - t0, 1)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
