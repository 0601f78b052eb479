"""A cell's small summary: rates and final policy correctness with 95 % intervals.

Rates (discovery, convergence) get Wilson score intervals (exact enough at 0 and 1, no
random draws); the mean final policy correctness gets the percentile bootstrap of
:mod:`dftseq.analysis.stats` (fixed seed: the same data always gives the same interval).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dftseq.analysis.stats import bootstrap_mean_ci, wilson_interval


def wilson(successes: int, n: int) -> tuple[float, float]:
    """Wilson score 95 % interval of a binomial proportion (scipy's ``binomtest``)."""
    return wilson_interval(successes, n)


def _median(x: np.ndarray) -> float | None:
    return float(np.median(x)) if x.size else None


def summarize(final_pc: np.ndarray, discovery: np.ndarray, convergence: np.ndarray
              ) -> dict[str, Any]:
    """Summary of one cell from per-trial arrays (``-1`` = never discovered / converged)."""
    final_pc = np.asarray(final_pc, dtype=np.float64)
    discovery, convergence = np.asarray(discovery), np.asarray(convergence)
    n = int(final_pc.size)
    n_disc, n_conv = int(np.sum(discovery >= 0)), int(np.sum(convergence >= 0))
    lo, hi = bootstrap_mean_ci(final_pc)
    return {
        "trials": n,
        "final_policy_correctness_mean": float(final_pc.mean()) if n else None,
        "final_policy_correctness_ci": [lo, hi],
        "final_policy_perfect_rate": float(np.mean(final_pc >= 1.0)) if n else None,
        "discovery_rate": n_disc / n if n else None,
        "discovery_rate_ci": list(wilson(n_disc, n)),
        "discovery_transition_median": _median(discovery[discovery >= 0]),
        "convergence_rate": n_conv / n if n else None,
        "convergence_rate_ci": list(wilson(n_conv, n)),
        "convergence_transition_median": _median(convergence[convergence >= 0]),
    }


def summarize_run(run_dir: Any) -> dict[str, Any]:
    """Summary of a finished run directory, read from its ``data.h5``."""
    from dftseq.record.reader import read_run

    rec = read_run(run_dir, values=False)
    final = rec.policy_correctness[:, -1] if rec.n_checkpoints else np.zeros(rec.n_trials)
    return summarize(final, rec.trials["discovery_transition"],
                     rec.trials["convergence_transition"])
