"""Neural-dynamics figures from data.h5 ``fields/``: the paper's Fig. 5 and field plots.

Fig. 5 shows which elementary behaviour is active when, during exploration (left) and while
performing the learned rewarding sequence (right). :func:`timeline_figure` draws it from the EB
timeline records (one bar per attempt, coloured by how it ended) with the intention and
CoS/CoD node activations underneath when they were logged for that window.
:func:`field_snapshot_figure` and :func:`space_time_figure` draw logged 1D/2D fields.
Every function takes plain arrays; :func:`plot_fields` reads a run directory and writes
PNG + SVG (byte-stable, see :mod:`dftseq.analysis.style`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from dftseq.analysis.names import task_title
from dftseq.analysis.style import OUTCOME_COLOURS, PALETTE, Output, new_figure, save, style
from dftseq.record import dims

EXPLORATION_ATTEMPTS = 14


@dataclass
class FieldData:
    """Arrays of data.h5 ``fields/`` (see :class:`dftseq.behavior.fieldlog.FieldLog`)."""

    time: np.ndarray
    trial: np.ndarray
    nodes: dict[str, np.ndarray]
    timeline: dict[str, np.ndarray]
    fields: dict[str, np.ndarray] = field(default_factory=dict)
    behaviours: list[str] = field(default_factory=list)
    states: list[str] = field(default_factory=list)
    outcomes: list[str] = field(default_factory=lambda: list(OUTCOME_COLOURS))


def _strings(v: object) -> list[str]:
    """HDF5 string attribute(s) as a list of str."""
    return [x.decode() if isinstance(x, bytes) else str(x) for x in np.atleast_1d(v)]


def read_fields(path: str | Path) -> FieldData | None:
    """Read ``fields/`` of a data.h5 file (or a run directory); None if nothing was logged."""
    path = Path(path)
    if path.is_dir():
        path = path / "data.h5"
    with h5py.File(path, "r") as f:
        if "fields" not in f or "time" not in f["fields"]:
            return None
        g = f["fields"]

        def group(name: str) -> dict[str, np.ndarray]:  # timeline/attempt_trial -> trial
            return ({dims.logical_name(k): g[name][k][()] for k in g[name]} if name in g
                    else {})

        attrs = dict(g.attrs)
        return FieldData(
            time=g["time"][()], trial=g[dims.find_series(g, "trial") or "trial"][()],
            nodes=group("nodes"),
            timeline=group("timeline"), fields=group("fields"),
            behaviours=_strings(attrs.get("behaviours", [])),
            states=_strings(attrs.get("states", [])),
            outcomes=_strings(attrs.get("outcomes", list(OUTCOME_COLOURS))),
        )


def last_sequence(timeline: dict[str, np.ndarray], trial: int,
                  sequence: Sequence[int]) -> np.ndarray | None:
    """Row indices of the trial's last attempts that performed ``sequence`` successfully
    (None if it never did)."""
    rows = np.flatnonzero(timeline["trial"] == trial)
    beh, ok = timeline["behaviour"][rows], timeline["outcome"][rows] == 0
    L = len(sequence)
    for end in range(rows.size - 1, L - 2, -1):
        window = slice(end - L + 1, end + 1)
        if np.all(ok[window]) and np.array_equal(beh[window], sequence):
            return rows[window]
    return None


def _bars(ax: Axes, timeline: dict[str, np.ndarray], rows: np.ndarray, behaviours: Sequence[str],
          outcomes: Sequence[str], t0: int) -> None:
    """One bar per attempt in ``rows`` on its behaviour's line, coloured by its outcome."""
    for r in rows:
        b, name = int(timeline["behaviour"][r]), outcomes[int(timeline["outcome"][r])]
        start, end = int(timeline["start"][r]) - t0, int(timeline["end"][r]) - t0
        ax.broken_barh([(start, max(end - start, 1))], (b - 0.38, 0.76),
                       facecolors=OUTCOME_COLOURS.get(name, "grey"), edgecolor="none")
    ax.set_yticks(range(len(behaviours)), [n.replace("_", " ") for n in behaviours])
    ax.set_ylim(len(behaviours) - 0.5, -0.5)


LINESTYLES = ("-", "--", ":")  # past the palette's colours (more EBs than colours: bound EBs)


def _traces(ax: Axes, data: FieldData, trial: int, t0: int, t1: int, kind: str) -> bool:
    """Every EB's ``kind`` node (intention, cos) over [t0, t1]; False if none was logged."""
    sel = (data.trial == trial) & (data.time >= t0) & (data.time <= t1)
    if not sel.any():
        return False
    t = data.time[sel] - t0
    for i, b in enumerate(data.behaviours):
        u = data.nodes.get(f"{b}.{kind}")
        if u is not None:
            ax.plot(t, u[sel], color=PALETTE[i % len(PALETTE)], linewidth=0.9,
                    linestyle=LINESTYLES[i // len(PALETTE) % len(LINESTYLES)],
                    label=b.replace("_", " "))
    ax.axhline(0.0, color="black", linewidth=0.5, linestyle=":")
    ax.set_ylabel(f"{'CoS' if kind == 'cos' else kind} node\nactivation u")
    return True


def timeline_figure(data: FieldData, trial: int, sequence: Sequence[int] | None = None,
                    n_explore: int = EXPLORATION_ATTEMPTS, title: str = "") -> Figure:
    """Fig. 5: EB activity during exploration (first attempts) and the learned sequence (its
    last successful performance; the last attempts, titled as such, if there is none)."""
    tl = data.timeline
    rows = np.flatnonzero(tl["trial"] == trial)
    if rows.size == 0:
        raise ValueError(f"trial {trial} has no timeline records")
    explore = rows[:n_explore]
    exploit = last_sequence(tl, trial, sequence) if sequence is not None else None
    label = "learned sequence"
    if exploit is None:  # say so rather than label the last attempts as the learned sequence
        exploit = rows[-(len(sequence) if sequence is not None else n_explore):]
        label = "last attempts (sequence not performed)"
    windows = [("exploration", explore), (label, exploit)]
    fig = new_figure(11.0, 6.2)
    with style():
        axes = fig.subplots(3, 2, sharex="col", gridspec_kw={"height_ratios": [2.2, 1, 1]})
        for col, (label, sel) in enumerate(windows):
            t0, t1 = int(tl["start"][sel].min()), int(tl["end"][sel].max())
            ax = axes[0, col]
            _bars(ax, tl, sel, data.behaviours, data.outcomes, t0)
            first, last = int(tl["transition"][sel[0]]), int(tl["transition"][sel[-1]])
            ax.set_title(f"{label}: transitions {first:,}–{last:,}")
            if col == 1:
                ax.set_yticklabels([])
            for row, kind in ((1, "intention"), (2, "cos")):
                if not _traces(axes[row, col], data, trial, t0, t1, kind):
                    axes[row, col].text(0.5, 0.5, "activations not logged here",
                                        transform=axes[row, col].transAxes, ha="center")
            axes[2, col].set_xlabel(f"time steps after step {t0:,}" if t0 else "time step")
            axes[0, col].set_xlim(0, t1 - t0)
        handles = [Patch(color=c, label=n) for n, c in OUTCOME_COLOURS.items()]
        fig.legend(handles=handles, loc="outside right upper", fontsize=7, frameon=False,
                   title="attempt ended by", title_fontsize=7)  # beside the bars
        named = [ln for ln in axes[1, 1].get_lines() if not ln.get_label().startswith("_")]
        if named:  # outside the axes: it would cover the activations
            fig.legend(handles=named, loc="outside right lower", fontsize=7, frameon=False,
                       title="node of", title_fontsize=7)
        fig.suptitle(title or f"elementary behaviours over time, trial {trial}")
    return fig


def field_snapshot_figure(frame: np.ndarray, title: str, xlabel: str = "position",
                          ylabel: str = "feature") -> Figure:
    """One 1D (line) or 2D (image) field activation."""
    fig = new_figure(5.5, 3.4)
    with style():
        ax = fig.add_subplot()
        if frame.ndim == 1:
            ax.plot(frame, color=PALETTE[0])
            ax.axhline(0.0, color="black", linewidth=0.5, linestyle=":")
            ax.set_ylabel("activation u")
        else:
            im = ax.imshow(frame, aspect="auto", origin="lower", cmap="viridis")
            fig.colorbar(im, ax=ax, label="activation u")
            ax.set_ylabel(ylabel)
        ax.set_xlabel(xlabel)
        ax.set_title(title)
    return fig


def space_time_figure(frames: np.ndarray, time: np.ndarray, title: str,
                      xlabel: str = "position") -> Figure:
    """A field over time: 1D frames (N, n) as an image; 2D frames reduced by max over axis 1."""
    frames = np.asarray(frames)
    if frames.ndim == 3:
        frames = frames.max(axis=1)
    fig = new_figure(6.4, 3.6)
    with style():
        ax = fig.add_subplot()
        extent = (-0.5, frames.shape[1] - 0.5, float(time[0]), float(time[-1]))
        im = ax.imshow(frames, aspect="auto", origin="lower", cmap="viridis", extent=extent,
                       interpolation="nearest")
        fig.colorbar(im, ax=ax, label="activation u")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("time step")
        ax.set_title(title)
    return fig


def plot_fields(run, out: Path, output: Output | None = None) -> list[Path]:
    """Fig. 5 for each logged trial, and snapshot + space-time plots of every logged field."""
    data = read_fields(Path(run.path))
    if data is None or not data.timeline:
        return []
    names = getattr(run, "names", {}) or {}
    seq_names = list(names.get("sequence", []))
    sequence = [data.behaviours.index(n) for n in seq_names if n in data.behaviours] or None
    paths: list[Path] = []
    for trial in np.unique(data.timeline["trial"]):
        fig = timeline_figure(data, int(trial), sequence,
                              title=f"{task_title(str(getattr(run, 'task', '')))}: "
                                    f"elementary behaviours, trial {int(trial)}")
        paths += save(fig, out, f"timeline_trial{int(trial)}", output)
    for name, frames in data.fields.items():
        if frames.shape[0] == 0:
            continue
        stem = name.replace("/", "_").replace(".", "_")
        last = int(np.argmax(np.max(frames.reshape(frames.shape[0], -1), axis=1)))
        paths += save(field_snapshot_figure(frames[last], f"{name} at its strongest peak"),
                      out, f"field_{stem}_snapshot", output)
        paths += save(space_time_figure(frames, data.time[: frames.shape[0]],
                                        f"{name} over time"), out, f"field_{stem}_spacetime",
                      output)
    return paths
