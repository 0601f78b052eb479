"""The paper's experiments (Sec. IV) as named conditions on the shipped tasks, run with
the batched engine (:func:`dftseq.learn.engine.run_trials`) for speed.

Each condition is a task file plus ``--set`` overrides, so every figure of the report can
be rerun alone with ``dftseq train TASK --set ...`` and the same seed.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dftseq.analysis.names import learner_name
from dftseq.errors import UserError
from dftseq.learn.engine import Results
from dftseq.learn.metrics import first_correct_transition, robustness

FOUR, PICK, HIGH = "four_behaviors.yaml", "pick_place.yaml", "pick_place_high_failure.yaml"
TIES = ("random", "first")


@dataclass(frozen=True)
class Condition:
    """One experimental condition: a shipped task plus overrides, for some trials."""

    name: str
    task: str
    overrides: tuple[str, ...]
    trials: int
    transitions: int
    checkpoint_every: int
    label: str = ""

    def command(self, seed: int) -> str:
        sets = " ".join(f"--set {o}" for o in self.all_overrides(seed))
        return f"dftseq train tasks/{self.task} {sets}"

    def all_overrides(self, seed: int) -> list[str]:
        return [*self.overrides, f"run.trials={self.trials}",
                f"run.transitions={self.transitions}",
                f"run.checkpoint_every={self.checkpoint_every}", f"run.seed={seed}"]


@dataclass
class Outcome:
    """A condition's results plus the derived per-trial measures the claims use."""

    condition: Condition
    results: Results
    names: dict[str, list[str]]
    wall_s: float
    first_solve: np.ndarray = field(init=False)  # (T,) first fully correct checkpoint, −1
    convergence: np.ndarray = field(init=False)  # (T,) stays correct from here, −1

    def __post_init__(self) -> None:
        r = self.results
        self.first_solve = first_correct_transition(r.policy_correctness, r.transitions)
        self.convergence = r.convergence_transition

    @property
    def final_pc(self) -> np.ndarray:
        return self.results.policy_correctness[:, -1]

    @property
    def learned(self) -> np.ndarray:
        """(T,) bool: the greedy policy is fully correct at the end of the run."""
        return self.final_pc >= 1.0

    @property
    def discovered(self) -> np.ndarray:
        return self.results.discovery_transition >= 0

    def at(self, transition: int) -> int:
        """Index of the checkpoint at ``transition`` (the last one at or before it)."""
        idx = np.searchsorted(self.results.transitions, transition, side="right") - 1
        return int(max(idx, 0))

    def auc(self) -> np.ndarray:
        """(T,) mean policy correctness over all checkpoints (area under the curve)."""
        return self.results.policy_correctness.mean(axis=1)

    def min_margin(self, transition: int | None = None) -> np.ndarray:
        """(T,) robustness: smallest margin over decision states at a checkpoint."""
        c = -1 if transition is None else self.at(transition)
        return robustness(self.results.margins[:, c])

    def corruptions(self) -> np.ndarray:
        """(T,) times the greedy policy went from fully correct back to incorrect."""
        ok = self.results.policy_correctness >= 1.0
        return np.sum(ok[:, :-1] & ~ok[:, 1:], axis=1)

    def mean_values(self, transition: int | None = None) -> np.ndarray:
        """Mean value table over trials (S, K) at a checkpoint (default: the last)."""
        c = -1 if transition is None else self.at(transition)
        return self.results.values[:, c].mean(axis=0)


@dataclass(frozen=True)
class Scale:
    """How big the runs are: the full report or ``--quick``."""

    trials: int
    fig3_trials: int
    long_trials: int
    long_transitions: int

    @staticmethod
    def of(quick: bool) -> Scale:
        if quick:
            return Scale(trials=20, fig3_trials=40, long_trials=20, long_transitions=600_000)
        return Scale(trials=100, fig3_trials=100, long_trials=100, long_transitions=2_000_000)


def fig3_conditions(scale: Scale) -> list[Condition]:
    """Sec. IV-A / Fig. 3: shaping x decay {0.999, 0.996} x tie-breaking."""
    out = []
    for ties in TIES:
        for shaping in (True, False):
            for decay in (0.999, 0.996):
                sh = "shaping" if shaping else "no shaping"
                out.append(Condition(
                    name=f"fig3_{'sh' if shaping else 'nosh'}_{decay}_{ties}", task=FOUR,
                    overrides=(f"reward.shaping.enabled={'true' if shaping else 'false'}",
                               f"exploration.decay={decay}", f"learner.ties={ties}"),
                    trials=scale.fig3_trials, transitions=5000, checkpoint_every=50,
                    label=f"{sh}, decay {decay}"))
    return out


ALPHAS = (0.05, 0.2, 0.5)  # besides the paper's 0.1 (Fig. 3 conditions)


def alpha_conditions(scale: Scale) -> list[Condition]:
    """Sec. IV-A: "we have also tested ... different learning rates" (decay 0.999)."""
    out = []
    for ties in TIES:
        for alpha in ALPHAS:
            for shaping in (True, False):
                out.append(Condition(
                    name=f"alpha_{alpha}_{'sh' if shaping else 'nosh'}_{ties}", task=FOUR,
                    overrides=(f"learner.alpha={alpha}",
                               f"reward.shaping.enabled={'true' if shaping else 'false'}",
                               f"learner.ties={ties}"),
                    trials=scale.fig3_trials, transitions=5000, checkpoint_every=50,
                    label=f"α {alpha}, {'shaping' if shaping else 'no shaping'}"))
    return out


def pick_place_conditions(scale: Scale) -> list[Condition]:
    """Sec. IV-B: shaping with and without trace (20,000), no shaping (150,000 and a long
    run for the "70 times longer" estimate), high failure (150,000)."""
    n = scale.trials
    out = []
    for kind in ("tlearn", "sarsa"):
        out.append(Condition(f"pp_{kind}_trace", PICK, (f"learner.kind={kind}",), n, 20_000, 200,
                             f"{learner_name(kind)}, shaping + trace"))
        out.append(Condition(f"pp_{kind}_notrace", PICK, (f"learner.kind={kind}",
                                                          "learner.lambda=0"),
                             n, 20_000, 200, f"{learner_name(kind, 0.0)}, shaping, no trace"))
    for ties in TIES:
        for kind, lam in (("tlearn", "0.95"), ("sarsa", "0.95"), ("tlearn", "0")):
            trace = "trace" if lam != "0" else "no trace"
            out.append(Condition(
                f"pp_noshaping_{kind}_{'trace' if lam != '0' else 'notrace'}_{ties}", PICK,
                (f"learner.kind={kind}", f"learner.lambda={lam}",
                 "reward.shaping.enabled=false", f"learner.ties={ties}"),
                n, 150_000, 1000,
                f"{learner_name(kind, float(lam))}, no shaping, {trace}, ties {ties}"))
    for ties in TIES:
        out.append(Condition(f"pp_noshaping_long_{ties}", PICK,
                             ("learner.kind=tlearn", "reward.shaping.enabled=false",
                              f"learner.ties={ties}"),
                             scale.long_trials, scale.long_transitions, 5000,
                             f"T(λ), no shaping, trace, ties {ties} (long run)"))
    for kind in ("tlearn", "sarsa"):
        out.append(Condition(f"hf_{kind}", HIGH, (f"learner.kind={kind}",), n, 150_000, 1000,
                             f"{learner_name(kind)}, high failure"))
    return out


def all_conditions(quick: bool) -> list[Condition]:
    scale = Scale.of(quick)
    return [*fig3_conditions(scale), *alpha_conditions(scale), *pick_place_conditions(scale)]


def tasks_dir() -> Path:
    """The bundled tasks (the repository's ``tasks/``, installed as package data)."""
    from dftseq.data import tasks_dir as bundled

    folder = bundled()
    if not all((folder / t).is_file() for t in (FOUR, PICK, HIGH)):
        raise UserError(f"dftseq reproduce needs the bundled tasks {FOUR}, {PICK}, {HIGH} "
                        f"(not in {folder})", hint="reinstall dftseq")
    return folder


def run_condition(cond: Condition, seed: int) -> Outcome:
    """Run one condition with the batched engine (same streams as ``dftseq train``)."""
    from dftseq.build import learner_params, names, world_model
    from dftseq.learn.engine import run_trials
    from dftseq.spec import load_task

    spec = load_task(tasks_dir() / cond.task, cond.all_overrides(seed)).spec
    t0 = time.perf_counter()
    res = run_trials(world_model(spec), learner_params(spec), spec.run.seed, spec.run.trials,
                     spec.run.transitions, spec.run.checkpoint_every)
    return Outcome(cond, res, names(spec), time.perf_counter() - t0)


EVENTS_AT = 12_000  # the paper: "the 12,000 transitions ... most of the simulation being
#                     exploration, in which most behaviours are terminated due to passing
#                     the time limit"


@dataclass
class EventShares:
    """Per trial, how attempts ended (success, timer CoD, precondition): shares of the
    attempts and of the world time steps."""

    condition: Condition
    attempts: np.ndarray  # (T, 3)
    time: np.ndarray  # (T, 3)


def events_condition(quick: bool) -> Condition:
    n = 20 if quick else 50
    return Condition("pp_tlearn_trace_events", PICK, ("learner.kind=tlearn", "log.events=true"),
                     n, EVENTS_AT, 1000, "T(λ), shaping + trace, event log")


def run_events(cond: Condition, seed: int) -> EventShares:
    """Run with the transition event log and count the outcomes of the attempts."""
    from dftseq.build import make_runner
    from dftseq.spec import load_task
    from dftseq.worlds.abstract.dynamics import OUTCOME_NAMES

    spec = load_task(tasks_dir() / cond.task, cond.all_overrides(seed)).spec
    runner = make_runner(spec, np.arange(spec.run.trials))
    runner.advance(spec.run.transitions)
    ev = runner.events()
    k = len(OUTCOME_NAMES)
    attempts = np.zeros((runner.n_trials, k))
    time = np.zeros((runner.n_trials, k))
    for i in range(runner.n_trials):
        rows = ev["trial"] == runner.trial_ids[i]
        steps = np.diff(ev["time_step"][rows], prepend=0)
        out = ev["outcome"][rows]
        attempts[i] = np.bincount(out, minlength=k)[:k] / out.size
        time[i] = np.bincount(out, weights=steps, minlength=k)[:k] / steps.sum()
    return EventShares(cond, attempts, time)


def run_all(conditions: list[Condition], seed: int,
            log: Callable[[str], None] | None = None) -> dict[str, Outcome]:
    """Run every condition in order; ``log`` gets one line per finished condition."""
    out = {}
    for i, cond in enumerate(conditions, 1):
        o = run_condition(cond, seed)
        out[cond.name] = o
        if log is not None:
            log(f"[{i}/{len(conditions)}] {cond.name}: {cond.trials} trials x "
                f"{cond.transitions:,} transitions in {o.wall_s:.1f} s")
    return out
