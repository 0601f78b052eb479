"""One look for every dftseq figure, and headless, byte-stable output (no pyplot).

Colours come from the Okabe–Ito palette (safe for the common colour-vision deficiencies):
one colour per learner everywhere (:data:`LEARNER_COLOURS`, :func:`learner_colour`), and
behaviour outcomes in blue / vermillion / yellow, never green against red. Draw inside
:func:`style` (or call :func:`apply_style` on a finished figure) so fonts and spines agree.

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
from matplotlib.axes import Axes
from matplotlib.axis import Axis
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter, MaxNLocator

from dftseq.analysis.names import learner_name
from dftseq.errors import UserError

#: Okabe & Ito (2008), "Color Universal Design": eight colours told apart with any common
#: colour-vision deficiency
OKABE_ITO = {"black": "#000000", "orange": "#E69F00", "sky_blue": "#56B4E9",
             "bluish_green": "#009E73", "yellow": "#F0E442", "blue": "#0072B2",
             "vermillion": "#D55E00", "reddish_purple": "#CC79A7"}
_O = OKABE_ITO
#: series colours in order (conditions, sweep groups, fields); learners use LEARNER_COLOURS
PALETTE = (_O["blue"], _O["vermillion"], _O["bluish_green"], _O["reddish_purple"],
           _O["orange"], _O["sky_blue"], _O["black"])
#: series that are not learners (conditions of one learner): colours no learner uses
CONDITION_PALETTE = (_O["orange"], _O["sky_blue"], _O["reddish_purple"], _O["black"],
                     _O["yellow"])
#: the one colour of each learner, in every figure (compare, plot, reproduce, studies)
LEARNER_COLOURS = {"tlearn": _O["blue"], "sarsa": _O["vermillion"],
                   "qlambda": _O["bluish_green"], "dqn": _O["reddish_purple"],
                   "ppo": _O["black"]}
#: an EB's outcome in timelines: success is blue, the failures vermillion and yellow-orange
OUTCOME_COLOURS = {"success": _O["blue"], "timer": _O["vermillion"],
                   "precondition": _O["orange"]}
OTHER_COLOUR = "0.6"  # anything not in a mapping: mid grey

RC = {
    "svg.hashsalt": "dftseq",
    "svg.fonttype": "none",
    "pdf.fonttype": 42,  # TrueType: text stays text in the PDF
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "figure.dpi": 100,
    "legend.frameon": False,
    "legend.fontsize": 7,
    "axes.prop_cycle": matplotlib.cycler(color=list(PALETTE)),
}
DPI = 300
FORMATS = ("png", "svg")
KNOWN_FORMATS = ("png", "svg", "pdf")
METADATA = {"png": {"Software": None}, "svg": {"Date": None},
            "pdf": {"CreationDate": None, "Producer": None, "Creator": None}}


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


def learner_colour(kind: str) -> str:
    """The colour of learner ``kind`` (``tlearn``, ``sarsa``, ``qlambda``, the deep baselines
    ``dqn`` and ``ppo``); grey if unknown."""
    return LEARNER_COLOURS.get(kind, OTHER_COLOUR)


def learner_label(kind: str, lam: float | None = None) -> str:
    """The learner as figures and tables for people write it: ``T(λ)``, ``SARSA(0)``."""
    return learner_name(kind, lam)


def apply_style(target: Figure | Axes) -> None:
    """Give a figure (all its axes) or one axes the dftseq look after the fact: no top or
    right spine, RC font sizes, frameless legends. Idempotent."""
    axes = target.get_axes() if isinstance(target, Figure) else [target]
    for ax in axes:
        for side in ("top", "right"):
            ax.spines[side].set_visible(False)
        for side in ("left", "bottom"):
            ax.spines[side].set_visible(True)
        ax.title.set_fontsize(RC["axes.titlesize"])
        ax.xaxis.label.set_fontsize(RC["font.size"])
        ax.yaxis.label.set_fontsize(RC["font.size"])
        ax.tick_params(labelsize=RC["font.size"] - 1)
        legend = ax.get_legend()
        if legend is not None:
            legend.set_frame_on(False)
            for text in legend.get_texts():
                text.set_fontsize(RC["legend.fontsize"])


def integer_ticks(*axes: Axis) -> None:
    """Ticks at whole numbers only (counts of trials, seeds, behaviours)."""
    for axis in axes:
        axis.set_major_locator(MaxNLocator(integer=True))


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
