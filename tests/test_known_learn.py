"""Known answers for ``dftseq.learn``'s Python layer: the one-trial :class:`Learner`, the
helpers of ``learn.trials``, :class:`TrialBatch`'s bookkeeping and ``tracking``'s sizes.

Every expected value is worked out by hand in the comments (small tables, α = 1 or 1/2,
λ = 0 or 1/2), or is the same quantity reached by another route (a straight run against a
split one), never an earlier output of the code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dftseq.learn import tracking, trials
from dftseq.learn.agent import Learner
from dftseq.learn.engine import TrialBatch, run_trials
from dftseq.learn.params import ACCUMULATING, QLAMBDA, SARSA, TLEARN, LearnerParams
from dftseq.worlds.abstract.examples import chain_world

F = 2  # the failure state of a two-behaviour learner (states 0, 1, F)


def _learner(seed: int = 0, sequence=None, **kw) -> Learner:
    return Learner(LearnerParams(**kw), 2, np.random.SeedSequence(seed), sequence)


def _shaped_learner() -> Learner:
    """SARSA, α = 1, λ = 0, γ = 1/2, Φ = 2·(position in [1, 0]): Φ(1) = 2, Φ(0) = 4, Φ(F) = 0.

    observe(F, 1 -> 1, r 0): pending (F, 1) with the shaped reward 0 + ½Φ(1) − Φ(F) = 1.
    observe(1, 0 -> 0, r 3, terminal): the pending update first, SARSA bootstraps on
    Q(1, 0) = 0: Q(F, 1) = 1; then the terminal one without bootstrap and Φ(next) = 0:
    shaped 3 − Φ(1) = 1, so Q(1, 0) = 1. Q = [[0, 0], [1, 0], [0, 1]].
    """
    lr = _learner(
        kind=SARSA,
        alpha=1.0,
        lam=0.0,
        gamma=0.5,
        potential=2.0,
        epsilon0=0.0,
        sequence=np.array([1, 0]),
    )
    lr.observe(F, 1, 1, 0.0, False)
    lr.observe(1, 0, 0, 3.0, True)
    return lr


# ---- Learner ---------------------------------------------------------------------------
def test_learner_shapes_and_read_only_views():
    t = _learner(kind=TLEARN, initial_value=0.25)
    assert (t.n_behaviours, t.n_states, t.n_columns) == (2, 3, 3)
    np.testing.assert_array_equal(t.values, np.full((3, 3), 0.25))
    np.testing.assert_array_equal(t.traces, np.zeros((3, 3)))
    with pytest.raises(ValueError):
        t.values[0, 0] = 1.0
    with pytest.raises(ValueError):
        t.traces[0, 0] = 1.0
    q = _learner(kind=SARSA)
    assert (q.n_states, q.n_columns) == (3, 2)
    assert q.values.shape == q.traces.shape == (3, 2)


def test_shaping_needs_the_sequence():
    with pytest.raises(ValueError, match=r"^potential-based shaping needs the sequence$"):
        _learner(potential=1.0)
    _learner(potential=0.0)  # off: no sequence needed


def test_shaped_rewards_reach_the_table():
    lr = _shaped_learner()
    np.testing.assert_array_equal(lr.values, [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])


def test_unshaped_learner_sees_the_reward_itself():
    """As :func:`_shaped_learner` without Φ: Q(F, 1) = 0 + ½·Q(1, 0) = 0, Q(1, 0) = 3."""
    lr = _learner(kind=SARSA, alpha=1.0, lam=0.0, gamma=0.5, sequence=np.array([1, 0]))
    lr.observe(F, 1, 1, 0.0, False)
    lr.observe(1, 0, 0, 3.0, True)
    np.testing.assert_array_equal(lr.values, [[0.0, 0.0], [3.0, 0.0], [0.0, 0.0]])


def test_states_and_behaviours_out_of_range_are_refused():
    lr = _learner()
    for bad in (-1, 3):
        with pytest.raises(ValueError, match=rf"^state {bad} out of range 0\.\.2$"):
            lr.select(bad)
        with pytest.raises(ValueError, match=rf"^state {bad} out of range 0\.\.2$"):
            lr.observe(bad, 0, 0, 0.0, False)
        with pytest.raises(ValueError, match=rf"^state {bad} out of range 0\.\.2$"):
            lr.observe(0, 0, bad, 0.0, False)
    for bad in (-1, 2):
        with pytest.raises(ValueError, match=rf"^behaviour {bad} out of range 0\.\.1$"):
            lr.observe(0, bad, 0, 0.0, False)
    assert lr.select(2) in (0, 1)  # the last state and behaviour are allowed
    lr.observe(2, 1, 1, 0.0, False)
    lr.observe(0, 0, 2, 0.0, False)


def test_observe_does_not_truncate_unless_told():
    """SARSA α = ½, γ = ½, λ = ½. observe(F, 0 -> 0, r 4): pending. observe(0, 1 -> 1, r 0):
    the pending update, δ = 4 + ½Q(0, 1) − Q(F, 0) = 4: Q(F, 0) = 2, then E(F, 0) = 1·γλ = ¼,
    unless the first transition was truncated (then E = 0 after its update)."""
    for truncated, trace in ((None, 0.25), (False, 0.25), (True, 0.0)):
        lr = _learner(kind=SARSA, alpha=0.5, gamma=0.5, lam=0.5)
        if truncated is None:
            lr.observe(F, 0, 0, 4.0, False)
        else:
            lr.observe(F, 0, 0, 4.0, False, truncated)
        lr.observe(0, 1, 1, 0.0, False)
        expected = np.zeros((3, 2))
        expected[F, 0] = trace
        np.testing.assert_array_equal(lr.traces, expected)
        assert lr.values[F, 0] == 2.0


def test_epsilon_decays_once_per_observation_to_its_floor():
    lr = _learner(epsilon0=0.8, decay=0.5, epsilon_min=0.3)
    assert lr.epsilon == 0.8
    lr.observe(F, 0, 0, 0.0, False)
    assert lr.epsilon == 0.4
    assert [lr.epsilon_in(s) for s in range(3)] == [0.4, 0.4, 0.4]
    lr.observe(0, 1, 1, 0.0, False)
    assert lr.epsilon == 0.3  # max(0.2, 0.3)
    assert isinstance(lr.epsilon, float) and isinstance(lr.epsilon_in(0), float)


def test_per_state_epsilon_decays_in_the_state_of_the_choice():
    lr = _learner(epsilon0=0.8, decay=0.5, per_state_epsilon=True)
    lr.observe(F, 0, 0, 0.0, False)
    assert [lr.epsilon_in(s) for s in range(3)] == [0.8, 0.8, 0.4]
    assert lr.epsilon == 0.4
    lr.observe(0, 1, 1, 0.0, False)
    lr.observe(1, 0, 0, 0.0, False)
    lr.observe(0, 1, 1, 0.0, False)
    assert [lr.epsilon_in(s) for s in range(3)] == [0.2, 0.4, 0.4]
    assert lr.epsilon == 0.2


def test_select_is_greedy_at_epsilon_zero_and_uniform_at_one():
    lr = _shaped_learner()  # Q(F) = [0, 1], Q(1) = [1, 0]
    assert [lr.select(F) for _ in range(20)] == [1] * 20
    assert [lr.select(1) for _ in range(20)] == [0] * 20
    assert isinstance(lr.select(F), int)
    explore = _learner(epsilon0=1.0, decay=1.0)
    picks = [explore.select(0) for _ in range(200)]
    assert set(picks) == {0, 1}
    assert 60 < picks.count(1) < 140


def test_fully_correct_against_the_hand_made_table():
    lr = _shaped_learner()  # Q(F) = [0, 1], Q(1) = [1, 0], Q(0) = [0, 0]
    assert lr.fully_correct(np.array([F, 1]), np.array([1, 0])) is True
    assert lr.fully_correct(np.array([F, 1]), np.array([1, 1])) is False
    assert lr.fully_correct(np.array([F, 0]), np.array([1, 0])) is False  # a tie in row 0


def test_state_dict_is_a_copy_and_restores_values_and_stream():
    a = _learner(seed=5, kind=SARSA, alpha=0.5, epsilon0=0.5, decay=0.9)
    for s, b, s2 in ((F, 0, 0), (0, 1, 1), (1, 0, F)):
        a.observe(s, b, s2, 1.0, False)
    d = a.state_dict()
    assert set(d) == {"values", "traces", "active", "ivars", "fvars", "rng"}
    before = np.array(a.values)
    d["values"][:] = 99.0
    d["rng"][:] = 1
    np.testing.assert_array_equal(a.values, before)
    d = a.state_dict()
    b = _learner(seed=6, kind=SARSA, alpha=0.5, epsilon0=0.5, decay=0.9)
    b.load_state_dict({k: v.tolist() for k, v in d.items()})  # plain lists are taken too
    np.testing.assert_array_equal(b.values, a.values)
    np.testing.assert_array_equal(b.traces, a.traces)
    assert b.epsilon == a.epsilon
    assert [b.select(0) for _ in range(40)] == [a.select(0) for _ in range(40)]


def test_state_dict_of_another_shape_is_refused():
    d = _learner(kind=SARSA).state_dict()  # 3 x 2 tables
    with pytest.raises(
        ValueError,
        match=r"^state_dict\['values'\] has shape \(6,\), "
        r"expected \(9,\)$",
    ):
        _learner(kind=TLEARN).load_state_dict(d)


# ---- learn.trials ----------------------------------------------------------------------
def test_value_tables_and_checkpoint_of_hand_made_learners():
    good = _shaped_learner()  # Q(F) = [0, 1]: behaviour 1 correct, margin 1
    bad = _learner(kind=SARSA, alpha=1.0, lam=0.0, epsilon0=0.6, decay=0.5)
    bad.observe(F, 0, 0, 2.0, True)  # Q(F, 0) = 2: behaviour 1 wrong by 2; ε = 0.3
    np.testing.assert_array_equal(
        trials.value_tables([good, bad]), np.stack([good.values, bad.values])
    )
    reward, episodes, time_steps = [1, 2], np.array([3, 4]), np.array([50, 60])
    cp = trials.checkpoint(
        [good, bad], np.int64(7), np.array([F]), np.array([1]), reward, episodes, time_steps
    )
    time_steps[:] = 0
    assert cp.transition == 7 and type(cp.transition) is int
    np.testing.assert_array_equal(cp.policy_correctness, [1.0, 0.0])
    np.testing.assert_array_equal(cp.margins, [[1.0], [-2.0]])
    np.testing.assert_array_equal(cp.cumulative_reward, [1.0, 2.0])
    assert cp.cumulative_reward.dtype == np.float64
    np.testing.assert_array_equal(cp.epsilon, [0.0, 0.3])
    np.testing.assert_array_equal(cp.episodes, [3, 4])
    np.testing.assert_array_equal(cp.time_steps, [50, 60])
    assert cp.time_steps.dtype == np.int64
    np.testing.assert_array_equal(cp.values, np.stack([good.values, bad.values]))


def test_learner_states_round_trip_per_trial():
    a = _learner(seed=1, kind=SARSA, alpha=1.0, lam=0.0)
    b = _learner(seed=2, kind=SARSA, alpha=1.0, lam=0.0)
    a.observe(F, 0, 0, 2.0, True)
    b.observe(F, 1, 1, 5.0, True)
    d = trials.learner_states([a, b])
    assert set(d) == {
        f"learner.{k}" for k in ("values", "traces", "active", "ivars", "fvars", "rng")
    }
    assert d["learner.values"].shape == (2, 6)
    d["other"] = np.zeros(3)  # keys without the prefix are not the learners'
    fresh = [_learner(seed=9, kind=SARSA), _learner(seed=9, kind=SARSA)]
    trials.load_learner_states(fresh, d)
    np.testing.assert_array_equal(fresh[0].values, [[0, 0], [0, 0], [2, 0]])
    np.testing.assert_array_equal(fresh[1].values, [[0, 0], [0, 0], [0, 5]])
    np.testing.assert_array_equal(fresh[0].state_dict()["rng"], a.state_dict()["rng"])
    np.testing.assert_array_equal(fresh[1].state_dict()["rng"], b.state_dict()["rng"])


def test_check_owner_messages():
    d = {"trial_ids": np.array([0, 1]), "root_seed": np.asarray(5)}
    trials.check_owner(d, np.array([0, 1]), 5)
    with pytest.raises(ValueError, match=r"^state_dict belongs to other trial ids$"):
        trials.check_owner(d, np.array([0, 2]), 5)
    with pytest.raises(ValueError, match=r"^state_dict belongs to another root seed$"):
        trials.check_owner(d, np.array([0, 1]), 6)


# ---- TrialBatch ------------------------------------------------------------------------
def test_trial_ids_must_be_a_non_empty_vector():
    w = chain_world(2)
    for bad in ([], [[0, 1]]):
        with pytest.raises(ValueError, match=r"^trial_ids must be a non-empty 1-D sequence$"):
            TrialBatch(w, LearnerParams(), 0, bad)


def test_a_fresh_batch_and_a_deterministic_loop():
    """A fresh batch at its initial values and ε0; then chain_world(2) without failures of
    the correct step, durations 3, greedy with ties to the first: from F behaviour 0
    succeeds (3 steps, reward 0), from 0 behaviour 0 fails by the timer (200 steps) back to
    F, and the zero table never changes: after 4 transitions 406 time steps, no episode, no
    discovery, never learned (a tie is not correct)."""
    w = chain_world(2, p_fail=0.0, duration=(3, 3), timeout=200)
    fresh = TrialBatch(w, LearnerParams(kind=SARSA, initial_value=0.5), 4, np.array([3, 8]))
    assert (fresh.n_trials, fresh.n_behaviours, fresh.n_states, fresh.n_columns) == (2, 2, 3, 2)
    np.testing.assert_array_equal(fresh.trial_ids, [3, 8])
    np.testing.assert_array_equal(fresh.snapshot().values, np.full((2, 3, 2), 0.5))
    np.testing.assert_array_equal(fresh.snapshot().epsilon, [0.999, 0.999])
    p = LearnerParams(kind=SARSA, epsilon0=0.0, ties=1)
    batch = TrialBatch(w, p, 4, np.array([3, 8]))
    snap = batch.snapshot()
    assert snap.transition == batch.transitions_done == 0
    np.testing.assert_array_equal(snap.epsilon, [0.0, 0.0])
    np.testing.assert_array_equal(snap.time_steps, [0, 0])
    s = batch.summary()
    for v in (
        s.discovery_transition,
        s.discovery_time_step,
        s.learned_transition,
        s.learned_time_step,
    ):
        np.testing.assert_array_equal(v, [-1, -1])
    batch.advance(4)
    snap = batch.snapshot()
    assert snap.transition == batch.transitions_done == 4
    np.testing.assert_array_equal(snap.time_steps, [406, 406])
    np.testing.assert_array_equal(snap.episodes, [0, 0])
    np.testing.assert_array_equal(snap.cumulative_reward, [0.0, 0.0])
    np.testing.assert_array_equal(batch.summary().discovery_transition, [-1, -1])


def test_advance_recording_refuses_negative_counts_and_records_nothing_at_zero():
    batch = TrialBatch(chain_world(2), LearnerParams(), 0, [0])
    for n, every in ((-1, 1), (1, -1)):
        with pytest.raises(ValueError, match=r"^n and every must be >= 0$"):
            batch.advance_recording(n, every)
    res = batch.advance_recording(10, 0)
    assert res.transitions.shape == (0,) and res.policy_correctness.shape == (1, 0)
    assert batch.transitions_done == 10
    res = batch.advance_recording(10, 4)  # checkpoints at 14 and 18 of this call's 10
    np.testing.assert_array_equal(res.transitions, [14, 18])


def test_checkpoint_every_must_be_positive():
    for every in (0, -5):
        with pytest.raises(ValueError, match=r"^checkpoint_every must be positive$"):
            run_trials(chain_world(2), LearnerParams(), 0, 1, 10, every)


def test_the_remainder_checkpoint_is_the_state_at_the_end():
    w, p = chain_world(3, p_fail=0.05), LearnerParams(kind=SARSA, alpha=0.3, decay=0.99)
    res = run_trials(w, p, 3, np.array([2, 5, 6]), 2500, 1000)
    np.testing.assert_array_equal(res.transitions, [1000, 2000, 2500])
    np.testing.assert_array_equal(res.trial_ids, [2, 5, 6])
    straight = TrialBatch(w, p, 3, [2, 5, 6])
    straight.advance(2500)
    snap, summ = straight.snapshot(), straight.summary()
    last = {
        "policy_correctness": snap.policy_correctness,
        "margins": snap.margins,
        "cumulative_reward": snap.cumulative_reward,
        "epsilon": snap.epsilon,
        "episodes": snap.episodes,
        "time_steps": snap.time_steps,
        "values": snap.values,
    }
    for name, value in last.items():
        np.testing.assert_array_equal(getattr(res, name)[:, -1], value, err_msg=name)
        assert getattr(res, name).shape[1] == 3, name
    assert snap.cumulative_reward.min() > 0 and snap.episodes.min() > 0
    for name in (
        "discovery_transition",
        "discovery_time_step",
        "learned_transition",
        "learned_time_step",
    ):
        np.testing.assert_array_equal(getattr(res, name), getattr(summ, name), err_msg=name)
    assert (summ.discovery_transition > 0).all()
    d = res.as_dict()
    np.testing.assert_array_equal(d["convergence_transition"], res.convergence_transition)
    assert set(d) == {*res.__dataclass_fields__, "convergence_transition"}


@pytest.mark.parametrize("missing", ["trk", "trkf"])
def test_a_state_without_one_tracker_array_has_them_rebuilt(missing):
    w, p = chain_world(3, p_fail=0.05), LearnerParams(kind=SARSA, alpha=0.3, decay=0.99)
    a = TrialBatch(w, p, 2, np.arange(3))
    a.advance(1500)
    state = a.state_dict()
    del state[missing]
    b = TrialBatch(w, p, 2, np.arange(3))
    b.load_state_dict(state)
    full = b.snapshot().policy_correctness == 1.0
    assert full.any()
    np.testing.assert_array_equal(b.summary().learned_transition, np.where(full, 1500, -1))


def test_events_of_nothing_logged_are_empty_typed_columns():
    batch = TrialBatch(chain_world(2), LearnerParams(), 0, [0, 1], log_events=True)
    ev = batch.events()
    assert list(ev) == [
        "trial",
        "transition",
        "time_step",
        "state",
        "behaviour",
        "next_state",
        "outcome",
        "reward",
    ]
    for k, v in ev.items():
        assert v.shape == (0,), k
        assert v.dtype == (np.float64 if k == "reward" else np.int64), k


def test_logged_events_of_the_deterministic_loop():
    """The loop of :func:`test_a_fresh_batch_and_a_deterministic_loop`, logged."""
    w = chain_world(2, p_fail=0.0, duration=(3, 3), timeout=200)
    p = LearnerParams(kind=SARSA, epsilon0=0.0, ties=1)
    batch = TrialBatch(w, p, 4, np.array([3, 8]), log_events=True)
    batch.advance(3)
    ev = batch.events()
    np.testing.assert_array_equal(ev["trial"], [3, 8, 3, 8, 3, 8])
    np.testing.assert_array_equal(ev["transition"], [1, 1, 2, 2, 3, 3])
    np.testing.assert_array_equal(ev["time_step"], [3, 3, 203, 203, 206, 206])
    np.testing.assert_array_equal(ev["state"], [2, 2, 0, 0, 2, 2])
    np.testing.assert_array_equal(ev["behaviour"], [0] * 6)
    np.testing.assert_array_equal(ev["next_state"], [0, 0, 2, 2, 0, 0])
    np.testing.assert_array_equal(ev["reward"], np.zeros(6))
    for k, v in ev.items():
        assert v.dtype == (np.float64 if k == "reward" else np.int64), k
    assert batch.events()["trial"].shape == (0,)  # drained


# ---- tracking's Python helpers ---------------------------------------------------------
def test_tracker_sizes_and_windows_by_hand():
    assert tracking.size(4) == tracking.N_HEAD + 4 == 9
    assert tracking.window(LearnerParams(lam=0.0)) == 2
    assert tracking.window(LearnerParams(gamma=0.0)) == 2
    assert tracking.window(LearnerParams(gamma=1.0, lam=1.0)) == 2**62
    assert tracking.window(LearnerParams(trace_cutoff=0.0)) == 2**62
    # replacing: (½)^n < 1e-3 from n = ceil(log(1e-3)/log(½)) = ceil(9.97) = 10; + 3
    assert tracking.window(LearnerParams(gamma=0.5, lam=1.0, trace_cutoff=1e-3)) == 13
    # accumulating: top 1/(1 − ½) = 2, ceil(log(5e-4)/log(½)) = ceil(10.97) = 11; + 3
    assert (
        tracking.window(LearnerParams(gamma=0.5, lam=1.0, trace_cutoff=1e-3, trace=ACCUMULATING))
        == 14
    )
    gl = 0.5 * 0.95
    assert tracking.window(LearnerParams()) == math.ceil(math.log(1e-12) / math.log(gl)) + 3
    np.testing.assert_array_equal(tracking.decision_index(5, np.array([4, 1])), [-1, 1, -1, -1, 0])


def test_new_trackers_of_hand_made_tables():
    """Two Q tables (2 behaviours, decision rows F and 1, correct 1 and 0): the first right
    everywhere (learned now, at transition 7 and time 70), the second wrong in row 1."""
    dec, corr = np.array([F, 1]), np.array([1, 0])
    good = np.array([0, 0, 1, 0, 0, 1], dtype=float)
    bad = np.array([0, 0, 0, 1, 0, 1], dtype=float)
    p = LearnerParams(kind=QLAMBDA, gamma=0.5, lam=1.0, trace_cutoff=1e-3)
    trk, trkf = tracking.new_trackers(
        np.stack([good, bad]), np.zeros((2, 3)), 2, 2, dec, corr, p, 7, np.array([70, 80])
    )
    assert trk.shape == (2, tracking.N_HEAD + 2) and trkf.shape == (2, 2)
    np.testing.assert_array_equal(trk[:, tracking.TK_WINDOW], [13, 13])
    np.testing.assert_array_equal(trk[:, tracking.TK_LAYOUT], [tracking.LAYOUT] * 2)
    np.testing.assert_array_equal(trk[:, tracking.N_HEAD :], [[7, 7], [7, 7]])
    np.testing.assert_array_equal(trk[:, tracking.TK_WITNESS], [-1, 1])
    np.testing.assert_array_equal(trk[:, tracking.TK_LEARNED_TR], [7, -1])
    np.testing.assert_array_equal(trk[:, tracking.TK_LEARNED_T], [70, -1])
    # thresholds at drift 0: (|m| − SLACK) / (2 + 1e-15) · (1 − 1e-12), |m| = 1 everywhere
    t = (1.0 - tracking.SLACK) / (2.0 + 1e-15) * (1.0 - 1e-12)
    np.testing.assert_allclose(trkf, np.full((2, 2), t), rtol=1e-15)
    trk0, _ = tracking.new_trackers(good[None], np.zeros((1, 3)), 2, 2, dec, corr, p)
    assert trk0[0, tracking.TK_LEARNED_TR] == 0 and trk0[0, tracking.TK_LEARNED_T] == 0


def test_the_learner_keeps_its_parameters_and_needs_no_sequence_without_shaping():
    """Q(1, 0) after a terminal reward 3 with α = 1: 3, with no potential and no sequence."""
    p = LearnerParams(kind=SARSA, alpha=1.0, lam=0.0)
    lr = Learner(p, 2, np.random.SeedSequence(0))
    assert lr.params == p
    lr.observe(1, 0, 0, 3.0, True)
    lr.observe(0, 1, 1, 5.0, True)
    np.testing.assert_array_equal(lr.values, [[0.0, 5.0], [3.0, 0.0], [0.0, 0.0]])


# ---- TrialBatch: resume states ---------------------------------------------------------
def _learned_state():
    """A state at transition 1500 in which some trials learned before 1500."""
    w, p = chain_world(3, p_fail=0.05), LearnerParams(kind=SARSA, alpha=0.3, decay=0.99)
    a = TrialBatch(w, p, 2, np.arange(3))
    a.advance(1500)
    learned = a.summary().learned_transition
    assert ((learned >= 0) & (learned < 1500)).any()  # so a rebuild ("since now") shows
    return w, p, a


def test_a_state_of_another_shape_is_refused_by_the_batch():
    w, p, a = _learned_state()
    state = a.state_dict()
    state["values"] = state["values"][:, :-1]
    with pytest.raises(
        ValueError,
        match=r"^state_dict\['values'\] has shape \(3, 11\), "
        r"expected \(3, 12\)$",
    ):
        TrialBatch(w, p, 2, np.arange(3)).load_state_dict(state)


def test_trackers_are_kept_only_when_shapes_and_layout_match():
    w, p, a = _learned_state()
    kept = TrialBatch(w, p, 2, np.arange(3))
    kept.load_state_dict(a.state_dict())
    np.testing.assert_array_equal(kept.summary().learned_transition, a.summary().learned_transition)
    np.testing.assert_array_equal(kept.summary().learned_time_step, a.summary().learned_time_step)
    state = a.state_dict()
    wide = state.copy()  # one column more, the layout column as now, trkf as now
    wide["trk"] = np.hstack([state["trk"], np.zeros((3, 1), dtype=np.int64)])
    old = state.copy()  # the right shapes, an earlier layout number
    old["trk"] = state["trk"].copy()
    old["trk"][:, tracking.TK_LAYOUT] = tracking.LAYOUT - 1
    narrow = state.copy()  # trkf of another length
    narrow["trkf"] = state["trkf"][:, :-1]
    for name, changed in (("wide", wide), ("old", old), ("narrow", narrow)):
        b = TrialBatch(w, p, 2, np.arange(3))
        b.load_state_dict(changed)
        full = b.snapshot().policy_correctness == 1.0
        assert full.any(), name
        np.testing.assert_array_equal(
            b.summary().learned_transition, np.where(full, 1500, -1), err_msg=name
        )
        np.testing.assert_array_equal(
            b.summary().learned_time_step, np.where(full, a.snapshot().time_steps, -1), err_msg=name
        )


# ---- the reference (the test oracle) at its boundaries ---------------------------------
def _two_step_world(fail_prob, reward=(2.0, 10.0)):
    """Behaviours a, b; sequence a, b; durations 5; timer 50; F = 2."""
    from dftseq.worlds.abstract.model import FAIL_TIMER, WorldModel

    return WorldModel(
        behaviours=("a", "b"),
        sequence=np.array([0, 1]),
        fail_prob=np.asarray(fail_prob),
        fail_kind=np.full((3, 2), FAIL_TIMER, dtype=np.int8),
        duration_lo=np.array([5, 5]),
        duration_hi=np.array([5, 5]),
        timeout=50,
        step_reward=np.asarray(reward, dtype=float),
    )


def test_reference_world_rewards_and_resets_the_hidden_progress():
    """Everything succeeds except a from a. F -a-> a pays item 1's reward 2; a -a-> F fails
    by the timer and resets the progress; so F -b-> b is no completion (progress 0, pays 0);
    after F -a-> a -b-> done (10, terminal), F -b-> is no completion again."""
    from dftseq.learn.reference import RefWorld
    from dftseq.learn.rng import seed_state
    from dftseq.worlds.abstract.dynamics import SUCCESS, TIMER

    env = RefWorld(_two_step_world([[1.0, 0.0], [0.0, 0.0], [0.0, 0.0]]))
    rng = seed_state(0, 0)
    assert env.attempt(0, rng) == (0, 2.0, 5, SUCCESS, False)
    assert (env.state, env.progress) == (0, 1)
    assert env.attempt(0, rng) == (2, 0.0, 50, TIMER, False)
    assert (env.state, env.progress) == (2, 0)
    assert env.attempt(1, rng) == (1, 0.0, 5, SUCCESS, False)
    env = RefWorld(_two_step_world(np.zeros((3, 2))))
    assert env.attempt(0, rng) == (0, 2.0, 5, SUCCESS, False)
    assert env.attempt(1, rng) == (1, 10.0, 5, SUCCESS, True)
    assert (env.state, env.progress) == (2, 0)
    assert env.attempt(1, rng) == (1, 0.0, 5, SUCCESS, False)


def test_reference_comparisons_are_strict_at_the_boundary():
    """A draw u fails when u < p and explores when u < ε (as the compiled rules): at u = p
    the attempt succeeds, at u = ε the choice is greedy (one draw only); a trace equal to
    the cutoff is kept (the compiled rules keep traces >= the cutoff)."""
    from dftseq.learn.reference import RefWorld, Traces, epsilon_greedy
    from dftseq.learn.rng import seed_state, uniform
    from dftseq.worlds.abstract.dynamics import SUCCESS

    rng = seed_state(3, 1)
    u = uniform(rng.copy())
    env = RefWorld(_two_step_world([[0.0, 0.0], [0.0, 0.0], [u, 0.0]]))
    assert env.attempt(0, rng.copy())[3] == SUCCESS
    after_one = rng.copy()
    uniform(after_one)
    state = rng.copy()
    assert epsilon_greedy(np.array([0.0, 1.0, 0.0]), u, 0, state) == 1
    np.testing.assert_array_equal(state, after_one)
    traces = Traces((2, 2), LearnerParams(alpha=0.5, gamma=0.5, lam=0.5, trace_cutoff=0.25))
    V = np.zeros((2, 2))
    traces.mark(0, 1)
    traces.apply(V, 2.0, then_clear=False)
    np.testing.assert_array_equal(V, [[0.0, 1.0], [0.0, 0.0]])
    np.testing.assert_array_equal(traces.E, [[0.0, 0.25], [0.0, 0.0]])


def test_reference_tmax_does_not_bootstrap_past_the_goal():
    """test_mutation_gaps.py's T-max case through the reference: T(1, 0) = ½(4 + ½·0) = 2,
    then at the goal T(0, 1) = ½(10 − 0) = 5 (not ½(10 + ½·2))."""
    from dftseq.learn.params import BOOTSTRAP_MAX
    from dftseq.learn.reference import RefLearner

    lr = RefLearner(
        LearnerParams(kind=TLEARN, bootstrap=BOOTSTRAP_MAX, alpha=0.5, gamma=0.5, lam=0.0), 2
    )
    lr.learn(1, 0, 0, 4.0, False, False)
    lr.learn(0, 1, 1, 10.0, True, False)
    np.testing.assert_array_equal(lr.V, [[0, 5, 0], [2, 0, 0], [0, 0, 0]])


def test_reference_trial_counts_every_episode_of_a_one_step_task():
    """chain_world(1) without failures: every transition completes the sequence."""
    from dftseq.learn.reference import RefTrial
    from dftseq.learn.rng import seed_state

    trial = RefTrial(chain_world(1, p_fail=0.0), LearnerParams(), seed_state(0, 0)).run(5)
    assert (trial.transitions, trial.episodes) == (5, 5)
    assert trial.discovery_transition == 1
    assert trial.discovery_time_step == trial.events[0][1]
    assert 20 <= trial.discovery_time_step <= 120
    assert trial.reward == 5 * 100.0


def test_resume_state_layout_by_hand():
    """chain_world(2), SARSA: S = 3, K = 2, so tables of 6; D = 2 decision rows."""
    from dftseq.learn import batch as kernel
    from dftseq.learn import rules

    batch = TrialBatch(chain_world(2), LearnerParams(kind=SARSA), 1, [0, 4, 5])
    batch.advance(0)  # nothing to do, allowed
    assert batch.transitions_done == 0
    batch.advance(30)
    d = batch.state_dict()
    layout = {
        "rng": ((3, 4), np.uint64),
        "values": ((3, 6), np.float64),
        "traces": ((3, 6), np.float64),
        "active": ((3, 6), np.uint64),
        "ivars": ((3, rules.N_IVARS), np.int64),
        "fvars": ((3, rules.N_FVARS), np.float64),
        "wvars": ((3, kernel.N_WVARS), np.int64),
        "creward": ((3,), np.float64),
        "trk": ((3, tracking.N_HEAD + 2), np.int64),
        "trkf": ((3, 2), np.float64),
        "trial_ids": ((3,), np.int64),
        "root_seed": ((), np.int64),
    }
    assert set(d) == set(layout)
    for key, (shape, dtype) in layout.items():
        assert d[key].shape == shape, key
        assert d[key].dtype == dtype, key
    assert int(d["root_seed"]) == 1
    np.testing.assert_array_equal(d["trial_ids"], [0, 4, 5])


def test_a_batch_logs_events_only_when_asked_and_keeps_integer_ids_and_counts():
    w = chain_world(2)
    quiet = TrialBatch(w, LearnerParams(), 0, np.array([0, 4], dtype=np.int32))
    quiet.advance(5)
    assert quiet.events()["trial"].shape == (0,)
    assert quiet.trial_ids.dtype == np.int64
    assert quiet.state_dict()["trial_ids"].dtype == np.int64
    res = run_trials(w, LearnerParams(), 0, 2, 20, 10)
    assert res.episodes.dtype == np.int64 and res.time_steps.dtype == np.int64
    assert res.policy_correctness.dtype == np.float64


def test_logged_chunks_with_a_checkpoint_after_every_transition_and_none():
    """Logged runs go in chunks of 4096 transitions: every checkpoint of a 4100-transition
    run recorded every transition lands in its own column, as without the log; and a logged
    run of 4100 transitions without checkpoints records none and logs every transition."""
    w, p = chain_world(2), LearnerParams(kind=SARSA)
    plain = TrialBatch(w, p, 4, [0, 1]).advance_recording(4100, 1)
    logged = TrialBatch(w, p, 4, [0, 1], log_events=True).advance_recording(4100, 1)
    np.testing.assert_array_equal(plain.transitions, np.arange(1, 4101))
    for name in (
        "policy_correctness",
        "margins",
        "cumulative_reward",
        "epsilon",
        "episodes",
        "time_steps",
        "values",
    ):
        np.testing.assert_array_equal(getattr(logged, name), getattr(plain, name), err_msg=name)
    assert plain.time_steps[:, -1].min() > plain.time_steps[:, 0].max()  # columns filled
    batch = TrialBatch(w, p, 4, [0, 1], log_events=True)
    res = batch.advance_recording(4100, 0)
    assert res.transitions.shape == (0,) and res.values.shape[1] == 0
    ev = batch.events()
    np.testing.assert_array_equal(ev["transition"], np.repeat(np.arange(1, 4101), 2))


def test_trials_helpers_for_a_single_learner():
    lr = _shaped_learner()
    cp = trials.checkpoint(
        [lr], 3, np.array([F]), np.array([1]), [2.5], [1], np.array([40], dtype=np.int32)
    )
    np.testing.assert_array_equal(cp.policy_correctness, [1.0])
    np.testing.assert_array_equal(cp.margins, [[1.0]])
    assert cp.time_steps.dtype == np.int64
    d = trials.learner_states([lr])
    assert d["learner.values"].shape == (1, 6)


def test_window_of_accumulating_traces_that_never_decay_and_the_longest_wrong_witness():
    """γλ = 1 accumulating: traces never fall below the cutoff (no 1/(1 − γλ) to take).
    Two wrong rows, margins −1 (row F, d = 0) and −3 (row 1, d = 1), both just credited:
    the witness is the row whose sign lasts longest, the larger |margin|: d = 1."""
    p = LearnerParams(gamma=1.0, lam=1.0, trace=ACCUMULATING)
    assert tracking.window(p) == 2**62
    dec, corr = np.array([F, 1]), np.array([1, 0])
    values = np.array([0, 0, 0, 3, 1, 0], dtype=float)  # Q(1) = [0, 3], Q(F) = [1, 0]
    q = LearnerParams(kind=QLAMBDA, gamma=0.5, lam=1.0, trace_cutoff=1e-3)
    trk, _ = tracking.new_trackers(values[None], np.zeros((1, 3)), 2, 2, dec, corr, q, 5)
    assert trk[0, tracking.TK_WITNESS] == 1
    assert trk[0, tracking.TK_LEARNED_TR] == -1
