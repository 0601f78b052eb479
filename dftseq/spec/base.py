"""Shared building blocks of the task schema: the strict base model and common types.

Strict mode: no str -> number, no bool -> number, no number -> str; ints are accepted
where a float is expected. ``allow_inf_nan=False``: every number of a task is finite.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field


def _list_as_tuple(value: Any) -> Any:
    """YAML has lists, not tuples: a list given for a fixed-length tuple field is one."""
    return tuple(value) if isinstance(value, list) else value


AsTuple = BeforeValidator(_list_as_tuple)
Positive = Annotated[float, Field(gt=0.0)]
Probability = Annotated[float, Field(ge=0.0, le=1.0)]


class StrictModel(BaseModel):
    """Base: unknown keys are errors; strict, finite types; fields accept their YAML alias
    (and, from Python only, their field name)."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True, validate_default=True,
                              strict=True, allow_inf_nan=False)
