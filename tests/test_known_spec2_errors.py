"""More known answers for loading a task (``dftseq.spec.load``, ``resolved``; issue 21), from
the survivors of the first mutmut pass over test_known_spec2_load.py: a ``--set`` that is
blamed keeps its hint, flow nesting names the file, a marked YAML error without a position is
still one line, and the resolved YAML writes ``null``."""

from __future__ import annotations

import pytest

from dftseq.errors import SpecError
from dftseq.spec import spec_from_text
from dftseq.spec.resolved import dump_resolved

B = "name: t\nbehaviours: [a, b]\nsequence: [a, b]\n"


def error_of(text: str, overrides: list[str] | None = None) -> SpecError:
    with pytest.raises(SpecError) as info:
        spec_from_text(text, "task.yaml", overrides)
    return info.value


def test_a_blamed_override_keeps_the_hint():
    e = error_of(B, ["learner.kind=sarsaa"])
    assert (e.file, e.key, e.hint) == ("--set learner.kind=sarsaa", "learner.kind",
                                       "did you mean 'sarsa'?")
    e = error_of(B, ["sequence=[a, bb]"])  # a semantic problem the override made, with its hint
    assert (e.file, e.key, e.hint) == ("--set sequence=[a, bb]", "sequence.1", "did you mean 'b'?")


def test_flow_nesting_past_the_limit_names_the_file():
    e = error_of("a: " + "[" * 40 + "]" * 40 + "\n")
    assert str(e) == "task.yaml:1:36: nested deeper than 32 levels"


@pytest.mark.parametrize("problem, context, shown", [
    (" found something odd ", None, "task.yaml: invalid YAML: found something odd"),
    (None, "while scanning a thing", "task.yaml: invalid YAML: while scanning a thing"),
    (None, None, "task.yaml: invalid YAML: invalid YAML"),
])
def test_a_yaml_error_without_a_position(monkeypatch, problem, context, shown):
    """ruamel's marked errors name a problem and a position; one without a position (or
    without words) still gives one line."""
    from ruamel.yaml.error import MarkedYAMLError

    from dftseq.spec import load

    def refuse(text, filename):
        raise MarkedYAMLError(problem=problem, context=context)

    monkeypatch.setattr(load, "_refuse_tags", refuse)
    e = error_of("name: t\n")
    assert (str(e), e.line, e.col) == (shown, None, None)


def test_the_resolved_yaml_writes_null_not_an_empty_value():
    text = dump_resolved(spec_from_text(B, "t.yaml"))
    assert "\n  timer: null\n" in text and "\n  robot_urdf: null\n" in text
    assert "\n  init_values: null\n" in text


def test_a_tag_shows_the_core_prefix_as_bang_bang_once():
    e = error_of(B + "x: !<tag:yaml.org,2002:tag:yaml.org,2002:tag:yaml.org,2002:x> 1\n")
    assert str(e) == ("task.yaml:4:4: invalid YAML: tag !!tag:yaml.org,2002:tag:yaml.org,2002:x "
                      "is not allowed")


def test_another_yaml_error_is_one_line_naming_the_file(monkeypatch):
    from ruamel.yaml.error import YAMLError

    from dftseq.spec import load

    def refuse(text, filename):
        raise YAMLError("the stream broke")

    monkeypatch.setattr(load, "_refuse_tags", refuse)
    assert str(error_of("name: t\n")) == "task.yaml: invalid YAML: the stream broke"


def test_a_key_that_is_not_a_string_names_the_file():
    e = error_of(B + "1: x\n")
    assert (str(e), e.hint) == ("task.yaml:4:1: keys must be strings (got int 1)",
                                "quote the key")


def test_the_limits_hold_after_the_overrides_too():
    # each part is within the limits; together (6 keys, 30 lists) they nest too deeply
    e = error_of(B, ["failure.from.x.y.z.w=" + "[" * 30 + "]" * 30])
    assert str(e) == "task.yaml: nested deeper than 32 levels"


def test_an_override_whose_value_holds_an_equals_sign_is_blamed_by_its_key():
    e = error_of(B, ["name=a=b"])
    assert (e.file, e.key) == ("--set name=a=b", "name")
    assert e.message.endswith("(got 'a=b')")
