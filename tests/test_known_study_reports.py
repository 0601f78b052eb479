"""Known answers for the numbers and verdicts the studies' reports print (issue 21, item 1).

Each helper is fed hand-made rows whose answer is worked out here, including the edge
cases: no row, a rate exactly at a threshold, a censored trial.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dftseq.analysis.survival import KaplanMeier
from dftseq.study import baselines, baselines_study, failure, remedies, scaling


def _trial(first: int, budget: int = 1000, frac: float = 0.5) -> baselines.Trial:
    return baselines.Trial("t", "dqn", 0, first, first if first > 0 else budget, budget,
                           1.0, 1.0, frac)


def test_rmst_is_the_mean_of_the_times_with_the_censored_at_the_budget():
    # 100 and 300 learned, one censored at 1000: (100 + 300 + 1000) / 3
    trials = [_trial(100), _trial(300), _trial(-1)]
    assert baselines_study.rmst(trials) == pytest.approx(1400 / 3)
    assert baselines_study.rmst([_trial(-1), _trial(-1)]) == 1000.0


def test_tuned_score_ranks_learned_count_then_speed_then_final_fraction():
    hyper = {"lr": 1e-3}
    fast = baselines_study.Tuned("dqn", hyper, [_trial(100), _trial(-1, frac=0.2)])
    slow = baselines_study.Tuned("dqn", hyper, [_trial(900), _trial(-1, frac=0.9)])
    both = baselines_study.Tuned("dqn", hyper, [_trial(950), _trial(990)])
    assert fast.score == (1, pytest.approx(-550.0), pytest.approx(0.35))
    assert max([slow, both, fast], key=lambda t: t.score) is both   # 2 learned beats 1
    assert max([slow, fast], key=lambda t: t.score) is fast         # then the smaller RMST


class _World:
    """The two fields ``greedy_fraction`` reads."""

    def __init__(self, correct: list[int]) -> None:
        self.correct_choice = np.array(correct)
        self.decision_states = np.arange(len(correct))


def test_greedy_fraction_counts_the_states_where_the_greedy_choice_is_correct():
    world = _World([2, 0, 1, 1])
    assert baselines.greedy_fraction(world, lambda s: np.array([2, 0, 0, 0])) == 0.5
    assert not baselines.greedy_correct(world, lambda s: np.array([2, 0, 0, 0]))
    assert baselines.greedy_correct(world, lambda s: np.array([2, 0, 1, 1]))
    # the greedy function sees a copy: writing into it leaves the world's states alone
    baselines.greedy_fraction(world, lambda s: s.__setitem__(0, 7) or np.zeros(4))
    assert world.decision_states[0] == 0


def test_trial_seed_is_the_seed_sequence_of_root_and_trial():
    expected = int(np.random.SeedSequence([3, 5]).generate_state(1)[0])
    assert baselines.trial_seed(3, 5) == expected
    assert baselines.trial_seed(3, 5) != baselines.trial_seed(5, 3)


def _row(n: int, rate: float, extra: int = 0, shaping: bool = True, kind: str = "tlearn",
         decay: str = scaling.PAPER_DECAY) -> dict:
    return {"n": n, "rate": (rate, 0.0, 1.0), "extra": extra, "shaping": shaping,
            "kind": kind, "decay": decay}


def test_longest_is_the_largest_n_learned_by_at_least_half_the_trials():
    cond = (0, True, "tlearn", scaling.PAPER_DECAY)
    rows = [_row(3, 1.0), _row(5, 0.5), _row(7, 0.49), _row(9, 0.6, shaping=False)]
    assert scaling._longest(rows, cond) == "5"          # 0.5 counts, 0.49 does not
    assert scaling._longest(rows, (0, False, "tlearn", scaling.PAPER_DECAY)) == "9"
    assert scaling._longest([_row(3, 0.2)], cond) == "none"


def test_scaling_labels_and_line_styles_follow_shaping_and_decay():
    assert scaling._label(0, True, "tlearn", scaling.PAPER_DECAY) == "T(λ), shaping"
    assert (scaling._label(5, False, "sarsa", scaling.SLOW_DECAY)
            == f"SARSA(λ), no shaping, decay {scaling.SLOW_DECAY}")
    assert scaling._line((0, True, "tlearn", scaling.PAPER_DECAY))[1] == "-"
    assert scaling._line((0, False, "tlearn", scaling.PAPER_DECAY))[1] == "--"
    assert scaling._line((0, True, "tlearn", scaling.SLOW_DECAY))[1] == ":"
    assert scaling._b(0) == "n" and scaling._b(5) == "n + 5"


def _km(median: float, ci: tuple[float, float]) -> KaplanMeier:
    e = np.zeros(0)
    return KaplanMeier(e, e, e, e, median, ci, 10, 10)


def _remedy_row(B: int, rate: float, n: int = remedies.TARGET_N) -> dict:
    rem, kind = remedies.BEST
    return {"n": n, "B": B, "remedy": rem, "kind": kind, "rate": (rate, rate - 0.04, 1.0),
            "km": _km(108_771.0, (107_261.0, 110_753.0))}


def test_remedies_target_is_met_only_when_every_B_reaches_the_rate():
    at = remedies.TARGET_RATE
    met = remedies._target([_remedy_row(20, at), _remedy_row(25, 1.0)])
    assert met.endswith("met.") and "not met" not in met
    assert "B = 20: 95 % [91, 100] learned, KM median 108,771 [107,261, 110,753]" in met
    missed = remedies._target([_remedy_row(20, 1.0), _remedy_row(25, at - 0.01)])
    assert missed.endswith("not met.")
    other = remedies._target([_remedy_row(20, 1.0, n=remedies.TARGET_N - 1)])
    assert other == f"n = {remedies.TARGET_N} was not run at this scale."


def _theory(**v: float | None) -> dict:
    base = {"frontier_eps0": None, "frontier_eps_end": None, "fixed_eps0": None,
            "fixed_eps_end": None}
    return base | v


def test_failure_check_spans_the_predictions_that_exist():
    text = failure._check(0.3, _theory(frontier_eps0=0.12, fixed_eps0=0.41,
                                       fixed_eps_end=0.2))
    assert "span [0.12, 0.41]" in text
    assert failure._check(0.3, _theory()) == "The argument predicts no crossover."
    assert failure._check(None, _theory(fixed_eps0=0.4)).startswith("It never does")


def test_measured_crossover_interpolates_at_one_half_and_keeps_learner_and_option_apart():
    rows = [{"wrong": True, "kind": "sarsa", "p": p, "rate": (r, 0.0, 1.0)}
            for p, r in ((0.1, 0.9), (0.3, 0.7), (0.5, 0.2))]
    rows.append({"wrong": False, "kind": "sarsa", "p": 0.1, "rate": (0.1, 0.0, 1.0)})
    # between p 0.3 (0.7) and 0.5 (0.2): 0.3 + (0.7 - 0.5) / 0.5 * 0.2 = 0.38
    assert failure.measured_crossover(rows, True, "sarsa") == pytest.approx(0.38)
    assert failure.measured_crossover(rows, False, "sarsa") == pytest.approx(0.1)
    assert failure.measured_crossover(rows, True, "tlearn") is None
    assert failure.measured_crossover(rows[:2], True, "sarsa") is None    # never below 1/2
    assert math.isclose(failure.measured_crossover(
        [{"wrong": True, "kind": "t", "p": 0.2, "rate": (0.5, 0, 1)},
         {"wrong": True, "kind": "t", "p": 0.4, "rate": (0.0, 0, 1)}], True, "t"), 0.2)
