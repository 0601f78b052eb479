"""Growth of the transitions to learn with the sequence length n: exponential
(log T = a + b·n, ×e^b per added behaviour) against polynomial (log T = a + c·log n).

Both are least-squares lines in log space, compared by their residual sum of squares
(same number of parameters). The per-behaviour factor e^b gets a stratified bootstrap
95 % CI (``scipy.stats.bootstrap``, the trials of each n resampled independently; in a
resample a median over the budget counts as the budget, so that bound is conservative).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy import stats

from dftseq.study.measures import censored

SEED = 20122
REPS = 1000
MIN_POINTS = 3


@dataclass(frozen=True)
class Growth:
    """The two fits over the lengths ``ns`` whose median is within the budget."""

    ns: list[int]
    medians: list[float]
    factor: float  # e^b: ×factor per added behaviour (exponential fit)
    factor_ci: tuple[float, float]
    exponent: float  # c: T ∝ n^c (polynomial fit)
    exponent_ci: tuple[float, float]
    rss_exp: float
    rss_poly: float

    @property
    def better(self) -> str:
        return "exponential" if self.rss_exp <= self.rss_poly else "polynomial"


def _slope(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Slope and residual sum of squares of the least-squares line y ~ x."""
    slope, intercept = np.polyfit(x, y, 1)
    resid = y - (intercept + slope * x)
    return float(slope), float(np.sum(resid ** 2))


def _median(x: np.ndarray, budget: float) -> float:
    return float(min(np.quantile(censored(x), 0.5, method="inverted_cdf"), budget))


def growth(per_n: dict[int, np.ndarray], budget: int) -> Growth | None:
    """Fit the per-trial transitions (``-1`` = not learned) of each length ``n``; ``None``
    when fewer than three lengths have a median within the budget."""
    ns = [n for n in sorted(per_n)
          if math.isfinite(float(np.quantile(censored(per_n[n]), 0.5, method="inverted_cdf")))]
    if len(ns) < MIN_POINTS:
        return None
    med = np.array([_median(per_n[n], budget) for n in ns])
    x = np.array(ns, dtype=np.float64)
    b, rss_e = _slope(x, np.log(med))
    c, rss_p = _slope(np.log(x), np.log(med))
    samples = tuple(np.asarray(per_n[n], dtype=np.float64) for n in ns)

    def stat(*s: np.ndarray) -> np.ndarray:
        y = np.log([max(_median(v, budget), 1.0) for v in s])
        return np.array([_slope(x, y)[0], _slope(np.log(x), y)[0]])

    with warnings.catch_warnings():  # degenerate (all-equal) resamples: nan, handled below
        warnings.simplefilter("ignore")
        res = stats.bootstrap(samples, stat, vectorized=False, paired=False,
                              n_resamples=REPS, method="percentile",
                              rng=np.random.default_rng(SEED))
    lo = np.nan_to_num(res.confidence_interval.low, nan=0.0)
    hi = np.nan_to_num(res.confidence_interval.high, nan=0.0)
    lo, hi = np.minimum(lo, [b, c]), np.maximum(hi, [b, c])
    return Growth(ns, [float(m) for m in med], math.exp(b),
                  (math.exp(lo[0]), math.exp(hi[0])), c, (float(lo[1]), float(hi[1])),
                  rss_e, rss_p)
