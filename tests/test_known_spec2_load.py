"""Known answers for loading a task (``dftseq.spec.load``, ``keys``, ``resolved``, ``base``;
issue 21): every error a bad file or ``--set`` gives is one line naming the file, the line and
column, the key path and what was expected, written out here by hand from the input."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
from pydantic import BaseModel

from dftseq.errors import SpecError
from dftseq.spec import load_task, spec_from_text
from dftseq.spec.base import _list_as_tuple
from dftseq.spec.binding import BindArgs
from dftseq.spec.bullet_section import BulletSection, Camera
from dftseq.spec.keys import _field_by_key, allowed_keys, model_at
from dftseq.spec.load import LoadedTask, parse_yaml
from dftseq.spec.model import Failure, Learner, TaskSpec
from dftseq.spec.resolved import dump_resolved, resolved_data

ROOT = Path(__file__).resolve().parents[1]
B = "name: t\nbehaviours: [a, b]\nsequence: [a, b]\n"
TAG_HINT = "task files hold plain mappings, lists and scalars; remove the tag"


def error_of(text: str, overrides: list[str] | None = None) -> SpecError:
    with pytest.raises(SpecError) as info:
        spec_from_text(text, "task.yaml", overrides)
    return info.value


def line_of(e: SpecError) -> tuple:
    return str(e), e.hint, e.file, e.line, e.col, e.key


# ------------------------------------------------------------------ YAML syntax
@pytest.mark.parametrize("text, shown", [
    ("name: t\nx: [1, 2\n",
     "task.yaml:3:1: invalid YAML: expected ',' or ']', but got '<stream end>'"),
    ("name: t\n  bad: indent\n",
     "task.yaml:2:6: invalid YAML: mapping values are not allowed here"),
    ("x: &a 1\ny: *b\n", "task.yaml:2:4: invalid YAML: found undefined alias 'b'"),
    ("a: 1\na: 2\n",
     'task.yaml:2:1: invalid YAML: found duplicate key "a" with value "2" (original value: "1")'),
])
def test_a_syntax_error_is_one_line_with_its_position(text, shown):
    e = error_of(text)
    assert str(e) == shown and e.hint is None and e.key is None


@pytest.mark.parametrize("text, tag, line, col", [
    ("name: t\nx: !custom 5\n", "!custom", 2, 4),
    ("name: t\nx:\n  - !!float 5\n", "!!float", 3, 5),
    ("!!map {name: t}\n", "!!map", 1, 1),
    ("name: t\ny: !<tag:example.com,2000:x> 1\n", "!<tag:example.com,2000:x>", 2, 4),
])
def test_a_tag_is_refused_at_its_position_with_the_hint(text, tag, line, col):
    e = error_of(text)
    shown = tag if not tag.startswith("!<") else tag[2:-1]
    assert line_of(e) == (f"task.yaml:{line}:{col}: invalid YAML: tag {shown} is not allowed",
                          TAG_HINT, "task.yaml", line, col, None)


def test_a_tag_after_the_yaml_core_prefix_is_shown_once():
    e = error_of("x: !<tag:yaml.org,2002:str> tag:yaml.org,2002:y\n")
    assert e.message == "invalid YAML: tag !!str is not allowed"


def test_nesting_too_deep_for_the_parser():
    deep = "".join("  " * i + "a:\n" for i in range(600)) + "  " * 600 + "1\n"
    assert str(error_of(deep)) == "task.yaml: invalid YAML: nested too deeply"
    ok = "".join("  " * i + "a:\n" for i in range(50)) + "  " * 50 + "1\n"
    assert parse_yaml(ok, "f.yaml")["a"]["a"]["a"] is not None


@pytest.mark.parametrize("text, line, col, code", [
    ("name: t\nx: \x07\n", 2, 4, "0007"),
    ("\x00", 1, 1, "0000"),
    ("name: t\n\n  # c\ny: a\x1bb\n", 4, 5, "001b"),
])
def test_a_control_character_is_one_line_with_its_position(text, line, col, code):
    e = error_of(text)
    assert str(e) == (f"task.yaml:{line}:{col}: invalid YAML: unacceptable character "
                      f"#x{code}: special characters are not allowed")
    assert "\n" not in str(e) and e.hint is None


def test_a_document_that_is_not_a_mapping():
    for text in ("- a\n", "5\n", "", "# only a comment\n"):
        e = error_of(text)
        assert str(e) == "task.yaml: a task file must be a YAML mapping of keys to values"


# ------------------------------------------------------------------ pydantic errors
@pytest.mark.parametrize("extra, shown, hint", [
    ("learner: {alpah: 0.1}\n", "task.yaml:4:11: learner.alpah: unknown key",
     "did you mean 'alpha'?"),
    ("learner: {lambda_: 0.5}\n", "task.yaml:4:11: learner.lambda_: unknown key",
     "did you mean 'lambda'?"),
    ("failure: {from_: {}}\n", "task.yaml:4:11: failure.from_: unknown key",
     "did you mean 'from'?"),
    ("failure: {zzzzzz: 1}\n", "task.yaml:4:11: failure.zzzzzz: unknown key",
     "allowed keys: default, anywhere, from, timeout, ends_episode"),
    ("zzzzzz: 1\n", "task.yaml:4:1: zzzzzz: unknown key",
     "allowed keys: name, description, world, agent, behaviours, sequence, failure, "
     "preconditions, durations, reward, learner, exploration, run, log, neural, bullet"),
    ("failure: {anywhere: 5}\n",
     "task.yaml:4:11: failure.anywhere: expected a mapping of keys to values (got 5)", None),
    ("learner: [1]\n", "task.yaml:4:1: learner: expected a mapping of keys to values (got [1])",
     None),
    ("durations: {a: [1]}\n", "task.yaml:4:13: durations.a: too few items: only 1 given", None),
    ("durations: {a: []}\n", "task.yaml:4:13: durations.a: too few items: only 0 given", None),
    ("durations: {a: 7}\n", "task.yaml:4:13: durations.a: expected a list (got 7)", None),
    ("run: {trials: '5'}\n", "task.yaml:4:7: run.trials: Input should be a valid integer "
     "(got '5')", None),
    ("learner: {kind: sarsaa}\n", "task.yaml:4:11: learner.kind: Input should be 'tlearn', "
     "'sarsa' or 'qlambda' (got 'sarsaa')", "did you mean 'sarsa'?"),
    ("learner: {kind: zzzzz}\n", "task.yaml:4:11: learner.kind: Input should be 'tlearn', "
     "'sarsa' or 'qlambda' (got 'zzzzz')", None),
    ("learner: {kind: 5}\n", "task.yaml:4:11: learner.kind: Input should be 'tlearn', "
     "'sarsa' or 'qlambda' (got 5)", None),
])
def test_a_validation_error_in_the_words_of_a_task_file(extra, shown, hint):
    e = error_of(B + extra)
    assert (str(e), e.hint, e.file) == (shown, hint, "task.yaml")


def test_a_missing_key_and_a_bad_name():
    e = error_of("behaviours: [a]\nsequence: [a]\n")  # no line: the key is not in the file
    assert (str(e), e.hint, e.line) == ("task.yaml: name: required key is missing", None, None)
    e = error_of("name: 1x\nbehaviours: [a]\nsequence: [a]\n")
    assert str(e) == ("task.yaml:1:1: name: String should match pattern "
                      "'^[A-Za-z_][A-Za-z0-9_]*$' (got '1x')")
    assert e.hint == "names are letters, digits and '_', and do not start with a digit"


PHYS = "name: t\nworld: bullet\nbehaviours: [visual_search]\nsequence: [visual_search]\n"


@pytest.mark.parametrize("bullet, key, hint", [
    ("{camera: {widht: 5}}", "bullet.camera.widht", "did you mean 'width'?"),
    ("{camera: {zzzzzz: 5}}", "bullet.camera.zzzzzz",
     "allowed keys: width, height, fov, pitch, min_saturation, min_value, idle_every"),
    ("{scene: {blocks: {a: {colour: yellow, position: [0, 0], sise: 1}}}}",
     "bullet.scene.blocks.a.sise", "did you mean 'size'?"),
    ("{blocks: [{colour: yellow, position: [0, 0], zzzz: 1}]}", "bullet.blocks.0.zzzz",
     "allowed keys: colour, position, pedestal_height"),
    ("{deliver: [{block: a, intoo: b}]}", "bullet.deliver.0.intoo", "did you mean 'into'?"),
    ("{scene: {obstacles: [{position: [0, 0], zzzzzz: 1}]}}", "bullet.scene.obstacles.0.zzzzzz",
     "allowed keys: position, radius, height"),
    ("{scene: {blocks: {a: {colour: yellow, region: {x: [0, 1], y: [0, 1], zz: 1}}}}}",
     "bullet.scene.blocks.a.region.zz", "allowed keys: x, y"),
])
def test_an_unknown_key_in_an_item_of_a_list_or_mapping_names_the_items_keys(bullet, key, hint):
    """Sections inside lists and mappings (a block, a named block, a delivery, a region)
    list their own keys, never an empty 'allowed keys: '."""
    e = error_of(PHYS + f"bullet: {bullet}\n")
    assert (e.key, e.message, e.hint, e.line) == (key, "unknown key", hint, 5)


def test_an_unknown_argument_of_a_bound_behaviour_names_the_arguments():
    text = B.replace("behaviours: [a, b]", "behaviours: [{reach: {tgt: x}}, b]")
    e = error_of(text)
    assert (str(e), e.hint) == ("task.yaml:2:23: behaviours.0.reach.tgt: unknown key",
                                "did you mean 'target'?")
    e = error_of(text.replace("tgt", "zzzz"))
    assert (str(e), e.hint) == ("task.yaml:2:23: behaviours.0.reach.zzzz: unknown key",
                                "allowed keys: target, container, name")
    assert list(BindArgs.model_fields) == ["target", "container", "name"]


def test_a_semantic_problem_is_located_in_the_file():
    e = error_of("name: t\nbehaviours: [a, b]\nsequence:\n  - a\n  - q\n")
    assert line_of(e) == ("task.yaml:5:5: sequence.1: 'q' is not a declared behaviour",
                          "declared behaviours: a, b", "task.yaml", 5, 5, "sequence.1")
    e = error_of("name: t\nbehaviours: [alpha, b]\nsequence: [alpha, b]\n"
                 "failure: {anywhere: {alpah: 0.1}}\n")
    assert line_of(e) == ("task.yaml:4:22: failure.anywhere.alpah: 'alpah' is not a declared "
                          "behaviour", "did you mean 'alpha'?", "task.yaml", 4, 22,
                          "failure.anywhere.alpah")


def test_a_section_check_is_its_own_sentence_without_the_section():
    # a model's own check (a value_error of pydantic) names the section, says what is wrong,
    # and does not repeat the whole section as "(got {...})"
    e = error_of("name: t\nworld: bullet\nbehaviours: [a]\nsequence: [a]\n"
                 "bullet: {target_colour: red, blocks: [{colour: blue, position: [1, 1]}]}\n")
    assert line_of(e) == ("task.yaml:5:1: bullet: target_colour 'red' is not the colour of any "
                          "block (blocks: ['blue'])", None, "task.yaml", 5, 1, "bullet")
    e = error_of("name: t\nworld: bullet\nbehaviours: [a]\nsequence: [a]\n"
                 "bullet:\n  scene:\n    blocks:\n      a: {colour: red}\n")
    assert str(e) == ("task.yaml:8:7: bullet.scene.blocks.a: give exactly one of `position` "
                      "and `region`")


# ------------------------------------------------------------------ blamed on --set
def test_an_override_is_named_as_the_place_of_its_error():
    e = error_of(B, ["learner.alpha=2"])
    assert line_of(e) == ("--set learner.alpha=2: learner.alpha: Input should be less than or "
                          "equal to 1 (got 2)", None, "--set learner.alpha=2", None, None,
                          "learner.alpha")
    e = error_of(B + "learner: {alpha: 0.5}\n", [" learner.alpha = 2"])  # spaces round the key
    assert (e.file, e.key, e.line) == ("--set  learner.alpha = 2", "learner.alpha", None)
    e = error_of(B, ["learner=5"])
    assert str(e) == "--set learner=5: learner: expected a mapping of keys to values (got 5)"


def test_an_override_of_a_section_is_blamed_for_a_key_below_it():
    e = error_of(B, ["learner={alpha: 3}"])  # the override wrote learner, the error is below
    assert (e.file, e.key) == ("--set learner={alpha: 3}", "learner.alpha")
    e = error_of(B + "learner: {alpha: 3}\n", ["learner.gamma=0.5", "run.trials=2"])
    assert (e.file, e.key, e.line, e.col) == ("task.yaml", "learner.alpha", 4, 11)


def test_an_override_below_a_missing_key_is_blamed_only_where_the_file_lacks_it():
    # the override created failure.from.zz: blamed; a file with that row is blamed itself
    e = error_of(B, ["failure.from.zz.a=0.5"])
    assert (e.file, e.key) == ("--set failure.from.zz.a=0.5", "failure.from.zz")
    text = B + "failure:\n  from:\n    zz: {b: 0.1}\n"
    e = error_of(text, ["failure.from.zz.a=0.5"])
    assert (e.file, e.key, e.line, e.col) == ("task.yaml", "failure.from.zz", 6, 5)
    # a prefix of the key but not at a dot boundary is another key
    e = error_of(B + "learner: {alpha: 3}\n", ["learner.alph=0.1"])
    assert e.key == "learner.alph" and e.file == "--set learner.alph=0.1"


def test_a_missing_key_is_blamed_on_the_file_not_on_an_unrelated_override():
    e = error_of("behaviours: [a]\nsequence: [a]\n", ["description=x"])
    assert (e.file, e.key, e.line) == ("task.yaml", "name", None)
    e = error_of("behaviours: [a]\nsequence: [a]\n", ["name=1x"])
    assert (e.file, e.key) == ("--set name=1x", "name")


# ------------------------------------------------------------------ load_task
def test_load_task_keeps_the_text_the_path_and_the_overrides(tmp_path):
    task = tmp_path / "t.yaml"
    task.write_text(B)
    got = load_task(task, ["run.trials=3"])
    assert isinstance(got, LoadedTask) and got.path == task and got.text == B
    assert got.overrides == ["run.trials=3"] and got.spec.run.trials == 3
    assert got.sha256 == hashlib.sha256(B.encode()).hexdigest()
    plain = load_task(task)
    assert plain.overrides == [] and plain.spec.run.trials == TaskSpec.model_fields[
        "run"].default_factory().trials
    assert plain.spec == spec_from_text(B, "other.yaml")
    bundled = load_task("pick_place")
    assert bundled.path == (ROOT / "tasks" / "pick_place.yaml").resolve() or (
        bundled.path.name == "pick_place.yaml")


def test_load_task_errors_name_the_file(tmp_path):
    task = tmp_path / "t.yaml"
    task.write_text(B + "learner: {gama: 1}\n")
    with pytest.raises(SpecError) as info:
        load_task(task)
    assert str(info.value) == f"{task}:4:11: learner.gama: unknown key"


# ------------------------------------------------------------------ keys
def test_model_at_follows_names_and_aliases_to_sections_only():
    assert model_at(()) is TaskSpec
    assert model_at(("learner",)) is Learner and model_at(("failure",)) is Failure
    assert model_at(("bullet", "camera")) is Camera
    assert model_at(("bullet",)) is BulletSection
    assert model_at(("run", "trials")) is None  # a number, not a section
    assert model_at(("failure", "from")) is None  # a mapping, not a section
    assert model_at(("zz",)) is None and model_at(("learner", "zz")) is None


def test_model_at_steps_into_the_items_of_lists_and_mappings_of_sections():
    from dftseq.spec.bullet_section import Block
    from dftseq.spec.scene_section import Delivery, Region, SceneBlock, SceneObstacle

    assert model_at(("bullet", "blocks", 0)) is Block
    assert model_at(("bullet", "blocks", "3")) is Block
    assert model_at(("bullet", "scene", "blocks", "a")) is SceneBlock
    assert model_at(("bullet", "scene", "blocks", "a", "region")) is Region  # Region | None
    assert model_at(("bullet", "scene", "obstacles", 1)) is SceneObstacle  # list | None
    assert model_at(("bullet", "deliver", 0)) is Delivery
    assert model_at(("bullet", "blocks")) is None  # the list itself
    assert model_at(("bullet", "scene", "blocks")) is None
    assert model_at(("bullet", "blocks", 0, "colour")) is None  # a value of an item
    assert model_at(("bullet", "blocks", 0, "zz")) is None
    assert model_at(("behaviours", 0)) is None  # a name or a one-key mapping: no section
    assert model_at(("failure", "from", "a")) is None  # a mapping of numbers
    assert model_at(("neural", "log", "trials", 0)) is None
    assert allowed_keys(("bullet", "deliver", 0)) == ["block", "into"]


def test_allowed_keys_are_spelled_as_in_yaml():
    assert allowed_keys(("failure",)) == ["default", "anywhere", "from", "timeout",
                                          "ends_episode"]
    assert allowed_keys(("bullet", "camera")) == ["width", "height", "fov", "pitch",
                                                  "min_saturation", "min_value", "idle_every"]
    assert allowed_keys(())[:6] == ["name", "description", "world", "agent", "behaviours",
                                    "sequence"]
    assert allowed_keys(("behaviours",)) == [] and allowed_keys(("nope",)) == []


def test_field_by_key_takes_the_name_or_the_alias():
    assert _field_by_key(Failure, "from") is Failure.model_fields["from_"]
    assert _field_by_key(Failure, "from_") is Failure.model_fields["from_"]
    assert _field_by_key(TaskSpec, "behaviours") is TaskSpec.model_fields["behaviour_entries"]
    assert _field_by_key(Failure, "fro") is None
    assert model_at(("behaviour_entries",)) is None

    class Two(BaseModel):
        a: int = 0
        b: int = 1

    assert _field_by_key(Two, "b") is Two.model_fields["b"]


# ------------------------------------------------------------------ resolved output
W = " ".join(["abcdefghi"] * 20)


def test_dump_resolved_writes_block_yaml_in_schema_order_under_the_header():
    spec = spec_from_text(B, "t.yaml")
    text = dump_resolved(spec, "made by dftseq\nsecond line")
    lines = text.splitlines()
    assert lines[:8] == ["# made by dftseq", "# second line", "name: t", "description: ''",
                         "world: abstract", "agent: transition", "behaviours:", "- a"]
    assert "failure:\n  default: 1.0\n  anywhere: {}\n  from: {}\n" in text
    assert spec_from_text(text, "spec.resolved.yaml") == spec
    assert dump_resolved(spec).splitlines()[0] == "name: t"
    assert dump_resolved(spec, "") == dump_resolved(spec)


def test_dump_resolved_wraps_at_100_columns():
    fits = spec_from_text(B + f"description: {W[:87]}\n", "t.yaml")  # 100 columns
    line = dump_resolved(fits).splitlines()[1]
    assert line == f"description: {W[:87]}" and len(line) == 100
    wraps = spec_from_text(B + f"description: {W[:88]}\n", "t.yaml")  # 101: wrapped
    lines = dump_resolved(wraps).splitlines()
    assert lines[1:3] == [f"description: {W[:79]} ", "  abcdefgh"]
    assert spec_from_text(dump_resolved(wraps), "r.yaml") == wraps


def test_resolved_data_spells_keys_as_in_yaml():
    data = resolved_data(spec_from_text(B, "t.yaml"))
    assert list(data)[:5] == ["name", "description", "world", "agent", "behaviours"]
    assert "from" in data["failure"] and "lambda" in data["learner"]
    assert data["durations"]["default"] == [20, 120]  # JSON: a list, not a tuple


# ------------------------------------------------------------------ base
def test_a_list_for_a_tuple_field_is_a_tuple():
    assert _list_as_tuple([1, 2]) == (1, 2) and isinstance(_list_as_tuple([1, 2]), tuple)
    assert _list_as_tuple([]) == ()
    assert _list_as_tuple((3,)) == (3,)
    assert _list_as_tuple("ab") == "ab" and _list_as_tuple(None) is None
