"""The Gymnasium adapter: registration, check_env, semantics of the returned tuple."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from dftseq.worlds.abstract import gym_env  # noqa: E402
from dftseq.worlds.abstract.examples import chain_world, pick_place  # noqa: E402


def test_registered_and_passes_check_env() -> None:
    from gymnasium.utils.env_checker import check_env

    env = gym.make(gym_env.ENV_ID, world=pick_place())
    assert env.observation_space.n == 8 and env.action_space.n == 7
    check_env(env.unwrapped, skip_render_check=True)


def test_sequence_completion_terminates_with_rewards() -> None:
    env = gym.make(gym_env.ENV_ID, world=chain_world(3, p_fail=0.0, final=10.0))
    obs, info = env.reset(seed=0)
    assert obs == 3 and info["time_steps"] == 0
    rewards = []
    for b in range(3):
        obs, r, term, trunc, info = env.step(b)
        rewards.append(r)
        assert obs == b and not info["failed"] and info["outcome"] == "success"
        assert 20 <= info["duration"] <= 120
    assert rewards == [0.0, 1.0, 10.0] and term and not trunc


def test_failure_goes_to_F_and_optionally_truncates() -> None:
    world = chain_world(3, p_fail=0.0)
    env = gym.make(gym_env.ENV_ID, world=world)
    env.reset(seed=1)
    obs, r, term, trunc, info = env.step(2)  # impossible from F: timer CoD
    assert (obs, r, term, trunc) == (3, 0.0, False, False)
    assert info["failed"] and info["outcome"] == "timer" and info["duration"] == 200
    env2 = gym.make(gym_env.ENV_ID, world=dataclasses.replace(world, failure_ends_episode=True))
    env2.reset(seed=1)
    assert env2.step(2)[3] is True


def test_seeded_reset_is_reproducible() -> None:
    env = gym.make(gym_env.ENV_ID, world=pick_place())

    def rollout(seed: int) -> list:
        env.reset(seed=seed)
        return [env.step(a)[4]["duration"] for a in [0, 1, 2, 3, 0, 5, 6] * 5]

    assert rollout(4) == rollout(4)
    assert np.any(np.array(rollout(4)) != np.array(rollout(5)))


def test_from_task_file() -> None:
    from pathlib import Path

    task = Path(__file__).resolve().parents[1] / "tasks" / "pick_place.yaml"
    env = gym.make(gym_env.ENV_ID, task=str(task))
    assert env.unwrapped.world.behaviours[0] == "visual_search"
    obs, _ = env.reset(seed=0)
    assert obs == env.unwrapped.world.failure_state


def test_world_and_task_are_exclusive() -> None:
    from dftseq.errors import UserError

    with pytest.raises(UserError, match="not both"):
        gym_env.BehaviourSequenceEnv(world=pick_place(), task="tasks/pick_place.yaml")
