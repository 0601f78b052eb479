"""Known answers for the physics task's sections (``dftseq.spec.bullet_section``,
``scene_section``, ``binding``; issue 21): the resolved scene of both spellings field by field,
every refusal's sentence, the bound behaviours' names, kinds, labels and defaults. Expected
values are written out by hand from the inputs."""

from __future__ import annotations

import pytest
from pydantic import ValidationError

from dftseq.spec.binding import BindArgs, Binding, entry_kind, entry_name, resolve_bindings
from dftseq.spec.bullet_section import BulletSection, OdometryNoise
from dftseq.spec.scene_section import (
    BlockSite,
    ContainerSite,
    ObstacleSite,
    Region,
    ResolvedScene,
    SceneBlock,
    scene_problems,
)


def refusal(model, data) -> list[str]:
    with pytest.raises(ValidationError) as info:
        model.model_validate(data)
    return [e["msg"] for e in info.value.errors()]


# ------------------------------------------------------------------ bullet section
@pytest.mark.parametrize("t, r, on", [(0.0, 0.0, False), (0.03, 0.0, True), (0.0, 0.03, True),
                                      (0.1, 0.2, True)])
def test_odometry_noise_is_on_when_either_part_is_positive(t, r, on):
    assert OdometryNoise(translation=t, rotation=r).on is on


@pytest.mark.parametrize("reset, sensed, expected", [
    ("scene", None, False), ("robot", None, True), ("none", None, True),
    ("scene", True, True), ("robot", False, False), ("none", True, True),
])
def test_deposit_is_sensed_by_default_unless_the_scene_is_reset(reset, sensed, expected):
    cfg = BulletSection.model_validate({"reset": reset, "sensed_deposit": sensed})
    assert cfg.deposit_sensed is expected


def test_todays_scene_resolved_field_by_field():
    cfg = BulletSection.model_validate({
        "block_size": 0.05, "target_colour": "red",
        "blocks": [{"colour": "yellow", "position": [1.0, 2.0]},
                   {"colour": "red", "position": [3.0, 4.0], "pedestal_height": 0.07}],
        "container": {"position": [0.5, -1.0], "colour": "cyan", "inner": 0.3,
                      "wall_height": 0.2, "wall": 0.02},
        "obstacles": [{"position": [9.0, 9.0], "radius": 0.1, "height": 0.4}]})
    s = cfg.resolved_scene()
    assert s.blocks == (
        BlockSite("block_0", "yellow", (1.0, 2.0), None, 0.05, 0.10, "pedestal_0"),
        BlockSite("block_1", "red", (3.0, 4.0), None, 0.05, 0.07, "pedestal_1"))
    assert s.containers == (ContainerSite("container", "cyan", (0.5, -1.0), 0.3, 0.2, 0.02),)
    assert s.obstacles == (ObstacleSite((9.0, 9.0), 0.1, 0.4),)
    assert s.shuffle is True
    assert cfg.target_block == "block_1"


def test_a_named_scene_resolved_field_by_field():
    cfg = BulletSection.model_validate({"block_size": 0.05, "target_colour": "blue", "scene": {
        "blocks": {"r": {"colour": "red", "region": {"x": [0.0, 1.0], "y": [2.0, 3.0]},
                         "pedestal_height": 0.08},
                   "y": {"colour": "yellow", "position": [1, 1], "on": "floor", "size": 0.03},
                   "b": {"colour": "blue", "position": [2, 2], "pedestal_height": 0.09}},
        "containers": {"k": {"colour": "green", "position": [0, -1]},
                       "j": {"colour": "cyan", "position": [1, -1], "inner": 0.3,
                             "wall_height": 0.2, "wall": 0.01}},
        "obstacles": [{"position": [5, 5]}], "shuffle": False}})
    s = cfg.resolved_scene()
    assert s.blocks == (
        BlockSite("r", "red", (0.5, 2.5), ((0.0, 1.0), (2.0, 3.0)), 0.05, 0.08, "r_pedestal"),
        BlockSite("y", "yellow", (1.0, 1.0), None, 0.03, 0.0, "floor"),
        BlockSite("b", "blue", (2.0, 2.0), None, 0.05, 0.09, "b_pedestal"))
    assert s.containers == (ContainerSite("k", "green", (0.0, -1.0), 0.22, 0.13, 0.015),
                            ContainerSite("j", "cyan", (1.0, -1.0), 0.3, 0.2, 0.01))
    assert s.obstacles == (ObstacleSite((5.0, 5.0), 0.08, 0.30),)
    assert s.shuffle is False and cfg.target_block == "b"
    assert isinstance(s.blocks[0].size, float)


def test_scene_obstacles_absent_keep_the_list_and_empty_means_none():
    legacy = BulletSection.model_validate({"obstacles": [{"position": [1, 2]}]})
    assert legacy.resolved_scene().obstacles == (ObstacleSite((1.0, 2.0), 0.08, 0.3),)
    none = BulletSection.model_validate({"scene": {"obstacles": []}})
    assert none.resolved_scene().obstacles == ()
    named = BulletSection.model_validate({"scene": {"obstacles": [{"position": [3, 4]}]}})
    assert named.resolved_scene().obstacles == (ObstacleSite((3.0, 4.0), 0.08, 0.3),)


def test_only_named_containers_keep_todays_blocks():
    cfg = BulletSection.model_validate({"scene": {"containers": {
        "k": {"colour": "cyan", "position": [0, 0]}}}})
    s = cfg.resolved_scene()
    assert s.block_names == ["block_0", "block_1", "block_2"] and s.container_names == ["k"]
    assert cfg.target_block == "block_0"  # yellow, the default target colour


def test_no_block_of_the_target_colour_in_a_named_scene():
    cfg = BulletSection.model_validate({"scene": {"blocks": {
        "r": {"colour": "red", "position": [0, 0]}}}})
    assert cfg.target_block is None


@pytest.mark.parametrize("data, msg", [
    ({"target_colour": "red", "blocks": [{"colour": "blue", "position": [1, 1]}]},
     "target_colour 'red' is not the colour of any block (blocks: ['blue'])"),
    ({"blocks": [{"colour": "yellow", "position": [1, 1]}, {"colour": "yellow",
                                                            "position": [2, 1]}]},
     "target_colour 'yellow' appears on more than one block"),
    ({"container": {"colour": "yellow"}},
     "container colour 'yellow' is also a block's colour; the camera tells them apart by colour"),
    ({"container": {"wall_height": 0.1}},
     "container wall_height 0.1 must exceed the highest pedestal top (0.1): the block must be "
     "lifted"),
    ({"container": {"wall_height": 0.09}, "blocks": [
        {"colour": "yellow", "position": [1, 1], "pedestal_height": 0.05},
        {"colour": "red", "position": [1, 2], "pedestal_height": 0.09}]},
     "container wall_height 0.09 must exceed the highest pedestal top (0.09): the block must be "
     "lifted"),
    ({"container": {"position": [1, 1]}, "scene": {"containers": {"k": {"position": [0, 0]}}}},
     "give the containers either in `container` or in `scene.containers`, not both"),
    ({"blocks": [{"colour": "yellow", "position": [0, 0]}],
      "scene": {"blocks": {"a": {"colour": "yellow", "position": [0, 0]}}}},
     "give the blocks either in `blocks` or in `scene.blocks`, not both"),
    ({"obstacles": [], "scene": {"obstacles": [{"position": [0, 0]}]}},
     "give the obstacles either in `obstacles` or in `scene.obstacles`, not both"),
    ({"scene": {"containers": {"k": {"position": [0, 0], "wall_height": 0.01}}}},
     "container 'k': wall_height 0.01 must exceed the highest pedestal top (0.1): the block "
     "must be lifted"),
    ({"scene": {"blocks": {"a": {"colour": "green", "position": [0, 0]}}}},
     "colour 'green' is used by more than one block or container; the camera tells objects "
     "apart by colour"),
])
def test_every_refusal_of_the_bullet_section(data, msg):
    assert refusal(BulletSection, data) == [f"Value error, {msg}"]


def test_a_lower_wall_than_the_highest_pedestal_is_refused_but_above_it_is_fine():
    ok = {"container": {"wall_height": 0.101}}
    assert BulletSection.model_validate(ok).container.wall_height == 0.101
    BulletSection.model_validate({"container": {"wall_height": 0.06}, "blocks": [
        {"colour": "yellow", "position": [1, 1], "pedestal_height": 0.05}]})


def test_a_default_part_beside_the_other_spelling_is_accepted():
    """spec.resolved.yaml spells out the default blocks, container and obstacles beside a
    named scene: only a part that differs from its default counts as given twice."""
    default = BulletSection()
    data = {"blocks": [b.model_dump() for b in default.blocks],
            "container": default.container.model_dump(),
            "obstacles": [o.model_dump() for o in default.obstacles],
            "scene": {"blocks": {"a": {"colour": "yellow", "position": [0, 0]}},
                      "containers": {"k": {"colour": "green", "position": [0, 1]}},
                      "obstacles": []}}
    cfg = BulletSection.model_validate(data)
    assert cfg.resolved_scene().block_names == ["a"] and cfg._changed("blocks") is False
    assert cfg._changed("container") is False and cfg._changed("obstacles") is False
    moved = BulletSection.model_validate({"obstacles": []})
    assert moved._changed("obstacles") is True and moved._changed("blocks") is False
    assert BulletSection.model_validate({"target_colour": "red"})._changed("target_colour")
    assert not BulletSection()._changed("target_colour")


# ------------------------------------------------------------------ scene section
def test_region_centre_and_order():
    r = Region.model_validate({"x": [0.0, 1.0], "y": [-3.0, 1.0]})
    assert r.centre == (0.5, -1.0)
    assert Region.model_validate({"x": [2, 2], "y": [1, 1]}).centre == (2.0, 1.0)
    assert refusal(Region, {"x": [1, 0], "y": [0, 1]}) == [
        "Value error, region x: minimum 1.0 is larger than maximum 0.0"]
    assert refusal(Region, {"x": [0, 1], "y": [2, 1.5]}) == [
        "Value error, region y: minimum 2.0 is larger than maximum 1.5"]


@pytest.mark.parametrize("site", [{}, {"position": [0, 0], "region": {"x": [0, 1],
                                                                      "y": [0, 1]}}])
def test_a_block_has_exactly_one_site(site):
    assert refusal(SceneBlock, {"colour": "red", **site}) == [
        "Value error, give exactly one of `position` and `region`"]


def _block(name, colour, h=0.1):
    return BlockSite(name, colour, (0.0, 0.0), None, 0.04, h, "floor")


def _box(name, colour, wall=0.13):
    return ContainerSite(name, colour, (0.0, 0.0), 0.22, wall, 0.015)


def test_resolved_scene_lookups():
    s = ResolvedScene((_block("a", "red"), _block("b", "blue")), (_box("k", "green"),
                                                                   _box("j", "cyan")), ())
    assert s.block_names == ["a", "b"] and s.container_names == ["k", "j"]
    assert s.block("b").colour == "blue" and s.container("j").colour == "cyan"
    assert s.block_of_colour("red") == "a" and s.block_of_colour("yellow") is None
    assert ResolvedScene((), (), ()).shuffle is True


def test_scene_problems_every_problem_in_order():
    s = ResolvedScene((_block("a", "red", 0.05), _block("b", "blue", 0.09)),
                      (_box("k", "red", 0.09), _box("j", "blue", 0.1), _box("m", "cyan", 0.08)),
                      ())
    assert scene_problems(s) == [
        "colour 'blue' is used by more than one block or container; the camera tells objects "
        "apart by colour",
        "container 'k': wall_height 0.09 must exceed the highest pedestal top (0.09): the block "
        "must be lifted",
        "container 'm': wall_height 0.08 must exceed the highest pedestal top (0.09): the block "
        "must be lifted"]


def test_scene_problems_none_and_a_scene_without_blocks():
    assert scene_problems(ResolvedScene((_block("a", "red"),), (_box("k", "green"),), ())) == []
    # no block: the highest top is the floor (0), every positive wall is fine
    assert scene_problems(ResolvedScene((), (_box("k", "green", 0.001),), ())) == []
    assert scene_problems(ResolvedScene((_block("a", "red", 0.0),),
                                        (_box("k", "green", 0.001),), ())) == []


# ------------------------------------------------------------------ binding
def test_entry_names_and_kinds():
    assert entry_name("reach") == "reach" and entry_kind("reach") == ("reach", BindArgs())
    bound = {"reach": BindArgs(target="red_block")}
    assert entry_name(bound) == "reach_red_block"
    assert entry_kind(bound) == ("reach", BindArgs(target="red_block"))
    assert entry_name({"reach": BindArgs(target="r", name="grab")}) == "grab"
    assert entry_name({"open_gripper": BindArgs(container="bin")}) == "open_gripper"
    assert entry_name({"reach": BindArgs()}) == "reach"


def test_binding_labels():
    assert Binding("x", "reach", "r", "bin").label == "reach[r]"
    assert Binding("x", "approach_deposit", "r", "bin").label == "approach_deposit[r -> bin]"
    assert Binding("x", "open_gripper", "r", "bin").label == "open_gripper[r -> bin]"
    assert Binding("x", "close_gripper", "r", "bin").label == "close_gripper[r]"


def test_resolve_bindings_fills_in_the_target_block_and_the_first_container():
    cfg = BulletSection.model_validate({"target_colour": "red", "scene": {
        "blocks": {"y": {"colour": "yellow", "position": [0, 0]},
                   "r": {"colour": "red", "position": [1, 0]}},
        "containers": {"k": {"colour": "green", "position": [0, 1]},
                       "j": {"colour": "cyan", "position": [1, 1]}}}})
    got = resolve_bindings(["reach", {"reach": BindArgs(target="y")},
                            {"open_gripper": BindArgs(container="j", name="drop")}], cfg)
    assert got == (Binding("reach", "reach", "r", "k"), Binding("reach_y", "reach", "y", "k"),
                   Binding("drop", "open_gripper", "r", "j"))


def test_resolve_bindings_without_a_block_of_the_target_colour():
    cfg = BulletSection.model_validate({"scene": {"blocks": {
        "r": {"colour": "red", "position": [1, 0]}}}})
    assert resolve_bindings(["reach"], cfg) == (Binding("reach", "reach", "", "container"),)
    assert resolve_bindings([], cfg) == ()
