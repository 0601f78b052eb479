"""Known answers for the youBot's sensor noise (``dftseq.bullet.sensors``) against the same
draws made here from a twin stream, and for the staged situations (``dftseq.bullet.staging``)
by geometry."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dftseq.bullet import dynamics as dyn
from dftseq.bullet import staging
from dftseq.bullet.runner import trial_seeds
from dftseq.bullet.sensors import IR_ANGLES, IR_ORIGINS, SensorNoise
from dftseq.bullet.world import KNOWN, BulletWorld
from dftseq.spec.model import TaskSpec


def _twins(seed: int = 4) -> tuple[np.random.Generator, np.random.Generator]:
    return np.random.default_rng(seed), np.random.default_rng(seed)


def test_noiseless_sensors_return_their_input_and_draw_nothing():
    rng, twin = _twins()
    img = np.arange(12, dtype=np.uint8).reshape(2, 2, 3)
    z, ranges = np.array([0.5, 1.0]), np.array([0.2, 0.4])
    n = SensorNoise()
    assert n.rgb(img, rng) is img and n.depth(z, rng) is z and n.ir(ranges, 0.5, rng) is ranges
    assert rng.random() == twin.random()  # no draw was consumed


def test_pixel_noise_is_rounded_clipped_and_uint8():
    rng, twin = _twins()
    img = np.array([[[0, 128, 255], [10, 250, 3]]], dtype=np.uint8)
    got = SensorNoise(pixel_std=20.0).rgb(img, rng)
    want = np.clip(np.rint(img + twin.normal(0.0, 20.0, img.shape)), 0, 255).astype(np.uint8)
    assert got.dtype == np.uint8 and np.array_equal(got, want)
    assert got[0, 0, 0] == want[0, 0, 0] and not np.array_equal(got, img)


def test_pixel_noise_below_one_grey_level_is_still_drawn():
    rng, twin = _twins(5)
    img = np.full((4, 4, 3), 100, dtype=np.uint8)
    got = SensorNoise(pixel_std=0.8).rgb(img, rng)
    want = np.clip(np.rint(img + twin.normal(0.0, 0.8, img.shape)), 0, 255).astype(np.uint8)
    assert np.array_equal(got, want) and not np.array_equal(got, img)


def test_depth_noise_is_floored_at_zero():
    rng, twin = _twins(9)
    z = np.array([0.01, 0.02, 2.0, 3.0])
    got = SensorNoise(depth_std=0.5).depth(z, rng)
    want = np.maximum(z + twin.normal(0.0, 0.5, z.shape), 0.0)
    np.testing.assert_array_equal(got, want)
    assert (got >= 0).all() and (got == 0).any()  # seed 9 draws one below zero


def test_ir_noise_is_clipped_to_the_range():
    rng, twin = _twins(2)
    r = np.array([0.0, 0.1, 0.49, 0.5])
    got = SensorNoise(ir_std=0.3).ir(r, 0.5, rng)
    want = np.clip(r + twin.normal(0.0, 0.3, r.shape), 0.0, 0.5)
    np.testing.assert_array_equal(got, want)
    assert got.max() <= 0.5 and got.min() >= 0.0


def test_ir_geometry_matches_the_urdf_layout():
    # eight rays, 45 degrees apart, each pointing out of the hull at its origin
    assert IR_ANGLES.shape == (8,) and IR_ORIGINS.shape == (8, 2)
    np.testing.assert_allclose(np.diff(np.unwrap(IR_ANGLES)), math.pi / 4, atol=1e-4)
    for a, o in zip(IR_ANGLES, IR_ORIGINS, strict=True):
        if np.hypot(*o) > 0.2:
            assert np.dot([math.cos(a), math.sin(a)], o) > 0


# ----- staging ---------------------------------------------------------------------------
@pytest.fixture
def world():
    seq = list(KNOWN)
    spec = TaskSpec(name="t", world="bullet", behaviours=seq, sequence=seq, bullet={})
    _, ws, ns = trial_seeds(1, 0)
    w = BulletWorld(spec, ws, ns)
    yield w
    w.close()


def _found(world: BulletWorld) -> float:
    """The output of the visual search's CoS memory ("target found")."""
    eb = world.arch.system.eb(world.arch.searches[0])
    return float(world.arch.sim.output(eb.memory))


def _bearing(world: BulletWorld) -> float:
    pose = world.bot.pose()
    d = world.scene.target_position()[:2] - pose[:2]
    return float(dyn.wrap(math.atan2(d[1], d[0]) - pose[2]))


def test_face_target_turns_in_place_to_the_offset(world):
    start = world.bot.pose()
    staging.face_target(world, offset=0.5)
    pose = world.bot.pose()
    assert np.hypot(*(pose[:2] - start[:2])) < 0.01  # in place
    assert _bearing(world) == pytest.approx(-0.5, abs=0.02)
    np.testing.assert_allclose(world.bot.arm_q(), world.cfg.motion.rest_arm, atol=0.05)
    staging.face_target(world)
    assert _bearing(world) == pytest.approx(0.0, abs=0.02)
    assert _found(world) < 0.5


def test_at_target_puts_the_base_at_grasp_distance_and_remembers_it(world):
    staging.at_target(world, oriented=True)
    pose = world.bot.pose()
    target = world.scene.target_position()
    assert np.hypot(*(target[:2] - pose[:2])) == pytest.approx(
        world.cfg.motion.grasp_distance, abs=0.01)
    assert _bearing(world) == pytest.approx(0.0, abs=0.02)
    assert world.bot.arm_q()[0] == pytest.approx(0.0, abs=0.02)  # platform towards it
    np.testing.assert_array_equal(world.target_estimate, target)
    assert _found(world) > 0.5


def test_at_target_not_oriented_keeps_the_rest_platform(world):
    staging.at_target(world, oriented=False)
    rest = world.cfg.motion.rest_arm[0]
    assert world.bot.arm_q()[0] == pytest.approx(rest, abs=0.02)
