"""Build the objects a run needs from a validated spec: world model, learner, runner.

This is the one place that knows every way of running; the CLI and the recorder only
see the Runner protocol (docs/architecture.md).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dftseq.learn import params as lp
from dftseq.spec.arrays import names, step_rewards  # noqa: F401  (re-exported)
from dftseq.spec.model import TaskSpec
from dftseq.worlds.abstract.model import FAIL_PRECONDITION, FAIL_TIMER, WorldModel


def failure_tables(spec: TaskSpec) -> tuple[np.ndarray, np.ndarray]:
    """The (state x behaviour) failure probabilities and failure kinds of a task.

    ``p(s, b)`` is ``failure.from[s][b]``, else ``failure.anywhere[b]``, else
    ``failure.default``; a behaviour attempted from a state its precondition does not
    list fails with certainty, at once.
    """
    states, behaviours = spec.states, spec.behaviours
    prob = np.full((len(states), len(behaviours)), spec.failure.default, dtype=np.float64)
    kind = np.full(prob.shape, FAIL_TIMER, dtype=np.int8)
    for b, name in enumerate(behaviours):
        if name in spec.failure.anywhere:
            prob[:, b] = spec.failure.anywhere[name]
    for state, row in spec.failure.from_.items():
        for name, p in row.items():
            prob[states.index(state), behaviours.index(name)] = p
    for name, required in spec.preconditions.items():
        b = behaviours.index(name)
        for s, state in enumerate(states):
            if state not in required:
                prob[s, b] = 1.0
                kind[s, b] = FAIL_PRECONDITION
    return prob, kind


def world_model(spec: TaskSpec) -> WorldModel:
    """The abstract world's arrays for a task."""
    prob, kind = failure_tables(spec)
    ranges = [spec.duration(name) for name in spec.behaviours]
    return WorldModel(
        behaviours=tuple(spec.behaviours),
        sequence=np.array([spec.behaviours.index(n) for n in spec.sequence], dtype=np.int64),
        fail_prob=prob,
        fail_kind=kind,
        duration_lo=np.array([r[0] for r in ranges], dtype=np.int64),
        duration_hi=np.array([r[1] for r in ranges], dtype=np.int64),
        timeout=spec.failure.timeout,
        step_reward=step_rewards(spec),
        failure_ends_episode=spec.failure.ends_episode,
    )


def learner_params(spec: TaskSpec) -> lp.LearnerParams:
    """Learner parameters as kernel codes."""
    return lp.params_of(spec)


def make_runner(spec: TaskSpec, trial_ids: np.ndarray) -> Any:
    """The Runner for a spec: transition-level batch, neural agent, or bullet world."""
    trial_ids = np.asarray(trial_ids, dtype=np.int64)
    if spec.world == "bullet":
        from dftseq.bullet import make_bullet_runner, require_pybullet

        require_pybullet()
        return make_bullet_runner(spec, trial_ids)
    world, params = world_model(spec), learner_params(spec)
    if spec.agent == "neural":
        from dftseq.behavior.batched import make_batched_runner

        return make_batched_runner(spec, world, params, trial_ids)
    from dftseq.learn.engine import TrialBatch

    return TrialBatch(world, params, spec.run.seed, trial_ids, log_events=spec.log.events)
