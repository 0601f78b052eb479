"""Figures for a paper: names, number formats, colour scale, value-graph panels, output
formats (byte-stable PNG/SVG/PDF), the Fig. 4 median trial, and scipy's Wilson interval."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dftseq.analysis import figures as F
from dftseq.analysis import stats
from dftseq.analysis.names import learner_name, task_title
from dftseq.analysis.plots import value_graph_panels
from dftseq.analysis.style import Output, save
from dftseq.errors import UserError


def test_names_as_the_paper_writes_them():
    assert [learner_name(k) for k in ("tlearn", "sarsa", "qlambda")] == [
        "T(λ)", "SARSA(λ)", "Q(λ)"]
    assert learner_name("sarsa", 0.0) == "SARSA(0)" and learner_name("tlearn", 0.95) == "T(λ)"
    assert task_title("pick_place_high_failure") == "Pick and place, high failure"
    assert task_title("my_own_task") == "My own task"


@pytest.mark.parametrize(("value", "text"), [(99.94, "99.9"), (1234.0, "1,234"),
                                             (0.5234, "0.52"), (0.004, "<0.01"),
                                             (-0.004, ">-0.01"), (0.0, "0"), (-17.25, "-17.2")])
def test_heat_map_cells_have_no_exponent(value, text):
    assert F.cell_text(value) == text


def test_heat_map_scale_shows_small_values_next_to_a_large_one():
    v = np.array([[99.9, 0.56], [0.0, 1.05]])
    norm, ticks, negative = F.heatmap_norm(v)
    assert not negative and ticks == [0.0, 1.0, 10.0, 100.0]
    assert norm(0.56) > 0.35  # linear: 0.0056 -- the small values keep a visible colour
    _, ticks, negative = F.heatmap_norm(np.array([[-3.0, 50.0]]))
    assert negative and ticks[0] == -100.0 and ticks[-1] == 100.0


def test_value_graph_shows_converged_trials_and_the_rest():
    final = np.zeros((4, 3, 3))
    final[:3, 2, 0] = 1.0  # three converged trials value F -> a
    converged = np.array([True, True, True, False])
    pc = np.array([1.0, 1.0, 1.0, 0.5])
    panels = value_graph_panels(final, converged, pc)
    assert [t.split(":")[0] for _, t in panels] == ["converged", "not converged"]
    assert "3 of 4 trials" in panels[0][1] and "0.50" in panels[1][1]
    np.testing.assert_array_equal(panels[0][0], final[:3].mean(axis=0))
    np.testing.assert_array_equal(panels[1][0], final[3])
    one = value_graph_panels(final, np.ones(4, bool), pc)
    assert len(one) == 1 and "all 4 trials converged" in one[0][1]


def test_output_options_are_checked_in_the_users_words():
    assert Output.parse("pdf, PNG", 600) == Output(("pdf", "png"), 600)
    assert Output.parse(None, None) == Output(("png", "svg"), 300)
    with pytest.raises(UserError, match="--format png,jpg: unknown format 'jpg'"):
        Output.parse("png,jpg", None)
    with pytest.raises(UserError, match="--dpi 0"):
        Output.parse(None, 0)


def test_every_format_is_byte_stable(tmp_path):
    def draw():
        t = np.arange(0, 150_001, 10_000)
        curves = np.clip(np.random.default_rng(0).random((5, t.size)), 0, 1)
        return F.curves_figure([F.CurveSet("T(λ)", t, curves)], "title", note="p < 0.001")

    out = Output(("png", "svg", "pdf"), 72)
    first = {p.name: p.read_bytes() for p in save(draw(), tmp_path, "a", out)}
    again = {p.name: p.read_bytes() for p in save(draw(), tmp_path, "a", out)}
    assert first == again and set(first) == {"a.png", "a.svg", "a.pdf"}
    assert first["a.pdf"].startswith(b"%PDF") and b"CreationDate" not in first["a.pdf"]
    assert "140,000" in first["a.svg"].decode()  # thousands separators on the axis


def test_identical_curves_are_not_hidden():
    t = np.arange(5)
    y = np.ones((3, 5))
    fig = F.curves_figure([F.CurveSet("a", t, y), F.CurveSet("b", t, y)], "t", faint=False)
    lines = [ln for ln in fig.axes[0].get_lines() if not ln.get_label().startswith("_")]
    assert lines[1].get_linestyle() != lines[0].get_linestyle()
    assert "identical to a" in lines[1].get_label()


def test_fig4_median_trial_is_ranked_by_policy_correctness():
    from types import SimpleNamespace

    from dftseq.analysis.report_figures import median_trial

    pc = np.array([[1.0], [0.2], [1.0], [0.5], [0.9]])
    margins = np.zeros(5)
    o = SimpleNamespace(results=SimpleNamespace(policy_correctness=pc),
                        at=lambda t: 0, min_margin=lambda t: margins)
    assert median_trial(o, 100) == 4  # ranked 0.2, 0.5, 0.9, 1, 1: the middle one


@pytest.mark.parametrize(("k", "n"), [(0, 20), (7, 20), (20, 20), (39, 100)])
def test_wilson_interval_is_scipys_and_the_textbook_formula(k, n):
    z = 1.959963984540054
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    lo, hi = stats.wilson_interval(k, n)
    assert lo == pytest.approx(max(0.0, centre - half), abs=1e-12)
    assert hi == pytest.approx(min(1.0, centre + half), abs=1e-12)


def test_probability_of_improvement_is_u_over_nm():
    x, y = np.array([1.0, 2.0, 3.0]), np.array([2.0, 2.0])
    mw = stats.mann_whitney(x, y)
    assert mw.prob == mw.u / 6 == pytest.approx(0.5)
    assert stats.mann_whitney(np.ones(2), np.ones(3)).prob == 0.5


def test_compare_does_not_import_plots():
    """plots -> compare only (the two imported each other before)."""
    import ast
    import inspect

    import dftseq.analysis.compare as compare

    tree = ast.parse(inspect.getsource(compare))
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert "dftseq.analysis.plots" not in imported and "dftseq.analysis.layout" in imported
