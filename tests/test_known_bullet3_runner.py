"""Known answers for the physics Runner (``dftseq.bullet.runner``) over a scripted stub world:
seeds, counters, rewards, discovery and learned transitions, resets, timeline, events, the
node-activation sampler's window, value loading and the resume state - no physics."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from dftseq.bullet import runner as rn
from dftseq.bullet.attempt import Attempt
from dftseq.bullet.runner import BulletRunner, load_values, trial_seeds, trial_values
from dftseq.bullet.task import Task
from dftseq.errors import UserError
from dftseq.spec.model import TaskSpec

SEQ = ["visual_search", "approach_target", "orient_arm"]
B = len(SEQ)  # the failure (start) state
TICKS = 5  # ticks per stub attempt
NODES = ["visual_search.intention", "visual_search.cos", "reach.cod"]


def _spec(**kw) -> TaskSpec:
    base = {"name": "t", "world": "bullet", "behaviours": SEQ, "sequence": SEQ,
            "run": {"trials": 2, "transitions": 10, "seed": 3}}
    base.update(kw)
    return TaskSpec(**base)


class StubWorld:
    """Attempts come from ``script`` (an Attempt per call); each lasts TICKS ticks, calling
    the observers at every tick; node activations are the tick number."""

    made: list[StubWorld] = []
    script: list[Attempt] = []

    def __init__(self, spec, ws, ns) -> None:
        self.seeds = (ws, ns)
        self.task = Task(spec)
        self.ticks = 0
        self.observers: list = []
        self.resets = 0
        self.closed = False
        self.queue = list(StubWorld.script)
        self.arch = SimpleNamespace(node_names=NODES,
                                    node_activations=lambda: np.full(3, float(self.ticks)))
        StubWorld.made.append(self)

    def attempt(self, b: int) -> Attempt:
        for _ in range(TICKS):
            self.ticks += 1
            for obs in list(self.observers):
                obs(self)
        a = self.queue.pop(0)
        a.behaviour = b
        return a

    def reset(self) -> None:
        self.resets += 1

    def close(self) -> None:
        self.closed = True


class Forced:
    """The learner's choices from a list; every update still goes to the real Learner."""

    def __init__(self, learner, choices):
        self.learner, self.choices = learner, list(choices)

    def __getattr__(self, name):
        return getattr(self.learner, name)

    def select(self, state):
        return self.choices.pop(0)


@pytest.fixture
def stub(monkeypatch):
    StubWorld.made = []
    StubWorld.script = []
    monkeypatch.setattr(rn, "BulletWorld", StubWorld)
    return StubWorld


def ok(deposited=False):
    return Attempt(0, True, False, TICKS, deposited)


def timer():
    return Attempt(0, False, False, TICKS, cause="timer")


def pre():
    return Attempt(0, False, True, TICKS, cause="precondition")


def _runner(stub, script, choices, trials=(0,), **kw) -> BulletRunner:
    stub.script = script
    r = BulletRunner(_spec(**kw), np.array(trials))
    for t in range(len(trials)):
        r.learners[t] = Forced(r.learners[t], choices)
    return r


# ----------------------------------------------------------------------------- seeds
def test_trial_seeds_are_learner_world_and_noise_streams():
    ls, ws, ns = trial_seeds(7, 4)
    assert (ls.entropy, ws.entropy, ns.entropy) == (7, 7, 7)
    assert (ls.spawn_key, ws.spawn_key, ns.spawn_key) == ((4,), (4, 1), (4, 2))


def test_counter_columns():
    assert (rn.C_STATE, rn.C_PROGRESS, rn.C_TRANSITIONS, rn.C_TICKS, rn.C_EPISODES) == (
        0, 1, 2, 3, 4)
    assert (rn.C_DISC_TR, rn.C_DISC_T, rn.C_LEARN_TR, rn.C_LEARN_T, rn.N_COUNTERS) == (
        5, 6, 7, 8, 9)


def test_a_new_runner_starts_every_trial_in_the_failure_state(stub):
    r = BulletRunner(_spec(), np.array([2, 5]))
    assert r.n_trials == 2 and r.root_seed == 3 and r.n_behaviours == 3
    assert r.trial_ids.dtype == np.int64 and r.trial_ids.tolist() == [2, 5]
    assert r.counters.dtype == np.int64
    assert r.counters.tolist() == [[3, 0, 0, 0, 0, -1, -1, -1, -1]] * 2
    assert r.creward.tolist() == [0.0, 0.0] and r.transitions_done == 0
    ws, ns = stub.made[1].seeds
    assert (ws.entropy, ws.spawn_key, ns.spawn_key) == (3, (5, 1), (5, 2))
    assert r._dec.tolist() == [3, 0, 1] and r._corr.tolist() == [0, 1, 2]
    assert r.log_events is False and r._log_trials == {0}
    assert r.drain_events() is None and r.drain_field_log() is None
    r.close()
    assert all(w.closed for w in stub.made)


def test_no_trials_no_transitions(stub):
    r = BulletRunner(_spec(), np.array([], dtype=np.int64))
    assert r.n_trials == 0 and r.transitions_done == 0
    r.advance(3)


def test_advance_refuses_a_negative_count(stub):
    r = _runner(stub, [], [])
    with pytest.raises(ValueError, match="^n must be >= 0$"):
        r.advance(-1)
    r.advance(0)
    assert r.transitions_done == 0


# ----------------------------------------------------------------------------- transitions
def test_the_correct_sequence_with_a_deposit_is_one_rewarded_episode(stub):
    r = _runner(stub, [ok(), ok(), ok(deposited=True)], [0, 1, 2])
    r.advance(3)
    w = stub.made[0]
    c = r.counters[0]
    assert r.transitions_done == 3 and c[rn.C_TICKS] == 15 and c[rn.C_EPISODES] == 1
    assert (c[rn.C_DISC_TR], c[rn.C_DISC_T]) == (3, 15)
    assert c[rn.C_STATE] == B and c[rn.C_PROGRESS] == 0
    assert r.creward[0] == 0.0 + 1.0 + 100.0  # shaping 1 from the second item, final 100
    assert w.resets == 1  # the scene after the deposit only
    assert r._timeline == [(0, 1, 3, 0, 0, 5, 0), (0, 2, 0, 1, 5, 10, 0),
                           (0, 3, 1, 2, 10, 15, 0)]


def test_progress_and_state_follow_the_sequence(stub):
    r = _runner(stub, [ok(), ok()], [0, 1])
    r.advance(1)
    assert r.counters[0, rn.C_STATE] == 0 and r.counters[0, rn.C_PROGRESS] == 1
    r.advance(1)
    assert r.counters[0, rn.C_STATE] == 1 and r.counters[0, rn.C_PROGRESS] == 2
    assert r.creward[0] == 1.0 and r.counters[0, rn.C_EPISODES] == 0
    assert r.counters[0, rn.C_DISC_TR] == -1 and r.counters[0, rn.C_DISC_T] == -1


def test_failures_go_to_the_failure_state_and_put_back_bullet_reset(stub):
    r = _runner(stub, [ok(), timer(), pre()], [0, 1, 1])
    r.advance(3)
    w = stub.made[0]
    assert r.counters[0, rn.C_STATE] == B and r.counters[0, rn.C_PROGRESS] == 0
    assert w.resets == 2 and r.creward[0] == 0.0
    assert [row[6] for row in r._timeline] == [0, 1, 2]  # success, timer, precondition
    assert [row[2] for row in r._timeline] == [3, 0, 3]
    r = _runner(stub, [timer()], [0], bullet={"reset": "none"})
    r.advance(1)
    assert stub.made[-1].resets == 0 and r.counters[0, rn.C_STATE] == B


def test_the_first_discovery_is_kept(stub):
    r = _runner(stub, [ok(), ok(), ok(deposited=True)] * 2, [0, 1, 2] * 2)
    r.advance(6)
    c = r.counters[0]
    assert c[rn.C_EPISODES] == 2 and (c[rn.C_DISC_TR], c[rn.C_DISC_T]) == (3, 15)
    assert c[rn.C_TICKS] == 30 and r.creward[0] == 202.0


def test_every_trial_advances_in_turn(stub):
    r = _runner(stub, [ok(), timer()], [0, 2], trials=(4, 9))
    r.advance(2)
    assert [row[:2] for row in r._timeline] == [(4, 1), (4, 2), (9, 1), (9, 2)]
    assert r.counters[:, rn.C_TRANSITIONS].tolist() == [2, 2]


def test_events_of_every_transition(stub):
    r = _runner(stub, [ok(), timer()], [0, 2], log={"events": True})
    assert r.log_events is True
    r.advance(2)
    ev = r.drain_events()
    assert list(ev) == ["trial", "transition", "time_step", "state", "behaviour",
                        "next_state", "outcome", "reward"]
    assert {k: v.tolist() for k, v in ev.items()} == {
        "trial": [0, 0], "transition": [1, 2], "time_step": [5, 10], "state": [3, 0],
        "behaviour": [0, 2], "next_state": [0, 3], "outcome": [0, 1], "reward": [0.0, 0.0]}
    assert r.drain_events() is None


# ----------------------------------------------------------------------------- field log
def test_node_activations_of_the_logged_window(stub):
    # transitions 10, window 2: transitions 1-2 and 9-10 are sampled, every 2nd tick
    neural = {"log": {"trials": [0], "window": 2, "decimation": 2}}
    r = _runner(stub, [timer()] * 10, [0] * 10, neural=neural)
    r.advance(10)
    log = r.drain_field_log()
    ticks = [2, 4, 6, 8, 10, 42, 44, 46, 48, 50]
    assert log.time.tolist() == ticks and log.time.dtype == np.int64
    assert log.trial.tolist() == [0] * 10
    assert list(log.nodes) == NODES and log.nodes["reach.cod"].tolist() == ticks
    assert log.timeline["transition"].tolist() == list(range(1, 11))
    assert log.timeline["end"].tolist() == list(range(5, 55, 5))
    assert list(log.timeline) == ["trial", "transition", "state", "behaviour", "start", "end",
                                  "outcome"]
    assert log.behaviours == tuple(SEQ) and log.states == (*SEQ, "failure")
    assert log.decimation == 2
    assert stub.made[0].observers == []  # the sampler is detached after every attempt
    assert r.drain_field_log() is None


def test_unlogged_trials_give_a_timeline_without_samples(stub):
    r = _runner(stub, [timer()], [0], trials=(1,))
    r.advance(1)
    log = r.drain_field_log()
    assert log.time.size == 0 and log.nodes["visual_search.cos"].shape == (0,)
    assert log.timeline["trial"].tolist() == [1]


def test_the_sampler_is_detached_when_an_attempt_raises(stub):
    r = _runner(stub, [], [0])
    with pytest.raises(IndexError):
        r.advance(1)
    assert stub.made[0].observers == []


def test_sampler_window_edges(stub):
    neural = {"log": {"trials": [0], "window": 3}}
    r = _runner(stub, [], [], neural=neural)  # transitions 10: 1-3 and 8-10
    assert [r._sampler(0, k) is not None for k in range(1, 11)] == [
        True, True, True, False, False, False, False, True, True, True]
    r = _runner(stub, [], [], neural={"log": {"trials": [0], "window": 0}})
    assert all(r._sampler(0, k) is None for k in range(1, 11))


# ----------------------------------------------------------------------------- values
def _correct_values(k: int) -> np.ndarray:
    v = np.zeros((B + 1, k))
    v[B, 0] = v[0, 1] = v[1, 2] = 1.0  # failure -> search, its CoS -> approach, -> orient
    return v


def test_correct_initial_values_are_learned_from_the_start(stub):
    stub.script = []
    r = BulletRunner(_spec(), np.array([0]), init_values=_correct_values(B + 1))
    assert r.counters[0, rn.C_LEARN_TR] == 0 and r.counters[0, rn.C_LEARN_T] == 0
    assert r.summary().learned_transition.tolist() == [0]


def test_the_learned_transition_is_reset_when_the_policy_breaks(stub):
    r = BulletRunner(_spec(), np.array([0]))
    assert r.counters[0, rn.C_LEARN_TR] == -1
    r.set_values(_correct_values(B + 1))
    r.counters[0, rn.C_TRANSITIONS], r.counters[0, rn.C_TICKS] = 7, 70
    r._track(0)
    assert (r.counters[0, rn.C_LEARN_TR], r.counters[0, rn.C_LEARN_T]) == (7, 70)
    r.counters[0, rn.C_TRANSITIONS] = 8
    r._track(0)  # still correct: the first transition stays
    assert r.counters[0, rn.C_LEARN_TR] == 7
    r.set_values(np.zeros((B + 1, B + 1)))
    r._track(0)
    assert (r.counters[0, rn.C_LEARN_TR], r.counters[0, rn.C_LEARN_T]) == (-1, -1)


def test_set_values_checks_the_shape_and_cycles_trials(stub):
    r = BulletRunner(_spec(), np.array([0, 1, 2]))
    with pytest.raises(UserError) as e:
        r.set_values(np.zeros((2, 2)))
    assert str(e.value).startswith("initial values have shape (2, 2), this task needs (4, 4)")
    assert e.value.hint == "use values of a run with the same behaviours and learner kind"
    v = np.stack([np.full((4, 4), 1.0), np.full((4, 4), 2.0)])
    r.set_values(v)
    assert [float(lr.values[0, 0]) for lr in r.learners] == [1.0, 2.0, 1.0]
    r.set_values(np.full((4, 4), 3))
    assert [float(lr.values[3, 3]) for lr in r.learners] == [3.0, 3.0, 3.0]


def test_init_values_from_the_spec(stub, tmp_path):
    path = tmp_path / "v.npy"
    np.save(path, np.full((4, 4), 4.0))
    r = BulletRunner(_spec(bullet={"init_values": str(path)}), np.array([0]))
    assert float(r.learners[0].values[2, 1]) == 4.0
    given = BulletRunner(_spec(bullet={"init_values": str(path)}), np.array([0]),
                         init_values=np.full((4, 4), 5.0))
    assert float(given.learners[0].values[2, 1]) == 5.0


def test_load_values_and_trial_values(tmp_path):
    with pytest.raises(UserError, match=r"^no values file .*nothing\.npy$"):
        load_values(tmp_path / "nothing.npy")
    np.save(tmp_path / "v.npy", np.arange(6.0).reshape(2, 3))
    assert load_values(str(tmp_path / "v.npy")).tolist() == [[0, 1, 2], [3, 4, 5]]
    two = np.arange(8.0).reshape(2, 2, 2)
    assert trial_values(two, 1, "src").tolist() == [[4, 5], [6, 7]]
    one = np.arange(4.0).reshape(2, 2)
    assert trial_values(one, 0, "src") is one
    with pytest.raises(UserError) as e:
        trial_values(one, 1, "src")
    assert str(e.value).startswith("--trial 1: src has 1 trial") and e.value.hint == \
        "give --trial 0"
    with pytest.raises(UserError) as e:
        trial_values(two, 2, "run")
    assert str(e.value).startswith("--trial 2: run has 2 trials")
    assert e.value.hint == "give a trial from 0 to 1"
    with pytest.raises(UserError):
        trial_values(two, -1, "run")


# ----------------------------------------------------------------------------- protocol
def test_snapshot_summary_and_value_tables(stub):
    r = _runner(stub, [ok(), ok(), ok(deposited=True)], [0, 1, 2])
    r.advance(3)
    cp = r.snapshot()
    assert cp.transition == 3 and cp.episodes.tolist() == [1] and cp.time_steps.tolist() == [15]
    assert cp.cumulative_reward.tolist() == [101.0] and cp.values.shape == (1, 4, 4)
    assert np.array_equal(r.value_tables(), cp.values)
    s = r.summary()
    assert s.discovery_transition.tolist() == [3] and s.discovery_time_step.tolist() == [15]
    s.discovery_transition[0] = 99  # a copy
    assert r.counters[0, rn.C_DISC_TR] == 3


def test_state_dict_and_resume_restart_from_a_reset_scene(stub):
    r = _runner(stub, [ok(), ok()], [0, 1])
    r.advance(2)
    d = r.state_dict()
    assert d["trial_ids"].tolist() == [0] and d["root_seed"].dtype == np.int64
    assert int(d["root_seed"]) == 3 and d["counters"].tolist() == r.counters.tolist()
    assert d["creward"].tolist() == [1.0]
    d["counters"] = d["counters"].copy()
    fresh = BulletRunner(_spec(), np.array([0]))
    w = stub.made[-1]
    fresh.load_state_dict(d)
    assert w.resets == 1 and w.ticks == 10
    assert fresh.counters[0, rn.C_STATE] == B and fresh.counters[0, rn.C_PROGRESS] == 0
    assert fresh.counters[0, rn.C_TRANSITIONS] == 2 and fresh.creward.tolist() == [1.0]
    assert np.array_equal(fresh.value_tables(), r.value_tables())
    other = BulletRunner(_spec(run={"trials": 1, "transitions": 10, "seed": 4}), np.array([0]))
    with pytest.raises(ValueError, match="another root seed"):
        other.load_state_dict(d)


def test_make_bullet_runner(stub):
    r = rn.make_bullet_runner(_spec(), np.array([1]), init_values=np.full((4, 4), 2.0))
    assert isinstance(r, BulletRunner) and r.trial_ids.tolist() == [1]
    assert float(r.learners[0].values[0, 0]) == 2.0


def test_load_values_of_a_run_directory(tmp_path, monkeypatch):
    from dftseq.record import reader

    runs = {"with": np.full((1, 4, 4), 2.0), "without": None}
    monkeypatch.setattr(reader, "read_run", lambda p: SimpleNamespace(
        final_values=lambda: runs[p.name]))
    got = load_values(tmp_path / "with")
    assert isinstance(got, np.ndarray) and got.tolist() == runs["with"].tolist()
    with pytest.raises(UserError) as e:
        load_values(tmp_path / "without")
    assert str(e.value).startswith(f"run {tmp_path / 'without'} has no value tables")
    assert e.value.hint == "train with log.values: true"
