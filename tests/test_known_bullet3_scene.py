"""Known answers for the scene (``dftseq.bullet.scene``): the bodies the default ``bullet:``
section builds (names, sizes, colours, masses, poses read back from pybullet), the target,
the layout draws (against a twin random stream), resets and the container check."""

from __future__ import annotations

import colorsys
from dataclasses import FrozenInstanceError

import numpy as np
import pytest

from dftseq.bullet import scene as sc
from dftseq.bullet.scene import Block, Container, Layout, Scene, hue_of
from dftseq.bullet.sim import Sim, pb
from dftseq.spec.bullet_section import BulletSection

YELLOW = (0.95, 0.85, 0.05, 1.0)


@pytest.fixture(scope="module")
def default():
    sim = Sim()
    scene = Scene(sim, BulletSection())
    yield scene
    sim.close()


def _scene(**cfg) -> Scene:
    return Scene(Sim(), BulletSection(**cfg))


def _named(**extra) -> dict:
    return {"scene": {"blocks": {
        "red_block": {"colour": "red", "position": (1.0, 0.0)},
        "blue_block": {"colour": "blue", "position": (0.0, 1.0), "on": "floor", "size": 0.06},
        "cyan_block": {"colour": "cyan", "region": {"x": (2.0, 2.5), "y": (-1.0, -0.5)}},
    }, "containers": {
        "bin": {"position": (-1.0, 0.0), "colour": "green"},
        "box": {"position": (0.0, -1.0), "colour": "orange", "inner": 0.3, "wall_height": 0.2},
    }, "obstacles": [], **extra}}


# ----------------------------------------------------------------------------- constants
def test_colour_table_and_body_colours():
    assert sc.RGB == {
        "yellow": (0.95, 0.85, 0.05), "red": (0.85, 0.08, 0.08), "blue": (0.10, 0.20, 0.90),
        "green": (0.10, 0.75, 0.15), "orange": (0.95, 0.50, 0.05),
        "cyan": (0.05, 0.80, 0.85), "magenta": (0.85, 0.10, 0.80)}
    assert sc.FLOOR == (0.55, 0.55, 0.52, 1.0) and sc.PEDESTAL == (0.85, 0.85, 0.85, 1.0)
    assert sc.OBSTACLE == (0.25, 0.25, 0.27, 1.0) and sc.CONTAINER == "container"


def test_hue_of_named_colours():
    assert hue_of("red") == 0.0
    assert hue_of("yellow") == pytest.approx((0.80 / 0.90) / 6, abs=1e-12)
    assert hue_of("blue") == pytest.approx((4 - 0.10 / 0.80) / 6, abs=1e-12)
    assert hue_of("green") == pytest.approx((2 + 0.05 / 0.65) / 6, abs=1e-12)
    assert hue_of("magenta") == pytest.approx(1 - (0.70 / 0.75) / 6, abs=1e-12)
    assert hue_of("cyan") == colorsys.rgb_to_hsv(0.05, 0.80, 0.85)[0]
    with pytest.raises(KeyError):
        hue_of("grey")


def test_block_and_container_records():
    b = Block("b", "red", "floor")
    assert b.size == 0.04 and (b.name, b.colour, b.support) == ("b", "red", "floor")
    with pytest.raises(FrozenInstanceError):
        b.size = 1.0  # type: ignore[misc]
    k = Container("k", "green", 0.2, 0.1)
    assert (k.inner, k.wall_height) == (0.2, 0.1)
    lay = Layout(np.zeros((1, 2)), np.zeros((0, 2)), np.array([[3.0, 4.0], [5.0, 6.0]]),
                 np.zeros(3))
    assert lay.container.tolist() == [3.0, 4.0]


# ----------------------------------------------------------------------------- bodies
def test_default_scene_bodies_in_creation_order(default):
    assert list(default.sim.bodies) == [
        "floor", "pedestal_0", "block_0", "pedestal_1", "block_1", "pedestal_2", "block_2",
        "obstacle_0", "obstacle_1", "container"]
    assert default.blocks == {
        "block_0": Block("block_0", "yellow", "pedestal_0", 0.04),
        "block_1": Block("block_1", "red", "pedestal_1", 0.04),
        "block_2": Block("block_2", "blue", "pedestal_2", 0.04)}
    assert default.containers == {"container": Container("container", "green", 0.22, 0.13)}


def test_default_bodies_shapes_and_colours(default):
    c, sim = default.sim.client, default.sim
    ped = sim.uid("pedestal_0")
    np.testing.assert_allclose(c.getCollisionShapeData(ped, -1)[0][3], (0.12, 0.12, 0.10),
                               atol=1e-6)
    np.testing.assert_allclose(c.getVisualShapeData(ped)[0][7], sc.PEDESTAL)
    assert c.getDynamicsInfo(ped, -1)[0] == 0.0
    blk = sim.uid("block_0")
    np.testing.assert_allclose(c.getCollisionShapeData(blk, -1)[0][3], (0.04,) * 3, atol=1e-6)
    np.testing.assert_allclose(c.getVisualShapeData(blk)[0][7], YELLOW, atol=1e-6)
    dyn = c.getDynamicsInfo(blk, -1)
    assert dyn[0] == 0.05 and dyn[1] == 1.0
    obs = sim.uid("obstacle_1")
    col = c.getCollisionShapeData(obs, -1)[0]
    assert col[2] == pb.GEOM_CYLINDER
    np.testing.assert_allclose(col[3][:2], (0.30, 0.08), atol=1e-6)
    np.testing.assert_allclose(c.getVisualShapeData(obs)[0][7], sc.OBSTACLE, atol=1e-6)
    box = sim.uid("container")
    # inner 0.22, wall 0.015: outer half 0.125; floor plate 0.015 thick, walls 0.13 high
    np.testing.assert_allclose(c.getCollisionShapeData(box, 0)[0][3], (0.25, 0.25, 0.015),
                               atol=1e-6)
    np.testing.assert_allclose(c.getCollisionShapeData(box, 1)[0][3], (0.015, 0.25, 0.13),
                               atol=1e-6)
    np.testing.assert_allclose(c.getLinkState(box, 1)[4], (0.1175, -1.4, 0.065), atol=1e-6)
    np.testing.assert_allclose(c.getVisualShapeData(box)[0][7], (0.10, 0.75, 0.15, 1.0),
                               atol=1e-6)
    np.testing.assert_allclose(c.getVisualShapeData(sim.uid("floor"))[0][7], sc.FLOOR,
                               atol=1e-6)


def test_default_bodies_start_at_their_nominal_sites(default):
    default.reset(None)
    p = default.position
    np.testing.assert_allclose(p("pedestal_0"), (1.3, 0.4, 0.05), atol=1e-9)
    np.testing.assert_allclose(p("block_0"), (1.3, 0.4, 0.12), atol=1e-9)
    np.testing.assert_allclose(p("block_1"), (0.9, 1.3, 0.12), atol=1e-9)
    np.testing.assert_allclose(p("pedestal_2"), (-1.1, 0.9, 0.05), atol=1e-9)
    np.testing.assert_allclose(p("obstacle_0"), (-0.9, -0.6, 0.15), atol=1e-9)
    np.testing.assert_allclose(p("container"), (0.0, -1.4, 0.0), atol=1e-9)
    np.testing.assert_allclose(default.target_position(), (1.3, 0.4, 0.12), atol=1e-9)


def test_the_target_is_the_block_of_the_target_colour(default):
    assert default.target_index == 0 and default.target == "block_0"
    assert default.target_support == "pedestal_0" and default.half == 0.02
    s = _scene(target_colour="red")
    try:
        assert s.target_index == 1 and s.target == "block_1"
        assert s.target_support == "pedestal_1"
    finally:
        s.sim.close()


def test_named_scene_bodies_sizes_and_target():
    s = _scene(target_colour="blue", **_named())
    try:
        assert list(s.sim.bodies) == ["floor", "red_block_pedestal", "red_block", "blue_block",
                                      "cyan_block_pedestal", "cyan_block", "bin", "box"]
        assert s.target_index == 1 and s.target == "blue_block" and s.half == 0.03
        assert s.sim.client.getNumBodies() == 8 and s.sim.uid("floor") == 0  # no pedestal
        assert s.target_support == "floor" and s.blocks["blue_block"].size == 0.06
        assert s.containers["box"] == Container("box", "orange", 0.3, 0.2)
        np.testing.assert_allclose(s.position("blue_block"), (0.0, 1.0, 0.03), atol=1e-9)
        np.testing.assert_allclose(s.position("cyan_block"), (2.25, -0.75, 0.12), atol=1e-9)
        c = s.sim.client
        np.testing.assert_allclose(c.getCollisionShapeData(s.sim.uid("blue_block"), -1)[0][3],
                                   (0.06,) * 3, atol=1e-6)
        lay = s.nominal()
        assert lay.obstacles.shape == (0, 2)
        np.testing.assert_array_equal(lay.containers, [[-1.0, 0.0], [0.0, -1.0]])
    finally:
        s.sim.close()


def test_a_target_colour_no_block_has_is_the_first_block():
    s = _scene(target_colour="magenta", **_named())
    try:
        assert s.target_index == 0 and s.target == "red_block" and s.half == 0.02
    finally:
        s.sim.close()


# ----------------------------------------------------------------------------- layouts
def test_nominal_layout(default):
    lay = default.nominal()
    np.testing.assert_array_equal(lay.blocks, [[1.3, 0.4], [0.9, 1.3], [-1.1, 0.9]])
    np.testing.assert_array_equal(lay.obstacles, [[-0.9, -0.6], [1.1, -1.2]])
    np.testing.assert_array_equal(lay.containers, [[0.0, -1.4]])
    np.testing.assert_array_equal(lay.robot, [0.0, 0.0, 0.0])
    assert lay.blocks.dtype == np.float64 and lay.robot.dtype == np.float64
    assert default.draw_layout(None).blocks.tolist() == lay.blocks.tolist()


def test_without_randomise_the_layout_is_nominal_and_draws_nothing():
    s = _scene(randomise=False, robot_start=(0.5, -0.5, 1.0))
    try:
        rng, twin = np.random.default_rng(3), np.random.default_rng(3)
        lay = s.draw_layout(rng)
        assert lay.robot.tolist() == [0.5, -0.5, 1.0]
        np.testing.assert_array_equal(lay.blocks, s.nominal().blocks)
        assert rng.random() == twin.random()
    finally:
        s.sim.close()


def test_a_randomised_layout_shuffles_then_jitters_in_this_order(default):
    rng, t = np.random.default_rng(11), np.random.default_rng(11)
    lay = default.draw_layout(rng)
    j, yj = 0.12, 3.1416
    nom = default.nominal()
    blocks = nom.blocks[t.permutation(3)] + t.uniform(-j, j, (3, 2))
    obstacles = nom.obstacles + t.uniform(-j, j, (2, 2))
    containers = nom.containers + t.uniform(-j, j, (1, 2))
    xy = t.uniform(-j, j, 2)
    yaw = t.uniform(-yj, yj)
    np.testing.assert_array_equal(lay.blocks, blocks)
    np.testing.assert_array_equal(lay.obstacles, obstacles)
    np.testing.assert_array_equal(lay.containers, containers)
    np.testing.assert_array_equal(lay.robot, [xy[0], xy[1], yaw])
    assert rng.random() == t.random()  # nothing more drawn


def test_region_blocks_are_drawn_last_and_not_shuffled():
    s = _scene(jitter=0.1, yaw_jitter=0.5, **_named())
    try:
        rng, t = np.random.default_rng(5), np.random.default_rng(5)
        lay = s.draw_layout(rng)
        blocks = np.array([[1.0, 0.0], [0.0, 1.0]])[t.permutation(2)] + t.uniform(-0.1, 0.1,
                                                                                  (2, 2))
        containers = np.array([[-1.0, 0.0], [0.0, -1.0]]) + t.uniform(-0.1, 0.1, (2, 2))
        xy, yaw = t.uniform(-0.1, 0.1, 2), t.uniform(-0.5, 0.5)
        cyan = (t.uniform(2.0, 2.5), t.uniform(-1.0, -0.5))
        np.testing.assert_array_equal(lay.blocks[:2], blocks)
        np.testing.assert_array_equal(lay.blocks[2], cyan)
        np.testing.assert_array_equal(lay.containers, containers)
        np.testing.assert_array_equal(lay.robot, [xy[0], xy[1], yaw])
        assert rng.random() == t.random()
    finally:
        s.sim.close()


def test_without_shuffle_the_blocks_keep_their_sites():
    s = _scene(jitter=0.0, yaw_jitter=0.0, **_named(shuffle=False))
    try:
        rng, t = np.random.default_rng(5), np.random.default_rng(5)
        lay = s.draw_layout(rng)
        np.testing.assert_array_equal(lay.blocks[:2], [[1.0, 0.0], [0.0, 1.0]])
        t.uniform(0, 0, (2, 2)), t.uniform(0, 0, (2, 2)), t.uniform(0, 0, 2), t.uniform(0, 0)
        np.testing.assert_array_equal(lay.blocks[2], (t.uniform(2.0, 2.5), t.uniform(-1.0, -0.5)))
    finally:
        s.sim.close()


# ----------------------------------------------------------------------------- reset
def test_reset_poses_every_body_at_the_drawn_layout(default):
    rng = np.random.default_rng(2)
    lay = default.reset(rng)
    assert default.layout is lay
    p = default.position
    for i in range(3):
        x, y = lay.blocks[i]
        np.testing.assert_allclose(p(f"block_{i}"), (x, y, 0.12), atol=1e-9)
        np.testing.assert_allclose(p(f"pedestal_{i}"), (x, y, 0.05), atol=1e-9)
    for i in range(2):
        np.testing.assert_allclose(p(f"obstacle_{i}"), (*lay.obstacles[i], 0.15), atol=1e-9)
    np.testing.assert_allclose(p("container"), (*lay.containers[0], 0.0), atol=1e-9)
    c = default.sim.client
    assert c.getBasePositionAndOrientation(default.sim.uid("block_0"))[1] == (0, 0, 0, 1)
    default.reset(None)
    np.testing.assert_allclose(p("block_0"), (1.3, 0.4, 0.12), atol=1e-9)


def test_reset_puts_a_moved_block_back_and_stops_it(default):
    default.sim.set_base_pose("block_1", (5.0, 5.0, 1.0), 1.0)
    c = default.sim.client
    c.resetBaseVelocity(default.sim.uid("block_1"), [1, 0, 0], [0, 0, 1])
    default.reset(None)
    np.testing.assert_allclose(default.position("block_1"), (0.9, 1.3, 0.12), atol=1e-9)
    assert c.getBaseVelocity(default.sim.uid("block_1")) == ((0, 0, 0), (0, 0, 0))


def test_reset_of_a_floor_block_moves_no_pedestal():
    s = _scene(randomise=False, **_named())
    try:
        s.sim.set_base_pose("blue_block", (3.0, 3.0, 0.5))
        s.reset(None)
        np.testing.assert_allclose(s.position("blue_block"), (0.0, 1.0, 0.03), atol=1e-9)
        np.testing.assert_allclose(s.position("box"), (0.0, -1.0, 0.0), atol=1e-9)
        np.testing.assert_allclose(s.position("red_block_pedestal"), (1.0, 0.0, 0.05),
                                   atol=1e-9)
        np.testing.assert_allclose(s.position("floor"), (0.0, 0.0, -0.01), atol=1e-12)
    finally:
        s.sim.close()


# ----------------------------------------------------------------------------- goal check
@pytest.mark.parametrize(("xy", "z", "inside"), [
    ((0.0, -1.4), 0.03, True),
    ((0.109, -1.4), 0.03, True),  # inner half width 0.11
    ((0.111, -1.4), 0.03, False),
    ((-0.111, -1.4), 0.03, False),
    ((0.0, -1.4 + 0.109), 0.03, True),
    ((0.0, -1.4 - 0.111), 0.03, False),
    ((0.0, -1.4), 0.149, True),  # rim 0.13 + half block 0.02
    ((0.0, -1.4), 0.151, False),
])
def test_inside_is_within_the_opening_and_below_the_rim(default, xy, z, inside):
    default.reset(None)
    default.sim.set_base_pose("block_0", (*xy, z))
    assert default.inside("block_0", "container") is inside
    assert default.target_in_container() is inside
    default.reset(None)


def test_inside_uses_the_named_container_at_its_layout_site():
    s = _scene(randomise=False, **_named())
    try:
        s.sim.set_base_pose("red_block", (0.0, -1.0 + 0.14, 0.05))  # box: inner 0.3
        assert s.inside("red_block", "box") and not s.inside("red_block", "bin")
        s.sim.set_base_pose("red_block", (0.0, -1.0, 0.215))
        assert s.inside("red_block", "box")
        s.sim.set_base_pose("red_block", (0.0, -1.0, 0.225))  # rim 0.2 + 0.02
        assert not s.inside("red_block", "box")
        s.sim.set_base_pose("red_block", (-1.0, 0.0, 0.05))
        assert s.inside("red_block", "bin") and not s.inside("red_block", "box")
        s.layout.containers[0] = (9.0, 9.0)  # the layout's site counts, not the body's
        assert not s.inside("red_block", "bin")
        s.sim.set_base_pose("blue_block", (-1.0, 0.0, 0.155))  # size 0.06: rim 0.13 + 0.03
        assert not s.inside("blue_block", "bin")
        s.layout.containers[0] = (-1.0, 0.0)
        assert s.inside("blue_block", "bin")
        with pytest.raises(KeyError):
            s.target_in_container()  # no container named "container"
    finally:
        s.sim.close()
