"""Study 2 ("where SARSA breaks") on hand-made cells: its plan, crossovers per seed and
pooled, the separation verdicts and the text of its section (figures stubbed out)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from dftseq.study import core, failure
from dftseq.study.execute import CellData, Cost
from dftseq.sweep.summary import wilson


def cell(conv, kind="sarsa", seed=None, pc=None, budget=1000) -> CellData:
    conv = np.asarray(conv, dtype=np.int64)
    values = {"learner.kind": kind} | ({} if seed is None else {"run.seed": str(seed)})
    return CellData(values, Path("run"), conv, conv, conv,
                    np.asarray(pc if pc is not None else (conv >= 0) * 1.0, np.float64), budget)


def test_scales():
    q = failure.Scale.of(True)
    assert q == failure.Scale((0.0, 0.5, 0.9), 10, 20_000, 500, (0.6, 0.7, 0.8), (0, 1, 2))
    f = failure.Scale.of(False)
    assert f.ps == (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9)
    assert f.fine_ps == (0.6, 0.625, 0.65, 0.675, 0.7, 0.725, 0.75, 0.775, 0.8)
    assert (f.trials, f.budget, f.every, f.seeds) == (100, 150_000, 1000, (0, 1, 2))
    assert failure.FailureStudy.name == "failure"
    assert failure.FailureStudy.title == "Where SARSA(λ) breaks"


def test_plans_cover_both_options_and_the_fine_grid(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(failure, "plan", lambda ctx, study, task, grid, sets, meta:
                        calls.append((study, task.name, grid, sets, meta)) or meta)
    ctx = core.Context(quick=True, out=tmp_path, sweeps_dir=tmp_path)
    out = failure.FailureStudy().plans(ctx)
    assert len(out) == 3 + 3 + 3
    sets = {"run.trials": 10, "run.transitions": 20_000, "run.checkpoint_every": 500}
    kinds = {"learner.kind": ["tlearn", "sarsa", "qlambda"]}
    assert calls[0] == ("failure", "high_failure_p00_wrong.yaml", kinds, sets,
                        {"p": 0.0, "wrong": True})
    assert calls[4] == ("failure", "high_failure_p50_nowrong.yaml", kinds, sets,
                        {"p": 0.5, "wrong": False})
    assert calls[8] == ("failure", "high_failure_p80_wrong.yaml",
                        {"learner.kind": ["sarsa"], "run.seed": [0, 1, 2]}, sets,
                        {"p": 0.8, "wrong": True, "fine": True})
    assert (tmp_path / "study-failure-quick" / "tasks" / "high_failure_p90_nowrong.yaml").is_file()


def row(p, r, kind="sarsa", wrong=True, seed=0, c=None):
    return {"p": p, "wrong": wrong, "kind": kind, "rate": r, "seed": seed, "cell": c}


def test_measured_crossover_edges():
    assert failure.measured_crossover([], True, "sarsa") is None
    first = [row(0.2, (0.4, 0, 1)), row(0.1, (0.45, 0, 1))]  # sorted by p: 0.1 first
    assert failure.measured_crossover(first, True, "sarsa") == 0.1
    never = [row(0.1, (0.5, 0, 1)), row(0.2, (0.9, 0, 1))]  # 0.5 is not below one half
    assert failure.measured_crossover(never, True, "sarsa") is None
    assert failure.measured_crossover(first, True, "tlearn") is None
    assert failure.measured_crossover(first, False, "sarsa") is None
    # 0.8 at 0.1, 0.2 at 0.4: 0.1 + (0.8 - 0.5) / 0.6 * 0.3 = 0.25
    assert failure.measured_crossover([row(0.1, (0.8, 0, 1)), row(0.4, (0.2, 0, 1))],
                                      True, "sarsa") == pytest.approx(0.25)


def _fine():
    """Two seeds, p 0.6 and 0.7: seed 0 falls from 8/10 to 2/10, seed 1 from 6/10 to 4/10."""
    out = []
    for seed, (a, b) in enumerate(((8, 2), (6, 4))):
        for p, k in ((0.6, a), (0.7, b)):
            c = cell([5] * k + [-1] * (10 - k), seed=seed)
            out.append(row(p, (k / 10, 0, 1), seed=seed, c=c))
    out.append(row(0.6, (0.0, 0, 0), kind="tlearn", c=cell([-1] * 10)))  # not pooled
    return out


def test_pooled_rates_and_crossovers_over_seeds():
    pooled = failure._pooled(_fine(), "sarsa")
    assert [r["p"] for r in pooled] == [0.6, 0.7]
    assert pooled[0]["rate"] == (14 / 20, *wilson(14, 20))
    assert pooled[1]["rate"] == (6 / 20, *wilson(6, 20))
    assert {r["kind"] for r in pooled} == {"sarsa"} and all(r["wrong"] for r in pooled)
    s = failure.Scale((0.0,), 10, 1000, 10, (0.6, 0.7), (0, 1))
    c = failure._crossovers(_fine(), s)["sarsa"]
    # seed 0: 0.6 + 0.3 / 0.6 * 0.1 = 0.65; seed 1: 0.6 + 0.1 / 0.2 * 0.1 = 0.65
    assert c["per_seed"] == [pytest.approx(0.65), pytest.approx(0.65)]
    assert c["mean"] == pytest.approx(0.65) and c["ci"] == [pytest.approx(0.65)] * 2
    # pooled 0.7 -> 0.3: 0.6 + 0.2 / 0.4 * 0.1 = 0.65
    assert c["pooled"] == pytest.approx(0.65)
    assert c["pooled_rates"] == [(0.6, 0.7, *wilson(14, 20)), (0.7, 0.3, *wilson(6, 20))]


def test_crossover_interval_is_a_t_interval_over_the_seeds():
    fine = []
    for seed, k in enumerate((2, 4, 3)):  # at p 0.7 below one half; 0.6 all learned
        fine.append(row(0.6, (1.0, 0, 1), seed=seed, c=cell([5] * 10, seed=seed)))
        fine.append(row(0.7, (k / 10, 0, 1), seed=seed, c=cell([5] * k + [-1] * (10 - k))))
    s = failure.Scale((0.0,), 10, 1000, 10, (0.6, 0.7), (0, 1, 2))
    c = failure._crossovers(fine, s)["sarsa"]
    per = [0.6 + 0.5 / (1 - k / 10) * 0.1 for k in (2, 4, 3)]
    assert c["per_seed"] == pytest.approx(per)
    half = stats.t.ppf(0.975, 2) * np.std(per, ddof=1) / np.sqrt(3)
    assert c["mean"] == pytest.approx(np.mean(per))
    assert c["ci"] == pytest.approx([np.mean(per) - half, np.mean(per) + half])


def test_one_crossing_seed_has_no_interval():
    fine = [row(0.6, (1.0, 0, 1), seed=0, c=cell([5] * 10)),
            row(0.7, (0.0, 0, 1), seed=0, c=cell([-1] * 10)),
            row(0.6, (1.0, 0, 1), seed=1, c=cell([5] * 10)),
            row(0.7, (1.0, 0, 1), seed=1, c=cell([5] * 10))]
    c = failure._crossovers(fine, failure.Scale((0.0,), 10, 1000, 10, (0.6, 0.7), (0, 1)))
    assert c["sarsa"]["per_seed"] == [pytest.approx(0.65), None]
    assert c["sarsa"]["mean"] == pytest.approx(0.65) and c["sarsa"]["ci"] is None
    none = failure._crossovers([r for r in fine if r["seed"] == 1],
                               failure.Scale((0.0,), 10, 1000, 10, (0.6, 0.7), (1,)))
    assert none["sarsa"]["mean"] is None and none["sarsa"]["ci"] is None


def test_fmt_p():
    assert failure._fmt_p(None) == "none below 0.999"
    assert failure._fmt_p(0.456) == "0.46"


THEORY = {"eps_end": 0.223, "fixed_eps0": 0.7, "fixed_eps_end": 0.62, "frontier_eps0": 0.35,
          "frontier_eps_end": None, "nowrong_eps0": None, "nowrong_eps_end": None}


def test_fine_lines_table_and_predictions_inside_the_interval():
    s = failure.Scale((0.0,), 10, 1000, 10, (0.6, 0.625, 0.65), (0, 1))
    fine = {"sarsa": {"per_seed": [0.61, None], "mean": 0.64, "ci": [0.6, 0.71],
                      "pooled": 0.6449}}
    lines = failure._fine_lines(fine, s, Path("beyond/failure_crossover.png"), THEORY)
    assert lines[0] == (
        "**The crossover over seeds.** p = 0.600–0.650 in steps of 0.025, root seeds 0, 1 "
        "(10 trials each), wrong option on; per seed the p where the learned fraction first "
        "falls below 50 % (interpolated linearly), their mean with a t 95 % interval over the "
        "seeds, and the crossover of the trials of all seeds pooled:")
    assert lines[1:5] == ["", "| learner | per seed | mean [t 95 % CI] | pooled |",
                          "|---|---|---|---|", "| SARSA(λ) | 0.610, - | 0.640 [0.600, 0.710] "
                          "| 0.645 |"]
    assert lines[5:] == [
        "", "Predictions of the expected-value argument (below) inside SARSA(λ)'s interval: "
        "fixed point, ε = 0 (0.70), fixed point, final ε (0.62).", "",
        "![crossover over seeds](beyond/failure_crossover.png)", ""]
    fine["sarsa"].update(ci=None, pooled=None)
    lines = failure._fine_lines(fine, failure.Scale((0.0,), 10, 1000, 10, (0.6,), (0,)),
                                Path("x.png"), THEORY)
    assert "in steps of -," in lines[0]
    assert lines[4] == "| SARSA(λ) | 0.610, - | - | - |"
    assert lines[5:] == ["", "![crossover over seeds](beyond/x.png)", ""]
    fine["sarsa"]["ci"] = [0.0, 0.1]
    lines = failure._fine_lines(fine, s, Path("x.png"), THEORY)
    assert lines[6].endswith("interval: none.")


def _rows(t_pc, s_pc, t_rate, s_rate, wrong):
    q = ([[0.5] * 4] * 2, [(0.5, 0.0, 1.0)] * 2)  # Q(λ): not compared here
    return [{"p": p, "wrong": wrong, "kind": k, "rate": r, "cell": cell([1], pc=pc)}
            for k, pcs, rates in (("tlearn", t_pc, t_rate), ("sarsa", s_pc, s_rate),
                                  ("qlambda", *q))
            for p, pc, r in zip((0.1, 0.2), pcs, rates, strict=True)]


def test_separation_verdicts():
    one, zero = [1.0] * 4, [0.0] * 4
    on = _rows([one, one], [zero, zero], [(1.0, 0.8, 1.0), (0.9, 0.7, 1.0)],
               [(0.2, 0.0, 0.5), (0.8, 0.6, 0.95)], True)
    off = _rows([one, zero], [one, zero], [(0.5, 0.3, 0.7), (0.5, 0.3, 0.7)],
                [(0.5, 0.3, 0.7), (0.4, 0.2, 0.6)], False)
    lines = failure._separation(on + off)
    assert lines[0].startswith("**T(λ) against SARSA(λ)** (probability that a T(λ) trial")
    assert lines[2] == (
        "- wrong option on: P(T > SARSA) = 1.000 [1.000, 1.000]: they separate; learned "
        "fractions with non-overlapping Wilson intervals at p = 0.1; the largest gap in "
        "learned fraction at one p is 80 points (p = 0.1).")
    assert lines[3] == (
        "- wrong option off: P(T > SARSA) = 0.500 [0.500, 0.500]: they do not separate (the "
        "CI contains 0.5); the Wilson intervals of the learned fractions overlap at every p; "
        "the largest gap in learned fraction at one p is 10 points (p = 0.2).")
    assert lines[-1] == "" and len(lines) == 5
    worse = _rows([zero, zero], [one, one], [(0.0, 0.0, 0.1)] * 2, [(0.0, 0.0, 0.1)] * 2, True)
    assert "= 0.000 [0.000, 0.000]: they separate;" in failure._separation(worse + off)[2]


def test_derivation_states_each_prediction():
    lines = failure._derivation(THEORY, {(True, "sarsa"): 0.664})
    assert lines[0].startswith("**Why SARSA breaks: the expected-value argument.**")
    assert "    Q(orient, reach)  = (1 − p)·(1 + γ·V(reach)) + p·γ·V(F)" in lines
    i = lines.index("    Q(orient, reach)  = (1 − p)·(1 + γ·V(reach)) + p·γ·V(F)")
    assert lines[i + 1] == ("    Q(orient, search) = 0.95·γ·V(search) + 0.05·γ·V(F)      "
                            "(search: reward 0, back to the start of the sequence)")
    i = next(k for k, t in enumerate(lines) if t.startswith("- with every"))
    assert lines[i] == ("- with every value learned (the fixed point of the correct policy): "
                        "p* = 0.70 at ε = 0 (also Q(λ)'s), 0.62 at the run's final ε = 0.22;")
    assert lines[i + 1] == (
        "- at the frontier (when the learner first reaches a hard step and nothing after it "
        "has value yet, so V(reach) is only its shaping step): p* = 0.35 at ε = 0, none below "
        "0.999 at the final ε;")
    assert lines[i + 2] == ("- without the reliable wrong option: p* = none below 0.999 (the "
                         "alternatives fail for sure, so the correct choice stays the best).")
    assert lines[i + 3:i + 4] == [""] and lines[-1] is lines[i + 4]
    assert lines[i + 4].startswith("Measured on the coarse grid: SARSA(λ) falls below 50 % "
                                "learned at p ≈ 0.66. The four predictions span [0.35, 0.70]:")


def test_check_text():
    text = failure._check(0.5, THEORY)
    assert text.startswith("The four predictions span [0.35, 0.70]: between its extreme "
                           "assumptions (every value learned or nothing after the hard step,")
    assert text.endswith("Which single prediction the measured crossover (with its CI over "
                         "seeds, above) matches is the testable part.")
    assert failure._check(None, THEORY) == ("It never does within the swept p, so the "
                                            "prediction is not tested here.")


def test_analyse_and_markdown(tmp_path, monkeypatch):
    monkeypatch.setattr(failure, "_theory", lambda s: THEORY)
    for name in ("_figure", "_profile"):
        monkeypatch.setattr(failure, name, lambda rows, theory=None, ctx=None, n=name:
                            Path(f"{n[1:]}.png"))
    monkeypatch.setattr(failure, "_cross_figure", lambda *a: Path("cross.png"))
    monkeypatch.setattr(failure.robust, "backend", lambda: "scipy")
    planned = []
    for wrong in (True, False):
        for p, ks in ((0.0, (10, 10, 9)), (0.5, (9, 2, 8))):
            cells = [cell([7] * k + [-1] * (10 - k), kind=kind, pc=[1.0] * k + [0.5] * (10 - k))
                     for kind, k in zip(failure.KINDS, ks, strict=True)]
            pl = core.Planned({"p": p, "wrong": wrong}, None, f"dftseq sweep p{p} {wrong}")
            pl.cells = cells
            planned.append(pl)
    fine = core.Planned({"p": 0.6, "wrong": True, "fine": True}, None, "dftseq sweep fine")
    fine.cells = [cell([1] * 3 + [-1] * 7, seed=sd) for sd in (0, 1, 2)]
    planned.append(fine)
    ctx = core.Context(quick=True, out=tmp_path, sweeps_dir=tmp_path, seed=3)
    sec = failure.FailureStudy().analyse(ctx, planned, Cost(1.0, 2.0, 0, 13))
    assert sec.name == "failure"
    assert sec.figures == [Path("figure.png"), Path("cross.png"), Path("profile.png")]
    rows = sec.data["rows"]
    assert len(rows) == 15 and all("cell" not in r for r in rows)
    assert rows[0] == {"p": 0.0, "wrong": True, "kind": "tlearn", "rate": (1.0, *wilson(10, 10)),
                       "correct": [7.0, 7.0, 7.0], "pc": 1.0, "seed": 3}
    assert rows[-1]["seed"] == 2 and rows[-1]["fine"] is True
    assert rows[4]["kind"] == "sarsa" and rows[4]["p"] == 0.5
    assert rows[4]["correct"] == [np.inf] * 3 and rows[4]["pc"] == pytest.approx(0.6)
    assert sec.data["theory"] is THEORY
    assert sec.data["crossovers"]["sarsa"]["per_seed"] == [0.6, 0.6, 0.6]
    md = sec.markdown.splitlines()
    assert md[0] == "## 2. Where SARSA(λ) breaks"
    assert "(ε = 0.22 at the end), 10 trials × 20,000 transitions per cell (checkpoint every " \
           "500), root seed 3, T(λ), SARSA(λ), Q(λ) on the same seeds." in md[4]
    assert md[8] == "![failure](beyond/figure.png)"
    assert md[10] == (
        "**Finding.** On the coarse grid (one seed, steps of 0.1) the learned fraction falls "
        "below 50 % at p ≈ T(λ): none below 0.999; SARSA(λ): 0.31; Q(λ): none below 0.999 "
        "with the reliable wrong option; without it at p ≈ T(λ): none below 0.999; SARSA(λ): "
        "0.31; Q(λ): none below 0.999.")  # 0.5 / 0.8 * 0.5 = 0.3125
    i = md.index("| wrong option | T(λ) | SARSA(λ) | Q(λ) |")
    assert md[i - 2] == ("**Robust aggregates over all p** (final policy correctness, IQM with "
                         "stratified bootstrap 95 % CI, scipy):")
    assert md[i + 1] == "|---|---|---|---|"
    assert md[i + 2].startswith("| on | 1.000 [1.000, 1.000] | ")
    assert md[i + 3].startswith("| off | 1.000 [1.000, 1.000] | ")
    assert md[i + 5] == "![performance profiles](beyond/profile.png)"
    j = md.index("| p | wrong option | learner | learned | correct policy | final policy "
                 "correctness |")
    assert md[j + 1] == "|---|---|---|---|---|---|"
    assert md[j + 2] == "| 0.0 | on | tlearn | 100 % [72, 100] | 7 [7, 7] | 1.000 |"
    assert md[j + 7] == "| 0.5 | on | qlambda | 80 % [49, 94] | 7 [7, 7] | 0.900 |"
    assert md[j + 9] == "| 0.0 | off | sarsa | 100 % [72, 100] | 7 [7, 7] | 1.000 |"
    assert md[j + 12] == "| 0.5 | off | sarsa | 20 % [6, 51] | > budget | 0.600 |"
    assert md[j + 14:j + 17] == ["", "<details><summary>The sweeps</summary>", ""]
    assert md[j + 17] == "    dftseq sweep p0.0 True"
    assert md[j + 21] == "    dftseq sweep fine"
    assert md[j + 22:] == ["", "</details>"]


# ---------------------------------------------------------------- figures (captured, not saved)


@pytest.fixture
def captured(monkeypatch):
    figs = {}

    def save(fig, out_dir, stem, output=None):
        figs[stem] = fig
        return [Path(out_dir) / f"{stem}.png"]

    monkeypatch.setattr(failure, "save", save)
    return figs


def _labels(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


def _coarse_rows():
    rows = []
    for wrong in (True, False):
        for p, ks in ((0.0, (10, 10, 9)), (0.5, (9, 2, 8))):
            for kind, k in zip(failure.KINDS, ks, strict=True):
                c = cell([7] * k + [-1] * (10 - k), kind=kind, pc=[1.0] * k + [0.5] * (10 - k))
                rows.append({"p": p, "wrong": wrong, "kind": kind, "rate": (k / 10, 0.1, 1.0),
                             "correct": [5.0, 7.0, np.inf] if k > 5 else [np.inf] * 3,
                             "cell": c})
    return rows


def test_figure_rates_medians_and_predictions(tmp_path, captured):
    ctx = core.Context(quick=True, out=tmp_path, sweeps_dir=tmp_path)
    path = failure._figure(_coarse_rows(), THEORY, ctx)
    assert path == tmp_path / "beyond" / "failure.png"
    axes = captured["failure"].axes
    assert len(axes) == 4
    on_rate, off_rate, on_med, off_med = axes
    assert on_rate.get_title() == "reliable wrong option on"
    assert off_rate.get_title() == "reliable wrong option off"
    assert on_med.get_title() == "median [IQR] where half learned, wrong option on"
    assert on_rate.get_xlabel() == "failure probability p of the two hard steps"
    assert on_rate.get_ylabel() == "fraction learned (Wilson 95 %)"
    assert on_med.get_ylabel() == "transitions to a correct policy"
    assert on_med.get_yscale() == "log" and on_rate.get_ylim() == pytest.approx((-0.03, 1.03))
    assert _labels(on_rate) == ["SARSA predicted: fixed point, ε=0",
                                "SARSA predicted: frontier, ε=0", "T(λ)", "SARSA(λ)", "Q(λ)"]
    assert _labels(off_rate) == ["T(λ)", "SARSA(λ)", "Q(λ)"]  # no predictions without it
    # rates: SARSA's series offset by 0 on x, T(λ) by -0.008, Q(λ) by +0.008
    series = {c.get_label(): c.lines[0] for c in on_rate.containers}
    t, s, q = (series[lab] for lab in failure.LEARNER.values())
    np.testing.assert_allclose(t.get_xdata(), [-0.008, 0.492])
    np.testing.assert_allclose(s.get_xdata(), [0.0, 0.5])
    np.testing.assert_allclose(s.get_ydata(), [1.0, 0.2])
    np.testing.assert_allclose(q.get_xdata(), [0.008, 0.508])
    assert s.get_color() == failure.learner_colour("sarsa") and s.get_marker() == "s"
    assert t.get_marker() == "o" and q.get_marker() == "^"
    vlines = [ln for ln in on_rate.get_lines() if ln.get_label().startswith("SARSA predicted")]
    assert [ln.get_xdata()[0] for ln in vlines] == [0.7, 0.35]
    assert [ln.get_linestyle() for ln in vlines] == [":", "--"]
    # medians only where half learned: SARSA at p 0.5 (2 of 10) has none
    meds = {c.get_label(): c.lines[0] for c in on_med.containers}
    np.testing.assert_allclose(meds["SARSA(λ)"].get_xdata(), [0.0])
    np.testing.assert_allclose(meds["SARSA(λ)"].get_ydata(), [7.0])
    np.testing.assert_allclose(meds["T(λ)"].get_xdata(), [0.0, 0.5])
    _figure_style(captured["failure"], on_rate, on_med, series, vlines)


def _bars(container):
    """(lower, upper) ends of each error bar of an errorbar container."""
    (segs,) = container.lines[2]
    return [(float(sg[0][1]), float(sg[1][1])) for sg in segs.get_segments()]


def _figure_style(fig, on_rate, on_med, series, vlines):
    from matplotlib.colors import to_rgba

    assert tuple(fig.get_size_inches()) == pytest.approx((10.0, 6.5))
    for kind, label in failure.LEARNER.items():
        assert to_rgba(series[label].get_color()) == to_rgba(failure.learner_colour(kind))
    bars = {c.get_label(): c for c in on_rate.containers}
    # rate bars: from the Wilson bounds (0.1, 1.0) of each cell
    assert np.ravel(_bars(bars["SARSA(λ)"])) == pytest.approx([0.1, 1.0, 0.1, 1.0])
    assert all(c.get_markersize() == 4 for c in bars["SARSA(λ)"].lines[1])  # capsize 2
    med = {c.get_label(): c for c in on_med.containers}
    # median 7 with quartiles [5, inf]: the upper end falls back to the median
    assert np.ravel(_bars(med["T(λ)"])) == pytest.approx([5.0, 7.0, 5.0, 7.0])
    assert all(c.get_markersize() == 4 for c in med["T(λ)"].lines[1])
    assert to_rgba(med["T(λ)"].lines[0].get_color()) == to_rgba(failure.learner_colour("tlearn"))
    assert all(to_rgba(ln.get_color()) == to_rgba("grey") and ln.get_linewidth() == 1
               for ln in vlines)
    half = next(ln for ln in on_rate.get_lines() if list(ln.get_ydata()) == [0.5, 0.5])
    assert to_rgba(half.get_color()) == to_rgba("black") and half.get_linewidth() == 0.5
    assert on_rate.get_legend()._loc == 0  # "best"
    assert on_med.get_xlabel() == "failure probability p of the two hard steps"


def test_cross_figure(tmp_path, captured):
    fine = []
    for seed, ks in enumerate(((8, 2), (6, 4))):
        for p, k in zip((0.6, 0.7), ks, strict=True):
            fine.append(row(p, (k / 10, 0, 1), seed=seed, c=cell([5] * k + [-1] * (10 - k))))
    s = failure.Scale((0.0,), 10, 1000, 10, (0.6, 0.7), (0, 1))
    cross = failure._crossovers(fine, s)
    ctx = core.Context(quick=True, out=tmp_path, sweeps_dir=tmp_path)
    theory = {**THEORY, "frontier_eps_end": 0.66}
    path = failure._cross_figure(fine, cross, theory, s, ctx)
    assert path.name == "failure_crossover.png"
    (ax,) = captured["failure_crossover"].axes
    assert ax.get_title() == "SARSA(λ): the crossover over seeds"
    assert ax.get_ylabel() == "fraction learned"
    assert _labels(ax) == ["seed 0", "seed 1", "crossover: t 95 % CI",
                           "predicted: fixed point, final ε", "predicted: frontier, final ε",
                           "2 seeds pooled (Wilson 95 %)"]
    seed0 = next(ln for ln in ax.get_lines() if ln.get_label() == "seed 0")
    np.testing.assert_allclose(seed0.get_ydata(), [0.8, 0.2])
    assert seed0.get_alpha() == 0.35
    (pooled,) = (c.lines[0] for c in ax.containers)
    np.testing.assert_allclose(pooled.get_ydata(), [0.7, 0.3])
    assert pooled.get_marker() == "s"
    pred = [ln for ln in ax.get_lines() if ln.get_label().startswith("predicted")]
    assert [ln.get_xdata()[0] for ln in pred] == [0.62, 0.66]
    _cross_style(captured["failure_crossover"], ax, seed0, pooled, pred)


def _cross_style(fig, ax, seed0, pooled, pred):
    """What a reader sees: size, colours, widths, error bars, the shaded interval."""
    from matplotlib.colors import to_rgba

    sarsa = to_rgba(failure.learner_colour("sarsa"))
    assert tuple(fig.get_size_inches()) == pytest.approx((5.0, 3.6))
    assert to_rgba(seed0.get_color()) == sarsa and seed0.get_linewidth() == 1
    assert to_rgba(pooled.get_color()) == sarsa and pooled.get_linewidth() == 2
    (bars,) = ax.containers
    caps = bars.lines[1]
    assert caps and all(c.get_markersize() == 4 for c in caps)  # capsize 2 -> 4 points
    (segs,) = bars.lines[2]
    lo_hi = [float(v) for sg in segs.get_segments() for v in (sg[0][1], sg[1][1])]
    assert lo_hi == pytest.approx([*wilson(14, 20), *wilson(6, 20)])
    assert to_rgba(segs.get_colors()[0]) == sarsa
    assert [ln.get_linestyle() for ln in pred] == [":", "-."]
    assert all(to_rgba(ln.get_color()) == to_rgba("black") and ln.get_linewidth() == 1
               for ln in pred)
    (span,) = ax.patches
    assert span.get_facecolor() == pytest.approx(to_rgba("grey", 0.2))
    half = next(ln for ln in ax.get_lines() if list(ln.get_ydata()) == [0.5, 0.5])
    assert to_rgba(half.get_color()) == to_rgba("black") and half.get_linewidth() == 0.5
    assert ax.get_xlabel() == "failure probability p of the two hard steps"
    assert ax.get_ylim() == pytest.approx((-0.03, 1.03))
    legend = ax.get_legend()
    assert legend._loc == 3  # lower left (apply_style sets the legend font size)


def test_profile_figure(tmp_path, captured):
    ctx = core.Context(quick=True, out=tmp_path, sweeps_dir=tmp_path)
    failure._profile(_coarse_rows(), ctx)
    on, off = captured["failure_profile"].axes
    assert on.get_title() == "performance profile, wrong option on"
    assert off.get_title() == "performance profile, wrong option off"
    assert on.get_xlabel() == "final policy correctness τ"
    assert on.get_ylabel() == "fraction of trials (all p) ≥ τ"
    assert _labels(on) == ["T(λ)", "SARSA(λ)", "Q(λ)"]
    s = on.get_lines()[1]
    np.testing.assert_allclose(s.get_xdata(), np.linspace(0, 1, 29))
    # SARSA, wrong option on: 12 of 20 trials end at 1.0, 8 at 0.5
    y = s.get_ydata()
    assert y[0] == 1.0 and y[14] == 1.0 and y[15] == pytest.approx(0.6) and y[-1] == 0.6
    assert s.get_drawstyle() == "steps"
    from matplotlib.colors import to_rgba

    fig = captured["failure_profile"]
    assert tuple(fig.get_size_inches()) == pytest.approx((10.0, 3.4))
    assert to_rgba(s.get_color()) == to_rgba(failure.learner_colour("sarsa"))
    bands = on.collections
    assert len(bands) == 3
    assert tuple(bands[1].get_facecolor()[0]) == pytest.approx(
        to_rgba(failure.learner_colour("sarsa"), 0.15))
    assert _labels(off) == ["T(λ)", "SARSA(λ)", "Q(λ)"]


def test_theory_asks_for_each_crossover(monkeypatch):
    seen = []
    answers = iter([0.7, 0.4, None, None, 0.6, None, None, 0.9])

    def crossover(fn, gamma, eps):
        seen.append((fn(0.3), gamma, eps))
        return next(answers)

    monkeypatch.setattr(failure.expected, "crossover", crossover)
    monkeypatch.setattr(failure.expected, "frontier", lambda w, j: ("front", w, j))
    monkeypatch.setattr(failure, "_world", lambda p, wrong=True: (p, wrong))
    s = failure.Scale((0.0,), 10, 1000, 10, (0.6,), (0,))
    out = failure._theory(s)
    eps = 0.999 * 0.99999 ** 1000
    assert out == {"eps_end": pytest.approx(eps), "fixed_eps0": 0.7, "frontier_eps0": 0.4,
                   "nowrong_eps0": None, "fixed_eps_end": 0.6, "frontier_eps_end": None,
                   "nowrong_eps_end": 0.9}
    hard = [failure.PICK.index("reach"), failure.PICK.index("close_gripper")]
    assert hard == [3, 4]
    w, nw = (0.3, True), (0.3, False)
    assert seen == [(w, 0.5, 0.0), (("front", w, 3), 0.5, 0.0), (("front", w, 4), 0.5, 0.0),
                    (nw, 0.5, 0.0), (w, 0.5, pytest.approx(eps)),
                    (("front", w, 3), 0.5, pytest.approx(eps)),
                    (("front", w, 4), 0.5, pytest.approx(eps)), (nw, 0.5, pytest.approx(eps))]


def test_world_is_the_generated_high_failure_task():
    w = failure._world(0.7)
    i, j = (w.behaviours.index(b) for b in ("orient_arm", "reach"))
    assert w.fail_prob[i, j] == pytest.approx(0.7)
    assert w.fail_prob[0, 0] == pytest.approx(0.05)  # searching again: possible anywhere
    assert failure._world(0.7, False).fail_prob[i, 0] == 1.0
