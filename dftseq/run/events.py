"""What a run tells its caller: progress events, the outcome, and the stop protocol."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np


class StopEvent(Protocol):
    """Anything with ``is_set()``: a ``threading.Event``, a multiprocessing one…"""

    def is_set(self) -> bool: ...


@dataclass(frozen=True)
class ProgressEvent:
    """Sent to the ``progress`` callback after every ``advance`` call."""

    transitions_done: int  # per trial (trials advance in lock step)
    transitions_total: int
    n_trials: int
    policy_correctness_mean: float | None  # at the latest checkpoint
    checkpoint: bool  # True when this event follows a new checkpoint


@dataclass(frozen=True)
class RunOutcome:
    """How a run ended: its directory, status and the result summary (from data.h5)."""

    path: Path
    status: str  # completed | interrupted | failed
    result: dict[str, Any] | None
    error: dict[str, Any] | None = None


ProgressFn = Callable[[ProgressEvent], None]
RunnerFactory = Callable[[Any, np.ndarray], Any]
