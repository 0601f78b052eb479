"""The compiled batch path gives IDENTICAL results to the plain-Python reference."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest

from dftseq.learn.engine import TrialBatch
from dftseq.learn.params import (
    ACCUMULATING,
    BOOTSTRAP_MAX,
    QLAMBDA,
    REPLACING,
    REPLACING_CLEAR,
    SARSA,
    TIES_FIRST,
    TIES_RANDOM,
    TLEARN,
    LearnerParams,
)
from dftseq.learn.reference import RefTrial
from dftseq.learn.rng import seed_state
from dftseq.worlds.abstract.examples import chain_world, pick_place

N = 400
WORLDS = {
    "pick_place": pick_place(),
    "pick_place_deposit_anywhere": pick_place(deposit_anywhere=True),
    "chain3": chain_world(3, p_fail=0.2),
    "chain3_fail_ends": dataclasses.replace(chain_world(3, p_fail=0.2), failure_ends_episode=True),
}
LEARNERS = [(TLEARN, 0), (TLEARN, BOOTSTRAP_MAX), (SARSA, 0), (QLAMBDA, 0)]


def compare(world, params: LearnerParams, seed: int = 7, trials=(0, 5)) -> None:
    batch = TrialBatch(world, params, seed, trials, log_events=True)
    batch.advance(N)
    tables = batch.value_tables()
    ev = batch.events()
    for j, trial in enumerate(trials):
        ref = RefTrial(world, params, seed_state(seed, trial)).run(N)
        np.testing.assert_array_equal(tables[j], ref.learner.V)
        assert batch.fvars[j, 0] == ref.learner.eps
        assert batch.creward[j] == ref.reward
        summ = batch.summary()
        assert summ.discovery_transition[j] == ref.discovery_transition
        assert summ.discovery_time_step[j] == ref.discovery_time_step
        mine = ev["trial"] == trial
        got = np.column_stack([ev[k][mine] for k in ("transition", "time_step", "state",
                                                       "behaviour", "next_state", "outcome")])
        want = np.array([e[:6] for e in ref.events])
        np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(ev["reward"][mine], [e[6] for e in ref.events])


@pytest.mark.parametrize(
    "world_name,learner,trace,ties",
    [(w, lk, t, ti) for w, lk, t, ti in itertools.product(
        WORLDS, LEARNERS, (REPLACING, ACCUMULATING, REPLACING_CLEAR), (TIES_RANDOM, TIES_FIRST))
     if w == "pick_place" or (t == REPLACING and ti == TIES_RANDOM)],
)
def test_fast_path_equals_reference(world_name, learner, trace, ties) -> None:
    kind, bootstrap = learner
    params = LearnerParams(kind=kind, bootstrap=bootstrap, trace=trace, ties=ties, alpha=0.3,
                           decay=0.99, epsilon_min=0.05)
    compare(WORLDS[world_name], params)


def test_paper_parameters_equal_reference() -> None:
    """The paper's parameters on pick_place, long enough to include real learning."""
    params = LearnerParams(kind=TLEARN)
    compare(pick_place(), params, seed=3, trials=(2,))
    compare(pick_place(), LearnerParams(kind=SARSA), seed=3, trials=(2,))


def test_reference_sees_rewards() -> None:
    """Guard against a vacuous comparison: the chain worlds complete the sequence."""
    params = LearnerParams(kind=TLEARN, alpha=0.3, decay=0.99, epsilon_min=0.05)
    ref = RefTrial(WORLDS["chain3"], params, seed_state(7, 0)).run(N)
    assert ref.episodes > 3 and np.abs(ref.learner.V).max() > 1.0
