"""Known answers for the world's camera frame and localisation (``BulletWorld._look``): with
the perceptual fields' outputs scripted (every column on), the robot turned to the yellow
block or to the container localises them where they are (ground truth of the nominal
layout), in the odometry's frame; what the fields are fed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dftseq.bullet import world as bw
from dftseq.bullet.runner import trial_seeds
from dftseq.bullet.sensors import SensorNoise
from dftseq.bullet.world import KNOWN, BulletWorld
from dftseq.spec.bullet_section import OdometryNoise
from dftseq.spec.model import TaskSpec

REST = np.array([1.3, 0.0, -0.77, -1.21])
BLOCK = (1.3, 0.4)  # the yellow block_0 of the nominal layout, centre 0.12 high
CONTAINER = (0.0, -1.4)
TO_BLOCK = math.atan2(0.4, 1.3)


class Fields:
    """Scripted perceptual fields: ``on`` columns of both profiles above threshold."""

    def __init__(self, on=slice(None)):
        self.profile = np.zeros(80)
        self.profile[on] = 1.0
        self.fed: dict[str, np.ndarray] = {}

    def set_percept(self, x):
        self.fed["percept"] = x

    def set_deposit_percept(self, x):
        self.fed["deposit"] = x

    def set_heading_input(self, x):
        self.fed["heading"] = x

    def column_profile(self):
        return self.profile

    def deposit_profile(self):
        return self.profile


@pytest.fixture(scope="module")
def world():
    spec = TaskSpec(name="t", world="bullet", behaviours=list(KNOWN), sequence=list(KNOWN),
                    bullet={"randomise": False})
    _, ws, ns = trial_seeds(3, 0)
    w = BulletWorld(spec, ws, ns)
    yield w
    w.close()


@pytest.fixture
def facing(world, monkeypatch):
    """``facing(yaw, binding)``: the robot at the origin turned to ``yaw``, fields scripted."""
    fields = Fields()
    monkeypatch.setattr(world, "arch", fields)
    monkeypatch.setattr(world, "estimates", {})
    monkeypatch.setattr(world.bot, "noise", SensorNoise())
    monkeypatch.setattr(world.bot.odometry, "noise", OdometryNoise())

    def face(yaw, binding):
        world.bot.reset((0.0, 0.0, yaw), REST)
        world.sim.step(2)
        world.binding = world.bindings[binding]
        return fields
    return face


def test_a_frame_feeds_the_fields_and_keeps_the_camera_pose(world, facing):
    fields = facing(TO_BLOCK, 1)
    world._look(None)
    assert world.rgb is world.frame.rgb and world.rgb.shape == (60, 80, 3)
    pos = world.bot.link_pose(world.bot.camera)[0]
    np.testing.assert_allclose(world.eye, pos, atol=1e-12)
    assert fields.fed["percept"].shape == (24, 80) and fields.fed["percept"].max() > 1.0
    assert fields.fed["deposit"].shape == (80,) and fields.fed["deposit"].max() == 0.0
    assert fields.fed["heading"] is world.bearings
    assert world.estimates == {}  # no EB: nothing localised


def test_a_vision_eb_localises_its_block(world, facing):
    facing(TO_BLOCK, 1)
    world._look("approach_target")
    assert set(world.estimates) == {"block_0"}
    p = world.target_estimate
    np.testing.assert_allclose(p[:2], BLOCK, atol=5e-3)
    assert p[2] == pytest.approx(0.12, abs=0.015)


def test_visual_search_localises_the_container_in_view_too(world, facing):
    facing(-math.pi / 2, 0)
    world._look("visual_search")
    assert set(world.estimates) == {"container"}  # the block is behind
    np.testing.assert_allclose(world.container_estimate[:2], CONTAINER, atol=5e-3)


def test_approach_deposit_localises_only_the_container(world, facing):
    facing(-math.pi / 2, 5)
    world._look("approach_deposit")
    np.testing.assert_allclose(world.container_estimate[:2], CONTAINER, atol=5e-3)
    facing(TO_BLOCK, 5)
    world.estimates.clear()
    world._look("approach_deposit")
    assert world.estimates == {}  # the block in view is not its object


def test_other_ebs_localise_nothing(world, facing):
    facing(TO_BLOCK, 3)
    world._look("reach")
    assert world.estimates == {}


def test_no_peak_no_estimate(world, facing):
    fields = facing(TO_BLOCK, 1)
    fields.profile[:] = 0.5  # not above threshold
    world._look("approach_target")
    assert world.estimates == {}


def test_peak_columns_without_the_block_give_no_estimate(world, facing):
    fields = facing(TO_BLOCK, 1)
    world._look("approach_target")
    hit = np.flatnonzero(fields.fed["percept"].max(axis=0) > 0.5)
    assert hit.size > 0 and hit.max() < 79
    fields.profile[:] = 0.0
    fields.profile[hit.max() + 1:] = 1.0  # columns beside the block
    world.estimates.clear()
    world._look("approach_target")
    assert "block_0" not in world.estimates


def test_a_view_cut_by_the_bottom_edge_keeps_the_last_estimate(world, facing, monkeypatch):
    facing(TO_BLOCK, 1)
    monkeypatch.setattr(bw, "cut_by_bottom_edge", lambda mask: True)
    world.target_estimate = np.array([9.0, 9.0, 0.0])
    world._look("approach_target")
    assert world.target_estimate.tolist() == [9.0, 9.0, 0.0]


def test_estimates_are_in_the_odometrys_frame(world, facing):
    facing(TO_BLOCK, 1)
    odo = world.bot.odometry
    odo.noise = OdometryNoise(translation=0.05)  # not exact: the frames may differ
    odo.estimate = odo.estimate + np.array([0.1, -0.2, 0.0])  # believed 10 cm ahead in x
    world._look("approach_target")
    np.testing.assert_allclose(world.target_estimate[:2], (BLOCK[0] + 0.1, BLOCK[1] - 0.2),
                               atol=5e-3)
    pos = world.bot.link_pose(world.bot.camera)[0]
    np.testing.assert_allclose(world.eye, pos + np.array([0.1, -0.2, 0.0]), atol=1e-12)
    np.testing.assert_allclose(world.tcp_position(),
                               world.bot.tcp_position() + np.array([0.1, -0.2, 0.0]),
                               atol=1e-12)


def test_depth_noise_moves_the_estimate_a_little(world, facing):
    facing(TO_BLOCK, 1)
    world._look("approach_target")
    clean = world.target_estimate.copy()
    world.bot.noise = SensorNoise(depth_std=0.02)
    world.bot.noise_rng = np.random.default_rng(1)
    world.estimates.clear()
    world._look("approach_target")
    noisy = world.target_estimate
    assert not np.array_equal(noisy, clean)
    np.testing.assert_allclose(noisy[:2], BLOCK, atol=0.03)
