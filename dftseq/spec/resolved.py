"""Write a spec back out with every default filled in (``spec.resolved.yaml``)."""

from __future__ import annotations

import io
from typing import Any

from ruamel.yaml import YAML

from dftseq.spec.model import TaskSpec


def resolved_data(spec: TaskSpec) -> dict[str, Any]:
    """The spec as plain data, keys spelled as in YAML (``lambda``, ``from``)."""
    return spec.model_dump(mode="json", by_alias=True)


def dump_resolved(spec: TaskSpec, header: str | None = None) -> str:
    """YAML text that loads back into an identical spec."""
    yaml = YAML(typ="safe", pure=True)
    yaml.default_flow_style = False
    yaml.width = 100
    yaml.sort_base_mapping_type_on_output = False
    buf = io.StringIO()
    if header:
        buf.write("".join(f"# {line}\n" for line in header.splitlines()))
    yaml.dump(resolved_data(spec), buf)
    return buf.getvalue()

