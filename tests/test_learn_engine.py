"""TrialBatch / run_trials: reproducibility for any batching, exact resume, checkpoints."""

from __future__ import annotations

import numpy as np
import pytest

from dftseq.learn.engine import TrialBatch, run_trials
from dftseq.learn.params import SARSA, TLEARN, LearnerParams
from dftseq.worlds.abstract.examples import pick_place

WORLD = pick_place()


def _equal(a, b) -> None:
    for k, v in a.as_dict().items():
        np.testing.assert_array_equal(v, b.as_dict()[k], err_msg=k)


@pytest.mark.parametrize("kind", [TLEARN, SARSA])
def test_results_independent_of_batching(kind) -> None:
    p = LearnerParams(kind=kind)
    whole = run_trials(WORLD, p, 11, 10, 3000, 500)
    a = run_trials(WORLD, p, 11, list(range(0, 4)), 3000, 500)
    b = run_trials(WORLD, p, 11, list(range(4, 10)), 3000, 500)
    single = run_trials(WORLD, p, 11, [7], 3000, 500)
    for field, v in whole.as_dict().items():
        if field == "transitions":
            continue
        np.testing.assert_array_equal(v, np.concatenate([a.as_dict()[field], b.as_dict()[field]]),
                                      err_msg=field)
        np.testing.assert_array_equal(v[7:8], single.as_dict()[field], err_msg=field)


def test_trials_differ_and_seed_matters() -> None:
    p = LearnerParams()
    r1 = run_trials(WORLD, p, 1, 3, 2000, 1000)
    r2 = run_trials(WORLD, p, 2, 3, 2000, 1000)
    assert not np.array_equal(r1.values[0], r1.values[1])
    assert not np.array_equal(r1.values, r2.values)
    _equal(r1, run_trials(WORLD, p, 1, 3, 2000, 1000))


@pytest.mark.parametrize("kind", [TLEARN, SARSA])
def test_state_dict_restores_exactly(kind) -> None:
    p = LearnerParams(kind=kind)
    straight = TrialBatch(WORLD, p, 5, [0, 3, 9])
    straight.advance(2500)
    split = TrialBatch(WORLD, p, 5, [0, 3, 9])
    split.advance(1234)
    saved = {k: v.copy() for k, v in split.state_dict().items()}
    split.advance(777)  # diverge, then rewind
    fresh = TrialBatch(WORLD, p, 5, [0, 3, 9])
    fresh.load_state_dict(saved)
    assert fresh.transitions_done == 1234
    fresh.advance(2500 - 1234)
    for k, v in straight.state_dict().items():
        np.testing.assert_array_equal(v, fresh.state_dict()[k], err_msg=k)
    a, b = straight.snapshot(), fresh.snapshot()
    np.testing.assert_array_equal(a.values, b.values)
    np.testing.assert_array_equal(a.margins, b.margins)


def test_state_dict_rejects_other_trials() -> None:
    d = TrialBatch(WORLD, LearnerParams(), 5, [0, 1]).state_dict()
    with pytest.raises(ValueError, match="trial ids"):
        TrialBatch(WORLD, LearnerParams(), 5, [0, 2]).load_state_dict(d)
    with pytest.raises(ValueError, match="root seed"):
        TrialBatch(WORLD, LearnerParams(), 6, [0, 1]).load_state_dict(d)


def test_in_kernel_checkpoints_match_snapshots() -> None:
    p = LearnerParams()
    res = run_trials(WORLD, p, 3, 4, 3000, 1000)
    runner = TrialBatch(WORLD, p, 3, np.arange(4))
    for c in range(3):
        runner.advance(1000)
        snap = runner.snapshot()
        assert snap.transition == res.transitions[c] == 1000 * (c + 1)
        np.testing.assert_array_equal(snap.values, res.values[:, c])
        np.testing.assert_array_equal(snap.margins, res.margins[:, c])
        np.testing.assert_array_equal(snap.policy_correctness, res.policy_correctness[:, c])
        np.testing.assert_array_equal(snap.cumulative_reward, res.cumulative_reward[:, c])
        np.testing.assert_array_equal(snap.epsilon, res.epsilon[:, c])
        np.testing.assert_array_equal(snap.episodes, res.episodes[:, c])
        np.testing.assert_array_equal(snap.time_steps, res.time_steps[:, c])


def test_shapes_and_remainder_checkpoint() -> None:
    res = run_trials(WORLD, LearnerParams(kind=SARSA), 0, 2, 2500, 1000)
    assert list(res.transitions) == [1000, 2000, 2500]
    assert res.values.shape == (2, 3, 8, 7)
    assert res.margins.shape == (2, 3, 7)
    assert res.policy_correctness.shape == (2, 3)
    t = run_trials(WORLD, LearnerParams(kind=TLEARN), 0, 2, 1000, 1000)
    assert t.values.shape == (2, 1, 8, 8)
    assert np.all(np.diff(res.time_steps, axis=1) > 0)
    assert np.all(res.epsilon[:, -1] == pytest.approx(0.999 * 0.9999**2500))


def test_event_log_matches_counters() -> None:
    batch = TrialBatch(WORLD, LearnerParams(), 2, [4, 1], log_events=True)
    res = batch.advance_recording(5000, 1000)  # longer than one log chunk
    ev = batch.events()
    assert len(ev["trial"]) == 10000
    for j, trial in enumerate([4, 1]):
        mine = ev["trial"] == trial
        assert np.array_equal(ev["transition"][mine], np.arange(1, 5001))
        assert ev["time_step"][mine][-1] == res.time_steps[j, -1]
        assert ev["reward"][mine].sum() == res.cumulative_reward[j, -1]
    assert len(batch.events()["trial"]) == 0  # drained


def test_learns_pick_place() -> None:
    """The paper's setting: most trials find and keep the sequence within 20,000."""
    res = run_trials(WORLD, LearnerParams(kind=TLEARN), 0, 20, 20000, 200)
    assert (res.discovery_transition > 0).all()
    assert np.median(res.discovery_transition) < 12000
    assert np.mean(res.policy_correctness[:, -1]) > 0.9
    assert res.policy_correctness[:, 0].max() < 1.0  # not solved at the start


def test_event_order_independent_of_advance_chunks() -> None:
    def table(chunks: list[int]) -> dict:
        batch = TrialBatch(WORLD, LearnerParams(), 9, [3, 0, 5], log_events=True)
        parts = []
        for n in chunks:
            batch.advance(n)
            parts.append(batch.events())
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}

    a, b = table([3000]), table([1, 999, 1234, 766])
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    assert list(a["trial"][:3]) == [3, 0, 5] and list(a["transition"][:4]) == [1, 1, 1, 2]


def test_high_failure_separates_tlearn_from_sarsa() -> None:
    """Paper §IV-B: with 70 % failure at orient→reach and reach→grab T(λ) learns, SARSA(λ)
    often settles on the reliable wrong option (searching again)."""
    world = pick_place(high_failure=True)
    final = {}
    for kind in (TLEARN, SARSA):
        res = run_trials(world, LearnerParams(kind=kind, decay=0.99999), 0, 24, 150_000, 5000)
        final[kind] = np.mean(res.policy_correctness[:, -1] >= 1.0)
    assert final[TLEARN] >= 0.9
    assert final[TLEARN] - final[SARSA] >= 0.3


def test_without_shaping_the_sequence_is_rarely_found() -> None:
    res = run_trials(pick_place(shaping=False), LearnerParams(), 0, 24, 150_000, 5000)
    assert np.mean(res.discovery_transition > 0) <= 0.35


def test_logged_run_checkpoints_match_unlogged() -> None:
    """Logging splits the run into chunks that do not align with checkpoints."""
    p = LearnerParams(kind=SARSA)
    plain = TrialBatch(WORLD, p, 4, [0, 1]).advance_recording(9000, 3000)
    logged_batch = TrialBatch(WORLD, p, 4, [0, 1], log_events=True)
    logged = logged_batch.advance_recording(9000, 3000)  # 4096-transition log chunks
    _equal(plain, logged)
    assert len(logged_batch.events()["trial"]) == 18000


def test_the_serial_kernel_gives_the_parallel_kernels_data(monkeypatch) -> None:
    """Workers (one thread) run ``advance_batch_serial``, in-process runs with threads
    ``advance_batch``: the same trials, bit for bit."""
    import numba

    from dftseq.build import make_runner
    from dftseq.learn import engine
    from dftseq.spec import load_task

    spec = load_task("pick_place", ["run.trials=6", "run.transitions=3000",
                                    "run.checkpoint_every=500"]).spec
    out = {}
    for threads in (1, 2):
        monkeypatch.setattr(engine.numba, "get_num_threads", lambda t=threads: t)
        runner = make_runner(spec, np.arange(6, dtype=np.int64))
        res = runner.advance_recording(3000, 500)
        out[threads] = (res, runner.state_dict())
    assert numba.get_num_threads() >= 1
    (res1, st1), (res2, st2) = out[1], out[2]
    for key in st1:
        np.testing.assert_array_equal(st1[key], st2[key], err_msg=key)
    np.testing.assert_array_equal(res1.policy_correctness, res2.policy_correctness)
