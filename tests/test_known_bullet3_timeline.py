"""Known answers for the physics replay's timeline figure (``replay.timeline_png``, mutmut
survivors): the EB bars, the intention traces, the percept profile and their labels,
read from the figure's artists."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from test_known_bullet3_replay_demo import _timeline_world

from dftseq.bullet import replay as rp
from dftseq.bullet.replay import Recording


@pytest.fixture
def drawn(tmp_path, monkeypatch):
    figures = []
    monkeypatch.setattr(Figure, "savefig", lambda self, path: figures.append((self, path)))
    rec = Recording()
    rec.time = [1, 2, 3, 4]
    rec.nodes = [np.array([0.0, 1.0]), np.array([1.0, 0.0]), np.array([2.0, -1.0]),
                 np.array([0.5, 0.5])]
    rec.profile = [np.arange(8.0), np.ones(8), np.zeros(8), np.ones(8)]
    rec.timeline = [(0, 1, 2, 0, 0, 2, 0), (0, 2, 0, 1, 2, 6, 1)]
    rec.deposited = True
    rp.timeline_png(_timeline_world(), rec, tmp_path / "t.png")
    [(fig, path)] = figures
    assert path == tmp_path / "t.png"
    return fig, rec


def test_the_figure_and_its_bars(drawn):
    fig, _ = drawn
    assert tuple(fig.get_size_inches()) == (10.0, 7.0) and fig.dpi == 100
    ax1, ax2, ax3 = fig.axes
    bars = ax1.collections
    assert len(bars) == 2
    for bar, (x0, width, b, colour) in zip(bars, [(0.0, 1.0, 0, "#0072B2"),
                                                  (1.0, 2.0, 1, "#D55E00")], strict=True):
        [path] = bar.get_paths()
        (xmin, ymin), (xmax, ymax) = path.get_extents().get_points()
        assert (xmin, xmax) == pytest.approx((x0, x0 + width))
        assert (ymin, ymax) == pytest.approx((b - 0.38, b + 0.38))
        assert tuple(bar.get_facecolor()[0]) == to_rgba(colour)
    assert [t.get_text() for t in ax1.get_yticklabels()] == ["visual search", "reach"]
    assert list(ax1.get_yticks()) == [0, 1] and ax1.get_ylim() == (1.5, -0.5)
    assert ax1.get_title() == "greedy policy in physics: block deposited"


def test_a_replay_that_did_not_deposit_has_a_plain_title(tmp_path, monkeypatch):
    figures = []
    monkeypatch.setattr(Figure, "savefig", lambda self, path: figures.append(self))
    rec = Recording()
    rec.time, rec.nodes, rec.profile = [1, 2], [np.zeros(2), np.ones(2)], [np.zeros(3)] * 2
    rec.timeline, rec.deposited = [], False
    rp.timeline_png(_timeline_world(), rec, tmp_path / "t.png")
    assert figures[0].axes[0].get_title() == "greedy policy in physics"


def test_the_intention_traces(drawn):
    fig, rec = drawn
    ax2 = fig.axes[1]
    traces, zero = ax2.lines[:2], ax2.lines[2]
    t = [0.5, 1.0, 1.5, 2.0]                                       # time x tick_dt 0.5
    for k, line in enumerate(traces):
        assert list(line.get_xdata()) == t
        assert list(line.get_ydata()) == [n[k] for n in rec.nodes]
        assert (line.get_linewidth(), line.get_linestyle()) == (0.9, "-")
    assert [line.get_label() for line in traces] == ["visual search", "reach"]
    assert list(zero.get_ydata()) == [0.0, 0.0] and zero.get_color() == "k"
    assert (zero.get_linewidth(), zero.get_linestyle()) == (0.5, ":")
    assert ax2.get_ylabel() == "intention u"
    lo, hi = -1.15, 2.15                   # data -1..2 with matplotlib's 5 % margins
    assert ax2.get_ylim() == pytest.approx((lo, hi + 0.2 * (hi - lo) * 1))  # one legend row
    legend = ax2.get_legend()
    assert [t.get_text() for t in legend.get_texts()] == ["visual search", "reach"]
    assert legend._ncols == 4 and legend.get_frame_on() is False
    assert legend.get_texts()[0].get_fontsize() == 6


def test_the_percept_profile(drawn):
    fig, rec = drawn
    ax3 = fig.axes[2]
    [image] = ax3.get_images()
    np.testing.assert_array_equal(image.get_array(), np.array(rec.profile).T)
    assert image.get_extent() == [0.5, 2.0, 0, 8]
    assert image.origin == "lower" and image.get_cmap().name == "viridis"
    assert ax3.get_ylabel() == "image column" and ax3.get_xlabel() == "simulated time (s)"
    assert ax3.get_title() == "perceptual field output, max over hue"
    assert ax3.title.get_fontsize() == 9
    assert fig.axes[0].get_shared_x_axes().joined(fig.axes[0], ax3)
