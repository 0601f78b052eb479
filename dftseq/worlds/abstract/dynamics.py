"""Compiled dynamics of the abstract behaviour world: one attempt of one behaviour.

Draw order per attempt (the reference implementation follows it exactly): one uniform u,
the attempt fails iff ``u < fail_prob[s, b]``; on success one ``below(hi - lo + 1)`` draw
gives the duration ``lo + k``. Failures draw nothing more: the timer CoD fires after
``timeout`` time steps, a missing precondition ends the attempt after 1 time step.

Outcome codes returned by :func:`attempt`: ``SUCCESS``, ``TIMER``, ``PRECONDITION`` (not
to be confused with ``model.FAIL_TIMER``/``FAIL_PRECONDITION``, which classify the
failure model's entries).
"""

from __future__ import annotations

import numba
import numpy as np

from dftseq.learn.index import ix
from dftseq.learn.rng import below, uniform
from dftseq.worlds.abstract import model

SUCCESS = 0
TIMER = 1  # failed: the timer CoD fired after ``timeout`` time steps
PRECONDITION = 2  # failed: a precondition was not met, 1 time step
OUTCOME_NAMES = ("success", "timer", "precondition")


@numba.njit(cache=True, inline="always")
def next_progress(sequence: np.ndarray, progress: int, behaviour: int) -> int:
    """Hidden progress after ``behaviour`` succeeded (same rule as ``model.progress_after``)."""
    if behaviour == sequence[ix(progress)]:
        return progress + 1
    return 1 if behaviour == sequence[0] else 0


@numba.njit(cache=True, inline="always")
def attempt(
    fail_prob: np.ndarray, fail_kind: np.ndarray, duration_lo: np.ndarray,
    duration_hi: np.ndarray, timeout: int, sequence: np.ndarray, step_reward: np.ndarray,
    rng: np.ndarray, state: int, progress: int, behaviour: int,
) -> tuple[int, int, float, int, int, bool]:
    """Attempt ``behaviour`` from stable ``state`` with hidden ``progress``.

    Returns ``(next_state, next_progress, reward, duration, outcome, terminal)``.
    Success leads to the behaviour's CoS (state index = behaviour index); the reward is
    ``step_reward[k]`` when this success completes sequence item k (the shaping or final
    reward), else 0. Completing the last item is ``terminal``: ``next_state`` is then the
    goal CoS and ``next_progress`` 0 (the next episode starts in F). Failure leads to F
    (index ``n_behaviours``) with progress 0 and reward 0; whether it ends the episode is
    the caller's business (``WorldModel.failure_ends_episode``).
    """
    f = fail_prob.shape[1]
    s, b = ix(state), ix(behaviour)
    if uniform(rng) < fail_prob[s, b]:
        if fail_kind[s, b] == model.FAIL_PRECONDITION:
            return f, 0, 0.0, 1, PRECONDITION, False
        return f, 0, 0.0, timeout, TIMER, False
    lo = duration_lo[b]
    duration = lo + below(rng, duration_hi[b] - lo + 1)
    new = next_progress(sequence, progress, behaviour)
    reward = step_reward[ix(new - 1)] if new > 0 else 0.0
    if new == sequence.shape[0]:
        return behaviour, 0, reward, duration, SUCCESS, True
    return behaviour, new, reward, duration, SUCCESS, False


def check_world(world: model.WorldModel) -> None:
    """Raise ValueError if the arrays are inconsistent (shapes, ranges, indices)."""
    b, s = world.n_behaviours, world.n_states
    seq = np.asarray(world.sequence)
    checks = [
        (b >= 1, "at least one behaviour"),
        (np.shape(world.fail_prob) == (s, b), f"fail_prob of shape ({s}, {b})"),
        (np.shape(world.fail_kind) == (s, b), f"fail_kind of shape ({s}, {b})"),
        (np.all((world.fail_prob >= 0) & (world.fail_prob <= 1)), "fail_prob in [0, 1]"),
        (seq.ndim == 1 and seq.size >= 1, "a non-empty sequence"),
        (np.all((seq >= 0) & (seq < b)), "sequence items that are behaviour indices"),
        (np.shape(world.step_reward) == seq.shape, "one step_reward per sequence item"),
        (np.shape(world.duration_lo) == (b,) == np.shape(world.duration_hi), "(B,) durations"),
        (np.all(world.duration_lo >= 0) and np.all(world.duration_hi >= world.duration_lo),
         "0 <= duration_lo <= duration_hi"),
        (world.timeout >= 1, "timeout >= 1"),
    ]
    for ok, expected in checks:
        if not ok:
            raise ValueError(f"invalid WorldModel: expected {expected}")


def world_arrays(world: model.WorldModel) -> tuple:
    """The WorldModel's arrays in the order :func:`attempt` takes them (contiguous, typed)."""
    check_world(world)
    return (
        np.ascontiguousarray(world.fail_prob, dtype=np.float64),
        np.ascontiguousarray(world.fail_kind, dtype=np.int8),
        np.ascontiguousarray(world.duration_lo, dtype=np.int64),
        np.ascontiguousarray(world.duration_hi, dtype=np.int64),
        int(world.timeout),
        np.ascontiguousarray(world.sequence, dtype=np.int64),
        np.ascontiguousarray(world.step_reward, dtype=np.float64),
    )
