"""Key paths of the task schema: which section a path names and which keys it accepts."""

from __future__ import annotations

from pydantic import BaseModel
from pydantic.fields import FieldInfo

from dftseq.spec.model import TaskSpec


def model_at(path: tuple[str | int, ...]) -> type[BaseModel] | None:
    """The pydantic model class found at a key path of TaskSpec, or None."""
    model: type[BaseModel] = TaskSpec
    for part in path:
        fld = _field_by_key(model, str(part))
        if fld is None:
            return None
        ann = fld.annotation
        if not (isinstance(ann, type) and issubclass(ann, BaseModel)):
            return None
        model = ann
    return model


def allowed_keys(path: tuple[str | int, ...]) -> list[str]:
    """The keys accepted at a mapping of TaskSpec (their YAML spelling)."""
    model = model_at(path)
    if model is None:
        return []
    return [f.alias or name for name, f in model.model_fields.items()]


def _field_by_key(model: type[BaseModel], key: str) -> FieldInfo | None:
    """The field of ``model`` spelt ``key`` (Python name or YAML alias)."""
    for name, fld in model.model_fields.items():
        if key in (name, fld.alias):
            return fld
    return None
