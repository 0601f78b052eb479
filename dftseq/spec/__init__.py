"""Task specs: schema, safe YAML loading with file:line errors, overrides, resolved output."""

from dftseq.spec.load import LoadedTask, load_task, spec_from_text
from dftseq.spec.model import FAILURE_STATE, TaskSpec
from dftseq.spec.overrides import apply_overrides
from dftseq.spec.resolved import dump_resolved, resolved_data
from dftseq.spec.schema import json_schema, schema_text

__all__ = [
    "FAILURE_STATE",
    "LoadedTask",
    "TaskSpec",
    "apply_overrides",
    "dump_resolved",
    "json_schema",
    "load_task",
    "resolved_data",
    "schema_text",
    "spec_from_text",
]
