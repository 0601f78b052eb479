"""Known answers for the generated task-YAML reference (``dftseq.spec.reference``, issue 21):
the type column of every JSON-schema shape, the default column of every kind of default, and
the key paths of nested sections, lists and mappings of sections, on small models whose
rows are written out by hand. ``test_spec.py`` checks that docs/task-reference.md is current;
these pin the branches the shipped schema does not reach."""

from __future__ import annotations

from typing import Optional

import pytest
from pydantic import BaseModel, Field

from dftseq.spec import reference
from dftseq.spec.keys import element_model, optional_inner
from dftseq.spec.model import TaskSpec
from dftseq.spec.reference import _default, _type_name, rows


@pytest.mark.parametrize("schema, shown", [
    ({"enum": ["a", 1, None]}, '"a" \\| 1 \\| null'),
    ({"const": "x"}, '"x"'),
    ({"anyOf": [{"type": "integer"}, {"type": "null"}]}, "integer \\| null"),
    ({"oneOf": [{"type": "string"}, {"type": "boolean"}]}, "string \\| boolean"),
    ({"$ref": "#/$defs/Learner"}, "Learner"),
    ({"$ref": "Bare"}, "Bare"),
    ({}, "object"),
    ({"type": "string"}, "string"),
    ({"type": "array", "prefixItems": [{"type": "integer"}, {"type": "number"}]},
     "[integer, number]"),
    ({"type": "array", "items": {"type": "string"}}, "list of string"),
    ({"type": "array"}, "list of object"),
    ({"type": "object", "additionalProperties": {"type": "number"}}, "mapping of name to number"),
    ({"type": "object", "additionalProperties": True}, "mapping of name to value"),
    ({"type": "object", "patternProperties": {"^x$": {"type": "integer"}}},
     "mapping of name to integer"),
    ({"type": "number", "minimum": 0}, "number (≥ 0)"),
    ({"type": "number", "exclusiveMinimum": 0}, "number (> 0)"),
    ({"type": "number", "maximum": 1}, "number (≤ 1)"),
    ({"type": "number", "exclusiveMaximum": 1}, "number (< 1)"),
    ({"type": "integer", "minimum": 1, "exclusiveMinimum": 0, "maximum": 9,
      "exclusiveMaximum": 10}, "integer (≥ 1, > 0, ≤ 9, < 10)"),
])
def test_type_column_of_every_schema_shape(schema, shown):
    assert _type_name(schema) == shown


def test_an_enum_wins_over_a_type_and_a_union_over_a_ref():
    assert _type_name({"type": "string", "enum": ["p", "q"]}) == '"p" \\| "q"'
    assert _type_name({"anyOf": [{"$ref": "#/$defs/A"}], "$ref": "#/$defs/B"}) == "A"
    assert _type_name({"const": 3, "type": "integer", "minimum": 0}) == "3"
    # nested: a list of a union, a mapping of a list
    assert _type_name({"type": "array", "items": {"anyOf": [{"type": "integer"},
                                                           {"type": "null"}]}}) == (
        "list of integer \\| null")
    assert _type_name({"type": "object", "additionalProperties": {
        "type": "array", "items": {"type": "string"}}}) == "mapping of name to list of string"


class Empty(BaseModel):
    pass


class Item(BaseModel):
    k: int = Field(1, ge=0, description="a | b")


class Sub(BaseModel):
    x: float = Field(0.5, gt=0, lt=1, description="inner")


class Demo(BaseModel):
    a: int = Field(description="req")
    from_: str = Field("q", alias="from")
    sub: Sub = Field(default_factory=Sub)
    e: Empty = Field(default_factory=Empty)
    items: list[Item] = Field(default_factory=list)
    named: dict[str, Item] | None = None
    old: Optional[list[Item]] = None  # noqa: UP045 - the typing.Union spelling
    long: list[int] = Field(default_factory=lambda: list(range(30)))


def test_rows_of_a_model_by_hand():
    assert list(rows(Demo)) == [
        "| `a` | integer | **required** | req |",
        '| `from` | string | `"q"` |  |',
        "| `sub.x` | number (> 0, < 1) | `0.5` | inner |",
        "| `items` | list of Item | `[]` |  |",
        "| `items[].k` | integer (≥ 0) | `1` | a \\| b |",
        "| `named` | mapping of name to Item \\| null | `null` |  |",
        "| `named.<name>.k` | integer (≥ 0) | `1` | a \\| b |",
        "| `old` | list of Item \\| null | `null` |  |",
        "| `old[].k` | integer (≥ 0) | `1` | a \\| b |",
        "| `long` | list of integer | (see the shipped tasks) |  |",
    ]
    assert list(rows(Demo, "top."))[0] == "| `top.a` | integer | **required** | req |"


class Defaults(BaseModel):
    plain: int = 3
    factory: list[int] = Field(default_factory=lambda: [1, 2])
    section: Sub = Sub()
    required: str
    tuple_: tuple[float, float] = (0.5, 1.0)
    at_60: str = "x" * 58  # 58 characters and two quotes: 60
    at_61: str = "x" * 59
    none: None | int = None


@pytest.mark.parametrize("name, shown", [
    ("plain", "`3`"),
    ("factory", "`[1, 2]`"),
    ("section", "(section)"),
    ("required", "**required**"),
    ("tuple_", "`[0.5, 1.0]`"),
    ("at_60", "`\"" + "x" * 58 + "\"`"),
    ("at_61", "(see the shipped tasks)"),
    ("none", "`null`"),
])
def test_default_column_of_every_kind_of_default(name, shown):
    assert _default(Defaults.model_fields[name]) == shown


def test_element_models_of_lists_mappings_and_optionals():
    assert element_model(list[Item]) is Item
    assert element_model(dict[str, Item]) is Item
    assert element_model(dict[str, Item] | None) is Item
    assert element_model(Optional[list[Item]]) is Item  # noqa: UP045
    assert element_model(list[int]) is None
    assert element_model(dict[str, list[int]]) is None
    assert element_model(Item) is None
    assert element_model(int | None) is None
    assert optional_inner(int | None) is int
    assert optional_inner(Optional[str]) is str  # noqa: UP045
    assert optional_inner(int | str) == int | str  # a real union stays itself
    assert optional_inner(int | str | None) == int | str | None
    assert optional_inner(list[int]) == list[int]


def test_the_page_is_the_intro_then_one_line_per_row():
    page = reference.markdown_reference()
    assert page.startswith(reference.INTRO)
    body = page[len(reference.INTRO):]
    assert body == "\n".join(rows(TaskSpec)) + "\n"
    name = TaskSpec.model_fields["name"].description
    assert body.splitlines()[0] == f"| `name` | string | **required** | {name} |"
