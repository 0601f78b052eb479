"""The abstract world's compiled dynamics: failures, durations, hidden progress, rewards."""

from __future__ import annotations

import numpy as np

from dftseq.learn.rng import seed_state
from dftseq.worlds.abstract import dynamics as dyn
from dftseq.worlds.abstract.examples import PICK_PLACE, chain_world, pick_place
from dftseq.worlds.abstract.model import progress_after

W = pick_place()
ARR = dyn.world_arrays(W)
F = W.failure_state


def attempt(state: int, progress: int, b: int, rng: np.ndarray):
    return dyn.attempt(*ARR, rng, state, progress, b)


def test_precondition_and_timer_failures() -> None:
    rng = seed_state(0, 0)
    at = PICK_PLACE.index("approach_target")
    for s in range(W.n_states):
        if s == PICK_PLACE.index("visual_search"):
            continue
        s2, prog, r, dur, out, term = attempt(s, 3, at, rng)
        assert (s2, prog, r, dur, out, term) == (F, 0, 0.0, 1, dyn.PRECONDITION, False)
    reach = PICK_PLACE.index("reach")
    s2, prog, r, dur, out, term = attempt(F, 0, reach, rng)  # impossible: timer CoD
    assert (s2, prog, r, dur, out, term) == (F, 0, 0.0, 200, dyn.TIMER, False)


def test_success_rates_and_durations() -> None:
    rng = seed_state(1, 0)
    outs, durs = [], []
    for _ in range(20000):
        s2, _, _, dur, out, _ = attempt(PICK_PLACE.index("orient_arm"), 3, 3, rng)
        outs.append(out)
        if out == dyn.SUCCESS:
            durs.append(dur)
            assert s2 == 3
    fail_rate = np.mean(np.array(outs) != dyn.SUCCESS)
    assert abs(fail_rate - 0.10) < 0.01
    assert min(durs) == 20 and max(durs) == 120


def test_progress_rewards_and_terminal() -> None:
    world = chain_world(4, p_fail=0.0, shaping=1.0, final=50.0)
    arr = dyn.world_arrays(world)
    rng = seed_state(2, 0)
    s, prog, rewards = world.failure_state, 0, []
    for b in range(4):
        s, prog, r, _, out, term = dyn.attempt(*arr, rng, s, prog, b)
        rewards.append(r)
        assert out == dyn.SUCCESS and s == b
    assert rewards == [0.0, 1.0, 1.0, 50.0] and term and prog == 0


def test_progress_rule_matches_model_reference() -> None:
    seq = np.array([0, 1, 2, 0, 3])
    for progress in range(len(seq)):
        for b in range(4):
            assert dyn.next_progress(seq, progress, b) == progress_after(seq, progress, b)


def test_restart_with_first_item_and_wrong_success_resets() -> None:
    rng = seed_state(3, 0)
    vs, ad = PICK_PLACE.index("visual_search"), PICK_PLACE.index("approach_deposit")
    ok = [attempt(vs, 1, vs, rng) for _ in range(50)]
    assert all(o[1] == 1 and o[2] == 0.0 for o in ok if o[4] == dyn.SUCCESS)  # restart at 1
    arr = dyn.world_arrays(pick_place(deposit_anywhere=True))
    ok = [dyn.attempt(*arr, rng, 2, 2, ad) for _ in range(50)]  # possible but wrong
    assert all(o[1] == 0 and o[2] == 0.0 and o[0] == ad for o in ok if o[4] == dyn.SUCCESS)


def test_pick_place_model() -> None:
    assert W.n_states == 8 and list(W.decision_states) == [7, 0, 1, 2, 3, 4, 5]
    assert list(W.step_reward) == [0, 1, 1, 1, 1, 1, 100]
    hf = pick_place(high_failure=True)
    assert hf.fail_prob[2, 3] == 0.7 and hf.fail_prob[3, 4] == 0.7
    assert list(pick_place(shaping=False).step_reward) == [0] * 6 + [100]


def test_inconsistent_world_rejected() -> None:
    import dataclasses

    import pytest

    for bad in (dict(fail_prob=W.fail_prob[:, :3]), dict(sequence=np.array([0, 9])),
                dict(step_reward=np.zeros(3)), dict(timeout=0),
                dict(duration_hi=np.full(7, 5, dtype=np.int64))):
        with pytest.raises(ValueError, match="invalid WorldModel"):
            dyn.world_arrays(dataclasses.replace(W, **bad))


def test_hand_built_worlds_equal_the_shipped_tasks() -> None:
    """examples.pick_place() is documented as equal to the task files; keep them in sync."""
    from pathlib import Path

    from dftseq.build import world_model
    from dftseq.spec import load_task

    tasks = Path(__file__).resolve().parents[1] / "tasks"
    deposit = ["failure.anywhere.approach_deposit=0.1", "failure.anywhere.open_gripper=0.05"]
    cases = [
        ("pick_place", [], pick_place()),
        ("pick_place", deposit, pick_place(deposit_anywhere=True)),
        ("pick_place", ["reward.shaping.enabled=false"], pick_place(shaping=False)),
        ("pick_place_high_failure", [], pick_place(high_failure=True)),
    ]
    for task, sets, built in cases:
        spec_world = world_model(load_task(tasks / f"{task}.yaml", sets).spec)
        for name in ("sequence", "fail_prob", "fail_kind", "duration_lo", "duration_hi",
                     "step_reward"):
            np.testing.assert_array_equal(getattr(spec_world, name), getattr(built, name),
                                          err_msg=f"{task} {sets}: {name}")
        assert spec_world.timeout == built.timeout
        assert spec_world.behaviours == built.behaviours
