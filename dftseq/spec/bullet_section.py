"""The task's `bullet:` section (placeholder until its owner lands the real model)."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict


class BulletSection(BaseModel):
    """Settings of the `bullet:` section."""

    model_config = ConfigDict(extra="forbid", populate_by_name=True)
