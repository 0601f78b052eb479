"""Study 2: where SARSA(λ) breaks. The paper's high-failure task with the failure
probability p of its two hard steps (orient_arm → reach, reach → close_gripper) swept
from 0 to 0.9, with the reliable wrong option (searching again from any state, 5 %
failure) on and off; T(λ), SARSA(λ) and Q(λ) on the same seeds. The measured crossover
is checked against the expected-value argument of :mod:`dftseq.study.expected`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from dftseq.analysis import robust
from dftseq.analysis.style import apply_style, learner_colour, new_figure, save
from dftseq.build import world_model
from dftseq.spec import spec_from_text
from dftseq.study import expected
from dftseq.study import measures as M
from dftseq.study.core import FIG_DIR, Context, Planned, Section, cost_line, plan
from dftseq.study.execute import Cost
from dftseq.study.tasks import HARD, PICK, high_failure_task, task_text, write_task

KINDS = ("tlearn", "sarsa", "qlambda")
LEARNER = {"tlearn": "T(λ)", "sarsa": "SARSA(λ)", "qlambda": "Q(λ)"}
GAMMA, EPS0, DECAY = 0.5, 0.999, 0.99999


FINE_KINDS = ("sarsa",)  # the learner whose crossover the paper's claim is about


@dataclass(frozen=True)
class Scale:
    ps: tuple[float, ...]
    trials: int
    budget: int
    every: int
    fine_ps: tuple[float, ...]  # the crossover grid (wrong option on), over ``seeds``
    seeds: tuple[int, ...]

    @staticmethod
    def of(quick: bool) -> Scale:
        if quick:
            return Scale((0.0, 0.5, 0.9), 10, 20_000, 500, (0.6, 0.7, 0.8), (0, 1, 2))
        return Scale(tuple(round(0.1 * i, 1) for i in range(10)), 100, 150_000, 1000,
                     tuple(round(0.6 + 0.025 * i, 3) for i in range(9)), (0, 1, 2))


class FailureStudy:
    name = "failure"
    title = "Where SARSA(λ) breaks"
    summary = "high-failure task, p of the two hard steps 0…0.9, reliable wrong option on/off"

    def plans(self, ctx: Context) -> list[Planned]:
        s = Scale.of(ctx.quick)
        tasks = ctx.study_dir(self.name) / "tasks"
        out = []
        for wrong in (True, False):
            for p in s.ps:
                task, _ = write_task(high_failure_task(p, wrong), tasks)
                sets = {"run.trials": s.trials, "run.transitions": s.budget,
                        "run.checkpoint_every": s.every}
                out.append(plan(ctx, self.name, task, {"learner.kind": list(KINDS)}, sets,
                                {"p": p, "wrong": wrong}))
        for p in s.fine_ps:
            task, _ = write_task(high_failure_task(p, True), tasks)
            sets = {"run.trials": s.trials, "run.transitions": s.budget,
                    "run.checkpoint_every": s.every}
            grid = {"learner.kind": list(FINE_KINDS), "run.seed": list(s.seeds)}
            out.append(plan(ctx, self.name, task, grid, sets,
                            {"p": p, "wrong": True, "fine": True}))
        return out

    def analyse(self, ctx: Context, planned: list[Planned], cost: Cost) -> Section:
        s = Scale.of(ctx.quick)
        every = [{**p.meta, "kind": c.values["learner.kind"], "cell": c, "rate": M.rate(c),
                  "correct": M.quantiles(c.convergence), "pc": float(c.final_pc.mean()),
                  "seed": int(c.values.get("run.seed", ctx.seed))}
                 for p in planned for c in p.cells]
        rows = [r for r in every if not r.get("fine")]
        fine = [r for r in every if r.get("fine")]
        theory = _theory(s)
        cross = _crossovers(fine, s)
        fig = _figure(rows, theory, ctx)
        cfig = _cross_figure(fine, cross, theory, s, ctx)
        prof = _profile(rows, ctx)
        md = _markdown(ctx, s, rows, theory, planned, cost, fig, prof, cross, cfig)
        plain = [{k: v for k, v in r.items() if k != "cell"} for r in every]
        return Section(self.name, md, [fig, cfig, prof],
                       {"rows": plain, "theory": theory, "crossovers": cross})


def _world(p: float, wrong: bool = True):  # noqa: ANN202
    return world_model(spec_from_text(task_text(high_failure_task(p, wrong)), "generated"))


def _theory(s: Scale) -> dict[str, Any]:
    """Predicted SARSA crossovers: at the fixed point and at the frontier, ε = 0 and the
    run's final ε."""
    eps_end = EPS0 * DECAY ** s.budget
    hard = [PICK.index(b) for _, b in HARD]
    out: dict[str, Any] = {"eps_end": eps_end}
    for tag, eps in (("eps0", 0.0), ("eps_end", eps_end)):
        out[f"fixed_{tag}"] = expected.crossover(_world, GAMMA, eps)
        front = [expected.crossover(lambda p, j=j: expected.frontier(_world(p), j), GAMMA, eps)
                 for j in hard]
        out[f"frontier_{tag}"] = min((f for f in front if f is not None), default=None)
        out[f"nowrong_{tag}"] = expected.crossover(lambda p: _world(p, False), GAMMA, eps)
    return out


def _series(rows, wrong: bool, kind: str) -> list[dict[str, Any]]:  # noqa: ANN001
    return sorted((r for r in rows if r["wrong"] == wrong and r["kind"] == kind),
                  key=lambda r: r["p"])


def measured_crossover(rows, wrong: bool, kind: str) -> float | None:  # noqa: ANN001
    """The p at which the learned fraction first falls below 50 % (linear interpolation
    between the swept p on either side); ``None`` if it never does or nothing was swept."""
    rs = _series(rows, wrong, kind)
    if not rs:
        return None
    for a, b in zip([None, *rs[:-1]], rs, strict=True):
        if b["rate"][0] < 0.5:
            if a is None:
                return float(b["p"])
            fa, fb = a["rate"][0], b["rate"][0]
            return float(a["p"] + (fa - 0.5) / (fa - fb) * (b["p"] - a["p"]))
    return None


def _crossovers(fine, s: Scale) -> dict[str, dict[str, Any]]:  # noqa: ANN001
    """Per fine learner: the crossover of each seed, their mean with a t 95 % interval
    over the seeds, and the crossover of the trials pooled over the seeds."""
    from scipy import stats as st

    out = {}
    for kind in FINE_KINDS:
        per = [measured_crossover([r for r in fine if r["seed"] == sd], True, kind)
               for sd in s.seeds]
        got = [v for v in per if v is not None]
        mean = float(np.mean(got)) if got else None
        half = (float(st.t.ppf(0.975, len(got) - 1) * np.std(got, ddof=1) / np.sqrt(len(got)))
                if len(got) >= 2 else None)
        pooled = _pooled(fine, kind)
        out[kind] = {"per_seed": per, "mean": mean,
                     "ci": None if half is None else [mean - half, mean + half],
                     "pooled": measured_crossover(pooled, True, kind),
                     "pooled_rates": [(r["p"], *r["rate"]) for r in pooled]}
    return out


def _pooled(fine, kind: str) -> list[dict[str, Any]]:  # noqa: ANN001
    """The fine grid with each p's trials pooled over the seeds (Wilson interval)."""
    from dftseq.sweep.summary import wilson

    out = []
    for p in sorted({r["p"] for r in fine}):
        rs = [r for r in fine if r["p"] == p and r["kind"] == kind]
        k = sum(int(M.learned(r["cell"]).sum()) for r in rs)
        n = sum(int(r["cell"].convergence.size) for r in rs)
        out.append({"p": p, "wrong": True, "kind": kind, "rate": (k / n, *wilson(k, n))})
    return out


def _cross_figure(fine, cross, theory, s: Scale, ctx: Context):  # noqa: ANN001, ANN202
    fig = new_figure(5 * len(FINE_KINDS), 3.6)
    axes = fig.subplots(1, len(FINE_KINDS), squeeze=False)[0]
    for ax, kind in zip(axes, FINE_KINDS, strict=True):
        j = KINDS.index(kind)
        for sd in s.seeds:
            rs = _series([r for r in fine if r["seed"] == sd], True, kind)
            ax.plot([r["p"] for r in rs], [r["rate"][0] for r in rs], color=learner_colour(kind),
                    alpha=0.35, lw=1, label=f"seed {sd}")
        pr = np.array(cross[kind]["pooled_rates"])
        ax.errorbar(pr[:, 0], pr[:, 1], yerr=np.clip([pr[:, 1] - pr[:, 2], pr[:, 3] - pr[:, 1]],
                    0, None), color=learner_colour(kind), marker="os^"[j], capsize=2, lw=2,
                    label=f"{len(s.seeds)} seeds pooled (Wilson 95 %)")
        c = cross[kind]
        if c["ci"] is not None:
            ax.axvspan(*c["ci"], color="grey", alpha=0.2, label="crossover: t 95 % CI")
        for key, ls, text in (("fixed_eps_end", ":", "fixed point, final ε"),
                              ("frontier_eps_end", "-.", "frontier, final ε")):
            if theory.get(key) is not None:
                ax.axvline(theory[key], color="black", ls=ls, lw=1, label=f"predicted: {text}")
        ax.axhline(0.5, color="black", lw=0.5)
        ax.set(xlabel="failure probability p of the two hard steps", ylim=(-0.03, 1.03),
               ylabel="fraction learned", title=f"{LEARNER[kind]}: the crossover over seeds")
        ax.legend(fontsize=6, loc="lower left")
    apply_style(fig)
    return save(fig, ctx.fig_dir, "failure_crossover")[0]


def _fmt_p(p: float | None) -> str:
    return "none below 0.999" if p is None else f"{p:.2f}"


def _figure(rows, theory, ctx: Context):  # noqa: ANN001, ANN202
    fig = new_figure(10, 6.5)
    axes = fig.subplots(2, 2, squeeze=False)
    for col, wrong in enumerate((True, False)):
        a_rate, a_med = axes[0, col], axes[1, col]
        for j, kind in enumerate(KINDS):
            rs = _series(rows, wrong, kind)
            ps = np.array([r["p"] for r in rs])
            rate = np.array([r["rate"] for r in rs])
            st = dict(color=learner_colour(kind), marker="os^"[j], label=LEARNER[kind])
            a_rate.errorbar(ps + (j - 1) * 0.008, rate[:, 0], capsize=2, **st,
                            yerr=np.clip([rate[:, 0] - rate[:, 1], rate[:, 2] - rate[:, 0]],
                                         0, None))
            q = np.array([r["correct"] for r in rs])
            ok = np.isfinite(q[:, 1])
            if ok.any():
                lo = np.where(np.isfinite(q[:, 0]), q[:, 0], q[:, 1])[ok]
                hi = np.where(np.isfinite(q[:, 2]), q[:, 2], q[:, 1])[ok]
                a_med.errorbar(ps[ok], q[ok, 1], yerr=[q[ok, 1] - lo, hi - q[ok, 1]],
                               capsize=2, **st)
        if wrong:
            for key, ls, text in (("fixed_eps0", ":", "fixed point, ε=0"),
                                  ("frontier_eps0", "--", "frontier, ε=0"),
                                  ("frontier_eps_end", "-.", "frontier, final ε")):
                if theory.get(key) is not None:
                    a_rate.axvline(theory[key], color="grey", ls=ls, lw=1,
                                   label=f"SARSA predicted: {text}")
        a_rate.axhline(0.5, color="black", lw=0.5)
        on = "on" if wrong else "off"
        a_rate.set(xlabel="failure probability p of the two hard steps",
                   ylabel="fraction learned (Wilson 95 %)", ylim=(-0.03, 1.03),
                   title=f"reliable wrong option {on}")
        a_med.set(xlabel="failure probability p of the two hard steps", yscale="log",
                  ylabel="transitions to a correct policy",
                  title=f"median [IQR] where half learned, wrong option {on}")
        a_rate.legend(fontsize=7, loc="best")
    apply_style(fig)
    return save(fig, ctx.fig_dir, "failure")[0]


def _scores(rows, wrong: bool) -> dict[str, np.ndarray]:  # noqa: ANN001
    """Final policy correctness (trials × p) per learner."""
    return {k: np.column_stack([r["cell"].final_pc for r in _series(rows, wrong, k)])
            for k in KINDS}


def _profile(rows, ctx: Context):  # noqa: ANN001, ANN202
    taus = np.linspace(0.0, 1.0, 29)
    fig = new_figure(10, 3.4)
    axes = fig.subplots(1, 2, squeeze=False)[0]
    for i, wrong in enumerate((True, False)):
        for kind, sc in _scores(rows, wrong).items():
            pts, lo, hi = robust.profile_band(sc, taus - 1e-9)
            axes[i].plot(taus, pts, color=learner_colour(kind), label=LEARNER[kind],
                         drawstyle="steps")
            axes[i].fill_between(taus, lo, hi, color=learner_colour(kind), alpha=0.15,
                                 step="pre")
        axes[i].set(xlabel="final policy correctness τ", ylabel="fraction of trials (all p) ≥ τ",
                    title=f"performance profile, wrong option {'on' if wrong else 'off'}")
        axes[i].legend(fontsize=7)
    apply_style(fig)
    return save(fig, ctx.fig_dir, "failure_profile")[0]


def _markdown(ctx, s: Scale, rows, theory, planned, cost, fig, prof, fine,  # noqa: ANN001
              cfig) -> str:  # noqa: ANN001
    cross = {(w, k): measured_crossover(rows, w, k) for w in (True, False) for k in KINDS}
    lines = [
        f"## 2. {FailureStudy.title}", "",
        "**Question.** The paper: T-learning \"enables learning in cases with a high "
        "probability of failure\" where SARSA does not (70 % at two steps). At which failure "
        "probability does SARSA(λ) break, and is the reliable wrong option the reason?", "",
        "**Tasks** (`dftseq.study.tasks.high_failure_task`): `tasks/pick_place_high_failure"
        ".yaml` with orient_arm → reach and reach → close_gripper failing with p; *wrong "
        "option on*: visual search possible from every state (5 % failure), as in the paper; "
        "*off*: only from the failure state. Paper's learner parameters (α 0.05, γ 0.5, "
        f"λ 0.95, shaping 1), ε0 0.999, decay 0.99999 (ε = {theory['eps_end']:.2f} at the "
        f"end), {s.trials} trials × {s.budget:,} transitions per cell (checkpoint every "
        f"{s.every:,}), root seed {ctx.seed}, T(λ), SARSA(λ), Q(λ) on the same seeds.", "",
        cost_line(ctx, cost, FailureStudy.name), "",
        f"![failure]({FIG_DIR}/{fig.name})", "",
        "**Finding.** On the coarse grid (one seed, steps of 0.1) the learned fraction "
        "falls below 50 % at p ≈ "
        + "; ".join(f"{LEARNER[k]}: {_fmt_p(cross[(True, k)])}" for k in KINDS)
        + " with the reliable wrong option; without it at p ≈ "
        + "; ".join(f"{LEARNER[k]}: {_fmt_p(cross[(False, k)])}" for k in KINDS) + ".", "",
    ]
    lines += _fine_lines(fine, s, cfig, theory)
    lines += _separation(rows)
    lines += _derivation(theory, cross)
    lines += ["", "**Robust aggregates over all p** (final policy correctness, IQM with "
              f"stratified bootstrap 95 % CI, {robust.backend()}):", "",
              "| wrong option | " + " | ".join(LEARNER[k] for k in KINDS) + " |",
              "|---|---|---|---|"]
    for wrong in (True, False):
        est = robust.intervals(_scores(rows, wrong))
        lines.append(f"| {'on' if wrong else 'off'} | " + " | ".join(
            f"{e.point:.3f} [{e.lo:.3f}, {e.hi:.3f}]" for e in est.values()) + " |")
    lines += ["", f"![performance profiles]({FIG_DIR}/{prof.name})", "",
              "**Every cell** (learned: Wilson 95 % interval; correct policy: median "
              "[quartiles] of the transitions to a correct policy):", "",
              "| p | wrong option | learner | learned | correct policy | final policy "
              "correctness |", "|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (not r["wrong"], r["p"], KINDS.index(r["kind"]))):
        lines.append(f"| {r['p']:.1f} | {'on' if r['wrong'] else 'off'} | {r['kind']} | "
                     f"{M.fmt_rate(r['rate'])} | {M.fmt_quartiles(r['correct'])} | "
                     f"{r['pc']:.3f} |")
    lines += ["", "<details><summary>The sweeps</summary>", ""]
    lines += [f"    {p.command}" for p in planned]
    lines += ["", "</details>", ""]
    return "\n".join(lines)


def _fine_lines(fine, s: Scale, cfig, theory) -> list[str]:  # noqa: ANN001
    """The crossover placed on the fine grid over seeds."""
    ps = f"{s.fine_ps[0]:.3f}–{s.fine_ps[-1]:.3f}"
    step = f"{s.fine_ps[1] - s.fine_ps[0]:.3f}" if len(s.fine_ps) > 1 else "-"
    out = [f"**The crossover over seeds.** p = {ps} in steps of {step}, root seeds "
           f"{', '.join(map(str, s.seeds))} ({s.trials} trials each), wrong option on; per "
           "seed the p where the learned fraction first falls below 50 % (interpolated "
           "linearly), their mean with a t 95 % interval over the seeds, and the crossover of "
           "the trials of all seeds pooled:", "",
           "| learner | per seed | mean [t 95 % CI] | pooled |", "|---|---|---|---|"]
    for kind, c in fine.items():
        ci = "-" if c["ci"] is None else f"{c['mean']:.3f} [{c['ci'][0]:.3f}, {c['ci'][1]:.3f}]"
        per = ", ".join("-" if v is None else f"{v:.3f}" for v in c["per_seed"])
        pooled = "-" if c["pooled"] is None else f"{c['pooled']:.3f}"
        out.append(f"| {LEARNER[kind]} | {per} | {ci} | {pooled} |")
    c = fine["sarsa"]
    if c["ci"] is not None:
        names = {"fixed_eps0": "fixed point, ε = 0", "fixed_eps_end": "fixed point, final ε",
                 "frontier_eps0": "frontier, ε = 0", "frontier_eps_end": "frontier, final ε"}
        inside = [f"{t} ({theory[k]:.2f})" for k, t in names.items()
                  if theory.get(k) is not None and c["ci"][0] <= theory[k] <= c["ci"][1]]
        out += ["", "Predictions of the expected-value argument (below) inside SARSA(λ)'s "
                "interval: " + (", ".join(inside) if inside else "none") + "."]
    return [*out, "", f"![crossover over seeds]({FIG_DIR}/{cfig.name})", ""]


def _separation(rows) -> list[str]:  # noqa: ANN001
    """T(λ) against SARSA(λ), with and without the wrong option: probability of
    improvement of the final policy correctness over all p."""
    out = ["**T(λ) against SARSA(λ)** (probability that a T(λ) trial ends with a higher "
           "policy correctness than a SARSA(λ) trial of the same p, averaged over p, "
           "stratified bootstrap 95 % CI; 0.5 = no difference):", ""]
    for wrong in (True, False):
        sc = _scores(rows, wrong)
        e = robust.probability_of_improvement(sc["tlearn"], sc["sarsa"], reps=500)
        diff, at = max((abs(a["rate"][0] - b["rate"][0]), a["p"]) for a, b in
                       zip(_series(rows, wrong, "tlearn"), _series(rows, wrong, "sarsa"),
                           strict=True))
        verdict = ("they separate" if e.lo > 0.5 or e.hi < 0.5
                   else "they do not separate (the CI contains 0.5)")
        apart = [f"{a['p']:.1f}" for a, b in zip(_series(rows, wrong, "tlearn"),
                                                 _series(rows, wrong, "sarsa"), strict=True)
                 if a["rate"][1] > b["rate"][2] or b["rate"][1] > a["rate"][2]]
        verdict += ("; learned fractions with non-overlapping Wilson intervals at p = "
                    + ", ".join(apart) if apart else "; the Wilson intervals of the learned "
                    "fractions overlap at every p")
        out.append(f"- wrong option {'on' if wrong else 'off'}: P(T > SARSA) = {e.point:.3f} "
                   f"[{e.lo:.3f}, {e.hi:.3f}]: {verdict}; the largest gap in learned "
                   f"fraction at one p is {100 * diff:.0f} points (p = {at:.1f}).")
    return [*out, ""]


def _derivation(theory: dict[str, Any], cross: dict) -> list[str]:  # noqa: ANN001
    m = cross[(True, "sarsa")]
    return [
        "**Why SARSA breaks: the expected-value argument.** SARSA learns Q(s, b) = "
        "E[r + γ Q(s', b')] of the policy it follows. After orient_arm (values as the "
        "learner sees them, F the failure state, V(x) the value of the greedy choice in x):",
        "",
        "    Q(orient, reach)  = (1 − p)·(1 + γ·V(reach)) + p·γ·V(F)",
        "    Q(orient, search) = 0.95·γ·V(search) + 0.05·γ·V(F)      (search: reward 0, "
        "back to the start of the sequence)",
        "",
        "The first falls linearly in p, the second does not depend on it, so above a "
        "crossover p* the reliable wrong option wins and the correct policy stops being "
        "SARSA's fixed point. T(λ) chooses by T(s, CoS(b)), which only successful "
        "transitions into CoS(b) update (a failure updates T(s, F)): p does not enter, and "
        "T(λ) has no crossover. Q(λ) learns the optimal Q*, which prefers searching again "
        "above the same p* as SARSA at ε = 0. `dftseq.study.expected` evaluates these "
        "values exactly on the world's hidden (state, progress) chain and bisects for p*:",
        "",
        f"- with every value learned (the fixed point of the correct policy): p* = "
        f"{_fmt_p(theory['fixed_eps0'])} at ε = 0 (also Q(λ)'s), "
        f"{_fmt_p(theory['fixed_eps_end'])} at the run's final ε = {theory['eps_end']:.2f};",
        f"- at the frontier (when the learner first reaches a hard step and nothing after "
        f"it has value yet, so V(reach) is only its shaping step): p* = "
        f"{_fmt_p(theory['frontier_eps0'])} at ε = 0, {_fmt_p(theory['frontier_eps_end'])} "
        f"at the final ε;",
        f"- without the reliable wrong option: p* = {_fmt_p(theory['nowrong_eps0'])} "
        "(the alternatives fail for sure, so the correct choice stays the best).",
        "",
        f"Measured on the coarse grid: SARSA(λ) falls below 50 % learned at p ≈ {_fmt_p(m)}. "
        + _check(m, theory),
    ]


def _check(m: float | None, theory: dict[str, Any]) -> str:
    found = [v for v in (theory["frontier_eps0"], theory["frontier_eps_end"],
                         theory["fixed_eps0"], theory["fixed_eps_end"]) if v is not None]
    if m is None:
        return "It never does within the swept p, so the prediction is not tested here."
    if not found:
        return "The argument predicts no crossover."
    lo, hi = min(found), max(found)
    return (f"The four predictions span [{lo:.2f}, {hi:.2f}]: between its extreme "
            "assumptions (every value learned or nothing after the hard step, ε = 0 or the "
            "final ε) the argument covers most of the swept range, so it predicts the "
            "direction (SARSA(λ) and Q(λ) break at lower p than T(λ), whose own drop on the "
            "coarse grid the argument does not address) but not where: "
            "it cannot be confirmed or refuted by where the crossover lies. Which single "
            "prediction the measured crossover (with its CI over seeds, above) matches is "
            "the testable part.")
