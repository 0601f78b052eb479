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


def test_entry_point_registers_the_short_id() -> None:
    """pyproject's ``gymnasium.envs`` entry point, called as Gymnasium 0.26-0.29 call it.

    (tests/test_wheel.py checks that an installed wheel carries it.)
    """
    from importlib.metadata import EntryPoint
    from pathlib import Path

    from gymnasium.envs.registration import namespace

    tomllib = pytest.importorskip("tomllib")
    pyproject = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    value = pyproject["project"]["entry-points"]["gymnasium.envs"]["dftseq"]
    assert value == "dftseq.worlds.abstract.gym_env:register_envs"
    point = EntryPoint("dftseq", value, "gymnasium.envs")
    gym.registry.pop(gym_env.ENV_ID)
    with namespace(point.name):
        point.load()()
    spec = gym.spec(gym_env.ENV_ID)
    assert spec.max_episode_steps == gym_env.MAX_EPISODE_STEPS == 200
    assert gym.make(gym_env.ENV_ID).unwrapped.world.n_behaviours == 7


def test_module_id_form_registers_too() -> None:
    env = gym.make("dftseq.worlds.abstract.gym_env:dftseq/BehaviourSequence-v0")
    assert isinstance(env.unwrapped, gym_env.BehaviourSequenceEnv)


def test_random_policy_is_truncated_by_the_default_time_limit() -> None:
    env = gym.make(gym_env.ENV_ID)  # pick_place: a random policy rarely completes it
    env.reset(seed=0)
    env.action_space.seed(0)
    steps, done = 0, False
    while not done and steps < 10 * gym_env.MAX_EPISODE_STEPS:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        steps, done = steps + 1, term or trunc
    assert done and steps <= gym_env.MAX_EPISODE_STEPS
    short = gym.make(gym_env.ENV_ID, max_episode_steps=3)
    short.reset(seed=0)
    ends = [short.step(6)[3] for _ in range(3)]  # open_gripper from F: timer CoD, never done
    assert ends == [False, False, True]


def test_check_env_through_make_and_make_vec() -> None:
    from gymnasium.utils.env_checker import check_env

    check_env(gym.make(gym_env.ENV_ID).unwrapped)
    envs = gym.make_vec(gym_env.ENV_ID, num_envs=3, vectorization_mode="sync",
                        task="pick_place_high_failure")
    obs, info = envs.reset(seed=0)
    assert obs.shape == (3,) and (obs == 7).all()
    actions = np.zeros(3, dtype=np.int64)  # visual_search
    obs, reward, term, trunc, info = envs.step(actions)
    assert obs.shape == reward.shape == term.shape == trunc.shape == (3,)
    assert set(obs.tolist()) <= {0, 7}  # visual_search's CoS, or failure
    envs.close()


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
