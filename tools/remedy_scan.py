"""Learner configurations on the long chains and the paper's 7-behaviour tasks, in process.

Prints one markdown table: per configuration and task, the fraction of trials whose greedy
policy is fully correct at the end and stays so (the exact ``learned_transition`` of
``dftseq.learn.tracking``) with its Wilson 95 % interval, and the Kaplan–Meier median of the
transitions to a correct policy with its 95 % interval (unlearned trials right-censored at
the budget). Same engine, seeds and budgets as ``dftseq study remedies`` (seed 0, 100
trials; chains 200,000 transitions, the shipped tasks their own run lengths), so the rows
that both compute agree to the transition. Used for the "further configurations" table of
``docs/reproduction/beyond.md``:

    python tools/remedy_scan.py                     # the table there
    python tools/remedy_scan.py "learner.kind=sarsa,learner.initial_value=1.5"  # others
    python tools/remedy_scan.py --seed 1 "learner.kind=tlearn"   # another root seed
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from dftseq.analysis.stats import wilson_interval
from dftseq.analysis.survival import censor, fmt_median, kaplan_meier
from dftseq.build import make_runner
from dftseq.spec import load_task
from dftseq.study.tasks import chain_task, write_task

TRIALS = 100
CHAIN_BUDGET = 200_000
CONFIGS = [
    "learner.kind=tlearn",
    "learner.kind=sarsa",
    "learner.kind=sarsa,learner.initial_value=2.0",
    "learner.kind=sarsa,learner.initial_value=1.5",
    "learner.kind=tlearn,exploration.per_state=true,exploration.decay=0.999",
    "learner.kind=tlearn,exploration.per_state=true,exploration.decay=0.9995",
    "learner.kind=tlearn,exploration.per_state=true,exploration.decay=0.995",
    "learner.kind=tlearn,exploration.epsilon_min=0.1",
    "learner.kind=tlearn,exploration.decay=0.99998",
    # the documented configuration (beyond.md §4) and its neighbourhood
    "learner.kind=tlearn,exploration.per_state=true,exploration.decay=0.998,learner.alpha=0.2",
    "learner.kind=tlearn,exploration.per_state=true,exploration.decay=0.998",
    "learner.kind=tlearn,exploration.per_state=true,exploration.decay=0.998,learner.alpha=0.1",
    "learner.kind=tlearn,exploration.per_state=true,exploration.decay=0.998,learner.alpha=0.5",
    "learner.kind=tlearn,exploration.per_state=true,exploration.decay=0.999,learner.alpha=0.2",
    "learner.kind=tlearn,exploration.per_state=true,exploration.decay=0.9985,learner.alpha=0.2",
    "learner.kind=tlearn,exploration.per_state=true,exploration.decay=0.997,learner.alpha=0.2",
    "learner.kind=tlearn,exploration.per_state=true,exploration.decay=0.995,learner.alpha=0.2",
    "learner.kind=sarsa,exploration.per_state=true,exploration.decay=0.998,learner.alpha=0.2",
]


def tasks(directory: Path) -> list[tuple[str, str, list[str]]]:
    """(label, task, overrides): the n = 20 chains (B = 20, 25) and the shipped tasks."""
    out = []
    for extra in (0, 5):
        data = chain_task(20, extra)
        data["name"] = f"chain_n20_b{20 + extra}"
        path, _ = write_task(data, directory)
        out.append((f"n = 20, B = {20 + extra}", str(path),
                    [f"run.transitions={CHAIN_BUDGET}"]))
    out += [("pick_place", "pick_place", []),
            ("pick_place_high_failure", "pick_place_high_failure", [])]
    return out


SEED = 0  # the root seed of every cell (``--seed``)


def learned_times(task: str, overrides: list[str]) -> tuple[np.ndarray, int]:
    """Per trial the exact transition from which the policy is correct (-1: never), and the
    budget."""
    spec = load_task(task, [*overrides, f"run.trials={TRIALS}", f"run.seed={SEED}"]).spec
    runner = make_runner(spec, np.arange(TRIALS, dtype=np.int64))
    budget = int(spec.run.transitions)
    runner.advance(budget)
    return runner.summary().learned_transition, budget


def cell(task: str, overrides: list[str]) -> str:
    times, budget = learned_times(task, overrides)
    learned = int((times >= 0).sum())
    lo, hi = wilson_interval(learned, times.size)
    t, cens = censor(times, budget)  # -1: censored at the budget
    return (f"{100 * learned / times.size:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}], "
            f"{fmt_median(kaplan_meier(t, cens))}")


def main(configs: list[str]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        columns = tasks(Path(tmp))
        print("| configuration | " + " | ".join(c[0] for c in columns) + " |")
        print("|---" * (len(columns) + 1) + "|")
        for cfg in configs:
            t0 = time.perf_counter()
            sets = [s for s in cfg.split(",") if s]
            row = [cell(task, base + sets) for _, task, base in columns]
            print(f"| `{cfg}` | " + " | ".join(row) + " |", flush=True)
            print(f"  ({time.perf_counter() - t0:.0f} s)", file=sys.stderr)


if __name__ == "__main__":
    args = sys.argv[1:]
    if args[:1] == ["--seed"]:
        SEED, args = int(args[1]), args[2:]
    main(args or CONFIGS)
