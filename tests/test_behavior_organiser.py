"""Organiser: compiled attempt loop == tick-level Organiser; competitive selection."""

import numpy as np
import pytest

from dftseq.behavior import compiled as cx
from dftseq.behavior.eb import BehaviourSystem, EBParams
from dftseq.behavior.organiser import Competition, Organiser, compete
from dftseq.dft.noise import seed_lanes
from dftseq.learn.agent import Learner
from dftseq.learn.params import LearnerParams
from dftseq.learn.rng import seed_state

NAMES = ["a", "b", "c"]
# (behaviour, cos_at or -1 = never, unmet precondition)
SCRIPT = [(0, 30, False), (1, -1, False), (1, 5, False), (2, 0, True), (0, 80, False),
          (0, 12, False)]


def _python_events(params: EBParams) -> list[tuple[bool, int, int]]:
    system = BehaviourSystem.build(NAMES, params)
    learner = Learner(LearnerParams(), len(NAMES), np.random.SeedSequence(0))
    org = Organiser(system, learner)
    out = []
    for b, cos_at, unmet in SCRIPT:
        org.begin(b)
        while True:
            eb = system.ebs[b]
            if not org.releasing:
                eb.set_precondition_unmet(system.sim, unmet)
                if cos_at >= 0 and org.attempt_steps >= cos_at:
                    eb.set_cos_signal(system.sim, 1.0)
            ev = org.step()
            if ev is not None:
                break
        out.append((ev.success, ev.start, ev.end))
        org.conclude(ev, b if ev.success else len(NAMES), 0.0, False)
    return out


def _compiled_events(params: EBParams) -> list[tuple[bool, int, int]]:
    system = cx.compile_system(BehaviourSystem.build(NAMES, params))
    u, out = system.initial_state()
    timers = np.zeros(len(NAMES))
    lanes = seed_lanes(0, 0)
    buf_t, buf_u, buf_n = np.zeros(0, np.int64), np.zeros((0, u.size)), np.zeros(1, np.int64)
    t, prev, events = 0, -1, []
    for b, cos_at, unmet in SCRIPT:
        ev, start, t = cx.run_attempt(system, u, out, timers, lanes, prev, b, cos_at, unmet,
                                      5000, t, 0, buf_t, buf_u, buf_n)
        events.append((ev == cx.EV_COS, start, t))
        prev = b
    return events


@pytest.mark.parametrize("timeout", [200, 50])
def test_compiled_attempts_equal_tick_level_organiser(timeout):
    params = EBParams(timeout=timeout)
    py, fast = _python_events(params), _compiled_events(params)
    assert py == fast
    success = [e[0] for e in py]
    late_cos_in_time = timeout > 100  # the CoS signal at 80 comes after a 50-step timer
    assert success == [True, False, True, False, late_cos_in_time, True]
    # CoS shortly after the world's signal; the timer CoD after ~timeout; precondition at once
    (_, s0, e0), (_, s1, e1), _, (_, s3, e3), (_, s4, e4), _ = py
    assert 30 < e0 - s0 < 45
    assert timeout < e1 - s1 < timeout + 40
    assert e3 - s3 < 25
    if late_cos_in_time:
        assert 80 < e4 - s4 < 95
    else:
        assert timeout < e4 - s4 < timeout + 40


def test_compiled_noise_changes_timing_but_not_outcomes():
    params = EBParams(noise=0.3)
    events = _compiled_events(params)
    assert [e[0] for e in events] == [True, False, True, False, True, True]
    assert events != _compiled_events(EBParams())


def test_organiser_learns_a_two_step_chain():
    # world: a from F, then b from a's CoS gives the final reward; everything else times out
    system = BehaviourSystem.build(["a", "b"], EBParams(timeout=30))
    params = LearnerParams(alpha=0.2, epsilon0=1.0, decay=0.99)
    org = Organiser(system, Learner(params, 2, np.random.SeedSequence(5)))
    F = 2
    for _ in range(300):
        b = org.begin()
        good = (org.state == F and b == 0) or (org.state == 0 and b == 1)
        while True:
            if good and not org.releasing and org.attempt_steps >= 10:
                system.ebs[b].set_cos_signal(system.sim, 1.0)
            ev = org.step()
            if ev is not None:
                break
        assert ev.success == good
        terminal = ev.success and b == 1
        org.conclude(ev, b if ev.success else F, 10.0 if terminal else 0.0, terminal)
    v = org.learner.values
    assert v[F, 0] > v[F, 1] and v[0, 1] > v[0, 0]


def test_competition_follows_weights_when_noise_is_low_and_explores_when_high():
    row = np.array([0.0, 3.0, 1.0, 2.5])
    cp = Competition(noise=8.0, noise_floor=0.2).vector()
    rng = seed_state(1, 0)
    greedy = [compete(row, cp, 0.0, 1.0, rng)[0] for _ in range(50)]
    explore = [compete(row, cp, 1.0, 1.0, rng)[0] for _ in range(200)]
    assert greedy.count(1) >= 45
    assert len(set(explore)) == 4
    tie = [compete(np.zeros(4), cp, 0.0, 1.0, rng)[0] for _ in range(200)]
    assert len(set(tie)) == 4  # ties are broken by the noise


def test_organiser_rejects_unknown_selection():
    system = BehaviourSystem.build(["a"])
    learner = Learner(LearnerParams(), 1, np.random.SeedSequence(0))
    with pytest.raises(ValueError, match="selection"):
        Organiser(system, learner, selection="softmax")


def test_compile_system_refuses_persistent_node_inputs():
    from dftseq.behavior.eb import add_precondition

    system = BehaviourSystem.build(NAMES, EBParams())
    add_precondition(system.sim, system.ebs[1], system.ebs[0], system.failure)
    with pytest.raises(ValueError, match="persistent node inputs"):
        cx.compile_system(system)
