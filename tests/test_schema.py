"""The task JSON Schema is Draft 2020-12 and agrees with the loader on shipped and bad tasks."""

from __future__ import annotations

import io
import json

import pytest
from conftest import TASKS
from ruamel.yaml import YAML

from dftseq.errors import SpecError
from dftseq.spec import json_schema, schema_text, spec_from_text
from dftseq.spec.bundled import SCHEMA_MODELINE
from dftseq.spec.schema import DRAFT, SCHEMA_FILE

jsonschema = pytest.importorskip("jsonschema")

SHIPPED = sorted(TASKS.glob("*.yaml"))


def _yaml(text: str) -> object:
    return YAML(typ="safe", pure=True).load(io.StringIO(text))


@pytest.fixture(scope="module")
def validator():
    schema = json_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _messages(validator, doc) -> list[str]:
    return [f"{'.'.join(map(str, e.absolute_path))}: {e.message}"
            for e in validator.iter_errors(doc)]


def test_schema_is_2020_12_throughout() -> None:
    schema = json_schema()
    text = json.dumps(schema)
    assert schema["$schema"] == DRAFT == "https://json-schema.org/draft/2020-12/schema"
    assert "$defs" in schema and "definitions" not in schema
    assert "#/definitions/" not in text and '"#/$defs/' in text
    assert '"prefixItems"' in text  # durations' [min, max] pairs
    assert '"items": [' not in text  # draft-07's tuple form


@pytest.mark.parametrize("task", SHIPPED, ids=lambda p: p.stem)
def test_every_shipped_task_is_valid(validator, task) -> None:
    assert SHIPPED, "no shipped tasks found"
    assert _messages(validator, _yaml(task.read_text(encoding="utf-8"))) == []


@pytest.mark.parametrize("task", SHIPPED, ids=lambda p: p.stem)
def test_shipped_tasks_name_the_schema_in_their_first_line(task) -> None:
    first = task.read_text(encoding="utf-8").splitlines()[0]
    assert first == f"{SCHEMA_MODELINE}./{SCHEMA_FILE}"
    assert (task.parent / SCHEMA_FILE).is_file()


def test_committed_schema_file_is_current() -> None:
    committed = (TASKS / SCHEMA_FILE).read_text(encoding="utf-8")
    assert committed == schema_text(), (
        f"tasks/{SCHEMA_FILE} is stale: regenerate it with "
        f"`dftseq schema > tasks/{SCHEMA_FILE}`")


def test_misspelt_key_fails_schema_and_loader(validator) -> None:
    text = (TASKS / "pick_place.yaml").read_text(encoding="utf-8")
    bad = text.replace("\nlearner:\n", "\nlerner:\n", 1)
    assert bad != text
    messages = _messages(validator, _yaml(bad))
    assert any("lerner" in m for m in messages), messages
    with pytest.raises(SpecError, match="lerner"):
        spec_from_text(bad, "bad.yaml")


@pytest.mark.parametrize("pair", ["[20, -5]", "[0, 120]", "[20.5, 120]", "[20, 60, 120]"])
def test_out_of_range_duration_fails_schema_and_loader(validator, pair) -> None:
    text = (TASKS / "pick_place.yaml").read_text(encoding="utf-8")
    doc = _yaml(text)
    doc["durations"] = _yaml(f"{{default: {pair}}}")
    messages = _messages(validator, doc)
    assert messages and all(m.startswith("durations.default") for m in messages), messages
    with pytest.raises(SpecError, match="durations"):
        spec_from_text(json.dumps(doc), "bad.yaml")


def test_valid_duration_passes(validator) -> None:
    doc = _yaml((TASKS / "pick_place.yaml").read_text(encoding="utf-8"))
    doc["durations"] = {"default": [1, 5], "reach": [30, 60]}
    assert _messages(validator, doc) == []
