"""The neural agent batched: every trial of a block in one compiled call, trials in parallel.

:class:`BatchedNeuralRunner` runs exactly the dynamics of the per-trial reference
:class:`~dftseq.behavior.neural_agent.NeuralRunner` (which stays as the readable oracle the
tests compare against), but a whole ``advance(n)`` is one numba call: ``prange`` over trials,
and per trial the choice (:func:`dftseq.learn.rules.select` or
:func:`~dftseq.behavior.organiser.compete`), the world's attempt
(:func:`dftseq.worlds.abstract.dynamics.attempt`), the node dynamics until the CoS or CoD and
the learner's update (:func:`dftseq.learn.rules.observe`), with no Python per transition or
time step.

Same seeds, same streams, same arithmetic in the same order, so the data are bit-identical
to the reference's (tested): the coupling matrix is stored in compressed rows
(:func:`dftseq.dft.fastnodes.csr`), whose sum visits the non-zero weights in the order the
dense loop does; Box-Muller normals are drawn exactly as the reference draws them, but the
cosine or sine of a pair is skipped when its node has no noise (its normal is multiplied
by 0 there). Trials whose activity is logged run the same kernel one transition at a time
while their node activity is logged, so their logs too are the reference's.
"""

from __future__ import annotations

from collections.abc import Sequence

import numba
import numpy as np
from numba import prange

from dftseq.behavior import compiled as cx
from dftseq.behavior import neural_agent as na
from dftseq.behavior.eb import THRESHOLD
from dftseq.behavior.organiser import compete
from dftseq.dft.fastnodes import csr, node_outputs, node_update_csr
from dftseq.learn import rules
from dftseq.learn.metrics import Checkpoint, policy_metrics
from dftseq.learn.params import LearnerParams
from dftseq.learn.rng import uniform
from dftseq.spec.neural_section import NeuralSection
from dftseq.worlds.abstract import dynamics
from dftseq.worlds.abstract.model import WorldModel

C = na  # counter column names (C_STATE, ...) live beside the reference
LEARNER_KEYS = ("values", "traces", "active", "ivars", "fvars")


def pair_needs(noise_scale: np.ndarray) -> np.ndarray:
    """Per Box-Muller pair (i, i+1): bit 1 = the cosine is used (node i noisy), bit 2 = sine."""
    n = noise_scale.shape[0]
    need = np.zeros((n + 1) // 2, dtype=np.int64)
    for i in range(0, n, 2):
        need[i // 2] = int(noise_scale[i] > 0) | (2 * int(i + 1 < n and noise_scale[i + 1] > 0))
    return need


@numba.njit(cache=True, inline="always")
def _normals(rng, xi, need):
    """The reference's Box-Muller normals (same draws), skipping unused cos / sin."""
    n = xi.shape[0]
    for i in range(0, n, 2):
        u1 = 1.0 - uniform(rng)
        u2 = uniform(rng)
        m = need[i // 2]
        if m == 0:
            continue
        r = np.sqrt(-2.0 * np.log(u1))
        if m & 1:
            xi[i] = r * np.cos(2.0 * np.pi * u2)
        if m & 2:
            xi[i + 1] = r * np.sin(2.0 * np.pi * u2)


@numba.njit(cache=True, inline="always")
def _tick(u, out, sysa, beta, theta, kind, stim, noise_scale, xi, need, rng, noisy, idx,
          timers, signals, t, log_every, log_t, log_u, log_n):
    """The reference's ``compiled._tick`` with the coupling in compressed rows."""
    indptr, indices, data, h, rate = sysa
    timer_w, timeout, dt = signals[3], signals[4], signals[5]
    for e in range(idx.shape[0]):
        if out[idx[e, cx.I_INT]] >= 0.5:
            timers[e] += dt
        else:
            timers[e] = 0.0
        stim[idx[e, cx.I_COD]] = timer_w if timers[e] >= timeout else 0.0
    if noisy:
        _normals(rng, xi, need)
    node_outputs(u, beta, theta, kind, out)
    node_update_csr(u, out, indptr, indices, data, h, rate, stim, noise_scale, xi)
    t += 1
    if log_every > 0 and t % log_every == 0 and log_n[0] < log_t.shape[0]:
        k = log_n[0]
        log_t[k] = t
        log_u[k, :] = u
        log_n[0] = k + 1
    return t


@numba.njit(cache=True)
def _attempt_nodes(u, out, sysa, beta, theta, kind, noise_scale, need, idx, signals, timers,
                   rng, stim, xi, prev, b, cos_at, unmet, max_steps, t, log_every, log_t, log_u,
                   log_n):
    """The reference's ``compiled.run_attempt`` (release, go, CoS signal, until CoS / CoD)."""
    n = u.shape[0]
    for i in range(n):
        stim[i] = 0.0
    noisy = False
    for i in range(n):
        if noise_scale[i] > 0.0:
            noisy = True
    go, cos_w, pre_w = signals[0], signals[1], signals[2]
    steps = 0
    if prev >= 0:
        while u[idx[prev, cx.I_COS]] > THRESHOLD or u[idx[prev, cx.I_COD]] > THRESHOLD:
            t = _tick(u, out, sysa, beta, theta, kind, stim, noise_scale, xi, need, rng, noisy,
                      idx, timers, signals, t, log_every, log_t, log_u, log_n)
            steps += 1
            if steps >= max_steps:
                return cx.EV_STUCK, t, t
    start = t
    stim[idx[b, cx.I_TASK]] = go
    if unmet:
        stim[idx[b, cx.I_PRE]] = pre_w
    k = 0
    while k < max_steps:
        if cos_at >= 0 and k >= cos_at:
            stim[idx[b, cx.I_COS]] = cos_w
        t = _tick(u, out, sysa, beta, theta, kind, stim, noise_scale, xi, need, rng, noisy,
                  idx, timers, signals, t, log_every, log_t, log_u, log_n)
        k += 1
        if u[idx[b, cx.I_COS]] > THRESHOLD:
            return cx.EV_COS, start, t
        if u[idx[b, cx.I_COD]] > THRESHOLD:
            return cx.EV_COD, start, t
    return cx.EV_STUCK, start, t


@numba.njit(cache=True)
def _advance_trial(n_steps, p, world, fail_ends, competitive, cp, dt, max_steps, sysa, beta,
                   theta, kind, noise_scale, need, idx, signals, lrng, values, traces, active,
                   ivars, fvars, wrng, nrng, u, out, timers, c, creward, t, stim, xi, tl, j,
                   log_every, log_t, log_u, log_n):
    """Trial row ``t``: ``n_steps`` transitions as ``NeuralRunner._transition``; timeline rows
    go to slot ``j`` of ``tl`` (none if ``j < 0``). Returns 0, or the 1-based transition at
    which an attempt reached neither CoS nor CoD."""
    fail_prob, fail_kind, dlo, dhi, timeout, seq, step_reward = world
    B = fail_prob.shape[1]
    F = B
    K = values.shape[0] // (B + 1)
    row = np.zeros(B)
    for _ in range(n_steps):
        s = c[na.C_STATE]
        if competitive:
            for k in range(B):
                row[k] = values[s * K + k]
            b, steps = compete(row, cp, fvars[rules.FV_EPS], dt, nrng)
            c[na.C_TICKS] += steps
        else:
            b = rules.select(p, values, fvars, K, B, s, lrng)
        s2, prog, r, dur, outcome, terminal = dynamics.attempt(
            fail_prob, fail_kind, dlo, dhi, timeout, seq, step_reward, wrng, s,
            c[na.C_PROGRESS], b)
        cos_at = int(np.ceil(dur / dt)) if outcome == dynamics.SUCCESS else -1
        transition = c[na.C_TRANSITIONS] + 1
        event, start, end = _attempt_nodes(
            u, out, sysa, beta, theta, kind, noise_scale, need, idx, signals, timers, nrng,
            stim, xi, c[na.C_PREV], b, cos_at, outcome == dynamics.PRECONDITION, max_steps,
            c[na.C_TICKS], log_every, log_t, log_u, log_n)
        if event == cx.EV_STUCK:
            return transition
        if event == cx.EV_COD and outcome == dynamics.SUCCESS:
            s2, prog, r, terminal, outcome = F, 0, 0.0, False, dynamics.TIMER
        truncated = fail_ends and s2 == F
        rules.observe(p, values, traces, active, ivars, fvars, K, B, s, b, s2, r, terminal,
                      truncated)
        c[na.C_TRANSITIONS] = transition
        c[na.C_TICKS] = end
        creward[t] += r
        if terminal:
            c[na.C_EPISODES] += 1
            if c[na.C_DISC_TR] < 0:
                c[na.C_DISC_TR] = transition
                c[na.C_DISC_T] = int(np.rint(end * dt))
        c[na.C_STATE] = F if terminal else s2
        c[na.C_PROGRESS] = prog
        c[na.C_PREV] = b
        if j >= 0:  # timeline row; slot j's count is kept in tl[j, 0, 0]
            k = tl[j, 0, 0] + 1
            tl[j, k, 0] = transition
            tl[j, k, 1] = s
            tl[j, k, 2] = b
            tl[j, k, 3] = start
            tl[j, k, 4] = end
            tl[j, k, 5] = outcome
            tl[j, 0, 0] = k
    return 0


@numba.njit(parallel=True, cache=True)
def advance_rows(rows, slots, n_steps, p, world, fail_ends, competitive, cp, dt, max_steps, sysa,
                 beta, theta, kind, noise_scale, need, idx, signals, lrng, values, traces, active,
                 ivars, fvars, wrng, nrng, u, out, timers, counters, creward, stim, xi, tl,
                 log_every, log_t, log_u, log_n, stuck):
    """Advance trial rows ``rows`` by ``n_steps`` transitions each, in parallel.

    ``slots[i]`` is row ``rows[i]``'s timeline slot in ``tl`` (-1: none); node activity is
    logged (``log_every > 0``) only for a single row. ``stuck[row]`` gets the transition at
    which an attempt reached neither CoS nor CoD (0 if none).
    """
    for i in prange(rows.shape[0]):
        t = rows[i]
        stuck[t] = _advance_trial(
            n_steps, p, world, fail_ends, competitive, cp, dt, max_steps, sysa, beta, theta,
            kind, noise_scale, need, idx, signals, lrng[t], values[t], traces[t], active[t],
            ivars[t], fvars[t], wrng[t], nrng[t], u[t], out[t], timers[t], counters[t],
            creward, t, stim[t], xi[t], tl, slots[i], log_every, log_t, log_u, log_n)


class BatchedNeuralRunner:
    """The neural agent's trials batched (the Runner protocol; same data as ``NeuralRunner``)."""

    def __init__(self, world: WorldModel, params: LearnerParams, root_seed: int,
                 trial_ids: Sequence[int] | np.ndarray, section: NeuralSection | None = None,
                 total_transitions: int | None = None) -> None:
        # the reference builds (and validates) the system, logs and streams; its state
        # arrays become this runner's rows
        self.ref = na.NeuralRunner(world, params, root_seed, trial_ids, section,
                                   total_transitions)
        r = self.ref
        self.world, self.params, self.section = world, params, r.section
        self.root_seed, self.trial_ids, self.n_trials = r.root_seed, r.trial_ids, r.n_trials
        self.total_transitions, self.n_behaviours = total_transitions, r.n_behaviours
        self.node_names = r.node_names
        mem = [lr._mem for lr in r.learners]
        self.learner = {k: np.stack([m[k] for m in mem]) for k in LEARNER_KEYS}
        self.lrng = np.stack([lr._rng for lr in r.learners])
        self.K = r.learners[0].n_columns
        self._p = rules.params_vector(params)
        sysm = r.system
        indptr, indices, data = csr(sysm.W)
        self._sysa = (indptr, indices, data, sysm.h, sysm.rate)
        self._need = pair_needs(sysm.noise_scale)
        n, N = self.n_trials, len(self.node_names)
        self._stim, self._xi = np.zeros((n, N)), np.zeros((n, N))
        self._stuck = np.zeros(n, dtype=np.int64)
        self._logged = np.array([t for t in range(n) if int(self.trial_ids[t]) in r._log_trials],
                                dtype=np.int64)
        self._plain = np.setdiff1d(np.arange(n, dtype=np.int64), self._logged)
        self._no_log = (np.zeros(0, dtype=np.int64), np.zeros((0, N)), np.zeros(1, np.int64))

    # the reference's state arrays are this runner's state (shared, not copied)
    @property
    def counters(self) -> np.ndarray:
        return self.ref.counters

    @property
    def transitions_done(self) -> int:
        return int(self.ref.counters[0, C.C_TRANSITIONS])

    # ---- running ---------------------------------------------------------------------
    def advance(self, n: int) -> None:
        """Run every trial ``n`` more behavioural transitions."""
        if n < 0:
            raise ValueError("n must be >= 0")
        if n == 0:
            return
        done = self.transitions_done
        if self._plain.size:
            self._run(self._plain, n)
        for t in self._logged:
            self._run_logged(int(t), done, n)

    def _run(self, rows: np.ndarray, n: int, timeline: bool = False,
             log_every: int = 0, log: tuple | None = None) -> np.ndarray:
        r = self.ref
        sec = self.section
        slots = np.arange(rows.size, dtype=np.int64) if timeline else np.full(rows.size, -1)
        tl = np.zeros((rows.size if timeline else 1, n + 1 if timeline else 1, 6), dtype=np.int64)
        log_t, log_u, log_n = log if log is not None else self._no_log
        self._stuck[rows] = 0
        m = self.learner
        advance_rows(
            rows, slots, n, self._p, r._world, bool(self.world.failure_ends_episode),
            sec.selection == "competitive", r._competition, float(sec.dt),
            int(sec.max_attempt_steps), self._sysa, r.system.beta, r.system.theta,
            r.system.kind, r.system.noise_scale, self._need, r.system.idx, r.system.signals,
            self.lrng, m["values"], m["traces"], m["active"], m["ivars"], m["fvars"],
            r.world_rng, r.noise_rng, r.u, r.out, r.timers, r.counters, r.creward, self._stim,
            self._xi, tl, log_every, log_t, log_u, log_n, self._stuck)
        bad = rows[self._stuck[rows] > 0]
        if bad.size:
            t = int(bad[0])
            raise RuntimeError(f"trial {self.trial_ids[t]}: an attempt reached neither CoS nor "
                               f"CoD in {sec.max_attempt_steps} steps (transition "
                               f"{self._stuck[t]})")
        return tl

    def _run_logged(self, t: int, done: int, n: int) -> None:
        """A logged trial: in batch outside the node-log windows, one by one inside them."""
        r, rows = self.ref, np.array([t], dtype=np.int64)
        k = 0
        while k < n:
            if r._logging_nodes(t, done + k + 1):
                r._log_n[0] = 0
                every = self.section.log.decimation
                tl = self._run(rows, 1, True, every, (r._log_t, r._log_u, r._log_n))
                self._record(t, tl[0])
                k += 1
                continue
            m = 1
            while k + m < n and not r._logging_nodes(t, done + k + m + 1):
                m += 1
            r._log_n[0] = 0
            self._record(t, self._run(rows, m, True)[0])
            k += m

    def _record(self, t: int, tl: np.ndarray) -> None:
        """The reference's ``_record`` for the rows of one kernel call."""
        r = self.ref
        trial = int(self.trial_ids[t])
        for row in tl[1: tl[0, 0] + 1]:
            if self.section.log.timeline:
                r._timeline.append((trial, *(int(x) for x in row)))
        k = int(r._log_n[0])
        if k:
            r._samples.append((trial, r._log_t[:k].copy(), r._log_u[:k].copy()))

    def drain_field_log(self):
        return self.ref.drain_field_log()

    # ---- metrics ---------------------------------------------------------------------
    def value_tables(self) -> np.ndarray:
        S = self.n_behaviours + 1
        return self.learner["values"].reshape(self.n_trials, S, self.K).copy()

    def snapshot(self) -> Checkpoint:
        r = self.ref
        values = self.value_tables()
        corr, margins = policy_metrics(values, self.n_behaviours, r._dec, r._corr)
        ticks = np.array([r._time(k) for k in r.counters[:, C.C_TICKS]], dtype=np.int64)
        return Checkpoint(
            transition=self.transitions_done, policy_correctness=corr, margins=margins,
            cumulative_reward=r.creward.copy(),
            epsilon=self.learner["fvars"][:, rules.FV_EPS].copy(),
            episodes=r.counters[:, C.C_EPISODES].copy(), time_steps=ticks, values=values)

    def summary(self):
        return self.ref.summary()

    # ---- persistence: the reference's keys, so either runner resumes the other's state
    def state_dict(self) -> dict[str, np.ndarray]:
        r = self.ref
        d = {k: getattr(r, k).copy() for k in r._ARRAYS}
        d.update({f"learner.{k}": v.copy() for k, v in self.learner.items()})
        d["learner.rng"] = self.lrng.copy()
        d["trial_ids"] = self.trial_ids.copy()
        d["root_seed"] = np.asarray(self.root_seed, dtype=np.int64)
        return d

    def load_state_dict(self, d: dict[str, np.ndarray]) -> None:
        self.ref.load_state_dict(d)  # checks owner and shapes of the node arrays
        for k, arr in self.learner.items():
            src = np.asarray(d[f"learner.{k}"], dtype=arr.dtype)
            if src.shape != arr.shape:
                raise ValueError(f"state_dict['learner.{k}'] has shape {src.shape}, "
                                 f"expected {arr.shape}")
            arr[...] = src
        self.lrng[...] = np.asarray(d["learner.rng"], dtype=np.uint64)



def make_batched_runner(spec, world: WorldModel, params: LearnerParams,
                        trial_ids: np.ndarray) -> BatchedNeuralRunner:
    """The Runner for ``agent: neural`` on the abstract world (called by ``dftseq.build``)."""
    return BatchedNeuralRunner(world, params, spec.run.seed, trial_ids, spec.neural,
                               total_transitions=spec.run.transitions)


def _refresh_caches() -> None:
    """Flush the compiled caches if an inlined or called source changed (``_jitcache``)."""
    import sys

    from dftseq.behavior import organiser
    from dftseq.dft import fastnodes, sigmoid
    from dftseq.learn import _jitcache, params, rng
    from dftseq.worlds.abstract import model

    _jitcache.refresh_if_sources_changed(
        [sys.modules[__name__]],
        sources=[rng, rules, params, dynamics, model, cx, organiser, fastnodes, sigmoid])


_refresh_caches()
