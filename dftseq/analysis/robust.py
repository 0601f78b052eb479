"""Robust aggregate statistics over trials and tasks (Agarwal et al., NeurIPS 2021, "Deep
RL at the edge of the statistical precipice"): the interquartile mean (IQM), stratified
bootstrap confidence intervals and performance profiles.

Scores are matrices ``(runs, tasks)`` per method (here runs = trials, tasks = the
conditions a comparison spans, e.g. the chain lengths). The stratified bootstrap
resamples the runs of each task independently. With the optional ``rliable`` package
(``pip install 'dftseq[robust]'``) the intervals come from ``rliable.library``'s
``StratifiedBootstrap`` (its indices drawn from a seeded generator: rliable 1.2 itself
uses numpy's global random state);
without it from ``scipy.stats.bootstrap`` given one sample per task (scipy resamples each
sample independently, which is the same stratified bootstrap). Both use a fixed seed:
the same scores always give the same interval.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from scipy import stats

CONFIDENCE = 0.95
REPS = 2000
SEED = 20121  # fixed: the same data always gives the same interval


@dataclass(frozen=True)
class Estimate:
    """A point estimate with its stratified-bootstrap confidence interval."""

    point: float
    lo: float
    hi: float


@functools.cache
def backend() -> str:
    """``"rliable"`` when the optional package imports, else ``"scipy"``."""
    try:
        import rliable.library  # noqa: F401
    except Exception:  # not installed, or broken by its dependencies' versions
        return "scipy"
    return "rliable"


def iqm(scores: np.ndarray) -> float:
    """Interquartile mean of all runs and tasks (the 25 % trimmed mean)."""
    return float(stats.trim_mean(np.asarray(scores, dtype=np.float64), 0.25, axis=None))


def _matrix(scores: np.ndarray) -> np.ndarray:
    x = np.asarray(scores, dtype=np.float64)
    return x[:, None] if x.ndim == 1 else x


def interval(scores: np.ndarray, func: Callable[[np.ndarray], float] = iqm,
             reps: int = REPS) -> Estimate:
    """``func`` of a ``(runs, tasks)`` score matrix with a stratified bootstrap 95 % CI."""
    points, lo, hi = vector_interval(scores, lambda s: np.array([func(s)]), reps)
    return Estimate(float(points[0]), float(lo[0]), float(hi[0]))


VectorFn = Callable[[np.ndarray], np.ndarray]


def vector_interval(scores: np.ndarray, func: VectorFn, reps: int = REPS
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A vector-valued ``func`` (1-D array) of the score matrix with its per-entry CIs."""
    x = _matrix(scores)
    points = np.asarray(func(x), dtype=np.float64)
    if x.shape[0] < 2 or np.all(x == x.flat[0]):
        return points, points.copy(), points.copy()
    lo, hi = (_rliable if backend() == "rliable" else _scipy)(x, func, reps)
    return points, np.minimum(lo, points), np.maximum(hi, points)


def _rliable(x: np.ndarray, func: VectorFn, reps: int) -> tuple[np.ndarray, np.ndarray]:
    from rliable import library

    class Seeded(library.StratifiedBootstrap):
        """rliable 1.2 draws its resampling indices from numpy's global random state
        whatever ``random_state`` says; draw them from a seeded generator instead."""

        def update_indices(self) -> tuple[np.ndarray, ...]:
            indices = rs.choice(self._num_items, self._args_shape, replace=True)
            return (indices, *self._strata_indices)

    rs = np.random.RandomState(SEED)
    with warnings.catch_warnings():  # arch: "random_state is deprecated"
        warnings.simplefilter("ignore", FutureWarning)
        boot = Seeded(x, random_state=np.random.RandomState(SEED))
        cis = boot.conf_int(func, reps=reps, size=CONFIDENCE, method="percentile")
    return np.asarray(cis[0], dtype=np.float64), np.asarray(cis[1], dtype=np.float64)


def _scipy(x: np.ndarray, func: VectorFn, reps: int) -> tuple[np.ndarray, np.ndarray]:
    columns = tuple(x[:, j] for j in range(x.shape[1]))

    def statistic(*cols: np.ndarray) -> np.ndarray:
        return np.asarray(func(np.column_stack(cols)), dtype=np.float64)

    with warnings.catch_warnings():  # a degenerate entry gives nan with a warning
        warnings.simplefilter("ignore")
        res = stats.bootstrap(columns, statistic, vectorized=False, paired=False,
                              n_resamples=reps, confidence_level=CONFIDENCE,
                              method="percentile", rng=np.random.default_rng(SEED))
    lo = np.asarray(res.confidence_interval.low, dtype=np.float64)
    hi = np.asarray(res.confidence_interval.high, dtype=np.float64)
    pts = statistic(*columns)
    return np.where(np.isfinite(lo), lo, pts), np.where(np.isfinite(hi), hi, pts)


def intervals(score_dict: Mapping[str, np.ndarray], func: Callable[[np.ndarray], float] = iqm,
              reps: int = REPS) -> dict[str, Estimate]:
    """:func:`interval` of every method's score matrix."""
    return {name: interval(s, func, reps) for name, s in score_dict.items()}


def profile(scores: np.ndarray, taus: np.ndarray) -> np.ndarray:
    """Performance profile: the fraction of all runs (and tasks) scoring above each τ."""
    x = _matrix(scores)
    t = np.asarray(taus, dtype=np.float64)
    return (x.reshape(-1, 1) > t.reshape(1, -1)).mean(axis=0)


def profile_band(scores: np.ndarray, taus: np.ndarray, reps: int = REPS
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The profile with a stratified bootstrap 95 % band per τ: (points, lo, hi)."""
    taus = np.asarray(taus, dtype=np.float64)
    return vector_interval(scores, lambda s: profile(s, taus), reps)


def probability_of_improvement(x: np.ndarray, y: np.ndarray, reps: int = REPS) -> Estimate:
    """P(X > Y) + P(X = Y) / 2 for random runs of the same task, averaged over tasks, with
    a stratified bootstrap CI (x and y resampled independently within each task)."""
    x, y = _matrix(x), _matrix(y)
    if x.shape != y.shape:
        raise ValueError(f"score matrices of equal shape expected, got {x.shape}, {y.shape}")
    k = x.shape[1]
    joint = np.concatenate([x, y], axis=1)  # columns: x's tasks, then y's

    def poi(s: np.ndarray) -> float:
        a, b = s[:, :k], s[:, k:]
        greater = (a[:, None, :] > b[None, :, :]).mean(axis=(0, 1))
        equal = (a[:, None, :] == b[None, :, :]).mean(axis=(0, 1))
        return float(np.mean(greater + 0.5 * equal))

    return interval(joint, poi, reps)
