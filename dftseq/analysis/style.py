"""Headless, byte-stable figure output: PNG + SVG from matplotlib's OO API (no pyplot).

SVGs get a fixed hash salt and no date, PNGs no software tag, so the same data gives
byte-identical files on every run (reference/runs-cli-hdf5.md, sec. 7).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import matplotlib
from matplotlib.figure import Figure

RC = {
    "svg.hashsalt": "dftseq",
    "svg.fonttype": "none",
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "figure.dpi": 100,
}
DPI = 150
FORMATS = ("png", "svg")
PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2")


@contextmanager
def style() -> Iterator[None]:
    """The rc settings every dftseq figure is drawn and saved under."""
    with matplotlib.rc_context(RC):
        yield


def save(fig: Figure, out_dir: Path, stem: str) -> list[Path]:
    """Write ``out_dir/stem.png`` and ``.svg`` (byte-stable); returns the paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    with style():
        for fmt in FORMATS:
            path = out_dir / f"{stem}.{fmt}"
            meta = {"Software": None} if fmt == "png" else {"Date": None}
            fig.savefig(path, format=fmt, dpi=DPI, metadata=meta, bbox_inches=None)
            paths.append(path)
            fig.set_layout_engine("none")  # the layout is done: keep it for the next format
    return paths


def new_figure(width: float, height: float) -> Figure:
    """A figure detached from any pyplot state (garbage-collected when dropped)."""
    with style():
        return Figure(figsize=(width, height), layout="constrained")
