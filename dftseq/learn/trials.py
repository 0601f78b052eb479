"""Helpers for runners that hold one :class:`~dftseq.learn.agent.Learner` per trial.

The neural agent and the youBot runner step their trials in Python (one learner object
each); these functions give them the Runner protocol's checkpoint and resume state in
one place.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from dftseq.learn.agent import Learner
from dftseq.learn.metrics import Checkpoint, policy_metrics

PREFIX = "learner."


def value_tables(learners: Sequence[Learner]) -> np.ndarray:
    """The learners' tables stacked: (T, S, K)."""
    return np.stack([np.array(lr.values) for lr in learners])


def checkpoint(
    learners: Sequence[Learner], transition: int, decision_states: np.ndarray,
    correct: np.ndarray, cumulative_reward: np.ndarray, episodes: np.ndarray,
    time_steps: np.ndarray,
) -> Checkpoint:
    """Metrics of every trial now (policy correctness against the unique maximum)."""
    values = value_tables(learners)
    correctness, margins = policy_metrics(values, learners[0].n_behaviours, decision_states,
                                          correct)
    return Checkpoint(
        transition=int(transition), policy_correctness=correctness, margins=margins,
        cumulative_reward=np.array(cumulative_reward, dtype=np.float64),
        epsilon=np.array([lr.epsilon for lr in learners]),
        episodes=np.array(episodes), time_steps=np.asarray(time_steps, dtype=np.int64).copy(),
        values=values,
    )


def learner_states(learners: Sequence[Learner]) -> dict[str, np.ndarray]:
    """Every learner's resume state, stacked along a leading trials axis."""
    per = [lr.state_dict() for lr in learners]
    return {f"{PREFIX}{key}": np.stack([p[key] for p in per]) for key in per[0]}


def load_learner_states(learners: Sequence[Learner], d: dict[str, np.ndarray]) -> None:
    """Inverse of :func:`learner_states`."""
    keys = [k[len(PREFIX):] for k in d if k.startswith(PREFIX)]
    for t, lr in enumerate(learners):
        lr.load_state_dict({k: np.asarray(d[f"{PREFIX}{k}"])[t] for k in keys})


def check_owner(d: dict[str, np.ndarray], trial_ids: np.ndarray, root_seed: int) -> None:
    """Refuse a resume state that belongs to other trials or another seed."""
    if not np.array_equal(np.asarray(d["trial_ids"]), trial_ids):
        raise ValueError("state_dict belongs to other trial ids")
    if int(np.asarray(d["root_seed"])) != root_seed:
        raise ValueError("state_dict belongs to another root seed")
