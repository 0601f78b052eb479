"""How one attempt of an EB ended: success, the failure's cause, the deposit (ground truth).

No pybullet here: the world produces :class:`Attempt` records, the task
(:mod:`dftseq.bullet.task`) turns them into rewards and the evaluation counts their causes.
"""

from __future__ import annotations

from dataclasses import dataclass

from dftseq.worlds.abstract.dynamics import PRECONDITION, SUCCESS, TIMER


@dataclass
class Attempt:
    """How one attempt of an EB ended."""

    behaviour: int
    success: bool
    precondition: bool  # failed at once on an unmet precondition
    ticks: int  # behaviour ticks (= world time steps) it took
    deposited: bool = False  # the task's goal check after the release EB (ground truth)
    # what ended a failure: "precondition", "timer" or the sensory evidence whose loss node
    # drove the CoD ("grip lost", "target lost", "target memory lost", "container memory
    # lost", "no target in a full turn", "empty grasp", "collision", "block not seen in
    # container", "target out of reach", "target outside joint range"); "" on success
    cause: str = ""
    misplaced: bool = False  # bullet.deliver: a block lies where the goal's order does not want it


# Attempt.cause values; the index is the code in evaluate's events.h5 (new causes go last)
CAUSES = ("", "precondition", "timer", "grip lost", "target lost", "empty grasp", "collision",
          "sensory", "block not seen in container", "target memory lost",
          "container memory lost", "no target in a full turn", "target out of reach",
          "target outside joint range")


def failure_cause(success: bool, precondition: bool, sensory: str) -> str:
    """The :attr:`Attempt.cause` of an attempt's end (``sensory``: "" unless a loss node
    was above threshold when the CoD became stable)."""
    if success:
        return ""
    if precondition:
        return "precondition"
    return sensory or "timer"


def outcome_of(a: Attempt) -> int:
    """The abstract world's outcome code (SUCCESS, PRECONDITION or TIMER) of an attempt."""
    return SUCCESS if a.success else (PRECONDITION if a.precondition else TIMER)
