"""The batched neural agent in lock-step: a thread's trials take each time step together.

:func:`advance_lockstep` splits the trial rows into one share per thread (``prange``). A
share keeps its trials' node state as columns of a block (:mod:`dftseq.dft.blocknodes`):
one :func:`_tick_block` is one time step of :func:`dftseq.behavior.compiled._tick` for every
live trial of the share, its loops running over trials (vectorised). What differs between
trials is scalar and per trial (:func:`_after_tick`): the release phase (no go signal until
the previous EB's CoS and CoD are below threshold), the attempt phase (go, the world's CoS
signal ``cos_at`` steps after the start or the precondition signal, until b's CoS or CoD
crosses threshold), and at the event the transition's bookkeeping
(:func:`dftseq.learn.rules.observe`, counters), then the next choice
(:func:`dftseq.learn.rules.select` or :func:`~dftseq.behavior.organiser.compete`) and the
world's attempt (:func:`dftseq.worlds.abstract.dynamics.attempt`).

A trial that has done its ``n`` transitions (or got stuck) is retired by compaction: its
column is written back to the trial's own arrays and the block's last live column moves
into its place, so the block's loops run over live trials only and a retired trial's state,
timers and noise lanes are never touched again (masking would keep computing the dead
columns and need a select on every store). Per trial the operations and their order are
those of :func:`dftseq.behavior.compiled.attempt` and
:func:`dftseq.behavior.batched._advance_trial`, so the data are bit-identical (tested).
"""

from __future__ import annotations

import numba
import numpy as np
from numba import prange

from dftseq.behavior import compiled as cx
from dftseq.behavior import neural_agent as na
from dftseq.behavior.eb import THRESHOLD
from dftseq.behavior.transition import choose_and_attempt, conclude
from dftseq.dft.blocknodes import block_normals, block_outputs, block_update
from dftseq.worlds.abstract import dynamics

# a trial's transition in progress (columns of the share's int table ``st``, row = trial)
P_T, P_LEFT, P_S, P_B, P_S2, P_PROG, P_OUTCOME, P_TERMINAL, P_COS_AT, P_UNMET, P_START = \
    range(11)
N_P = 11
# what the per-tick check of a block column needs (rows of the share's int table ``col``):
# the two watched nodes, the phase (GO: 1, release: 0), steps in the phase, and the step at
# which something is due (the world's CoS signal, or max_steps)
W_A, W_B, W_GO, W_STEPS, W_DUE = range(5)
N_W = 5


@numba.njit(cache=True, inline="always")
def _timers_block(OUT, TIM, STIM, idx, signals, m):
    """CoD timers of every EB from the current outputs, trials j < m (``_tick``'s first step):
    timer_e += dt while the intention's output is >= 0.5, else 0; the CoD input is
    ``timer_to_cod`` once the timer reaches the timeout."""
    timer_w, timeout, dt = signals[3], signals[4], signals[5]
    for e in range(idx.shape[0]):
        out, tim, stim = OUT[idx[e, cx.I_INT]], TIM[e], STIM[idx[e, cx.I_COD]]
        for j in range(m):
            tim[j] = tim[j] + dt if out[j] >= 0.5 else 0.0
            stim[j] = timer_w if tim[j] >= timeout else 0.0


@numba.njit(cache=True, error_model="numpy")  # its own function: loops vectorise as alone
def _tick_block(blk, sysa, kind, idx, signals, m):
    """One time step (timers, normals, outputs, update) of the block's trials j < m."""
    U, OUT, STIM, ACC, Z, L, TIM = blk
    layout, h, rate, beta, theta, noise_scale, n_noisy = sysa
    _timers_block(OUT, TIM, STIM, idx, signals, m)
    if n_noisy > 0:
        block_normals(L, Z, m)
    block_outputs(U, beta, theta, kind, OUT, m)
    block_update(U, OUT, layout, h, rate, STIM, noise_scale, Z, n_noisy, ACC, m)


@numba.njit(cache=True, inline="always")
def _column(blk, j, u, out, timers, lanes, to_block):
    """Copy one trial's state into block column ``j`` (``to_block``) or back out of it."""
    U, OUT, STIM, ACC, Z, L, TIM = blk
    for i in range(u.shape[0]):
        if to_block:
            U[i, j], OUT[i, j] = u[i], out[i]
        else:
            u[i], out[i] = U[i, j], OUT[i, j]
    for e in range(timers.shape[0]):
        if to_block:
            TIM[e, j] = timers[e]
        else:
            timers[e] = TIM[e, j]
    for w in range(4):
        for k in range(lanes.shape[1]):
            if to_block:
                L[w, k, j] = lanes[w, k]
            else:
                lanes[w, k] = L[w, k, j]


@numba.njit(cache=True, inline="always")
def _move(blk, col, src, dst):
    """Column ``src`` of every per-trial block array to column ``dst`` (compaction)."""
    U, OUT, STIM, ACC, Z, L, TIM = blk
    for w in range(col.shape[0]):
        col[w, dst] = col[w, src]
    for i in range(U.shape[0]):
        U[i, dst], OUT[i, dst], STIM[i, dst] = U[i, src], OUT[i, src], STIM[i, src]
    for e in range(TIM.shape[0]):
        TIM[e, dst] = TIM[e, src]
    for w in range(4):
        for k in range(L.shape[1]):
            L[w, k, dst] = L[w, k, src]


@numba.njit(cache=True)
def _begin(tr, st):
    """Start a trial's next transition (``_advance_trial`` up to the node dynamics): choose
    b, the world's attempt; the attempt's pending values go to ``st``; returns r."""
    p, world, competitive, cp, dt, values, fvars, lrng, wrng, nrng, c, row = tr
    s, b, s2, prog, r, dur, outcome, terminal = choose_and_attempt(
        p, world, competitive, cp, dt, values, fvars, lrng, wrng, nrng, c, row)
    st[P_S], st[P_B], st[P_S2], st[P_PROG], st[P_OUTCOME] = s, b, s2, prog, outcome
    st[P_TERMINAL] = 1 if terminal else 0
    st[P_COS_AT] = int(np.ceil(dur / dt)) if outcome == dynamics.SUCCESS else -1
    st[P_UNMET] = 1 if outcome == dynamics.PRECONDITION else 0
    st[P_T] = c[na.C_TICKS]
    return r


@numba.njit(cache=True)
def _finish(p, world, fail_ends, values, traces, active, ivars, fvars, c, creward, t, st, r,
            event, dt):
    """Trial ``t``'s transition after its event (``_advance_trial`` after the attempt)."""
    B = world[0].shape[1]
    conclude(p, fail_ends, dt, B, values.shape[0] // (B + 1), values, traces, active, ivars,
             fvars, c, creward, t, st[P_S], st[P_B], st[P_S2], st[P_PROG], r,
             st[P_TERMINAL] != 0, st[P_OUTCOME], event, st[P_T], world[7], world[8],
             world[9])


@numba.njit(cache=True, inline="always")
def _above(U, col, j):
    """Is either watched node of column ``j`` above threshold?"""
    return U[col[W_A, j], j] > THRESHOLD or U[col[W_B, j], j] > THRESHOLD


@numba.njit(cache=True)
def _release(st, col, U, STIM, j, idx, signals, prev, max_steps):
    """Column ``j`` enters the release phase of the attempt in ``st``: stimuli off, then
    no go signal while the previous EB's CoS or CoD is above threshold."""
    for i in range(STIM.shape[0]):
        STIM[i, j] = 0.0
    col[W_GO, j], col[W_STEPS, j], col[W_DUE, j] = 0, 0, max_steps
    if prev < 0:
        _go(st, col, STIM, j, idx, signals, max_steps)
        return
    col[W_A, j], col[W_B, j] = idx[prev, cx.I_COS], idx[prev, cx.I_COD]
    if not _above(U, col, j):
        _go(st, col, STIM, j, idx, signals, max_steps)


@numba.njit(cache=True)
def _go(st, col, STIM, j, idx, signals, max_steps):
    """The go signal for b (and the unmet precondition's) on at time step ``st[P_T]``: the
    attempt phase, watching b's CoS and CoD; the world's CoS signal is due at ``cos_at``."""
    b, cos_at = st[P_B], st[P_COS_AT]
    st[P_START] = st[P_T]
    col[W_A, j], col[W_B, j] = idx[b, cx.I_COS], idx[b, cx.I_COD]
    col[W_GO, j], col[W_STEPS, j], col[W_DUE, j] = 1, 0, max_steps
    STIM[idx[b, cx.I_TASK], j] = signals[0]
    if st[P_UNMET] != 0:
        STIM[idx[b, cx.I_PRE], j] = signals[2]
    if cos_at == 0:
        STIM[idx[b, cx.I_COS], j] = signals[1]
    elif 0 < cos_at < max_steps:
        col[W_DUE, j] = cos_at


@numba.njit(cache=True)
def _after_tick(st, col, U, STIM, j, idx, signals, max_steps):
    """Column ``j`` after a tick where its check fired: returns EV_COS / EV_COD / EV_STUCK,
    or -1 (the release ended: go; or the world's CoS signal went on), with the loop
    conditions of :func:`dftseq.behavior.compiled.attempt` in its order."""
    steps = col[W_STEPS, j]
    st[P_T] += steps
    col[W_STEPS, j] = 0  # st[P_T] + steps is the time step
    if col[W_GO, j] == 0:
        if steps >= max_steps:
            return cx.EV_STUCK
        _go(st, col, STIM, j, idx, signals, max_steps)
        return -1
    b = st[P_B]
    if U[idx[b, cx.I_COS], j] > THRESHOLD:
        return cx.EV_COS
    if U[idx[b, cx.I_COD], j] > THRESHOLD:
        return cx.EV_COD
    if steps >= max_steps:
        return cx.EV_STUCK
    STIM[idx[b, cx.I_COS], j] = signals[1]  # steps == cos_at
    col[W_STEPS, j], col[W_DUE, j] = steps, max_steps
    st[P_T] -= steps
    return -1


@numba.njit(cache=True, inline="always")
def _quiet(col, U, quiet, m):
    """After a tick, columns j < m: count the step; ``quiet[j]`` is True if nothing can
    happen (the release goes on, or no event and nothing due). Branch-free: vectorises."""
    for j in range(m):
        steps = col[W_STEPS, j] + 1
        col[W_STEPS, j] = steps
        hit = (U[col[W_A, j], j] > THRESHOLD) | (U[col[W_B, j], j] > THRESHOLD)
        quiet[j] = (hit == (col[W_GO, j] == 0)) & (steps < col[W_DUE, j])


@numba.njit(cache=True, error_model="numpy")  # no ZeroDivisionError branches: vectorisable
def _run_share(rows, n_steps, p, world, fail_ends, competitive, cp, dt, max_steps, sysa, kind,
               idx, signals, lrng, values, traces, active, ivars, fvars, wrng, nrng, lanes,
               u, out, timers, counters, creward, n_normals, stuck):
    """Trial rows ``rows`` (one thread's share) by ``n_steps`` transitions, in lock-step."""
    m = rows.shape[0]
    N, B = u.shape[1], timers.shape[1]
    blk = (np.empty((N, m)), np.empty((N, m)), np.zeros((N, m)), np.empty((N, m)),
           np.zeros((n_normals, m)), np.empty((4, lanes.shape[2], m), dtype=np.uint64),
           np.empty((B, m)))
    U, STIM = blk[0], blk[2]
    st = np.zeros((m, N_P), dtype=np.int64)
    col = np.zeros((N_W + 1, m), dtype=np.int64)  # last row: column -> index into rows
    rew = np.zeros(m)
    row = np.zeros(B)
    quiet = np.zeros(m, dtype=np.bool_)
    for j in range(m):
        t = rows[j]
        _column(blk, j, u[t], out[t], timers[t], lanes[t], True)
        st[j, P_LEFT], col[N_W, j] = n_steps, j
        tr = (p, world, competitive, cp, dt, values[t], fvars[t], lrng[t], wrng[t], nrng[t],
              counters[t], row)
        rew[j] = _begin(tr, st[j])
        _release(st[j], col, U, STIM, j, idx, signals, counters[t, na.C_PREV], max_steps)
    while m > 0:
        _tick_block(blk, sysa, kind, idx, signals, m)
        _quiet(col, U, quiet, m)
        for j in range(m - 1, -1, -1):  # descending: a retired column takes a done one's
            if quiet[j]:
                continue
            k = col[N_W, j]
            t, s = rows[k], st[k]
            event = _after_tick(s, col, U, STIM, j, idx, signals, max_steps)
            if event < 0:
                continue
            if event == cx.EV_STUCK:
                stuck[t] = counters[t, na.C_TRANSITIONS] + 1
                s[P_LEFT] = 0
            else:
                _finish(p, world, fail_ends, values[t], traces[t], active[t], ivars[t],
                        fvars[t], counters[t], creward, t, s, rew[k], event, dt)
                s[P_LEFT] -= 1
            if s[P_LEFT] > 0:
                tr = (p, world, competitive, cp, dt, values[t], fvars[t], lrng[t], wrng[t],
                      nrng[t], counters[t], row)
                rew[k] = _begin(tr, s)
                _release(s, col, U, STIM, j, idx, signals, counters[t, na.C_PREV], max_steps)
                continue
            _column(blk, j, u[t], out[t], timers[t], lanes[t], False)  # retire trial t
            m -= 1
            if j < m:
                _move(blk, col, m, j)


@numba.njit(parallel=True, cache=True, error_model="numpy")
def advance_lockstep(shares, rows, n_steps, p, world, fail_ends, competitive, cp, dt, max_steps,
                     seg, data, h, rate, beta, theta, noise_scale, n_noisy, kind, idx,
                     signals, lrng, values, traces, active, ivars, fvars, wrng, nrng, lanes,
                     u, out, timers, counters, creward, n_normals, stuck):
    """Advance trial rows ``rows`` by ``n_steps`` transitions each, in ``shares`` lock-step
    shares (one per thread). ``stuck[row]``: the transition at which an attempt reached
    neither CoS nor CoD (else left as is). The system arrays come flat (parfors take flat
    arguments)."""
    for i in prange(shares):
        lo = rows.shape[0] * i // shares
        hi = rows.shape[0] * (i + 1) // shares
        sysa = ((seg, data), h, rate, beta, theta, noise_scale, n_noisy)
        _run_share(rows[lo:hi], n_steps, p, world, fail_ends, competitive, cp, dt, max_steps,
                   sysa, kind, idx, signals, lrng, values, traces, active, ivars, fvars, wrng,
                   nrng, lanes, u, out, timers, counters, creward, n_normals, stuck)


@numba.njit(cache=True, error_model="numpy")
def advance_lockstep_serial(shares, rows, n_steps, p, world, fail_ends, competitive, cp, dt,
                            max_steps, seg, data, h, rate, beta, theta, noise_scale, n_noisy,
                            kind, idx, signals, lrng, values, traces, active, ivars, fvars,
                            wrng, nrng, lanes, u, out, timers, counters, creward, n_normals,
                            stuck):
    """:func:`advance_lockstep` with one share (``shares`` must be 1), without the parallel
    region: what a one-thread worker runs (the same call, so the same data), compiled in
    two thirds of the time."""
    sysa = ((seg, data), h, rate, beta, theta, noise_scale, n_noisy)
    _run_share(rows[0:rows.shape[0]], n_steps, p, world, fail_ends, competitive, cp, dt,
               max_steps, sysa, kind, idx, signals, lrng, values, traces, active, ivars, fvars,
               wrng, nrng, lanes, u, out, timers, counters, creward, n_normals, stuck)
