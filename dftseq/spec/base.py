"""Shared building blocks of the task schema: the strict base model and common types."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, ConfigDict, Field

Positive = Annotated[float, Field(gt=0.0)]
Probability = Annotated[float, Field(ge=0.0, le=1.0)]


class StrictModel(BaseModel):
    """Base: unknown keys are errors; fields accept their YAML alias or Python name."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True, validate_default=True)
