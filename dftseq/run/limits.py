"""Refuse a run whose memory would not fit before anything is allocated."""

from __future__ import annotations

import os
from typing import Any

from dftseq.errors import UserError

TABLES_PER_TRIAL = 4  # values, traces, their active lists, the greedy cache (float64 each)
BYTES_PER_TRIAL = 4096  # RNG state, world state, counters, checkpoint rows


def physical_memory() -> int | None:
    """Bytes of RAM of this machine (``None`` where it cannot be asked)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return None


def estimate_bytes(spec: Any) -> int:
    """A lower bound of the memory the trials of ``spec`` need at once."""
    states = len(spec.behaviours) + 1
    targets = states if spec.learner.kind == "tlearn" else len(spec.behaviours)
    per_trial = TABLES_PER_TRIAL * states * targets * 8 + BYTES_PER_TRIAL
    return int(spec.run.trials) * per_trial


def check_memory(spec: Any, available: int | None = None) -> None:
    """:class:`UserError` if the trials would need more than the machine's memory."""
    available = physical_memory() if available is None else available
    need = estimate_bytes(spec)
    if available is not None and need > available:
        raise UserError(f"run.trials={spec.run.trials}: the trials need at least "
                        f"{need / 2**30:.1f} GiB of memory, this machine has "
                        f"{available / 2**30:.1f} GiB", hint="run fewer trials, or split "
                        "them over several runs with different seeds")
