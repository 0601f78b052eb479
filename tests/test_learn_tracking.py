"""The exact learned transition against the checkpoint-based convergence metrics."""

from __future__ import annotations

import numpy as np
import pytest

from dftseq.learn import tracking
from dftseq.learn.engine import TrialBatch, run_trials
from dftseq.learn.metrics import convergence_transition
from dftseq.learn.params import ACCUMULATING, KINDS, REPLACING_CLEAR, LearnerParams
from dftseq.worlds.abstract.examples import chain_world

WORLD = chain_world(4, p_fail=0.05)
CASES = [LearnerParams(kind=KINDS["tlearn"]), LearnerParams(kind=KINDS["sarsa"]),
         LearnerParams(kind=KINDS["qlambda"], trace=ACCUMULATING),
         LearnerParams(kind=KINDS["tlearn"], bootstrap=1, trace=REPLACING_CLEAR),
         LearnerParams(kind=KINDS["sarsa"], decay=0.999, alpha=0.3),
         LearnerParams(kind=KINDS["sarsa"], per_state_epsilon=True, decay=0.99, potential=1.0),
         LearnerParams(kind=KINDS["tlearn"], lam=1.0, gamma=0.9, trace_cutoff=1e-3)]


@pytest.mark.parametrize("params", CASES)
def test_spacing_one_equals_the_checkpoint_metric(params):
    res = run_trials(WORLD, params, 3, 12, 3000, 1)
    conv = convergence_transition(res.policy_correctness, res.transitions)
    assert (conv >= 0).sum() >= 3  # some trials learn, so the comparison says something
    assert np.array_equal(res.learned_transition, conv)


@pytest.mark.parametrize("params", CASES[:2])
def test_coarse_spacing_puts_the_exact_time_inside_the_interval_or_after_a_hidden_dip(params):
    every, n = 250, 5000
    res = run_trials(WORLD, params, 5, 16, n, every)
    conv, exact = res.convergence_transition, res.learned_transition
    assert np.array_equal(conv >= 0, exact >= 0)
    ok = conv >= 0
    assert ok.sum() >= 3
    # never before the interval that ends at the checkpoint estimate ...
    assert np.all(exact[ok] > conv[ok] - every)
    inside = ok & (exact <= conv)
    assert np.any(exact[inside] != conv[inside])  # finer than the checkpoints
    # ... and after it only where the policy was wrong between two correct checkpoints
    fine = run_trials(WORLD, params, 5, 16, n, 1)
    for t in np.nonzero(ok & (exact > conv))[0]:
        between = fine.policy_correctness[t, conv[t] - 1 : exact[t] - 1]
        assert between.min() < 1.0
        assert np.all(res.policy_correctness[t, res.transitions >= conv[t]] >= 1.0)


def test_tracking_survives_split_advances_and_state_round_trips():
    p = CASES[0]
    whole = TrialBatch(WORLD, p, 9, np.arange(6))
    whole.advance(4000)
    a = TrialBatch(WORLD, p, 9, np.arange(6))
    a.advance(1234)
    b = TrialBatch(WORLD, p, 9, np.arange(6))
    b.load_state_dict(a.state_dict())
    b.advance(4000 - 1234)
    assert np.array_equal(whole.summary().learned_transition, b.summary().learned_transition)
    assert np.array_equal(whole.summary().learned_time_step, b.summary().learned_time_step)


def test_tracking_leaves_the_learning_bits_alone():
    # same tables as a run of a single trial id (nothing random is drawn by the tracker)
    res = run_trials(WORLD, CASES[1], 1, [4, 7], 2000, 500)
    one = run_trials(WORLD, CASES[1], 1, [7], 2000, 500)
    assert np.array_equal(res.values[1], one.values[0])
    assert res.learned_transition[1] == one.learned_transition[0]


# short traces (window 15-18 transitions) on a longer chain: the later rows leave the
# window while failures keep the learner near F, and come back when it gets there again
WINDOWED = chain_world(6, p_fail=0.1)
SHORT = [LearnerParams(kind=KINDS["tlearn"], lam=0.3), LearnerParams(kind=KINDS["sarsa"], lam=0.3),
         LearnerParams(kind=KINDS["tlearn"], lam=0.0)]


@pytest.mark.parametrize("params", SHORT)
def test_rows_leaving_and_reentering_the_window_keep_the_time_exact(params):
    res = run_trials(WINDOWED, params, 3, 12, 6000, 1)
    conv = convergence_transition(res.policy_correctness, res.transitions)
    assert (conv >= 0).sum() >= 3
    assert np.array_equal(res.learned_transition, conv)
    batch = TrialBatch(WINDOWED, params, 3, np.arange(12))
    D, left = len(WINDOWED.decision_states), 0
    for _ in range(60):
        batch.advance(100)
        last = batch.trk[:, tracking.N_HEAD : tracking.N_HEAD + D]
        left += int((last < batch.transitions_done - tracking.window(params)).sum())
    assert left > 0  # the case this test is about did happen


@pytest.mark.parametrize("params", CASES[:2])
def test_the_witness_is_a_wrong_row_and_none_means_fully_correct(params):
    batch = TrialBatch(WORLD, params, 2, np.arange(12))
    modes = set()  # True: a witness (not fully correct), False: none
    for _ in range(40):
        batch.advance(50)
        snap = batch.snapshot()
        witness = batch.trk[:, tracking.TK_WITNESS]
        for t, w in enumerate(witness):
            if w >= 0:
                assert snap.margins[t, w] <= 0.0
            else:
                assert snap.policy_correctness[t] == 1.0
        modes |= set((witness >= 0).tolist())
    assert modes == {True, False}  # both modes were visited


def test_trackers_of_an_earlier_layout_are_rebuilt_from_the_tables():
    p = CASES[0]
    a = TrialBatch(WORLD, p, 9, np.arange(4))
    a.advance(3000)
    state = a.state_dict()
    D = len(WORLD.decision_states)
    state["trk"] = np.zeros((4, 4 + 2 * D), dtype=np.int64)  # layout 1: flags, 2D floats
    state["trkf"] = np.zeros((4, 2 * D))
    b = TrialBatch(WORLD, p, 9, np.arange(4))
    b.load_state_dict(state)
    assert np.all(b.trk[:, tracking.TK_LAYOUT] == tracking.LAYOUT)
    full = b.snapshot().policy_correctness == 1.0
    learned = b.summary().learned_transition
    assert np.array_equal(learned >= 0, full)  # learned "since now" where correct now
    assert np.all(learned[full] == 3000)
    assert full.any()
