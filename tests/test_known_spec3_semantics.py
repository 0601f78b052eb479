"""Known answers for the checks of bound behaviours, deliveries and physics preconditions
(``dftseq.spec.semantics``): every problem as ``(key path, message, hint)``, written out by
hand, for specs that pass pydantic but name what the scene does not have."""

from __future__ import annotations

import yaml

from dftseq.spec import semantics as S
from dftseq.spec.model import TaskSpec

KINDS_HINT = ("declared behaviour kinds: visual_search, approach_target, orient_arm, reach, "
              "close_gripper, approach_deposit, open_gripper")
TWO_BLOCKS = """bullet:
  scene:
    blocks:
      red_block: {colour: red, position: [1.0, 0.2]}
      yellow_block: {colour: yellow, position: [-1.0, 0.2]}
    containers:
      bin: {colour: green, position: [0.0, -0.9]}
      box: {colour: cyan, position: [0.0, 0.9]}
"""


def spec(body: str, scene: str = TWO_BLOCKS, world: str = "bullet") -> TaskSpec:
    return TaskSpec.model_validate(yaml.safe_load(
        f"name: t\nworld: {world}\nagent: neural\n{body}{scene}"))


def test_every_binding_problem_in_order():
    s = spec("""behaviours:
  - visual_search: {target: red_blok}
  - grasp
  - open_gripper: {container: bix}
  - teleport: {target: red_block}
  - reach: {target: red_block, container: bin}
  - approach_deposit: {target: red_block}
  - open_gripper
sequence: [grasp]
""")
    assert list(S._bindings(s)) == [
        (("behaviours", 0, "visual_search", "target"), "'red_blok' is not a declared block",
         "did you mean 'red_block'?"),
        (("behaviours", 1), "'grasp' is not a declared behaviour kind", KINDS_HINT),
        (("behaviours", 2, "open_gripper", "container"), "'bix' is not a declared container",
         "did you mean 'box'?"),
        (("behaviours", 3, "teleport"), "'teleport' is not a declared behaviour kind",
         KINDS_HINT),
        (("behaviours", 4, "reach", "container"), "'reach' takes no container",
         "reach takes: target"),
        (("behaviours", 5, "approach_deposit"),
         "'approach_deposit' does not say which container (the scene has bin, box)",
         "bind it: approach_deposit: {target: ..., container: bin}"),
        (("behaviours", 6), "'open_gripper' does not say which container (the scene has bin, "
         "box)", "bind it: open_gripper: {target: ..., container: bin}"),
    ]


def test_unknown_names_without_a_close_match_list_what_is_declared():
    s = spec("""behaviours:
  - visual_search: {target: zzz, container: qqq}
sequence: [visual_search_zzz]
""")
    assert list(S._bindings(s)) == [
        (("behaviours", 0, "visual_search", "container"), "'visual_search' takes no container",
         "visual_search takes: target"),
        (("behaviours", 0, "visual_search", "target"), "'zzz' is not a declared block",
         "declared blocks: red_block, yellow_block"),
        (("behaviours", 0, "visual_search", "container"), "'qqq' is not a declared container",
         "declared containers: bin, box"),
    ]


def test_no_block_of_the_target_colour_names_the_entry_and_the_first_block():
    s = spec("""behaviours:
  - reach
  - close_gripper: {}
sequence: [reach]
""" + TWO_BLOCKS + "  target_colour: blue\n", scene="")
    msg = ("'{}' acts on the block of bullet.target_colour 'blue', which the scene does not "
           "have")
    assert list(S._bindings(s)) == [
        (("behaviours", 0), msg.format("reach"), "bind it to a block: reach: {target: red_block}"),
        (("behaviours", 1, "close_gripper"), msg.format("close_gripper"),
         "bind it to a block: close_gripper: {target: red_block}"),
    ]


def test_the_abstract_world_checks_bound_entries_after_plain_names():
    s = spec("""behaviours:
  - a
  - b
  - teleport: {target: red_block}
sequence: [a]
""", world="abstract")
    assert list(S._bindings(s)) == [
        (("behaviours", 2, "teleport"), "'teleport' is not a declared behaviour kind",
         KINDS_HINT)]


def test_every_delivery_problem_in_order():
    s = spec("""behaviours:
  - visual_search: {target: red_block}
sequence: [visual_search_red_block]
""", scene=TWO_BLOCKS + """  deliver:
    - {block: red_blok, into: bin}
    - {block: red_block, into: bim}
    - {block: red_block, into: box}
    - {block: zzz, into: qqq}
    - {block: yellow_block, into: bin}
    - {block: yellow_block, into: box}
""")
    at = ("bullet", "deliver")
    assert list(S._deliveries(s)) == [
        ((*at, 0, "block"), "'red_blok' is not a declared block", "did you mean 'red_block'?"),
        ((*at, 1, "into"), "'bim' is not a declared container", "did you mean 'bin'?"),
        ((*at, 2, "block"), "block 'red_block' is delivered twice", None),
        ((*at, 3, "block"), "'zzz' is not a declared block",
         "declared blocks: red_block, yellow_block"),
        ((*at, 3, "into"), "'qqq' is not a declared container", "declared containers: bin, box"),
        ((*at, 5, "block"), "block 'yellow_block' is delivered twice", None),
    ]


def test_a_physics_precondition_naming_itself_or_the_failure():
    s = spec("""behaviours:
  - visual_search: {target: red_block}
  - reach: {target: red_block}
sequence: [visual_search_red_block, reach_red_block]
preconditions:
  reach_red_block: [visual_search_red_block, reach_red_block, failure]
""", scene=TWO_BLOCKS + "  deliver: [{block: red_block, into: bin}]\n")
    need = "in the physics world 'reach_red_block' needs the success of each behaviour listed; "
    hint = ("list the behaviours whose CoS it needs since the last reset (the abstract "
            "world's 'states it may start from' do not carry over)")
    assert list(S._bullet_preconditions(s)) == [
        (("preconditions", "reach_red_block", 1), need + "it cannot need 'reach_red_block'",
         hint),
        (("preconditions", "reach_red_block", 2), need + "it cannot need 'failure'", hint)]


ONE_BOX = """bullet:
  scene:
    blocks:
      red_block: {colour: red, position: [1.0, 0.2]}
    containers:
      bin: {colour: green, position: [0.0, -0.9]}
"""
BEHAVIOURS = """behaviours:
  - visual_search: {target: red_block}
sequence: [visual_search_red_block]
"""
GOAL_HINT = "add bullet.deliver: [{block: ..., into: ...}, ...]"


def test_two_containers_without_a_goal_ask_which_block_goes_where():
    s = spec(BEHAVIOURS, scene=TWO_BLOCKS + "  target_colour: red\n")
    assert list(S._deliveries(s)) == [
        (("bullet", "scene", "containers"), "the scene has 2 containers, so the goal must say "
         "which block goes where", GOAL_HINT)]
    assert list(S._deliveries(spec(BEHAVIOURS, scene=TWO_BLOCKS + "  target_colour: red\n",
                                   world="abstract"))) == []


def test_no_block_of_the_target_colour_without_a_goal_leaves_the_goal_undefined():
    s = spec(BEHAVIOURS, scene=ONE_BOX + "  target_colour: blue\n")
    assert list(S._deliveries(s)) == [
        (("bullet", "target_colour"), "no block has target_colour 'blue', so the goal is "
         "undefined", GOAL_HINT)]
    assert list(S._deliveries(spec(BEHAVIOURS, scene=ONE_BOX + "  target_colour: blue\n",
                                   world="abstract"))) == []
    goal = ONE_BOX + "  target_colour: blue\n  deliver: [{block: red_block, into: bin}]\n"
    assert list(S._deliveries(spec(BEHAVIOURS, scene=goal))) == []
    assert list(S._deliveries(spec(BEHAVIOURS, scene=ONE_BOX + "  target_colour: red\n"))) == []
