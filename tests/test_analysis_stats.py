"""Statistics: bootstrap CIs, probability of improvement, Mann-Whitney U; Fig. 4 adjacency."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as sps

from dftseq.analysis import stats
from dftseq.analysis.figures import adjacency


def test_bootstrap_ci_covers_the_mean_and_is_deterministic():
    x = np.random.default_rng(3).normal(5.0, 1.0, 200)
    lo, hi = stats.bootstrap_mean_ci(x)
    assert lo < x.mean() < hi
    half = 1.96 * x.std(ddof=1) / np.sqrt(x.size)  # normal approximation
    assert hi - lo == pytest.approx(2 * half, rel=0.15)
    assert stats.bootstrap_mean_ci(x) == (lo, hi)


def test_bootstrap_of_constant_data_has_zero_width():
    assert stats.bootstrap_mean_ci(np.ones(10)) == (1.0, 1.0)
    assert stats.bootstrap_mean_ci(np.array([0.5])) == (0.5, 0.5)


def test_band_per_checkpoint():
    rng = np.random.default_rng(0)
    curves = np.clip(rng.normal(np.linspace(0, 1, 20), 0.2, (50, 20)), 0, 1)
    curves[:, 0] = 0.0  # a constant column (all trials at 0) gets a zero-width band
    lo, hi = stats.bootstrap_band(curves)
    mean = curves.mean(axis=0)
    assert lo.shape == hi.shape == (20,)
    assert lo[0] == hi[0] == 0.0
    assert np.all(lo[1:] < mean[1:]) and np.all(mean[1:] < hi[1:])


def test_probability_of_improvement():
    assert stats.probability_of_improvement(np.array([2, 3]), np.array([0, 1])) == 1.0
    assert stats.probability_of_improvement(np.array([0, 1]), np.array([2, 3])) == 0.0
    assert stats.probability_of_improvement(np.array([1, 1]), np.array([1, 1])) == 0.5
    x, y = np.array([1.0, 2.0, 3.0]), np.array([2.0, 2.0])
    # P(x > y) = 1/3, P(x = y) = 1/3  ->  1/3 + 1/6
    assert stats.probability_of_improvement(x, y) == pytest.approx(0.5)


def test_mann_whitney_matches_scipy_and_the_probability():
    rng = np.random.default_rng(1)
    x, y = rng.normal(0.3, 1, 40), rng.normal(0, 1, 30)
    mw = stats.mann_whitney(x, y)
    ref = sps.mannwhitneyu(x, y, alternative="two-sided")
    assert mw.u == ref.statistic and mw.p == ref.pvalue
    assert mw.u / (40 * 30) == pytest.approx(stats.probability_of_improvement(x, y))
    assert np.isnan(stats.mann_whitney(np.ones(3), np.ones(4)).p)


def test_median_iqr():
    assert stats.median_iqr(np.array([1, 2, 3, 4, 5])) == (3.0, 2.0, 4.0)
    assert stats.median_iqr(np.array([])) is None


def test_adjacency_is_symmetrised_then_row_normalised():
    t = np.zeros((3, 3))
    t[0, 1], t[1, 2], t[2, 0] = 4.0, 2.0, -1.0  # negatives count as 0
    a = adjacency(t, 3)
    expect = np.array([[0, 1, 0], [4 / 6, 0, 2 / 6], [0, 1, 0]])
    np.testing.assert_allclose(a, expect)
    np.testing.assert_allclose(a.sum(axis=1), 1.0)


def test_adjacency_of_q_maps_behaviours_to_their_cos_states():
    q = np.zeros((3, 2))  # states a, b, F; behaviours a, b
    q[2, 0] = 1.0  # F -> a
    a = adjacency(q, 3)
    assert a[2, 0] == 1.0 and a[0, 2] == 1.0 and a[1].sum() == 0.0
