"""Known answers for ``dftseq.analysis.report_claims``: every claim of the reproduction
report on small synthetic outcomes whose figures are worked out by hand (Wilson by its
formula, Fisher by the hypergeometric tail, Mann–Whitney by counting or by the normal
approximation with tie and continuity correction), with the exact text each claim prints
and each verdict branch, including the boundaries of the criteria."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dftseq.analysis import report_claims as RC
from dftseq.analysis.report_experiments import Condition, EventShares, Outcome
from dftseq.learn.engine import Results

Z95 = 1.959963984540054


# ----------------------------------------------------------------------------- by hand
def wilson(k: int, n: int) -> tuple[float, float]:
    p, z = k / n, Z95
    centre = p + z * z / (2 * n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return (centre - half) / (1 + z * z / n), (centre + half) / (1 + z * z / n)


def rate_text(k: int, n: int) -> str:
    lo, hi = wilson(k, n)
    return f"{100 * k / n:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}] ({k}/{n})"


def mw_p_two_constant_groups(n: int, m: int) -> float:
    """Two-sided asymptotic Mann–Whitney p of n values all above m equal values: U = nm,
    tie-corrected variance, continuity correction 0.5."""
    big = n + m
    ties = (n ** 3 - n) + (m ** 3 - m)
    var = n * m / 12 * ((big + 1) - ties / (big * (big - 1)))
    z = (n * m - n * m / 2 - 0.5) / math.sqrt(var)
    return math.erfc(z / math.sqrt(2))


def hypergeom_tail(a1: int, row1: int, col1: int, total: int) -> float:
    """P(X >= a1), X the successes in row 1 of a 2x2 table with the margins given."""
    return sum(math.comb(col1, x) * math.comb(total - col1, row1 - x)
               for x in range(a1, min(row1, col1) + 1)) / math.comb(total, row1)


P44 = mw_p_two_constant_groups(4, 4)  # 0.0131...


def test_hand_formulas_are_what_the_claims_expect():
    assert abs(P44 - 0.01313) < 5e-5
    assert f"{P44:.2g}" == "0.013"
    assert rate_text(4, 4) == "100 % [51, 100] (4/4)"
    assert rate_text(0, 4) == "0 % [0, 49] (0/4)"


# ----------------------------------------------------------------------------- outcomes
def outcome(name: str, pc, transitions=None, margins=None, discovery=None, label: str = "",
            total: int | None = None, overrides: tuple[str, ...] = ()) -> Outcome:
    pc = np.asarray(pc, dtype=np.float64)
    t, c = pc.shape
    x = np.arange(1, c + 1, dtype=np.int64) * 100 if transitions is None else np.asarray(
        transitions, dtype=np.int64)
    m = np.zeros((t, c, 2)) if margins is None else np.asarray(margins, dtype=np.float64)
    if m.ndim == 2:
        m = m[:, :, None]
    d = np.full(t, -1, dtype=np.int64) if discovery is None else np.asarray(discovery)
    res = Results(trial_ids=np.arange(t), transitions=x, policy_correctness=pc, margins=m,
                  cumulative_reward=np.zeros((t, c)), epsilon=np.zeros((t, c)),
                  episodes=np.zeros((t, c)), time_steps=np.zeros((t, c)),
                  values=np.zeros((t, c, 2, 2)), discovery_transition=d,
                  discovery_time_step=d)
    cond = Condition(name, "four_behaviors.yaml", overrides, t,
                     int(x[-1]) if total is None else total, 100, label)
    return Outcome(cond, res, {"states": [], "sequence": []}, 0.5)


def const(name: str, rows: int, row, **kw) -> Outcome:
    return outcome(name, np.tile(np.asarray(row, dtype=np.float64), (rows, 1)), **kw)


def fig3_out(ties: str, sh999, sh996, nosh999, nosh996) -> dict[str, Outcome]:
    """The four Fig. 3 conditions of one tie rule from their (T, C) curves."""
    out = {}
    for key, pc in (("sh_0.999", sh999), ("sh_0.996", sh996), ("nosh_0.999", nosh999),
                    ("nosh_0.996", nosh996)):
        name = f"fig3_{key}_{ties}"
        out[name] = outcome(name, pc)
    return out


ONES, ZEROS = np.ones((4, 2)), np.zeros((4, 2))
FIG3_NAMES = ["fig3_sh_0.999_random", "fig3_sh_0.996_random", "fig3_nosh_0.999_random",
              "fig3_nosh_0.996_random"]


# ----------------------------------------------------------------------------- Fig. 3
def test_fig3_shaping_faster_held_with_its_text():
    c = RC.fig3_shaping_faster(fig3_out("random", ONES, ONES, ZEROS, ZEROS), "random")
    part = ("mean correctness over the run 1.000 [1.000, 1.000] with shaping vs "
            "0.000 [0.000, 0.000] without; P(improvement) 1.00, Mann–Whitney p = 0.013")
    assert c.key == "fig3_shaping_faster" and c.section == "IV-A, Fig. 3"
    assert c.paper == "On average, the two variants with shaping learn much faster."
    assert c.criterion == ("for each decay, the per-trial area under the policy-correctness "
                           "curve is higher with shaping (P(improvement) > 0.5, Mann–Whitney "
                           "p < 0.05)")
    assert c.measured == f"decay 0.999: {part}; decay 0.996: {part}"
    assert c.verdict == "held" and c.ties == "random"
    assert c.conditions == FIG3_NAMES
    assert c.numbers == {}
    assert c.headline == "mean correctness 1.00 vs 0.00 (0.999), 1.00 vs 0.00 (0.996)"


def test_fig3_shaping_faster_partly_and_not_held():
    c = RC.fig3_shaping_faster(fig3_out("first", ONES, ZEROS, ZEROS, ZEROS), "first")
    assert c.verdict == "partly held" and c.ties == "first"
    assert c.measured.endswith("decay 0.996: mean correctness over the run 0.000 [0.000, 0.000]"
                               " with shaping vs 0.000 [0.000, 0.000] without; "
                               "P(improvement) 0.50, Mann–Whitney p = n/a")
    assert c.conditions[0] == "fig3_sh_0.999_first"
    assert RC.fig3_shaping_faster(fig3_out("random", ZEROS, ZEROS, ZEROS, ZEROS),
                                  "random").verdict == "not held"
    # better but not significant (2 against 2: p = 1/3 by counting): not held
    two = fig3_out("random", np.array([[1.0], [0.9]]), np.array([[1.0], [0.9]]),
                   np.array([[0.0], [0.1]]), np.array([[0.0], [0.1]]))
    c = RC.fig3_shaping_faster(two, "random")
    assert c.verdict == "not held"
    assert "P(improvement) 1.00, Mann–Whitney p = 0.33" in c.measured
    # worse and significant: not held either (the direction counts)
    assert RC.fig3_shaping_faster(fig3_out("random", ZEROS, ZEROS, ONES, ONES),
                                  "random").verdict == "not held"


def _learned_rows(n_learned: int, n: int) -> np.ndarray:
    return np.array([[1.0, 1.0]] * n_learned + [[1.0, 0.5]] * (n - n_learned))


def test_fig3_fast_decay_fails_held_with_its_text():
    # shaping: all four fail at 0.996, none at 0.999 (Fisher 1/C(8,4)); no shaping: 1 vs 0
    out = fig3_out("random", _learned_rows(4, 4), _learned_rows(0, 4), _learned_rows(4, 4),
                   _learned_rows(3, 4))
    c = RC.fig3_fast_decay_fails(out, "random")
    p_sh, p_no = 1 / math.comb(8, 4), hypergeom_tail(1, 4, 1, 8)
    assert (f"{p_sh:.2g}", f"{p_no:.2g}") == ("0.014", "0.5")
    assert c.measured == (
        f"shaping: failed runs {rate_text(4, 4)} at decay 0.996 vs {rate_text(0, 4)} at 0.999 "
        f"(Fisher one-sided p = 0.014); no shaping: failed runs {rate_text(1, 4)} at decay "
        f"0.996 vs {rate_text(0, 4)} at 0.999 (Fisher one-sided p = 0.5)")
    assert c.verdict == "held"
    assert c.headline == "failed runs 0.996 vs 0.999: 100 % vs 0 % (shaping), 25 % vs 0 % (none)"
    assert c.key == "fig3_fast_decay_fails" and c.section == "IV-A, Fig. 3"
    assert c.paper == ("The variants with a faster decreasing exploration factor are more prone "
                       "to catastrophic failure runs, where the agent never learns the rewarding "
                       "sequence.")
    assert c.criterion == ("failed run = greedy policy not fully correct at the end (5,000 "
                           "transitions); the failure rate is higher at decay 0.996 than at "
                           "0.999 with and without shaping, significantly (Fisher p < 0.05) for "
                           "at least one")
    assert c.conditions == FIG3_NAMES


def test_fig3_fast_decay_fails_verdicts():
    def verdict(sh999, sh996, no999, no996):
        rows = [_learned_rows(k, 4) for k in (sh999, sh996, no999, no996)]
        return RC.fig3_fast_decay_fails(fig3_out("random", *rows), "random").verdict

    assert verdict(4, 3, 4, 3) == "partly held"  # higher in both, significant in neither
    assert verdict(4, 0, 4, 4) == "partly held"  # higher (and significant) in one only
    assert verdict(4, 4, 4, 4) == "not held"
    assert verdict(0, 4, 0, 4) == "not held"  # lower at the fast decay


def _solve_at(checkpoint: int, n: int, c: int = 4) -> np.ndarray:
    pc = np.zeros((n, c))
    if checkpoint >= 0:
        pc[:, checkpoint:] = 1.0
    return pc


def test_fig3_quick_shaping_faster_held_partly_not_held():
    out = fig3_out("random", _solve_at(3, 4), _solve_at(0, 4), ZEROS, ZEROS)
    c = RC.fig3_quick_shaping_faster(out, "random")
    assert c.measured == ("median first fully correct policy 100 (decay 0.996) vs 400 (0.999) "
                          "transitions; faster at 0.996: P(improvement) 1.00, Mann–Whitney "
                          "p = 0.013")
    assert c.verdict == "held"
    assert c.headline == "median 100 vs 400 transitions"
    assert c.conditions == ["fig3_sh_0.996_random", "fig3_sh_0.999_random"]
    assert c.key == "fig3_quick_shaping_faster" and c.section == "IV-A, Fig. 3"
    assert c.paper == ("If one can tolerate a chance of failure, the variant with shaping and "
                       "quicker exploration decrease can learn a bit faster than the other "
                       "shaping variant.")
    assert c.criterion == ("among the trials that learn, the median transition of the first "
                           "fully correct policy is lower at decay 0.996 than at 0.999 (with "
                           "shaping)")
    # faster, two against two (exact p = 2/C(4,2) = 1/3): partly
    fast = np.array([[1, 1, 1, 1], [0, 1, 1, 1.0]])
    slow = np.array([[0, 0, 1, 1], [0, 0, 0, 1.0]])
    c = RC.fig3_quick_shaping_faster(fig3_out("random", slow, fast, ZEROS, ZEROS), "random")
    assert c.verdict == "partly held"
    assert "p = 0.33" in c.measured
    # the same median: not faster
    assert RC.fig3_quick_shaping_faster(fig3_out("random", fast, fast, ZEROS, ZEROS),
                                        "random").verdict == "not held"
    # no fast trial learns: "never", no test
    c = RC.fig3_quick_shaping_faster(fig3_out("random", fast, ZEROS[:, :4], ZEROS, ZEROS),
                                     "random")
    assert c.verdict == "not held"
    assert c.measured.startswith("median first fully correct policy never (decay 0.996) vs 150")
    assert c.measured.endswith("P(improvement) nan, Mann–Whitney p = n/a")
    # slower at the fast decay: not held
    assert RC.fig3_quick_shaping_faster(fig3_out("random", fast, slow, ZEROS, ZEROS),
                                        "random").verdict == "not held"


def test_fig3_noshaping_fast_fails_half_verdicts_and_numbers():
    def claim(failed: int, n: int):
        rows = _learned_rows(n - failed, n)
        return RC.fig3_noshaping_fast_fails_half(fig3_out("first", ONES, ONES, ONES, rows),
                                                 "first")

    c = claim(10, 10)
    lo, hi = wilson(10, 10)
    assert lo > 0.5
    assert c.verdict == "held"
    assert c.measured == c.headline == f"failed {rate_text(10, 10)}"
    assert c.numbers == {"failure_rate": 1.0, "ci": [pytest.approx(lo), pytest.approx(hi)]}
    assert c.conditions == ["fig3_nosh_0.996_first"] and c.ties == "first"
    assert c.key == "fig3_noshaping_fast_fails_half" and c.section == "IV-A, Fig. 3"
    assert c.paper == ("The variant without shaping and fast exploration decrease fails in more "
                       "than half of the trials.")
    assert c.criterion == ("failure rate (policy not fully correct after 5,000 transitions) "
                           "above 50 % (held: whole 95 % interval above; partly: estimate above)")
    assert claim(3, 4).verdict == "partly held"
    assert claim(2, 4).verdict == "not held"  # exactly half is not more than half
    assert claim(0, 4).verdict == "not held"


def _alpha_out(ties: str, sh, no) -> dict[str, Outcome]:
    out = fig3_out(ties, sh, sh, no, no)
    for alpha in (0.05, 0.2, 0.5):
        for key, pc in (("sh", sh), ("nosh", no)):
            name = f"alpha_{alpha}_{key}_{ties}"
            out[name] = outcome(name, pc)
    return out


def test_fig3_learning_rates_held_with_its_text():
    c = RC.fig3_learning_rates(_alpha_out("random", _solve_at(0, 4), ZEROS), "random")
    part = ("median first fully correct policy 100 with vs never without shaping (learned "
            f"{rate_text(4, 4)} vs {rate_text(0, 4)}), shaping faster: P(improvement) 1.00, "
            "Mann–Whitney p = 0.013")
    assert c.measured == "; ".join(f"α {a}: {part}" for a in (0.05, 0.1, 0.2, 0.5))
    assert c.verdict == "held"
    assert c.headline == "shaping faster at 4 of 4 learning rates"
    assert c.conditions == ["alpha_0.05_sh_random", "alpha_0.05_nosh_random",
                            "fig3_sh_0.999_random", "fig3_nosh_0.999_random",
                            "alpha_0.2_sh_random", "alpha_0.2_nosh_random",
                            "alpha_0.5_sh_random", "alpha_0.5_nosh_random"]
    assert c.key == "fig3_learning_rates" and c.section == "IV-A"
    assert c.paper == ("We have also tested performance of the models at different learning "
                       "rates. In all cases, the shaping variants find the correct sequence "
                       "faster.")
    assert c.criterion == ("for every α in {0.05, 0.1, 0.2, 0.5} (decay 0.999) the transition "
                           "of the first fully correct policy (never = slowest) is smaller with "
                           "shaping (P(improvement) > 0.5, Mann–Whitney p < 0.05)")


def test_fig3_learning_rates_partly_and_not_held():
    out = _alpha_out("first", _solve_at(0, 4), ZEROS)
    out["alpha_0.2_sh_first"] = outcome("alpha_0.2_sh_first", ZEROS)
    c = RC.fig3_learning_rates(out, "first")
    assert c.verdict == "partly held"
    assert c.headline == "shaping faster at 3 of 4 learning rates"
    assert "α 0.2: median first fully correct policy never with vs never without" in c.measured
    none = RC.fig3_learning_rates(_alpha_out("first", ZEROS, ZEROS), "first")
    assert none.verdict == "not held"
    assert none.headline == "shaping faster at 0 of 4 learning rates"


# ----------------------------------------------------------------------------- 7 behaviours
PP_X = [5000, 10000, 15000, 20000]


def _pp(name: str, first: list[int], discovery=None) -> Outcome:
    """Trials first fully correct at the given transitions (−1 never), correct after."""
    pc = np.zeros((len(first), len(PP_X)))
    for i, f in enumerate(first):
        if f >= 0:
            pc[i, PP_X.index(f):] = 1.0
    return outcome(name, pc, transitions=PP_X, discovery=discovery)


def test_pp_solved_12000_boundaries_and_text():
    # 9 of 10 at 15,000 (the limit) and one never: median 15,000, solved 90 %: both at the edge
    t = _pp("pp_tlearn_trace", [15000] * 9 + [-1], discovery=[3000] * 9 + [-1])
    s = _pp("pp_sarsa_trace", [20000] * 4)
    c = RC.pp_solved_12000({"pp_tlearn_trace": t, "pp_sarsa_trace": s})
    assert c.measured == (
        f"tlearn: median first fully correct policy 15,000 transitions (IQR 15,000–15,000), "
        f"solved within 20,000 in {rate_text(9, 10)}, sequence first completed after a median "
        f"3,000; still fully correct at 20,000 in {rate_text(9, 10)}; "
        f"sarsa: median first fully correct policy 20,000 transitions (IQR 20,000–20,000), "
        f"solved within 20,000 in {rate_text(4, 4)}, sequence first completed after a median "
        f"never; still fully correct at 20,000 in {rate_text(4, 4)}")
    assert c.verdict == "partly held"
    assert c.headline == "median first fully correct policy: tlearn 15,000, sarsa 20,000"
    assert c.conditions == ["pp_tlearn_trace", "pp_sarsa_trace"] and c.ties == "random"
    assert c.key == "pp_solved_12000" and c.section == "IV-B"
    assert c.paper == ("With shaping and the eligibility trace, SARSA and T-learning solve the "
                       "7-behaviour problem within about 12,000 behaviour transitions.")
    assert c.criterion == ("for both learners the median transition of the first fully correct "
                           "greedy policy is at most ~12,000 (we accept up to 15,000) and at "
                           "least 90 % of the trials get there within 20,000")
    fast = _pp("pp_sarsa_trace", [5000, 10000, 10000, 15000])
    assert RC.pp_solved_12000({"pp_tlearn_trace": t, "pp_sarsa_trace": fast}).verdict == "held"
    # 8 of 10 solved (80 %) with a median of 5,000: too few
    few = _pp("pp_tlearn_trace", [5000] * 8 + [-1, -1])
    assert RC.pp_solved_12000({"pp_tlearn_trace": few,
                               "pp_sarsa_trace": s}).verdict == "not held"
    # the median of 9 solved + 1 never is taken with never = +inf: 5 never -> inf
    half = _pp("pp_tlearn_trace", [5000] * 5 + [-1] * 5)
    c = RC.pp_solved_12000({"pp_tlearn_trace": half, "pp_sarsa_trace": s})
    assert c.verdict == "not held"
    assert "(IQR 5,000–5,000)" in c.measured


def test_pp_noshaping_not_found_with_the_random_walk_note():
    p = 0.1025
    names = ["pp_noshaping_tlearn_trace_random", "pp_noshaping_sarsa_trace_random",
             "pp_noshaping_tlearn_notrace_random"]
    out = {names[0]: outcome(names[0], [[0.0], [0.0]], discovery=[50, -1], label="A"),
           names[1]: outcome(names[1], [[0.0]] * 10, label="B"),
           names[2]: outcome(names[2], [[1.0]] + [[0.0]] * 9, discovery=[7] + [-1] * 9,
                             label="C")}
    c = RC.pp_noshaping_not_found(out, "random")
    tail = 1 - (1 - p) ** 2
    assert f"{tail:.3f}" == "0.194" and f"{1 / tail:.0f}" == "5"
    note = ("exact chance that random choices complete the sequence within 150,000 "
            "transitions: 10.25 % (random_discovery); 1 of 2 has binomial probability "
            "P(X ≥ 1) = 0.194 (1 in 5): the 50 % is a high draw of the 10.25 %, and the same "
            "draw in every condition (values are 0 until the first reward, so the paths before "
            "discovery are the same whatever the learner)")
    assert c.measured == "; ".join([
        f"A: policy learned {rate_text(0, 2)}, sequence completed at least once "
        f"{rate_text(1, 2)}",
        f"B: policy learned {rate_text(0, 10)}, sequence completed at least once "
        f"{rate_text(0, 10)}",
        f"C: policy learned {rate_text(1, 10)}, sequence completed at least once "
        f"{rate_text(1, 10)}", note])
    assert c.verdict == "held"  # 10 % is at most 10 %
    assert c.headline == "learned after 150,000: 0 %, 0 %, 10 % (T trace, SARSA trace, T no trace)"
    assert c.conditions == names and c.ties == "random"
    assert c.key == "pp_noshaping_not_found" and c.section == "IV-B"
    assert c.paper == ("When shaping was disabled, either with or without the eligibility "
                       "trace, the agent could not find the rewarding sequence after 150,000 "
                       "transitions.")
    assert c.criterion == ("in every no-shaping condition at most 10 % of the trials end with a "
                           "fully correct policy after 150,000 transitions")
    out[names[1]] = outcome(names[1], [[1.0]] * 2 + [[0.0]] * 8, label="B")
    assert RC.pp_noshaping_not_found(out, "random").verdict == "partly held"
    for n in names:
        out[n] = outcome(n, [[1.0]] * 2, label="x")
    assert RC.pp_noshaping_not_found(out, "random").verdict == "not held"


def test_random_walk_note_binomial_tail_by_hand():
    p = RC.RANDOM_WALK_150K
    assert p == 0.1025
    o = outcome("x", [[0.0]] * 5, discovery=[1, 2, -1, -1, -1])
    tail = 1 - (1 - p) ** 5 - 5 * p * (1 - p) ** 4
    text = RC._random_walk_note(o)
    assert f"2 of 5 has binomial probability P(X ≥ 2) = {tail:.3f} (1 in {1 / tail:.0f}): " \
           "the 40 % is a high draw" in text
    none = RC._random_walk_note(outcome("x", [[0.0]] * 4))
    assert "0 of 4 has binomial probability P(X ≥ 0) = 1.000 (1 in 1): the 0 %" in none


def _seventy(long_at: int, base_at: int, n: int = 3, horizon: int = 1_000_000) -> dict:
    d_long = [long_at] * n
    long = outcome("pp_noshaping_long_random", [[0.0]] * n, discovery=d_long, total=horizon)
    base = outcome("pp_tlearn_trace", [[1.0]] * n, discovery=[base_at] * n, total=20_000)
    return {"pp_noshaping_long_random": long, "pp_tlearn_trace": base}


def test_pp_seventy_times_held_with_its_text():
    c = RC.pp_seventy_times(_seventy(700_000, 10_000), "random")
    assert c.measured == (
        "mean transitions to the first completion of the sequence: 700,000 without shaping "
        "(constant-hazard fit to 3 trials of 1,000,000 transitions, "
        f"{rate_text(3, 3)} completed) vs 10,000 with shaping; ratio 70 [70, 70] "
        "(58 times the paper's 12,000)")
    assert c.verdict == "held"
    assert c.headline == "ratio 70 [70, 70]"
    assert c.numbers == {"ratio": 70.0, "ci": [70.0, 70.0], "mean_no_shaping": 700_000.0,
                         "mean_shaping": 10_000.0}
    assert c.conditions == ["pp_noshaping_long_random", "pp_tlearn_trace"]
    assert c.key == "pp_seventy_times" and c.section == "IV-B" and c.ties == "random"
    assert c.paper == ("Without shaping, finding the sequence would take roughly 70 times "
                       "longer (than the ~12,000 transitions with shaping and memory).")
    assert c.criterion == (
        "the ratio of mean transitions to the first completion (no shaping / shaping, T(λ) "
        "with trace) has a 95 % bootstrap interval that meets 35–140 (a factor of 2 around "
        "70); partly: a finite ratio above 10 (right direction and order of magnitude); not "
        "held: any other ratio, or no completion at all")


@pytest.mark.parametrize(("long_at", "verdict"), [
    (140_000, "held"),  # ratio 140: the interval meets 35–140
    (35_000, "held"), (141_000, "partly held"), (34_000, "partly held"),
    (11_000, "partly held"), (10_000, "not held")])  # 10 is not above 10
def test_pp_seventy_times_boundaries(long_at, verdict):
    assert RC.pp_seventy_times(_seventy(long_at, 1000), "random").verdict == verdict


def test_pp_seventy_times_censored_trial():
    # a censored trial: exposure = (2 × 500,000 + 1,000,000) / 2 events
    out = _seventy(500_000, 10_000)
    out["pp_noshaping_long_random"].results.discovery_transition[2] = -1
    c = RC.pp_seventy_times(out, "random")
    assert c.numbers["mean_no_shaping"] == 1_000_000.0 and c.numbers["ratio"] == 100.0


def test_pp_seventy_times_never_found():
    out = _seventy(-1, 10_000)
    c = RC.pp_seventy_times(out, "random")
    assert c.measured == ("no trial without shaping completed the sequence in 1,000,000 "
                          "transitions (3 trials): more than 100 times the 10,000 transitions "
                          "with shaping")
    assert c.headline == "never found in 1,000,000 transitions"
    assert c.verdict == "not held"
    assert c.numbers["ratio"] == math.inf and c.numbers["ci"] == [math.inf, math.inf]


# ----------------------------------------------------------------------------- no trace
NT_X = [5000, 10000, 20000]


def _nt(name: str, pc_row, margin: float, n: int = 4) -> Outcome:
    pc = np.tile(np.asarray(pc_row, dtype=np.float64), (n, 1))
    return outcome(name, pc, transitions=NT_X, margins=np.full((n, 3), margin), total=20_000)


def _notrace_out(nt_pc=(1, 0, 1), nt_margin=0.0, tr_margin=1.0, tr_pc=(1, 1, 1)) -> dict:
    out = {}
    for kind in ("tlearn", "sarsa"):
        out[f"pp_{kind}_notrace"] = _nt(f"pp_{kind}_notrace", nt_pc, nt_margin)
        out[f"pp_{kind}_trace"] = _nt(f"pp_{kind}_trace", tr_pc, tr_margin)
    return out


def test_pp_notrace_held_with_its_text():
    c = RC.pp_notrace(_notrace_out())
    test = "trace larger: P(improvement) 1.00, Mann–Whitney p = 0.013"

    def part(kind: str) -> str:
        return (f"{kind}: without trace the policy is first fully correct after a median 5,000 "
                f"transitions ({rate_text(4, 4)} within 20,000), fully correct at 20,000 in "
                f"{rate_text(4, 4)} (with trace {rate_text(4, 4)}); robustness margin "
                "(smallest correct-minus-best-wrong value over decision states) "
                f"at 10,000: 0.000 [0.000, 0.000] without vs 1.000 [1.000, 1.000] with trace, "
                f"{test}; at 20,000: 0.000 [0.000, 0.000] without vs 1.000 [1.000, 1.000] with "
                f"trace, {test}; policy corrupted (fully correct → not) 1.00 vs 0.00 times per "
                "trial")

    judged = ("judged: the sequence is found without trace; the trace gives the larger margin "
              "in 4 of 4 (learner, time) comparisons; corruption is more frequent without "
              "trace")
    assert c.measured == "; ".join([part("tlearn"), part("sarsa"), judged])
    assert c.verdict == "held"
    assert c.headline == ("margin without vs with trace: tlearn @10,000 0.00 vs 1.00, "
                          "tlearn @20,000 0.00 vs 1.00, sarsa @10,000 0.00 vs 1.00, "
                          "sarsa @20,000 0.00 vs 1.00")
    assert c.conditions == ["pp_tlearn_trace", "pp_tlearn_notrace", "pp_sarsa_trace",
                            "pp_sarsa_notrace"]
    assert c.key == "pp_notrace" and c.section == "IV-B" and c.ties == "random"
    assert c.paper.startswith("With shaping but without the eligibility trace the agent finds "
                              "the sequence (within about 20,000 transitions), but the values")
    assert c.paper.endswith("differ less from the others and the sequence is more easily "
                            "corrupted during exploration.")
    assert "(P(improvement) > 0.5, Mann–Whitney p < 0.05) for both learners both " \
           "mid-learning (10,000 transitions) and at the end (20,000)" in c.criterion
    assert c.criterion.endswith("contradicts the claim)")


def test_pp_notrace_partly_and_not_held():
    # no corruption difference: partly (found, robust, nothing reversed)
    c = RC.pp_notrace(_notrace_out(nt_pc=(1, 1, 1)))
    assert c.verdict == "partly held"
    assert c.measured.endswith("corruption is not more frequent without trace")
    # margins larger without trace: reversed, not held
    c = RC.pp_notrace(_notrace_out(nt_margin=2.0))
    assert c.verdict == "not held"
    assert ("the trace gives the larger margin in 0 of 4 (learner, time) comparisons; the "
            "margin is significantly larger without it in 4") in c.measured
    # never found without trace: not held
    c = RC.pp_notrace(_notrace_out(nt_pc=(0, 0, 0)))
    assert c.verdict == "not held"
    assert "judged: without trace the sequence is not found by half the trials" in c.measured
    assert "after a median never transitions" in c.measured


def test_pp_notrace_margin_at_mid_learning_is_the_checkpoint_at_10000():
    out = _notrace_out()
    for kind in ("tlearn", "sarsa"):
        m = out[f"pp_{kind}_trace"].results.margins
        m[:, 1] = 0.0  # at 10,000 the same as without trace; still larger at 20,000
    c = RC.pp_notrace(out)
    assert c.verdict == "partly held"
    assert "tlearn @10,000 0.00 vs 0.00, tlearn @20,000 0.00 vs 1.00" in c.headline


def test_notrace_judgement_words():
    assert RC._notrace_judgement([True], [True, False], [False, False], [True]) == (
        "the sequence is found without trace; the trace gives the larger margin in 1 of 2 "
        "(learner, time) comparisons; corruption is more frequent without trace")
    assert RC._notrace_judgement([True, False], [], [True, True], [True, False]) == (
        "without trace the sequence is not found by half the trials; the trace gives the "
        "larger margin in 0 of 0 (learner, time) comparisons; the margin is significantly "
        "larger without it in 2; corruption is not more frequent without trace")


def test_mid_learning_constant():
    assert RC.MID == 10_000 and RC.ALPHA == 0.05 and RC.BOOT_SEED == 70
    assert (RC.HELD, RC.PARTLY, RC.NOT_HELD) == ("held", "partly held", "not held")


# ----------------------------------------------------------------------------- high failure
def test_high_failure_held_with_its_text():
    t = outcome("hf_tlearn", [[1.0]] * 5, discovery=[9] * 5)
    s = outcome("hf_sarsa", [[0.0]] * 5)
    c = RC.high_failure({"hf_tlearn": t, "hf_sarsa": s})
    p = 1 / math.comb(10, 5)
    assert f"{p:.2g}" == "0.004"
    assert c.measured == (
        f"policy fully correct after 150,000: T(λ) {rate_text(5, 5)}, SARSA(λ) "
        f"{rate_text(0, 5)} (Fisher one-sided p = 0.004); sequence completed at least once: "
        f"T(λ) {rate_text(5, 5)}, SARSA(λ) {rate_text(0, 5)}; final policy correctness T(λ) "
        "1.000 [1.000, 1.000], SARSA(λ) 0.000 [0.000, 0.000]")
    assert c.verdict == "held"
    assert c.headline == "learned: T(λ) 100 %, SARSA(λ) 0 %"
    assert c.conditions == ["hf_tlearn", "hf_sarsa"] and c.ties == "random"
    assert c.key == "high_failure" and c.section == "IV-B"
    assert c.paper == ("In the high-failure environment (70 % failure at orient→reach and "
                       "reach→grab, decay 0.99999) T-learning with shaping and trace finds the "
                       "correct sequence within 150,000 transitions; SARSA under the same "
                       "conditions does not.")
    assert c.criterion == ("T(λ) ends with a fully correct policy in at least 80 % of the trials "
                           "and SARSA(λ) in at most 20 %; partly: T(λ) is at least 80 % and "
                           "significantly more often correct than SARSA(λ) (Fisher p < 0.05)")


def test_high_failure_boundaries():
    def verdict(t_learned: int, s_learned: int, n: int = 5) -> str:
        t = outcome("hf_tlearn", [[1.0]] * t_learned + [[0.5]] * (n - t_learned))
        s = outcome("hf_sarsa", [[1.0]] * s_learned + [[0.5]] * (n - s_learned))
        return RC.high_failure({"hf_tlearn": t, "hf_sarsa": s}).verdict

    assert verdict(4, 1) == "held"  # 80 % and 20 %: both at the edge
    assert verdict(3, 0) == "not held"  # 60 %
    assert verdict(10, 3, n=10) == "partly held"  # SARSA 30 %, Fisher p = 0.0015
    assert verdict(4, 2) == "not held"  # 80 % vs 40 %: Fisher p = 0.26


def test_fig4_shaping_only_held_with_its_text():
    x = [10000, 20000, 150000]

    def o(name, k, n=4, final=None):
        pc = np.zeros((n, 3))
        pc[:k, 1] = 1.0
        pc[:, 2] = pc[:, 1] if final is None else final
        return outcome(name, pc, transitions=x)

    out = {"pp_sarsa_trace": o("pp_sarsa_trace", 2), "pp_tlearn_trace": o("pp_tlearn_trace", 4),
           "pp_noshaping_sarsa_trace_random": o("pp_noshaping_sarsa_trace_random", 0, n=10),
           "hf_tlearn": o("hf_tlearn", 1, final=1.0)}
    c = RC.fig4_shaping_only(out)
    assert c.measured == (
        f"(b) SARSA(λ), shaping + trace: fully correct at 20,000 in {rate_text(2, 4)}; "
        f"(c) T(λ), shaping + trace: fully correct at 20,000 in {rate_text(4, 4)}; "
        f"(d) SARSA(λ), no shaping: fully correct at 20,000 in {rate_text(0, 10)}; "
        f"(f) T(λ), high failure: {rate_text(1, 4)} at 20,000, {rate_text(4, 4)} at 150,000")
    assert c.verdict == "held"  # (b) exactly one half
    assert c.headline == "correct at 20,000: (b) 50 %, (c) 100 %, (d) 0 %"
    assert c.conditions == ["pp_sarsa_trace", "pp_tlearn_trace",
                            "pp_noshaping_sarsa_trace_random", "hf_tlearn"]
    assert c.key == "fig4_shaping_only" and c.section == "IV-B, Fig. 4"
    assert c.paper == ("Only the variants with shaping succeed in learning the correct sequence "
                       "of seven EBs after 20,000 transitions (including, at high failure, "
                       "T-learning).")
    assert c.criterion == ("at 20,000 transitions at least half of the shaping trials (b, c) "
                           "have a fully correct policy and at most 10 % of the no-shaping ones "
                           "(d); (f) is reported")
    out["pp_noshaping_sarsa_trace_random"] = o("pp_noshaping_sarsa_trace_random", 1, n=10)
    assert RC.fig4_shaping_only(out).verdict == "held"  # (d) exactly 10 %
    out["pp_noshaping_sarsa_trace_random"] = o("pp_noshaping_sarsa_trace_random", 2, n=10)
    assert RC.fig4_shaping_only(out).verdict == "partly held"
    out["pp_sarsa_trace"] = o("pp_sarsa_trace", 1)
    out["pp_noshaping_sarsa_trace_random"] = o("pp_noshaping_sarsa_trace_random", 0, n=10)
    assert RC.fig4_shaping_only(out).verdict == "partly held"  # (b) 25 %
    out["pp_noshaping_sarsa_trace_random"] = o("pp_noshaping_sarsa_trace_random", 5, n=20)
    assert RC.fig4_shaping_only(out).verdict == "not held"  # 25 % is not above 25 %


def _events(timer_att: float, timer_time: float, n: int = 4) -> EventShares:
    cond = Condition("pp_tlearn_trace_events", "pick_place.yaml", (), n, 12_000, 1000)
    att = np.tile([1 - timer_att - 0.1, timer_att, 0.1], (n, 1))
    tim = np.tile([1 - timer_time, timer_time, 0.0], (n, 1))
    return EventShares(cond, att, tim)


def test_pp_mostly_timeouts_with_its_text_and_verdicts():
    c = RC.pp_mostly_timeouts(_events(0.6, 0.25))
    assert c.measured == ("attempts ended by the timer CoD 60.0 % [60.0, 60.0] (all outcomes: "
                          "success 30 %, timer CoD 60 %, precondition 10 %); share of world "
                          "time steps in timer failures 25.0 % [25.0, 25.0] (4 trials)")
    assert c.verdict == "held"
    assert c.headline == "timer CoD: 60 % of attempts, 25 % of time steps"
    assert c.numbers == {"timer_share_attempts": pytest.approx(0.6),
                         "timer_share_time": 0.25}
    assert c.conditions == ["pp_tlearn_trace_events"]
    assert c.key == "pp_mostly_timeouts" and c.section == "IV-B" and c.ties == "random"
    assert c.paper == ("With both shaping and memory, 12,000 transitions are needed, most of the "
                       "simulation being exploration, in which most behaviours are terminated "
                       "due to passing the time limit.")
    assert c.criterion == (
        "over the first 12,000 transitions of T(λ) with shaping and trace, the mean per-trial "
        "share of attempts ended by the timer CoD is above 50 % (held: whole 95 % interval "
        "above); partly: the estimate is above 50 %, or the share of world time steps spent "
        "in timer failures is (interval above 50 %)")
    assert RC.pp_mostly_timeouts(_events(0.5, 0.5)).verdict == "not held"
    assert RC.pp_mostly_timeouts(_events(0.4, 0.6)).verdict == "partly held"
    ev = _events(0.6, 0.0)
    ev.attempts[0, 1], ev.attempts[1, 1] = 0.3, 0.9  # mean 0.6, interval reaching below 0.5
    c = RC.pp_mostly_timeouts(ev)
    assert c.verdict == "partly held"


# ----------------------------------------------------------------------------- all claims
def _full_out() -> dict[str, Outcome]:
    from dftseq.analysis.report_experiments import all_conditions

    out = {}
    for cond in all_conditions(True):
        out[cond.name] = outcome(cond.name, np.zeros((2, 2)), label=cond.label)
    return out


def test_all_claims_order_with_and_without_events(monkeypatch):
    monkeypatch.setattr(RC, "_ratio_ci", lambda *a, **k: (1.0, 1.0))  # only the order here
    out = _full_out()
    keys = [(c.key, c.ties) for c in RC.all_claims(out)]
    fig3 = ["fig3_shaping_faster", "fig3_fast_decay_fails", "fig3_quick_shaping_faster",
            "fig3_noshaping_fast_fails_half", "fig3_learning_rates"]
    expected = [(k, "random") for k in fig3] + [(k, "first") for k in fig3]
    expected += [("pp_solved_12000", "random")]
    tail = [("pp_noshaping_not_found", "random"), ("pp_seventy_times", "random"),
            ("pp_noshaping_not_found", "first"), ("pp_seventy_times", "first"),
            ("pp_notrace", "random"), ("high_failure", "random"),
            ("fig4_shaping_only", "random")]
    assert keys == expected + tail
    with_events = [(c.key, c.ties) for c in RC.all_claims(out, _events(0.6, 0.6))]
    assert with_events == expected + [("pp_mostly_timeouts", "random")] + tail
