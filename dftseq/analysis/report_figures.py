"""The reproduction report's figures: Fig. 3 curves per tie-breaking rule, the 7-behaviour
curves, time to first completion with and without shaping, high failure, and the six
value graphs of Fig. 4 (drawn with the run figures of :mod:`dftseq.analysis.figures`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dftseq.analysis import figures as F
from dftseq.analysis.report_experiments import Outcome
from dftseq.analysis.style import PALETTE, new_figure, save, style


def _curves(out: dict[str, Outcome], names: list[str], title: str, stem: str,
            fig_dir: Path) -> Path:
    sets = [F.CurveSet(out[n].condition.label, out[n].results.transitions,
                       out[n].results.policy_correctness) for n in names]
    return save(F.curves_figure(sets, title, faint=False), fig_dir, stem)[0]


def fig3(out: dict[str, Outcome], ties: str, fig_dir: Path) -> Path:
    names = [f"fig3_{s}_{d}_{ties}" for s in ("sh", "nosh") for d in (0.999, 0.996)]
    return _curves(out, names, f"Fig. 3: four behaviours, shaping x exploration decay "
                   f"(ties {ties})", f"fig3_ties_{ties}", fig_dir)


def pick_place(out: dict[str, Outcome], fig_dir: Path) -> Path:
    names = [f"pp_{k}_{t}" for k in ("tlearn", "sarsa") for t in ("trace", "notrace")]
    return _curves(out, names, "7 behaviours with shaping: with and without the trace",
                   "pick_place_shaping", fig_dir)


def high_failure(out: dict[str, Outcome], fig_dir: Path) -> Path:
    return _curves(out, ["hf_tlearn", "hf_sarsa"], "High failure (70 % at orient→reach and "
                   "reach→grab)", "high_failure", fig_dir)


def discovery(out: dict[str, Outcome], fig_dir: Path) -> Path:
    """Fraction of trials that completed the sequence at least once, against transitions."""
    names = ["pp_tlearn_trace", "pp_noshaping_long_random", "pp_noshaping_long_first"]
    fig = new_figure(6.4, 3.6)
    with style():
        ax = fig.add_subplot()
        for i, n in enumerate(names):
            o = out[n]
            d = np.sort(o.results.discovery_transition[o.discovered]).astype(float)
            horizon = float(o.condition.transitions)
            x = np.concatenate([[1.0], d, [horizon]])
            y = np.concatenate([[0.0], np.arange(1, d.size + 1), [d.size]]) / o.condition.trials
            ax.step(x, y, where="post", color=PALETTE[i], linewidth=1.6,
                    label=f"{o.condition.label}, {o.condition.trials} trials")
        ax.set_xscale("log")
        ax.set_xlim(left=100)
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("behavioural transitions (log scale)")
        ax.set_ylabel("fraction of trials that completed the sequence")
        ax.set_title("First completion of the 7-behaviour sequence, with and without shaping")
        ax.legend(loc="upper left", frameon=False, fontsize=7)
    return save(fig, fig_dir, "discovery_no_shaping")[0]


FIG4 = (
    ("a", "initial values (zeros)", "pp_tlearn_trace", 0),
    ("b", "SARSA(λ), shaping + trace, 20,000", "pp_sarsa_trace", 20_000),
    ("c", "T(λ), shaping + trace, 20,000", "pp_tlearn_trace", 20_000),
    ("d", "SARSA(λ), no shaping, 20,000", "pp_noshaping_sarsa_trace_random", 20_000),
    ("e", "SARSA(λ), high failure, 150,000", "hf_sarsa", 150_000),
    ("f", "T(λ), high failure, 150,000", "hf_tlearn", 150_000),
)


def fig4(out: dict[str, Outcome], fig_dir: Path) -> list[tuple[str, str, Path]]:
    """The six value graphs (mean table over trials); returns (letter, caption, png)."""
    paths = []
    for letter, caption, name, at in FIG4:
        o = out[name]
        values = (np.zeros_like(o.mean_values()) if at == 0 else o.mean_values(at))
        states, seq = o.names["states"], o.names["sequence"]
        fig = F.value_graph_figure(values, states, seq, f"({letter}) {caption}")
        paths.append((letter, caption, save(fig, fig_dir, f"fig4_{letter}")[0]))
    return paths
