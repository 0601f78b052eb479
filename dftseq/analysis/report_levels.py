"""``dftseq reproduce --level neural`` and ``--level bullet``: the paper's experiments at the
levels its architecture works on.

* **neural**: the abstract experiments (Fig. 3, seven behaviours with shaping with and
  without trace, without shaping, high failure) run by the neural agent (DFT nodes time step
  by time step, :class:`~dftseq.behavior.batched.BatchedNeuralRunner`) and, with the same
  seeds, by the transition engine; for each claim's measure the report gives both levels'
  medians, the difference of medians with a bootstrap 95 % CI and the Mann–Whitney test.
* **bullet**: the youBot task learned for N seeds (trials on all cores or a Dask cluster);
  the report gives the distribution of the first deposit and of the transition at which the
  greedy policy is first correct (median, IQR) and the learned fraction (Wilson 95 %).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import yaml
from scipy import stats as sst

from dftseq.analysis import report_experiments as RE
from dftseq.analysis.stats import SEED, mann_whitney, median_iqr, wilson_interval
from dftseq.analysis.survival import KaplanMeier, censor, kaplan_meier
from dftseq.errors import RunInterrupted
from dftseq.record.atomic import write_text_atomic

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from dftseq.run.cluster import SchedulerLike

LEVELS = ("transition", "neural", "bullet")
FIRST_SOLVE, DISCOVERY, FINAL_PC = "first solve", "discovery", "final policy correctness"
# the claim each neural condition stands for, and the measure that carries it
NEURAL_CLAIMS = {
    "fig3_sh_0.999_random": ("IV-A, Fig. 3: shaping learns fast", FIRST_SOLVE),
    "fig3_sh_0.996_random": ("IV-A, Fig. 3: shaping, quicker decay", FIRST_SOLVE),
    "fig3_nosh_0.999_random": ("IV-A, Fig. 3: without shaping slower", FIRST_SOLVE),
    "fig3_nosh_0.996_random": ("IV-A, Fig. 3: without shaping, quick decay fails", FINAL_PC),
    "pp_tlearn_trace": ("IV-B: seven behaviours, shaping + trace", FIRST_SOLVE),
    "pp_tlearn_notrace": ("IV-B: seven behaviours, shaping, no trace", FIRST_SOLVE),
    "pp_noshaping_tlearn_trace_random": ("IV-B: without shaping the sequence is rarely found",
                                         DISCOVERY),
    "hf_tlearn": ("IV-C: high failure, T(λ)", FINAL_PC),
    "hf_sarsa": ("IV-C: high failure, SARSA(λ)", FINAL_PC),
}
QUICK_TRANSITIONS = {"four_behaviors.yaml": 600, "pick_place.yaml": 1000,
                     "pick_place_high_failure.yaml": 1000}
QUICK_TRIALS = 4


# ----------------------------------------------------------------------------- neural
def neural_conditions(quick: bool, trials: int | None = None) -> list[RE.Condition]:
    """The conditions of :data:`NEURAL_CLAIMS` (``--quick``: 4 trials, short runs)."""
    scale = RE.Scale.of(False)
    every = {c.name: c for c in [*RE.fig3_conditions(scale), *RE.pick_place_conditions(scale)]}
    out = []
    for name in NEURAL_CLAIMS:
        c = every[name]
        n = trials or (QUICK_TRIALS if quick else c.trials)
        if quick:
            length = QUICK_TRANSITIONS[c.task]
            c = replace(c, transitions=length, checkpoint_every=length // 10)
        out.append(replace(c, trials=n))
    return out


def _stack(snaps: list[Any], summary: Any, trial_ids: np.ndarray):
    from dftseq.learn.engine import Results

    def cat(name: str) -> np.ndarray:
        return np.stack([np.asarray(getattr(s, name)) for s in snaps], axis=1)

    return Results(trial_ids=trial_ids, transitions=np.array([s.transition for s in snaps]),
                   policy_correctness=cat("policy_correctness"), margins=cat("margins"),
                   cumulative_reward=cat("cumulative_reward"), epsilon=cat("epsilon"),
                   episodes=cat("episodes"), time_steps=cat("time_steps"),
                   values=cat("values"), discovery_transition=summary.discovery_transition,
                   discovery_time_step=summary.discovery_time_step)


def run_neural(cond: RE.Condition, seed: int) -> RE.Outcome:
    """One condition with the neural agent (same seeds and checkpoints as the engine's)."""
    from dftseq.build import make_runner, names
    from dftseq.spec import load_task

    spec = load_task(RE.tasks_dir() / cond.task, [*cond.all_overrides(seed), "agent=neural",
                                                  "neural.log.trials=[]"]).spec
    ids = np.arange(spec.run.trials)
    t0 = time.perf_counter()
    runner = make_runner(spec, ids)
    snaps = []
    while runner.transitions_done < cond.transitions:
        runner.advance(min(cond.checkpoint_every, cond.transitions - runner.transitions_done))
        snaps.append(runner.snapshot())
    res = _stack(snaps, runner.summary(), ids)
    return RE.Outcome(cond, res, names(spec), time.perf_counter() - t0)


def measure(o: RE.Outcome, which: str) -> np.ndarray:
    """Per-trial measure; a trial that never got there counts as the run's length + 1."""
    censor = float(o.condition.transitions + 1)
    if which == FINAL_PC:
        return o.final_pc.astype(np.float64)
    x = o.first_solve if which == FIRST_SOLVE else o.results.discovery_transition
    return np.where(x >= 0, x, censor).astype(np.float64)


def median_difference_ci(x: np.ndarray, y: np.ndarray, confidence: float = 0.95
                         ) -> tuple[float, float, float]:
    """median(x) − median(y) with a percentile-bootstrap CI (independent resampling)."""
    d = float(np.median(x) - np.median(y))
    if x.size < 2 or y.size < 2 or (np.all(x == x[0]) and np.all(y == y[0])):
        return d, d, d

    def stat(a: np.ndarray, b: np.ndarray, axis: int = -1) -> np.ndarray:
        return np.median(a, axis=axis) - np.median(b, axis=axis)

    res = sst.bootstrap((x, y), stat, confidence_level=confidence, n_resamples=2000,
                        method="percentile", vectorized=True, rng=np.random.default_rng(SEED))
    return d, float(res.confidence_interval.low), float(res.confidence_interval.high)


@dataclass(frozen=True)
class LevelComparison:
    """One claim's measure at the neural and at the transition level."""

    condition: str
    claim: str
    measure: str
    neural: tuple[float, float, float] | None  # median, q1, q3
    transition: tuple[float, float, float] | None
    difference: tuple[float, float, float]  # neural − transition, CI
    mann_whitney_p: float
    neural_learned: tuple[int, int]
    transition_learned: tuple[int, int]


def compare_levels(neural: dict[str, RE.Outcome], engine: dict[str, RE.Outcome]
                   ) -> list[LevelComparison]:
    out = []
    for name, (claim, which) in NEURAL_CLAIMS.items():
        if name not in neural:
            continue
        a, b = measure(neural[name], which), measure(engine[name], which)
        out.append(LevelComparison(
            name, claim, which, median_iqr(a), median_iqr(b), median_difference_ci(a, b),
            mann_whitney(a, b).p, (int(neural[name].learned.sum()), a.size),
            (int(engine[name].learned.sum()), b.size)))
    return out


def reproduce_neural(out: Path | None, quick: bool, runs_dir: Path, seed: int,
                     trials: int | None, log: Callable[[str], None] | None) -> Path:
    """Run the neural and transition levels, write report.md, results.json, figures/."""
    RE.tasks_dir()
    conds = neural_conditions(quick, trials)
    path = _out_dir(out, runs_dir, "neural", quick)
    t0 = time.perf_counter()
    start = _meta("neural", quick, seed, 0.0)  # the code that runs: its commit at the start
    neural, engine = {}, {}
    for i, c in enumerate(conds, 1):
        neural[c.name] = run_neural(c, seed)
        engine[c.name] = RE.run_condition(c, seed)
        if log is not None:
            log(f"[{i}/{len(conds)}] {c.name}: {c.trials} trials x {c.transitions:,} "
                f"transitions, neural {neural[c.name].wall_s:.1f} s, transition level "
                f"{engine[c.name].wall_s:.2f} s")
        # rewritten after every condition: an interrupted long run leaves what it ran
        _write_neural(path, neural, engine, quick, seed, time.perf_counter() - t0,
                      len(conds), start)
    return path


def _write_neural(path: Path, neural: dict[str, RE.Outcome], engine: dict[str, RE.Outcome],
                  quick: bool, seed: int, wall: float, planned: int,
                  start: dict[str, Any]) -> None:
    rows = compare_levels(neural, engine)
    fig = _curves_figure(neural, engine, path / "figures")
    meta = {**_meta("neural", quick, seed, wall), "git": start["git"],
            "dirty": start["dirty"], "conditions_done": len(neural),
            "conditions_planned": planned}
    write_text_atomic(path / "report.md", render_neural(rows, neural, meta, fig, path))
    write_text_atomic(path / "results.json", json.dumps(_clean({
        "schema": "dftseq.reproduce-levels/1", **meta,
        "comparisons": [r.__dict__ for r in rows],
        "conditions": {n: {"command": o.condition.command(seed) + " --set agent=neural",
                           "trials": o.condition.trials,
                           "transitions": o.condition.transitions,
                           "neural_wall_s": round(o.wall_s, 2),
                           "neural_time_steps_mean": float(o.results.time_steps[:, -1].mean())}
                       for n, o in neural.items()}}), indent=2, allow_nan=False) + "\n")


def _fmt(v: float, which: str) -> str:
    return f"{v:.2f}" if which == FINAL_PC else f"{v:,.0f}"


def _mi(m: tuple[float, float, float] | None, which: str) -> str:
    if m is None:
        return "-"
    return f"{_fmt(m[0], which)} [{_fmt(m[1], which)}, {_fmt(m[2], which)}]"


def _learned(k: tuple[int, int]) -> str:
    lo, hi = wilson_interval(*k)
    return f"{k[0]}/{k[1]} ({100 * lo:.0f}–{100 * hi:.0f} %)"


def render_neural(rows: list[LevelComparison], neural: dict[str, RE.Outcome],
                  meta: dict[str, Any], fig: Path | None, base: Path) -> str:
    mode = " --quick" if meta["mode"] == "quick" else ""
    lines = [
        "# The paper's abstract experiments at the neural level", "",
        f"Generated by `dftseq reproduce --level neural{mode}` on {meta['utc']} (dftseq "
        f"{meta['dftseq']}, git {(meta['git'] or 'unknown')[:10]}"
        f"{' (dirty)' if meta['dirty'] else ''}, root seed {meta['seed']}, "
        f"{meta['wall_s']:.0f} s on {meta['cpu_count']} cores).", "",
        *([f"**Partial report: {meta['conditions_done']} of {meta['conditions_planned']} "
           "conditions ran.**", ""] if meta["conditions_done"] < meta["conditions_planned"]
          else []),
        "Each condition is run twice with the same seeds: by the neural agent (every "
        "behaviour a DFT elementary behaviour whose task, intention, CoS and CoD nodes are "
        "integrated time step by time step; a CoS or CoD crossing threshold is the stable "
        "state the learner sees) and by the transition engine (the learner asks the abstract "
        "world for the next stable state). The learner's random stream is the same at both "
        "levels; the world's draws come from a separate stream at the neural level, so single "
        "trials differ and the comparison is between distributions.", "",
        "**Measures.** *first solve*: the first checkpoint with a fully correct greedy "
        "policy; *discovery*: the first completion of the sequence; a trial that never got "
        "there counts as the run's length + 1 (censored), so medians at that value mean "
        "'more than half never'. *final policy correctness*: at the end of the run. "
        "Difference = neural − transition, median against median, percentile-bootstrap 95 % "
        "CI; p: two-sided Mann–Whitney U. *learned*: fully correct at the end (Wilson 95 %).",
        "",
        "| claim | condition | trials × transitions | measure | neural median [IQR] | "
        "transition median [IQR] | difference [95 % CI] | Mann–Whitney p | learned neural | "
        "learned transition |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        c = neural[r.condition].condition
        d, lo, hi = r.difference
        p = "-" if not np.isfinite(r.mann_whitney_p) else f"{r.mann_whitney_p:.3g}"
        lines.append(
            f"| {r.claim} | `{r.condition}` | {c.trials} × {c.transitions:,} | {r.measure} | "
            f"{_mi(r.neural, r.measure)} | {_mi(r.transition, r.measure)} | "
            f"{_fmt(d, r.measure)} [{_fmt(lo, r.measure)}, {_fmt(hi, r.measure)}] | {p} | "
            f"{_learned(r.neural_learned)} | {_learned(r.transition_learned)} |")
    lines += ["", "Neural time: mean simulated time steps per trial at the end of each run "
              "(the transition level counts the same world durations).", "",
              "| condition | neural wall s | time steps per trial |", "|---|---|---|"]
    for n, o in neural.items():
        lines.append(f"| `{n}` | {o.wall_s:.1f} | {o.results.time_steps[:, -1].mean():,.0f} |")
    if fig is not None:
        lines += ["", "Mean policy correctness over transitions, neural (solid) and "
                  "transition level (dashed), one panel per condition.", "",
                  f"![levels]({fig.relative_to(base)})"]
    lines += ["", "Commands: each condition is `dftseq train` of the transition-level command "
              "(docs/reproduction) plus `--set agent=neural`; see results.json.", ""]
    return "\n".join(lines)


def _curves_figure(neural: dict[str, RE.Outcome], engine: dict[str, RE.Outcome],
                   fig_dir: Path) -> Path | None:
    """Mean policy correctness per condition: the neural agent (solid) against the
    transition level (dashed), in the learner's colour."""
    from dftseq.analysis.figures import PC_LABEL
    from dftseq.analysis.style import Output, learner_colour, new_figure, save, style, thousands

    names = list(neural)
    cols = 3
    rows = (len(names) + cols - 1) // cols
    fig = new_figure(4.2 * cols, 2.9 * rows + 0.4)
    with style():
        axes = fig.subplots(rows, cols, squeeze=False)
        for ax, n in zip(axes.flat, names, strict=False):
            colour = learner_colour(_kind(neural[n]))
            for src, line, label in ((neural, "-", "neural agent"),
                                     (engine, "--", "transition level")):
                r = src[n].results
                ax.plot(r.transitions, r.policy_correctness.mean(axis=0), linestyle=line,
                        color=colour, label=label)
            ax.set_title(neural[n].condition.label or n, fontsize=8)
            ax.set_ylim(-0.02, 1.02)
            ax.set_xlabel("behavioural transitions")
            ax.set_ylabel(PC_LABEL.split("\n")[0])
            thousands(ax.xaxis)
        for ax in list(axes.flat)[len(names):]:
            ax.axis("off")
        handles = axes.flat[0].get_lines()
        fig.legend(handles=handles, labels=[h.get_label() for h in handles],
                   loc="outside lower center", ncols=2, frameon=False, fontsize=7,
                   title="mean over trials (colour: learner; policy correctness: fraction of "
                   "decision states with the correct greedy choice)", title_fontsize=7)
    return save(fig, fig_dir, "levels", Output(("png",), 120))[0]


def _kind(o: RE.Outcome) -> str:
    return next((v.split("=", 1)[1] for v in o.condition.overrides
                 if v.startswith("learner.kind=")), "tlearn")


# ----------------------------------------------------------------------------- bullet
BULLET_TASK = "pick_place_bullet.yaml"


def reproduce_bullet(out: Path | None, quick: bool, runs_dir: Path, seed: int,
                     trials: int | None, workers: int | None, scheduler: SchedulerLike | None,
                     log: Callable[[str], None] | None, *, resume: Path | None = None,
                     reset: str | None = None) -> Path:
    """Learn the youBot task for ``trials`` seeds; report first deposit and first solve.

    ``resume``: continue that interrupted run (its own trials, seed and run length) instead
    of starting one. ``reset``: the task's ``bullet.reset`` (None: the task's own, scene).
    An interrupted run raises :class:`RunInterrupted` naming the command
    that continues it; the report is written once the run has completed."""
    from dftseq.run import resume as resume_run
    from dftseq.run import train
    from dftseq.run.parallel import block_runners
    from dftseq.spec import load_task

    task = RE.tasks_dir() / BULLET_TASK
    n = trials or (2 if quick else 8)
    sets = [f"run.trials={n}", f"run.seed={seed}"]
    if reset is not None:
        sets.append(f"bullet.reset={reset}")
    if quick:
        sets += ["run.transitions=6", "run.checkpoint_every=3"]
    loaded = None if resume is not None else load_task(task, sets)
    with block_runners(workers, scheduler) as factory:
        path = _out_dir(out, runs_dir, "bullet", quick)
        t0 = time.perf_counter()
        if resume is not None:
            outcome = resume_run(resume, runner_factory=factory, handle_signals=False)
        else:
            outcome = train(loaded, runs_dir, name="reproduce-bullet-run",
                            runner_factory=factory, handle_signals=False)
    if outcome.status == "interrupted":
        again = " --quick" if quick else ""
        raise RunInterrupted("interrupted", hint=f"continue with `dftseq reproduce --level "
                             f"bullet{again} --resume {outcome.path} --out {path}`")
    if outcome.status != "completed":
        raise RuntimeError(f"the physics run ended {outcome.status}: {outcome.error}")
    meta = _meta("bullet", quick, seed, time.perf_counter() - t0)
    if resume is not None:  # the run's own settings; the wall time is this session's
        run = json.loads((outcome.path / "manifest.json").read_text())
        n, sets = int(run["n_trials"]), list(run.get("overrides") or [])
        meta.update(seed=int(run["seed"]["root"]),
                    resumed_from=int(run["resumes"][-1]["from_transition"]))
    write_bullet_report(outcome.path, path, meta, sets)
    if log is not None:
        log(f"physics: {n} trials in {meta['wall_s']:.0f} s: {path / 'report.md'}")
    return path


def write_bullet_report(run_dir: Path, path: Path, meta: dict[str, Any],
                        sets: list[str]) -> None:
    """report.md, results.json and figures/curves.png of a physics run in ``path``; the
    commit is the run's (its manifest), not the one at the time of writing."""
    run_git = json.loads((run_dir / "manifest.json").read_text()).get("git") or {}
    meta = {**meta, "git": run_git.get("commit", meta["git"]),
            "dirty": run_git.get("dirty", meta["dirty"])}
    summary = bullet_summary(run_dir)
    summary["run"] = str(run_dir)
    fig = _bullet_figure(run_dir, path / "figures")
    write_text_atomic(path / "report.md", render_bullet(summary, meta, sets,
                                                        fig.relative_to(path)))
    write_text_atomic(path / "results.json", json.dumps(_clean({
        "schema": "dftseq.reproduce-levels/1", **meta, **summary}), indent=2,
        allow_nan=False) + "\n")


def bullet_summary(run_dir: Path) -> dict[str, Any]:
    """First deposit, first solve and learned fraction of a physics run (from data.h5)."""
    import h5py

    from dftseq.learn.metrics import first_correct_transition

    with h5py.File(run_dir / "data.h5", "r") as f:
        pc = f["curves/policy_correctness"][()]
        x = f["checkpoints/transition"][()]
        disc = f["trials/discovery_transition"][()]
        episodes = f["curves/episodes"][()][:, -1]
        ticks = f["curves/time_steps"][()][:, -1]
    first = first_correct_transition(pc, x)
    bullet = yaml.safe_load((run_dir / "spec.resolved.yaml").read_text())["bullet"]
    tick_s = bullet["substeps"] / bullet["physics_hz"]
    learned = int(np.sum(pc[:, -1] >= 1.0))
    n = pc.shape[0]
    km = first_solve_km(pc, x)
    return {
        "trials": n, "transitions": int(x[-1]), "reset": bullet.get("reset", "scene"),
        "first_solve_km": {"median": km.median, "median_ci95": list(km.median_ci),
                           "events": km.events, "censored": km.censored,
                           "fraction_by_end": km.fraction_by(float(x[-1]))},
        "first_deposit": {"reached": int(np.sum(disc >= 0)),
                          "median_iqr": median_iqr(disc[disc >= 0])},
        "first_solve": {"reached": int(np.sum(first >= 0)),
                        "median_iqr": median_iqr(first[first >= 0])},
        "learned": {"count": learned, "fraction": learned / n,
                    "wilson95": wilson_interval(learned, n)},
        "final_policy_correctness": [float(v) for v in pc[:, -1]],
        "per_trial": [{"trial": t, "first_deposit": int(disc[t]), "first_solve": int(first[t]),
                       "final_policy_correctness": float(pc[t, -1]),
                       "deposits": int(episodes[t]), "simulated_s": float(ticks[t] * tick_s)}
                      for t in range(n)],
    }


def _bullet_figure(run_dir: Path, fig_dir: Path) -> Path:
    """Left: policy correctness over transitions, one line per trial (seed). Right: the
    Kaplan–Meier estimate of the fraction of trials with a correct greedy policy by each
    transition (trials not correct by the run's end censored there), with its 95 % band."""
    import h5py

    from dftseq.analysis.figures import PC_LABEL
    from dftseq.analysis.style import (
        CONDITION_PALETTE,
        Output,
        new_figure,
        save,
        style,
        thousands,
    )
    with h5py.File(run_dir / "data.h5", "r") as f:
        pc = f["curves/policy_correctness"][()]
        x = f["checkpoints/transition"][()]
    km = first_solve_km(pc, x)
    fig = new_figure(10.0, 3.6)
    with style():
        ax, kx = fig.subplots(1, 2, width_ratios=(1.5, 1))
        many = pc.shape[0] > 8
        for t in range(pc.shape[0]):
            cycle, k = divmod(t, len(CONDITION_PALETTE))  # colours repeat: dashed then
            ax.plot(x, pc[t], lw=1.0 if many else 1.4, alpha=0.8, color=CONDITION_PALETTE[k],
                    ls=("-", "--", ":")[cycle % 3],
                    label=None if many else f"trial {t} (seed stream {t})")
        ax.set_xlabel("behavioural transitions")
        ax.set_ylabel(PC_LABEL)
        ax.set_ylim(-0.02, 1.03)
        thousands(ax.xaxis)
        ax.set_title(f"greedy-policy correctness, {pc.shape[0]} trials (one line each)",
                     fontsize=9)
        if not many:
            ax.legend(frameon=False, fontsize=6)
        _km_panel(kx, km, float(x[-1]))
        thousands(kx.xaxis)
    return save(fig, fig_dir, "curves", Output(("png",), 150))[0]


def first_solve_km(pc: np.ndarray, x: np.ndarray) -> KaplanMeier:
    """Kaplan–Meier of the first checkpoint with a fully correct greedy policy, the trials
    never correct censored at the run's last checkpoint."""
    from dftseq.learn.metrics import first_correct_transition

    return kaplan_meier(*censor(first_correct_transition(pc, x), float(x[-1])))


def _km_panel(ax: Axes, km: KaplanMeier, end: float) -> None:
    """1 - S(t) as a step function from 0 to ``end``, with its pointwise 95 % band."""
    def steps(s: np.ndarray) -> np.ndarray:  # S = 1 before the first time, held to the end
        return 1.0 - np.concatenate([[1.0], s, s[-1:] if s.size else [1.0]])

    t = np.concatenate([[0.0], km.times, [end]])
    f, lo, hi = steps(km.survival), steps(km.high), steps(km.low)
    ax.fill_between(t, lo, hi, step="post", color="0.8", label="95 % band (log-log)")
    ax.step(t, f, where="post", color="0.1", lw=1.6, label="Kaplan–Meier")
    ax.set_xlim(0, end)
    ax.set_ylim(-0.02, 1.03)
    ax.set_xlabel("behavioural transitions")
    ax.set_ylabel("fraction of trials with a\ncorrect greedy policy")
    ax.set_title(f"first correct policy ({km.censored} of {km.n} censored at the end)",
                 fontsize=9)
    ax.legend(frameon=False, fontsize=7, loc="upper left")


def render_bullet(s: dict[str, Any], meta: dict[str, Any], sets: list[str],
                  figure: Path | None = None) -> str:
    def mi(d: dict[str, Any]) -> str:
        m = d["median_iqr"]
        reached = f"{d['reached']}/{s['trials']} trials"
        return reached if m is None else f"{m[0]:,.0f} [{m[1]:,.0f}, {m[2]:,.0f}] ({reached})"

    lo, hi = s["learned"]["wilson95"]
    return "\n".join([
        *_bullet_header(s, meta, sets), "",
        "| measure | value |", "|---|---|",
        *_km_line(s),
        f"| first correct greedy policy, transition: median [IQR] over the trials that "
        f"reached it | {mi(s['first_solve'])} |",
        f"| first deposit (first completion of the sequence), transition: median [IQR] over "
        f"the trials that reached it | {mi(s['first_deposit'])} |",
        f"| learned at the end (fully correct policy) | {s['learned']['count']}/{s['trials']}"
        f" = {100 * s['learned']['fraction']:.0f} % (Wilson 95 %: {100 * lo:.0f}–"
        f"{100 * hi:.0f} %) |",
        f"| run length | {s['transitions']:,} transitions per trial |", "",
        "Each trial is one seed (its streams spawned from the root seed: "
        "`SeedSequence(root, spawn_key=(trial, ...))`), learning from scratch (values 0).", "",
        *_per_trial_lines(s),
        *([f"![policy correctness per trial]({figure})", ""] if figure else [])])


def _bullet_header(s: dict[str, Any], meta: dict[str, Any], sets: list[str]) -> list[str]:
    """Title and provenance: ``reproduce --level bullet``'s, or (``meta["command"]``) the
    command of a run made with ``dftseq train``."""
    prov = (f"(dftseq {meta['dftseq']}, git {(meta['git'] or 'unknown')[:10]}, root seed "
            f"{meta['seed']}, {meta['wall_s']:.0f} s on {meta['cpu_count']} cores"
            f"{_resumed(meta)})")
    if "command" in meta:
        return [f"# `{meta['task']}` learned in physics", "",
                f"From the run `{s['run']}`: `{meta['command']}`, started {meta['utc']} "
                f"{prov}."]
    mode = " --quick" if meta["mode"] == "quick" else ""
    return ["# The youBot task learned in physics", "",
            f"Generated by `dftseq reproduce --level bullet{mode} --trials {s['trials']}"
            f"{_reset_flag(s)}` on {meta['utc']} {prov}. "
            f"Run: `{s['run']}` = `dftseq train tasks/{BULLET_TASK} "
            f"{' '.join('--set ' + o for o in sets)}`."]


def run_meta(run_dir: Path) -> dict[str, Any]:
    """The report's provenance from a finished run's manifest (a run of `dftseq train`)."""
    import shlex

    m = json.loads((run_dir / "manifest.json").read_text())
    meta = _meta("bullet", False, int(m["seed"]["root"]), float(m.get("duration_s") or 0.0))
    return meta | {"utc": m["started_utc"], "task": m["task"],
                   "command": shlex.join(m["command"]),
                   "cpu_count": (m.get("host") or {}).get("cpu_count", meta["cpu_count"])}


def _reset_flag(s: dict[str, Any]) -> str:
    reset = s.get("reset", "scene")
    return "" if reset == "scene" else f" --reset {reset}"


def _km_line(s: dict[str, Any]) -> list[str]:
    """The Kaplan–Meier row: trials without a correct policy are censored at the run's end,
    not dropped (the median [IQR] row above counts only the trials that reached it)."""
    km = s.get("first_solve_km")
    if km is None:
        return []

    def v(t: float) -> str:
        return "not reached" if t == float("inf") else f"{t:,.0f}"

    lo, hi = km["median_ci95"]
    return [f"| first correct greedy policy, Kaplan–Meier median [95 % CI] "
            f"({km['censored']} censored at {s['transitions']:,}) | {v(km['median'])} "
            f"[{v(lo)}, {v(hi)}]; correct by the end: {100 * km['fraction_by_end']:.0f} % |"]


def _per_trial_lines(s: dict[str, Any]) -> list[str]:
    def tr(v: int) -> str:
        return f"{v:,}" if v >= 0 else f"not by {s['transitions']:,}"

    lines = ["| trial | first deposit | first correct greedy policy | final correctness | "
             "deposits | simulated time |", "|---|---|---|---|---|---|"]
    for r in s.get("per_trial", []):
        lines.append(f"| {r['trial']} | {tr(r['first_deposit'])} | {tr(r['first_solve'])} | "
                     f"{r['final_policy_correctness']:.3f} | {r['deposits']} | "
                     f"{r['simulated_s'] / 60:.0f} min |")
    return [*lines, ""]


# ----------------------------------------------------------------------------- shared
def _out_dir(out: Path | None, runs_dir: Path, level: str, quick: bool) -> Path:
    from dftseq.analysis.report import _report_dir
    from dftseq.record.rundir import create_run_dir

    if out is not None:
        return _report_dir(Path(out))
    return create_run_dir(Path(runs_dir), f"reproduce-{level}", "quick" if quick else "full")


def _resumed(meta: dict[str, Any]) -> str:
    """The report's note on a resumed run: its wall time is the last session's only."""
    if "resumed_from" not in meta:
        return ""
    return f" for the transitions after {meta['resumed_from']:,}: the run was resumed there"


def _meta(level: str, quick: bool, seed: int, wall: float) -> dict[str, Any]:
    import dftseq
    from dftseq.record.manifest import utc_now
    from dftseq.record.provenance import git_info, host_info

    git, _ = git_info()
    host = host_info()
    return {"level": level, "mode": "quick" if quick else "full", "seed": seed,
            "wall_s": round(wall, 1), "utc": utc_now(), "dftseq": dftseq.__version__,
            "git": (git or {}).get("commit"), "dirty": (git or {}).get("dirty"),
            "cpu_count": host["cpu_count"], "python": host["python"]}


def _clean(x: Any) -> Any:
    from dftseq.analysis.report import _clean as report_clean

    return report_clean(x)
