"""The run figures: policy-correctness curve (paper Fig. 3), value graph (Fig. 4), value
heat map and discovery histogram. Each function takes plain arrays and returns a Figure.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import Normalize, SymLogNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, NullLocator

from dftseq.analysis.names import state_label
from dftseq.analysis.stats import bootstrap_band
from dftseq.analysis.style import (
    OKABE_ITO,
    OTHER_COLOUR,
    PALETTE,
    integer_ticks,
    new_figure,
    style,
    thousands,
)

MAX_FAINT_TRIALS = 100
SEQUENCE_COLOUR = OKABE_ITO["black"]  # not a learner colour: the graph is of one learner
PC_LABEL = "policy correctness\n(fraction of decision states\nwith the correct greedy choice)"
FAINT_ALPHA = 0.08
NEAR = 0.02  # mean curves this close everywhere: the later one dashed, so neither hides
LEGEND_WEIGHTS = (0.1, 0.25, 0.5)


@dataclass(frozen=True)
class CurveSet:
    """One learner's policy correctness (T, C) at checkpoint transitions (C,)."""

    label: str
    transitions: np.ndarray
    curves: np.ndarray
    colour: str | None = None  # the learner's (style.learner_colour); else by position
    linestyle: str = "-"  # e.g. dashed for a variant of the same learner


def _fmt_transitions(ax: Axes) -> None:
    ax.set_xlabel("behavioural transitions")
    thousands(ax.xaxis)


def curves_figure(sets: Sequence[CurveSet], title: str, faint: bool = True,
                  note: str | None = None) -> Figure:
    """Mean policy correctness with a 95 % bootstrap band per set; single trials faint.

    The legend (with ``note``, e.g. a test's result, as its title) sits under the axes,
    off the data; its "single trials" swatch is drawn like the faint lines.
    """
    fig = new_figure(6.8, 4.6)
    with style():
        ax = fig.add_subplot()
        means: list[np.ndarray] = []
        colours: list[str] = []
        for i, cs in enumerate(sets):
            color = cs.colour or PALETTE[i % len(PALETTE)]
            x, y = np.asarray(cs.transitions), np.asarray(cs.curves, dtype=np.float64)
            if y.size == 0:
                continue
            colours.append(color)
            if faint:
                for row in y[:MAX_FAINT_TRIALS]:
                    ax.plot(x, row, color=color, alpha=FAINT_ALPHA, linewidth=0.6)
            lo, hi = bootstrap_band(y)
            ax.fill_between(x, lo, hi, color=color, alpha=0.25, linewidth=0)
            mean = y.mean(axis=0)
            same = next((j for j, m in enumerate(means) if np.array_equal(m, mean)), None)
            near = next((j for j, m in enumerate(means) if m.shape == mean.shape
                         and np.max(np.abs(m - mean)) <= NEAR), None) if same is None else None
            means.append(mean)
            label = f"{cs.label} (mean of {y.shape[0]:,}, 95 % CI)"
            if same is not None:  # a line that would hide an earlier one: dashed, on top
                label += f"\n  identical to {sets[same].label}"
            elif near is not None:
                label += f"\n  within {NEAR:g} of {sets[near].label} everywhere"
                same = near
            ax.plot(x, mean, color=color, linewidth=1.8, label=label, zorder=3 + i,
                    linestyle=cs.linestyle if same is None else (0, (3, 3)))
        if faint and colours:  # the swatch as the faint lines look (a few stacked)
            ax.plot([], [], color=colours[0], alpha=min(1.0, 4 * FAINT_ALPHA),
                    linewidth=0.6, label=f"single trials (up to {MAX_FAINT_TRIALS} each)")
        ax.set_ylim(-0.02, 1.02)
        ax.set_ylabel(PC_LABEL)
        _fmt_transitions(ax)
        ax.set_title(title)
        entries = len(ax.get_legend_handles_labels()[1])
        fig.legend(loc="outside lower center", frameon=False, title=note, title_fontsize=7,
                   fontsize=7, ncols=1 if entries <= 2 else 2)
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


def edge_weights(values: np.ndarray, n_states: int) -> np.ndarray:
    """Edge weight between i and j in [0, 1]: the mean of the two row-normalised directions."""
    a = adjacency(np.asarray(values, dtype=np.float64), n_states)
    return (a + a.T) / 2.0


def _edge_width(weight: float) -> float:
    return 0.3 + 10.0 * weight


def _node_label(name: str, start: bool) -> str:
    label = state_label(name).replace(" ", "\n")
    return f"{label}\n(start)" if start else label


def draw_value_graph(ax: Axes, values: np.ndarray, states: Sequence[str],
                     sequence: Sequence[str], title: str, min_weight: float = 0.02) -> None:
    """Nodes = stable states on a circle (the last one, failure, is the start state); edge
    width by weight (:func:`edge_weights`, the same scale in every panel); edges of the
    rewarding sequence in black."""
    n = len(states)
    weight = edge_weights(values, n)
    angle = np.pi / 2 - 2 * np.pi * np.arange(n) / n
    pos = np.stack([np.cos(angle), np.sin(angle)], axis=1)
    chain = [states[-1], *sequence]
    on_path = {frozenset((chain[i], chain[i + 1])) for i in range(len(chain) - 1)}
    for i in range(n):
        for j in range(i + 1, n):
            if weight[i, j] < min_weight:
                continue
            seq = frozenset((states[i], states[j])) in on_path
            ax.plot(*pos[[i, j]].T, color=SEQUENCE_COLOUR if seq else OTHER_COLOUR,
                    linewidth=_edge_width(weight[i, j]), alpha=0.9, solid_capstyle="round",
                    zorder=1)
    ax.scatter(pos[:, 0], pos[:, 1], s=1400, color="white", edgecolors="0.2", zorder=2)
    for k, ((x, y), name) in enumerate(zip(pos, states, strict=True)):
        ax.text(x, y, _node_label(name, k == n - 1), ha="center", va="center", fontsize=6,
                zorder=3)
    ax.set_xlim(-1.3, 1.3)
    ax.set_ylim(-1.3, 1.3)
    ax.set_aspect("equal")
    ax.axis("off")
    ax.set_title(title, fontsize=9)


def value_graph_legend(fig: Figure, ncols: int = 3, min_weight: float = 0.02) -> None:
    """Legend of the value graph's encodings: edge colour and edge width."""
    handles = [Line2D([], [], color=SEQUENCE_COLOUR, linewidth=3,
                      label="transition of the rewarding sequence"),
               Line2D([], [], color=OTHER_COLOUR, linewidth=3, label="any other transition")]
    handles += [Line2D([], [], color="0.35", linewidth=_edge_width(w),
                       label=f"edge weight {w:g}") for w in LEGEND_WEIGHTS]
    fig.legend(handles=handles, loc="outside lower center", ncols=ncols, frameon=False,
               fontsize=7, title=f"edge weight: symmetric, row-normalised value (weights "
               f"< {min_weight:g} not drawn)", title_fontsize=7)


def value_graph_figure(panels: Sequence[tuple[np.ndarray, str]], states: Sequence[str],
                       sequence: Sequence[str], title: str) -> Figure:
    """One value graph per (values, subtitle) panel, side by side, with one legend."""
    n = max(len(panels), 1)
    fig = new_figure(max(5.6, 4.2 * n + 0.6), 5.8)
    with style():
        axes = fig.subplots(1, n, squeeze=False)[0]
        for ax, (values, subtitle) in zip(axes, panels, strict=False):  # no panel: one blank
            draw_value_graph(ax, values, states, sequence, subtitle)
        value_graph_legend(fig, ncols=3 if n > 1 else 2)
        fig.suptitle(title)
    return fig


def cell_text(v: float) -> str:
    """A heat-map cell: ``1,234``, ``12.3``, ``0.52``, ``<0.01``; never an exponent."""
    a = abs(v)
    if v == 0:
        return "0"
    if a >= 100:
        return f"{v:,.0f}"
    if a >= 10:
        return f"{v:.1f}"
    if a >= 0.01:
        return f"{v:.2f}"
    return "<0.01" if v > 0 else ">-0.01"


def heatmap_norm(v: np.ndarray) -> tuple[Normalize, list[float], bool]:
    """A symmetric-log colour scale up to the next power of ten, linear below a thousandth
    of it, so one large cell does not swamp the small ones; its colour-bar ticks (0 and
    powers of ten); whether it diverges (there are negatives)."""
    finite = v[np.isfinite(v)]
    lim = float(np.abs(finite).max()) if finite.size else 0.0
    top = 10.0 ** math.ceil(math.log10(lim)) if lim > 0 else 1.0
    negative = bool((finite < 0).any())
    norm = SymLogNorm(linthresh=top / 1000.0, linscale=0.5, vmin=-top if negative else 0.0,
                      vmax=top, base=10)
    powers = [top / 10.0 ** k for k in range(3)][::-1]
    ticks = [*(-p for p in powers[::-1])] if negative else []
    return norm, [*ticks, 0.0, *powers], negative


def value_heatmap_figure(values: np.ndarray, rows: Sequence[str], cols: Sequence[str],
                         title: str, value_name: str) -> Figure:
    """Heat map of a mean value table with state / target names and annotated cells."""
    v = np.asarray(values, dtype=np.float64)
    fig = new_figure(2.0 + 0.62 * len(cols), 1.5 + 0.45 * len(rows))
    with style():
        ax = fig.add_subplot()
        norm, ticks, negative = heatmap_norm(v)
        cmap = "RdBu_r" if negative else "viridis"
        im = ax.imshow(v, cmap=cmap, norm=norm, aspect="auto")
        ax.set_xticks(range(len(cols)), [state_label(c) for c in cols], rotation=40,
                      ha="right")
        ax.set_yticks(range(len(rows)), [state_label(r) for r in rows])
        ax.set_xlabel("target (next stable state)" if value_name.startswith("T")
                      else "behaviour")
        ax.set_ylabel("stable state")
        if v.size <= 144:
            for (i, j), val in np.ndenumerate(v):
                dark = (not negative) and norm(val) < 0.6
                ax.text(j, i, cell_text(val), ha="center", va="center", fontsize=6,
                        color="white" if dark else "black")
        bar = fig.colorbar(im, ax=ax, shrink=0.8, ticks=ticks)
        bar.set_label(f"{value_name} (symmetric log scale)")
        bar.ax.yaxis.set_major_formatter(FuncFormatter(  # 1,000 (not 1e+03), 0.01
            lambda x, _p: f"{x:,.0f}" if abs(x) >= 1 else f"{x:.3g}"))
        bar.ax.yaxis.set_minor_locator(NullLocator())
        ax.set_title(title)
        ax.spines[:].set_visible(False)
    return fig


def discovery_histogram_figure(discovery: np.ndarray, total: int, title: str,
                               colour: str | None = None) -> Figure:
    """Histogram of the transitions at which each trial first completed the sequence
    (whole trials on the count axis; the summary beside the axes, off the bars)."""
    from matplotlib.patches import Patch

    d = np.asarray(discovery)
    found = d[d >= 0]
    fig = new_figure(6.4, 3.2)
    with style():
        ax = fig.add_subplot()
        bins = np.linspace(0, max(int(total), 1), 31)
        colour = colour or PALETTE[0]
        ax.hist(found, bins=bins, color=colour, edgecolor="white", linewidth=0.5)
        never = int((d < 0).sum())
        text = f"{len(found):,} of {len(d):,} trials\ndiscovered the sequence"
        if len(found):
            text += f"\nmedian {np.median(found):,.0f} transitions"
        if never:
            text += f"\n{never:,} never did"
        width = max(int(total), 1) / 30
        fig.legend(handles=[Patch(color=colour, label=f"trials per bin\n({width:,.0f} "
                                  "transitions)")], loc="outside right upper",
                   frameon=False, fontsize=7, title=text, title_fontsize=7,
                   alignment="left")
        ax.set_ylabel("trials")
        integer_ticks(ax.yaxis)
        ax.set_xlabel("transitions to discovery (first completed sequence)")
        thousands(ax.xaxis)
        ax.set_xlim(0, max(int(total), 1))
        ax.set_title(title)
    return fig
