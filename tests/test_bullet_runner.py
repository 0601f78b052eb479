"""Failures in physics (unmet precondition, timer CoD) reset the scene; the Runner protocol."""

from __future__ import annotations

import numpy as np
import pytest

from dftseq.bullet.runner import BulletRunner
from dftseq.bullet.task import Task as EpisodeLogic
from dftseq.bullet.world import KNOWN, Attempt
from dftseq.spec.model import TaskSpec

SEQ = list(KNOWN)
F = len(SEQ)


def spec(**kw) -> TaskSpec:
    base = dict(name="t", world="bullet", behaviours=SEQ, sequence=SEQ,
                run={"trials": 1, "transitions": 10, "seed": 3})
    base.update(kw)
    return TaskSpec(**base)


class Forced:
    """Stands in for the learner's choice only (the update still goes to the real Learner)."""

    def __init__(self, learner, choices):
        self.learner, self.choices = learner, list(choices)

    def __getattr__(self, name):
        return getattr(self.learner, name)

    def select(self, state):
        return self.choices.pop(0)


def displace(runner: BulletRunner) -> None:
    """Move robot and target away from the reset layout, so a reset is visible."""
    w = runner.worlds[0]
    w.bot.reset((1.5, -0.5, 2.0), np.zeros(4))
    w.sim.set_base_pose(w.scene.target, (2.0, 2.0, 0.02))
    w.sim.step(2)


def assert_reset(runner: BulletRunner) -> None:
    w = runner.worlds[0]
    lay = w.scene.layout
    assert np.allclose(w.bot.pose()[:2], lay.robot[:2], atol=1e-3)
    tgt = w.scene.target_position()
    assert np.allclose(tgt[:2], lay.blocks[w.scene.target_index], atol=2e-3)
    assert not w.arch.found


@pytest.fixture
def runner():
    r = BulletRunner(spec(), np.array([0]))
    yield r
    r.close()


def test_precondition_failure_reaches_failure_state_and_resets(runner):
    runner.learners[0] = Forced(runner.learners[0], [SEQ.index("approach_target")])
    displace(runner)
    runner.advance(1)
    row = runner._timeline[-1]
    assert row[-1] == 2  # precondition outcome
    assert row[5] - row[4] < 20  # at once, not after the timer
    assert runner.counters[0, 0] == F
    assert_reset(runner)


def test_timer_cod_reaches_failure_state_and_resets(runner):
    runner.learners[0] = Forced(runner.learners[0], [SEQ.index("visual_search")])
    w = runner.worlds[0]
    w.sim.set_base_pose(w.scene.target, (40.0, 40.0, 0.02))  # nowhere to be seen
    runner.advance(1)
    row = runner._timeline[-1]
    assert row[-1] == 1  # timer outcome (the abstract code of every non-precondition failure)
    # issue 19 item 2: the search's sensory CoD after a full turn without the target, which
    # takes at least FULL_TURN / omega_max
    from dftseq.bullet.behaviours import FULL_TURN
    assert row[5] - row[4] >= FULL_TURN / (w.cfg.motion.omega_max * w.tick_dt)
    assert runner.counters[0, 0] == F
    assert_reset(runner)


def test_gripper_shut_on_nothing_is_a_sensory_cod_before_the_timer(runner):
    runner.learners[0] = Forced(runner.learners[0], [SEQ.index("close_gripper")])
    runner.advance(1)  # nothing between the fingers: they close fully, no force
    row = runner._timeline[-1]
    assert row[-1] == 1  # a CoD (not a precondition)
    assert row[5] - row[4] < runner.spec.failure.timeout / 2
    assert runner.counters[0, 0] == F
    assert_reset(runner)


def test_episode_logic_rewards_and_deposit():
    s = spec()
    logic = EpisodeLogic(s)
    ok = Attempt(0, True, False, 10)
    assert logic.outcome(0, ok, 0) == (0, 1, 0.0, False)  # first step: no shaping reward
    assert logic.outcome(1, Attempt(1, True, False, 10), 1) == (1, 2, 1.0, False)
    assert logic.outcome(3, Attempt(3, False, False, 200), 3) == (F, 0, 0.0, False)
    done = Attempt(6, True, False, 10, deposited=True)
    assert logic.outcome(6, done, 6) == (6, 0, 100.0, True)
    not_in = Attempt(6, True, False, 10, deposited=False)
    assert logic.outcome(6, not_in, 6) == (6, 0, 0.0, False)  # no object, no final reward
    assert logic.outcome(6, done, 2) == (6, 0, 0.0, True)  # deposit after a detour
    anyway = EpisodeLogic(spec(bullet={"reward_requires_sequence": False}))
    assert anyway.outcome(6, done, 2) == (6, 0, 100.0, True)


def test_protocol_snapshot_state_dict_and_init_values():
    r = BulletRunner(spec(log={"events": True}), np.array([0]))
    try:
        r.advance(3)
        cp = r.snapshot()
        assert cp.transition == 3 == r.transitions_done
        assert cp.values.shape == (1, F + 1, F + 1)
        assert cp.time_steps[0] > 0 and cp.epsilon[0] < 1.0
        d = r.state_dict()
        init = np.zeros((F + 1, F + 1))
        init[F, 0] = 5.0
        r.set_values(init)
        assert r.learners[0].values[F, 0] == 5.0
        r.load_state_dict(d)
        assert np.array_equal(r.value_tables(), cp.values)
        assert r.transitions_done == 3 and r.counters[0, 0] == F
        log = r.drain_field_log()
        assert log.timeline["behaviour"].size == 3 and r.drain_field_log() is None
        assert log.time.size == cp.time_steps[0]  # window covers all 3 transitions here
        assert log.nodes["visual_search.intention"].shape == log.time.shape
        ev = r.drain_events()
        assert ev["transition"].tolist() == [1, 2, 3] and r.drain_events() is None
        assert np.array_equal(ev["behaviour"], log.timeline["behaviour"])
    finally:
        r.close()


def test_same_seed_same_transitions():
    rows = []
    for _ in range(2):
        r = BulletRunner(spec(), np.array([0]))
        r.advance(4)
        rows.append(list(r._timeline))
        r.close()
    assert rows[0] == rows[1]


def test_calibration_measures_staged_attempts():
    from dftseq.bullet.calibration import measure

    s = TaskSpec(name="c", world="bullet", behaviours=["visual_search", "open_gripper"],
                 sequence=["visual_search", "open_gripper"])
    tallies = measure(s, attempts=1)
    assert set(tallies) == {(st, b) for st in s.states for b in s.behaviours}
    assert all(t.attempts == 1 for t in tallies.values())
    assert tallies[("failure", "visual_search")].successes == 1
    assert tallies[("visual_search", "open_gripper")].successes == 1
    assert all(t.preconditions == 0 for t in tallies.values())
