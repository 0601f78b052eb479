"""The neural runner's activity log, drained by the recorder into data.h5 ``fields/``.

Samples share one leading axis: ``time`` (the trial's cumulative time step), ``trial`` (global
trial index), ``nodes[name]`` (every node's activation) and ``fields[name]`` (decimated 1D/2D
field activations, shape (N, ...)). ``timeline`` holds one record per behaviour attempt:
trial, transition (1-based), state (stable state it started from), behaviour, start and end
time steps (go signal on, CoS/CoD above threshold) and outcome (index into ``outcomes``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

OUTCOMES = ("success", "timer", "precondition")
TIMELINE_COLUMNS = ("trial", "transition", "state", "behaviour", "start", "end", "outcome")


@dataclass
class FieldLog:
    """Node and field activations over time plus the EB timeline (see module docstring)."""

    time: np.ndarray  # (N,) int64
    trial: np.ndarray  # (N,) int64
    nodes: dict[str, np.ndarray]  # name -> (N,) float64
    fields: dict[str, np.ndarray] = field(default_factory=dict)  # name -> (N, ...) float64
    timeline: dict[str, np.ndarray] = field(default_factory=dict)  # column -> (M,) int64
    behaviours: tuple[str, ...] = ()
    states: tuple[str, ...] = ()
    decimation: int = 1

    def to_dict(self) -> dict[str, Any]:
        """Arrays and metadata as a nested mapping (what ``record.fields`` writes)."""
        d: dict[str, Any] = {"time": self.time, "trial": self.trial, "nodes": dict(self.nodes)}
        if self.fields:
            d["fields"] = dict(self.fields)
        if self.timeline:
            d["timeline"] = dict(self.timeline)
        d["behaviours"] = list(self.behaviours)
        d["states"] = list(self.states)
        d["outcomes"] = list(OUTCOMES)
        d["decimation"] = int(self.decimation)
        return d

    @staticmethod
    def concat(logs: list[FieldLog]) -> FieldLog | None:
        """One log from several (same nodes and fields); None if the list is empty."""
        if not logs:
            return None
        first = logs[0]
        cat = np.concatenate
        return FieldLog(
            time=cat([g.time for g in logs]), trial=cat([g.trial for g in logs]),
            nodes={k: cat([g.nodes[k] for g in logs]) for k in first.nodes},
            fields={k: cat([g.fields[k] for g in logs]) for k in first.fields},
            timeline={k: cat([g.timeline[k] for g in logs]) for k in first.timeline},
            behaviours=first.behaviours, states=first.states, decimation=first.decimation,
        )


def empty_timeline() -> dict[str, np.ndarray]:
    return {k: np.zeros(0, dtype=np.int64) for k in TIMELINE_COLUMNS}
