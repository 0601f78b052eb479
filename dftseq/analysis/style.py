"""Headless, byte-stable figure output: PNG, SVG and PDF from matplotlib's OO API (no pyplot).

SVGs get a fixed hash salt and no date, PNGs no software tag, PDFs no creation date or
producer, so the same data gives byte-identical files on every run
(reference/runs-cli-hdf5.md, sec. 7). Which formats and the PNG resolution are an
:class:`Output` (``dftseq plot --format png,svg,pdf --dpi 300``).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import matplotlib
from matplotlib.axis import Axis
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter

from dftseq.errors import UserError

RC = {
    "svg.hashsalt": "dftseq",
    "svg.fonttype": "none",
    "pdf.fonttype": 42,  # TrueType: text stays text in the PDF
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "figure.dpi": 100,
}
DPI = 300
FORMATS = ("png", "svg")
KNOWN_FORMATS = ("png", "svg", "pdf")
METADATA = {"png": {"Software": None}, "svg": {"Date": None},
            "pdf": {"CreationDate": None, "Producer": None, "Creator": None}}
PALETTE = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2")


@dataclass(frozen=True)
class Output:
    """Which files a figure is written as: formats (in order) and the PNG resolution."""

    formats: tuple[str, ...] = FORMATS
    dpi: int = DPI

    @classmethod
    def parse(cls, formats: str | None, dpi: int | None) -> Output:
        """From ``--format png,svg,pdf`` and ``--dpi`` as typed (errors name the option)."""
        fmts = FORMATS if formats is None else tuple(
            f.strip().lower().lstrip(".") for f in formats.split(",") if f.strip())
        bad = [f for f in fmts if f not in KNOWN_FORMATS]
        if bad or not fmts:
            raise UserError(f"--format {formats}: unknown format {bad[0]!r}" if bad
                            else f"--format {formats!r}: no format given",
                            hint="a comma-separated list of " + ", ".join(KNOWN_FORMATS))
        if dpi is not None and not 10 <= dpi <= 2400:
            raise UserError(f"--dpi {dpi}: expected a resolution from 10 to 2400")
        return cls(tuple(dict.fromkeys(fmts)), DPI if dpi is None else int(dpi))


@contextmanager
def style() -> Iterator[None]:
    """The rc settings every dftseq figure is drawn and saved under."""
    with matplotlib.rc_context(RC):
        yield


def save(fig: Figure, out_dir: Path, stem: str, output: Output | None = None) -> list[Path]:
    """Write ``out_dir/stem.<format>`` for each format (byte-stable); returns the paths."""
    output = output or Output()
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    with style():
        for fmt in output.formats:
            path = out_dir / f"{stem}.{fmt}"
            fig.savefig(path, format=fmt, dpi=output.dpi, metadata=METADATA[fmt],
                        bbox_inches=None)
            paths.append(path)
            fig.set_layout_engine("none")  # the layout is done: keep it for the next format
    return paths


def new_figure(width: float, height: float) -> Figure:
    """A figure detached from any pyplot state (garbage-collected when dropped)."""
    with style():
        return Figure(figsize=(width, height), layout="constrained")


def number(x: float, decimals: int = 0) -> str:
    """A tick or cell label with thousands separators and no exponent: ``140,000``."""
    return f"{x:,.{decimals}f}"


def thousands(*axes: Axis) -> None:
    """Label the major ticks of each axis ``20,000`` rather than ``20000`` or ``2e4``."""
    for axis in axes:
        axis.set_major_formatter(FuncFormatter(lambda x, _pos: f"{x:,.0f}"))


def first_existing(paths: Sequence[Path], prefer: str = "png") -> Path:
    """The file to link in Markdown: the PNG if one was written, else the first file."""
    return next((p for p in paths if p.suffix == f".{prefer}"), paths[0])
