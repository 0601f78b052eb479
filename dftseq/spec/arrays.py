"""Arrays and name lists that follow from a validated spec alone (no world, no learner).

Shared by :mod:`dftseq.build` and the worlds, so that a world below ``build`` in the layer
order never has to import it (docs/architecture.md).
"""

from __future__ import annotations

import numpy as np

from dftseq.spec.model import FAILURE_STATE, TaskSpec


def step_rewards(spec: TaskSpec) -> np.ndarray:
    """Reward for completing each item of the sequence (shaping, then the final reward)."""
    n = len(spec.sequence)
    shaping = spec.reward.shaping
    rewards = np.zeros(n, dtype=np.float64)
    if shaping.enabled:
        rewards[:] = shaping.step
        if not shaping.reward_first:
            rewards[0] = 0.0
    rewards[-1] = spec.reward.final
    return rewards


def names(spec: TaskSpec) -> dict[str, list[str]]:
    """Names stored beside the arrays: states, value-table targets, behaviours."""
    targets = spec.states if spec.learner.kind == "tlearn" else list(spec.behaviours)
    decision = [FAILURE_STATE, *spec.sequence[:-1]]
    return {
        "states": spec.states,
        "targets": targets,
        "behaviours": list(spec.behaviours),
        "decision_states": decision,
        "sequence": list(spec.sequence),
    }
