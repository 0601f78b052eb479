"""Key paths of the task schema: which section a path names and which keys it accepts."""

from __future__ import annotations

from types import UnionType
from typing import Any, Union, get_args, get_origin

from pydantic import BaseModel
from pydantic.fields import FieldInfo

from dftseq.spec.model import TaskSpec


def optional_inner(ann: Any) -> Any:
    """``X`` of ``X | None``, else ``ann``."""
    args = [a for a in get_args(ann) if a is not type(None)]
    return args[0] if get_origin(ann) in (Union, UnionType) and len(args) == 1 else ann


def element_model(ann: Any) -> type[BaseModel] | None:
    """The model of the items of a ``list[Model]`` or ``dict[str, Model]`` field, else None."""
    inner = optional_inner(ann)
    if get_origin(inner) not in (list, dict):
        return None
    item = get_args(inner)[-1]
    return item if isinstance(item, type) and issubclass(item, BaseModel) else None


def model_at(path: tuple[str | int, ...]) -> type[BaseModel] | None:
    """The pydantic model class found at a key path of TaskSpec, or None. An item of a list
    or mapping of sections is a section too (``bullet.blocks.0``, ``bullet.scene.blocks.a``)."""
    model: type[BaseModel] = TaskSpec
    parts = list(path)
    while parts:
        fld = _field_by_key(model, str(parts.pop(0)))
        if fld is None:
            return None
        ann = optional_inner(fld.annotation)  # a section or None is a section
        if isinstance(ann, type) and issubclass(ann, BaseModel):
            model = ann
            continue
        item = element_model(ann)
        if item is None or not parts:  # a value, or the list or mapping itself
            return None
        parts.pop(0)  # the item's index or name
        model = item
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
