"""The batched kernel: many independent trials of learner + abstract world, compiled.

``advance_batch`` runs ``prange`` over trials; each trial owns its random state and its
arrays (rows of the stacked arrays below), so a trial's result depends only on its own
seed, never on the batch it is in or on thread scheduling. Per transition and trial:

1. ``rules.select`` an ε-greedy behaviour b in the current stable state s;
2. ``dynamics.attempt`` it in the world (hidden progress, failure model, duration);
3. ``rules.observe`` the transition (update + ε decay), the rows it touched re-evaluated
   by ``tracking`` (the exact learned time);
4. update the counters; on completion of the sequence, start the next episode in F.

Stacked per-trial arrays (leading axis = trials in the batch):
``rng (n, 4) uint64``, ``values``/``traces (n, S*K) float64``, ``active (n, S*K) uint64``,
``ivars (n, rules.N_IVARS) int64``, ``fvars (n, rules.N_FVARS) float64``,
``wvars (n, N_WVARS) int64`` (world state and counters, ``W_*`` below) and
``creward (n,) float64`` (cumulative reward), ``trk (n, tracking.size(D)) int64`` and
``trkf (n, D) float64`` (the exact-learning trackers; ``dix`` maps states to decision
indices); ``phi`` the shaping
potential over states (empty: none, ``rules.potential_of``).

Checkpoints: with ``first > 0`` the metrics are written after ``first`` transitions and
then every ``every`` into the ``rec_*`` arrays (checkpoint axis second). Event log: with
a log capacity > 0 each transition is written to ``log_int (n, cap, 6)`` = (transition,
time step at its end, state, behaviour, next state, outcome) and ``log_reward (n, cap)``;
the caller drains it.
"""

from __future__ import annotations

import numba
import numpy as np
from numba import prange

from dftseq.learn import rules, tracking
from dftseq.learn.metrics import trial_margins
from dftseq.worlds.abstract.dynamics import SUCCESS, attempt

W_STATE = 0  # current stable state
W_PROGRESS = 1  # hidden progress along the sequence
W_TRANSITIONS = 2  # behavioural transitions done
W_TIME = 3  # cumulative world time steps
W_EPISODES = 4  # sequences completed
W_DISC_TRANSITION = 5  # transition count at the first completion (-1 = not yet)
W_DISC_TIME = 6  # cumulative time steps at the first completion (-1 = not yet)
N_WVARS = 7

_N_PARAMS = 11  # entries of the tuple ``_advance_trial`` makes of the parameter vector
if rules.N_PARAMS != _N_PARAMS:
    raise ImportError(f"batch._advance_trial reads {_N_PARAMS} parameters, rules has "
                      f"{rules.N_PARAMS}: extend its tuple")

LOG_FIELDS = ("transition", "time_step", "state", "behaviour", "next_state", "outcome")


@numba.njit(cache=True, inline="always")
def _log_event(log_int, log_reward, log_n, t, n_done, time, s, b, s2, outcome, r):
    """Append one transition (``LOG_FIELDS`` and its reward) to trial ``t``'s event log."""
    j = log_n[t]
    log_int[t, j, 0] = n_done
    log_int[t, j, 1] = time
    log_int[t, j, 2] = s
    log_int[t, j, 3] = b
    log_int[t, j, 4] = s2
    log_int[t, j, 5] = outcome
    log_reward[t, j] = r
    log_n[t] = j + 1


@numba.njit(cache=True, inline="always")
def _record(values, fvars, w, cum_r, time, t, c, rec_reward, rec_eps, rec_episodes, rec_time,
            rec_values):
    """Checkpoint ``c`` of trial ``t``: reward, ε, episodes, time and a copy of the table."""
    rec_reward[t, c] = cum_r
    rec_eps[t, c] = fvars[rules.FV_EPS]
    rec_episodes[t, c] = w[W_EPISODES]
    rec_time[t, c] = time
    for i in range(values.shape[0]):
        rec_values[t, c, i] = values[i]


# Speed notes. The rules, the RNG and the world are inlined here (``inline="always"``) and
# this function is compiled without numba's reference-counting runtime (``_nrt=False``):
# with NRT on, every inlined call increfs/decrefs its array arguments through the runtime,
# which costs ~20 ns per call and halved the throughput. Nothing here allocates.
@numba.njit(cache=True, _nrt=False)
def _advance_trial(
    p, fail_prob, fail_kind, dlo, dhi, timeout, seq, step_reward, fail_ends, dec, corr,
    dix, trk, trkf, phi,
    rng, values, traces, active, ivars, fvars, w, creward, t, n_steps, every, first,
    rec_corr, rec_margin, rec_reward, rec_eps, rec_episodes, rec_time, rec_values,
    log_int, log_reward, log_n,
):
    """Advance trial ``t`` by ``n_steps`` transitions (arguments as in ``advance_batch``)."""
    # the parameters as a tuple: registers, not reloaded after every store to a float array
    # (which numba must assume could alias ``p``); one entry per ``rules.P_*`` (_N_PARAMS)
    p = (p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9], p[10])
    B = fail_prob.shape[1]
    K = values.shape[0] // (B + 1)
    cap = log_int.shape[1]
    s = w[W_STATE]
    progress = w[W_PROGRESS]
    n_done = w[W_TRANSITIONS]
    time = w[W_TIME]
    cum_r = creward[t]
    until_record = first  # transitions until the first checkpoint of this call (0: none)
    c = 0
    low = -np.inf  # the lowest threshold (tracking.refresh): unknown, so refresh first
    for _ in range(n_steps):
        b = rules.select(p, values, fvars, K, B, s, rng)
        s2, progress, r, dur, outcome, terminal = attempt(
            fail_prob, fail_kind, dlo, dhi, timeout, seq, step_reward, rng, s, progress, b
        )
        truncated = fail_ends and outcome != SUCCESS
        entered = tracking.note_credit(s, dix, trk, n_done + 1)
        rl = rules.shaped(p, phi, s, s2, r, terminal)
        rules.observe(p, values, traces, active, ivars, fvars, K, B, s, b, s2, rl, terminal,
                      truncated)
        n_done += 1
        time += dur
        if entered or fvars[rules.FV_DRIFT] >= low:
            low = tracking.refresh(values, fvars, K, B, dec, corr, trk, trkf, n_done, time)
        cum_r += r
        if terminal:
            w[W_EPISODES] += 1
            if w[W_DISC_TRANSITION] < 0:
                w[W_DISC_TRANSITION] = n_done
                w[W_DISC_TIME] = time
        if cap > 0 and log_n[t] < cap:
            _log_event(log_int, log_reward, log_n, t, n_done, time, s, b, s2, outcome, r)
        s = B if terminal else s2  # the next episode starts in F
        until_record -= 1
        if until_record == 0:
            until_record = every
            rec_corr[t, c] = trial_margins(values, K, B, dec, corr, rec_margin[t, c])
            _record(values, fvars, w, cum_r, time, t, c, rec_reward, rec_eps, rec_episodes,
                    rec_time, rec_values)
            c += 1
    w[W_STATE] = s
    w[W_PROGRESS] = progress
    w[W_TRANSITIONS] = n_done
    w[W_TIME] = time
    creward[t] = cum_r


@numba.njit(parallel=True, cache=True)
def advance_batch(
    p, fail_prob, fail_kind, dlo, dhi, timeout, seq, step_reward, fail_ends, dec, corr,
    dix, trk, trkf, phi,
    rng, values, traces, active, ivars, fvars, wvars, creward, n_steps, every, first,
    rec_corr, rec_margin, rec_reward, rec_eps, rec_episodes, rec_time, rec_values,
    log_int, log_reward, log_n,
):
    """Advance every trial of the batch by ``n_steps`` behavioural transitions, in parallel.

    ``p``: ``rules.params_vector``; world arrays: ``dynamics.world_arrays`` plus
    ``fail_ends`` (bool); ``dec``/``corr``: decision states and their correct behaviours.
    """
    for i in prange(rng.shape[0]):
        t = np.int64(i)  # prange's index is uint64 inside the parallel region: one
        _advance_trial(  # specialisation of _advance_trial, not two (half the compile)
            p, fail_prob, fail_kind, dlo, dhi, timeout, seq, step_reward, fail_ends, dec, corr,
            dix, trk[t], trkf[t], phi, rng[t], values[t], traces[t], active[t], ivars[t],
            fvars[t], wvars[t], creward, t, n_steps, every, first, rec_corr, rec_margin,
            rec_reward, rec_eps, rec_episodes, rec_time, rec_values, log_int, log_reward, log_n,
        )


@numba.njit(cache=True)
def advance_batch_serial(
    p, fail_prob, fail_kind, dlo, dhi, timeout, seq, step_reward, fail_ends, dec, corr,
    dix, trk, trkf, phi,
    rng, values, traces, active, ivars, fvars, wvars, creward, n_steps, every, first,
    rec_corr, rec_margin, rec_reward, rec_eps, rec_episodes, rec_time, rec_values,
    log_int, log_reward, log_n,
):
    """:func:`advance_batch` on one thread: the trials one after another (the same calls, so
    the same data). Worker processes run one thread each; without the parallel region a
    first run compiles in two thirds of the time."""
    for t in range(rng.shape[0]):
        _advance_trial(
            p, fail_prob, fail_kind, dlo, dhi, timeout, seq, step_reward, fail_ends, dec, corr,
            dix, trk[t], trkf[t], phi, rng[t], values[t], traces[t], active[t], ivars[t],
            fvars[t], wvars[t], creward, t, n_steps, every, first, rec_corr, rec_margin,
            rec_reward, rec_eps, rec_episodes, rec_time, rec_values, log_int, log_reward, log_n,
        )


def _refresh_caches() -> None:
    """Flush the compiled caches if any inlined source changed (see ``_jitcache``)."""
    import sys

    from dftseq.learn import _jitcache, index, metrics, params, rng
    from dftseq.worlds.abstract import dynamics, model

    _jitcache.refresh_if_sources_changed(
        [index, rng, rules, metrics, params, tracking, dynamics, model, sys.modules[__name__]]
    )


_refresh_caches()
