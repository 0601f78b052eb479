"""The lock-step kernel: a block of trials stepping together gives each trial its own bits."""

import numba
import numpy as np
import pytest

from dftseq import build
from dftseq.behavior.batched import BatchedNeuralRunner
from dftseq.behavior.neural_agent import C_TICKS, C_TRANSITIONS, NeuralRunner
from dftseq.spec import load_task

NO_LOG = "neural.log.trials=[]"  # every trial on the lock-step path
HIGH_FAILURE = ("tasks/pick_place_high_failure.yaml", ["neural.noise=0.3", NO_LOG])


@pytest.fixture(autouse=True)
def _always_lock_step(monkeypatch):
    """These tests are about the lock-step kernel, whatever the block size."""
    monkeypatch.setattr(BatchedNeuralRunner, "lockstep_min_trials", 1)


def _runners(task, overrides, trials, make=(NeuralRunner, BatchedNeuralRunner)):
    spec = load_task(task, overrides=["agent=neural", *overrides]).spec
    world, params = build.world_model(spec), build.learner_params(spec)
    return [m(world, params, 5, list(trials), spec.neural, 200) for m in make]


def _state(runner, t):
    d = runner.state_dict()
    return {k: v[t] for k, v in d.items() if k not in ("trial_ids", "root_seed")}


def _assert_rows_equal(a, ta, b, tb):
    sa, sb = _state(a, ta), _state(b, tb)
    for k in sa:
        np.testing.assert_array_equal(sa[k], sb[k], err_msg=k)


def test_a_block_with_very_different_attempt_ends_equals_the_reference():
    ref, fast = _runners(*HIGH_FAILURE, trials=range(10))
    for n in (13, 1, 46):
        ref.advance(n)
        fast.advance(n)
    for t in range(10):
        _assert_rows_equal(ref, t, fast, t)
    ticks = fast.counters[:, C_TICKS]
    assert ticks.max() - ticks.min() > 500  # the trials' attempts ended far apart


def test_one_trial_alone_equals_the_same_trial_among_many():
    (alone,) = _runners(*HIGH_FAILURE, trials=[7], make=(BatchedNeuralRunner,))
    (many,) = _runners(*HIGH_FAILURE, trials=range(20), make=(BatchedNeuralRunner,))
    alone.advance(40)
    many.advance(40)
    _assert_rows_equal(alone, 0, many, 7)


def test_rows_outside_the_call_and_finished_trials_do_not_move():
    (fast,) = _runners(*HIGH_FAILURE, trials=range(6), make=(BatchedNeuralRunner,))
    fast.advance(5)
    before = _state(fast, 3)
    fast._run_lockstep(np.array([0, 1, 2, 4, 5], dtype=np.int64), 20)  # row 3 left out
    after = _state(fast, 3)
    for k in before:
        np.testing.assert_array_equal(before[k], after[k], err_msg=k)
    assert fast.counters[[0, 1, 2, 4, 5], C_TRANSITIONS].tolist() == [25] * 5


@pytest.mark.parametrize("threads", [1, 2])
def test_the_split_into_shares_does_not_change_the_data(threads):
    ref, fast = _runners(*HIGH_FAILURE, trials=range(5))
    old = numba.get_num_threads()
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    try:
        fast.advance(30)
    finally:
        numba.set_num_threads(old)
    ref.advance(30)
    for t in range(5):
        _assert_rows_equal(ref, t, fast, t)


def test_competitive_selection_runs_in_lock_step():
    ref, fast = _runners("tasks/pick_place_neural.yaml",
                         ["neural.selection=competitive", NO_LOG], trials=range(4))
    ref.advance(30)
    fast.advance(30)
    for t in range(4):
        _assert_rows_equal(ref, t, fast, t)


def test_small_shares_take_the_per_trial_kernel_and_large_ones_the_lock_step(monkeypatch):
    from dftseq.behavior import batched

    monkeypatch.setattr(BatchedNeuralRunner, "lockstep_min_trials", 8)
    calls = []
    real = batched.advance_lockstep
    monkeypatch.setattr(batched, "advance_lockstep",
                        lambda shares, rows, *a: calls.append(rows.size) or real(shares,
                                                                                 rows, *a))
    threads = numba.get_num_threads()
    (small,) = _runners(*HIGH_FAILURE, trials=range(8 * threads - 1),
                        make=(BatchedNeuralRunner,))
    small.advance(3)
    assert calls == []
    (large,) = _runners(*HIGH_FAILURE, trials=range(8 * threads), make=(BatchedNeuralRunner,))
    large.advance(3)
    assert calls == [8 * threads]
