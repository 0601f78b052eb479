"""The neural agent batched: every trial of a block in one compiled call, trials in parallel.

:class:`BatchedNeuralRunner` runs exactly the dynamics of the per-trial reference
:class:`~dftseq.behavior.neural_agent.NeuralRunner` (which stays as the readable oracle the
tests compare against), but a whole ``advance(n)`` is one numba call: per trial the choice
(:func:`dftseq.learn.rules.select` or :func:`~dftseq.behavior.organiser.compete`), the
world's attempt (:func:`dftseq.worlds.abstract.dynamics.attempt`), the node dynamics until
the CoS or CoD and the learner's update (:func:`dftseq.learn.rules.observe`), with no Python
per transition or time step.

Trials without logs run in :func:`dftseq.behavior.lockstep.advance_lockstep` (one share of
trials per thread, stepping together). Trials whose activity is logged run
:func:`advance_rows` (a loop over trials, per trial the reference's node kernel
:func:`dftseq.behavior.compiled.attempt` with preallocated scratch), one transition at a
time while their node activity is logged, so their logs too are the reference's. Same
seeds, same streams, per trial the same operations: the data are bit-identical to the
reference's (tested).
"""

from __future__ import annotations

from collections.abc import Sequence

import numba
import numpy as np

from dftseq.behavior import compiled as cx
from dftseq.behavior import neural_agent as na
from dftseq.behavior.lockstep import advance_lockstep, advance_lockstep_serial
from dftseq.behavior.transition import choose_and_attempt, conclude
from dftseq.learn import rules
from dftseq.learn.metrics import Checkpoint, policy_metrics
from dftseq.learn.params import LearnerParams
from dftseq.spec.neural_section import NeuralSection
from dftseq.worlds.abstract import dynamics
from dftseq.worlds.abstract.model import WorldModel

C = na  # counter column names (C_STATE, ...) live beside the reference
LEARNER_KEYS = ("values", "traces", "active", "ivars", "fvars")


@numba.njit(cache=True)
def _advance_trial(n_steps, p, world, fail_ends, competitive, cp, dt, max_steps, sysa, kind,
                   idx, signals, lrng, values, traces, active, ivars, fvars, wrng, nrng, lanes,
                   u, out, timers, c, creward, t, buf, tl, j, log_every, log_t, log_u, log_n):
    """Trial row ``t``: ``n_steps`` transitions as ``NeuralRunner._transition``; timeline rows
    go to slot ``j`` of ``tl`` (none if ``j < 0``). Returns 0, or the 1-based transition at
    which an attempt reached neither CoS nor CoD."""
    B = world[0].shape[1]
    K = values.shape[0] // (B + 1)
    row = np.zeros(B)
    for _ in range(n_steps):
        s, b, s2, prog, r, dur, outcome, terminal = choose_and_attempt(
            p, world, competitive, cp, dt, values, fvars, lrng, wrng, nrng, c, row)
        cos_at = int(np.ceil(dur / dt)) if outcome == dynamics.SUCCESS else -1
        event, start, end = cx.attempt(
            u, out, sysa, kind, idx, signals, timers, lanes, buf, c[na.C_PREV], b, cos_at,
            outcome == dynamics.PRECONDITION, max_steps, c[na.C_TICKS], log_every, log_t,
            log_u, log_n)
        if event == cx.EV_STUCK:
            return c[na.C_TRANSITIONS] + 1
        transition, outcome = conclude(
            p, fail_ends, dt, B, K, values, traces, active, ivars, fvars, c, creward, t, s, b,
            s2, prog, r, terminal, outcome, event, end, world[7], world[8],
            world[9])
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


# Not ``parallel``: its rows are the logged trial and the few trials below
# ``lockstep_min_trials``, and every run advances its trials in one-thread worker processes
# (run.parallel); a parfor here cost 13 s of the first run's compile and gained nothing.
@numba.njit(cache=True)
def advance_rows(rows, slots, n_steps, p, world, fail_ends, competitive, cp, dt, max_steps, sysa,
                 kind, idx, signals, lrng, values, traces, active, ivars, fvars, wrng, nrng,
                 lanes, u, out, timers, counters, creward, stim, z, acc, tl, log_every, log_t,
                 log_u, log_n, stuck):
    """Advance trial rows ``rows`` by ``n_steps`` transitions each.

    ``slots[i]`` is row ``rows[i]``'s timeline slot in ``tl`` (-1: none); node activity is
    logged (``log_every > 0``) only for a single row. ``stuck[row]`` gets the transition at
    which an attempt reached neither CoS nor CoD (0 if none).
    """
    layout, h, rate, beta, theta, noise_scale, n_noisy = sysa  # parfors take flat arguments
    seg, data = layout
    for i in range(rows.shape[0]):
        t = rows[i]
        system = ((seg, data), h, rate, beta, theta, noise_scale, n_noisy)
        stuck[t] = _advance_trial(
            n_steps, p, world, fail_ends, competitive, cp, dt, max_steps, system, kind, idx,
            signals, lrng[t], values[t], traces[t], active[t], ivars[t], fvars[t], wrng[t],
            nrng[t], lanes[t], u[t], out[t], timers[t], counters[t], creward, t,
            (stim[t], z[t], acc[t]), tl, slots[i], log_every, log_t, log_u, log_n)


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
        self._sysa = r.system.arrays()
        self._kworld = (*r._world, r._dec, r._corr, r._phi)  # the kernels' world (transition.py)
        n, N = self.n_trials, len(self.node_names)
        self._stim, self._acc = np.zeros((n, N)), np.zeros((n, N))
        self._z = np.zeros((n, r.system.n_normals))
        self._stuck = np.zeros(n, dtype=np.int64)
        self._logged = np.array([t for t in range(n) if int(self.trial_ids[t]) in r._log_trials],
                                dtype=np.int64)
        self._plain = np.setdiff1d(np.arange(n, dtype=np.int64), self._logged)
        self._no_log = (np.zeros(0, dtype=np.int64), np.zeros((0, N)), np.zeros(1, np.int64))

    # Trials per thread below which the per-trial kernel is faster than the lock-step one
    # (measured on one core, pick_place_neural: 2 / 4 / 8 / 16 trials in lock-step 7.5k /
    # 19k / 24k / 31k transitions per CPU second, per trial 23-24k); both give the same bits.
    lockstep_min_trials = 8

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
            self._run_lockstep(self._plain, n)
        for t in self._logged:
            self._run_logged(int(t), done, n)

    def _run_lockstep(self, rows: np.ndarray, n: int) -> None:
        """Rows without logs: :func:`dftseq.behavior.lockstep.advance_lockstep`, or the
        per-trial kernel when the threads' shares are too small to fill a vector."""
        r, sec, m = self.ref, self.section, self.learner
        (seg, data), h, rate, beta, theta, noise_scale, n_noisy = self._sysa
        shares = min(numba.get_num_threads(), rows.size)
        if rows.size < self.lockstep_min_trials * shares:
            self._run(rows, n)
            return
        self._stuck[rows] = 0
        kernel = advance_lockstep if shares > 1 else advance_lockstep_serial  # a worker: 1
        kernel(
            shares, rows, n, self._p, self._kworld, bool(self.world.failure_ends_episode),
            sec.selection == "competitive", r._competition, float(sec.dt),
            int(sec.max_attempt_steps), seg, data, h, rate, beta, theta, noise_scale, n_noisy,
            r.system.kind, r.system.idx, r.system.signals, self.lrng, m["values"], m["traces"],
            m["active"], m["ivars"], m["fvars"], r.world_rng, r.noise_rng, r.noise_lanes, r.u,
            r.out, r.timers, r.counters, r.creward, r.system.n_normals, self._stuck)
        self._raise_if_stuck(rows)

    def _raise_if_stuck(self, rows: np.ndarray) -> None:
        bad = rows[self._stuck[rows] > 0]
        if bad.size:
            t = int(bad[0])
            raise RuntimeError(f"trial {self.trial_ids[t]}: an attempt reached neither CoS nor "
                               f"CoD in {self.section.max_attempt_steps} steps (transition "
                               f"{self._stuck[t]})")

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
            rows, slots, n, self._p, self._kworld, bool(self.world.failure_ends_episode),
            sec.selection == "competitive", r._competition, float(sec.dt),
            int(sec.max_attempt_steps), self._sysa, r.system.kind, r.system.idx,
            r.system.signals, self.lrng, m["values"], m["traces"], m["active"], m["ivars"],
            m["fvars"], r.world_rng, r.noise_rng, r.noise_lanes, r.u, r.out, r.timers,
            r.counters, r.creward, self._stim, self._z, self._acc, tl, log_every, log_t, log_u,
            log_n, self._stuck)
        self._raise_if_stuck(rows)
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

    from dftseq.behavior import lockstep, organiser, transition
    from dftseq.dft import blocknodes, fastmath, fastnodes, noise, sigmoid
    from dftseq.learn import _jitcache, index, params, rng, tracking
    from dftseq.worlds.abstract import model

    _jitcache.refresh_if_sources_changed(
        [sys.modules[__name__], cx, lockstep, blocknodes, transition],
        sources=[index, rng, rules, params, tracking, dynamics, model, cx, organiser, fastnodes,
                 fastmath, noise, sigmoid])


_refresh_caches()
