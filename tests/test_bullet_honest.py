"""The youBot as the paper's closed loop: perception from its own sensors, intention-gated
motors, sensory CoD, a colliding arm that lifts the block (issue 9's acceptance tests)."""

from __future__ import annotations

import numpy as np
import pytest

from dftseq.bullet import staging
from dftseq.bullet.runner import trial_seeds
from dftseq.bullet.scene import Scene
from dftseq.bullet.sim import Sim
from dftseq.bullet.world import KNOWN, BulletWorld
from dftseq.spec.model import TaskSpec

SEQ = list(KNOWN)


def make_world(seed: int = 0, **bullet) -> BulletWorld:
    spec = TaskSpec(name="t", world="bullet", behaviours=SEQ, sequence=SEQ, bullet=bullet)
    _, ws, ns = trial_seeds(seed, 0)
    return BulletWorld(spec, ws, ns)


@pytest.fixture
def world():
    w = make_world()
    yield w
    w.close()


def run(w: BulletWorld, names: list[str]) -> None:
    for name in names:
        a = w.attempt(SEQ.index(name))
        assert a.success, name


class Forbidden:
    """Stands in for ground truth: any read is an error."""

    def __init__(self, what: str) -> None:
        self.what = what

    def __getattr__(self, name: str):
        raise AssertionError(f"ground truth read by the robot: {self.what}.{name}")

    def __call__(self, *args, **kwargs):
        raise AssertionError(f"ground truth read by the robot: {self.what}()")


def test_scripted_episode_deposits_with_every_ground_truth_accessor_raising(monkeypatch):
    # seed 6: seed 5's scene (the container 2.1 m away after a 66-tick search turn) needs
    # 213 ticks of approach deposit since the base brakes to rest before the CoS (issue 19
    # item 4) and ends on the 200-tick timer (docs/bullet.md, the carry)
    w = make_world(seed=6)
    try:
        rewards = []
        monkeypatch.setattr(w.scene, "layout", Forbidden("scene.layout"))
        monkeypatch.setattr(w.scene, "target_position", Forbidden("scene.target_position"))
        monkeypatch.setattr(w.scene, "target_in_container", lambda: rewards.append(1) or True)
        for prop in ("target", "target_support"):
            monkeypatch.setattr(Scene, prop, property(Forbidden(f"scene.{prop}")))
        monkeypatch.setattr(w.sim, "uid", Forbidden("sim.uid"))
        monkeypatch.setattr(w.sim, "base_position", Forbidden("sim.base_position"))
        monkeypatch.setattr(w.sim, "bodies", Forbidden("sim.bodies"))
        run(w, SEQ)
        monkeypatch.undo()
        assert rewards == [1]  # the reward (ground truth) was asked once, at open gripper
        assert w.scene.target_in_container()
    finally:
        w.close()


def test_localisation_error_at_grasp_distance_is_below_1_5_cm():
    errors = []
    for seed in range(4):
        w = make_world(seed=seed)
        try:
            staging.face_target(w)
            w.arch.remember_target()  # the search's CoS memory only: no position given
            run(w, ["approach_target"])
            errors.append(np.linalg.norm(w.target_estimate - w.scene.target_position()))
        finally:
            w.close()
    assert np.median(errors) <= 0.015, errors


def test_every_motor_command_is_zero_while_the_intention_is_below_threshold(world,
                                                                             monkeypatch):
    staging.face_target(world)
    rows = []
    actuate = world.actuate

    def spy(cmd):
        active = world.arch.active
        u = world.arch.sim.activation(world.arch.system.ebs[active].intention) \
            if active is not None else -10.0
        actuate(cmd)
        rows.append((u, world.command.magnitude(), cmd.magnitude()))
    monkeypatch.setattr(world, "actuate", spy)
    run(world, ["visual_search", "approach_target"])
    u, applied, wanted = np.array(rows).T
    assert np.any((u <= 0) & (wanted > 0.1))  # the dynamics wanted to move ...
    assert np.all(applied[u <= 0] == 0.0)  # ... but nothing moved below threshold
    assert applied.max() > 0.2


def test_pulling_the_block_from_the_fingers_mid_transport_fires_the_cod_within_1_s(world):
    staging.at_target(world, oriented=True)
    run(world, ["reach", "close_gripper"])
    state = {"moved": None, "cod": None}
    start = world.bot.pose()[:2].copy()
    cod = world.arch.system.eb("approach_deposit").cod

    def pull(w: BulletWorld) -> None:
        if state["cod"] is None and w.arch.sim.activation(cod) > 0:
            state["cod"] = w.ticks
        if state["moved"] is None and np.hypot(*(w.bot.pose()[:2] - start)) > 0.15:
            state["moved"] = w.ticks
            w.sim.set_base_pose(w.scene.target, (5.0, 5.0, 0.02))  # out of the fingers
    world.observers.append(pull)
    a = world.attempt(SEQ.index("approach_deposit"))
    assert state["moved"] is not None and not a.success and not a.precondition
    assert state["cod"] is not None
    assert (state["cod"] - state["moved"]) * world.tick_dt <= 1.0
    assert a.cause == "grip lost"  # the loss node, not the timer, ended it


def test_failures_name_their_cause_timer_empty_grasp_or_precondition(world):
    world.sim.set_base_pose(world.scene.target, (40.0, 40.0, 0.02))  # nowhere to be seen
    a = world.attempt(SEQ.index("visual_search"))
    # issue 19 item 2: a full turn without the target ends the search before its timer
    assert not a.success and a.cause == "no target in a full turn" and a.ticks < world.timeout
    world.reset()
    a = world.attempt(SEQ.index("close_gripper"))  # nothing between the fingers
    assert not a.success and a.cause == "empty grasp" and a.ticks < world.timeout
    world.reset()
    a = world.attempt(SEQ.index("approach_target"))  # the target was never seen
    assert a.precondition and a.cause == "precondition"


def test_the_block_is_lifted_3_cm_above_its_pedestal_before_transport(world):
    staging.at_target(world, oriented=True)
    run(world, ["reach", "close_gripper"])
    top = world.cfg.blocks[world.scene.target_index].pedestal_height
    start = world.bot.pose()[:2].copy()
    lows = []

    def watch(w: BulletWorld) -> None:
        if np.hypot(*(w.bot.pose()[:2] - start)) > 0.02:  # the base is transporting
            lows.append(w.scene.target_position()[2] - w.cfg.block_size / 2 - top)
    world.observers.append(watch)
    run(world, ["approach_deposit"])
    assert len(lows) > 10 and min(lows) >= 0.03
    assert world.cfg.container.wall_height > top  # dragging could not get it in


def test_every_arm_link_collides_with_a_box_across_it(world):
    bot, c = world.bot, world.sim.client
    links = ["arm_link_0", "arm_link_1", "arm_link_2", "arm_link_3", "arm_link_4",
             "arm_link_5"]
    world.sim.create_box("probe", (0.02, 0.02, 0.02), (9.0, 9.0, 9.0), (1, 1, 1, 1))
    probe = world.sim.uid("probe")
    for name in links:
        com = c.getLinkState(bot.uid, bot.link[name])[0]  # inside the link's shape
        c.resetBasePositionAndOrientation(probe, com, (0, 0, 0, 1))
        c.performCollisionDetection()
        hits = c.getContactPoints(bodyA=bot.uid, bodyB=probe, linkIndexA=bot.link[name])
        assert hits, f"{name} has no collision shape"
    self_hits = c.getContactPoints(bodyA=bot.uid, bodyB=bot.uid)
    assert len(self_hits) == 0  # the rest posture does not touch itself


def test_a_distractor_in_the_container_earns_nothing(world):
    k = world.scene.layout.container
    red = [i for i, b in enumerate(world.cfg.blocks) if b.colour != world.cfg.target_colour][0]
    world.sim.set_base_pose(f"block_{red}", (k[0], k[1], 0.05))
    world.sim.step(60)
    assert not world.scene.target_in_container()
    world.sim.set_base_pose(world.scene.target, (k[0], k[1] + 0.05, 0.05))
    world.sim.step(60)
    assert world.scene.target_in_container()


def test_the_layout_is_redrawn_from_the_trial_seed_at_every_reset():
    a, b = make_world(seed=1), make_world(seed=1)
    try:
        first = a.scene.layout.blocks.copy()
        a.reset()
        b.reset()
        assert not np.allclose(first, a.scene.layout.blocks)
        assert np.array_equal(a.scene.layout.blocks, b.scene.layout.blocks)
        assert np.array_equal(a.scene.layout.container, b.scene.layout.container)
    finally:
        a.close()
        b.close()


def test_pybullet_stays_behind_the_sim_wrapper():
    assert Sim.__module__ == "dftseq.bullet.sim"
