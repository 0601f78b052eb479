"""Known answers for the neural agent's per-trial reference (``dftseq.behavior.neural_agent``,
mutmut survivors): the starting state of every trial from its definition (the random
streams of the module docstring, the compiled system's initial nodes, the counters, the
log buffers), and every transition's bookkeeping against the batched runner's compiled
per-trial kernel (``dftseq.behavior.batched``), an implementation of the same dynamics
that shares only the starting state with the reference."""

from __future__ import annotations

import numpy as np
import pytest

from dftseq import build
from dftseq.behavior import neural_agent as na
from dftseq.spec import load_task

SHORT = "sequence=[visual_search,approach_target]"


def _spec(task="tasks/pick_place_neural.yaml", overrides=()):
    return load_task(task, overrides=["agent=neural", *overrides]).spec


def _runner(spec, trials=(0,), seed=5, total=None, cls=na.NeuralRunner):
    world, params = build.world_model(spec), build.learner_params(spec)
    return cls(world, params, seed, list(trials), spec.neural, total)


def test_the_starting_state_of_each_trial_by_definition():
    from dftseq.behavior import compiled as cx
    from dftseq.behavior.eb import BehaviourSystem
    from dftseq.dft.noise import seed_lanes
    from dftseq.learn import rules
    from dftseq.learn.agent import Learner
    from dftseq.learn.rng import seed_from_sequence
    from dftseq.worlds.abstract import dynamics

    spec = _spec(overrides=["neural.log.decimation=3", "neural.max_attempt_steps=301"])
    world, params = build.world_model(spec), build.learner_params(spec)
    r = na.NeuralRunner(world, params, 11, np.array([4, 2], dtype=np.int32), spec.neural, 60)
    assert r.world is world and r.params is params and r.section is spec.neural
    assert r.root_seed == 11 and r.total_transitions == 60 and r.n_trials == 2
    assert r.trial_ids.dtype == np.int64 and r.trial_ids.tolist() == [4, 2]
    B = r.n_behaviours
    assert world.n_behaviours == B
    assert r.eb_params == na.eb_params(spec.neural, world.timeout)
    system = cx.compile_system(BehaviourSystem.build(world.behaviours, r.eb_params,
                                                     dt=spec.neural.dt))
    assert r.node_names == system.names
    for a, b in zip(r._world, dynamics.world_arrays(world), strict=True):
        np.testing.assert_array_equal(a, b)
    for got, want in ((r._dec, world.decision_states), (r._corr, world.correct_choice)):
        assert got.dtype == np.int64 and got.flags.c_contiguous
        np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(r._phi, rules.potential_of(params, world.sequence, B))
    np.testing.assert_array_equal(r._competition, na.competition(spec.neural).vector())
    for k, i in enumerate((4, 2)):
        want = Learner(params, B, np.random.SeedSequence(11, spawn_key=(i,)), world.sequence)
        np.testing.assert_array_equal(r.learners[k]._rng, want._rng)
        np.testing.assert_array_equal(r.learners[k].values, want.values)
        np.testing.assert_array_equal(r.world_rng[k], seed_from_sequence(
            np.random.SeedSequence(11, spawn_key=(i, 1))))
        np.testing.assert_array_equal(r.noise_rng[k], seed_from_sequence(
            np.random.SeedSequence(11, spawn_key=(i, 2))))
        np.testing.assert_array_equal(r.noise_lanes[k], seed_lanes(11, i))
    u0, out0 = system.initial_state()
    np.testing.assert_array_equal(r.u, np.tile(u0, (2, 1)))
    np.testing.assert_array_equal(r.out, np.tile(out0, (2, 1)))
    np.testing.assert_array_equal(r.timers, np.zeros((2, B)))
    np.testing.assert_array_equal(r.creward, np.zeros(2))
    assert r.counters.shape == (2, na.N_COUNTERS) and r.counters.dtype == np.int64
    F = world.failure_state
    assert r.counters.tolist() == [[F, 0, -1, 0, 0, 0, -1, -1, -1, -1]] * 2
    assert r._log_trials == {int(t) for t in spec.neural.log.trials}
    cap = 2 * 301 // 3 + 2
    assert r._log_t.shape == (cap,) and r._log_t.dtype == np.int64
    assert r._log_u.shape == (cap, len(r.node_names)) and r._log_u.dtype == np.float64
    assert r._log_n.tolist() == [0] and r._log_n.dtype == np.int64
    assert r._samples == [] and r._timeline == []
    assert not np.any(r._log_t) and not np.any(r._log_u)


def test_trials_with_the_same_id_start_alike_and_others_differ():
    r = _runner(_spec(), trials=(3, 3, 8), seed=2)
    for k in ("world_rng", "noise_rng", "noise_lanes"):
        a = getattr(r, k)
        np.testing.assert_array_equal(a[0], a[1])
        assert not np.array_equal(a[0], a[2]), k
    assert not np.array_equal(r.world_rng[0], r.noise_rng[0])


def test_a_list_of_trial_ids_is_copied():
    ids = np.array([1, 2], dtype=np.int64)
    r = _runner(_spec(), trials=ids)
    ids[0] = 9
    assert r.trial_ids.tolist() == [1, 2]


CASES = {
    # noise off and two behaviours: episodes end, the sequence is found and learned
    "found": ("tasks/pick_place_neural.yaml", ["neural.noise=0", SHORT, "neural.log.trials=[]"]),
    "noisy": ("tasks/pick_place_neural.yaml", ["neural.log.trials=[]"]),
    "competitive": ("tasks/pick_place_neural.yaml", ["neural.selection=competitive", SHORT,
                                                     "neural.log.trials=[]"]),
    "sarsa-failure-ends": ("tasks/pick_place_high_failure.yaml",
                           ["learner.kind=sarsa", "failure.ends_episode=true",
                            "neural.log.trials=[]", "neural.dt=0.5"]),
    "logged": ("tasks/pick_place_neural.yaml", ["neural.noise=0", SHORT,
                                                "neural.log.trials=[1]",
                                                "neural.log.window=3",
                                                "neural.log.decimation=7"]),
}


def _assert_same(ref, fast):
    a, b = ref.state_dict(), fast.state_dict()
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    sa, sb = ref.snapshot(), fast.snapshot()
    assert sa.transition == sb.transition
    for f in ("policy_correctness", "margins", "cumulative_reward", "epsilon", "episodes",
              "time_steps", "values"):
        np.testing.assert_array_equal(getattr(sa, f), getattr(sb, f), err_msg=f)
    np.testing.assert_array_equal(ref.value_tables(), fast.value_tables())


@pytest.mark.parametrize("case", list(CASES))
def test_every_transition_equals_the_compiled_kernel(case, monkeypatch):
    from dftseq.behavior.batched import BatchedNeuralRunner

    monkeypatch.setattr(BatchedNeuralRunner, "lockstep_min_trials", 10**9)  # per trial
    task, overrides = CASES[case]
    spec = _spec(task, overrides)
    ref = _runner(spec, trials=(0, 1), total=24)
    fast = _runner(spec, trials=(0, 1), total=24, cls=BatchedNeuralRunner)
    for n in (1, 2, 9, 12):
        ref.advance(n)
        fast.advance(n)
        assert ref.transitions_done == fast.transitions_done
        _assert_same(ref, fast)
    for k, v in vars(ref.summary()).items():
        np.testing.assert_array_equal(v, getattr(fast.summary(), k), err_msg=k)
    la, lb = ref.drain_field_log(), fast.drain_field_log()
    assert (la is None) == (lb is None) == (case != "logged")
    if la is not None:
        np.testing.assert_array_equal(la.time, lb.time)
        np.testing.assert_array_equal(la.trial, lb.trial)
        assert la.nodes.keys() == lb.nodes.keys()
        for k in la.nodes:
            np.testing.assert_array_equal(la.nodes[k], lb.nodes[k], err_msg=k)
        for k in la.timeline:
            np.testing.assert_array_equal(la.timeline[k], lb.timeline[k], err_msg=k)
        assert la.time.size > 0


def test_a_loaded_state_resumes_exactly_and_is_a_copy():
    spec = _spec(overrides=["neural.log.trials=[]"])
    a = _runner(spec, trials=(0, 1))
    a.advance(6)
    d = a.state_dict()
    assert set(d) >= {*na.NeuralRunner._ARRAYS, "trial_ids", "root_seed"}
    assert d["root_seed"].dtype == np.int64 and int(d["root_seed"]) == 5
    np.testing.assert_array_equal(d["trial_ids"], [0, 1])
    for k in na.NeuralRunner._ARRAYS:
        np.testing.assert_array_equal(d[k], getattr(a, k), err_msg=k)
        assert not np.shares_memory(d[k], getattr(a, k)), k
    b = _runner(spec, trials=(0, 1))
    b.load_state_dict(d)
    assert b.transitions_done == 6
    d["u"][:] = 99.0  # the runner holds its own arrays
    assert not np.any(b.u == 99.0)
    a.advance(5)
    b.advance(5)
    _assert_same(a, b)


def test_defaults_and_refused_trial_ids():
    from dftseq.spec.neural_section import NeuralSection

    spec = _spec()
    world, params = build.world_model(spec), build.learner_params(spec)
    r = na.NeuralRunner(world, params, 0, [0])
    assert r.section == NeuralSection() and r.total_transitions is None
    with pytest.raises(ValueError, match=r"^trial_ids must be a non-empty 1-D sequence$"):
        na.NeuralRunner(world, params, 0, [[0, 1]])


def test_a_log_without_timeline_keeps_int64_empty_columns():
    from dftseq.behavior.fieldlog import TIMELINE_COLUMNS

    spec = _spec(overrides=["neural.log.trials=[0]", "neural.log.window=2",
                            "neural.log.timeline=false"])
    r = _runner(spec, trials=(0,), total=50)
    r.advance(1)
    log = r.drain_field_log()
    assert log.time.size > 0 and log.trial.dtype == np.int64
    assert list(log.timeline) == list(TIMELINE_COLUMNS)
    for k, v in log.timeline.items():
        assert v.shape == (0,) and v.dtype == np.int64, k
