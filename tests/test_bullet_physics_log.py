"""``dftseq.bullet.physics_log``: the benchmark's physics-alone replay of an episode
(issue 19 item 8) reproduces the recorded world exactly, and only with every call."""

from __future__ import annotations

import numpy as np
import pytest

from dftseq.bullet.physics_log import (
    PhysicsLog,
    joint_state,
    record,
    replay,
    stop_recording,
)
from dftseq.bullet.runner import trial_seeds
from dftseq.bullet.world import KNOWN, BulletWorld
from dftseq.spec.model import TaskSpec

SEQ = list(KNOWN)


def _world() -> BulletWorld:
    spec = TaskSpec(name="t", world="bullet", behaviours=SEQ, sequence=SEQ, bullet={})
    _, ws, ns = trial_seeds(3, 0)
    return BulletWorld(spec, ws, ns)


@pytest.fixture(scope="module")
def recorded() -> tuple[PhysicsLog, np.ndarray, np.ndarray]:
    """Visual search and approach target of seed 3, recorded; the end state of the robot
    and of the target block."""
    world = _world()
    start = joint_state(world.sim, world.bot.uid)
    log = record(world.sim)
    world.attempt(0)
    world.attempt(1)
    stop_recording(world.sim)
    end = joint_state(world.sim, world.bot.uid)
    world.close()
    return log, start, end


def test_the_log_holds_the_steps_and_the_motor_commands_but_no_reads(recorded):
    log, _, _ = recorded
    names = {name for name, _, _ in log.calls}
    assert log.steps == sum(1 for n, _, _ in log.calls if n == "stepSimulation") > 100
    assert {"setJointMotorControlArray", "stepSimulation"} <= names
    assert not any(n.startswith("get") for n in names)  # camera, joint and contact reads


def test_replay_into_a_fresh_world_ends_in_the_recorded_state_bit_for_bit(recorded):
    log, start, end = recorded
    assert not np.array_equal(start, end)  # the robot did move
    fresh = _world()
    assert np.array_equal(joint_state(fresh.sim, fresh.bot.uid), start)
    replay(fresh.sim, log)
    assert np.array_equal(joint_state(fresh.sim, fresh.bot.uid), end)
    fresh.close()


def test_a_replay_without_the_motor_commands_ends_elsewhere(recorded):
    log, _, end = recorded
    steps_only = PhysicsLog([c for c in log.calls if c[0] == "stepSimulation"])
    fresh = _world()
    replay(fresh.sim, steps_only)
    assert not np.array_equal(joint_state(fresh.sim, fresh.bot.uid), end)
    fresh.close()


def test_stop_recording_gives_the_world_its_own_client_back():
    world = _world()
    own = world.sim.client
    log = record(world.sim)
    world.sim.step(3)
    assert world.sim.client is not own and log.steps == 3
    stop_recording(world.sim)
    assert world.sim.client is own
    world.sim.step(2)
    assert log.steps == 3
    world.close()
