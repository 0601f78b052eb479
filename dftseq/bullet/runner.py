"""Learning in physics: the Runner protocol over youBot worlds (docs/architecture.md).

Per transition and trial: the learner (:class:`dftseq.learn.agent.Learner`, the single
implementation of the update rules) chooses behaviour b in stable state s; the physics world runs
EB b until its CoS or CoD; the world's task (:class:`~dftseq.bullet.task.Task`) gives the reward
and says when to reset. The hidden sequence progress gives the shaping reward (as in the
abstract world). When open gripper leaves the target inside the container the episode ends and
the scene is reset; the final reward is given if that deposit completed the rewarding sequence
(``bullet.reward_requires_sequence``, default) - a deposit reached through detours over EBs
whose CoS already held (e.g. approach target while the target is in the gripper) ends the
episode unrewarded. After a failure ``bullet.reset`` says what is put back: the scene (default,
the paper's), only the robot, or nothing (:mod:`dftseq.bullet.resets`).

Random streams of global trial i (root seed r), as for the neural agent: learner
``SeedSequence(r, spawn_key=(i,))``, world layout and search direction ``(i, 1)``, node noise
``(i, 2)``. ``state_dict`` holds the learners and counters; physics is not serialised, so a
resumed trial restarts from a reset scene in the failure state (not bit-identical to an
uninterrupted run), its clock going on from the checkpoint's tick.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dftseq.behavior.fieldlog import TIMELINE_COLUMNS, FieldLog
from dftseq.bullet import resets
from dftseq.bullet.attempt import outcome_of
from dftseq.bullet.world import BulletWorld, TickObserver
from dftseq.errors import UserError
from dftseq.learn import trials
from dftseq.learn.agent import Learner
from dftseq.learn.metrics import Checkpoint, TrialSummary
from dftseq.learn.params import params_of
from dftseq.spec.arrays import names
from dftseq.spec.model import TaskSpec

(C_STATE, C_PROGRESS, C_TRANSITIONS, C_TICKS, C_EPISODES, C_DISC_TR, C_DISC_T, C_LEARN_TR,
 C_LEARN_T) = range(9)  # C_LEARN_*: exact transition / tick from which the policy is correct
N_COUNTERS = 9


def trial_seeds(root: int, trial: int) -> tuple[np.random.SeedSequence, ...]:
    """Learner, world and noise seed sequences of global trial ``trial``."""
    return tuple(np.random.SeedSequence(root, spawn_key=k) for k in ((trial,), (trial, 1),
                                                                      (trial, 2)))


class BulletRunner:
    """Independent learning trials in the pybullet youBot world (one physics client each)."""

    def __init__(self, spec: TaskSpec, trial_ids: np.ndarray,
                 init_values: np.ndarray | None = None) -> None:
        self.spec = spec
        self.trial_ids = np.asarray(trial_ids, dtype=np.int64)
        self.n_trials = int(self.trial_ids.size)
        self.root_seed = int(spec.run.seed)
        self.params = params_of(spec)
        self.n_behaviours = len(spec.behaviours)
        decision_states = names(spec)["decision_states"]
        self._dec = np.array([spec.states.index(s) for s in decision_states])
        self._corr = np.array([spec.behaviours.index(b) for b in spec.sequence])
        self.learners: list[Learner] = []
        self.worlds: list[BulletWorld] = []
        for t in self.trial_ids:
            ls, ws, ns = trial_seeds(self.root_seed, int(t))
            self.learners.append(Learner(self.params, self.n_behaviours, ls, self._corr))
            self.worlds.append(BulletWorld(spec, ws, ns))
        self.counters = np.zeros((self.n_trials, N_COUNTERS), dtype=np.int64)
        self.counters[:, C_STATE] = self.n_behaviours
        self.counters[:, C_DISC_TR] = -1
        self.counters[:, C_DISC_T] = -1
        self.counters[:, C_LEARN_TR] = -1
        self.counters[:, C_LEARN_T] = -1
        self.creward = np.zeros(self.n_trials)
        self._timeline: list[tuple[int, ...]] = []
        self._events: list[tuple] = []
        self.log_events = bool(spec.log.events)
        self._log = spec.neural.log  # which trials/transitions log node activations
        self._log_trials = {int(i) for i in self._log.trials}
        self._samples: list[tuple[int, int, np.ndarray]] = []
        if init_values is None and spec.bullet.init_values:
            init_values = load_values(spec.bullet.init_values)
        if init_values is not None:
            self.set_values(init_values)
        for t in range(self.n_trials):  # given values may be correct from the start
            self._track(t)

    # ---- protocol --------------------------------------------------------------------
    @property
    def transitions_done(self) -> int:
        return int(self.counters[0, C_TRANSITIONS]) if self.n_trials else 0

    def advance(self, n: int) -> None:
        """Run every trial ``n`` more behavioural transitions."""
        if n < 0:
            raise ValueError("n must be >= 0")
        for t in range(self.n_trials):
            for _ in range(n):
                self._transition(t)

    def _transition(self, t: int) -> None:
        c, world, learner = self.counters[t], self.worlds[t], self.learners[t]
        s = int(c[C_STATE])
        b = learner.select(s)
        start = world.ticks
        sampler = self._sampler(t, int(c[C_TRANSITIONS]) + 1)
        if sampler is not None:
            world.observers.append(sampler)
        try:
            a = world.attempt(b)
        finally:
            if sampler is not None:
                world.observers.remove(sampler)
        s2, prog, r, terminal = world.task.outcome(b, a, int(c[C_PROGRESS]))
        learner.observe(s, b, s2, r, terminal, world.task.truncated(a))
        c[C_TRANSITIONS] += 1
        c[C_TICKS] = world.ticks
        self.creward[t] += r
        if terminal:
            c[C_EPISODES] += 1
            if c[C_DISC_TR] < 0:
                c[C_DISC_TR] = c[C_TRANSITIONS]
                c[C_DISC_T] = world.ticks
        self._track(t)
        resets.put_back(world, world.task.reset_after(a, terminal))
        c[C_STATE] = self.n_behaviours if terminal else s2
        c[C_PROGRESS] = prog
        self._timeline.append((int(self.trial_ids[t]), int(c[C_TRANSITIONS]), s, b, start,
                               world.ticks, outcome_of(a)))
        if self.log_events:
            self._events.append((int(self.trial_ids[t]), int(c[C_TRANSITIONS]), world.ticks, s,
                                 b, s2, outcome_of(a), r))

    def _track(self, t: int) -> None:
        """The exact learned transition after trial ``t``'s latest update."""
        c = self.counters[t]
        if not self.learners[t].fully_correct(self._dec, self._corr):
            c[C_LEARN_TR] = c[C_LEARN_T] = -1
        elif c[C_LEARN_TR] < 0:
            c[C_LEARN_TR], c[C_LEARN_T] = c[C_TRANSITIONS], c[C_TICKS]

    def _sampler(self, t: int, transition: int) -> TickObserver | None:
        """An observer logging node activations, if this trial and transition are logged."""
        trial = int(self.trial_ids[t])
        w, total = self._log.window, self.spec.run.transitions
        if trial not in self._log_trials or not (transition <= w or transition > total - w):
            return None
        every = self._log.decimation

        def sample(world: BulletWorld) -> None:
            if world.ticks % every == 0:
                self._samples.append((trial, world.ticks, world.arch.node_activations()))
        return sample

    def value_tables(self) -> np.ndarray:
        return trials.value_tables(self.learners)

    def snapshot(self) -> Checkpoint:
        return trials.checkpoint(self.learners, self.transitions_done, self._dec, self._corr,
                                 self.creward, self.counters[:, C_EPISODES],
                                 self.counters[:, C_TICKS])

    def summary(self) -> TrialSummary:
        return TrialSummary(discovery_transition=self.counters[:, C_DISC_TR].copy(),
                            discovery_time_step=self.counters[:, C_DISC_T].copy(),
                            learned_transition=self.counters[:, C_LEARN_TR].copy(),
                            learned_time_step=self.counters[:, C_LEARN_T].copy())

    def state_dict(self) -> dict[str, np.ndarray]:
        d: dict[str, np.ndarray] = {"trial_ids": self.trial_ids.copy(),
                                    "root_seed": np.asarray(self.root_seed, dtype=np.int64),
                                    "counters": self.counters.copy(),
                                    "creward": self.creward.copy()}
        d.update(trials.learner_states(self.learners))
        return d

    def load_state_dict(self, d: dict[str, np.ndarray]) -> None:
        trials.check_owner(d, self.trial_ids, self.root_seed)
        self.counters[...] = d["counters"]
        self.creward[...] = d["creward"]
        trials.load_learner_states(self.learners, d)
        for t, world in enumerate(self.worlds):
            world.reset()
            # the world's clock goes on from the checkpoint: time steps, event times and the
            # field log's tick stamps count simulated time since the trial began
            world.ticks = int(self.counters[t, C_TICKS])
        self.counters[:, C_STATE] = self.n_behaviours  # physics restarts from a reset scene
        self.counters[:, C_PROGRESS] = 0

    # ---- extras ----------------------------------------------------------------------
    def set_values(self, values: np.ndarray) -> None:
        """Start every learner from ``values`` (S, K) or (T, S, K), e.g. from an abstract run."""
        v = np.asarray(values, dtype=np.float64)
        shape = (self.n_behaviours + 1, self.learners[0].n_columns)
        if v.shape[-2:] != shape:
            raise UserError(f"initial values have shape {v.shape}, this task needs {shape}",
                            hint="use values of a run with the same behaviours and learner kind")
        for t, lr in enumerate(self.learners):
            d = lr.state_dict()
            d["values"] = (v[t % v.shape[0]] if v.ndim == 3 else v).ravel().copy()
            lr.load_state_dict(d)

    def drain_events(self) -> dict[str, np.ndarray] | None:
        """Transition events since the last call (``log.events: true``), else None."""
        if not self._events:
            return None
        rows, self._events = self._events, []
        cols = ("trial", "transition", "time_step", "state", "behaviour", "next_state",
                "outcome", "reward")
        return {k: np.array([r[i] for r in rows]) for i, k in enumerate(cols)}

    def drain_field_log(self) -> FieldLog | None:
        """EB timeline and node activations since the last call (``neural.log``: trials, the
        first and last ``window`` transitions, ``decimation``)."""
        if not self._timeline and not self._samples:
            return None
        rows, self._timeline = self._timeline, []
        samples, self._samples = self._samples, []
        arr = np.array(rows, dtype=np.int64).reshape(-1, len(TIMELINE_COLUMNS))
        node_names = self.worlds[0].arch.node_names
        u = np.array([x[2] for x in samples]).reshape(len(samples), len(node_names))
        return FieldLog(
            time=np.array([x[1] for x in samples], dtype=np.int64),
            trial=np.array([x[0] for x in samples], dtype=np.int64),
            nodes={n: u[:, i] for i, n in enumerate(node_names)},
            timeline={k: arr[:, i] for i, k in enumerate(TIMELINE_COLUMNS)},
            behaviours=tuple(self.spec.behaviours), states=tuple(self.spec.states),
            decimation=self._log.decimation)

    def close(self) -> None:
        for w in self.worlds:
            w.close()


def load_values(path: str | Path) -> np.ndarray:
    """Value tables from a ``.npy`` file or the last checkpoint of a run directory."""
    p = Path(path)
    if p.suffix == ".npy":
        if not p.is_file():
            raise UserError(f"no values file {p}")
        return np.load(p)
    from dftseq.record.reader import read_run

    values = read_run(p).final_values()
    if values is None:
        raise UserError(f"run {p} has no value tables", hint="train with log.values: true")
    return np.asarray(values)


def trial_values(values: np.ndarray, trial: int, source: str | Path) -> np.ndarray:
    """One trial's value table of a run's ``(trials, S, B)`` values (a ``(S, B)`` table is
    a single trial's); UserError naming ``--trial`` when the run has no such trial."""
    n = values.shape[0] if values.ndim == 3 else 1
    if not 0 <= trial < n:
        raise UserError(f"--trial {trial}: {source} has {n} trial{'s' if n > 1 else ''}",
                        hint="give --trial 0" if n == 1 else f"give a trial from 0 to {n - 1}")
    return values[trial] if values.ndim == 3 else values


def make_bullet_runner(spec: TaskSpec, trial_ids: np.ndarray,
                       init_values: np.ndarray | None = None) -> BulletRunner:
    """The Runner for ``world: bullet`` (called by :func:`dftseq.build.make_runner`)."""
    return BulletRunner(spec, trial_ids, init_values)
