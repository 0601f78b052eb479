"""The abstract behaviour world as plain arrays (what the fast kernels consume).

Stable states are the CoS of each behaviour (state index = behaviour index) plus one
failure state ``F = n_behaviours``, which is also the start and reset state. Attempting
behaviour ``b`` from stable state ``s`` fails with probability ``fail_prob[s, b]``:
by an unmet precondition at once (``fail_kind == FAIL_PRECONDITION``, 1 time step) or by
the timer CoD after ``timeout`` time steps (``fail_kind == FAIL_TIMER``). A success takes a
duration drawn uniformly from ``[duration_lo[b], duration_hi[b]]`` time steps.

The progress along ``sequence`` is hidden from the learner (the paper's POMDP): the
world keeps it, the learner sees only the last stable state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# how an entry of the failure model fails (``fail_kind``); the outcome codes of an attempt
# are ``dynamics.SUCCESS/TIMER/PRECONDITION``
FAIL_TIMER = 0
FAIL_PRECONDITION = 1

FAILURE_NAME = "failure"


@dataclass(frozen=True, eq=False)
class WorldModel:
    """Array description of an abstract task (built from a validated spec)."""

    behaviours: tuple[str, ...]
    sequence: np.ndarray  # (L,) int64 behaviour indices of the rewarding sequence
    fail_prob: np.ndarray  # (S, B) float64
    fail_kind: np.ndarray  # (S, B) int8: FAIL_TIMER or FAIL_PRECONDITION
    duration_lo: np.ndarray  # (B,) int64, time steps of a successful attempt
    duration_hi: np.ndarray  # (B,) int64, inclusive
    timeout: int  # time steps until the timer CoD fires
    step_reward: np.ndarray  # (L,) float64: reward for completing sequence item k
    failure_ends_episode: bool = False

    @property
    def n_behaviours(self) -> int:
        """B, the number of behaviours."""
        return len(self.behaviours)

    @property
    def n_states(self) -> int:
        """S = B + 1 stable states (the CoS of each behaviour, then F)."""
        return len(self.behaviours) + 1

    @property
    def failure_state(self) -> int:
        """F's index, B (also the start and reset state)."""
        return len(self.behaviours)

    @property
    def state_names(self) -> tuple[str, ...]:
        """Behaviour names, then the failure state's."""
        return (*self.behaviours, FAILURE_NAME)

    @property
    def decision_states(self) -> np.ndarray:
        """States in which the learner must choose the next item of the sequence."""
        return np.concatenate(([self.failure_state], self.sequence[:-1])).astype(np.int64)

    @property
    def correct_choice(self) -> np.ndarray:
        """The correct behaviour in each decision state (aligned with decision_states)."""
        return self.sequence.astype(np.int64).copy()


def progress_after(sequence: np.ndarray, progress: int, behaviour: int) -> int:
    """Hidden sequence progress after ``behaviour`` succeeded (plain-Python reference).

    The correct next item advances the progress; any other successful behaviour restarts
    it (at 1 if it is the sequence's first item, else at 0). For the sequences the spec
    accepts (every state has one correct successor) this is the exact longest-prefix
    (KMP) restart: a longer matching prefix would end in the expected item itself.
    """
    if behaviour == sequence[progress]:
        return progress + 1
    return 1 if behaviour == sequence[0] else 0
