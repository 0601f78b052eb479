"""Known answers for the spec package (issue 21, from mutmut's survivors): every semantic
problem's key path, message and hint; the input limits exactly at and one past their bounds;
``--set`` parsing, paths and hints; ``line:col`` of key paths. Expected texts and positions
are written out by hand from the inputs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from ruamel.yaml import YAML

from dftseq.errors import SpecError
from dftseq.spec import limits, semantics, spec_from_text
from dftseq.spec.arrays import names, step_rewards
from dftseq.spec.bundled import bundled_tasks, describe, resolve_task
from dftseq.spec.locate import contains, locate, to_plain
from dftseq.spec.model import TaskSpec
from dftseq.spec.overrides import apply_overrides, parse_value, split_override
from dftseq.spec.schema import json_schema, schema_text

BASE = {"name": "tiny", "behaviours": ["a", "b", "c"], "sequence": ["a", "b", "c"]}


def spec(**changes) -> TaskSpec:
    return TaskSpec.model_validate({**BASE, **changes}, by_alias=True, by_name=False)


def problems(**changes) -> list[tuple]:
    return list(semantics.problems(spec(**changes)))


def error_of(text: str, overrides: list[str] | None = None) -> SpecError:
    with pytest.raises(SpecError) as info:
        spec_from_text(text, "task.yaml", overrides)
    return info.value


# ------------------------------------------------------------------------ semantics
def test_a_valid_spec_has_no_problem():
    assert problems() == []


def test_reserved_and_twice_declared_behaviours():
    got = problems(behaviours=["a", "failure", "a", "b", "c"], sequence=["a", "b", "c"])
    assert got[:2] == [(("behaviours", 1), "'failure' is reserved for the failure state", None),
                       (("behaviours", 2), "behaviour 'a' is declared twice", None)]


def test_an_undeclared_sequence_item_names_its_index_and_the_close_match():
    got = problems(sequence=["a", "bb", "zzz"])
    assert got == [(("sequence", 1), "'bb' is not a declared behaviour", "did you mean 'b'?")]
    got = problems(sequence=["a", "qqqq"])
    assert got == [(("sequence", 1), "'qqqq' is not a declared behaviour",
                    "declared behaviours: a, b, c")]


def test_a_state_with_two_successors_is_named_with_both_items():
    got = problems(behaviours=["a", "b", "c"], sequence=["a", "b", "a", "c"])
    assert got == [(("sequence", 3),
                    "state 'a' is followed by 'b' (item 1) and by 'c' (item 3): a memoryless "
                    "policy over stable states cannot learn this",
                    "make each state of the sequence have one correct successor")]
    # the failure state is the first item's predecessor: a repeat of the first item is fine
    # only while its successor is the same
    assert problems(sequence=["a", "b", "a", "b"]) == []


def test_failure_names_are_checked_per_row_and_cell():
    got = problems(failure={"anywhere": {"x": 0.1},
                            "from": {"zz": {"a": 0.1}, "a": {"q": 0.2, "b": 0.1}}})
    assert got == [
        (("failure", "anywhere", "x"), "'x' is not a declared behaviour",
         "declared behaviours: a, b, c"),
        (("failure", "from", "zz"), "'zz' is not a declared state",
         "declared states: a, b, c, failure"),
        (("failure", "from", "a", "q"), "'q' is not a declared behaviour",
         "declared behaviours: a, b, c"),
    ]


def test_preconditions_names_empty_lists_and_states():
    got = problems(preconditions={"x": ["a"], "b": [], "c": ["a", "nope"]})
    assert got == [
        (("preconditions", "x"), "'x' is not a declared behaviour",
         "declared behaviours: a, b, c"),
        (("preconditions", "b"), "needs at least one state to start from", None),
        (("preconditions", "c", 1), "'nope' is not a declared state",
         "declared states: a, b, c, failure"),
    ]


def test_duration_ranges_at_and_past_the_timeout():
    fail = {"timeout": 50}
    assert problems(failure=fail, durations={"default": [1, 49]}) == []
    assert problems(failure=fail, durations={"default": [1, 50]}) == [
        (("durations", "default"), "maximum 50 must be shorter than failure.timeout (50)",
         None)]
    assert problems(failure=fail, durations={"default": [10, 10], "a": [9, 8]}) == [
        (("durations", "a"), "minimum 9 is larger than maximum 8", None)]
    assert problems(failure=fail, durations={"default": [1, 2], "zz": [1, 2]}) == [
        (("durations", "zz"), "'zz' is not a declared behaviour",
         "declared behaviours: a, b, c, default")]


def test_the_built_in_duration_must_be_shorter_than_the_timeout():
    # DEFAULT_DURATION = (20, 120): a timeout of 121 fits it, 120 does not
    assert problems(failure={"timeout": 121}, durations={"a": [1, 2]}) == []
    got = problems(failure={"timeout": 120}, durations={"a": [1, 2]})
    assert got == [(("durations",), "b, c take the built-in [20, 120], which is not shorter "
                    "than failure.timeout (120)",
                    "add durations.default or a range for each behaviour")]
    # every behaviour listed, or a default given: nothing takes the built-in range
    assert problems(failure={"timeout": 120},
                    durations={"a": [1, 2], "b": [1, 2], "c": [1, 2]}) == []


def test_a_failing_precondition_pair_is_a_contradiction_unless_it_always_fails():
    base = {"preconditions": {"b": ["a", "failure"]}}
    got = problems(**base, failure={"from": {"c": {"b": 0.5}}})
    assert got == [(("failure", "from", "c", "b"),
                    "'b' has a precondition (a, failure) that 'c' does not meet, so it always "
                    "fails from there", "drop this pair or add the state to the precondition")]
    assert problems(**base, failure={"from": {"c": {"b": 1.0}}}) == []
    assert problems(**base, failure={"from": {"a": {"b": 0.5}}}) == []


def test_the_event_log_is_refused_only_for_the_abstract_neural_agent():
    got = problems(agent="neural", log={"events": True})
    assert [(p[0], p[1]) for p in got] == [
        (("log", "events"), "the neural agent writes no transition event log")]
    assert got[0][2] == ("its logged trials' transitions are in fields/timeline "
                         "(neural.log.trials, neural.log.timeline); use agent: transition for "
                         "events/transitions")
    assert problems(agent="neural", log={"events": False}) == []
    assert problems(agent="transition", log={"events": True}) == []


# ------------------------------------------------------------------------ limits
def nested(n: int):
    data: object = 1
    for _ in range(n):
        data = [data]
    return data


def test_depth_limit_exactly_at_and_one_past_it():
    limits.check_overridden(nested(limits.MAX_DEPTH), "f")  # the scalar sits at depth 32
    with pytest.raises(SpecError) as err:
        limits.check_overridden(nested(limits.MAX_DEPTH + 1), "f")
    assert err.value.message == "nested deeper than 32 levels" and err.value.file == "f"


def test_node_limit_exactly_at_and_one_past_it():
    limits.check_overridden([0] * (limits.MAX_NODES - 1), "f")  # the list itself is a node
    with pytest.raises(SpecError) as err:
        limits.check_overridden([0] * limits.MAX_NODES, "f")
    assert err.value.message == "more than 100,000 values (aliases expanded)"
    assert err.value.hint == "an alias (*name) repeats its anchor's whole content"


def test_dict_children_are_counted_too():
    limits.check_overridden({"k": nested(limits.MAX_DEPTH - 1)}, "f")
    with pytest.raises(SpecError):
        limits.check_overridden({"k": nested(limits.MAX_DEPTH)}, "f")


def test_flow_depth_at_the_limit_and_the_position_one_past_it():
    limits.check_flow_depth("[" * 32 + "]" * 32, "f")
    with pytest.raises(SpecError) as err:
        limits.check_flow_depth("a: 1\nx: " + "{" * 33, "f")
    e = err.value
    assert (e.message, e.file, e.line, e.col) == ("nested deeper than 32 levels", "f", 2, 36)


def test_flow_depth_closing_brackets_and_mixed_kinds():
    limits.check_flow_depth("[{" * 16 + "}]" * 16 + "[" * 32, "f")  # closed before
    limits.check_flow_depth("]]]]" + "[" * 32, "f")  # depth never goes below 0
    with pytest.raises(SpecError):
        limits.check_flow_depth("[" * 20 + "]" + "[" * 14, "f")  # 20 - 1 + 14 = 33
    limits.check_flow_depth("[" * 20 + "]" + "[" * 13, "f")  # 32


@pytest.mark.parametrize("text", [
    'x: "' + "[" * 40 + '"',  # inside a double-quoted scalar
    "x: '" + "[" * 40 + "'",  # inside a single-quoted scalar
    "x: 1 # " + "[" * 40,  # in a comment after a value (a bug found here: fixed)
    "x: 1\t#" + "[" * 40,
    "# " + "[" * 40 + "\ny: 2",
    'x: "\\"' + "[" * 40 + '"',  # an escaped quote does not end the scalar
    "x: [a, '" + "[" * 40 + "']",
])
def test_brackets_in_quotes_and_comments_do_not_count(text):
    limits.check_flow_depth(text, "f")


@pytest.mark.parametrize("text", [
    "x: a#" + "[" * 33,  # '#' not after a blank starts no comment
    "x: a'" + "[" * 33,  # a quote inside a plain scalar starts no quoted scalar
    "# c\n" + "[" * 33,  # a comment ends at its line's end
    "x: '[' \n" + "[" * 33,  # a closed quote
    'x: "\\\\"' + "[" * 33,  # an escaped backslash, then the quote closes
])
def test_brackets_outside_quotes_and_comments_count(text):
    with pytest.raises(SpecError, match="nested deeper than 32"):
        limits.check_flow_depth(text, "f")


def test_a_task_file_at_the_size_limit_is_read_and_one_byte_more_is_refused(tmp_path):
    path = tmp_path / "t.yaml"
    path.write_bytes(b"#" * limits.MAX_FILE_BYTES)
    assert len(limits.read_task_text(path)) == limits.MAX_FILE_BYTES
    path.write_bytes(b"#" * (limits.MAX_FILE_BYTES + 1))
    with pytest.raises(SpecError) as err:
        limits.read_task_text(path)
    assert err.value.message == f"task file {path} is larger than 1024 KiB"
    assert err.value.hint == "a task file is a short YAML mapping"


def test_unreadable_task_files_say_why(tmp_path):
    with pytest.raises(SpecError) as err:
        limits.read_task_text(tmp_path / "none.yaml")
    assert err.value.message == f"task file not found: {tmp_path / 'none.yaml'}"
    assert err.value.hint == "check the path"
    path = tmp_path / "bad.yaml"
    path.write_bytes(b"name: x\n\xff")
    with pytest.raises(SpecError) as err:
        limits.read_task_text(path)
    assert err.value.message == (f"cannot read task file {path}: not UTF-8 text "
                                 "(invalid start byte at byte 8)")
    with pytest.raises(SpecError) as err:
        limits.read_task_text(tmp_path)  # a directory
    assert err.value.message == f"cannot read task file {tmp_path}: Is a directory"


def test_a_task_file_is_read_at_most_one_byte_past_the_limit(tmp_path, monkeypatch):
    """``/dev/zero`` or a huge file is never read whole: one read of MAX_FILE_BYTES + 1."""
    asked = []

    class Endless:
        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def read(self, n=-1):
            asked.append(n)
            assert n is not None and n > 0, "an unbounded read"
            return b"#" * n

    monkeypatch.setattr("builtins.open", lambda *a, **k: Endless())
    with pytest.raises(SpecError, match="larger than 1024 KiB"):
        limits.read_task_text(tmp_path / "zero")
    assert asked == [limits.MAX_FILE_BYTES + 1]


def test_plain_tree_positions_of_bad_keys_and_values():
    e = error_of("name: t\nlearner:\n  alpha: 0.1\n  3: x\n")
    assert (e.message, e.line, e.col) == ("keys must be strings (got int 3)", 4, 3)
    assert e.hint == "quote the key"
    e = error_of("name: t\nrun:\n  seed: 2020-01-02\n")
    assert (e.message, e.line, e.col) == ("unsupported YAML value of type date", 3, 9)
    e = error_of("name: t\nitems:\n  - 1\n  - 2001-01-01\n")
    assert (e.line, e.col) == (4, 5)


def test_plain_tree_returns_plain_types():
    doc = YAML(typ="rt").load("a: {b: [1, 2.5, x, true, null]}\n")
    out = limits.plain_tree(doc, "f")
    assert out == {"a": {"b": [1, 2.5, "x", True, None]}}
    b = out["a"]["b"]
    assert [type(v) for v in b] == [int, float, str, bool, type(None)]
    assert type(out) is dict and type(out["a"]) is dict and type(b) is list


def test_a_tag_is_named_with_its_position():
    for text, tag in (("a: !custom {x: 1}\n", "!custom"), ("a: !x [1]\n", "!x")):
        with pytest.raises(SpecError) as err:
            limits.plain_tree(YAML(typ="rt").load(text), "f")
        assert err.value.message == f"invalid YAML: tag {tag} is not allowed"
        assert (err.value.line, err.value.col) == (1, 4)
        assert err.value.hint.startswith("task files hold plain mappings")


# ------------------------------------------------------------------------ --set
def test_split_override_errors_name_the_override():
    with pytest.raises(SpecError) as err:
        split_override("learner.alpha")
    e = err.value
    assert (e.message, e.hint, e.file) == ("expected KEY.PATH=VALUE, got 'learner.alpha'",
                                           "for example --set learner.alpha=0.1", "--set")
    with pytest.raises(SpecError) as err:
        split_override(" =1")
    assert (err.value.message, err.value.file) == ("empty key", "--set  =1")
    with pytest.raises(SpecError) as err:
        split_override("learner..alpha=1")
    e = err.value
    assert (e.message, e.file) == ("empty segment in key path 'learner..alpha'",
                                   "--set learner..alpha=1")
    assert e.hint == "key paths are names joined by single dots, e.g. learner.alpha"


def test_a_bad_value_names_its_whole_override():
    with pytest.raises(SpecError) as err:
        split_override("learner.alpha=[1")
    assert (err.value.message, err.value.file) == ("cannot parse value '[1'",
                                                   "--set learner.alpha=[1")
    with pytest.raises(SpecError) as err:
        split_override("x=" + "[" * 33)
    assert (err.value.file, err.value.col) == ("--set x=" + "[" * 33, 33)


def test_a_set_value_is_read_by_the_safe_loader_as_plain_data():
    for text in ("!foo bar", "!!python/object:os.system x", "!!python/name:os.system"):
        with pytest.raises(SpecError, match="cannot parse value"):  # a tag: never kept
            parse_value(text, "k=" + text)
    got = parse_value("{a: [1, 2.5]}", "k")
    assert type(got) is dict and type(got["a"]) is list and type(got["a"][1]) is float


def test_split_override_strips_segments_and_keeps_later_equals_signs():
    assert split_override(" learner . alpha =0.5") == (["learner", "alpha"], 0.5)
    assert split_override("name=a=b") == (["name"], "a=b")


def test_a_bad_value_is_quoted_and_cut_at_80_characters():
    with pytest.raises(SpecError) as err:
        parse_value("[" + "x" * 100, "k=[...")
    assert err.value.message == f"cannot parse value {('[' + 'x' * 100)[:80]!r}"
    assert err.value.file == "--set k=[..."
    with pytest.raises(SpecError, match="nested deeper than 32"):
        parse_value("[" * 33, "k")


def test_apply_overrides_creates_and_replaces_sections():
    data = {"run": 5, "learner": {"alpha": 0.5}}
    out = apply_overrides(data, ["run.seed=3", "learner.gamma=0.25", "failure.from.a.b=0.5"])
    assert out == {"run": {"seed": 3}, "learner": {"alpha": 0.5, "gamma": 0.25},
                   "failure": {"from": {"a": {"b": 0.5}}}}
    assert data == {"run": 5, "learner": {"alpha": 0.5}}  # the input is left alone


def test_an_unknown_override_key_is_named_with_a_hint_or_none():
    with pytest.raises(SpecError) as err:
        apply_overrides({}, ["learner.alpah=1"])
    e = err.value
    assert (e.message, e.hint, e.file, e.key) == (
        "unknown key", "did you mean 'learner.alpha'?", "--set learner.alpah=1",
        "learner.alpah")
    with pytest.raises(SpecError) as err:  # the key named is the first unknown segment
        apply_overrides({}, ["reward.shapin.step.x=1"])
    assert (err.value.key, err.value.hint) == ("reward.shapin", "did you mean 'reward.shaping'?")
    with pytest.raises(SpecError) as err:
        apply_overrides({}, ["zzzzzzzz.q=1"])
    assert (err.value.key, err.value.hint) == ("zzzzzzzz", None)
    # inside a free mapping (a failure row) any name is left to the semantic checks
    assert apply_overrides({}, ["failure.from.anything.goes=1"])["failure"]["from"] == {
        "anything": {"goes": 1}}


def test_an_override_is_blamed_for_the_problem_it_made():
    text = "name: t\nbehaviours: [a, b]\nsequence: [a, b]\n"
    e = error_of(text, ["sequence=[a, q]"])
    assert (e.file, e.key, e.line) == ("--set sequence=[a, q]", "sequence.1", None)
    e = error_of(text, ["failure.from.zz.a=0.5"])  # the override created the row
    assert (e.file, e.key) == ("--set failure.from.zz.a=0.5", "failure.from.zz")
    e = error_of(text + "learner: {alpha: 2}\n", ["learner.gamma=0.5"])  # not this one
    assert (e.file, e.key, e.line, e.col) == ("task.yaml", "learner.alpha", 4, 11)


# ------------------------------------------------------------------------ errors of a file
def test_pydantic_errors_in_the_words_of_a_task_file():
    e = error_of("name: t\nbehaviours: [a]\nsequence: [a]\ndurations: {default: [5]}\n")
    assert (e.message, e.key, e.line) == ("too few items: only 1 given", "durations.default", 4)
    e = error_of("behaviours: [a]\nsequence: [a]\n")
    assert (e.message, e.key) == ("required key is missing", "name")
    e = error_of("name: t\nbehaviours: [a]\nsequence: [a]\nrun: 5\n")
    assert e.message == "expected a mapping of keys to values (got 5)"
    e = error_of("name: t\nbehaviours: a\nsequence: [a]\n")
    assert e.message == "expected a list (got 'a')"
    e = error_of("name: 1x\nbehaviours: [a]\nsequence: [a]\n")
    assert e.hint == "names are letters, digits and '_', and do not start with a digit"
    assert e.message.endswith("(got '1x')")
    e = error_of("name: t\nbehaviours: [a]\nsequence: [a]\nlearner: {alpah: 1}\n")
    assert (e.message, e.hint, e.line, e.col) == ("unknown key", "did you mean 'alpha'?", 4, 11)
    e = error_of("name: t\nbehaviours: [a]\nsequence: [a]\nlearner: {zzzzzz: 1}\n")
    assert e.hint.startswith("allowed keys: kind, alpha, ")


def test_parse_errors_have_their_line_and_column():
    e = error_of("name: t\nx: [1, 2\n")
    assert e.message.startswith("invalid YAML: ") and e.line is not None and e.col is not None
    e = error_of("name: t\nx: !!str 5\n")
    assert (e.message, e.line, e.col) == ("invalid YAML: tag !!str is not allowed", 2, 4)
    e = error_of("- a\n")
    assert e.message == "a task file must be a YAML mapping of keys to values"


# ------------------------------------------------------------------------ locate
DOC = YAML(typ="rt").load("a: 1\nb:\n  c: [x, y]\n  d:\n    - {e: 2}\n")


@pytest.mark.parametrize("path, pos", [
    (("a",), (1, 1)), (("b",), (2, 1)), (("b", "c"), (3, 3)), (("b", "c", 1), (3, 10)),
    (("b", "d", 0), (5, 7)), (("b", "d", 0, "e"), (5, 8)),
    (("b", "zz"), (2, 1)),  # the deepest element that exists
    (("b", "c", 7), (3, 3)), (("b", "c", "x"), (3, 3)), (("zz",), (None, None)), ((), (None, None)),
])
def test_locate_gives_the_deepest_existing_element(path, pos):
    assert locate(DOC, path) == pos


def test_locate_without_positions_and_contains():
    assert locate({"a": 1}, ("a",)) == (None, None)
    assert contains(DOC, ("b", "c", 1)) and contains(DOC, ("b", "c", 0)) and contains(DOC, ())
    assert not contains(DOC, ("b", "c", 2)) and not contains(DOC, ("b", "c", -1))
    assert not contains(DOC, ("a", "q")) and not contains(DOC, ("b", "c", "x"))


def test_to_plain_gives_plain_python_values():
    out = to_plain(DOC)
    assert out == {"a": 1, "b": {"c": ["x", "y"], "d": [{"e": 2}]}}
    assert type(out["b"]) is dict and type(out["b"]["c"]) is list
    got = to_plain((1, 2.0, None, True, "s"))
    assert got == [1, 2.0, None, True, "s"]
    assert [type(v) for v in got] == [int, float, type(None), bool, str]
    scalar = YAML(typ="rt").load("v: 2.5\n")["v"]  # ruamel's ScalarFloat
    assert type(scalar) is not float and type(to_plain(scalar)) is float
    assert to_plain(b"x") == b"x"



# ------------------------------------------------------------------------ bundled tasks
def test_describe_takes_the_first_comment_after_the_schema_line():
    assert describe("# yaml-language-server: $schema=./x.json\n#  First line \n# two\n") == \
        "First line"
    assert describe("#First\nname: x\n") == "First"
    assert describe("## Xylophone: #1\n") == "Xylophone: #1"  # only the leading '#'s go
    assert describe("#Xylophone\n") == "Xylophone"
    assert describe("name: x\n# later\n") == ""
    assert describe("# yaml-language-server: $schema=./x.json\nname: x\n") == ""
    assert describe("") == ""


def test_resolve_task_prefers_a_file_then_a_bundled_name(tmp_path, monkeypatch):
    own = tmp_path / "pick_place.yaml"
    own.write_text("name: mine\n")
    assert resolve_task(own) == own
    assert resolve_task(tmp_path) == tmp_path  # a directory: the loader says "cannot read"
    monkeypatch.chdir(tmp_path)
    assert resolve_task("pick_place.yaml") == Path("pick_place.yaml")  # the file here wins
    monkeypatch.chdir(tmp_path.parent)
    bundled = resolve_task("pick_place")
    assert bundled.name == "pick_place.yaml" and bundled.is_file()
    assert resolve_task("pick_place.yaml") == bundled
    assert "name: pick_place" in bundled.read_text()


def test_an_unknown_task_names_the_close_bundled_one(tmp_path):
    with pytest.raises(SpecError) as err:
        resolve_task("pick_plase")
    assert err.value.message == "task file not found: pick_plase"
    assert err.value.hint == ("did you mean `pick_place` (a bundled task)? `dftseq tasks` lists "
                              "the bundled tasks; a path must name an existing file")
    with pytest.raises(SpecError) as err:
        resolve_task("zzzzqqqq")
    assert err.value.hint == "`dftseq tasks` lists the bundled tasks; a path must name an " \
        "existing file"
    with pytest.raises(SpecError):  # a directory part: a path, never a bundled name
        resolve_task(str(tmp_path / "pick_place.yaml"))


def test_bundled_tasks_are_sorted_with_their_descriptions():
    tasks = bundled_tasks()
    names = [t.name for t in tasks]
    assert names == sorted(names) and "pick_place" in names
    pp = next(t for t in tasks if t.name == "pick_place")
    assert pp.description == describe(pp.path.read_text()) and pp.description.startswith(
        "Sec. IV-B")


# ------------------------------------------------------------------------ arrays, model, schema
def test_step_rewards_by_hand():
    on = {"enabled": True, "step": 2.5}
    assert step_rewards(spec(reward={"final": 7, "shaping": on})).tolist() == [0.0, 2.5, 7.0]
    first = {**on, "reward_first": True}
    assert step_rewards(spec(reward={"final": 7, "shaping": first})).tolist() == [2.5, 2.5, 7.0]
    off = {"enabled": False, "step": 2.5, "reward_first": True}
    assert step_rewards(spec(reward={"final": 7, "shaping": off})).tolist() == [0.0, 0.0, 7.0]
    assert step_rewards(spec(reward={"final": 7, "shaping": on})).dtype == np.float64


def test_names_beside_the_arrays():
    got = names(spec(sequence=["b", "a", "c"]))
    assert got == {"states": ["a", "b", "c", "failure"], "targets": ["a", "b", "c", "failure"],
                   "behaviours": ["a", "b", "c"], "decision_states": ["failure", "b", "a"],
                   "sequence": ["b", "a", "c"]}
    assert names(spec(learner={"kind": "sarsa"}))["targets"] == ["a", "b", "c"]


def test_duration_of_a_behaviour_its_entry_then_default_then_built_in():
    s = spec(durations={"a": [1, 2], "default": [3, 4]})
    assert (s.duration("a"), s.duration("b")) == ((1, 2), (3, 4))
    assert spec(durations={"a": [1, 2]}).duration("b") == (20, 120)
    assert spec().duration("c") == (20, 120)


def test_json_schema_is_labelled_draft_2020_12():
    doc = json_schema()
    assert doc["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert doc["title"] == "dftseq task" and list(doc)[:2] == ["$schema", "title"]
    assert doc["properties"].keys() == TaskSpec.model_json_schema(by_alias=True)[
        "properties"].keys()
    learner = doc["$defs"]["Learner"]["properties"]
    assert "lambda" in learner and "lambda_" not in learner  # keys as a task file spells them
    text = schema_text()
    assert text.endswith("}\n") and json.loads(text) == doc and '\n  "title"' in text
    assert "\\u" not in text  # written as UTF-8, not escaped


def test_plain_tree_names_the_file_and_the_hint():
    for text, message in (("a:\n  1: x\n", "keys must be strings (got int 1)"),
                          ("a: 2001-01-01\n", "unsupported YAML value of type date"),
                          ("a: !x {b: 1}\n", "invalid YAML: tag !x is not allowed")):
        with pytest.raises(SpecError) as err:
            limits.plain_tree(YAML(typ="rt").load(text), "task.yaml")
        assert (err.value.message, err.value.file) == (message, "task.yaml")
    with pytest.raises(SpecError) as err:
        limits.plain_tree(YAML(typ="rt").load("a: 2001-01-01\n"), "f")
    assert err.value.hint == "values are mappings, lists, strings, numbers, booleans or null"


def test_plain_tree_of_plain_python_data():
    """No ruamel positions or tags (data built in Python): the same tree; errors at the
    position of the enclosing node, the root's (1, 1)."""
    data = {"a": [1, {"b": 2.5}], "c": None}
    assert limits.plain_tree(data, "f") == data
    with pytest.raises(SpecError) as err:
        limits.plain_tree({1: 2}, "f")
    assert (err.value.line, err.value.col, err.value.file) == (1, 1, "f")


@pytest.mark.parametrize("open_, close", [("[", "]"), ("{a: ", "}")])
def test_plain_tree_depth_limit_exactly_at_and_one_past_it(open_, close):
    ok = YAML(typ="rt").load(open_ * 32 + "1" + close * 32)
    limits.plain_tree(ok, "f")
    with pytest.raises(SpecError) as err:
        limits.plain_tree(YAML(typ="rt").load(open_ * 33 + "1" + close * 33), "f")
    assert err.value.message == "nested deeper than 32 levels" and err.value.file == "f"
