"""The batched neural agent gives bit-identical data to the per-trial reference."""

import numpy as np
import pytest

from dftseq import build
from dftseq.behavior.batched import BatchedNeuralRunner
from dftseq.behavior.neural_agent import NeuralRunner
from dftseq.dft.fastnodes import DIAGONAL, ROW, diagonal_layout, kernel_order
from dftseq.spec import load_task

TOTAL = 150  # the node-log windows (40 first, 40 last transitions) both fall inside
CHUNKS = (7, 1, 60, 82)  # uneven advance calls, across the window boundaries
SHORT = "sequence=[visual_search,approach_target]"


def _pair(task, overrides=(), trials=(0, 1, 2), seed=5):
    spec = load_task(task, overrides=["agent=neural", *overrides]).spec
    world, params = build.world_model(spec), build.learner_params(spec)
    make = [NeuralRunner, BatchedNeuralRunner]
    return [m(world, params, seed, list(trials), spec.neural, TOTAL) for m in make]


def _assert_same(ref, fast):
    a, b = ref.state_dict(), fast.state_dict()
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    sa, sb = ref.snapshot(), fast.snapshot()
    for f in ("policy_correctness", "margins", "cumulative_reward", "epsilon", "episodes",
              "time_steps", "values"):
        np.testing.assert_array_equal(getattr(sa, f), getattr(sb, f), err_msg=f)
    np.testing.assert_array_equal(ref.summary().discovery_transition,
                                  fast.summary().discovery_transition)
    np.testing.assert_array_equal(ref.summary().discovery_time_step,
                                  fast.summary().discovery_time_step)
    la, lb = ref.drain_field_log(), fast.drain_field_log()
    assert (la is None) == (lb is None)
    if la is not None:
        np.testing.assert_array_equal(la.time, lb.time)
        np.testing.assert_array_equal(la.trial, lb.trial)
        for k in la.nodes:
            np.testing.assert_array_equal(la.nodes[k], lb.nodes[k], err_msg=k)
        for k in la.timeline:
            np.testing.assert_array_equal(la.timeline[k], lb.timeline[k], err_msg=k)


@pytest.mark.parametrize("task, overrides", [
    ("tasks/pick_place_neural.yaml", []),  # noise 0.1, precondition, trial 0 logged
    ("tasks/pick_place_neural.yaml", ["neural.noise=0", SHORT]),  # episodes complete
    ("tasks/pick_place_neural.yaml", ["neural.selection=competitive", "neural.log.decimation=3"]),
    ("tasks/four_behaviors.yaml", ["learner.kind=sarsa", "neural.log.trials=[1,2]"]),
    ("tasks/pick_place_high_failure.yaml", ["failure.ends_episode=true", "neural.noise=0.3"]),
    ("tasks/pick_place_neural.yaml", ["neural.sigmoid=abs", "neural.beta=100"]),  # no exp
])
@pytest.mark.parametrize("lockstep_min", [1, 10**9], ids=["lock-step", "per-trial"])
def test_batched_equals_reference(task, overrides, lockstep_min, monkeypatch):
    monkeypatch.setattr(BatchedNeuralRunner, "lockstep_min_trials", lockstep_min)
    ref, fast = _pair(task, overrides)
    for n in CHUNKS:
        ref.advance(n)
        fast.advance(n)
        assert ref.transitions_done == fast.transitions_done
        _assert_same(ref, fast)


def test_cases_exercise_every_outcome_and_a_discovery():
    _, fast = _pair("tasks/pick_place_neural.yaml", ["neural.noise=0", SHORT])
    fast.advance(TOTAL)
    outcomes = set(fast.drain_field_log().timeline["outcome"].tolist())
    assert outcomes == {0, 1, 2}  # success, timer, unmet precondition
    assert np.all(fast.summary().discovery_transition > 0)


def test_state_dicts_resume_across_implementations():
    ref, fast = _pair("tasks/pick_place_neural.yaml")
    fast.advance(90)
    ref.load_state_dict(fast.state_dict())
    ref.drain_field_log()
    fast.drain_field_log()
    ref.advance(60)
    fast.advance(60)
    _assert_same(ref, fast)


def test_a_trial_is_the_same_in_any_block():
    _, alone = _pair("tasks/pick_place_neural.yaml", trials=[2])
    _, block = _pair("tasks/pick_place_neural.yaml", trials=[0, 1, 2, 3])
    alone.advance(80)
    block.advance(80)
    np.testing.assert_array_equal(alone.value_tables()[0], block.value_tables()[2])
    np.testing.assert_array_equal(alone.counters[0], block.counters[2])


def test_kernel_order_and_diagonal_layout_keep_each_rows_dense_order():
    names = ["f", "a.int", "b.int", "a.task", "b.task", "a.cos"]
    noise = np.array([0.1, 0.1, 0.1, 0.0, 0.0, 0.1])
    # noisy first, role-major (f, *.int, *.cos), then the noiseless tasks
    assert kernel_order(names, noise).tolist() == [0, 1, 2, 5, 3, 4]
    rng = np.random.default_rng(3)
    W = np.where(rng.random((9, 9)) < 0.3, rng.normal(size=(9, 9)), 0.0)
    _check_layout(W, *diagonal_layout(W, max_gap=2))
    data = diagonal_layout(W, max_gap=2)[1]
    assert np.any(data == 0.0)  # some segment bridged a gap
    S = np.zeros((6, 6))
    S[0, 2:6], S[3, 3] = [1.0, 2.0, 3.0, 4.0], 5.0  # node 0 sums nodes 2..5
    seg, data = diagonal_layout(S)
    _check_layout(S, seg, data)
    assert seg[:, 4].tolist() == [DIAGONAL, ROW] and seg[1, :3].tolist() == [0, 2, 4]


def _check_layout(W, seg, data):
    n = W.shape[0]
    visited = {i: [] for i in range(n)}
    for row, col, length, start, kind in seg.astype(np.int64):
        for k in range(length):
            w = data[start + k]
            i, j = (row + k, col + k) if kind == DIAGONAL else (row, col + k)
            assert w == W[i, j]  # 0.0 in the gaps of a segment
            if w != 0.0:
                visited[i].append(j)
    for i in range(n):  # every non-zero once, columns ascending per row
        assert visited[i] == np.flatnonzero(W[i]).tolist()


def test_a_state_from_before_the_simd_kernel_is_refused():
    ref, fast = _pair("tasks/pick_place_neural.yaml")
    d = fast.state_dict()
    del d["noise_lanes"]
    with pytest.raises(ValueError, match="noise_lanes"):
        ref.load_state_dict(d)
