"""JSON Schema (Draft 2020-12) of task files, for editors and other validators.

Pydantic writes Draft 2020-12 (``$defs``, ``prefixItems``); this module only labels it and
keeps a copy beside the shipped tasks (``tasks/dftseq-task.schema.json``), which every
shipped task names in its first line (``# yaml-language-server: $schema=...``).
"""

from __future__ import annotations

import json
from typing import Any

from dftseq.spec.model import TaskSpec

DRAFT = "https://json-schema.org/draft/2020-12/schema"
SCHEMA_FILE = "dftseq-task.schema.json"


def json_schema() -> dict[str, Any]:
    """The task schema as a Draft 2020-12 JSON Schema document."""
    body = TaskSpec.model_json_schema(by_alias=True)
    return {"$schema": DRAFT, "title": "dftseq task", **{k: v for k, v in body.items()
                                                          if k != "title"}}


def schema_text() -> str:
    """The schema as written to ``tasks/dftseq-task.schema.json`` and by ``dftseq schema``."""
    return json.dumps(json_schema(), indent=2, ensure_ascii=False) + "\n"
