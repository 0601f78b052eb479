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
    assert env.spec.reward_threshold == gym_env.REWARD_THRESHOLD == 90.0
    check_env(env.unwrapped)  # the ansi render mode included (made through the spec)


def test_sequence_completion_terminates_with_rewards() -> None:
    env = gym.make(gym_env.ENV_ID, world=chain_world(3, p_fail=0.0, final=10.0),
                   reward="task")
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
    assert (obs, r, term, trunc) == (3, 0.0, False, False)  # progress 0 -> 0: no shaping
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


def _python(code: str, env_extra: dict | None = None) -> list[str]:
    import os
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={**os.environ, **(env_extra or {})})
    return out.stdout.split()


def test_import_dftseq_registers_the_short_id_in_a_fresh_process() -> None:
    """Gymnasium 1.x idiom, in both import orders; ``import dftseq`` loads no gymnasium."""
    make = ("gym.register_envs(dftseq); env = gym.make('dftseq/BehaviourSequence-v0'); "
            "print(env.reset(seed=0)[0], env.spec.max_episode_steps, env.spec.reward_threshold, "
            "type(env.unwrapped).__name__)")
    expected = ["7", "200", "90.0", "BehaviourSequenceEnv"]
    assert _python(f"import gymnasium as gym; import dftseq; {make}") == expected
    assert _python(f"import dftseq; import gymnasium as gym; {make}") == expected
    loaded = _python("import sys, dftseq; print(*(m for m in ('gymnasium', 'numba', 'scipy', "
                     "'numpy', 'dftseq.worlds.abstract.gym_env') if m in sys.modules))")
    assert loaded == []


def test_import_dftseq_without_gymnasium() -> None:
    """Where gymnasium cannot be imported, ``import dftseq`` works and installs no hook."""
    code = ("import sys; sys.modules['gymnasium'] = None; import dftseq; "
            "from dftseq.worlds.abstract import registration as r; "
            "print(any(isinstance(f, r._RegisterAfterImport) for f in sys.meta_path))")
    assert _python(code) == ["False"]


def test_ansi_render() -> None:
    env = gym.make(gym_env.ENV_ID, render_mode="ansi")
    env.reset(seed=0)
    assert env.render() == "[   0] start: state failure, progress 0/7, 0 time steps\n"
    env.step(0)
    line = env.render()
    assert line.startswith("[   1] visual_search: ") and line.endswith("\n")
    quiet = gym.make(gym_env.ENV_ID)
    quiet.reset(seed=0)
    assert quiet.render() is None
    with pytest.raises(Exception, match="render_mode"):
        gym_env.BehaviourSequenceEnv(render_mode="human")


def test_reward_schemes_pay_what_the_docstring_says() -> None:
    chain = chain_world(3, p_fail=0.0, final=10.0)
    fail = chain.fail_prob.copy()
    fail[:, 0] = 0.0  # b0 possible everywhere: a restart
    world = dataclasses.replace(chain, fail_prob=fail)
    paid = {}
    for reward in ("potential", "task", "final"):
        env = gym.make(gym_env.ENV_ID, world=world, reward=reward, gamma=0.5)
        env.reset(seed=0)
        paid[reward] = [env.step(b)[1] for b in (0, 1, 0, 1, 2)]  # restart after item 2
    assert paid["task"] == [0.0, 1.0, 0.0, 1.0, 10.0]
    assert paid["final"] == [0.0, 0.0, 0.0, 0.0, 10.0]
    # Phi = progress: 0->1, 1->2, 2->1 (restart), 1->2, 2->goal (Phi(goal) = 0)
    assert paid["potential"] == [0.5, 0.0, -1.5, 0.0, 10.0 - 2.0]
    with pytest.raises(Exception, match="reward"):
        gym_env.BehaviourSequenceEnv(reward="paper")


def test_potential_shaping_keeps_every_episode_discounted_return() -> None:
    """Per episode, G_potential = G_final + gamma^T Phi(s_T) on truncation (telescoping)."""
    gamma = 0.9
    shaped = gym.make(gym_env.ENV_ID, gamma=gamma, max_episode_steps=40)
    final = gym.make(gym_env.ENV_ID, reward="final", max_episode_steps=40)
    rng = np.random.default_rng(3)
    for episode in range(20):
        shaped.reset(seed=episode)
        final.reset(seed=episode)
        g_s = g_f = 0.0
        for t in range(40):
            a = int(rng.integers(7)) if rng.random() < 0.3 else [0, 1, 2, 3, 4, 5, 6, 0][
                shaped.unwrapped._state]
            _, r_s, term, trunc, info = shaped.step(a)
            _, r_f, term_f, _, _ = final.step(a)
            assert term == term_f
            g_s, g_f = g_s + gamma**t * r_s, g_f + gamma**t * r_f
            if term or trunc:
                break
        tail = 0.0 if term else gamma ** (t + 1) * info["progress"]
        assert g_s == pytest.approx(g_f + tail, abs=1e-9)


@pytest.mark.parametrize("high_failure", [False, True])
def test_env_optimum_is_the_task(high_failure: bool) -> None:
    """Exact optimum of the env's MDP (value iteration over (state, progress, attempts left)
    covers every policy, every loop of the stable-state graph included)."""
    from dftseq.worlds.abstract import mdp

    world, horizon, f = pick_place(high_failure=high_failure), gym_env.MAX_EPISODE_STEPS, 7
    correct, never = mdp.correct_policy(world), mdp.completion_forbidden(world)
    for discount in (1.0, 0.99):  # the episode return, and SB3's discounted criterion
        m = mdp.model(world, "potential", 0.99)
        best = mdp.optimal_values(m, horizon, discount)
        scripted = mdp.policy_values(m, correct, horizon, discount)[0, f, 0]
        looping = mdp.optimal_values(m, horizon, discount, forbid=never)[0, f, 0]
        assert scripted == pytest.approx(best[0, f, 0], rel=1e-3)
        assert scripted > looping + 50  # best non-completing policy: ~0.4-4.3
        # with more than L attempts left, the optimal choice is the correct one everywhere
        path = [(7, 0), (0, 1), (1, 2), (2, 3), (3, 4), (4, 5), (5, 6)]
        for t in range(horizon - 7):
            q = mdp._backup(m, best[t + 1], discount)
            for s, k in path:
                assert q[s, k, correct[s, k]] >= q[s, k].max() - 1e-9
                if discount < 1:  # undiscounted, a wasted attempt in F costs nothing
                    assert np.sort(q[s, k])[-2] < q[s, k].max() - 1e-6
    # the paper's step shaping ("task"): the optimum loops (then completes at the end)
    task = mdp.model(world, "task")
    pays = mdp.policy_values(task, correct, horizon)[0, f, 0]
    assert mdp.optimal_values(task, horizon)[0, f, 0] > pays + 40


def test_exact_figures_of_the_docstring() -> None:
    from dftseq.worlds.abstract import mdp

    world, f = pick_place(), 7
    task = mdp.model(world, "task")
    loop = np.zeros((8, 7), dtype=np.int64)
    loop[0], loop[1], loop[2] = 1, 2, 0  # vs -> approach -> orient -> vs ...
    assert mdp.policy_values(task, loop, 200)[0, f, 0] == pytest.approx(123.07, abs=0.01)
    assert mdp.policy_values(task, mdp.correct_policy(world), 200)[0, f, 0] == \
        pytest.approx(106.49, abs=0.01)
    never = mdp.completion_forbidden(world)
    assert mdp.optimal_values(task, 200, forbid=never)[0, f, 0] == pytest.approx(148.42, abs=0.01)
    pot = mdp.model(world, "potential", 0.99)
    assert mdp.policy_values(pot, mdp.correct_policy(world), 200)[0, f, 0] == \
        pytest.approx(99.74, abs=0.01)
    assert mdp.optimal_values(pot, 200, forbid=never)[0, f, 0] == pytest.approx(4.29, abs=0.01)


def test_scripted_policy_out_earns_the_loop_in_the_env() -> None:
    """Sampled through gymnasium.make (default reward) beside the exact expectations."""
    def mean_return(policy: dict[int, int], reward: str, episodes: int = 100) -> float:
        env = gym.make(gym_env.ENV_ID, reward=reward)
        total = 0.0
        for seed in range(episodes):
            obs, _ = env.reset(seed=seed)
            done = False
            while not done:
                obs, r, term, trunc, _ = env.step(policy.get(obs, 0))
                total, done = total + r, term or trunc
        return total / episodes

    correct = {7: 0, 0: 1, 1: 2, 2: 3, 3: 4, 4: 5, 5: 6}
    loop = {7: 0, 0: 1, 1: 2, 2: 0}
    assert mean_return(correct, "potential") > 95 > 0 > mean_return(loop, "potential")
    assert mean_return(loop, "task") > mean_return(correct, "task") + 10


def test_adapter_checks_and_their_messages() -> None:
    """Each refusal names what was given and what is expected; the discount's bounds are
    allowed; a physics task is refused by the adapter."""
    from dftseq.errors import UserError
    from dftseq.worlds.abstract.mdp import REWARDS

    with pytest.raises(UserError, match=r"^give the Gymnasium environment a world or a task, "
                       r"not both$"):
        gym_env.BehaviourSequenceEnv(world=pick_place(), task="pick_place")
    with pytest.raises(UserError, match=rf"^reward='x': expected one of {', '.join(REWARDS)}$"):
        gym_env.BehaviourSequenceEnv(reward="x")
    for gamma in (0.0, 1.0):
        assert gym_env.BehaviourSequenceEnv(gamma=gamma).gamma == gamma
    for gamma in (-0.1, 1.5):
        with pytest.raises(UserError, match=rf"^gamma={gamma!r}: expected a discount in "
                           r"\[0, 1\]$"):
            gym_env.BehaviourSequenceEnv(gamma=gamma)
    with pytest.raises(UserError, match=r"world is 'bullet'; the Gymnasium adapter needs "
                       r"world: abstract$"):
        gym_env.BehaviourSequenceEnv(task="pick_place_bullet")
    env = gym_env.BehaviourSequenceEnv(task="pick_place_high_failure")
    assert not np.array_equal(env.world.fail_prob, pick_place().fail_prob)  # its own world


def test_episode_bookkeeping() -> None:
    """step before reset and after the episode's end is refused; reset's info; time steps
    add up the attempts' durations; a bad action names the space."""
    env = gym_env.BehaviourSequenceEnv(world=chain_world(3, 0.0))
    with pytest.raises(RuntimeError, match=r"^call reset\(\) before step\(\) \(and after an "
                       r"episode ends\)$"):
        env.step(0)
    assert env.reset(seed=1) == (env.world.failure_state, {"time_steps": 0, "progress": 0})
    with pytest.raises(ValueError, match=r"^action 99 not in Discrete\(3\)$"):
        env.step(99)
    total, terminal = 0, False
    for b in env.world.sequence:
        _, _, terminal, truncated, info = env.step(int(b))
        total += info["duration"]
        assert info["time_steps"] == total and not truncated
    assert terminal and total > 0
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(0)


def test_reset_seeds_the_attempts_from_the_gymnasium_stream() -> None:
    """The attempt outcomes use the first four raw words of Gymnasium's seeded generator
    (an independent replay through dynamics.attempt gives the same transitions)."""
    from gymnasium.utils import seeding

    from dftseq.worlds.abstract import dynamics

    world = pick_place()
    env = gym_env.BehaviourSequenceEnv(world=world)
    env.reset(seed=123)
    gen, _ = seeding.np_random(123)
    words = np.array(gen.bit_generator.random_raw(4), dtype=np.uint64)
    arrays = dynamics.world_arrays(world)
    state, progress = world.failure_state, 0
    for b in [0, 1, 2, 3, 4, 5, 6, 0, 1, 2]:
        s2, prog, _, duration, outcome, terminal = dynamics.attempt(*arrays, words, state,
                                                                     progress, b)
        obs, _, term, _, info = env.step(b)
        assert (obs, info["duration"], info["progress"]) == (int(s2), int(duration), int(prog))
        state, progress = int(s2), int(prog)
        if term:
            break
