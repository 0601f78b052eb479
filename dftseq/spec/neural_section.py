"""The task's `neural:` section (placeholder until its owner lands the real model)."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class NeuralSection(BaseModel):
    """Settings of the `neural:` section."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)
