"""Issue 19 items 2 and 4 in physics: the container is re-localised at every range it is seen
at, so a container moved near the deposit is followed (it was frozen below 0.55 m and the
block fell beside it with no CoD); the box localisation on a rendered frame."""

from __future__ import annotations

import numpy as np

from dftseq.bullet import staging
from dftseq.bullet.localise import locate_box
from dftseq.bullet.perception import colour_mask
from dftseq.bullet.runner import trial_seeds
from dftseq.bullet.world import KNOWN, BulletWorld
from dftseq.spec.model import TaskSpec

SEQ = list(KNOWN)


def make_world(seed: int = 0) -> BulletWorld:
    spec = TaskSpec(name="t", world="bullet", behaviours=SEQ, sequence=SEQ,
                    failure={"timeout": 200})
    _, ws, ns = trial_seeds(seed, 0)
    return BulletWorld(spec, ws, ns)


def attempt(w: BulletWorld, name: str):
    return w.attempt(SEQ.index(name))


def view_container(w: BulletWorld, distance: float, side: float) -> np.ndarray:
    """Put the robot ``distance`` (camera to container centre) in front of the container,
    looking ``side`` m beside it; returns the container's centre (ground truth)."""
    centre = w.scene.layout.container
    yaw = 0.3
    eye_ahead = 0.29  # camera_link ahead of the base centre
    u = np.array([np.cos(yaw), np.sin(yaw)])
    n = np.array([-u[1], u[0]])
    base = centre - (distance + eye_ahead) * u + side * n
    w.bot.reset((float(base[0]), float(base[1]), yaw), np.array(w.cfg.motion.rest_arm))
    w.sim.step(4)
    w.sense(frame=True)
    return np.array([*centre, 0.0])


def box_estimate(w: BulletWorld, prior: np.ndarray | None = None) -> np.ndarray | None:
    k = w.scene.sites.container("container")
    cam = w.cfg.camera
    mask = colour_mask(w.rgb, w.container_hue, w.cfg.perception.hue_bins, cam.min_saturation,
                       cam.min_value)
    cols = np.nonzero(mask.any(axis=0))[0]
    return locate_box(w.frame, mask, cols, w.eye, k.inner / 2 + k.wall, k.wall_height, prior)


def test_the_container_is_localised_to_a_centimetre_from_afar_and_close_up():
    w = make_world()
    try:
        for distance in (1.2, 0.7, 0.45, 0.3):
            truth = view_container(w, distance, 0.0)
            est = box_estimate(w)
            assert est is not None, distance
            assert np.hypot(*(est[:2] - truth[:2])) < 0.02, distance
        # the camera right over the near wall: the pixels seen are inside the box, and the
        # known box's near wall is outside the image, so there is no estimate (memory holds)
        for distance in (0.15, 0.12):  # just outside the box; over its near wall
            truth = view_container(w, distance, 0.0)
            assert box_estimate(w, prior=truth) is None, distance
    finally:
        w.close()


def test_a_container_moved_30_cm_near_the_deposit_is_followed_and_the_block_lands_in_it():
    w = make_world(seed=0)
    try:
        staging.at_target(w, oriented=False)
        for name in ("orient_arm", "reach", "close_gripper"):
            assert attempt(w, name).success, name
        moved: list[np.ndarray] = []

        def move(world: BulletWorld) -> None:  # ground truth: the perturbation of the test
            if moved or world.active != "approach_deposit":
                return
            c = world.scene.layout.containers[0]
            d = c - world.bot.pose()[:2]
            if np.hypot(*d) < 0.7:
                side = np.array([-d[1], d[0]]) / np.hypot(*d)
                new = c + 0.3 * side
                world.sim.move_base("container", (*new, 0.0))
                world.scene.layout.containers[0] = new
                moved.append(new)

        w.observers.append(move)
        a = attempt(w, "approach_deposit")
        assert moved and a.success
        assert np.hypot(*(w.container_estimate[:2] - moved[0])) < 0.05
        assert np.hypot(*(w.bot.tcp_position()[:2] - moved[0])) < 0.09  # over the inside
        a = attempt(w, "open_gripper")
        assert a.success and a.deposited
    finally:
        w.close()


def test_the_block_stays_in_the_fingers_through_the_carry_turn():
    """Seed 14's staged carry turns in place to find the container: without the block's
    friction anchor it crept out of the grip during the turn and fell ("grip lost", 240 Hz,
    bench/bench_deposit.py --staged); with it the block is carried and deposited."""
    w = make_world(seed=14)
    try:
        staging.at_target(w, oriented=False)
        for name in ("orient_arm", "reach", "close_gripper", "approach_deposit"):
            assert attempt(w, name).success, name
        gap = np.linalg.norm(w.scene.target_position() - w.bot.tcp_position())
        assert gap < 0.03  # still between the fingers (ground truth)
        a = attempt(w, "open_gripper")
        assert a.success and a.deposited
    finally:
        w.close()
