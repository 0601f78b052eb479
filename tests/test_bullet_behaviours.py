"""Each youBot EB, started from a staged situation, reaches its CoS through its dynamics."""

from __future__ import annotations

import numpy as np
import pytest

from dftseq.bullet import behaviours as bh
from dftseq.bullet import dynamics as dyn
from dftseq.bullet import staging
from dftseq.bullet.runner import trial_seeds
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


def attempt(w: BulletWorld, name: str):
    return w.attempt(SEQ.index(name))


def test_visual_search_centres_the_target(world):
    a = attempt(world, "visual_search")
    assert a.success and not a.precondition
    prof = world.profile
    assert prof.max() > 0.5
    centre = (prof.size - 1) / 2
    assert abs(float(np.argmax(prof)) - centre) <= 4
    assert world.arch.found


def test_visual_search_finds_a_target_behind_the_robot(world):
    staging.face_target(world, offset=np.pi)
    assert world.profile.max() < 0.5  # nothing yellow in view
    a = attempt(world, "visual_search")
    assert a.success and a.ticks > 30  # it had to turn round first


def test_approach_target_stops_at_grasp_distance(world):
    staging.face_target(world)
    staging.remember_target(world)
    a = attempt(world, "approach_target")
    assert a.success
    tgt = world.scene.target_position()[:2]
    dist = np.hypot(*(tgt - world.bot.pose()[:2]))
    assert abs(dist - world.cfg.motion.grasp_distance) < 0.04


def test_orient_arm_aligns_the_platform(world):
    staging.at_target(world, oriented=False)
    assert abs(world.bot.arm_q()[0]) > 1.0  # platform turned aside at rest
    a = attempt(world, "orient_arm")
    assert a.success
    p = dyn.world_to_body(world.bot.pose(), world.scene.target_position())
    want = np.arctan2(p[1], p[0] - 0.156)
    assert abs(dyn.wrap(want - world.bot.arm_q()[0])) < 0.03


def test_reach_brings_the_tcp_above_the_target(world):
    staging.at_target(world, oriented=True)
    a = attempt(world, "reach")
    assert a.success
    err = world.bot.tcp_position() - world.scene.target_position()
    assert np.linalg.norm(err[:2]) < 0.012
    assert 0.0 <= err[2] < 0.02


def test_grasp_carry_and_release_chain(world):
    """close gripper, approach deposit, open gripper from the staged reach situation."""
    staging.at_target(world, oriented=True)
    assert attempt(world, "reach").success
    a = attempt(world, "close_gripper")
    assert a.success
    assert world.bot.grip_forces().min() > world.cfg.motion.grip_threshold
    positions = []  # base position after every tick (ground truth, read by the test only)
    world.observers.append(lambda w: positions.append(w.bot.pose()[:2].copy()))
    a = attempt(world, "approach_deposit")
    world.observers.clear()
    assert a.success
    # issue 19 item 4: the base slows down smoothly and is at rest at the CoS (main stopped
    # within a tick: 7.7 m/s^2 in this staged carry at bd89039; 1.0 m/s^2 here)
    v = np.hypot(*np.diff(np.array(positions), axis=0).T) / world.tick_dt
    assert v.max() > 0.4  # it did drive
    assert np.max(-np.diff(v)) / world.tick_dt < 2.5  # m/s^2
    tcp = world.bot.tcp_position()[:2]
    # the goal is DEPOSIT_SHORT short of the container's centre (issue 19: base clearance)
    assert np.linalg.norm(tcp - world.scene.layout.container) < bh.DEPOSIT_SHORT + 0.03
    held = world.scene.target_position()
    assert np.linalg.norm(held[:2] - tcp) < 0.02  # the block came along
    a = attempt(world, "open_gripper")
    assert a.success and a.deposited
    assert world.bot.finger_q().min() > 0.024


def test_open_gripper_is_satisfied_at_the_limits(world):
    a = attempt(world, "open_gripper")
    assert a.success and a.ticks < 40


def blackout(world: BulletWorld, monkeypatch, start: int, ticks: int) -> None:
    """The camera sees black from ``start`` ticks from now, for ``ticks`` ticks."""
    camera_image, t0 = world.bot.camera_image, world.ticks

    def dark(cam):
        frame, eye = camera_image(cam)
        if start <= world.ticks - t0 < start + ticks:
            frame.rgb = np.zeros_like(frame.rgb)
        return frame, eye
    monkeypatch.setattr(world.bot, "camera_image", dark)


@pytest.mark.parametrize("dark,success", [(12, True), (10_000, False)])
def test_approach_target_remembers_the_target_through_a_0_4_s_blackout(world, monkeypatch,
                                                                       dark, success):
    """Issue 19 item 3, in physics: 0.4 s of black camera 10 ticks into the approach is
    bridged by the working memory; a camera that stays black ends the approach with a
    "target memory lost" CoD (not the timer)."""
    staging.face_target(world)
    staging.remember_target(world)
    blackout(world, monkeypatch, 10, dark)
    a = attempt(world, "approach_target")
    assert a.success is success
    if success:
        tgt = world.scene.target_position()[:2]
        dist = np.hypot(*(tgt - world.bot.pose()[:2]))
        assert abs(dist - world.cfg.motion.grasp_distance) < 0.04
    else:
        assert a.cause == "target memory lost" and a.ticks < 100
