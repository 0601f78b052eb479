"""Study 3 (the parameter landscape, ``study.landscape``) on hand-made cells: its plans,
panels, the best cell, the comparison row and finding (degenerate samples: constant speed
scores make every bootstrap interval a point), the section text and the figure's
artists."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.colors import to_rgba

from dftseq.analysis.robust import Estimate
from dftseq.errors import UserError
from dftseq.study import core
from dftseq.study import landscape as L
from dftseq.study.execute import CellData, Cost

AG = ("learner.alpha", "learner.gamma")
LD = ("learner.lambda", "exploration.decay")


def ctx(tmp_path, quick=True, seed=0):
    return core.Context(quick=quick, out=tmp_path / "out", sweeps_dir=tmp_path / "sw", seed=seed)


def cell(values, conv, budget=5000) -> CellData:
    conv = np.asarray(conv, dtype=np.int64)
    return CellData(values, Path("run"), conv, conv, conv, np.ones(conv.size), budget)


def test_constants_and_scales():
    assert L.TASK == "pick_place.yaml"
    assert L.PAPER == {"learner.alpha": "0.05", "learner.gamma": "0.5", "learner.lambda": "0.95",
                       "exploration.decay": "0.9999"}
    assert L.SHORT == {"learner.alpha": "α", "learner.gamma": "γ", "learner.lambda": "λ",
                       "exploration.decay": "decay"}
    assert (L.LandscapeStudy.name, L.LandscapeStudy.title, L.LandscapeStudy.summary) == (
        "landscape", "Parameter landscape",
        "7-behaviour task, α × γ and λ × decay grids, shaping on/off")
    q = L.Scale.of(True)
    assert q == L.Scale(({"learner.alpha": ["0.05", "0.2"], "learner.gamma": ["0.5", "0.9"]},
                         {"learner.lambda": ["0", "0.95"],
                          "exploration.decay": ["0.999", "0.9999"]}),
                        10, {True: (5000, 250), False: (10_000, 500)})
    f = L.Scale.of(False)
    assert f.grids == (
        {"learner.alpha": ["0.01", "0.02", "0.05", "0.1", "0.2", "0.5"],
         "learner.gamma": ["0.1", "0.3", "0.5", "0.7", "0.9", "0.99"]},
        {"learner.lambda": ["0", "0.5", "0.8", "0.9", "0.95", "0.99"],
         "exploration.decay": ["0.999", "0.9995", "0.9998", "0.9999", "0.99995", "0.99999"]})
    assert (f.trials, f.budgets) == (100, {True: (20_000, 500), False: (150_000, 2500)})
    assert L._task().name == "pick_place.yaml" and L._task().is_file()


def test_plans(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(L, "plan", lambda c, study, task, grid, sets, meta:
                        calls.append((c, study, task, grid, sets, meta)) or len(calls))
    c = ctx(tmp_path)
    assert L.LandscapeStudy().plans(c) == [1, 2, 3, 4]
    g1, g2 = L.Scale.of(True).grids
    assert [(a[1], a[2], a[3]) for a in calls] == [("landscape", L._task(), g) for g in
                                                   (g1, g1, g2, g2)]
    assert all(a[0] is c for a in calls)
    assert calls[0][4] == {"reward.shaping.enabled": True, "run.trials": 10,
                           "run.transitions": 5000, "run.checkpoint_every": 250,
                           "log.values": False}
    assert calls[1][4] == {"reward.shaping.enabled": False, "run.trials": 10,
                           "run.transitions": 10_000, "run.checkpoint_every": 500,
                           "log.values": False}
    assert [a[5] for a in calls] == [{"keys": AG, "shaping": True, "budget": 5000},
                                     {"keys": AG, "shaping": False, "budget": 10_000},
                                     {"keys": LD, "shaping": True, "budget": 5000},
                                     {"keys": LD, "shaping": False, "budget": 10_000}]


# ---------------------------------------------------------------- panels


CONV = {("0.05", "0.5"): [500] * 10,                   # the paper's point: all at 500
        ("0.05", "0.9"): [200] * 10,                   # the best: all at 200
        ("0.2", "0.5"): [1000] * 5 + [-1] * 5,         # half: median 1,000
        ("0.2", "0.9"): [-1] * 10}                     # none


def planned(conv=CONV, keys=AG, shaping=True, budget=5000, command="cmd") -> core.Planned:
    p = core.Planned({"keys": keys, "shaping": shaping, "budget": budget},
                     SimpleNamespace(path=Path("sw/p")), command)
    p.cells = [cell({keys[0]: x, keys[1]: y, "other": "1"}, c) for (x, y), c in conv.items()]
    return p


def test_panel_rates_medians_and_cells():
    s = L.Scale.of(True)
    p = planned()
    q = L._panel(p, s)
    assert (q["keys"], q["shaping"], q["budget"]) == (AG, True, 5000)
    assert q["xs"] == ["0.05", "0.2"] and q["ys"] == ["0.5", "0.9"]
    np.testing.assert_array_equal(q["rate"], [[1.0, 1.0], [0.5, 0.0]])
    np.testing.assert_array_equal(q["median"], [[500.0, 200.0], [1000.0, np.inf]])
    assert q["cells"] == {k: c for k, c in zip(CONV, p.cells, strict=True)}
    p.cells = p.cells[:3]
    with pytest.raises(UserError) as e:
        L._panel(p, s)
    assert e.value.message == "sw/p: the grid has unfinished cells"


def test_best_breaks_exact_ties_by_row_then_column_without_a_paper_point():
    q = {"keys": AG, "xs": ["0.3", "0.4"], "ys": ["0.6", "0.7"],
         "rate": np.array([[0.5, 0.5], [0.5, 0.5]]), "median": np.full((2, 2), 100.0)}
    assert L.paper_point(q) is None and L.best(q) == ("0.3", "0.6")
    q["median"][0, 0] = 101.0
    assert L.best(q) == ("0.3", "0.7")
    q["rate"][1, 0] = 0.6
    assert L.best(q) == ("0.4", "0.6")
    q["xs"], q["ys"] = ["0.3", "0.05"], ["0.6", "0.5"]  # the paper's point: (1, 1)
    q["rate"][:] = 0.5
    q["median"][:] = 100.0
    assert L.paper_point(q) == (1, 1) and L.best(q) == ("0.05", "0.5")  # an exact tie
    q["median"][1, 1] = 100.5
    assert L.best(q) == ("0.3", "0.6")
    q["xs"], q["ys"] = ["0.05", "0.4"], ["0.6", "0.7"]  # α on the paper's value, γ not
    assert L.paper_point(q) is None
    q["ys"] = ["0.6", "0.7"]
    assert L.paper_point(q) is None
    q["ys"] = ["0.6", "0.5"]
    assert L.paper_point(q) == (0, 1)


def test_cell_text_and_compare_with_degenerate_samples():
    q = L._panel(planned(), L.Scale.of(True))
    assert L._cell_text(q, 0, 0) == "100 %, 500"
    assert L._cell_text(q, 1, 0) == "50 %, 1,000"
    assert L._cell_text(q, 1, 1) == "0 %, > budget"
    # speed scores: paper 1 − 500/5000 = 0.9, best 1 − 200/5000 = 0.96, every trial
    assert L._compare(q) == (
        "| α × γ | on | 100 %, 500 | α 0.05, γ 0.9 | 100 %, 200 | 0.900 [0.900, 0.900] | "
        "0.960 [0.960, 0.960] | 1.00 [1.00, 1.00] | γ: 100–100 %; α: 50–100 % |")
    off = L._panel(planned(shaping=False), L.Scale.of(True))
    assert L._compare(off).startswith("| α × γ | off | ")


def _paper_best_panel(keys=AG, shaping=False):
    conv = {("0.05", "0.5"): [100] * 10, ("0.05", "0.9"): [-1] * 10,
            ("0.2", "0.5"): [200] * 6 + [-1] * 4, ("0.2", "0.9"): [300] * 10}
    return L._panel(planned(conv, shaping=shaping), L.Scale.of(True))


def test_finding_per_panel():
    worse, paper = L._panel(planned(), L.Scale.of(True)), _paper_best_panel()
    assert L._finding([worse, paper]) == (
        "**Finding.** α × γ, shaping: clearly worse than α 0.05, γ 0.9 (P(best > paper) = "
        "1.00); α × γ, no shaping: the paper's point is the best cell (or ties with it).")
    assert L._compare(paper) == (
        "| α × γ | off | 100 %, 100 | α 0.05, γ 0.5 | 100 %, 100 | 0.980 [0.980, 0.980] | "
        "0.980 [0.980, 0.980] | 0.50 [0.50, 0.50] | γ: 0–100 %; α: 60–100 % |")


def test_finding_near_the_best_when_the_interval_reaches_one_half(monkeypatch):
    q = L._panel(planned(), L.Scale.of(True))
    seen = []

    def poi(lo):
        def f(x, y, reps):
            seen.append((x.tolist(), y.tolist(), reps))
            return Estimate(0.7, lo, 0.9)
        return f

    monkeypatch.setattr(L.robust, "probability_of_improvement", poi(0.5))
    assert L._finding([q]) == ("**Finding.** α × γ, shaping: near the best (P(best > paper) CI "
                               "contains 0.5).")
    assert seen == [([0.96] * 10, [0.9] * 10, 500)]
    monkeypatch.setattr(L.robust, "probability_of_improvement", poi(0.5001))
    assert L._finding([q]).endswith("clearly worse than α 0.05, γ 0.9 (P(best > paper) = 0.70).")
    seen.clear()
    monkeypatch.setattr(L.robust, "probability_of_improvement", poi(0.1))
    L._compare(q)
    assert seen == [([0.96] * 10, [0.9] * 10, 500)]


def test_compare_and_finding_without_the_paper_point_use_the_first_cell():
    conv = {("0.3", "0.6"): [1000] * 10, ("0.3", "0.7"): [-1] * 10,
            ("0.4", "0.6"): [-1] * 10, ("0.4", "0.7"): [-1] * 10}
    p = planned(conv)
    s = L.Scale(({"learner.alpha": ["0.3", "0.4"], "learner.gamma": ["0.6", "0.7"]},), 10,
                {True: (5000, 250)})
    q = L._panel(p, s)
    assert L._compare(q).startswith("| α × γ | on | 100 %, 1,000 | α 0.3, γ 0.6 | 100 %, 1,000 | "
                                    "0.800 [0.800, 0.800] |")
    assert L._finding([q]).endswith("the paper's point is the best cell (or ties with it).")


# ---------------------------------------------------------------- the section


def test_analyse_and_markdown(tmp_path, monkeypatch):
    figs = []
    monkeypatch.setattr(L, "_figure", lambda c, panels, grid: figs.append(
        (c, [q["keys"] for q in panels], grid)) or Path(f"beyond/f{len(figs)}.png"))
    monkeypatch.setattr(L, "cost_line", lambda c, cost, name: f"COST {cost.wall_s} {name}")
    monkeypatch.setattr(L.robust, "backend", lambda: "scipy")
    ld = {("0", "0.999"): [-1] * 10, ("0", "0.9999"): [400] * 10,
          ("0.95", "0.999"): [300] * 10, ("0.95", "0.9999"): [100] * 10}
    plans = [planned(command="c1"), planned(shaping=False, budget=10_000, command="c2"),
             planned(ld, keys=LD, command="c3")]
    c = ctx(tmp_path, seed=7)
    sec = L.LandscapeStudy().analyse(c, plans, Cost(3.0, 1.0, 0, 12))
    assert sec.name == "landscape" and sec.figures == [Path("beyond/f1.png"),
                                                       Path("beyond/f2.png")]
    g1, g2 = L.Scale.of(True).grids
    assert figs == [(c, [AG, AG], g1), (c, [LD], g2)]
    panels = sec.data["panels"]
    assert [set(q) for q in panels] == [{"keys", "shaping", "budget", "xs", "ys", "rate",
                                         "median"}] * 3
    np.testing.assert_array_equal(panels[2]["median"], [[np.inf, 400.0], [300.0, 100.0]])
    md = sec.markdown.split("\n")
    assert md[:9] == [
        "## 3. Parameter landscape", "",
        "**Question.** The paper says it \"studied … the effects of all parameters\" but shows "
        "no figure. Where does the paper's point (α 0.05, γ 0.5, λ 0.95, decay 0.9999) sit in "
        "the landscape, and how sensitive is learning to each parameter?", "",
        "**Runs.** `tasks/pick_place.yaml` with T(λ), 10 trials per cell, root seed 7; with "
        "shaping 5,000 transitions (checkpoint every 250), without 10,000 (every 500); the "
        "parameters not swept stay at the paper's values. Learned and the median as in "
        "section 1 (the median shown only where half the trials learned).", "",
        "COST 3.0 landscape", "",
        "![f1](beyond/f1.png)"]
    assert md[9:15] == [
        "![f2](beyond/f2.png)", "",
        "**The paper's point against the best cell** (speed score 1 − transitions to a "
        "correct policy / budget, 0 if not learned; IQM with stratified bootstrap 95 % CI, "
        "scipy; P(best > paper): probability of improvement):", "",
        "| grid | shaping | paper's point: learned, median | best cell | best: learned, "
        "median | IQM paper | IQM best | P(best > paper) | range of learned along each axis "
        "through the paper's point |",
        "|---|---|---|---|---|---|---|---|---|"]
    q = [L._panel(p, L.Scale.of(True)) for p in plans]
    assert md[15:18] == [L._compare(x) for x in q]
    assert md[17] == ("| λ × decay | on | 100 %, 100 | λ 0.95, decay 0.9999 | 100 %, 100 | "
                      "0.980 [0.980, 0.980] | 0.980 [0.980, 0.980] | 0.50 [0.50, 0.50] | "
                      "decay: 100–100 %; λ: 100–100 % |")
    assert md[18:27] == ["", L._finding(q), "", L.NO_SHAPING_NOTE, "",
                         "<details><summary>The sweeps</summary>", "", "    c1", "    c2"]
    assert md[27:] == ["    c3", "", "</details>", ""]
    assert L.NO_SHAPING_NOTE == (
        "**The no-shaping cells are one set of random paths, not independent evidence.** "
        "Until the first reward every value is 0, so with random tie-breaking every choice "
        "before discovery is uniform whatever α, γ, λ or the decay, and all cells share the "
        "root seed: each cell replays the same trials' paths up to their first completion, "
        "so the same trials discover the sequence in every cell (the equal percentages above "
        "are one draw repeated). The exact chance of that draw is the random-walk probability "
        "of `dftseq.analysis.random_discovery` (10.25 % within 150,000 transitions on this "
        "task); only what happens after discovery (λ = 0: fewer of the discovering trials end "
        "correct) differs between cells.")


# ---------------------------------------------------------------- the figure


@pytest.fixture
def captured(monkeypatch):
    figs = {}

    def save(fig, out_dir, stem, output=None):
        figs[stem] = (fig, out_dir)
        return [Path(out_dir) / f"{stem}.png", Path(out_dir) / f"{stem}.svg"]

    monkeypatch.setattr(L, "save", save)
    return figs


def _texts(ax):
    return [(t.get_position(), t.get_text(), t.get_color()) for t in ax.texts]


def test_figure(tmp_path, captured):
    s = L.Scale.of(True)
    on, off = L._panel(planned(), s), _paper_best_panel()
    c = ctx(tmp_path)
    path = L._figure(c, [off, on], s.grids[0])  # the shaping row comes first anyway
    assert path == c.fig_dir / "landscape_alpha_gamma.png"
    fig, out_dir = captured["landscape_alpha_gamma"]
    assert out_dir == c.fig_dir
    assert tuple(fig.get_size_inches()) == pytest.approx((10, 7.5))
    assert fig.get_suptitle() == ("T(λ), pick_place: α × γ (red box: the paper's point, cyan: "
                                  "best cell)")
    assert fig._suptitle.get_fontsize() == 10
    rate_on, med_on, rate_off, med_off = fig.axes[:4]
    assert len(fig.axes) == 4 + 4  # every panel has a finite value: a colour bar each
    assert [cb._colorbar_info["shrink"] for cb in fig.axes[4:]] == [0.85] * 4
    assert [cb._colorbar_info["parents"] for cb in fig.axes[4:]] == [[a] for a in fig.axes[:4]]
    assert rate_on.get_title() == "shaping: fraction learned in 5,000"
    assert med_on.get_title() == "shaping: log10 median transitions to a correct policy"
    assert rate_off.get_title() == "no shaping: fraction learned in 5,000"
    assert med_off.get_title() == "no shaping: log10 median transitions to a correct policy"
    for ax in fig.axes[:4]:
        assert (ax.get_xlabel(), ax.get_ylabel()) == ("γ", "α")
        assert list(ax.get_xticks()) == [0, 1] and list(ax.get_yticks()) == [0, 1]
        assert [t.get_text() for t in ax.get_xticklabels()] == ["0.5", "0.9"]
        assert [t.get_text() for t in ax.get_yticklabels()] == ["0.05", "0.2"]
        assert all(t.get_fontsize() == 6 and t.get_ha() == "center" and t.get_va() == "center"
                   for t in ax.texts)
    assert _texts(rate_on) == [((0, 0), "1.00", "black"), ((1, 0), "1.00", "black"),
                               ((0, 1), "0.50", "white"), ((1, 1), "0.00", "white")]
    assert _texts(med_on) == [((0, 0), "0.5k", "black"), ((1, 0), "0.2k", "black"),
                              ((0, 1), "1.0k", "black"), ((1, 1), "> budget", "black")]
    assert [t[1:] for t in _texts(rate_off)] == [("1.00", "black"), ("0.00", "white"),
                                                 ("0.60", "black"), ("1.00", "black")]
    (im,) = rate_on.get_images()
    np.testing.assert_array_equal(im.get_array(), [[1.0, 1.0], [0.5, 0.0]])
    assert im.get_clim() == (0, 1) and im.origin == "lower" and rate_on.get_aspect() == "auto"
    assert im.get_cmap().name.startswith("viridis")
    assert to_rgba(im.get_cmap().get_bad()) == to_rgba("lightgrey")
    (im,) = med_on.get_images()
    data = np.ma.filled(im.get_array().astype(float), np.nan)
    np.testing.assert_allclose(data, [[math.log10(500), math.log10(200)], [3.0, np.nan]])
    assert im.get_clim() == pytest.approx((math.log10(200), 3.0))
    assert im.get_cmap().name.startswith("YlOrRd")
    assert to_rgba(im.get_cmap().get_bad()) == to_rgba("lightgrey")
    # boxes: cyan on the best cell (α 0.05, γ 0.9: row 0, column 1), red on the paper's
    cyan, red = rate_on.patches
    assert (cyan.get_xy(), cyan.get_width(), cyan.get_height()) == ((0.5, -0.5), 1.0, 1.0)
    assert to_rgba(cyan.get_edgecolor()) == to_rgba("cyan") and not cyan.get_fill()
    assert cyan.get_linewidth() == 2
    assert red.get_xy() == pytest.approx((-0.4, -0.4))
    assert (red.get_width(), red.get_height()) == pytest.approx((0.8, 0.8))
    assert to_rgba(red.get_edgecolor()) == to_rgba("red")
    cyan, red = rate_off.patches  # the paper's point is the best: the boxes nest
    assert cyan.get_xy() == (-0.5, -0.5) and red.get_xy() == pytest.approx((-0.4, -0.4))
    assert not rate_on.spines["top"].get_visible()  # styled


def test_figure_without_a_paper_point_or_a_finite_median(tmp_path, captured):
    conv = {("0", "0.999"): [-1] * 10, ("0", "0.99"): [-1] * 10,
            ("0.5", "0.999"): [-1] * 10, ("0.5", "0.99"): [-1] * 10}
    grid = {"learner.lambda": ["0", "0.5"], "exploration.decay": ["0.999", "0.99"]}
    s = L.Scale((grid,), 10, {True: (5000, 250)})
    q = L._panel(planned(conv, keys=LD), s)
    path = L._figure(ctx(tmp_path), [q], grid)
    assert path.name == "landscape_lambda_decay.png"
    fig, _ = captured["landscape_lambda_decay"]
    assert fig.get_suptitle().startswith("T(λ), pick_place: λ × decay (red box")
    rate, med = fig.axes[:2]
    assert len(fig.axes) == 4 + 1  # the rates have a colour bar, the all-inf medians none
    assert len(rate.patches) == 1 and to_rgba(rate.patches[0].get_edgecolor()) == to_rgba(
        "cyan")
    assert (rate.get_xlabel(), rate.get_ylabel()) == ("decay", "λ")
    assert [t.get_text() for t in med.texts] == ["> budget"] * 4


def test_box():
    b = L._box(3, 2, "red", 0.25)
    assert b.get_xy() == (2.75, 1.75) and (b.get_width(), b.get_height()) == (0.5, 0.5)
    assert not b.get_fill() and b.get_linewidth() == 2
    assert to_rgba(b.get_edgecolor()) == to_rgba("red")
