"""Sweep grids: ``--grid key.path=v1,v2`` axes and their Cartesian product of cells.

Each value is parsed as a YAML 1.2 scalar, exactly as ``dftseq train --set`` parses it,
so a cell's overrides are the ``--set`` options that reproduce it alone.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

from dftseq.errors import UserError
from dftseq.record.rundir import safe_component
from dftseq.spec.overrides import parse_value


@dataclass(frozen=True)
class Axis:
    """One swept key path and its values (``texts`` as typed, ``values`` parsed)."""

    key: str
    texts: tuple[str, ...]
    values: tuple[Any, ...]


@dataclass(frozen=True)
class Cell:
    """One point of the grid: its index, the ``--set`` overrides and a readable label."""

    index: int
    assignments: tuple[tuple[str, str], ...]  # (key path, value text)
    label: str

    @property
    def overrides(self) -> list[str]:
        return [f"{key}={text}" for key, text in self.assignments]

    def value(self, key: str) -> str:
        """The value text of ``key`` in this cell."""
        return dict(self.assignments)[key]


def parse_axis(item: str) -> Axis:
    """``"learner.alpha=0.05,0.1"`` -> Axis("learner.alpha", ("0.05", "0.1"), (0.05, 0.1))."""
    if "=" not in item:
        raise UserError(
            f"--grid expects KEY.PATH=V1,V2,..., got {item!r}",
            hint="for example --grid learner.alpha=0.05,0.1",
        )
    key, text = (part.strip() for part in item.split("=", 1))
    texts = tuple(t.strip() for t in text.split(","))
    if not key or not all(texts):
        raise UserError(f"--grid {item!r}: empty key or value",
                        hint="--grid learner.alpha=0.05,0.1")
    if len(set(texts)) != len(texts):
        raise UserError(f"--grid {item!r}: a value is listed twice")
    values = tuple(parse_value(t, f"{key}={t}") for t in texts)
    return Axis(key=key, texts=texts, values=values)


def parse_grid(items: list[str]) -> list[Axis]:
    """Parse every ``--grid`` option; a key given twice is an error."""
    axes = [parse_axis(item) for item in items]
    keys = [a.key for a in axes]
    for key in keys:
        if keys.count(key) > 1:
            raise UserError(f"--grid {key} is given twice",
                            hint="list all its values in one option")
    return axes


def short_names(keys: list[str]) -> dict[str, str]:
    """The last segment of each key path, or more segments where that is ambiguous."""
    names: dict[str, str] = {}
    for key in keys:
        parts = key.split(".")
        for n in range(1, len(parts) + 1):
            tail = ".".join(parts[-n:])
            clash = [k for k in keys if k != key and ".".join(k.split(".")[-n:]) == tail]
            if not clash:
                break
        names[key] = tail
    return names


def expand(axes: list[Axis]) -> list[Cell]:
    """The Cartesian product of the axes, in the order given (last axis fastest)."""
    short = short_names([a.key for a in axes])
    cells = []
    for index, combo in enumerate(itertools.product(*(a.texts for a in axes))):
        assignments = tuple(zip([a.key for a in axes], combo, strict=True))
        words = [f"{short[k]}={v}" for k, v in assignments]
        label = safe_component(f"c{index:03d}_" + "_".join(words)) if words else f"c{index:03d}"
        cells.append(Cell(index=index, assignments=assignments, label=label))
    return cells


def grid_mapping(axes: list[Axis]) -> dict[str, list[str]]:
    """The grid as plain data for ``sweep.yaml``: key path -> value texts."""
    return {a.key: list(a.texts) for a in axes}
