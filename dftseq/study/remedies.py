"""Study 4: why learning stops on long chains, and what makes n = 20 learnable.

The mechanism (:mod:`dftseq.study.mechanism`): on the paper's chains the learner masters
a prefix of the sequence; at the first state after it (the frontier) the greedy choice is
searching again, whose value the learned prefix props up, while the correct next step has
been tried too rarely to beat it, and ε (decaying per transition) is gone before the
frontier moves. Remedies, each a spec option with the paper's setting as default:

* potential-based shaping (``reward.shaping.potential``, Ng, Harada & Russell 1999);
* ε per state, decaying with that state's visits (``exploration.per_state``);
* optimistic initial values (``learner.initial_value``): every untried choice looks
  better than a tried one, so the frontier's correct step gets tried;
* ε per state with a faster per-visit decay and a larger step size (0.998, α = 0.2): the
  states of the learned prefix turn greedy within ~10³ visits, so the frontier is reached,
  and a few successes there lift the correct step above searching again while the
  frontier's own ε is still high.

Each on chains n = 7, 10, 14, 20 with B = n and B = n + 5, T(λ) and SARSA(λ), and on the
paper's 7-behaviour tasks (which must not get worse).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dftseq.analysis import survival
from dftseq.analysis.style import CONDITION_PALETTE, apply_style, learner_colour, new_figure, save
from dftseq.study import measures as M
from dftseq.study.core import FIG_DIR, Context, Planned, Section, cost_line, plan
from dftseq.study.execute import Cost
from dftseq.study.mechanism import Frontier, frontier
from dftseq.study.tasks import chain_task, write_task

KINDS = ("tlearn", "sarsa")
LEARNER = {"tlearn": "T(λ)", "sarsa": "SARSA(λ)"}
#: remedy -> (label, fixed --set options)
REMEDIES: dict[str, tuple[str, dict[str, Any]]] = {
    "paper": ("paper", {}),
    "potential": ("potential shaping Φ = progress", {"reward.shaping.potential": 1.0}),
    "per_state": ("ε per state, decay 0.999 per visit",
                  {"exploration.per_state": True, "exploration.decay": 0.999}),
    "optimistic": ("optimistic initial values 2", {"learner.initial_value": 2.0}),
    "per_state_fast": ("ε per state, decay 0.998 per visit, α 0.2",
                       {"exploration.per_state": True, "exploration.decay": 0.998,
                        "learner.alpha": 0.2}),
}
BEST = ("per_state_fast", "tlearn")  # the documented configuration
TARGET_N, TARGET_RATE = 20, 0.95
MARKERS = "os^Dv"  # one per remedy, in the order of REMEDIES
LINES = ("-", "--", ":", "-.", (0, (5, 1, 1, 1, 1, 1)))
PAPER_TASKS = ("pick_place", "pick_place_high_failure")


@dataclass(frozen=True)
class Scale:
    ns: tuple[int, ...]
    distractors: tuple[int, ...]
    trials: int
    budget: int
    every: int
    mechanism_ns: tuple[int, ...]

    @staticmethod
    def of(quick: bool) -> Scale:
        if quick:
            return Scale((7, 10), (0,), 10, 50_000, 5000, (10,))
        return Scale((7, 10, 14, 20), (0, 5), 100, 200_000, 10_000, (10, 14, 20))


def _tasks_dir() -> Path:
    return Path(__file__).resolve().parents[2] / "tasks"


class RemediesStudy:
    name = "remedies"
    title = "Why learning stops on long chains, and what learns n = 20"
    summary = "the frontier of the learned prefix; potential shaping, ε per state, optimism"

    def plans(self, ctx: Context) -> list[Planned]:
        s = Scale.of(ctx.quick)
        tasks = ctx.study_dir(self.name) / "tasks"
        out = []
        for extra in s.distractors:
            for n in s.ns:
                task, _ = write_task(chain_task(n, extra), tasks)
                for rem, (_, sets) in REMEDIES.items():
                    fixed = {**sets, "run.trials": s.trials, "run.transitions": s.budget,
                             "run.checkpoint_every": s.every}
                    out.append(plan(ctx, self.name, task, {"learner.kind": list(KINDS)}, fixed,
                                    {"n": n, "B": n + extra, "extra": extra, "remedy": rem}))
        shipped = _tasks_dir()
        for name in PAPER_TASKS if (shipped / "pick_place.yaml").is_file() else ():
            for rem in ("paper", BEST[0]):
                fixed = {**REMEDIES[rem][1], "run.trials": s.trials}
                out.append(plan(ctx, self.name, shipped / f"{name}.yaml",
                                {"learner.kind": list(KINDS)}, fixed,
                                {"task": name, "remedy": rem}))
        return out

    def analyse(self, ctx: Context, planned: list[Planned], cost: Cost) -> Section:
        s = Scale.of(ctx.quick)
        rows = [{**p.meta, "kind": c.values["learner.kind"], "cell": c, "rate": M.rate(c),
                 "km": M.km(c)} for p in planned for c in p.cells]
        chains = [r for r in rows if "task" not in r]
        paper = [r for r in rows if "task" in r]
        fronts = _frontiers(ctx, s)
        fig = _figure(chains, s, ctx)
        mfig = _mechanism_figure(fronts, ctx)
        md = _markdown(ctx, s, chains, paper, fronts, planned, cost, fig, mfig)
        plain = [{k: (v if k != "km" else [v.median, *v.median_ci]) for k, v in r.items()
                  if k != "cell"} for r in rows]
        return Section(self.name, md, [fig, mfig], {"rows": plain,
                                                    "frontiers": _plain_fronts(fronts)})


def _frontiers(ctx: Context, s: Scale) -> dict[tuple[int, int], Frontier]:
    """The frontier of the paper's T(λ) on each (n, B), recomputed in process with the
    cells' seed and budget (the same trials: the engine's results do not depend on where
    it runs)."""
    from dftseq.build import learner_params, world_model
    from dftseq.learn.engine import run_trials
    from dftseq.spec import spec_from_text
    from dftseq.study.tasks import task_text

    out = {}
    for extra in s.distractors:
        for n in s.mechanism_ns:
            spec = spec_from_text(task_text(chain_task(n, extra)), "chain.yaml")
            w, p = world_model(spec), learner_params(spec)
            res = run_trials(w, p, ctx.seed, s.trials, s.budget, s.every)
            out[(n, n + extra)] = frontier(w, p, res)
    return out


def _plain_fronts(fronts: dict[tuple[int, int], Frontier]) -> dict[str, Any]:
    return {f"{n},{b}": {k: (v.tolist() if hasattr(v, "tolist") else v)
                         for k, v in f.__dict__.items()} for (n, b), f in fronts.items()}


def _label(rem: str, kind: str) -> str:
    return f"{LEARNER[kind]}, {REMEDIES[rem][0]}"


def _series(rows, rem: str, kind: str, extra: int) -> list[dict[str, Any]]:  # noqa: ANN001
    return sorted((r for r in rows if r["remedy"] == rem and r["kind"] == kind
                   and r["extra"] == extra), key=lambda r: r["n"])


def _figure(rows, s: Scale, ctx: Context):  # noqa: ANN001, ANN202
    fig = new_figure(10, 3.6 * len(s.distractors) + 1.2)
    axes = fig.subplots(len(s.distractors), 2, squeeze=False)
    for i, extra in enumerate(s.distractors):
        a_rate, a_med = axes[i]
        for j, rem in enumerate(REMEDIES):
            for kind in KINDS:
                rs = _series(rows, rem, kind, extra)
                if not rs:
                    continue
                ns = np.array([r["n"] for r in rs])
                rate = np.array([r["rate"] for r in rs])
                st = dict(color=learner_colour(kind), marker=MARKERS[j % len(MARKERS)],
                          linestyle=LINES[j % len(LINES)], label=_label(rem, kind))
                a_rate.errorbar(ns, rate[:, 0], capsize=2, **st,
                                yerr=np.clip([rate[:, 0] - rate[:, 1], rate[:, 2] - rate[:, 0]],
                                             0, None))
                med = np.array([r["km"].median for r in rs])
                ok = np.isfinite(med)
                if ok.any():
                    lo = np.array([r["km"].median_ci[0] for r in rs])[ok]
                    hi = np.array([r["km"].median_ci[1] for r in rs])[ok]
                    hi = np.where(np.isfinite(hi), hi, med[ok])
                    a_med.errorbar(ns[ok], med[ok], yerr=[med[ok] - lo, hi - med[ok]],
                                   capsize=2, **st)
        b_text = f"B = n + {extra}" if extra else "B = n"
        a_rate.axhline(TARGET_RATE, color="black", lw=0.5)
        a_rate.set(xlabel="sequence length n", ylabel="fraction learned (Wilson 95 %)",
                   ylim=(-0.03, 1.03), title=f"{b_text}: learned within {s.budget:,}")
        a_med.set(xlabel="sequence length n", ylabel="transitions to a correct policy",
                  yscale="log", title=f"{b_text}: KM median [95 % CI]")
        for ax in (a_rate, a_med):
            ax.set_xticks(s.ns)
    fig.legend(*axes[0, 0].get_legend_handles_labels(), fontsize=7, ncol=3,
               loc="outside lower center")
    apply_style(fig)
    return save(fig, ctx.fig_dir, "remedies")[0]


def _mechanism_figure(fronts: dict[tuple[int, int], Frontier], ctx: Context):  # noqa: ANN202
    fig = new_figure(10, 3.4)
    a_pos, a_val, a_eps = fig.subplots(1, 3)
    ns = sorted({n for n, _ in fronts})
    for (n, b), f in fronts.items():
        # colour = n, line and marker = B (B = n solid and round, B > n dashed and crossed)
        c = CONDITION_PALETTE[ns.index(n) % len(CONDITION_PALETTE)]
        ls, mk = ("-", "o") if b == n else ("--", "x")
        lab = f"n = {n}, B = {b} ({f.unlearned.size} of {f.trials} unlearned)"
        if f.unlearned.size == 0:
            continue
        a_pos.hist(f.position / n, bins=np.linspace(0, 1, 21), histtype="step", color=c,
                   lw=1.5, ls=ls, label=lab)
        a_val.scatter(f.correct_value, f.greedy_value, s=8, color=c, alpha=0.6, marker=mk,
                      label=lab)
        a_eps.hist(np.log10(np.maximum(f.eps_stalled, 1e-12)), bins=20, histtype="step",
                   color=c, lw=1.5, ls=ls, label=lab)
    lim = a_val.get_xlim()[0], max(a_val.get_ylim()[1], a_val.get_xlim()[1])
    a_val.plot(lim, lim, color="black", lw=0.5)
    a_pos.set(xlabel="frontier k / n (learned prefix)", ylabel="unlearned trials",
              title="where the prefix stops")
    a_val.set(xlabel="value of the correct next step", ylabel="value of the greedy choice",
              title="at the frontier (greedy: search again)")
    a_eps.set(xlabel="log10 ε when the prefix stopped growing", ylabel="unlearned trials",
              title="exploration left")
    fig.legend(*a_pos.get_legend_handles_labels(), fontsize=7, ncol=3,
               loc="outside lower center")  # below the panels: in one it hid the bars
    apply_style(fig)
    return save(fig, ctx.fig_dir, "remedies_mechanism")[0]


def _mechanism_lines(fronts: dict[tuple[int, int], Frontier], s: Scale) -> list[str]:
    out = ["| n | B | unlearned | frontier k: median [range] | greedy choice = search again "
           "| correct step untried | greedy value: median | correct value: median | prefix "
           "stopped at (transition, median) | ε then: median | ε at the end |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for (n, b), f in fronts.items():
        if f.unlearned.size == 0:
            out.append(f"| {n} | {b} | 0 of {f.trials} | - | - | - | - | - | - | - | - |")
            continue
        out.append(
            f"| {n} | {b} | {f.unlearned.size} of {f.trials} | {np.median(f.position):.0f} "
            f"[{f.position.min()}, {f.position.max()}] | {100 * f.share(f.greedy == 0):.0f} % "
            f"| {100 * f.share(f.untried):.0f} % | {np.median(f.greedy_value):.3f} | "
            f"{np.median(f.correct_value):.3f} | {np.median(f.stalled_at):,.0f} | "
            f"{np.median(f.eps_stalled):.3f} | {np.median(f.eps_final):.1e} |")
    return out


def _target(rows) -> str:  # noqa: ANN001
    best = [r for r in rows if r["n"] == TARGET_N and (r["remedy"], r["kind"]) == BEST]
    if not best:
        return f"n = {TARGET_N} was not run at this scale."
    parts = [f"B = {r['B']}: {M.fmt_rate(r['rate'])} learned, KM median "
             f"{survival.fmt_median(r['km'])}" for r in best]
    met = all(r["rate"][0] >= TARGET_RATE for r in best)
    return (f"{_label(*BEST)} at n = {TARGET_N}: " + "; ".join(parts) + ". Target (≥ "
            f"{100 * TARGET_RATE:.0f} % of the trials within the budget): "
            + ("met." if met else "not met."))


def _markdown(ctx, s: Scale, chains, paper, fronts, planned, cost, fig,  # noqa: ANN001
              mfig) -> str:  # noqa: ANN001
    rel = lambda p: f"{FIG_DIR}/{p.name}"  # noqa: E731
    lines = [
        f"## 4. {RemediesStudy.title}", "",
        "**Question.** With the paper's settings no learner learns the 20-chain in 2·10⁵ "
        "transitions (study 1). What does the learner do when it stops progressing, and "
        "which change, kept as an option beside the paper's default, makes n = 20 "
        "learnable?", "",
        "**The mechanism, measured** (the paper's T(λ) on the chains of study 1, "
        f"{s.trials} trials, seed {ctx.seed}, {s.budget:,} transitions, tables every "
        f"{s.every:,}; `dftseq.study.mechanism`). The decision states are visited in "
        "order; the *learned prefix* is the leading run of states whose correct choice is "
        "the unique maximum, the *frontier* the first state after it:", "",
        *_mechanism_lines(fronts, s), "",
        f"![mechanism]({rel(mfig)})", "",
        "At the frontier the greedy choice is to search again (s01): the prefix the "
        "learner already knows props its value up (it leads back into the learned path, "
        "shaping 1 per step, γ = 0.5), while the correct next step has a value from a few "
        "updates at α = 0.05 — below it. Only ε-exploration can try the correct step, "
        "1/B of the exploratory choices made there, and ε decays with every transition of "
        "the whole trial: by the time the prefix stops growing ε is already small, and "
        "it falls to ~10⁻⁹ by the budget. The frontier then stays where it is: learning "
        "stops because exploration runs out before the frontier reaches the end, not "
        "because the correct step is unattractive once learned.", "",
        "**Remedies** (spec options; defaults = the paper, bit-identical): "
        "potential-based shaping F = γΦ(s′) − Φ(s) with Φ = the progress the CoS state "
        "reveals (`reward.shaping.potential: 1`); ε per state decaying with its own visits "
        "(`exploration.per_state: true`, `exploration.decay: 0.999`); optimistic initial "
        "values (`learner.initial_value: 2`, above the value any choice reaches on the "
        "chain except next to the goal); ε per state with a faster decay and a larger "
        "step size (`exploration.decay: 0.998`, `learner.alpha: 0.2`: the prefix turns "
        "greedy sooner, so the frontier is reached, and a few successes there outweigh "
        "searching again while the frontier's own ε is still high). Each for T(λ) and "
        "SARSA(λ), "
        f"{s.trials} trials × {s.budget:,} transitions per cell, seed {ctx.seed}.", "",
        cost_line(ctx, cost, RemediesStudy.name), "",
        f"![remedies]({rel(fig)})", "",
        f"**Finding.** {_target(chains)}", "",
        "| remedy | learner | n | B | learned (Wilson 95 %) | transitions to a correct "
        "policy: KM median [95 % CI] |", "|---|---|---|---|---|---|"]
    for r in sorted(chains, key=lambda r: (list(REMEDIES).index(r["remedy"]),
                                           KINDS.index(r["kind"]), r["extra"], r["n"])):
        lines.append(f"| {REMEDIES[r['remedy']][0]} | {LEARNER[r['kind']]} | {r['n']} | "
                     f"{r['B']} | {M.fmt_rate(r['rate'])} | {survival.fmt_median(r['km'])} |")
    if paper:
        lines += ["", "**The paper's 7-behaviour tasks** with the documented configuration "
                  "against the paper's (shipped task files, their run lengths):", "",
                  "| task | remedy | learner | learned (Wilson 95 %) | KM median [95 % CI] |",
                  "|---|---|---|---|---|"]
        for r in sorted(paper, key=lambda r: (r["task"], r["remedy"] != "paper",
                                              KINDS.index(r["kind"]))):
            lines.append(f"| {r['task']} | {REMEDIES[r['remedy']][0]} | {LEARNER[r['kind']]} "
                         f"| {M.fmt_rate(r['rate'])} | {survival.fmt_median(r['km'])} |")
    lines += ["", "<details><summary>The sweeps</summary>", ""]
    lines += [f"    {p.command}" for p in planned]
    lines += ["", "</details>", ""]
    return "\n".join(lines)
