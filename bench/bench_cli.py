"""Wall time of the user's tour on pick_place: train -> plot -> compare (subprocesses).

Runs the installed CLI as a new user would, in a temporary directory, and prints ONE
JSON line: seconds per step, the train step's agent-transitions per second, and the
recorder's share (train wall time minus the engine alone on the same work).

    python bench/bench_cli.py [--trials 100]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
TASK = ROOT / "tasks" / "pick_place.yaml"


def timed(cmd: list[str], cwd: Path) -> tuple[float, str]:
    t0 = time.perf_counter()
    done = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, check=True)
    return time.perf_counter() - t0, done.stdout.strip().splitlines()[-1]


def engine_only(trials: int) -> float:
    """The engine alone: the same trials and checkpoints, no recording."""
    from dftseq.build import make_runner
    from dftseq.spec import load_task

    spec = load_task(TASK, [f"run.trials={trials}"]).spec
    runner = make_runner(spec, np.arange(trials))
    runner.advance(1)  # compile / load the cache outside the timing
    runner = make_runner(spec, np.arange(trials))
    t0 = time.perf_counter()
    while runner.transitions_done < spec.run.transitions:
        runner.advance(spec.run.checkpoint_every)
        runner.snapshot()
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--trials", type=int, default=100)
    args = parser.parse_args()
    cli = [sys.executable, "-m", "dftseq.cli.main", "-q"]
    trials = ["--trials", str(args.trials)]
    with tempfile.TemporaryDirectory() as tmp:
        cwd = Path(tmp)
        t_train, run = timed([*cli, "train", str(TASK), *trials], cwd)
        t_plot, _ = timed([*cli, "plot", run], cwd)
        t_compare, _ = timed([*cli, "compare", "sarsa", "tlearn", "--task", str(TASK),
                              *trials], cwd)
        manifest = json.loads((cwd / run / "manifest.json").read_text())
    transitions = manifest["transitions"] * manifest["n_trials"]
    t_engine = engine_only(args.trials)
    print(json.dumps({
        "task": "pick_place", "trials": args.trials, "transitions_per_trial":
        manifest["transitions"], "train_s": round(t_train, 2), "plot_s": round(t_plot, 2),
        "compare_s": round(t_compare, 2), "total_s": round(t_train + t_plot + t_compare, 2),
        "train_run_s": manifest["duration_s"],
        "engine_only_s": round(t_engine, 3),
        "train_agent_transitions_per_s": round(transitions / t_train),
        "load_average_1min": round(os.getloadavg()[0], 2),
    }))


if __name__ == "__main__":
    main()
