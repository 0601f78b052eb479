"""Known answers for the studies' numbers (issue 21, item 1): growth fits and model
choice, censored medians, learned fractions, speed scores, the exact SARSA values and the
crossover of a world small enough to solve by hand, the best landscape cell and the
measured crossover."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from dftseq.study import expected, landscape
from dftseq.study import measures as M
from dftseq.study.failure import measured_crossover
from dftseq.study.fit import _median, growth
from dftseq.worlds.abstract.model import WorldModel

Z95 = 1.959963984540054


# ------------------------------------------------------------------------ fits
def test_exact_exponential_growth_gives_its_factor_and_a_zero_width_interval():
    per_n = {n: np.full(9, 100 * 3 ** n) for n in (2, 3, 4, 5)}
    g = growth(per_n, budget=10 ** 9)
    assert g.ns == [2, 3, 4, 5]
    assert g.medians == [900.0, 2700.0, 8100.0, 24300.0]
    assert g.factor == pytest.approx(3.0)
    assert g.factor_ci == pytest.approx((3.0, 3.0))
    assert g.rss_exp == pytest.approx(0.0, abs=1e-18) and g.rss_poly > 0.01
    assert g.better == "exponential"


def test_exact_power_law_is_chosen_as_polynomial():
    per_n = {n: np.full(5, 7 * n ** 2) for n in (2, 4, 8, 16)}
    g = growth(per_n, budget=10 ** 9)
    assert g.exponent == pytest.approx(2.0)
    assert g.exponent_ci == pytest.approx((2.0, 2.0))
    assert g.rss_poly == pytest.approx(0.0, abs=1e-18) and g.rss_exp > 0.01
    assert g.better == "polynomial"
    # log T = a + b·n through (2, 28), (16, 1792): least squares slope by hand
    x, y = np.array([2.0, 4, 8, 16]), np.log([28.0, 112, 448, 1792])
    b = np.sum((x - x.mean()) * (y - y.mean())) / np.sum((x - x.mean()) ** 2)
    assert g.factor == pytest.approx(math.exp(b))


def test_equal_rss_prefers_exponential():
    g = SimpleNamespace(rss_exp=1.0, rss_poly=1.0)
    from dftseq.study.fit import Growth

    assert Growth.better.fget(g) == "exponential"
    g.rss_exp = 1.0 + 1e-12
    assert Growth.better.fget(g) == "polynomial"


def test_censored_median_and_the_budget_cap():
    # inverted CDF: the median of 4 values is the 2nd smallest
    assert _median(np.array([5, 1, 3, 7]), budget=100) == 3.0
    assert _median(np.array([-1, -1, 5]), budget=100) == 100.0  # over the budget
    assert _median(np.array([400, 500, 600]), budget=450) == 450.0


def test_growth_needs_three_lengths_with_a_median():
    per_n = {2: np.array([10, 11]), 3: np.array([30, 31]), 4: np.array([-1, -1, 90])}
    assert growth(per_n, budget=1000) is None
    per_n[5] = np.array([300, 310, 320])
    g = growth(per_n, budget=1000)
    assert g is not None and g.ns == [2, 3, 5]
    lo, hi = g.factor_ci
    assert lo <= g.factor <= hi


# ------------------------------------------------------------------------ measures
def _cell(conv) -> SimpleNamespace:
    return SimpleNamespace(convergence=np.asarray(conv, dtype=np.int64))


def test_quantiles_of_censored_values():
    assert M.quantiles(np.array([4, 1, 3, 2])) == [1.0, 2.0, 3.0]
    assert M.quantiles(np.array([-1, 2, -1, -1])) == [2.0, math.inf, math.inf]
    assert M.quantiles(np.array([], dtype=np.int64)) == [math.inf] * 3
    assert M.quantiles(np.array([8, 9]), qs=(0.5,)) == [8.0]
    np.testing.assert_array_equal(M.censored(np.array([0, -1, 3])), [0.0, math.inf, 3.0])


def test_rate_is_the_learned_fraction_with_the_wilson_interval():
    k, n = 3, 8
    frac, lo, hi = M.rate(_cell([0, 5, 9, -1, -1, -1, -1, -1]))
    p = k / n
    c, h = p + Z95 ** 2 / (2 * n), Z95 * math.sqrt(p * (1 - p) / n + Z95 ** 2 / (4 * n * n))
    assert frac == 3 / 8
    assert (lo, hi) == pytest.approx(((c - h) / (1 + Z95 ** 2 / n), (c + h) / (1 + Z95 ** 2 / n)))
    np.testing.assert_array_equal(M.learned(_cell([0, -1, 2])), [True, False, True])


def test_speed_score_by_hand():
    s = M.speed_score(_cell([0, 50, 100, -1, 150]), budget=100)
    np.testing.assert_allclose(s, [1.0, 0.5, 0.0, 0.0, 0.0])


def test_formats():
    assert M.fmt_count(math.inf) == "> budget"
    assert M.fmt_count(12345.4) == "12,345"
    assert M.fmt_quartiles([1.0, 2.0, 3000.0]) == "2 [1, 3,000]"
    assert M.fmt_quartiles([1.0, math.inf, math.inf]) == "> budget"
    assert M.fmt_quartiles([1.0, 2.0, math.inf]) == "2 [1, > budget]"
    assert M.fmt_rate((0.634, 0.526, 0.724)) == "63 % [53, 72]"


# ------------------------------------------------------------------------ expected values
def _world(fail: np.ndarray, sequence=(0, 1), rewards=(1.0, 3.0)) -> WorldModel:
    n_b = fail.shape[1]
    return WorldModel(
        behaviours=tuple(f"b{i}" for i in range(n_b)),
        sequence=np.array(sequence, dtype=np.int64), fail_prob=fail,
        fail_kind=np.zeros(fail.shape, dtype=np.int8), duration_lo=np.ones(n_b, np.int64),
        duration_hi=np.ones(n_b, np.int64), timeout=10,
        step_reward=np.array(rewards, dtype=np.float64))


def _two(p: float) -> WorldModel:
    """Sequence b0, b1; b1 fails with p after b0 (the hard step), nothing else fails."""
    fail = np.zeros((3, 2))
    fail[0, 1] = p
    return _world(fail)


def test_q_values_of_a_two_step_world_by_hand():
    # γ = 1/2, rewards 1 then 3, ε = 0. From F (progress 0): b0 earns 1 and leads to
    # (b0, progress 1); there b1 earns 3 and ends. So Q(F, b0) = 1 + 3/2, Q(b0, b1) = 3,
    # Q(b0, b0) = 1 + Q(b0, b1)/2 (restarts at progress 1), Q(F, b1) = Q(F, b0)/2.
    q = expected.q_values(_two(0.0), 0.5, 0.0)
    assert q[2, 0] == pytest.approx(2.5)
    assert q[0, 1] == pytest.approx(3.0)
    assert q[0, 0] == pytest.approx(2.5)
    assert q[2, 1] == pytest.approx(1.25)
    assert expected.correct_is_greedy(_two(0.0), 0.5, 0.0)


def test_q_values_with_failure_by_hand():
    # with failure p of b1 after b0: V = Q(b0, b1) solves V = 3(1−p) + (p/2)(1 + V/2),
    # V = (3 − 2.5p) / (1 − p/4)
    p = 0.3
    v = (3 - 2.5 * p) / (1 - p / 4)
    q = expected.q_values(_two(p), 0.5, 0.0)
    assert q[0, 1] == pytest.approx(v)
    assert q[0, 0] == pytest.approx(1 + v / 2)
    assert q[2, 0] == pytest.approx(1 + v / 2)


def test_crossover_of_the_two_step_world_is_one_half():
    # Q(b0, b1) = Q(b0, b0) when V = 2, i.e. 3 − 2.5p = 2 − 0.5p: p* = 1/2
    p = expected.crossover(_two, 0.5, 0.0)
    assert p == pytest.approx(0.5, abs=1e-3)
    assert expected.crossover(_two, 0.5, 0.0, tol=1e-6) == pytest.approx(0.5, abs=1e-6)
    assert expected.correct_is_greedy(_two(0.49), 0.5, 0.0)
    assert not expected.correct_is_greedy(_two(0.51), 0.5, 0.0)


def test_crossover_edges():
    def never(p: float) -> WorldModel:
        return _two(0.0)

    assert expected.crossover(never, 0.5, 0.0) is None

    def always(p: float) -> WorldModel:
        return _two(0.9)

    assert expected.crossover(always, 0.5, 0.0) == 0.0


def _policy_evaluation(world: WorldModel, gamma: float, eps: float) -> np.ndarray:
    """An independent evaluation: Bellman iteration on (state, progress) and the visit
    frequencies by power iteration of the restarting chain."""
    S, B, L = world.n_states, world.n_behaviours, len(world.sequence)
    seq, fail, F = list(world.sequence), world.fail_prob, world.failure_state
    greedy = {int(s): int(c) for s, c in zip(world.decision_states, world.correct_choice,
                                             strict=True)}

    def pi(s: int, b: int) -> float:
        return eps / B + (1 - eps) * (b == greedy.get(s, seq[0]))

    def step(k: int, b: int) -> int:
        return k + 1 if b == seq[k] else int(b == seq[0])

    V = np.zeros((S, L))
    for _ in range(2000):
        Q = np.zeros((S, L, B))
        for s in range(S):
            for k in range(L):
                for b in range(B):
                    new = step(k, b)
                    r = world.step_reward[new - 1] if new > 0 else 0.0
                    cont = 0.0 if new == L else V[b, new]
                    f = fail[s, b]
                    Q[s, k, b] = (1 - f) * (r + gamma * cont) + f * gamma * V[F, 0]
        V = np.einsum("skb,sb->sk", Q, np.array([[pi(s, b) for b in range(B)]
                                                  for s in range(S)]))
    d = np.zeros((S, L))
    d[F, 0] = 1.0
    for _ in range(3000):  # the chain is aperiodic here (ε > 0, failures back to F)
        nd = np.zeros((S, L))
        for s in range(S):
            for k in range(L):
                for b in range(B):
                    w = d[s, k] * pi(s, b)
                    nd[F, 0] += w * fail[s, b]
                    new = step(k, b)
                    if new == L:
                        nd[F, 0] += w * (1 - fail[s, b])
                    else:
                        nd[b, new] += w * (1 - fail[s, b])
        d = nd
    tot = d.sum(axis=1, keepdims=True)
    wgt = np.where(tot > 1e-12, d / np.maximum(tot, 1e-300), 1.0 / L)
    return np.einsum("sk,skb->sb", wgt, Q)


def test_q_values_match_an_independent_evaluation_with_exploration():
    fail = np.array([[0.0, 0.4, 1.0], [0.2, 0.0, 0.0], [0.5, 0.0, 0.1], [0.0, 1.0, 0.3]])
    w = _world(fail, sequence=(0, 1, 2), rewards=(1.0, 2.0, 4.0))
    for gamma, eps in ((0.5, 0.3), (0.9, 0.1)):
        np.testing.assert_allclose(expected.q_values(w, gamma, eps),
                                   _policy_evaluation(w, gamma, eps), rtol=1e-6, atol=1e-8)


def test_frontier_cuts_the_sequence_after_the_item():
    w = _world(np.zeros((4, 3)), sequence=(0, 1, 2), rewards=(1.0, 2.0, 4.0))
    f = expected.frontier(w, 1)
    assert list(f.sequence) == [0, 1] and list(f.step_reward) == [1.0, 2.0]
    f.step_reward[0] = 9.0  # a copy: the world itself is unchanged
    assert w.step_reward[0] == 1.0
    assert list(w.sequence) == [0, 1, 2]


# ------------------------------------------------------------------------ landscape, failure
def _panel(rate, median, xs=("0.05", "0.2"), ys=("0.5", "0.9")) -> dict:
    return {"keys": ("learner.alpha", "learner.gamma"), "xs": list(xs), "ys": list(ys),
            "rate": np.array(rate, dtype=float), "median": np.array(median, dtype=float)}


def test_best_cell_highest_rate_then_fewest_transitions_then_the_paper_point():
    q = _panel([[0.5, 0.9], [0.9, 0.2]], [[10, 300], [200, 5]])
    assert landscape.best(q) == ("0.2", "0.5")  # rate 0.9 ties: 200 < 300 transitions
    q = _panel([[0.5, 0.9], [0.9, 0.2]], [[10, 200], [300, 5]])
    assert landscape.best(q) == ("0.05", "0.9")
    q = _panel([[0.9, 0.9], [0.9, 0.2]], [[200, 100], [200, 5]], xs=("0.2", "0.05"))
    assert landscape.best(q) == ("0.2", "0.9")
    # an exact tie goes to the paper's point (α 0.05, γ 0.5 = row 1, column 0 here)
    q = _panel([[0.9, 0.9], [0.9, 0.2]], [[200, 200], [200, 5]], xs=("0.2", "0.05"))
    assert landscape.paper_point(q) == (1, 0)
    assert landscape.best(q) == ("0.05", "0.5")
    assert landscape.paper_point(_panel([[1]], [[1]], xs=("0.3",), ys=("0.5",))) is None


def _row(p: float, r: float, wrong=True, kind="sarsa") -> dict:
    return {"p": p, "rate": (r, r - 0.1, r + 0.1), "wrong": wrong, "kind": kind}


def test_measured_crossover_interpolates_where_the_rate_falls_below_half():
    rows = [_row(0.3, 0.3), _row(0.1, 0.9), _row(0.5, 0.1), _row(0.2, 0.2, kind="tlearn")]
    assert measured_crossover(rows, True, "sarsa") == pytest.approx(0.1 + 0.4 / 0.6 * 0.2)
    assert measured_crossover([_row(0.2, 0.4), _row(0.4, 0.1)], True, "sarsa") == 0.2
    assert measured_crossover([_row(0.2, 0.6), _row(0.4, 0.5)], True, "sarsa") is None
    assert measured_crossover([], True, "sarsa") is None  # nothing swept for this learner
    assert measured_crossover([_row(0.2, 0.1)], False, "sarsa") is None  # other series
    assert measured_crossover(rows, True, "tlearn") == 0.2


# ------------------------------------------------------------------------ crossovers, frontier
def _fine(seed: int, p: float, conv, kind="sarsa") -> dict:
    cell = _cell(conv)
    return {"seed": seed, "p": p, "kind": kind, "wrong": True, "cell": cell,
            "rate": M.rate(cell)}


def test_pooled_rates_and_per_seed_crossovers_with_a_t_interval():
    from scipy import stats as st

    from dftseq.study.failure import Scale, _crossovers, _pooled

    # per seed: learned fractions at p = 0.6 and 0.8; crossover by linear interpolation
    learned = {0: (3, 1), 1: (4, 0), 2: (2, 2)}  # of 4 trials at 0.6 and at 0.8
    fine = []
    for sd, (a, b) in learned.items():
        fine.append(_fine(sd, 0.6, [1] * a + [-1] * (4 - a)))
        fine.append(_fine(sd, 0.8, [1] * b + [-1] * (4 - b)))
        fine.append(_fine(sd, 0.6, [-1] * 4, kind="tlearn"))  # another learner: ignored
    pooled = _pooled(fine, "sarsa")
    assert [r["p"] for r in pooled] == [0.6, 0.8]
    assert pooled[0]["rate"][0] == 9 / 12 and pooled[1]["rate"][0] == 3 / 12
    lo, hi = pooled[0]["rate"][1:]
    Z = Z95
    c, h = 0.75 + Z * Z / 24, Z * math.sqrt(0.75 * 0.25 / 12 + Z * Z / (4 * 144))
    assert (lo, hi) == pytest.approx(((c - h) / (1 + Z * Z / 12), (c + h) / (1 + Z * Z / 12)))
    s = Scale((0.6,), 4, 100, 10, (0.6, 0.8), (0, 1, 2))
    out = _crossovers(fine, s)["sarsa"]
    # seed 0: 0.75 → 0.25: 0.6 + 0.25/0.5·0.2 = 0.7; seed 1: 1 → 0: 0.7; seed 2: 0.5 → 0.5:
    # never below one half: None
    assert out["per_seed"][:2] == pytest.approx([0.7, 0.7])
    assert out["per_seed"][2] is None
    assert out["mean"] == pytest.approx(0.7)
    assert out["ci"] == pytest.approx([0.7, 0.7])  # two equal seeds: zero spread
    # pooled: 0.75 → 0.25 gives 0.7 too
    assert out["pooled"] == pytest.approx(0.7)
    assert out["pooled_rates"][1][:2] == (0.8, 0.25)
    # three different seeds: mean ± t(0.975, 2)·sd/√3
    learned2 = {0: (3, 1), 1: (4, 0), 2: (3, 0)}
    fine2 = [_fine(sd, p, [1] * k + [-1] * (4 - k))
             for sd, ks in learned2.items() for p, k in zip((0.6, 0.8), ks, strict=True)]
    got = _crossovers(fine2, s)["sarsa"]
    xs = [0.7, 0.7, 0.6 + 0.25 / 0.75 * 0.2]
    half = st.t.ppf(0.975, 2) * np.std(xs, ddof=1) / math.sqrt(3)
    assert got["mean"] == pytest.approx(np.mean(xs))
    assert got["ci"] == pytest.approx([np.mean(xs) - half, np.mean(xs) + half])
    one = _crossovers([r for r in fine2 if r["seed"] == 0], s)["sarsa"]
    assert one["mean"] == pytest.approx(0.7) and one["ci"] is None
    assert one["per_seed"][1:] == [None, None]


def test_prefix_length_counts_leading_positive_margins():
    from dftseq.study.mechanism import prefix_length

    m = np.array([[1.0, 2.0, 3.0], [1.0, 0.0, 3.0], [-1.0, 2.0, 3.0], [0.5, 0.5, -0.1]])
    np.testing.assert_array_equal(prefix_length(m), [3, 1, 0, 2])
    assert prefix_length(np.zeros((2, 3, 4)) + 1.0).tolist() == [[4] * 3] * 2


def test_frontier_share():
    from dftseq.study.mechanism import Frontier

    e = np.zeros(0)
    f = Frontier(3, 4, e, e, e, e, e, e, e, e, e)
    assert f.share(np.array([True, False, True, True])) == 0.75
    assert math.isnan(f.share(np.zeros(0, bool)))


def test_frontier_of_hand_made_tables():
    """frontier() on four trials whose margins, values and ε are written out here: the
    frontier position, the greedy choice among the B behaviours only (a larger value in a
    column beyond B is ignored), the correct value and whether it is untried, and ε when the
    prefix last grew."""
    from dftseq.study.mechanism import frontier

    world = SimpleNamespace(decision_states=[7, 0, 1], correct_choice=[0, 1, 2],
                            n_behaviours=3, sequence=[0, 1, 2])
    params = SimpleNamespace(initial_value=0.0)
    P, N = 1.0, -1.0
    margins = np.array([
        [[N, N, N], [P, N, N], [P, P, N]],  # prefix 0, 1, 2: frontier 2, grew at the end
        [[P, P, P]] * 3,  # learned at transition 0 (a correct initial table)
        [[P, N, N], [P, N, N], [N, P, P]],  # prefix 1, 1, 0: frontier 0, never shorter
        [[N, N, N], [P, P, N], [P, P, N]],  # prefix 0, 2, 2: frontier 2, grew at 200
    ])
    values = np.zeros((4, 3, 8, 4))
    values[0, -1, 1] = [0.5, 0.2, 0.0, 9.0]  # frontier state dec[2] = 1; correct 2 untried
    values[2, -1, 7] = [0.1, 0.3, 0.2, 5.0]  # dec[0] = 7; correct 0 valued 0.1
    values[3, -1, 1] = [0.0, 0.7, 0.4, 0.0]
    eps = np.array([[1.0, 0.5, 0.25], [1.0, 0.1, 0.01], [1.0, 0.6, 0.36],
                    [1.0, 0.7, 0.49]])
    res = SimpleNamespace(learned_transition=np.array([-1, 0, -1, -1]), margins=margins,
                          values=values, epsilon=eps, transitions=np.array([100, 200, 300]))
    f = frontier(world, params, res)
    assert (f.n, f.trials) == (3, 4)
    np.testing.assert_array_equal(f.unlearned, [0, 2, 3])
    np.testing.assert_array_equal(f.position, [2, 0, 2])
    np.testing.assert_array_equal(f.greedy, [0, 1, 1])
    np.testing.assert_array_equal(f.greedy_value, [0.5, 0.3, 0.7])
    np.testing.assert_array_equal(f.correct_value, [0.0, 0.1, 0.4])
    np.testing.assert_array_equal(f.untried, [True, False, False])
    np.testing.assert_array_equal(f.eps_final, [0.25, 0.36, 0.49])
    np.testing.assert_array_equal(f.eps_stalled, [0.25, 1.0, 0.7])
    np.testing.assert_array_equal(f.stalled_at, [300, 100, 200])


def test_growth_known_answers():
    """growth(): a length whose trials learned exactly half counts (the inverted-CDF median
    is the learned one); medians of 1 enter the bootstrap as 1 (constant samples: the CI is
    the point); the bootstrap is seeded (two calls give the same interval)."""
    half = growth({3: np.array([10, 12]), 4: np.array([20, -1]), 5: np.array([40, 44])},
                  1000)
    assert half is not None and half.ns == [3, 4, 5] and half.medians == [10.0, 20.0, 40.0]
    assert half.factor == pytest.approx(2.0)
    flat = growth({2: np.array([1, 1, 1]), 3: np.array([4, 4, 4]), 4: np.array([16, 16, 16])},
                  1000)
    assert flat.factor == pytest.approx(4.0)
    assert flat.factor_ci == pytest.approx((4.0, 4.0), rel=1e-12)
    data = {3: np.array([10, 12, 15, 9]), 4: np.array([20, 25, 30, -1]),
            5: np.array([40, 44, 60, 35])}
    first = growth(data, 1000)
    assert first.factor_ci[0] < first.factor < first.factor_ci[1]
    assert growth(data, 1000) == first
    # 40 distinct times per length: every stream of resamples gives other percentiles, so
    # only a seeded bootstrap repeats its interval
    gen = np.random.default_rng(5)
    spread = {n: np.round(100 * 2.0 ** n * gen.lognormal(0, 0.5, 40)) for n in (3, 4, 5, 6)}
    assert growth(spread, 10**6) == growth(spread, 10**6)


def test_km_of_a_cell_and_the_rate_text():
    """measures.km on a hand-made cell (KM median = the first time S falls to 1/2), for
    the transitions to learn and to discovery; fmt_rate's percentages."""
    cell = SimpleNamespace(convergence=np.array([10, -1, 30, 20]),
                           discovery=np.array([1, 2, 3, -1]), transitions=100)
    k = M.km(cell)
    assert (k.median, k.events, k.censored, k.n) == (20.0, 3, 1, 4)
    d = M.km(cell, "discovery")
    assert (d.median, d.events, d.censored) == (2.0, 3, 1)
    assert M.fmt_rate((0.7, 0.6, 0.8)) == "70 % [60, 80]"


def test_correct_is_greedy_needs_a_unique_maximum(monkeypatch):
    """A tie with the correct choice is not greedy (the tie-break could pick the other)."""
    world = SimpleNamespace(decision_states=[0, 2], correct_choice=[1, 0])
    table = np.array([[0.4, 0.5], [9.0, 9.0], [0.7, 0.1]])
    monkeypatch.setattr(expected, "q_values", lambda w, g, e: table)
    assert expected.correct_is_greedy(world, 0.5, 0.0)  # row 1 (not a decision state) ties
    table[0, 0] = 0.5
    assert not expected.correct_is_greedy(world, 0.5, 0.0)
