"""``dftseq reproduce``: run the paper's experiments (Sec. IV) on the abstract world and
write ``report.md`` (each claim, the measured figure with its 95 % CI, held or not),
``results.json`` (the same as data) and ``figures/``.

The conditions are in :mod:`report_experiments`, the checks in :mod:`report_claims`,
the figures in :mod:`report_figures`.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from dftseq.analysis import report_figures as RF
from dftseq.analysis.report_claims import HELD, NOT_HELD, Claim, all_claims
from dftseq.analysis.report_experiments import (
    Outcome,
    all_conditions,
    events_condition,
    run_all,
    run_events,
)
from dftseq.analysis.report_robust import section as robust_section
from dftseq.analysis.style import Output, first_existing
from dftseq.errors import UserError
from dftseq.record.atomic import write_text_atomic

REPORT, RESULTS, FIGURES = "report.md", "results.json", "figures"
LEVEL_DIRS = ("neural", "bullet")  # the other levels' reports may live inside (docs/reproduction)
STUDY_FILES = ("beyond.md", "beyond")  # and the studies beyond the paper (`dftseq study`)
TIE_SENSITIVE = ("fig3_shaping_faster", "fig3_fast_decay_fails", "fig3_quick_shaping_faster",
                 "fig3_noshaping_fast_fails_half", "fig3_learning_rates", "pp_noshaping_not_found",
                 "pp_seventy_times")
MARK = {HELD: "✅ held", NOT_HELD: "❌ not held"}


def _out_dir(out: Path | None, runs_dir: Path, quick: bool) -> Path:
    if out is not None:
        return _report_dir(Path(out))
    from dftseq.record.rundir import create_run_dir

    return create_run_dir(Path(runs_dir), "reproduce", "quick" if quick else "full")


def _report_dir(out: Path) -> Path:
    """``--out``: a new or empty directory, or one holding an earlier report (replaced)."""
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: not a directory")
    known = (REPORT, RESULTS, FIGURES, *LEVEL_DIRS, *STUDY_FILES)
    foreign = sorted(p.name for p in out.iterdir()
                     if p.name not in known) if out.is_dir() else []
    if foreign:
        raise UserError(f"--out {out}: holds other files ({', '.join(foreign[:3])}"
                        f"{', ...' if len(foreign) > 3 else ''}); the report would mix with them",
                        hint="give a new or empty directory, or one with an earlier report")
    out.mkdir(parents=True, exist_ok=True)
    return out


def reproduce(out: Path | None = None, quick: bool = False, runs_dir: Path = Path("runs"),
              seed: int = 0, log: Callable[[str], None] | None = None,
              output: Output | None = None) -> Path:
    """Run every condition, check every claim, write the report; returns the directory."""
    from dftseq.analysis.report_experiments import tasks_dir

    tasks_dir()  # fail before anything is written
    meta = _meta(quick, seed)  # the checkout as it was before the report changed it
    path = _out_dir(out, runs_dir, quick)
    t0 = time.perf_counter()
    outcomes = run_all(all_conditions(quick), seed, log)
    events = run_events(events_condition(quick), seed)
    claims = all_claims(outcomes, events)
    fig_dir = path / FIGURES
    figures = _figures(outcomes, fig_dir, output)
    wall = time.perf_counter() - t0
    meta["wall_s"] = round(wall, 1)
    write_text_atomic(path / REPORT, render(claims, outcomes, figures, meta, path,
                                            [events.condition]))
    write_text_atomic(path / RESULTS, json.dumps(_json(claims, outcomes, meta), indent=2,
                                                 allow_nan=False) + "\n")
    if log is not None:
        log(f"report written in {wall:.1f} s: {path / REPORT}")
    return path


def _figures(out: dict[str, Outcome], fig_dir: Path, output: Output | None
             ) -> dict[str, Any]:
    """Draw every figure; the file each Markdown link shows (the PNG when there is one)."""
    return {
        "fig3": {t: first_existing(RF.fig3(out, t, fig_dir, output))
                 for t in ("random", "first")},
        "pick_place": first_existing(RF.pick_place(out, fig_dir, output)),
        "discovery": first_existing(RF.discovery(out, fig_dir, output)),
        "high_failure": first_existing(RF.high_failure(out, fig_dir, output)),
        "fig4": first_existing(RF.fig4(out, fig_dir, output)),
    }


def _meta(quick: bool, seed: int) -> dict[str, Any]:
    import dftseq
    from dftseq.record.manifest import utc_now
    from dftseq.record.provenance import git_info, host_info

    git, _ = git_info()
    host = host_info()
    return {"mode": "quick" if quick else "full", "seed": seed, "wall_s": None,
            "utc": utc_now(), "dftseq": dftseq.__version__,
            "git": (git or {}).get("commit"), "dirty": (git or {}).get("dirty"),
            "cpu_count": host["cpu_count"], "python": host["python"]}


# --------------------------------------------------------------------------------- JSON
def _clean(x: Any) -> Any:
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    return x


def _json(claims: list[Claim], out: dict[str, Outcome], meta: dict[str, Any]) -> dict[str, Any]:
    conditions = {n: {"command": o.condition.command(meta["seed"]), "label": o.condition.label,
                      "trials": o.condition.trials, "transitions": o.condition.transitions,
                      "wall_s": round(o.wall_s, 2),
                      "learned_rate": float(o.learned.mean()),
                      "discovery_rate": float(o.discovered.mean()),
                      "final_policy_correctness_mean": float(o.final_pc.mean())}
                  for n, o in out.items()}
    return _clean({"schema": "dftseq.reproduce/1", **meta, "conditions": conditions,
                   "claims": [c.__dict__ for c in claims]})


# ----------------------------------------------------------------------------- markdown
def _rel(p: Path, base: Path) -> str:
    try:
        return str(Path(p).relative_to(base))
    except ValueError:
        return str(p)


def _verdict(v: str) -> str:
    return MARK.get(v, "◐ partly held")


def render(claims: list[Claim], out: dict[str, Outcome], figures: dict[str, Any],
           meta: dict[str, Any], base: Path, extra: list[Any] | None = None) -> str:
    """The report as Markdown (figure links relative to ``base``)."""
    lines = [
        "# Reproduction of the paper's experiments (Sec. IV)", "",
        f"Generated by `dftseq reproduce{' --quick' if meta['mode'] == 'quick' else ''}` "
        f"({meta['mode']} mode) on {meta['utc']}: dftseq {meta['dftseq']}, git "
        f"{(meta['git'] or 'unknown')[:10]}{' (dirty)' if meta['dirty'] else ''}, root seed "
        f"{meta['seed']}, {meta['wall_s']:.0f} s on {meta['cpu_count']} cores. Every condition "
        "is a shipped task plus `--set` overrides and reruns alone with `dftseq train` (the "
        "commands are listed at the end). Figures are honest whatever the verdict.", "",
        "**Measures.** *Policy correctness*: fraction of decision states whose correct "
        "behaviour is the unique maximum of its row (paper: 0.25 per state with four). A trial "
        "has *learned* when its greedy policy is fully correct at the end of the run; its "
        "*first solve* is the first checkpoint with a fully correct policy; *discovery* is the "
        "first completion of the whole sequence; the *robustness margin* is the smallest "
        "(correct value − best wrong value) over decision states. Rates carry Wilson 95 % "
        "intervals, means percentile-bootstrap 95 % intervals.", "",
        "## Summary", "",
        "| # | section | claim | ties | measured | verdict |", "|---|---|---|---|---|---|",
    ]
    for i, c in enumerate(claims, 1):
        lines.append(f"| {i} | {c.section} | {c.paper} | {c.ties} | {c.headline} | "
                     f"{_verdict(c.verdict)} |")
    lines += ["", *_ties_section(claims), ""]
    lines += ["## Claims in detail", ""]
    for i, c in enumerate(claims, 1):
        lines += [f"### {i}. {c.section}: {c.key} (ties {c.ties})", "",
                  f"> {c.paper}", "",
                  f"- **Criterion:** {c.criterion}.",
                  f"- **Measured:** {c.measured}.",
                  f"- **Verdict:** {_verdict(c.verdict)}.",
                  f"- Conditions: {', '.join(f'`{n}`' for n in c.conditions)}.", ""]
    lines += _figures_section(figures, base, _fig3_notes(out))
    lines += robust_section(out, base / FIGURES, base)
    lines += ["## Conditions", "", "| condition | trials | transitions | wall s | learned | "
              "command |", "|---|---|---|---|---|---|"]
    for n, o in out.items():
        lines.append(f"| `{n}` | {o.condition.trials} | {o.condition.transitions:,} | "
                     f"{o.wall_s:.1f} | {100 * o.learned.mean():.0f} % | "
                     f"`{o.condition.command(meta['seed'])}` |")
    for cond in extra or []:
        lines.append(f"| `{cond.name}` | {cond.trials} | {cond.transitions:,} | | | "
                     f"`{cond.command(meta['seed'])}` |")
    lines.append("")
    return "\n".join(lines)


def _ties_section(claims: list[Claim]) -> list[str]:
    by = {(c.key, c.ties): c for c in claims}
    lines = ["## Does the conclusion depend on tie-breaking?", "",
             "The paper does not say how ties between equal values are broken. With "
             "zero-initialised tables every choice is tied until a reward arrives: `random` "
             "keeps choosing uniformly (so a greedy agent still explores), `first` (a plain "
             "argmax) repeats the lowest-index behaviour.", "",
             "| claim | ties random | ties first | depends on ties |", "|---|---|---|---|"]
    for key in TIE_SENSITIVE:
        r, f = by.get((key, "random")), by.get((key, "first"))
        if r is None or f is None:
            continue
        lines.append(f"| {key} | {_verdict(r.verdict)} | {_verdict(f.verdict)} | "
                     f"{'**yes**' if r.verdict != f.verdict else 'no'} |")
    return lines


def _fig3_notes(out: dict[str, Outcome]) -> dict[str, str]:
    """A note where the two no-shaping curves of Fig. 3 coincide exactly."""
    notes = {}
    for ties in ("random", "first"):
        a, b = (out[f"fig3_nosh_{d}_{ties}"].results.policy_correctness for d in (0.999, 0.996))
        if np.array_equal(a, b):
            notes[ties] = (" Without shaping the two decays give identical curves (one hides "
                           "the other): until the first completion every value is 0, so the "
                           "greedy choice with random tie-breaking is as random as the "
                           "exploratory one and draws the same random numbers; after it the "
                           "decay changes the trajectories but, here, at no checkpoint which "
                           "choice ranks first.")
    return notes


def _figures_section(figures: dict[str, Any], base: Path, notes: dict[str, str]) -> list[str]:
    lines = ["## Figures", ""]
    for ties, p in figures["fig3"].items():
        lines += [f"Fig. 3, ties {ties}: mean policy correctness of the four conditions over "
                  f"behavioural transitions (95 % bootstrap band).{notes.get(ties, '')}", "",
                  f"![Fig. 3, ties {ties}]({_rel(p, base)})", ""]
    for key, text in (("pick_place", "Seven behaviours with shaping, with and without trace."),
                      ("discovery", "Time to the first completion of the sequence with shaping "
                       "and without (long runs, both tie-breaking rules)."),
                      ("high_failure", "High failure: T(λ) against SARSA(λ); the legend gives the "
                       "Mann–Whitney test of the final policy correctness.")):
        lines += [text, "", f"![{key}]({_rel(figures[key], base)})", ""]
    lines += ["Fig. 4 (a)–(f): value graphs. Each panel is one trial's value table, the median "
              "trial when the trials are ranked by policy correctness (then by robustness "
              "margin), so a condition in which most trials fail shows a failing trial; its "
              "caption gives how many trials are fully correct. Edges: symmetric, "
              "row-normalised adjacency, width by weight; edges of the rewarding sequence in "
              "red.", "", f"![Fig. 4]({_rel(figures['fig4'], base)})", ""]
    return lines
