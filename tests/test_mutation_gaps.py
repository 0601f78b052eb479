"""Tests that close gaps found by tools/mutation.py (each names the mutant it kills)."""

from __future__ import annotations

import numpy as np

from dftseq.learn import rules
from dftseq.learn.params import TIES_FIRST, TIES_RANDOM


def test_ties_first_takes_the_lowest_maximum_and_draws_nothing():
    """Mutant rules-ties-first: ties=first must not draw among the maxima (a lucky draw
    of the lowest index would hide that with one fixed generator state)."""
    values = np.array([1.0, 3.0, 3.0, 0.0, 3.0])
    for seed in range(40):
        state = np.random.SeedSequence(seed).generate_state(4, np.uint64)
        before = state.copy()
        assert rules.greedy(values, 0, 5, TIES_FIRST, state) == 1
        np.testing.assert_array_equal(state, before)  # no random number consumed
    picks = set()
    state = np.random.SeedSequence(99).generate_state(4, np.uint64)
    for _ in range(100):
        picks.add(rules.greedy(values, 0, 5, TIES_RANDOM, state))
    assert picks == {1, 2, 4}


def _table(params, steps, n_behaviours=2):
    """Feed (s, b, s_next, r, terminal) to the rules; the table (S, K)."""
    mem = rules.new_memory(params, n_behaviours)
    p = rules.params_vector(params)
    K = rules.value_columns(params.kind, n_behaviours)
    for s, b, s_next, r, terminal in steps:
        rules.update(p, mem["values"], mem["traces"], mem["active"], mem["ivars"],
                     mem["fvars"], K, n_behaviours, s, b, s_next, r, terminal, False)
    return mem["values"].reshape(n_behaviours + 1, K)


def test_sarsa_bootstraps_on_the_behaviour_taken_not_the_best():
    """Mutant rules-sarsa-bootstrap: SARSA's target is r + γ Q(s, b) for the b actually
    chosen next; here Q(F, 0) = 0 was chosen while Q(F, 1) = 5 is the best."""
    from dftseq.learn.params import SARSA, LearnerParams

    F = 2
    params = LearnerParams(kind=SARSA, alpha=0.5, gamma=0.5, lam=0.0)
    steps = [(F, 1, 1, 10.0, True),   # Q(F, 1) = 0.5 * 10 = 5
             (F, 0, 0, 0.0, False),   # pending (F, 0)
             (0, 1, F, 0.0, False),   # (F, 0) += 0.5 (0 + 0.5 Q(0, 1) - 0) = 0; pending (0, 1)
             (F, 0, 0, 0.0, False)]   # (0, 1) += 0.5 (0 + 0.5 Q(F, 0) - 0) = 0
    np.testing.assert_array_equal(_table(params, steps), [[0, 0], [0, 0], [0, 5]])
    # Q-learning's target would be max Q(F, .) = 5: Q(0, 1) = 0.5 * 0.5 * 5 = 1.25


def test_tmax_does_not_bootstrap_past_the_goal():
    """Mutant rules-tmax-goal: at the goal T-max uses δ = r − T(s, s'), even when the goal
    state's own row already holds values."""
    from dftseq.learn.params import BOOTSTRAP_MAX, TLEARN, LearnerParams

    params = LearnerParams(kind=TLEARN, bootstrap=BOOTSTRAP_MAX, alpha=0.5, gamma=0.5, lam=0.0)
    steps = [(1, 0, 0, 4.0, False),   # T(1, 0) = 0.5 (4 + 0.5 max T(0, .) - 0) = 2
             (0, 1, 1, 10.0, True)]   # goal: T(0, 1) = 0.5 (10 - 0) = 5, not 0.5 (10 + 1)
    np.testing.assert_array_equal(_table(params, steps), [[0, 5, 0], [2, 0, 0], [0, 0, 0]])
