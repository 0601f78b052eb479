"""The run figures: policy-correctness curve (paper Fig. 3), value graph (Fig. 4), value
heat map and discovery histogram. Each function takes plain arrays and returns a Figure.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from dftseq.analysis.stats import bootstrap_band
from dftseq.analysis.style import PALETTE, new_figure, style

MAX_FAINT_TRIALS = 100


@dataclass(frozen=True)
class CurveSet:
    """One learner's policy correctness (T, C) at checkpoint transitions (C,)."""

    label: str
    transitions: np.ndarray
    curves: np.ndarray


def _fmt_transitions(ax) -> None:
    ax.set_xlabel("behavioural transitions")
    ax.ticklabel_format(axis="x", style="plain")


def curves_figure(sets: Sequence[CurveSet], title: str, faint: bool = True) -> Figure:
    """Mean policy correctness with a 95 % bootstrap band per set; single trials faint."""
    fig = new_figure(6.4, 3.6)
    with style():
        ax = fig.add_subplot()
        for i, cs in enumerate(sets):
            color = PALETTE[i % len(PALETTE)]
            x, y = np.asarray(cs.transitions), np.asarray(cs.curves, dtype=np.float64)
            if y.size == 0:
                continue
            if faint:
                for row in y[:MAX_FAINT_TRIALS]:
                    ax.plot(x, row, color=color, alpha=0.08, linewidth=0.6)
            lo, hi = bootstrap_band(y)
            ax.fill_between(x, lo, hi, color=color, alpha=0.25, linewidth=0)
            ax.plot(x, y.mean(axis=0), color=color, linewidth=1.8,
                    label=f"{cs.label} (mean of {y.shape[0]}, 95 % CI)")
        ax.set_ylim(-0.02, 1.02)
        ax.set_ylabel("policy correctness")
        _fmt_transitions(ax)
        ax.set_title(title)
        ax.legend(loc="lower right", frameon=False)
    return fig


def adjacency(values: np.ndarray, n_states: int) -> np.ndarray:
    """Fig. 4's graph weights: the symmetric, row-normalised adjacency over stable states.

    ``values`` is T(s, s') (S, S) or Q(s, b) (S, B); Q's target b is state CoS(b) = b,
    so both become an (S, S) matrix W. Negative values count as 0. A = W + W^T, each row
    divided by its sum (rows of zeros stay zero).
    """
    w = np.zeros((n_states, n_states))
    k = min(values.shape[1], n_states)
    w[:, :k] = np.clip(values[:, :k], 0.0, None)
    np.fill_diagonal(w, 0.0)
    a = w + w.T
    sums = a.sum(axis=1, keepdims=True)
    return np.divide(a, sums, out=np.zeros_like(a), where=sums > 0)


def _short(name: str) -> str:
    return name.replace("_", "\n")


def value_graph_figure(values: np.ndarray, states: Sequence[str], sequence: Sequence[str],
                       title: str, min_weight: float = 0.02) -> Figure:
    """Nodes = stable states on a circle; edge width by the row-normalised weight.

    The edge weight between i and j is the mean of the two row-normalised directions;
    edges of the rewarding sequence (from the failure/start state on) are coloured.
    """
    n = len(states)
    a = adjacency(np.asarray(values, dtype=np.float64), n)
    weight = (a + a.T) / 2.0
    angle = np.pi / 2 - 2 * np.pi * np.arange(n) / n
    pos = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    chain = [states[-1], *sequence]
    on_path = {frozenset((chain[i], chain[i + 1])) for i in range(len(chain) - 1)}
    top = weight.max() if weight.max() > 0 else 1.0
    fig = new_figure(5.0, 5.0)
    with style():
        ax = fig.add_subplot()
        for i in range(n):
            for j in range(i + 1, n):
                if weight[i, j] < min_weight:
                    continue
                seq = frozenset((states[i], states[j])) in on_path
                ax.plot(*pos[[i, j]].T, color=PALETTE[1] if seq else "0.55",
                        linewidth=0.4 + 7.0 * weight[i, j] / top, alpha=0.9,
                        solid_capstyle="round", zorder=1)
        ax.scatter(pos[:, 0], pos[:, 1], s=1400, color="white", edgecolors="0.2", zorder=2)
        for (x, y), name in zip(pos, states, strict=True):
            ax.text(x, y, _short(name), ha="center", va="center", fontsize=6, zorder=3)
        ax.set_xlim(-1.35, 1.35)
        ax.set_ylim(-1.35, 1.35)
        ax.set_aspect("equal")
        ax.axis("off")
        ax.set_title(title)
    return fig


def value_heatmap_figure(values: np.ndarray, rows: Sequence[str], cols: Sequence[str],
                         title: str, value_name: str) -> Figure:
    """Heat map of a mean value table with state / target names and annotated cells."""
    v = np.asarray(values, dtype=np.float64)
    fig = new_figure(1.6 + 0.62 * len(cols), 1.3 + 0.45 * len(rows))
    with style():
        ax = fig.add_subplot()
        lim = float(np.nanmax(np.abs(v))) if v.size and np.isfinite(v).any() else 1.0
        lim = lim or 1.0
        negative = bool((v < 0).any())
        im = ax.imshow(v, cmap="RdBu_r" if negative else "viridis",
                       vmin=-lim if negative else 0.0, vmax=lim, aspect="auto")
        ax.set_xticks(range(len(cols)), [c.replace("_", " ") for c in cols], rotation=40,
                      ha="right")
        ax.set_yticks(range(len(rows)), [r.replace("_", " ") for r in rows])
        ax.set_xlabel("target (next stable state)" if value_name.startswith("T")
                      else "behaviour")
        ax.set_ylabel("stable state")
        if v.size <= 144:
            for (i, j), val in np.ndenumerate(v):
                ax.text(j, i, f"{val:.2g}", ha="center", va="center", fontsize=6,
                        color="white" if (not negative and val < 0.5 * lim) else "black")
        fig.colorbar(im, ax=ax, label=value_name, shrink=0.8)
        ax.set_title(title)
        ax.spines[:].set_visible(False)
    return fig


def discovery_histogram_figure(discovery: np.ndarray, total: int, title: str) -> Figure:
    """Histogram of the transitions at which each trial first completed the sequence."""
    d = np.asarray(discovery)
    found = d[d >= 0]
    fig = new_figure(5.2, 3.2)
    with style():
        ax = fig.add_subplot()
        bins = np.linspace(0, max(int(total), 1), 31)
        ax.hist(found, bins=bins, color=PALETTE[0], edgecolor="white", linewidth=0.5)
        never = int((d < 0).sum())
        text = f"{len(found)} of {len(d)} trials discovered the sequence"
        if len(found):
            text += f"\nmedian {np.median(found):,.0f} transitions"
        if never:
            text += f"\n{never} never did"
        ax.text(0.98, 0.95, text, transform=ax.transAxes, ha="right", va="top")
        ax.set_ylabel("trials")
        _fmt_transitions(ax)
        ax.set_xlim(0, max(int(total), 1))
        ax.set_title(title)
    return fig
