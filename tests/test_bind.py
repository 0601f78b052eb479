"""Behaviours bound to objects and scenes in YAML (issue 20, items 1 and 2), without physics:
naming, defaults, errors with file:line and did-you-mean, the resolved scene, the ordered
goal of task.py and the architecture's per-EB wiring."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dftseq.errors import SpecError
from dftseq.spec import load_task, spec_from_text
from dftseq.spec.binding import Binding
from dftseq.spec.bullet_section import BulletSection
from dftseq.spec.model import TaskSpec

ROOT = Path(__file__).resolve().parents[1]
SORT = ROOT / "tasks/sort_two_bullet.yaml"
EXAMPLE = ROOT / "docs/examples/sort_two_bins_bullet.yaml"

HEAD = """name: t
world: bullet
agent: neural
"""
SCENE = """bullet:
  scene:
    blocks:
      red_block: {colour: red, position: [1.0, 0.2]}
      yellow_block: {colour: yellow, region: {x: [-1.1, -0.9], y: [0.1, 0.3]}}
    containers:
      bin: {colour: green, position: [0.0, -0.9]}
"""


def _spec(body: str, scene: str = SCENE) -> TaskSpec:
    return spec_from_text(HEAD + body + scene, "t.yaml")


def _error(body: str, scene: str = SCENE) -> SpecError:
    with pytest.raises(SpecError) as e:
        _spec(body, scene)
    return e.value


# ------------------------------------------------------------------ naming and defaults
def test_plain_names_bind_to_the_target_colour_and_the_one_container():
    spec = load_task(ROOT / "tasks/pick_place_bullet.yaml").spec
    b = spec.bindings()
    assert [x.name for x in b] == [x.kind for x in b] == spec.behaviours
    assert {x.target for x in b} == {"block_0"}  # today's yellow block
    assert {x.container for x in b} == {"container"}
    assert spec.bullet.resolved_scene().block("block_0").colour == "yellow"


def test_bound_entries_are_named_kind_target_unless_named():
    spec = _spec("""behaviours:
  - visual_search: {target: red_block}
  - approach_deposit: {target: red_block, container: bin, name: carry_red}
  - open_gripper: {target: red_block}
sequence: [visual_search_red_block, carry_red, open_gripper_red_block]
""")
    assert spec.behaviours == ["visual_search_red_block", "carry_red", "open_gripper_red_block"]
    assert spec.bindings() == (
        Binding("visual_search_red_block", "visual_search", "red_block", "bin"),
        Binding("carry_red", "approach_deposit", "red_block", "bin"),
        Binding("open_gripper_red_block", "open_gripper", "red_block", "bin"))
    assert spec.bindings()[1].label == "approach_deposit[red_block -> bin]"


def test_sort_two_bullet_has_fourteen_bound_behaviours_and_an_ordered_goal():
    spec = load_task(SORT).spec
    b = spec.bindings()
    assert len(b) == 14 and spec.sequence == spec.behaviours
    assert [x.target for x in b] == ["yellow_block"] * 7 + ["red_block"] * 7
    assert [x.kind for x in b[:7]] == [x.kind for x in b[7:]]
    assert [(d.block, d.into) for d in spec.bullet.deliver] == [
        ("yellow_block", "container"), ("red_block", "container")]


def test_sort_two_is_the_abstract_twin_with_the_same_behaviours():
    twin = load_task(ROOT / "tasks/sort_two.yaml").spec
    spec = load_task(SORT).spec
    assert twin.world == "abstract" and twin.behaviours == spec.behaviours
    assert twin.sequence == spec.sequence
    cal = load_task(ROOT / "tasks/pick_place_bullet_calibrated.yaml").spec
    for block in ("yellow_block", "red_block"):  # the single-block rates, repeated per block
        for state, row in cal.failure.from_.items():
            if state == "failure":
                continue
            mine = twin.failure.from_[f"{state}_{block}"]
            assert {k: mine[f"{k}_{block}"] for k in row} == row


# ------------------------------------------------------------------ errors
@pytest.mark.parametrize("entry, key, hint", [
    ("aproach_target: {target: red_block}", "behaviours.1.aproach_target", "approach_target"),
    ("approach_target: {target: red_blok}", "behaviours.1.approach_target.target", "red_block"),
    ("approach_deposit: {target: red_block, container: bni}",
     "behaviours.1.approach_deposit.container", "bin"),
    ("reach: {target: red_block, container: bin}", "behaviours.1.reach.container", "target"),
    ("reach: {target: red_block, colour: red}", "behaviours.1.reach.colour", "name"),
    ("visual_serch", "behaviours.1", "visual_search"),
])
def test_a_bad_entry_names_line_key_and_a_suggestion(entry, key, hint):
    e = _error(f"""behaviours:
  - visual_search: {{target: red_block}}
  - {entry}
sequence: [visual_search_red_block]
""")
    assert e.key == key and e.line == 6 and hint in (e.hint or "")


def test_an_unknown_delivery_block_is_named_with_a_suggestion():
    e = _error("behaviours: [visual_search]\nsequence: [visual_search]\n",
               SCENE + "  deliver:\n    - {block: yelow_block, into: bin}\n")
    assert e.key == "bullet.deliver.0.block" and "yellow_block" in e.hint


def test_a_named_scene_without_the_target_colour_needs_bound_behaviours():
    scene = SCENE.replace("yellow_block: {colour: yellow", "blue_block: {colour: blue")
    e = _error("behaviours: [visual_search]\nsequence: [visual_search]\n", scene)
    assert e.key == "behaviours.0" and "target_colour" in str(e)


def test_two_containers_need_a_goal_and_named_containers():
    scene = SCENE + "      bin2: {colour: cyan, position: [1.0, -0.9]}\n"
    e = _error("behaviours:\n  - open_gripper: {target: red_block}\n"
               "sequence: [open_gripper_red_block]\n", scene)
    assert "container" in str(e) and e.key == "behaviours.0.open_gripper"


def test_a_physics_precondition_cannot_need_itself_as_an_abstract_list_would():
    e = _error("""behaviours:
  - visual_search: {target: red_block}
  - approach_target: {target: red_block}
sequence: [visual_search_red_block, approach_target_red_block]
preconditions:
  approach_target_red_block: [visual_search_red_block, approach_target_red_block]
""")
    assert e.key == "preconditions.approach_target_red_block.1" and "carry over" in e.hint


def test_the_cli_prints_one_error_line_and_exits_2(tmp_path):
    task = tmp_path / "bad.yaml"
    task.write_text(HEAD + "behaviours:\n  - approach_target: {target: red_blok}\n"
                    "sequence: [approach_target_red_blok]\n" + SCENE)
    r = subprocess.run([sys.executable, "-m", "dftseq", "validate", str(task)],
                       capture_output=True, text=True)
    assert r.returncode == 2
    first = r.stderr.splitlines()[0]
    assert first.startswith(f"error: {task}:5:") and "red_blok" in first
    assert "did you mean 'red_block'?" in r.stderr


# ------------------------------------------------------------------ scenes
def test_an_empty_scene_section_is_todays_scene():
    a, b = BulletSection(), BulletSection.model_validate({"scene": {}})
    assert a.resolved_scene() == b.resolved_scene()
    s = a.resolved_scene()
    assert s.block_names == ["block_0", "block_1", "block_2"]
    assert [x.colour for x in s.blocks] == [x.colour for x in a.blocks]
    assert [x.support for x in s.blocks] == ["pedestal_0", "pedestal_1", "pedestal_2"]
    assert s.container_names == ["container"] and len(s.obstacles) == 2


def test_a_named_scene_resolves_regions_floors_sizes_and_obstacles():
    cfg = BulletSection.model_validate({"scene": {
        "blocks": {"r": {"colour": "red", "region": {"x": [0.0, 1.0], "y": [2.0, 2.0]}},
                   "y": {"colour": "yellow", "position": [1, 1], "on": "floor", "size": 0.03}},
        "containers": {"k": {"colour": "green", "position": [0, -1]}}, "obstacles": []}})
    s = cfg.resolved_scene()
    assert s.block("r").position == (0.5, 2.0) and s.block("r").region == ((0.0, 1.0),
                                                                           (2.0, 2.0))
    assert s.block("y").pedestal_height == 0.0 and s.block("y").support == "floor"
    assert s.block("y").size == 0.03 and s.block("r").size == cfg.block_size
    assert s.obstacles == () and s.container("k").inner == 0.22


@pytest.mark.parametrize("scene, words", [
    ({"blocks": {"a": {"colour": "red", "position": [0, 0]},
                 "b": {"colour": "red", "position": [1, 0]}}}, "colour 'red'"),
    ({"blocks": {"a": {"colour": "red"}}}, "exactly one of"),
    ({"blocks": {"a": {"colour": "red", "position": [0, 0],
                       "region": {"x": [0, 1], "y": [0, 1]}}}}, "exactly one of"),
    ({"blocks": {"a": {"colour": "red", "region": {"x": [1, 0], "y": [0, 1]}}}}, "larger"),
    ({"containers": {"k": {"colour": "green", "position": [0, 0], "wall_height": 0.05}}},
     "wall_height"),
])
def test_an_unusable_scene_is_refused(scene, words):
    with pytest.raises(ValueError, match=words):
        BulletSection.model_validate({"scene": scene})


def test_blocks_in_both_spellings_are_refused():
    with pytest.raises(ValueError, match="not both"):
        BulletSection.model_validate({"blocks": [{"colour": "yellow", "position": [0, 0]}],
                                      "scene": {"blocks": {"a": {"colour": "red",
                                                                 "position": [0, 0]}}}})


@pytest.mark.parametrize("path", [SORT, EXAMPLE, ROOT / "tasks/sort_two.yaml"],
                         ids=lambda p: p.stem)
def test_a_resolved_spec_loads_back_identical(path):
    """spec.resolved.yaml spells out today's scene beside the named one; it must load back
    (demo, evaluate and resume read it)."""
    from dftseq.spec.resolved import dump_resolved

    spec = load_task(path).spec
    again = spec_from_text(dump_resolved(spec), "spec.resolved.yaml")
    assert again == spec and again.bindings() == spec.bindings()


# ------------------------------------------------------------------ the ordered goal
class GoalStub:
    """Ground truth of a scene: which (block, container) pairs hold."""

    def __init__(self, held: set[tuple[str, str]]) -> None:
        self.held = held

    def inside(self, block: str, container: str) -> bool:
        return (block, container) in self.held

    def target_in_container(self) -> bool:
        raise AssertionError("a task with bullet.deliver never asks for the single target")


def test_the_goal_holds_only_when_every_delivery_holds():
    pytest.importorskip("pybullet")
    from dftseq.bullet.task import Task

    task = Task(load_task(EXAMPLE).spec)
    red, yellow = ("red_block", "green_bin"), ("yellow_block", "cyan_bin")
    assert not task.deposited(GoalStub({red})) and not task.misplaced(GoalStub({red}))
    assert task.deposited(GoalStub({red, yellow})) and not task.misplaced(GoalStub({red, yellow}))
    assert task.misplaced(GoalStub({yellow}))  # the second delivery before the first
    assert task.misplaced(GoalStub({("red_block", "cyan_bin")}))  # the wrong bin
    assert not task.misplaced(GoalStub(set()))


def test_a_misplaced_block_ends_the_episode_unrewarded_and_the_goal_pays_the_final():
    pytest.importorskip("pybullet")
    from dftseq.bullet.attempt import Attempt
    from dftseq.bullet.task import Task

    spec = load_task(SORT).spec
    task = Task(spec)
    n = len(spec.behaviours)
    assert task.outcome(13, Attempt(13, True, False, 9, misplaced=True), 5) == (13, 0, 0.0, True)
    assert task.outcome(13, Attempt(13, True, False, 9, deposited=True), 13) == (
        13, 0, 100.0, True)
    # the first delivery is an ordinary correct step: shaping, the episode goes on
    assert task.outcome(6, Attempt(6, True, False, 9), 6) == (6, 7, 1.0, False)
    assert task.failure == n


# ------------------------------------------------------------------ the architecture
def test_every_bound_eb_has_its_own_nodes_and_the_precondition_of_its_own_search():
    pytest.importorskip("pybullet")
    from dftseq.bullet.architecture import Architecture, EBWiring
    from dftseq.bullet.scene import hue_of

    cfg = BulletSection().perception
    red, yellow = hue_of("red"), hue_of("yellow")
    wiring = [EBWiring("visual_search_r", "visual_search", red),
              EBWiring("approach_target_r", "approach_target", red, ("visual_search_r",)),
              EBWiring("visual_search_y", "visual_search", yellow),
              EBWiring("approach_target_y", "approach_target", yellow, ("visual_search_y",))]
    arch = Architecture(wiring, 16, cfg, 50, np.random.SeedSequence(0))
    names = set(arch.node_names)
    for w in wiring:
        assert {f"{w.name}.intention", f"{w.name}.cos", f"{w.name}.cod"} <= names
    assert "approach_target_r.needs.visual_search_r" in names
    assert "approach_target_y.needs.visual_search_y" in names
    assert "approach_target_r.needs.visual_search_y" not in names
    ridge_r = arch.ridge.copy()
    arch.start("visual_search_y")  # the selected EB's block biases the field
    assert np.argmax(arch.ridge[:, 0]) != np.argmax(ridge_r[:, 0])
    assert np.argmax(arch.ridge[:, 0]) == round(yellow * cfg.hue_bins) % cfg.hue_bins


def test_preconditions_of_the_task_replace_the_default_search():
    pytest.importorskip("pybullet")
    from dftseq.bullet.world import wiring

    spec = load_task(SORT).spec
    scene = type("S", (), {"blocks": {n: type("B", (), {"colour": c})() for n, c in
                                      (("yellow_block", "yellow"), ("red_block", "red"))}})()
    w = {x.name: x for x in wiring(spec.bindings(), scene, {})}
    assert w["approach_target_red_block"].needs == ("visual_search_red_block",)
    assert w["reach_yellow_block"].needs == ("visual_search_yellow_block",)
    assert w["close_gripper_red_block"].needs == ()
    pre = {"approach_target_red_block": ["visual_search_red_block", "open_gripper_yellow_block"]}
    w = {x.name: x for x in wiring(spec.bindings(), scene, pre)}
    assert w["approach_target_red_block"].needs == ("visual_search_red_block",
                                                    "open_gripper_yellow_block")


def test_push_and_drop_act_on_the_block_of_the_active_bound_eb():
    from types import SimpleNamespace

    from dftseq.bullet import perturb as pt

    objects = pt.acted_on(load_task(SORT).spec)
    assert objects["approach_target_red_block"] == pt.ActedOn(
        "approach_target", "red_block", "red_block_pedestal", 1)
    assert pt.acted_on(load_task(ROOT / "tasks/pick_place_bullet.yaml").spec)[
        "approach_target"] == pt.ActedOn("approach_target", "block_0", "pedestal_0", 0)

    class Sim:
        def __init__(self) -> None:
            self.pos = {n: np.array([x, 0.0, 0.05]) for n, x in (
                ("red_block", 1.0), ("red_block_pedestal", 1.0), ("yellow_block", -1.0),
                ("yellow_block_pedestal", -1.0))}
            self.moved: list[str] = []

        def base_position(self, name: str) -> np.ndarray:
            return self.pos[name].copy()

        def move_base(self, name: str, xyz) -> None:
            self.moved.append(name)
            self.pos[name] = np.array(xyz, dtype=float)

    layout = SimpleNamespace(blocks=[[-1.0, 0.0], [1.0, 0.0], [0.0, 1.2]], obstacles=[],
                             container=[0.0, -0.9])
    scene = SimpleNamespace(sim=Sim(), target="yellow_block", layout=layout, target_index=0,
                            target_support="yellow_block_pedestal", half=0.02)
    w = SimpleNamespace(active="approach_target_yellow_block", ticks=50, scene=scene,
                        bot=SimpleNamespace(pose=lambda: np.zeros(3)))
    push = pt.Push(np.random.default_rng(0), (1, 1), [], objects)
    push(w)  # an approach of the yellow block: the yellow block and its pedestal move
    assert scene.sim.moved == ["yellow_block_pedestal", "yellow_block"]
    scene.sim.moved.clear()
    push = pt.Push(np.random.default_rng(0), (1, 1), [], objects)
    w.active = "reach_red_block"
    push(w)
    assert scene.sim.moved == [] and push.ticks == 0  # another kind: no count
    w.active = "approach_target_red_block"
    push(w)
    assert scene.sim.moved == ["red_block_pedestal", "red_block"]  # the active EB's block


def test_calibrated_task_keeps_the_bullet_tasks_learner_options():
    """calibrate's abstract task learns as the bullet task does: options that differ from
    their defaults (ε per state, initial values) are copied; the others stay unwritten."""
    from dftseq.bullet.calibration import _learning_lines
    from dftseq.spec import load_task

    sort = _learning_lines(load_task(SORT).spec)
    assert "  per_state: true" in sort and "  decay: 0.99" in sort
    assert "  epsilon_min: 0.05" in sort  # a floor other than the default is copied too
    tuned = load_task(SORT, ["learner.initial_value=2.0", "learner.ties=first"]).spec
    lines = _learning_lines(tuned)
    assert "  initial_value: 2.0" in lines and "  ties: first" in lines
    plain = _learning_lines(load_task(ROOT / "tasks/pick_place_bullet.yaml").spec)
    assert not any(k in line for line in plain for k in ("per_state", "initial_value", "ties"))
