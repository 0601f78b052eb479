"""One behavioural transition of the neural agent around its node dynamics, compiled.

Both batched kernels (:mod:`dftseq.behavior.batched`, per trial, and
:mod:`dftseq.behavior.lockstep`, trials stepping together) begin a transition with
:func:`choose_and_attempt` — the choice in the trial's stable state (the learner's
ε-greedy :func:`dftseq.learn.rules.select`, or the competition of
:func:`dftseq.behavior.organiser.compete`) and the world's draw of its outcome
(:func:`dftseq.worlds.abstract.dynamics.attempt`) — then run the EB's nodes until its CoS or
CoD, and end it with :func:`conclude`: a CoD that came before a granted CoS is a timer
failure, the learner's update (:func:`dftseq.learn.rules.observe`) and the trial's counters
(the ``C_*`` columns of :mod:`dftseq.behavior.neural_agent`), among them the exact learned
time (the whole table re-evaluated after the update: a neural transition takes thousands of
time steps, so this costs nothing measurable).

``world`` is ``dynamics.world_arrays(world)`` followed by the decision states, their
correct behaviours and the shaping potential (``rules.potential_of``).

The two are compiled functions of their own, not inlined into the kernels: both kernels
then share one compiled copy (a first run compiles it once, not once per call site), and a
call costs nanoseconds beside a transition's thousands of node updates.
"""

from __future__ import annotations

import numba
import numpy as np

from dftseq.behavior import compiled as cx
from dftseq.behavior import neural_agent as na
from dftseq.behavior.organiser import compete
from dftseq.learn import rules, tracking
from dftseq.worlds.abstract import dynamics


@numba.njit(cache=True)
def choose_and_attempt(p, world, competitive, cp, dt, values, fvars, lrng, wrng, nrng, c, row):
    """The behaviour chosen in the trial's state and the world's attempt of it:
    ``(s, b, s2, progress, reward, duration, outcome, terminal)`` (``row``: scratch of B)."""
    fail_prob, fail_kind, dlo, dhi, timeout, seq, step_reward = (
        world[0], world[1], world[2], world[3], world[4], world[5], world[6])
    B = fail_prob.shape[1]
    K = values.shape[0] // (B + 1)
    s = c[na.C_STATE]
    if competitive:
        for k in range(B):
            row[k] = values[s * K + k]
        b, steps = compete(row, cp, rules.epsilon_of(p, fvars, s), dt, nrng)
        c[na.C_TICKS] += steps
    else:
        b = rules.select(p, values, fvars, K, B, s, lrng)
    s2, prog, r, dur, outcome, terminal = dynamics.attempt(
        fail_prob, fail_kind, dlo, dhi, timeout, seq, step_reward, wrng, s,
        c[na.C_PROGRESS], b)
    return s, b, s2, prog, r, dur, outcome, terminal


@numba.njit(cache=True)
def conclude(p, fail_ends, dt, B, K, values, traces, active, ivars, fvars, c, creward, t, s,
             b, s2, prog, r, terminal, outcome, event, end, dec, corr, phi):
    """End trial ``t``'s transition after its node event at time step ``end``; returns
    ``(transition, outcome)``, the outcome as the learner saw it."""
    F = B
    if event == cx.EV_COD and outcome == dynamics.SUCCESS:
        s2, prog, r, terminal, outcome = F, 0, 0.0, False, dynamics.TIMER
    truncated = fail_ends and s2 == F
    rules.observe(p, values, traces, active, ivars, fvars, K, B, s, b, s2,
                  rules.shaped(p, phi, s, s2, r, terminal), terminal, truncated)
    transition = c[na.C_TRANSITIONS] + 1
    c[na.C_TRANSITIONS] = transition
    c[na.C_TICKS] = end
    creward[t] += r
    if terminal:
        c[na.C_EPISODES] += 1
        if c[na.C_DISC_TR] < 0:
            c[na.C_DISC_TR] = transition
            c[na.C_DISC_T] = int(np.rint(end * dt))
    if tracking.fully_correct(values, K, B, dec, corr):
        if c[na.C_LEARN_TR] < 0:
            c[na.C_LEARN_TR] = transition
            c[na.C_LEARN_T] = int(np.rint(end * dt))
    else:
        c[na.C_LEARN_TR] = -1
        c[na.C_LEARN_T] = -1
    c[na.C_STATE] = F if terminal else s2
    c[na.C_PROGRESS] = prog
    c[na.C_PREV] = b
    return transition, outcome
