"""The neural agent on the abstract world: Runner protocol, seeds, resume, logs, learning."""

import numpy as np
import pytest

from dftseq import build
from dftseq.behavior.batched import BatchedNeuralRunner
from dftseq.behavior.fieldlog import TIMELINE_COLUMNS, FieldLog
from dftseq.behavior.neural_agent import NeuralRunner, make_neural_runner
from dftseq.learn.engine import TrialBatch
from dftseq.spec import load_task
from dftseq.spec.neural_section import NeuralSection
from dftseq.worlds.abstract.dynamics import PRECONDITION, SUCCESS, TIMER


@pytest.fixture(scope="module")
def spec():
    return load_task("tasks/pick_place.yaml").spec


def _runner(spec, trials, section=None, total=None):
    world, params = build.world_model(spec), build.learner_params(spec)
    return NeuralRunner(world, params, 3, trials, section or NeuralSection(), total)


def test_same_seed_same_trial_whatever_the_batch(spec):
    a, b = _runner(spec, [1]), _runner(spec, [0, 1])
    a.advance(150)
    b.advance(150)
    np.testing.assert_array_equal(a.value_tables()[0], b.value_tables()[1])
    assert a.snapshot().time_steps[0] == b.snapshot().time_steps[1]
    assert a.transitions_done == b.transitions_done == 150


def test_resume_from_state_dict_is_exact(spec):
    full = _runner(spec, [0, 2])
    full.advance(200)
    part = _runner(spec, [0, 2])
    part.advance(120)
    d = part.state_dict()
    resumed = _runner(spec, [0, 2])
    resumed.load_state_dict(d)
    resumed.advance(80)
    np.testing.assert_array_equal(full.value_tables(), resumed.value_tables())
    np.testing.assert_array_equal(full.snapshot().time_steps, resumed.snapshot().time_steps)
    with pytest.raises(ValueError, match="trial ids"):
        _runner(spec, [5, 6]).load_state_dict(d)


def test_snapshot_and_summary_shapes(spec):
    r = _runner(spec, [0, 1, 2])
    r.advance(50)
    snap = r.snapshot()
    S, B = len(spec.states), len(spec.behaviours)
    assert snap.transition == 50
    assert snap.values.shape == (3, S, S)  # tlearn: targets are states
    assert snap.margins.shape == (3, len(spec.sequence))
    assert np.all(snap.epsilon < 0.999) and np.all(snap.time_steps > 50 * 20)
    summ = r.summary()
    assert summ.discovery_transition.shape == (3,)
    assert B == 7


def test_timeline_matches_the_world_model(spec):
    r = _runner(spec, [0], total=300)
    r.advance(300)
    log = r.drain_field_log()
    assert isinstance(log, FieldLog)
    tl = log.timeline
    assert set(tl) == set(TIMELINE_COLUMNS) and tl["trial"].size == 300
    np.testing.assert_array_equal(tl["transition"], np.arange(1, 301))
    dur = tl["end"] - tl["start"]
    ok, timer, pre = (tl["outcome"] == k for k in (SUCCESS, TIMER, PRECONDITION))
    assert ok.any() and timer.any() and pre.any()
    assert dur[ok].min() >= 20 and dur[ok].max() <= 120 + 20  # durations [20, 120] + CoS rise
    assert np.all((dur[timer] > 200) & (dur[timer] < 240))  # timeout 200 + intention onset
    assert np.all(dur[pre] < 25)  # an unmet precondition fails at once
    # precondition failures only for approach_target attempted from a state it does not need
    b_idx = spec.behaviours.index("approach_target")
    assert np.all(tl["behaviour"][pre] == b_idx)
    assert np.all(tl["state"][pre] != spec.states.index("visual_search"))
    # starts never overlap the previous end (release phase in between)
    assert np.all(tl["start"][1:] >= tl["end"][:-1])
    assert r.drain_field_log() is None  # drained


def test_node_log_windows_and_decimation(spec):
    section = NeuralSection.model_validate({"log": {"trials": [1], "window": 5, "decimation": 4}})
    r = _runner(spec, [0, 1], section, total=30)
    r.advance(30)
    log = r.drain_field_log()
    assert set(np.unique(log.trial)) == {1}
    assert set(log.nodes) == set(r.node_names) and len(log.nodes) == 7 * 5 + 1
    assert np.all(log.time % 4 == 0)
    tl = log.timeline
    first5_end = tl["end"][4]
    last5_start = tl["start"][25]
    assert np.all((log.time <= first5_end) | (log.time > tl["end"][24]))
    assert log.time.max() > last5_start
    n = log.time.size
    assert all(v.shape == (n,) for v in log.nodes.values())
    d = log.to_dict()
    assert d["behaviours"] == spec.behaviours and d["decimation"] == 4


def test_make_neural_runner_uses_the_spec_section(spec):
    s = spec.model_copy(update={"agent": "neural"})
    runner = build.make_runner(s, np.array([0, 1]))
    assert isinstance(runner, BatchedNeuralRunner)  # the reference is tested against it
    assert runner.section == s.neural
    assert runner.total_transitions == spec.run.transitions
    assert isinstance(make_neural_runner(s, build.world_model(s), build.learner_params(s),
                                         np.array([0])), NeuralRunner)


def test_competitive_selection_runs_and_explores(spec):
    section = NeuralSection.model_validate({"selection": "competitive"})
    r = _runner(spec, [0], section, total=200)
    r.advance(200)
    tl = r.drain_field_log().timeline
    assert len(np.unique(tl["behaviour"])) == 7


@pytest.mark.slow
def test_neural_agent_learns_pick_place_like_the_transition_engine(spec):
    trials, n = np.arange(3), 20_000
    world, params = build.world_model(spec), build.learner_params(spec)
    neural = NeuralRunner(world, params, spec.run.seed, trials, spec.neural, n)
    neural.advance(n)
    batch = TrialBatch(world, params, spec.run.seed, trials)
    batch.advance(n)
    nc, bc = neural.snapshot().policy_correctness, batch.snapshot().policy_correctness
    assert np.sum(nc == 1.0) >= 2
    assert np.all(neural.summary().discovery_transition > 0)
    assert abs(nc.mean() - bc.mean()) < 0.3


def test_sarsa_values_and_failure_ending_episodes(spec):
    s = spec.model_copy(update={"learner": spec.learner.model_copy(update={"kind": "sarsa"}),
                                "failure": spec.failure.model_copy(update={"ends_episode": True})})
    world, params = build.world_model(s), build.learner_params(s)
    assert world.failure_ends_episode
    r = NeuralRunner(world, params, 0, [0, 1], NeuralSection())
    r.advance(100)
    snap = r.snapshot()
    assert snap.values.shape == (2, len(s.states), len(s.behaviours))  # Q(s, b)
    assert np.any(snap.values != 0.0)


def test_neural_section_defaults_equal_the_eb_defaults() -> None:
    """The task schema repeats EBParams' node weights (the spec layer cannot import the
    behaviour layer); the two sets of defaults must stay one."""
    import dataclasses

    from dftseq.behavior.eb import EBParams
    from dftseq.spec.neural_section import NeuralSection

    defaults = {f.name: f.default for f in dataclasses.fields(EBParams)}
    section = NeuralSection()
    for name, value in section.nodes.model_dump().items():
        assert defaults[name] == value, name
    assert (section.tau, section.resting_level, section.beta) == (
        defaults["tau"], defaults["h"], defaults["beta"])
