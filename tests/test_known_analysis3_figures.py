"""Known answers for the run figures (``dftseq.analysis.figures``), the common look
(``style``) and the names (``names``): each figure's artists (titles, labels, line data,
colours, widths, limits, legend texts) on small arrays worked out by hand, the colour scale
and cell texts at their boundaries, and the ``--format``/``--dpi`` checks in the user's words."""

from __future__ import annotations

import math

import matplotlib
import numpy as np
import pytest
from matplotlib.colors import to_hex
from matplotlib.figure import Figure

from dftseq.analysis import figures as F
from dftseq.analysis import names as N
from dftseq.analysis import style as S
from dftseq.errors import UserError

BLUE, VERMILLION, GREEN, PURPLE = "#0072B2", "#D55E00", "#009E73", "#CC79A7"


def hx(colour) -> str:
    """A colour as upper-case hex (matplotlib gives lower case)."""
    return to_hex(colour).upper()


# ----------------------------------------------------------------------------- names
def test_names():
    assert N.learner_name("tlearn") == "T(λ)" and N.learner_name("sarsa") == "SARSA(λ)"
    assert N.learner_name("qlambda") == "Q(λ)" and N.learner_name("dqn") == "dqn"
    assert N.learner_name("sarsa", 0) == "SARSA(0)" and N.learner_name("tlearn", 0.0) == "T(0)"
    assert N.learner_name("tlearn", 0.5) == "T(λ)" and N.learner_name("ppo", 0) == "ppo"
    assert N.task_title("pick_place") == "Pick and place (7 behaviours)"
    assert N.task_title("pick_place_high_failure") == "Pick and place, high failure"
    assert N.task_title("four_behaviors") == "Four behaviours"
    assert N.task_title("pick_place_neural") == "Pick and place, neural agent"
    assert N.task_title("pick_place_bullet") == "Pick and place, youBot in physics"
    assert N.task_title("pick_place_bullet_calibrated") == ("Pick and place, failure rates from "
                                                            "physics")
    assert N.task_title("my_own_task") == "My own task"
    assert N.task_title("") == "" and N.task_title("x") == "X"
    assert N.state_label("close_gripper_now") == "close gripper now"


# ----------------------------------------------------------------------------- style
def test_style_constants():
    assert S.PALETTE == (BLUE, VERMILLION, GREEN, PURPLE, "#E69F00", "#56B4E9", "#000000")
    assert S.CONDITION_PALETTE == ("#E69F00", "#56B4E9", PURPLE, "#000000", "#F0E442")
    assert S.LEARNER_COLOURS == {"tlearn": BLUE, "sarsa": VERMILLION, "qlambda": GREEN,
                                 "dqn": PURPLE, "ppo": "#000000"}
    assert S.OUTCOME_COLOURS == {"success": BLUE, "timer": VERMILLION,
                                 "precondition": "#E69F00"}
    assert S.OTHER_COLOUR == "0.6" and S.DPI == 300 and S.FORMATS == ("png", "svg")
    assert S.KNOWN_FORMATS == ("png", "svg", "pdf")
    assert S.METADATA == {"png": {"Software": None}, "svg": {"Date": None},
                          "pdf": {"CreationDate": None, "Producer": None, "Creator": None}}
    assert S.OKABE_ITO["yellow"] == "#F0E442" and S.OKABE_ITO["sky_blue"] == "#56B4E9"
    rc = dict(S.RC)
    cycle = rc.pop("axes.prop_cycle")
    assert rc == {"svg.hashsalt": "dftseq", "svg.fonttype": "none", "pdf.fonttype": 42,
                  "font.size": 9, "axes.titlesize": 10, "axes.spines.top": False,
                  "axes.spines.right": False, "figure.dpi": 100, "legend.frameon": False,
                  "legend.fontsize": 7}
    assert cycle.by_key()["color"] == list(S.PALETTE)


def test_output_parse():
    assert S.Output() == S.Output(("png", "svg"), 300)
    assert S.Output.parse(None, None) == S.Output(("png", "svg"), 300)
    assert S.Output.parse(" PNG, .pdf ,,svg,png", 10) == S.Output(("png", "pdf", "svg"), 10)
    assert S.Output.parse("svg", 2400) == S.Output(("svg",), 2400)
    assert S.Output.parse(None, 150).formats == ("png", "svg")
    with pytest.raises(UserError) as err:
        S.Output.parse("png,jpg,gif", None)
    assert str(err.value).startswith("--format png,jpg,gif: unknown format 'jpg'")
    assert err.value.hint == "a comma-separated list of png, svg, pdf"
    with pytest.raises(UserError) as err:
        S.Output.parse(" , ", None)
    assert str(err.value).startswith("--format ' , ': no format given")
    assert err.value.hint == "a comma-separated list of png, svg, pdf"
    for dpi in (9, 2401, 0):
        with pytest.raises(UserError) as err:
            S.Output.parse("png", dpi)
        assert str(err.value).startswith(f"--dpi {dpi}: expected a resolution from 10 to 2400")


def test_style_context_and_new_figure():
    before = matplotlib.rcParams["font.size"]
    with S.style():
        assert matplotlib.rcParams["font.size"] == 9
        assert matplotlib.rcParams["svg.hashsalt"] == "dftseq"
        assert not matplotlib.rcParams["axes.spines.top"]
    assert matplotlib.rcParams["font.size"] == before
    fig = S.new_figure(3.5, 2.25)
    assert isinstance(fig, Figure)
    assert tuple(fig.get_size_inches()) == (3.5, 2.25)
    assert fig.get_layout_engine().__class__.__name__ == "ConstrainedLayoutEngine"
    assert fig.dpi == 100


def test_save_writes_each_format_in_order(tmp_path):
    fig = S.new_figure(1.0, 1.0)
    fig.add_subplot().plot([0, 1], [0, 1])
    out = tmp_path / "a" / "b"
    paths = S.save(fig, out, "stem", S.Output(("svg", "png"), 20))
    assert paths == [out / "stem.svg", out / "stem.png"]
    svg = (out / "stem.svg").read_text()
    assert "<dc:date>" not in svg
    png = (out / "stem.png").read_bytes()
    assert png.startswith(b"\x89PNG") and b"Software" not in png
    # 1 inch at 20 dpi: a 20 x 20 PNG (width and height in the IHDR chunk)
    assert int.from_bytes(png[16:20], "big") == 20 and int.from_bytes(png[20:24], "big") == 20
    assert fig.get_layout_engine().__class__.__name__ == "PlaceHolderLayoutEngine"
    paths = S.save(fig, out, "d")
    assert paths == [out / "d.png", out / "d.svg"]
    assert int.from_bytes((out / "d.png").read_bytes()[16:20], "big") == 300


def test_learner_colour_label_and_helpers():
    assert S.learner_colour("tlearn") == BLUE and S.learner_colour("ppo") == "#000000"
    assert S.learner_colour("nobody") == "0.6"
    assert S.learner_label("sarsa") == "SARSA(λ)" and S.learner_label("sarsa", 0) == "SARSA(0)"
    assert S.number(140000) == "140,000" and S.number(1234.5678, 2) == "1,234.57"
    assert S.number(0.4) == "0"
    from pathlib import Path

    ps = [Path("a.svg"), Path("b.png"), Path("c.pdf")]
    assert S.first_existing(ps) == Path("b.png")
    assert S.first_existing(ps, "pdf") == Path("c.pdf")
    assert S.first_existing([Path("a.svg"), Path("x.pdf")]) == Path("a.svg")


def test_thousands_and_integer_ticks():
    fig = S.new_figure(2, 2)
    ax = fig.add_subplot()
    S.thousands(ax.xaxis, ax.yaxis)
    assert ax.xaxis.get_major_formatter()(20000.0, 0) == "20,000"
    assert ax.yaxis.get_major_formatter()(1234567.4, 0) == "1,234,567"
    S.integer_ticks(ax.xaxis, ax.yaxis)
    ax.set_xlim(0, 2.5)
    ticks = ax.xaxis.get_major_locator()()
    assert all(float(t).is_integer() for t in ticks)


def test_apply_style_to_figure_and_axes():
    fig = Figure()
    ax = fig.add_subplot()
    ax.set_title("t", fontsize=30)
    ax.set_xlabel("x", fontsize=30)
    ax.set_ylabel("y", fontsize=30)
    ax.spines["left"].set_visible(False)
    ax.plot([0, 1], label="a")
    ax.legend(frameon=True, fontsize=20)
    S.apply_style(fig)
    assert not ax.spines["top"].get_visible() and not ax.spines["right"].get_visible()
    assert ax.spines["left"].get_visible() and ax.spines["bottom"].get_visible()
    assert ax.title.get_fontsize() == 10
    assert ax.xaxis.label.get_fontsize() == 9 and ax.yaxis.label.get_fontsize() == 9
    assert ax.xaxis.get_major_ticks()[0].label1.get_fontsize() == 8
    assert ax.yaxis.get_major_ticks()[0].label1.get_fontsize() == 8
    legend = ax.get_legend()
    assert not legend.get_frame_on() and legend.get_texts()[0].get_fontsize() == 7
    other = fig.add_subplot(2, 1, 2)
    other.set_title("u", fontsize=30)
    S.apply_style(other)  # an Axes alone; no legend there
    assert other.title.get_fontsize() == 10
    assert not other.spines["top"].get_visible()


# ----------------------------------------------------------------------------- figures
def test_figure_constants():
    assert F.MAX_FAINT_TRIALS == 100 and F.FAINT_ALPHA == 0.08 and F.NEAR == 0.02
    assert F.LEGEND_WEIGHTS == (0.1, 0.25, 0.5) and F.SEQUENCE_COLOUR == "#000000"
    assert F.PC_LABEL == ("policy correctness\n(fraction of decision states\nwith the correct "
                          "greedy choice)")
    assert F.CurveSet("a", np.zeros(1), np.zeros((1, 1))).linestyle == "-"
    assert F.CurveSet("a", np.zeros(1), np.zeros((1, 1))).colour is None


def _curve_lines(ax):
    return [ln for ln in ax.get_lines() if ln.get_linewidth() == 1.8]


def test_curves_figure_artists():
    x = np.array([0, 50, 100])
    a = np.array([[0.0, 0.5, 1.0], [0.0, 1.0, 1.0]])
    b = np.array([[0.0, 0.0, 0.0], [0.0, 0.2, 0.4]])
    sets = [F.CurveSet("A", x, a), F.CurveSet("B", x, b, colour="#123456", linestyle=":"),
            F.CurveSet("empty", x, np.zeros((0, 3)))]
    fig = F.curves_figure(sets, "the title", note="a note")
    assert tuple(fig.get_size_inches()) == pytest.approx((6.8, 4.6))
    (ax,) = fig.get_axes()
    lines = ax.get_lines()
    faint = [ln for ln in lines if ln.get_linewidth() == 0.6]
    assert len(faint) == 5  # 2 + 2 trials and the legend swatch
    assert [hx(ln.get_color()) for ln in faint[:4]] == [BLUE, BLUE, "#123456", "#123456"]
    assert {ln.get_alpha() for ln in faint[:4]} == {0.08}
    np.testing.assert_array_equal(faint[1].get_ydata(), [0.0, 1.0, 1.0])
    swatch = faint[4]
    assert swatch.get_alpha() == pytest.approx(0.32) and hx(swatch.get_color()) == BLUE
    assert swatch.get_label() == "single trials (up to 100 each)"
    assert len(swatch.get_xdata()) == 0
    mean_a, mean_b = _curve_lines(ax)
    np.testing.assert_array_equal(mean_a.get_ydata(), [0.0, 0.75, 1.0])
    np.testing.assert_array_equal(mean_b.get_ydata(), [0.0, 0.1, 0.2])
    np.testing.assert_array_equal(mean_a.get_xdata(), x)
    assert (mean_a.get_label(), mean_b.get_label()) == ("A (mean of 2, 95 % CI)",
                                                        "B (mean of 2, 95 % CI)")
    assert (mean_a.get_linestyle(), mean_b.get_linestyle()) == ("-", ":")
    assert (mean_a.get_zorder(), mean_b.get_zorder()) == (3, 4)
    bands = ax.collections
    assert len(bands) == 2 and {c.get_alpha() for c in bands} == {0.25}
    assert ax.get_ylim() == pytest.approx((-0.02, 1.02))
    assert ax.get_ylabel() == F.PC_LABEL and ax.get_xlabel() == "behavioural transitions"
    assert ax.get_title() == "the title"
    assert ax.xaxis.get_major_formatter()(5000, 0) == "5,000"
    (legend,) = fig.legends
    assert legend.get_title().get_text() == "a note"
    assert [t.get_text() for t in legend.get_texts()] == [
        "A (mean of 2, 95 % CI)", "B (mean of 2, 95 % CI)", "single trials (up to 100 each)"]
    assert legend._ncols == 2 and not legend.get_frame_on()
    assert legend.get_texts()[0].get_fontsize() == 7
    assert legend.get_title().get_fontsize() == 7


def test_curves_figure_identical_and_near_curves_are_dashed():
    x = np.array([0, 1])
    a = np.array([[0.0, 1.0], [0.0, 1.0]])
    near = a - 0.015
    apart = a - 0.1
    sets = [F.CurveSet("A", x, a), F.CurveSet("same", x, a.copy()),
            F.CurveSet("near", x, near), F.CurveSet("apart", x, apart, linestyle="-.")]
    fig = F.curves_figure(sets, "t", faint=False)
    (ax,) = fig.get_axes()
    a_line, same, near_line, apart_line = _curve_lines(ax)
    assert same.get_label() == "same (mean of 2, 95 % CI)\n  identical to A"
    assert near_line.get_label() == "near (mean of 2, 95 % CI)\n  within 0.02 of A everywhere"
    assert apart_line.get_label() == "apart (mean of 2, 95 % CI)"
    assert a_line.get_linestyle() == "-" and apart_line.get_linestyle() == "-."
    assert same.get_linestyle() == near_line.get_linestyle() == "--"
    assert same.get_dashes() if hasattr(same, "get_dashes") else True
    assert [hx(ln.get_color()) for ln in (a_line, same, near_line, apart_line)] == [
        BLUE, VERMILLION, GREEN, PURPLE]
    assert len(ax.get_lines()) == 4  # no faint lines, no swatch
    assert fig.legends[0].get_title().get_text() == ""


def test_curves_figure_caps_the_faint_trials_and_one_column_legend():
    x = np.array([0, 1])
    many = np.zeros((101, 2))
    fig = F.curves_figure([F.CurveSet("M", x, many)], "t")
    (ax,) = fig.get_axes()
    assert len([ln for ln in ax.get_lines() if ln.get_alpha() == 0.08]) == 100
    assert _curve_lines(ax)[0].get_label() == "M (mean of 101, 95 % CI)"
    assert fig.legends[0]._ncols == 1  # two entries
    fig = F.curves_figure([F.CurveSet("M", x, many)], "t", faint=False)
    assert fig.legends[0]._ncols == 1
    with pytest.warns(UserWarning, match="No artists with labels"):
        fig = F.curves_figure([F.CurveSet("e", x, np.zeros((0, 2)))], "t")
    assert fig.get_axes()[0].get_lines() == []


def test_curves_figure_near_needs_the_same_shape():
    sets = [F.CurveSet("A", np.array([0, 1]), np.zeros((1, 2))),
            F.CurveSet("B", np.array([0, 1, 2]), np.zeros((1, 3)))]
    ax = F.curves_figure(sets, "t", faint=False).get_axes()[0]
    assert [ln.get_label() for ln in _curve_lines(ax)] == ["A (mean of 1, 95 % CI)",
                                                           "B (mean of 1, 95 % CI)"]


def test_adjacency_and_edge_weights_by_hand():
    t = np.array([[0.0, 2.0, -1.0], [1.0, 5.0, 1.0], [0.0, 0.0, 0.0]])
    # W: negatives 0, diagonal 0 -> [[0,2,0],[1,0,1],[0,0,0]]; A = W + W^T
    a = F.adjacency(t, 3)
    np.testing.assert_allclose(a, [[0.0, 1.0, 0.0], [0.75, 0.0, 0.25], [0.0, 1.0, 0.0]])
    np.testing.assert_allclose(F.edge_weights(t, 3), [[0.0, 0.875, 0.0], [0.875, 0.0, 0.625],
                                                      [0.0, 0.625, 0.0]])
    # Q(s, b) with fewer columns than states: the missing ones are 0; a zero row stays 0
    q = np.array([[0.0, 4.0], [0.0, 0.0], [0.0, 0.0]])
    np.testing.assert_allclose(F.adjacency(q, 3), [[0, 1, 0], [1, 0, 0], [0, 0, 0]])
    np.testing.assert_allclose(F.adjacency(np.zeros((2, 2)), 2), np.zeros((2, 2)))
    # wider than the states: the extra columns are ignored
    np.testing.assert_allclose(F.adjacency(np.array([[0.0, 1.0, 9.0], [0.0, 0.0, 9.0]]), 2),
                               [[0, 1], [1, 0]])


def test_edge_width_and_node_label():
    assert F._edge_width(0.0) == 0.3 and F._edge_width(0.5) == 5.3
    assert F._node_label("close_gripper", False) == "close\ngripper"
    assert F._node_label("failure", True) == "failure\n(start)"


def test_draw_value_graph():
    fig = Figure()
    ax = fig.add_subplot()
    states = ["a_b", "c", "d", "failure"]
    v = np.zeros((4, 4))
    v[3, 0], v[0, 1], v[1, 2], v[2, 3] = 1.0, 1.0, 1.0, 0.001  # d -> failure: tiny
    v[0, 2] = 1.0  # a -> d: not on the sequence
    F.draw_value_graph(ax, v, states, ["a_b", "c", "d"], "the graph", min_weight=0.02)
    w = F.edge_weights(v, 4)
    edges = ax.get_lines()
    drawn = [(i, j) for i in range(4) for j in range(i + 1, 4) if w[i, j] >= 0.02]
    assert len(edges) == len(drawn) == 4  # (0,1), (0,2), (0,3), (1,2); (2,3) too weak
    colours = [ln.get_color() if ln.get_color() == "0.6" else hx(ln.get_color())
               for ln in edges]
    assert colours == ["#000000", "0.6", "#000000", "#000000"]
    for ln, (i, j) in zip(edges, drawn, strict=True):
        assert ln.get_linewidth() == pytest.approx(0.3 + 10 * w[i, j])
        assert ln.get_alpha() == 0.9 and ln.get_zorder() == 1
    # nodes on the unit circle from the top, clockwise
    np.testing.assert_allclose(edges[0].get_xdata(), [0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(edges[0].get_ydata(), [1.0, 0.0], atol=1e-12)
    texts = [t.get_text() for t in ax.texts]
    assert texts == ["a\nb", "c", "d", "failure\n(start)"]
    assert {t.get_fontsize() for t in ax.texts} == {6}
    (nodes,) = ax.collections
    np.testing.assert_allclose(nodes.get_offsets(), [[0, 1], [1, 0], [0, -1], [-1, 0]],
                               atol=1e-12)
    assert nodes.get_sizes().tolist() == [1400]
    assert ax.get_xlim() == (-1.3, 1.3) and ax.get_ylim() == (-1.3, 1.3)
    assert ax.get_aspect() == 1.0 and not ax.axison
    assert ax.get_title() == "the graph" and ax.title.get_fontsize() == 9


def test_draw_value_graph_min_weight_boundary():
    ax = Figure().add_subplot()
    v = np.array([[0.0, 1.0], [0.0, 0.0]])  # weight 1 between the two
    F.draw_value_graph(ax, v, ["a", "f"], ["a"], "t", min_weight=1.0)
    assert len(ax.get_lines()) == 1
    ax = Figure().add_subplot()
    F.draw_value_graph(ax, v, ["a", "f"], ["a"], "t", min_weight=1.01)
    assert ax.get_lines() == []


def test_value_graph_legend_and_figure():
    fig = F.value_graph_figure([(np.zeros((2, 2)), "one")], ["a", "f"], ["a"], "Title")
    assert tuple(fig.get_size_inches()) == pytest.approx((5.6, 5.8))
    assert fig._suptitle.get_text() == "Title"
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == [
        "transition of the rewarding sequence", "any other transition", "edge weight 0.1",
        "edge weight 0.25", "edge weight 0.5"]
    assert legend.get_title().get_text() == ("edge weight: symmetric, row-normalised value "
                                             "(weights < 0.02 not drawn)")
    assert legend._ncols == 2
    handles = legend.legend_handles
    assert [h.get_linewidth() for h in handles] == [3, 3, 1.3, 2.8, 5.3]
    assert hx(handles[0].get_color()) == "#000000" and handles[1].get_color() == "0.6"
    assert handles[2].get_color() == "0.35"
    three = F.value_graph_figure([(np.zeros((2, 2)), "x")] * 3, ["a", "f"], ["a"], "T")
    assert tuple(three.get_size_inches()) == pytest.approx((13.2, 5.8))
    assert three.legends[0]._ncols == 3
    assert [ax.get_title() for ax in three.get_axes()] == ["x", "x", "x"]
    fig = S.new_figure(2, 2)
    F.value_graph_legend(fig, ncols=4, min_weight=0.5)
    assert fig.legends[0]._ncols == 4
    assert fig.legends[0].get_title().get_text().endswith("(weights < 0.5 not drawn)")
    assert tuple(F.value_graph_figure([], ["a"], [], "e").get_size_inches()) == pytest.approx(
        (5.6, 5.8))


@pytest.mark.parametrize(("v", "text"), [
    (0.0, "0"), (100.0, "100"), (1234.4, "1,234"), (-250.0, "-250"), (99.94, "99.9"),
    (10.0, "10.0"), (-10.0, "-10.0"), (9.999, "10.00"), (0.01, "0.01"), (-0.01, "-0.01"),
    (0.0099, "<0.01"), (-0.0099, ">-0.01"), (0.5234, "0.52")])
def test_cell_text_boundaries(v, text):
    assert F.cell_text(v) == text


def test_heatmap_norm_by_hand():
    norm, ticks, negative = F.heatmap_norm(np.array([[0.0, 250.0], [np.nan, 3.0]]))
    assert not negative and ticks == [0.0, 10.0, 100.0, 1000.0]
    assert (norm.vmin, norm.vmax, norm.linthresh) == (0.0, 1000.0, 1.0)
    assert norm._scale.linscale == 0.5
    norm, ticks, negative = F.heatmap_norm(np.array([-0.5, 0.1]))
    assert negative and ticks == pytest.approx([-1.0, -0.1, -0.01, 0.0, 0.01, 0.1, 1.0])
    assert (norm.vmin, norm.vmax) == (-1.0, 1.0) and norm.linthresh == pytest.approx(0.001)
    norm, ticks, negative = F.heatmap_norm(np.array([100.0]))  # a power of ten: its own top
    assert norm.vmax == 100.0
    norm, ticks, negative = F.heatmap_norm(np.zeros((2, 2)))
    assert (norm.vmin, norm.vmax, negative) == (0.0, 1.0, False)
    assert ticks == [0.0, 0.01, 0.1, 1.0]
    norm, ticks, negative = F.heatmap_norm(np.array([np.inf, np.nan]))
    assert norm.vmax == 1.0 and not negative


def test_value_heatmap_figure():
    v = np.array([[0.0, 500.0], [2.0, 1000.0], [0.001, 0.5]])
    fig = F.value_heatmap_figure(v, ["s_a", "s_b", "fail"], ["t_a", "t_b"], "Heat",
                                 "T(s, s')")
    assert tuple(fig.get_size_inches()) == pytest.approx((2.0 + 1.24, 1.5 + 1.35))
    ax, bar = fig.get_axes()
    (im,) = ax.get_images()
    assert im.get_cmap().name == "viridis"
    np.testing.assert_array_equal(im.get_array(), v)
    assert [t.get_text() for t in ax.get_xticklabels()] == ["t a", "t b"]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["s a", "s b", "fail"]
    assert ax.get_xticklabels()[0].get_rotation() == 40
    assert ax.get_xticklabels()[0].get_horizontalalignment() == "right"
    assert ax.get_xlabel() == "target (next stable state)" and ax.get_ylabel() == "stable state"
    texts = ax.texts
    assert [t.get_text() for t in texts] == ["0", "500", "2.00", "1,000", "<0.01", "0.50"]
    norm = im.norm
    assert [t.get_color() for t in texts] == [
        "white" if norm(x) < 0.6 else "black" for x in v.flat]
    assert texts[3].get_color() == "black" and texts[0].get_color() == "white"
    assert {t.get_fontsize() for t in texts} == {6}
    assert ax.get_title() == "Heat"
    assert bar.get_ylabel() == "T(s, s') (symmetric log scale)"
    assert bar.yaxis.get_major_formatter()(1000.0, 0) == "1,000"
    assert bar.yaxis.get_major_formatter()(0.01, 0) == "0.01"
    assert list(bar.get_yticks()) == [0.0, 10.0, 100.0, 1000.0]
    assert not any(s.get_visible() for s in ax.spines.values())


def test_value_heatmap_negative_q_and_large_tables():
    v = np.array([[-1.0, 2.0]])
    fig = F.value_heatmap_figure(v, ["s"], ["b1", "b2"], "Q", "Q(s, b)")
    ax = fig.get_axes()[0]
    assert ax.get_images()[0].get_cmap().name == "RdBu_r"
    assert ax.get_xlabel() == "behaviour"
    assert {t.get_color() for t in ax.texts} == {"black"}  # diverging: never white
    big = F.value_heatmap_figure(np.ones((12, 13)), [f"r{i}" for i in range(12)],
                                 [f"c{i}" for i in range(13)], "B", "Q")
    assert len(big.get_axes()[0].texts) == 0  # 156 cells > 144: no annotation
    edge = F.value_heatmap_figure(np.ones((12, 12)), [f"r{i}" for i in range(12)],
                                  [f"c{i}" for i in range(12)], "B", "Q")
    assert len(edge.get_axes()[0].texts) == 144


def test_discovery_histogram_figure():
    d = np.array([100, 250, -1, 2900, -1])
    fig = F.discovery_histogram_figure(d, 3000, "Disc", colour="#123456")
    assert tuple(fig.get_size_inches()) == pytest.approx((6.4, 3.2))
    (ax,) = fig.get_axes()
    bars = ax.patches
    assert len(bars) == 30
    assert [b.get_height() for b in bars].count(1.0) == 3
    assert bars[1].get_height() == 1.0 and bars[2].get_height() == 1.0  # 100 and 250
    assert bars[29].get_height() == 1.0 and bars[0].get_height() == 0.0
    assert bars[0].get_width() == pytest.approx(100.0)
    assert hx(bars[0].get_facecolor()) == "#123456"
    assert bars[0].get_edgecolor()[:3] == (1.0, 1.0, 1.0)
    assert ax.get_ylabel() == "trials"
    assert ax.get_xlabel() == "transitions to discovery (first completed sequence)"
    assert ax.get_xlim() == (0.0, 3000.0) and ax.get_title() == "Disc"
    assert ax.xaxis.get_major_formatter()(3000, 0) == "3,000"
    (legend,) = fig.legends
    assert legend.get_title().get_text() == ("3 of 5 trials\ndiscovered the sequence\n"
                                             "median 250 transitions\n2 never did")
    assert [t.get_text() for t in legend.get_texts()] == ["trials per bin\n(100 transitions)"]
    assert legend.get_title().get_fontsize() == 7


def test_discovery_histogram_edges():
    fig = F.discovery_histogram_figure(np.array([-1, -1]), 0, "none")
    ax = fig.get_axes()[0]
    assert ax.get_xlim() == (0.0, 1.0)
    assert fig.legends[0].get_title().get_text() == ("0 of 2 trials\ndiscovered the sequence\n"
                                                     "2 never did")
    assert hx(ax.patches[0].get_facecolor()) == BLUE
    assert [t.get_text() for t in fig.legends[0].get_texts()] == [
        "trials per bin\n(0 transitions)"]
    fig = F.discovery_histogram_figure(np.array([1500, 4500]), 6000, "all")
    assert fig.legends[0].get_title().get_text() == ("2 of 2 trials\ndiscovered the sequence\n"
                                                     "median 3,000 transitions")
    assert math.isclose(fig.get_axes()[0].patches[0].get_width(), 200.0)


def test_heatmap_colour_bar_labels_have_no_exponent():
    # bug fixed: the labels were f"{x:,.3g}", which prints 1,000 as "1e+03"
    v = np.array([[0.5, 20_000.0], [-3.0, 0.0]])
    bar = F.value_heatmap_figure(v, ["a", "b"], ["c", "d"], "t", "Q").get_axes()[1]
    fmt = bar.yaxis.get_major_formatter()
    assert [fmt(x, 0) for x in bar.get_yticks()] == [
        "-100,000", "-10,000", "-1,000", "0", "1,000", "10,000", "100,000"]
    assert [fmt(x, 0) for x in (0.001, 0.01, 0.1, 1.0, 10.0)] == ["0.001", "0.01", "0.1", "1",
                                                                   "10"]


def test_value_graph_figure_without_panels_is_one_blank_panel():
    # bug fixed: n = max(len(panels), 1) made one axes, then zip(strict=True) raised
    fig = F.value_graph_figure([], ["a", "f"], ["a"], "nothing")
    assert len(fig.get_axes()) == 1 and fig._suptitle.get_text() == "nothing"
    assert len(fig.legends) == 1
