"""Generate the task-YAML reference (key path, type, default, meaning) from the schema.

``python -m dftseq.spec.reference > docs/task-reference.md`` keeps the docs in step with
the models; a test checks the committed page is current.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from typing import Any, get_origin

from pydantic import BaseModel
from pydantic_core import PydanticUndefined, to_jsonable_python

from dftseq.spec.keys import element_model, optional_inner
from dftseq.spec.model import TaskSpec

INTRO = """\
# Task YAML reference

Every key of a task file, as `--set`, sweeps and the docs spell it. Generated from the
schema (`python -m dftseq.spec.reference`); `dftseq schema` prints the same as JSON
Schema (Draft 2020-12) for editors: the shipped tasks start with
`# yaml-language-server: $schema=./dftseq-task.schema.json` ([install.md](install.md#editors)).

Unknown keys are errors. Lists and mappings under `failure`, `preconditions` and
`durations` are keyed by behaviour or state names; `failure` is the reserved name of
the failure state (also the start and reset state).

## Choices the paper leaves open

| question | dftseq default | where to change it |
|---|---|---|
| tie-break between equal values | uniformly at random among the maxima | `learner.ties: first` (lowest index, what a plain argmax does) |
| T-learning bootstrap | realised next transition T(s', s''), eq. (2), update one transition late | `learner.bootstrap: max` (unconfirmed variant) |
| does a failure end the learner's episode? | no: the failure state is an ordinary (start) state whose outgoing values are learned | `failure.ends_episode: true` |
| traces at the end of an episode | set to zero when the sequence completes (and when a failure ends the episode) | - |
| bootstrap across a reset | never: completing the sequence is terminal (no bootstrap); a non-terminal failure bootstraps from the failure state | - |
| trace kind | replacing | `learner.trace: accumulating` or `replacing_clear` |
| tiny traces | set to zero below `learner.trace_cutoff` (1e-12) | `learner.trace_cutoff` |
| shaping on the first step | no ("after each correct step besides the first one") | `reward.shaping.reward_first: true` |
| wrong but successful behaviour | restarts the hidden progress (at 1 if it is the sequence's first behaviour) | - |
| precondition semantics | a behaviour with a precondition fails at once unless started from a listed state | `preconditions` |

## Keys

| key | type | default | meaning |
|---|---|---|---|
"""


def _type_name(schema: dict[str, Any]) -> str:
    """A JSON-schema type as the table shows it: enums, unions, lists, mappings, bounds."""
    if "enum" in schema:
        return " \\| ".join(json.dumps(v) for v in schema["enum"])
    if "const" in schema:
        return json.dumps(schema["const"])
    if "anyOf" in schema or "oneOf" in schema:
        return " \\| ".join(_type_name(s) for s in schema.get("anyOf", schema.get("oneOf")))
    if "$ref" in schema:
        return schema["$ref"].rsplit("/", 1)[-1]
    kind = schema.get("type", "object")
    if kind == "array" and "prefixItems" in schema:
        return "[" + ", ".join(_type_name(s) for s in schema["prefixItems"]) + "]"
    if kind == "array":
        return f"list of {_type_name(schema.get('items', {}))}"
    if kind == "object" and "additionalProperties" in schema:
        inner = schema["additionalProperties"]
        return f"mapping of name to {_type_name(inner) if isinstance(inner, dict) else 'value'}"
    if kind == "object" and "patternProperties" in schema:
        (inner,) = schema["patternProperties"].values()
        return f"mapping of name to {_type_name(inner)}"
    bounds = [
        f"{op} {schema[k]}"
        for k, op in (
            ("minimum", "≥"),
            ("exclusiveMinimum", ">"),
            ("maximum", "≤"),
            ("exclusiveMaximum", "<"),
        )
        if k in schema
    ]
    return kind + (f" ({', '.join(bounds)})" if bounds else "")


def _default(field: Any) -> str:
    """A field's default as inline JSON, ``**required**``, or ``(section)``."""
    if field.default is not PydanticUndefined:
        value = field.default
    elif field.default_factory is not None:
        value = field.default_factory()
    else:
        return "**required**"
    if isinstance(value, BaseModel):
        return "(section)"
    text = json.dumps(to_jsonable_python(value))
    return f"`{text}`" if len(text) <= 60 else "(see the shipped tasks)"


def rows(model: type[BaseModel] = TaskSpec, prefix: str = "") -> Iterator[str]:
    """One markdown table row per key, sections first-level then nested."""
    schema = model.model_json_schema(by_alias=True)
    props = schema.get("properties", {})
    for name, field in model.model_fields.items():
        key = field.alias or name
        path = f"{prefix}{key}"
        ann = field.annotation
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            if ann.model_fields:
                yield from rows(ann, f"{path}.")
            continue
        desc = (field.description or "").replace("|", "\\|")
        yield f"| `{path}` | {_type_name(props.get(key, {}))} | {_default(field)} | {desc} |"
        element = element_model(ann)
        if element is not None:  # the keys of each item: `<path>.<name>.key` or `<path>[].key`
            mapping = get_origin(optional_inner(ann)) is dict
            yield from rows(element, f"{path}.<name>." if mapping else f"{path}[].")


def markdown_reference() -> str:
    """The whole page: the open-choices table, then one row per key."""
    return INTRO + "\n".join(rows()) + "\n"


if __name__ == "__main__":
    print(markdown_reference(), end="")
