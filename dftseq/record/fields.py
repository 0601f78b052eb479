"""Write a neural runner's field log (``drain_field_log()``) under ``fields/`` in data.h5.

A field log is a mapping (or dataclass) of arrays that share a leading time axis --
time stamps, the trial index (stored as ``sample_trial``, see ``dims.series_name``), node
activations, decimated 1D/2D fields, and EB timeline records -- plus scalar metadata.
Each array is appended along axis 0 to ``fields/<name>`` (created on first use, chunked
and compressed like every dataset);
scalar and string metadata become attributes of the ``fields`` group. A nested mapping
becomes a subgroup (e.g. ``fields/nodes/<node>``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import h5py
import numpy as np

from dftseq.record import dims
from dftseq.record import schema as S
from dftseq.record.writer import RunWriter


def _as_mapping(log: Any) -> Mapping[str, Any]:
    if isinstance(log, Mapping):
        return log
    if hasattr(log, "to_dict"):
        return log.to_dict()
    if dataclasses.is_dataclass(log):
        return {f.name: getattr(log, f.name) for f in dataclasses.fields(log)}
    raise TypeError(f"cannot record a field log of type {type(log).__name__}")


def write_field_log(writer: RunWriter, log: Any, prefix: str = "",
                    group: str = S.FIELDS_GROUP) -> None:
    """Append every array of ``log`` under ``<group>/<prefix><name>`` (``fields/`` unless
    told; a physics demo's log goes to its own top-level ``demo/``, whose ``time`` is not the
    run's); label its dimensions."""
    _write(writer, log, prefix, group)
    writer.label_field_log(f"{group}/{prefix}".rstrip("/"))


def _stored(writer: RunWriter, key: str, group_name: str) -> str:
    """``key``'s name in the file: the one a resumed older file already holds, else the
    current one (``trial`` -> ``sample_trial``, see :func:`dims.series_name`)."""
    group = writer.f.get(group_name)
    old = group is not None and key in group and dims.series_name(key) not in group
    return key if old else dims.series_name(key)


def _write(writer: RunWriter, log: Any, prefix: str, group: str) -> None:
    attrs: dict[str, Any] = {}
    for name, value in _as_mapping(log).items():
        key = f"{prefix}{name}"
        if isinstance(value, np.ndarray) and value.ndim >= 1:
            writer.append_series(_stored(writer, key, group), value, group=group)
        elif isinstance(value, Mapping) or dataclasses.is_dataclass(value):
            _write(writer, value, f"{key}/", group)
        elif isinstance(value, (list, tuple)) and value and isinstance(value[0], str):
            attrs[name] = np.array(value, dtype=h5py.string_dtype())
        elif isinstance(value, (str, int, float, bool, np.generic)):
            attrs[name] = value
    if attrs:
        writer.set_attrs(f"{group}/{prefix}".rstrip("/"), attrs)
