"""Known answers for ``dftseq.analysis.survival`` (issue 21, items 1 and 5): the Kaplan–Meier
band against Greenwood's formula on the log-log scale, the Brookmeyer–Crowley median
interval read off that band, and the censored log-normal AFT fit against its closed form
without censoring (ordinary least squares with σ̂² = RSS/n and Var(b̂) = σ̂²/Sxx)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as st

from dftseq.analysis import survival as sv

Z95 = 1.959963984540054


def greenwood_loglog(times, censored, z=Z95):
    """S(t) and its log-log band at each distinct time, by hand (Kalbfleisch–Prentice):
    v = Σ d/(n(n−d)) / (log S)², band = S^exp(±z√v)."""
    t, c = np.asarray(times, float), np.asarray(censored, bool)
    out = []
    s, g = 1.0, 0.0
    for u in np.unique(t):
        n = np.sum(t >= u)
        d = np.sum((t == u) & ~c)
        if d:
            s *= 1 - d / n
            g += d / (n * (n - d)) if n > d else math.inf
        if 0 < s < 1 and math.isfinite(g):
            w = z * math.sqrt(g) / abs(math.log(s))
            out.append((u, s, s ** math.exp(w), s ** math.exp(-w)))
        else:
            out.append((u, s, None, None))
    return out


def test_kaplan_meier_band_is_greenwood_on_the_log_log_scale():
    t = np.array([1, 2, 2, 3, 4, 5, 6, 6, 7, 9.0])
    c = np.array([0, 0, 1, 0, 0, 1, 0, 0, 1, 1], bool)
    km = sv.kaplan_meier(t, c)
    hand = greenwood_loglog(t, c)
    np.testing.assert_allclose(km.times, [u for u, *_ in hand])
    np.testing.assert_allclose(km.survival, [s for _, s, *_ in hand])
    for i, (_, _, lo, hi) in enumerate(hand):
        if lo is not None:
            assert km.low[i] == pytest.approx(lo, rel=1e-9)
            assert km.high[i] == pytest.approx(hi, rel=1e-9)
    assert km.n == 10 and km.events == 6 and km.censored == 4


def test_kaplan_meier_median_and_its_interval_from_the_band():
    t = np.array([1, 2, 2, 3, 4, 5, 6, 6, 7, 9.0])
    c = np.array([0, 0, 1, 0, 0, 1, 0, 0, 1, 1], bool)
    km = sv.kaplan_meier(t, c)
    hand = greenwood_loglog(t, c)
    # the median: the first time S ≤ 1/2; its CI: the first times the band's ends are ≤ 1/2
    med = next(u for u, s, *_ in hand if s <= 0.5)
    assert km.median == med
    lo = next(u for u, _, low, _ in hand if low is not None and low <= 0.5)
    assert km.median_ci[0] == lo
    assert km.median_ci[0] <= km.median <= km.median_ci[1]
    # the band's upper end stays above 1/2 wherever it is defined here: no finite upper end
    his = [h for *_, h in hand if h is not None]
    if all(h > 0.5 for h in his):
        assert math.isinf(km.median_ci[1]) or km.median_ci[1] > km.median


def test_kaplan_meier_median_exactly_at_one_half_and_band_at_the_ends():
    # 4 events, no censoring: S = 3/4, 1/2, 1/4, 0; the median is 2, where S is exactly 1/2
    km = sv.kaplan_meier(np.array([4, 3, 2, 1.0]), np.zeros(4, bool))
    np.testing.assert_allclose(km.survival, [0.75, 0.5, 0.25, 0.0])
    assert km.median == 2.0
    # at S = 0 the log-log band is undefined: it is reported as [0, 1]
    assert km.low[-1] == 0.0 and km.high[-1] == 1.0
    assert km.fraction_by(2.0) == 0.5 and km.fraction_by(1.999) == 0.25
    assert km.fraction_by(100) == 1.0


def test_kaplan_meier_confidence_widens_the_band():
    t = np.arange(1, 21, dtype=float)
    c = (np.arange(20) % 3 == 0)
    k95, k50 = sv.kaplan_meier(t, c), sv.kaplan_meier(t, c, confidence=0.5)
    inner = (k95.survival > 0) & (k95.survival < 1)
    assert np.all(k95.low[inner] < k50.low[inner])
    assert np.all(k50.high[inner] < k95.high[inner])
    hand = greenwood_loglog(t, c, z=st.norm.ppf(0.75))
    for i, (_, _, lo, hi) in enumerate(hand):
        if lo is not None:
            assert k50.low[i] == pytest.approx(lo, rel=1e-9)
            assert k50.high[i] == pytest.approx(hi, rel=1e-9)


@pytest.mark.parametrize("times,cens", [([], []), ([1.0, 2.0], [False]),
                                        ([[1.0], [2.0]], [[False], [True]])])
def test_kaplan_meier_refuses_bad_shapes(times, cens):
    msg = "^times and censored must be equal-length non-empty 1-D arrays$"
    with pytest.raises(ValueError, match=msg):
        sv.kaplan_meier(np.array(times), np.array(cens, bool))


def test_kaplan_meier_without_events():
    km = sv.kaplan_meier(np.array([3.0, 5.0]), np.array([True, True]))
    assert km.times.size == km.survival.size == km.low.size == km.high.size == 0
    assert km.median == math.inf and km.median_ci == (math.inf, math.inf)
    assert km.n == 2 and km.events == 0 and km.censored == 2
    assert km.fraction_by(10.0) == 0.0


def test_censor_at_the_budget_and_zero():
    t, c = sv.censor(np.array([0, 100, -1]), 100)
    assert t.tolist() == [0.0, 100.0, 100.0] and c.tolist() == [False, False, True]
    assert t.dtype == np.float64


def test_fmt_median_finite_and_infinite_bounds():
    km = sv.kaplan_meier(np.array([1000, 2000, 3000, 4000.0]), np.zeros(4, bool))
    lo, hi = km.median_ci
    def f(v):
        return "> budget" if not math.isfinite(v) else f"{v:,.0f}"
    assert sv.fmt_median(km) == f"2,000 [{f(lo)}, {f(hi)}]"
    assert sv.fmt_median(km).startswith("2,000 [")
    half = sv.kaplan_meier(np.array([1500.0, 2500, 9000, 9000]), np.array([0, 0, 1, 1], bool))
    assert half.median == 2500.0 and math.isinf(half.median_ci[1])
    assert sv.fmt_median(half).endswith(", > budget]")


# ------------------------------------------------------------------------------ AFT
def _ols(y, x):
    n = y.size
    sxx = np.sum((x - x.mean()) ** 2)
    b = np.sum((x - x.mean()) * (y - y.mean())) / sxx
    a = y.mean() - b * x.mean()
    rss = np.sum((y - a - b * x) ** 2)
    s2 = rss / n  # the maximum-likelihood variance
    return a, b, math.sqrt(s2), math.sqrt(s2 / sxx), -n / 2 * (math.log(2 * math.pi * s2) + 1)


def test_aft_without_censoring_is_least_squares_on_log_time():
    x = np.array([1, 1, 2, 2, 3, 3, 4, 4.0])
    y = np.array([0.1, 0.5, 1.2, 0.9, 2.2, 1.6, 2.5, 3.1])
    t = np.exp(y)
    fit = sv.aft_fit(t, np.zeros(8, bool), x)
    a, b, s, se, ll = _ols(y, x)
    assert fit.intercept == pytest.approx(a, abs=1e-5)
    assert fit.slope == pytest.approx(b, abs=1e-5)
    assert fit.sigma == pytest.approx(s, rel=1e-4)
    assert fit.slope_se == pytest.approx(se, rel=1e-3)
    assert fit.loglik == pytest.approx(ll, abs=1e-7)
    assert fit.n == 8 and fit.events == 8 and fit.xs == (1.0, 2.0, 3.0, 4.0)
    assert fit.factor == pytest.approx(math.exp(b), rel=1e-5)
    lo, hi = fit.slope_ci()
    assert lo == pytest.approx(fit.slope - Z95 * fit.slope_se)
    assert hi == pytest.approx(fit.slope + Z95 * fit.slope_se)
    lo50, hi50 = fit.slope_ci(0.5)
    assert hi50 - lo50 == pytest.approx(2 * st.norm.ppf(0.75) * fit.slope_se)
    assert fit.factor_ci == pytest.approx((math.exp(lo), math.exp(hi)))
    assert fit.median(2.5) == pytest.approx(math.exp(a + 2.5 * b), rel=1e-5)


def test_aft_censored_likelihood_by_hand():
    # one censored time contributes log P(T > t) = log Φ̄(z): the fitted loglik must be the
    # maximum of the hand-written censored likelihood, and above that of nearby parameters
    x = np.array([1, 1, 2, 2, 3, 3.0])
    y = np.array([0.0, 0.4, 1.1, 0.8, 2.0, 1.7])
    c = np.array([0, 0, 0, 1, 0, 1], bool)

    def ll(a, b, s):
        z = (y - a - b * x) / s
        return float(np.sum(np.where(c, st.norm.logsf(z), st.norm.logpdf(z) - math.log(s))))

    fit = sv.aft_fit(np.exp(y), c, x)
    best = ll(fit.intercept, fit.slope, fit.sigma)
    assert fit.loglik == pytest.approx(best, abs=1e-8)
    for d in ((1e-3, 0, 0), (0, 1e-3, 0), (0, 0, 1e-3), (-1e-3, 0, 0), (0, -1e-3, 0)):
        assert ll(fit.intercept + d[0], fit.slope + d[1], fit.sigma + d[2]) < best
    assert fit.events == 4 and fit.n == 6
    # censoring at a time pushes the fit's slope above the slope of the events alone
    assert fit.slope > _ols(y[~c], x[~c])[1]


def test_aft_is_not_identified_or_refused():
    c3 = np.zeros(3, bool)
    assert sv.aft_fit(np.array([1.0, 2.0, 3.0]), c3, np.array([2.0, 2.0, 2.0])) is None
    assert sv.aft_fit(np.array([1.0, 2.0]), np.zeros(2, bool), np.array([1.0, 2.0])) is None
    # three events at two covariates: identified
    assert sv.aft_fit(np.array([1.0, 2.0, 4.0]), c3, np.array([1.0, 1.0, 2.0])) is not None
    # two events and a censored time at a third x: still only two events
    assert sv.aft_fit(np.array([1.0, 2.0, 4.0]), np.array([0, 0, 1], bool),
                      np.array([1.0, 2.0, 3.0])) is None
    with pytest.raises(ValueError, match="> 0"):
        sv.aft_fit(np.array([0.0, 1.0, 2.0]), c3, np.array([1.0, 2.0, 3.0]))
    with pytest.raises(ValueError, match="equal-length"):
        sv.aft_fit(np.array([1.0, 2.0]), c3, np.array([1.0, 2.0, 3.0]))
    with pytest.raises(ValueError, match="equal-length"):
        sv.aft_fit(np.ones((3, 1)), np.zeros((3, 1), bool), np.ones((3, 1)))


def test_aft_of_log_x_zero_times_and_budget():
    # exact power law T = 2·n² without noise but for a small jitter: on log n the slope is 2
    per = {2: np.array([8, 8, 9]), 4: np.array([32, 31, 33]), 8: np.array([128, 127, 129])}
    fit = sv.aft_of(per, 1000, log_x=True)
    y = np.log(np.concatenate([v for v in per.values()]).astype(float))
    x = np.log(np.repeat([2.0, 4.0, 8.0], 3))
    a, b, *_ = _ols(y, x)
    assert fit.slope == pytest.approx(b, abs=1e-5) and fit.slope == pytest.approx(2, abs=0.05)
    assert fit.xs == pytest.approx(tuple(np.log([2.0, 4.0, 8.0])))
    lin = sv.aft_of(per, 1000)
    assert lin.xs == (2.0, 4.0, 8.0)
    # a time of 0 counts as 1 (log 1 = 0); -1 is censored at the budget
    z = sv.aft_of({1: np.array([0, 0, 2]), 2: np.array([4, 3, -1])}, 50)
    yy = np.log(np.array([1, 1, 2, 4, 3, 50.0]))
    cc = np.array([0, 0, 0, 0, 0, 1], bool)
    ref = sv.aft_fit(np.exp(yy), cc, np.array([1, 1, 1, 2, 2, 2.0]))
    assert z.loglik == pytest.approx(ref.loglik) and z.events == 5 and z.n == 6
    assert sv.aft_of({}, 10) is None


def test_kaplan_meier_of_one_trial_and_of_plain_lists():
    one = sv.kaplan_meier(np.array([5.0]), np.array([False]))
    assert one.survival.tolist() == [0.0] and one.median == 5.0 and one.events == 1
    # censoring flags given as 0/1 integers in a list mean the same as booleans
    km = sv.kaplan_meier([1, 2, 3, 4, 5], [0, 0, 1, 0, 1])
    assert km.events == 3 and km.censored == 2
    np.testing.assert_allclose(km.survival, [0.8, 0.6, 0.6, 0.3, 0.3])
    assert km.times.dtype == np.float64 and km.median == 4.0


def _censored_normal_gradient(theta, y, x, c):
    """The analytic gradient of the censored log-normal log-likelihood in (a, b, log σ):
    an event contributes (z/σ, z·x/σ, z² − 1), a censored time h·(1/σ, x/σ, z) with h the
    inverse Mills ratio φ(z)/Φ̄(z)."""
    a, b, log_s = theta
    s = math.exp(log_s)
    z = (y - a - b * x) / s
    h = np.exp(st.norm.logpdf(z) - st.norm.logsf(z))
    ga = np.where(c, h / s, z / s)
    gb = np.where(c, h * x / s, z * x / s)
    gt = np.where(c, h * z, z * z - 1.0)
    return np.array([ga.sum(), gb.sum(), gt.sum()])


def test_aft_slope_se_under_censoring_is_the_observed_information():
    # the slope's standard error from the inverse of the observed information, here by
    # differencing the analytic gradient (not the fit's second differences of the
    # likelihood); censoring changes it, so a fit that ignored censoring would not match
    x = np.array([1, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4.0])
    y = np.array([0.2, 0.6, 0.9, 1.0, 1.5, 1.3, 2.1, 1.8, 2.4, 2.6, 3.0, 2.8])
    c = np.array([0, 0, 1, 0, 1, 0, 0, 1, 1, 0, 1, 1], bool)
    fit = sv.aft_fit(np.exp(y), c, x)
    theta = np.array([fit.intercept, fit.slope, math.log(fit.sigma)])
    assert np.all(np.abs(_censored_normal_gradient(theta, y, x, c)) < 1e-4)  # a maximum
    h = 1e-5
    info = np.zeros((3, 3))
    for j in range(3):
        e = np.eye(3)[j] * h
        info[:, j] = -(_censored_normal_gradient(theta + e, y, x, c)
                       - _censored_normal_gradient(theta - e, y, x, c)) / (2 * h)
    se = math.sqrt(np.linalg.inv(info)[1, 1])
    assert fit.slope_se == pytest.approx(se, rel=1e-3)
    ignored = np.zeros(12, bool)  # the same point, censoring ignored: another answer
    info0 = np.zeros((3, 3))
    for j in range(3):
        e = np.eye(3)[j] * h
        info0[:, j] = -(_censored_normal_gradient(theta + e, y, x, ignored)
                        - _censored_normal_gradient(theta - e, y, x, ignored)) / (2 * h)
    assert abs(math.sqrt(np.linalg.inv(info0)[1, 1]) - se) > 0.05 * se
