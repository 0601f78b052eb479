"""Known answers for the neural agent's race of CoD and CoS (``dftseq.behavior.neural_agent``,
mutmut survivors): when the world would have succeeded but the CoD node wins, the
transition is a timer failure into the failure state, with no reward, no progress and no
end of episode; a CoD after a world failure keeps the world's outcome."""

from __future__ import annotations

import pytest

from dftseq import build
from dftseq.behavior import compiled as cx
from dftseq.behavior import neural_agent as na
from dftseq.spec import load_task
from dftseq.worlds.abstract import dynamics


def _runner():
    spec = load_task("tasks/pick_place_neural.yaml", overrides=["agent=neural"]).spec
    world, params = build.world_model(spec), build.learner_params(spec)
    return na.NeuralRunner(world, params, 5, [0], spec.neural, None)


def _step(monkeypatch, world_outcome, event):
    """One transition with the world's draw and the EB's event fixed."""
    r = _runner()
    s2 = 1 if r.world.failure_state != 1 else 2
    monkeypatch.setattr(dynamics, "attempt", lambda *a: (s2, 3, 7.5, 2.0, world_outcome, True))
    monkeypatch.setattr(r, "_neural_attempt", lambda *a: (event, 10, 20))
    seen, recorded = [], []
    monkeypatch.setattr(r.learners[0], "observe", lambda *a: seen.append(a))
    monkeypatch.setattr(r, "_record", lambda *a: recorded.append(a))
    s = int(r.counters[0, na.C_STATE])
    episodes = int(r.counters[0, na.C_EPISODES])
    r._transition(0)
    return r, s, s2, episodes, seen, recorded


def test_a_cod_that_pre_empts_the_cos_is_a_timer_failure(monkeypatch):
    r, s, _s2, episodes, seen, recorded = _step(monkeypatch, dynamics.SUCCESS, cx.EV_COD)
    fail = r.world.failure_state
    [(s_seen, b, s2_seen, reward, terminal, truncated)] = seen
    assert (s_seen, s2_seen, reward, terminal) == (s, fail, 0.0, False)
    assert truncated is r.world.failure_ends_episode
    assert int(r.counters[0, na.C_STATE]) == fail and int(r.counters[0, na.C_PROGRESS]) == 0
    assert int(r.counters[0, na.C_EPISODES]) == episodes and r.creward[0] == 0.0
    assert int(r.counters[0, na.C_TICKS]) == 20
    assert recorded[0][-1] == dynamics.TIMER and recorded[0][-3:-1] == (10, 20)


@pytest.mark.parametrize("event", [cx.EV_COS, cx.EV_COD])
def test_otherwise_the_world_decides(monkeypatch, event):
    outcome = dynamics.SUCCESS if event == cx.EV_COS else dynamics.TIMER
    r, s, s2, episodes, seen, recorded = _step(monkeypatch, outcome, event)
    [(s_seen, b, s2_seen, reward, terminal, _)] = seen
    assert (s_seen, s2_seen, reward, terminal) == (s, s2, 7.5, True)
    assert int(r.counters[0, na.C_EPISODES]) == episodes + 1 and r.creward[0] == 7.5
    assert int(r.counters[0, na.C_PROGRESS]) == 3
    assert recorded[0][-1] == outcome
