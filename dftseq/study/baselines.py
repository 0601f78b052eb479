"""Study: deep-RL baselines (DQN, PPO; Stable-Baselines3) against T(λ) and SARSA(λ).

The question users ask: does a generic deep learner find the behaviour sequence as fast as
the paper's T(λ)/SARSA(λ)? Measured here as **transitions (env steps, one attempted
behaviour each) until the greedy policy is fully correct** -- the correct behaviour is the
greedy choice in every decision state (F and the CoS of every item but the last; for the
tabular learners the unique argmax, as in ``learn.metrics``) -- probed every ``every``
transitions for every learner, so the event is known to within ``every`` transitions (the
probe happens at multiples of it). A trial that is not correct by its budget is
right-censored at the budget; Kaplan–Meier medians with 95 % CIs
(``analysis.survival``) summarise the trials.

Learners and rewards. T(λ) and SARSA(λ) run in dftseq's engine with the task's settings
(the paper's: α 0.05, γ 0.5, λ 0.95, ε0 0.999, the task's decay, step shaping +1/+100).
The deep learners train on the Gymnasium env (``worlds.abstract.gym_env``) with its
default reward -- the task's final reward plus potential-based shaping with the learner's
γ, whose optimum is the task -- through the :class:`Agent` interface below. A trial stops
at its first fully correct probe (its event) or at the budget. Same root seed and trial
ids for every learner (the engine's streams ``rng.seed_state(root, trial)``; the deep
learners' seeds ``SeedSequence([root, trial])``).

The harness is tested with :class:`QLearning` (tabular, one-step, ε-greedy) behind the same
interface; the Stable-Baselines3 agents live in :mod:`dftseq.study.baselines_sb3` (extra
``dftseq[baselines]``).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from dftseq.worlds.abstract.model import WorldModel

#: the tasks of the study: bundled names, and the n = 10 chain of ``study scaling``
TASKS = ("pick_place", "pick_place_high_failure", "chain_n10")
Check = Callable[[], bool]  # probe the greedy policy; True = fully correct, stop


class Agent(Protocol):
    """A learner that trains on a Gymnasium env and exposes its greedy policy."""

    def train(self, env: object, budget: int, every: int, check: Check) -> int:
        """Train on ``env`` for at most ``budget`` env steps, calling ``check()`` after every
        ``every`` steps and stopping as soon as it returns True; returns the steps taken."""
        ...

    def greedy(self, observations: np.ndarray) -> np.ndarray:
        """The greedy action of each observation (int array)."""
        ...


AgentFactory = Callable[[WorldModel, int], Agent]  # (world, seed) -> a fresh agent


@dataclass(frozen=True)
class Trial:
    """One trial: the transition of the first fully correct probe (-1 = censored)."""

    task: str
    learner: str
    trial: int
    first_correct: int
    steps: int  # transitions actually run (the event, or the budget)
    budget: int
    wall_s: float
    cpu_s: float
    final_fraction: float = float("nan")  # decision states correct at the last probe


def trial_seed(root: int, trial: int) -> int:
    """The deep learners' seed of trial ``trial`` (same for every learner and task)."""
    return int(np.random.SeedSequence([root, trial]).generate_state(1)[0])


def greedy_fraction(world: WorldModel, greedy: Callable[[np.ndarray], np.ndarray]) -> float:
    """The fraction of decision states of ``world`` where ``greedy`` is correct."""
    actions = np.asarray(greedy(world.decision_states.copy())).astype(np.int64)
    return float(np.mean(actions == world.correct_choice))


def greedy_correct(world: WorldModel, greedy: Callable[[np.ndarray], np.ndarray]) -> bool:
    """Is ``greedy`` the correct behaviour in every decision state of ``world``?"""
    return greedy_fraction(world, greedy) == 1.0


def make_env(world: WorldModel, gamma: float, seed: int) -> object:
    """The Gymnasium env (default reward, 200-attempt TimeLimit), seeded."""
    import gymnasium as gym

    from dftseq.worlds.abstract import gym_env

    env = gym.make(gym_env.ENV_ID, world=world, gamma=gamma)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    return env


def run_env_trial(task: str, learner: str, world: WorldModel, factory: AgentFactory,
                  gamma: float, root: int, trial: int, budget: int, every: int) -> Trial:
    """Train a fresh agent of ``factory`` on the env, probing every ``every`` steps."""
    seed = trial_seed(root, trial)
    agent = factory(world, seed)
    env = make_env(world, gamma, seed)
    probes = {"n": 0, "first": -1, "fraction": 0.0}

    def check() -> bool:
        probes["n"] += 1
        probes["fraction"] = greedy_fraction(world, agent.greedy)
        if probes["fraction"] == 1.0:
            probes["first"] = probes["n"] * every
            return True
        return False

    w0, c0 = time.perf_counter(), time.process_time()
    steps = agent.train(env, budget, every, check)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    return Trial(task, learner, trial, probes["first"], int(steps), budget, wall, cpu,
                 probes["fraction"])


def run_engine_trials(task: str, learner: str, world: WorldModel, params: object, root: int,
                      trials: Sequence[int], budget: int, every: int) -> list[Trial]:
    """T(λ)/SARSA(λ) in dftseq's engine: first checkpoint (every ``every``) with policy
    correctness 1; wall/CPU time of the whole batch shared equally by its trials."""
    from dftseq.learn.engine import run_trials

    w0, c0 = time.perf_counter(), time.process_time()
    res = run_trials(world, params, root, list(trials), budget, every)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    out = []
    for i, tid in enumerate(res.trial_ids):
        hit = np.nonzero(res.policy_correctness[i] >= 1.0 - 1e-12)[0]
        first = int(res.transitions[hit[0]]) if hit.size else -1
        last = 1.0 if first > 0 else float(res.policy_correctness[i, -1])
        out.append(Trial(task, learner, int(tid), first, first if first > 0 else budget,
                         budget, wall / len(trials), cpu / len(trials), last))
    return out


class QLearning:
    """Tabular one-step Q-learning, ε-greedy with ε decaying per step (the harness's test
    learner; also a sanity baseline). Ties of the greedy choice are broken at random."""

    def __init__(self, world: WorldModel, seed: int, alpha: float = 0.1, gamma: float = 0.9,
                 epsilon0: float = 1.0, decay: float = 0.999) -> None:
        self.q = np.zeros((world.n_states, world.n_behaviours))
        self.rng = np.random.default_rng(seed)
        self.alpha, self.gamma, self.eps, self.decay = alpha, gamma, epsilon0, decay

    def _choose(self, s: int) -> int:
        if self.rng.random() < self.eps:
            return int(self.rng.integers(self.q.shape[1]))
        row = self.q[s]
        return int(self.rng.choice(np.flatnonzero(row == row.max())))

    def greedy(self, observations: np.ndarray) -> np.ndarray:
        q = self.q[np.asarray(observations, dtype=np.int64)]
        unique = (q == q.max(axis=1, keepdims=True)).sum(axis=1) == 1
        return np.where(unique, q.argmax(axis=1), -1)  # a tie is no greedy choice

    def train(self, env: object, budget: int, every: int, check: Check) -> int:
        s = int(env.unwrapped._state)  # the env is reset by the harness
        for step in range(1, budget + 1):
            a = self._choose(s)
            s2, r, term, trunc, _ = env.step(a)
            target = r + (0.0 if term else self.gamma * self.q[s2].max())
            self.q[s, a] += self.alpha * (target - self.q[s, a])
            self.eps *= self.decay
            if term or trunc:
                s2, _ = env.reset()
            s = int(s2)
            if step % every == 0 and check():
                return step
        return budget


# ---- statistics ----------------------------------------------------------------------


@dataclass(frozen=True)
class Summary:
    """Kaplan–Meier summary of one (task, learner): learned fraction, median with CI."""

    task: str
    learner: str
    n: int
    learned: int
    median: float  # inf: fewer than half learned (or the CI does not close)
    median_ci: tuple[float, float]
    budget: int
    wall_s: float  # total over the trials
    cpu_s: float


def summarise(trials: Sequence[Trial]) -> Summary:
    """Censored summary of trials of one (task, learner)."""
    from dftseq.analysis.survival import censor, kaplan_meier

    budget = max(t.budget for t in trials)
    times, cens = censor(np.array([t.first_correct for t in trials], dtype=float), budget)
    km = kaplan_meier(times, cens)
    t0 = trials[0]
    return Summary(t0.task, t0.learner, len(trials), km.events, km.median, km.median_ci,
                   budget, sum(t.wall_s for t in trials), sum(t.cpu_s for t in trials))


def as_rows(trials: Sequence[Trial]) -> list[dict[str, object]]:
    """Per-trial records (the raw data of the section, saved beside it)."""
    return [asdict(t) for t in trials]


def load_average() -> tuple[float, float, float]:
    """The 1, 5, 15-minute load averages (timings are reported beside them)."""
    return tuple(round(x, 2) for x in os.getloadavg())  # type: ignore[return-value]


#: the figures' learner labels and the kinds of ``analysis.style.learner_colour``
LABEL_KIND = {"T(λ)": "tlearn", "SARSA(λ)": "sarsa", "DQN": "dqn", "PPO": "ppo"}


def kaplan_meier_figure(trials: Sequence[Trial], learners: Sequence[str],
                        tasks: Sequence[str], out_dir: Path, stem: str) -> list[Path]:
    """One panel per task: the fraction of trials with a fully correct greedy policy
    (1 − Kaplan–Meier survival) against transitions (log scale), one line per learner in
    its colour, ending in a tick at its budget (later trials are censored there); a learner
    run again with a longer budget (label ``"T(λ), 150k"``) is dashed. The budget every
    learner had is a dotted grey line."""
    from dftseq.analysis.style import OTHER_COLOUR, learner_colour, new_figure, save, style
    from dftseq.analysis.survival import censor, kaplan_meier

    fig = new_figure(2.9 * len(tasks) + 1.6, 2.6)
    with style():
        axes = fig.subplots(1, len(tasks), squeeze=False, sharey=True)[0]
    start = min(t.budget for t in trials) / 100
    for ax, task in zip(axes, tasks, strict=True):
        names = [lr for lr in dict.fromkeys(t.learner for t in trials if t.task == task)
                 if lr.split(",")[0] in learners]
        none_by_budget = []  # learners of the common budget with no trial correct in it
        for learner in names:
            sel = [t for t in trials if t.task == task and t.learner == learner]
            base, long = learner.split(",")[0], "," in learner
            budget = max(t.budget for t in sel)
            times, cens = censor(np.array([t.first_correct for t in sel], float), budget)
            km = kaplan_meier(times, cens)
            end = 1 - km.survival[-1] if km.survival.size else 0.0
            x = np.concatenate(([start], km.times, [budget]))
            y = np.concatenate(([0.0], 1 - km.survival, [end]))
            colour = learner_colour(LABEL_KIND.get(base, base))
            ax.step(x, y, where="post", color=colour, linestyle="--" if long else "-",
                    label=f"{base}, longer budget" if long else base)
            ax.plot([budget], [end], marker="|", markersize=9, markeredgewidth=1.6,
                    color=colour, linestyle="none")
            if not long and end == 0.0:
                none_by_budget.append(base)
        common = min(t.budget for t in trials if t.task == task and "," not in t.learner)
        ax.axvline(common, color=OTHER_COLOUR, linestyle=":", linewidth=1.0,
                   label="budget of every learner")
        if len(none_by_budget) > 1:  # their lines lie on top of each other at 0
            who = "all four" if len(none_by_budget) == 4 else " and ".join(none_by_budget)
            ax.text(start * 1.5, 0.06, f"{who}: no trial\ncorrect by {common:,}",
                    ha="left", va="bottom", fontsize="small", color="0.3")
        ax.set_xscale("log")
        ax.set_title(task)
        ax.set_xlabel("transitions (log scale)")
        ax.set_ylim(-0.02, 1.02)
    axes[0].set_ylabel("fraction of trials fully correct")
    handles, labels = [], []
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(handles, labels, loc="outside right center", frameon=False)
    return save(fig, out_dir, stem)
