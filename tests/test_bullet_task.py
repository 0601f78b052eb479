"""The physics world's split (issue 20, item 5): the task's rules without physics, the scene's
named objects and its ground-truth goal check, the robot's senses and noise stream."""

from __future__ import annotations

import numpy as np
import pytest

from dftseq.bullet.attempt import Attempt
from dftseq.bullet.task import RELEASE, Task
from dftseq.bullet.world import KNOWN
from dftseq.spec.bullet_section import BulletSection
from dftseq.spec.model import TaskSpec

SEQ = list(KNOWN)


def spec(**kw) -> TaskSpec:
    return TaskSpec(name="t", world="bullet", behaviours=SEQ, sequence=SEQ, **kw)


def test_task_resets_after_a_failure_and_after_the_deposit_only():
    task = Task(spec())
    ok, failed = Attempt(0, True, False, 5), Attempt(0, False, False, 200, cause="timer")
    assert not task.resets_after(ok, terminal=False)
    assert task.resets_after(ok, terminal=True)
    assert task.resets_after(failed, terminal=False)


def test_task_truncates_the_learners_episode_only_if_failures_end_it():
    failed, ok = Attempt(0, False, True, 1), Attempt(0, True, False, 5)
    assert not Task(spec()).truncated(failed)
    ends = Task(spec(failure={"ends_episode": True}))
    assert ends.truncated(failed) and not ends.truncated(ok)


def test_task_checks_the_goal_after_open_gripper_with_the_spec_settle_ticks():
    task = Task(spec(bullet={"settle_ticks": 9}))
    assert task.release == RELEASE == "open_gripper" and task.settle_ticks == 9
    asked = []

    class Scene:
        def target_in_container(self) -> bool:
            asked.append(1)
            return False

    assert task.deposited(Scene()) is False and asked == [1]


def test_task_reward_follows_the_spec_shaping_and_final_reward():
    task = Task(spec(reward={"final": 50.0, "shaping": {"enabled": True, "step": 2.0}}))
    assert task.outcome(0, Attempt(0, True, False, 1), 0) == (0, 1, 0.0, False)
    assert task.outcome(1, Attempt(1, True, False, 1), 1) == (1, 2, 2.0, False)
    done = Attempt(6, True, False, 1, deposited=True)
    assert task.outcome(6, done, 6) == (6, 0, 50.0, True)


@pytest.fixture
def scene():
    from dftseq.bullet.scene import CONTAINER, Scene
    from dftseq.bullet.sim import Sim

    sim = Sim()
    yield Scene(sim, BulletSection()), CONTAINER
    sim.close()


def test_scene_names_its_blocks_pedestals_and_container(scene):
    sc, container = scene
    cfg = sc.cfg
    assert list(sc.blocks) == [f"block_{i}" for i in range(len(cfg.blocks))]
    assert [b.colour for b in sc.blocks.values()] == [b.colour for b in cfg.blocks]
    assert all(b.support == f"pedestal_{i}" for i, b in enumerate(sc.blocks.values()))
    assert sc.blocks[sc.target].colour == cfg.target_colour
    assert sc.target_support == sc.blocks[sc.target].support
    assert list(sc.containers) == [container]
    assert sc.containers[container].inner == cfg.container.inner


def test_scene_inside_is_the_target_in_container_check(scene):
    sc, container = scene
    sc.reset(np.random.default_rng(0))
    k = sc.layout.container
    other = next(n for n in sc.blocks if n != sc.target)
    assert not sc.inside(sc.target, container) and not sc.target_in_container()
    sc.sim.set_base_pose(other, (k[0], k[1], 0.05))
    assert sc.inside(other, container) and not sc.target_in_container()
    sc.sim.set_base_pose(sc.target, (k[0] + 0.05, k[1], 0.05))
    assert sc.inside(sc.target, container) and sc.target_in_container()
    sc.sim.set_base_pose(sc.target, (k[0] + 0.2, k[1], 0.05))  # beside the box
    assert not sc.inside(sc.target, container)
    np.testing.assert_array_equal(sc.position(sc.target), sc.target_position())


def test_the_robot_owns_its_sensor_noise_stream():
    from dftseq.bullet.runner import trial_seeds
    from dftseq.bullet.sensors import SensorNoise
    from dftseq.bullet.world import BulletWorld

    _, ws, ns = trial_seeds(0, 0)
    w = BulletWorld(spec(), ws, ns)
    try:
        assert w.sensor_noise is w.bot.noise and w.bot.noise == SensorNoise()
        w.sensor_noise = SensorNoise(ir_std=0.05)
        assert w.bot.noise.ir_std == 0.05
        ranges, angles = w.bot.ir_scan(w.cfg.motion.ir_range)
        assert ranges.shape == angles.shape == (8,)
        assert np.all((ranges >= 0.0) & (ranges <= w.cfg.motion.ir_range))
    finally:
        w.close()
