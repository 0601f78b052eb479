"""Statistics over trials: bootstrap confidence intervals, probability of improvement,
Mann-Whitney U, Wilson intervals, medians with quartiles.

Bootstraps use ``scipy.stats.bootstrap`` (percentile method, which stays defined when
every trial has the same value) with a fixed seed, so tables and figures are the same
on every call for the same data.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

CONFIDENCE = 0.95
N_RESAMPLES = 2000
SEED = 20120  # fixed: the same data always gives the same interval


def bootstrap_mean_ci(x: np.ndarray, confidence: float = CONFIDENCE,
                      n_resamples: int = N_RESAMPLES) -> tuple[float, float]:
    """Bootstrap CI of the mean of ``x`` (1-D); degenerate samples give a zero-width CI."""
    x = np.asarray(x, dtype=np.float64)
    if x.size == 0:
        return (float("nan"), float("nan"))
    if x.size < 2 or np.all(x == x[0]):
        return (float(x.mean()), float(x.mean()))
    res = stats.bootstrap((x,), np.mean, confidence_level=confidence, n_resamples=n_resamples,
                          method="percentile", rng=np.random.default_rng(SEED))
    return (float(res.confidence_interval.low), float(res.confidence_interval.high))


def bootstrap_band(curves: np.ndarray, confidence: float = CONFIDENCE,
                   n_resamples: int = 1000) -> tuple[np.ndarray, np.ndarray]:
    """Per-checkpoint bootstrap CI of the mean over trials of ``curves`` (T, C)."""
    curves = np.asarray(curves, dtype=np.float64)
    mean = curves.mean(axis=0)
    if curves.shape[0] < 2 or curves.shape[1] == 0:
        return mean.copy(), mean.copy()
    res = stats.bootstrap((curves,), np.mean, axis=0, vectorized=True, batch=100,
                          confidence_level=confidence, n_resamples=n_resamples,
                          method="percentile", rng=np.random.default_rng(SEED))
    lo = np.asarray(res.confidence_interval.low, dtype=np.float64)
    hi = np.asarray(res.confidence_interval.high, dtype=np.float64)
    constant = np.all(curves == curves[:1], axis=0)  # scipy returns nan there
    lo[constant], hi[constant] = mean[constant], mean[constant]
    return lo, hi


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """P(X > Y) + P(X = Y) / 2 for a random trial of each (higher = x better): the
    Mann-Whitney U of x divided by n·m."""
    return mann_whitney(x, y).prob


@dataclass(frozen=True)
class MannWhitney:
    """Two-sided Mann-Whitney U test of x against y, and U / (n·m) = P(X > Y) + P(X = Y)/2."""

    u: float
    p: float
    prob: float


def mann_whitney(x: np.ndarray, y: np.ndarray) -> MannWhitney:
    """Two-sided Mann-Whitney U; ``u`` and ``p`` are ``nan`` when a sample is empty or all
    values are equal (``prob`` is then 0.5, or ``nan`` for an empty sample)."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if x.size == 0 or y.size == 0:
        return MannWhitney(float("nan"), float("nan"), float("nan"))
    both = np.concatenate([x, y])
    if np.all(both == both[0]):
        return MannWhitney(float("nan"), float("nan"), 0.5)
    res = stats.mannwhitneyu(x, y, alternative="two-sided")
    u = float(res.statistic)
    return MannWhitney(u, float(res.pvalue), u / (x.size * y.size))


def wilson_interval(successes: int, n: int, confidence: float = CONFIDENCE
                    ) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (``scipy.stats.binomtest``);
    ``nan`` when there are no trials."""
    if n <= 0:
        return (float("nan"), float("nan"))
    ci = stats.binomtest(int(successes), int(n)).proportion_ci(confidence_level=confidence,
                                                                method="wilson")
    return (float(ci.low), float(ci.high))


def median_iqr(x: np.ndarray) -> tuple[float, float, float] | None:
    """(median, first quartile, third quartile), or ``None`` for an empty sample."""
    x = np.asarray(x, dtype=np.float64)
    if x.size == 0:
        return None
    q1, med, q3 = np.percentile(x, [25, 50, 75])
    return float(med), float(q1), float(q3)
