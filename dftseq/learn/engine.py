"""Running many trials: :class:`TrialBatch` (the Runner protocol) and :func:`run_trials`.

Trial ``i`` (a global index) draws from xoshiro256** seeded by
``SeedSequence(root_seed, spawn_key=(i,))``; nothing else is random, so results are
bit-for-bit identical for any batching of the trial ids and across save/restore.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np

from dftseq.learn import batch as kernel
from dftseq.learn import rules, tracking
from dftseq.learn.metrics import (
    Checkpoint,
    TrialSummary,
    convergence_transition,
    policy_metrics,
)
from dftseq.learn.params import LearnerParams
from dftseq.learn.rng import seed_states
from dftseq.learn.trials import check_owner
from dftseq.worlds.abstract.dynamics import world_arrays
from dftseq.worlds.abstract.model import WorldModel

_STATE_KEYS = ("rng", "values", "traces", "active", "ivars", "fvars", "wvars", "creward",
               "trk", "trkf")
_LOG_CHUNK = 4096  # transitions per kernel call while the event log is on


@dataclass(frozen=True)
class Results:
    """Checkpoint curves of a set of trials (leading axis = trials, then checkpoints)."""

    trial_ids: np.ndarray  # (T,)
    transitions: np.ndarray  # (C,) transition count at each checkpoint
    policy_correctness: np.ndarray  # (T, C)
    margins: np.ndarray  # (T, C, D)
    cumulative_reward: np.ndarray  # (T, C)
    epsilon: np.ndarray  # (T, C)
    episodes: np.ndarray  # (T, C)
    time_steps: np.ndarray  # (T, C)
    values: np.ndarray  # (T, C, S, K)
    discovery_transition: np.ndarray  # (T,) −1 = never
    discovery_time_step: np.ndarray  # (T,)
    learned_transition: np.ndarray | None = None  # (T,) exact: correct from here (−1 = not)
    learned_time_step: np.ndarray | None = None  # (T,)

    @property
    def convergence_transition(self) -> np.ndarray:
        """(T,) first checkpoint after which the greedy policy stays correct (−1 = not)."""
        return convergence_transition(self.policy_correctness, self.transitions)

    def as_dict(self) -> dict[str, np.ndarray]:
        """Every field plus ``convergence_transition``, as plain arrays."""
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["convergence_transition"] = self.convergence_transition
        return d


class TrialBatch:
    """A batch of independent trials of one learner on one abstract world.

    Implements the Runner protocol of docs/architecture.md.
    """

    def __init__(
        self, world: WorldModel, params: LearnerParams, root_seed: int,
        trial_ids: Sequence[int] | np.ndarray, log_events: bool = False,
    ) -> None:
        self.world = world
        self.params = params
        self.root_seed = int(root_seed)
        self.trial_ids = np.asarray(trial_ids, dtype=np.int64).copy()
        if self.trial_ids.ndim != 1 or self.trial_ids.size == 0:
            raise ValueError("trial_ids must be a non-empty 1-D sequence")
        self.n_trials = int(self.trial_ids.size)
        self.n_behaviours = world.n_behaviours
        self.n_states = world.n_states
        self.n_columns = rules.value_columns(params.kind, world.n_behaviours)
        self._p = rules.params_vector(params)
        self._world = world_arrays(world)
        self._fail_ends = bool(world.failure_ends_episode)
        self._dec = np.ascontiguousarray(world.decision_states, dtype=np.int64)
        self._corr = np.ascontiguousarray(world.correct_choice, dtype=np.int64)
        self._dix = tracking.decision_index(world.n_states, self._dec)
        self._phi = rules.potential_of(params, world.sequence, world.n_behaviours)
        self._init_state()
        self.log_events = log_events
        self._events: list[dict[str, np.ndarray]] = []

    def _init_state(self) -> None:
        """Fresh trials: every learner memory as ``rules.new_memory``, every world in F."""
        n = self.n_trials
        mem = rules.new_memory(self.params, self.n_behaviours)
        self.rng = seed_states(self.root_seed, self.trial_ids)
        self.values = np.tile(mem["values"], (n, 1))
        self.traces = np.tile(mem["traces"], (n, 1))
        self.active = np.tile(mem["active"], (n, 1))
        self.ivars = np.tile(mem["ivars"], (n, 1))
        self.fvars = np.tile(mem["fvars"], (n, 1))
        self.wvars = np.zeros((n, kernel.N_WVARS), dtype=np.int64)
        self.wvars[:, kernel.W_STATE] = self.world.failure_state
        self.wvars[:, kernel.W_DISC_TRANSITION] = -1
        self.wvars[:, kernel.W_DISC_TIME] = -1
        self.creward = np.zeros(n, dtype=np.float64)
        self.trk, self.trkf = tracking.new_trackers(
            self.values, self.fvars, self.n_columns, self.n_behaviours, self._dec, self._corr,
            self.params)

    @property
    def transitions_done(self) -> int:
        """Behavioural transitions done per trial (all trials advance in lock step)."""
        return int(self.wvars[0, kernel.W_TRANSITIONS])

    # ---- running ---------------------------------------------------------------------
    def _run(self, n: int, every: int, first: int, rec: tuple, log: tuple) -> None:
        """One call of the compiled kernel (``rec``/``log``: output arrays, see ``batch``):
        the parallel one when numba has threads to give, else the serial one (a worker)."""
        run = kernel.advance_batch if numba.get_num_threads() > 1 else kernel.advance_batch_serial
        run(
            self._p, *self._world, self._fail_ends, self._dec, self._corr, self._dix, self.trk,
            self.trkf, self._phi,
            self.rng, self.values, self.traces, self.active, self.ivars, self.fvars,
            self.wvars, self.creward, n, every, first, *rec, *log,
        )

    def _empty_rec(self, c: int) -> tuple:
        """Zeroed checkpoint arrays for ``c`` checkpoints (the kernel's ``rec_*``)."""
        n, d = self.n_trials, self._dec.size
        return (
            np.zeros((n, c)), np.zeros((n, c, d)), np.zeros((n, c)), np.zeros((n, c)),
            np.zeros((n, c), dtype=np.int64), np.zeros((n, c), dtype=np.int64),
            np.zeros((n, c, self.n_states * self.n_columns)),
        )

    def _empty_log(self, capacity: int) -> tuple:
        """Zeroed event-log arrays for ``capacity`` transitions (the kernel's ``log_*``)."""
        n = self.n_trials
        return (np.zeros((n, capacity, 6), dtype=np.int64), np.zeros((n, capacity)),
                np.zeros(n, dtype=np.int64))

    def advance(self, n: int) -> None:
        """Run every trial ``n`` more behavioural transitions."""
        self.advance_recording(n, 0)

    def advance_recording(self, n: int, every: int) -> Results:
        """Advance by ``n`` transitions, recording metrics every ``every`` (0 = never).

        Returns the checkpoints recorded during this call (transitions ``every``,
        ``2·every``, … after the current count).
        """
        if n < 0 or every < 0:
            raise ValueError("n and every must be >= 0")
        start = self.transitions_done
        c = n // every if every > 0 else 0
        rec = self._empty_rec(c)
        done = 0
        while done < n:  # without the event log: one call; with it: chunks of bounded size
            m = n - done if not self.log_events else min(_LOG_CHUNK, n - done)
            first = every - done % every if every > 0 else 0
            c0 = done // every if every > 0 else 0
            cm = (done + m) // every - c0 if every > 0 else 0
            part = rec if m == n else self._empty_rec(cm)
            log = self._empty_log(m if self.log_events else 0)
            self._run(m, every, first, part, log)
            if part is not rec:
                for full, piece in zip(rec, part, strict=True):
                    full[:, c0 : c0 + cm] = piece
            if self.log_events:
                self._drain(log)
            done += m
        return self._results(rec, start + every * np.arange(1, c + 1, dtype=np.int64))

    def _drain(self, log: tuple) -> None:
        """Move the events of a filled log into ``self._events`` (flat columns)."""
        ints, rewards, counts = log
        mask = np.arange(ints.shape[1])[None, :] < counts[:, None]
        trial = np.broadcast_to(self.trial_ids[:, None], mask.shape)[mask]
        position = np.broadcast_to(np.arange(self.n_trials)[:, None], mask.shape)[mask]
        ev = {"trial": trial, "_position": position}
        for j, name in enumerate(kernel.LOG_FIELDS):
            ev[name] = ints[:, :, j][mask]
        ev["reward"] = rewards[mask]
        self._events.append(ev)

    def events(self) -> dict[str, np.ndarray]:
        """Events logged since the last call (columns: trial, transition, time_step,
        state, behaviour, next_state, outcome, reward).

        Ordered by transition, then by the trial's position in the batch: since all trials
        advance in lock step, concatenating the results of successive calls gives the same
        table however the run was split into ``advance`` calls.
        """
        names = ("trial", *kernel.LOG_FIELDS, "reward")
        if not self._events:
            out = {k: np.zeros(0, dtype=np.int64) for k in names}
            out["reward"] = np.zeros(0)
            return out
        evs, self._events = self._events, []
        cat = {k: np.concatenate([e[k] for e in evs]) for k in (*names, "_position")}
        order = np.lexsort((cat.pop("_position"), cat["transition"]))
        return {k: v[order] for k, v in cat.items()}

    def _results(self, rec: tuple, transitions: np.ndarray) -> Results:
        corr, margin, reward, eps, episodes, time, values = rec
        n, c = corr.shape
        s = self.summary()
        return Results(
            trial_ids=self.trial_ids.copy(), transitions=transitions,
            policy_correctness=corr, margins=margin, cumulative_reward=reward, epsilon=eps,
            episodes=episodes, time_steps=time,
            values=values.reshape(n, c, self.n_states, self.n_columns),
            discovery_transition=s.discovery_transition,
            discovery_time_step=s.discovery_time_step,
            learned_transition=s.learned_transition, learned_time_step=s.learned_time_step,
        )

    # ---- metrics ---------------------------------------------------------------------
    def value_tables(self) -> np.ndarray:
        """Copy of the current tables (T, S, K)."""
        return self.values.reshape(self.n_trials, self.n_states, self.n_columns).copy()

    def snapshot(self) -> Checkpoint:
        """Metrics of every trial now (policy correctness against the unique maximum)."""
        values = self.value_tables()
        correctness, margins = policy_metrics(values, self.n_behaviours, self._dec, self._corr)
        return Checkpoint(
            transition=self.transitions_done,
            policy_correctness=correctness,
            margins=margins,
            cumulative_reward=self.creward.copy(),
            epsilon=self.fvars[:, rules.FV_EPS].copy(),
            episodes=self.wvars[:, kernel.W_EPISODES].copy(),
            time_steps=self.wvars[:, kernel.W_TIME].copy(),
            values=values,
        )

    def summary(self) -> TrialSummary:
        """Discovery of the whole sequence and the exact learned time so far (−1 = not)."""
        return TrialSummary(
            discovery_transition=self.wvars[:, kernel.W_DISC_TRANSITION].copy(),
            discovery_time_step=self.wvars[:, kernel.W_DISC_TIME].copy(),
            learned_transition=self.trk[:, tracking.TK_LEARNED_TR].copy(),
            learned_time_step=self.trk[:, tracking.TK_LEARNED_T].copy(),
        )

    # ---- persistence -----------------------------------------------------------------
    def state_dict(self) -> dict[str, np.ndarray]:
        """Everything needed to resume exactly (copies): rng, tables, traces with their
        active lists, ε and the pending transition, world state and counters."""
        d = {k: getattr(self, k).copy() for k in _STATE_KEYS}
        d["trial_ids"] = self.trial_ids.copy()
        d["root_seed"] = np.asarray(self.root_seed, dtype=np.int64)
        return d

    def load_state_dict(self, d: dict[str, np.ndarray]) -> None:
        """Restore a :meth:`state_dict` of the same trial ids and root seed."""
        check_owner(d, self.trial_ids, self.root_seed)
        current = _current_trackers(d, self.trk, self.trkf)
        for k in _STATE_KEYS:
            if k in ("trk", "trkf") and not current:
                continue
            cur = getattr(self, k)
            src = np.asarray(d[k])
            if src.shape != cur.shape:
                raise ValueError(f"state_dict[{k!r}] has shape {src.shape}, expected {cur.shape}")
            cur[...] = src.astype(cur.dtype, copy=False)
        if not current:  # from the tables now: learned since now
            self.trk, self.trkf = tracking.new_trackers(
                self.values, self.fvars, self.n_columns, self.n_behaviours, self._dec,
                self._corr, self.params, self.transitions_done, self.wvars[:, kernel.W_TIME])


def _current_trackers(d: dict[str, np.ndarray], trk: np.ndarray, trkf: np.ndarray) -> bool:
    """Whether a saved state holds trackers of this version's layout (states saved before
    exact tracking, or by an earlier layout of it, have theirs rebuilt from the tables)."""
    if "trk" not in d or "trkf" not in d:
        return False
    saved = np.asarray(d["trk"])
    return (saved.shape == trk.shape and np.asarray(d["trkf"]).shape == trkf.shape
            and bool(np.all(saved[:, tracking.TK_LAYOUT] == tracking.LAYOUT)))


def run_trials(
    world: WorldModel, params: LearnerParams, root_seed: int, trials: int | Sequence[int],
    transitions: int, checkpoint_every: int,
) -> Results:
    """Run ``trials`` (a count, meaning ids 0..n-1, or explicit global ids) for
    ``transitions`` transitions, with metrics every ``checkpoint_every`` transitions
    (plus one at the end if ``transitions`` is not a multiple)."""
    ids = np.arange(trials) if isinstance(trials, int | np.integer) else np.asarray(trials)
    if checkpoint_every <= 0:
        raise ValueError("checkpoint_every must be positive")
    runner = TrialBatch(world, params, root_seed, ids)
    rest = transitions % checkpoint_every
    res = runner.advance_recording(transitions - rest, checkpoint_every)
    if rest == 0:
        return res
    runner.advance(rest)
    snap = runner.snapshot()
    return _append(res, snap, runner.summary())


def _append(res: Results, snap: Checkpoint, summ: TrialSummary) -> Results:
    """``res`` with the checkpoint ``snap`` added at the end (and the latest summary)."""
    def cat(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.concatenate([a, b[:, None]], axis=1)

    return Results(
        trial_ids=res.trial_ids,
        transitions=np.append(res.transitions, snap.transition),
        policy_correctness=cat(res.policy_correctness, snap.policy_correctness),
        margins=cat(res.margins, snap.margins),
        cumulative_reward=cat(res.cumulative_reward, snap.cumulative_reward),
        epsilon=cat(res.epsilon, snap.epsilon),
        episodes=cat(res.episodes, snap.episodes),
        time_steps=cat(res.time_steps, snap.time_steps),
        values=cat(res.values, snap.values),
        discovery_transition=summ.discovery_transition,
        discovery_time_step=summ.discovery_time_step,
        learned_transition=summ.learned_transition, learned_time_step=summ.learned_time_step,
    )
