"""``dftseq study baselines``: plan, tune, run and write the "Deep-RL baselines" section.

Tuning is a small grid per deep learner on ``pick_place`` with trial ids disjoint from the
evaluation's (``TUNE_OFFSET``), scored by the learned count, then the restricted mean of
the censored times (mean of min(T, budget)), then the mean fraction of decision states
correct at the last probe (what separates configurations none of whose trials learned);
the best configuration per learner runs on every task. Every configuration tried, with its
score, goes into the section.
"""

from __future__ import annotations

import contextlib
import json
import platform
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from functools import partial
from importlib import metadata
from pathlib import Path

import numpy as np

from dftseq.errors import UserError
from dftseq.record.atomic import write_text_atomic
from dftseq.study import beyond
from dftseq.study.baselines import (
    TASKS,
    AgentFactory,
    Summary,
    Trial,
    as_rows,
    kaplan_meier_figure,
    load_average,
    run_engine_trials,
    run_env_trial,
    summarise,
)
from dftseq.study.core import FIG_DIR, Context, check_out
from dftseq.worlds.abstract.model import WorldModel

NAME = "baselines"
ENGINE = {"T(λ)": "tlearn", "SARSA(λ)": "sarsa"}
GAMMA = 0.99  # the deep learners' discount (SB3's default), also the env's shaping γ
TUNE_OFFSET = 1000  # tuning trials use ids 1000.., the evaluation 0..seeds-1
CACHE_VERSION = 2  # bump when a Trial's meaning changes (2: final_fraction recorded)
Hyper = dict[str, float | int]

#: the search, per deep learner (SB3 defaults first); documented in the section
GRIDS: dict[str, list[Hyper]] = {
    "DQN": [{"learning_rate": 1e-4, "exploration_fraction": 0.1, "target_update_interval": 10000,
             "train_freq": 4},
            {"learning_rate": 1e-3, "exploration_fraction": 0.1, "target_update_interval": 1000,
             "train_freq": 4},
            {"learning_rate": 1e-3, "exploration_fraction": 0.3, "target_update_interval": 1000,
             "train_freq": 4},
            {"learning_rate": 1e-3, "exploration_fraction": 0.1, "target_update_interval": 250,
             "train_freq": 1}],
    "PPO": [{"learning_rate": 3e-4, "n_steps": 2048, "ent_coef": 0.0},
            {"learning_rate": 3e-4, "n_steps": 256, "ent_coef": 0.0},
            {"learning_rate": 1e-3, "n_steps": 256, "ent_coef": 0.01},
            {"learning_rate": 1e-3, "n_steps": 128, "ent_coef": 0.0}],
}


@dataclass(frozen=True)
class Plan:
    seeds: int
    budgets: dict[str, int]  # per task, the same for every learner
    long_budgets: dict[str, int]  # the engine learners again, with the paper's budgets
    every: int  # probe spacing (transitions)
    tune_seeds: int
    tune_budget: int
    grids: dict[str, list[Hyper]] = field(default_factory=lambda: GRIDS)

    @staticmethod
    def of(quick: bool) -> Plan:
        if quick:
            return Plan(2, {"pick_place": 2000, "pick_place_high_failure": 2000,
                            "chain_n10": 2000}, {"pick_place": 20_000}, 100, 1, 2000,
                        {k: v[:2] for k, v in GRIDS.items()})
        # the deep learners' budgets are what 2 cores allow in about an hour (DQN ≈ 4.4 ms,
        # PPO ≈ 1.3 ms of CPU per step, idle); the engine's paper budgets run beside them
        return Plan(10, {"pick_place": 10_000, "pick_place_high_failure": 50_000,
                         "chain_n10": 50_000},
                    {"pick_place": 20_000, "pick_place_high_failure": 150_000,
                     "chain_n10": 200_000}, 100, 1, 10_000)


Factory = Callable[[Hyper], AgentFactory]  # hyperparameters -> (world, seed) -> Agent


def sb3_factories() -> dict[str, Factory]:
    """DQN and PPO (needs the extra; :func:`baselines_sb3.require` first)."""
    from dftseq.study.baselines_sb3 import SB3Agent

    def make(algo: str) -> Factory:
        return lambda hyper: (lambda world, seed: SB3Agent(algo, world, seed, GAMMA, hyper))

    return {"DQN": make("dqn"), "PPO": make("ppo")}


def task_spec(ctx: Context, task: str, kind: str | None = None) -> object:
    """The validated spec of a study task (``chain_n10`` generated), with ``kind``."""
    from dftseq.spec import load_task
    from dftseq.study.tasks import chain_task, write_task

    path: str | Path = task
    if task == "chain_n10":
        path, _ = write_task(chain_task(10), ctx.study_dir(NAME) / "tasks")
    return load_task(path, [f"learner.kind={kind}"] if kind else []).spec


def world_of(ctx: Context, task: str) -> WorldModel:
    from dftseq.build import world_model

    return world_model(task_spec(ctx, task))


def rmst(trials: Sequence[Trial]) -> float:
    """Restricted mean of the censored times: mean of min(T, budget)."""
    return float(np.mean([t.first_correct if t.first_correct > 0 else t.budget
                          for t in trials]))


@dataclass
class Tuned:
    learner: str
    hyper: Hyper
    trials: list[Trial]

    @property
    def score(self) -> tuple[int, float, float]:
        return (sum(t.first_correct > 0 for t in self.trials), -rmst(self.trials),
                float(np.mean([t.final_fraction for t in self.trials])))


class Cache:
    """Finished trials on disk (``trials.jsonl`` in the study directory): a rerun reuses
    every trial whose key (phase, task, learner, hyperparameters, trial id, budget, probe
    spacing, root seed) matches, so an interrupted study resumes."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.rows: dict[str, Trial] = {}
        if path.is_file():
            for line in path.read_text(encoding="utf-8").splitlines():
                if line.strip():
                    rec = json.loads(line)
                    self.rows[rec["key"]] = Trial(**rec["trial"])

    @staticmethod
    def key(*parts: object) -> str:
        return json.dumps(parts, sort_keys=True, default=str)

    def get(self, key: str, compute: Callable[[], Trial]) -> Trial:
        if key not in self.rows:
            self.rows[key] = compute()
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with self.path.open("a", encoding="utf-8") as f:
                f.write(json.dumps({"key": key, "trial": asdict(self.rows[key])}) + "\n")
        return self.rows[key]


def tune(ctx: Context, plan: Plan, factories: dict[str, Factory],
         log: Callable[[str], None], cache: Cache) -> dict[str, list[Tuned]]:
    """Every configuration of the grid on pick_place, tuning trial ids."""
    world = world_of(ctx, "pick_place")
    out: dict[str, list[Tuned]] = {}
    for learner, factory in factories.items():
        out[learner] = []
        for hyper in plan.grids.get(learner, [{}]):
            trials = [cache.get(
                Cache.key("tune", CACHE_VERSION, learner, hyper, TUNE_OFFSET + i, plan.tune_budget,
                          plan.every, ctx.seed),
                partial(run_env_trial, "pick_place", learner, world, factory(hyper), GAMMA,
                        ctx.seed, TUNE_OFFSET + i, plan.tune_budget, plan.every))
                for i in range(plan.tune_seeds)]
            out[learner].append(Tuned(learner, hyper, trials))
            log(f"baselines: tune {learner} {hyper}: learned "
                f"{out[learner][-1].score[0]}/{plan.tune_seeds}, RMST {rmst(trials):.0f}")
    return out


def evaluate(ctx: Context, plan: Plan, factories: dict[str, Factory],
             best: dict[str, Hyper], log: Callable[[str], None], cache: Cache,
             deep_tasks: Sequence[str] = TASKS) -> list[Trial]:
    """Every learner on every task (the deep ones on ``deep_tasks``), trial ids
    0..seeds-1, the same budget per task."""
    from dftseq.build import learner_params, world_model

    trials: list[Trial] = []
    for task in TASKS:
        budget = plan.budgets[task]
        for label, kind in ENGINE.items():
            spec = task_spec(ctx, task, kind)
            world, params = world_model(spec), learner_params(spec)
            trials += run_engine_trials(task, label, world, params, ctx.seed,
                                        range(plan.seeds), budget, plan.every)
            if task in plan.long_budgets:
                long = plan.long_budgets[task]
                trials += run_engine_trials(task, long_label(label, long), world, params,
                                            ctx.seed, range(plan.seeds), long, plan.every)
        world = world_of(ctx, task)
        for learner, factory in factories.items() if task in deep_tasks else ():
            f = factory(best[learner])
            for i in range(plan.seeds):
                trials.append(cache.get(
                    Cache.key("eval", CACHE_VERSION, task, learner, best[learner], i, budget,
                              plan.every, ctx.seed),
                    partial(run_env_trial, task, learner, world, f, GAMMA, ctx.seed, i,
                            budget, plan.every)))
            got = [t for t in trials if t.task == task and t.learner == learner]
            log(f"baselines: {task} {learner}: learned "
                f"{sum(t.first_correct > 0 for t in got)}/{plan.seeds}")
    return trials


def long_label(label: str, budget: int) -> str:
    return f"{label}, {budget // 1000}k"


def run(ctx: Context, log: Callable[[str], None] | None = None,
        factories: dict[str, Factory] | None = None,
        deep_tasks: Sequence[str] = TASKS) -> Path:
    """The whole study; ``factories`` default to SB3's DQN and PPO (needs the extra);
    ``deep_tasks`` limits the deep learners' evaluation (the engine's runs all tasks)."""
    log = log or (lambda _m: None)
    check_out(ctx.out)
    unknown = [t for t in deep_tasks if t not in TASKS]
    if unknown or not deep_tasks:
        raise UserError(f"--tasks: unknown task {unknown[0]!r}" if unknown
                        else "--tasks: no task given", hint=f"choose from {', '.join(TASKS)}")
    if factories is None:
        from dftseq.study.baselines_sb3 import require

        require()
        factories = sb3_factories()
    plan = Plan.of(ctx.quick)
    cache = Cache(ctx.study_dir(NAME) / "trials.jsonl")
    tuned = tune(ctx, plan, factories, log, cache)
    best = {k: max(v, key=lambda t: t.score).hyper for k, v in tuned.items()}
    trials = evaluate(ctx, plan, factories, best, log, cache, deep_tasks)
    cost = trial_cost([*trials, *(t for v in tuned.values() for u in v for t in u.trials)])
    learners = [*ENGINE, *factories]
    summaries = [summarise(sel) for task in TASKS for lr in dict.fromkeys(
                 t.learner for t in trials if t.task == task)
                 if (sel := [t for t in trials if t.task == task and t.learner == lr])]
    figures = kaplan_meier_figure(trials, learners, TASKS, ctx.fig_dir, NAME)
    md = section(ctx, plan, tuned, best, summaries, figures, cost, deep_tasks)
    path = beyond.write_section(ctx.out, NAME, md)
    data = {"study": NAME, "quick": ctx.quick, "plan": plan.__dict__, "best": best,
            "tuning": [{"learner": t.learner, "hyper": t.hyper, "trials": as_rows(t.trials)}
                       for v in tuned.values() for t in v],
            "trials": as_rows(trials), "wall_s": cost[0], "cpu_s": cost[1],
            "load_average": load_average(), "versions": versions()}
    write_text_atomic(ctx.fig_dir / f"{NAME}.json",
                      json.dumps(data, indent=1, default=str) + "\n")
    log(f"baselines: {cost[0]:.0f} s wall, {cost[1]:.0f} s CPU -> {path}")
    return path


def trial_cost(trials: Sequence[Trial]) -> tuple[float, float]:
    """Wall and CPU seconds summed over the trials: a trial reused from the cache counts
    with the time it took when it ran, so a resumed study states its whole cost."""
    return (float(sum(t.wall_s for t in trials)), float(sum(t.cpu_s for t in trials)))


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for dist in ("stable-baselines3", "torch", "gymnasium", "numpy"):
        with contextlib.suppress(metadata.PackageNotFoundError):
            out[dist] = metadata.version(dist)
    return out


def _t(x: float) -> str:
    return "–" if not np.isfinite(x) else f"{x:,.0f}"


def _median(s: Summary) -> str:
    if not np.isfinite(s.median):
        return f"> {s.budget:,} (not reached)"
    lo, hi = s.median_ci
    return f"{_t(s.median)} [{_t(lo)}, {_t(hi) if np.isfinite(hi) else f'> {s.budget:,}'}]"


def section(ctx: Context, plan: Plan, tuned: dict[str, list[Tuned]], best: dict[str, Hyper],
            summaries: list[Summary], figures: list[Path], cost: tuple[float, float],
            deep_tasks: Sequence[str] = TASKS) -> str:
    """The Markdown of the section (whatever the numbers say)."""
    cmd = f"dftseq study baselines{' --quick' if ctx.quick else ''}"
    if tuple(deep_tasks) != TASKS:
        cmd += f" --tasks {','.join(deep_tasks)}"
    missing = [t for t in TASKS if t not in deep_tasks]
    load = load_average()
    lines = [
        "## Deep-RL baselines: DQN and PPO against T(λ) and SARSA(λ)", "",
        f"Rerun: `{cmd}` (needs `pip install 'dftseq[baselines]'`, see docs/install.md). "
        "Measured: transitions (attempted behaviours) until the greedy policy is fully "
        "correct in every decision state, probed every "
        f"{plan.every} transitions for every learner (so each time is known to within "
        f"{plan.every}); a trial stops at its first fully correct probe. A trial not "
        "correct within its budget is right-censored; medians are Kaplan–Meier with 95 % "
        "CIs (Brookmeyer–Crowley; `dftseq.analysis.survival`), over "
        f"{plan.seeds} trials (root seed {ctx.seed}, trial ids 0–{plan.seeds - 1}, the "
        "same for every learner).", "",
        "T(λ) and SARSA(λ) are dftseq's engine with each task's settings (the paper's: "
        "α 0.05, γ 0.5, λ 0.95, ε0 0.999, the task's decay, step shaping +1/+100). DQN and "
        "PPO (Stable-Baselines3, `MlpPolicy`, one CPU thread) train on the Gymnasium env "
        f"`dftseq/BehaviourSequence-v0` with its default reward, final reward plus "
        f"potential-based shaping with γ = {GAMMA} (the learners' discount), whose optimum "
        "is the task (docs/learning.md); the greedy policy is "
        "`predict(obs, deterministic=True)`.", "",
        *([f"**Not measured here:** DQN and PPO on {', '.join(missing)} (not run within "
           "this run's compute; `dftseq study baselines` without `--tasks` runs them, "
           "reusing the finished trials).", ""] if missing else []),
        "| task | learner | learned | median transitions [95 % CI] | budget | wall s | CPU s |",
        "|---|---|---|---|---|---|---|",
    ]
    for s in summaries:
        lines.append(f"| {s.task} | {s.learner} | {s.learned}/{s.n} | {_median(s)} | "
                     f"{s.budget:,} | {s.wall_s:.3g} | {s.cpu_s:.3g} |")
    lines += [
        "", "Every learner has the same budget per task; the rows \"T(λ), 150k\" etc. are "
        "the engine learners again with the paper's budgets (20k, 150k; 200k for the "
        "chain); the deep learners' budgets are what about an hour of the 2 cores allows "
        "(DQN ≈ 4 ms, PPO ≈ 1.3 ms of CPU per step, most of it gradient steps). "
        "Wall and CPU time are totals over the trials (the engine runs its trials as "
        "one batch; its time is shared equally). The deep learners' time is dominated by "
        f"gradient steps; measured with load average {load[0]:.1f} / {load[1]:.1f} / "
        f"{load[2]:.1f} (1/5/15 min) on 2 shared cores at the end of the run.", "",
        f"**Tuning** (on pick_place, {plan.tune_seeds} trial(s) per configuration, ids from "
        f"{TUNE_OFFSET}, disjoint from the evaluation's; budget "
        f"{plan.tune_budget:,}; score = trials learned, then the restricted mean "
        "min(T, budget), then the fraction of decision states correct at the budget); SB3 "
        "defaults otherwise (DQN: buffer 10⁶, learning_starts 100, "
        "batch 32, gradient_steps 1; PPO: batch 64, 10 epochs, clip 0.2):", "",
        "| learner | configuration | learned | restricted mean | correct at the end | chosen |",
        "|---|---|---|---|---|---|",
    ]
    for learner, rows in tuned.items():
        for t in rows:
            conf = ", ".join(f"{k} {v:g}" for k, v in t.hyper.items()) or "defaults"
            chosen = "✓" if t.hyper == best[learner] else ""
            lines.append(f"| {learner} | {conf} | {t.score[0]}/{len(t.trials)} | "
                         f"{rmst(t.trials):,.0f} | {t.score[2]:.2f} | {chosen} |")
    figure = next((f for f in figures if f.suffix == ".png"), figures[0])
    lines += ["", f"![Fraction of trials fully correct (1 − Kaplan–Meier survival) against "
              f"transitions, per task and learner]({FIG_DIR}/{figure.name})", "",
              f"*Fraction of the {plan.seeds} trials whose greedy policy is fully correct by "
              "a given number of transitions (1 − Kaplan–Meier survival). Each line ends in "
              "a tick at its learner's budget, where the trials not yet correct are "
              "censored; the dotted line is the budget every learner had, dashed lines the "
              "engine learners again with a longer one. T(λ) and SARSA(λ) share their "
              "random streams, so their solid lines often lie on top of each other.*", "",
              f"Cost: {cost[0]:.0f} s wall, {cost[1]:.0f} s CPU, summed over the trials "
              "(tuning included; a trial reused from an earlier run counts with the time it "
              "took then). Versions: "
              + ", ".join(f"{k} {v}" for k, v in versions().items()) + "."]
    return "\n".join(lines)
