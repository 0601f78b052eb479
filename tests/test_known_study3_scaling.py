"""Study 1 (scaling with the sequence length, ``study.scaling``) on hand-made cells: its
plans, rows, fits (AFT stubbed or written out), the exact random-walk medians (stubbed),
the headline and section text, and both figures' artists."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import to_rgba

from dftseq.analysis.robust import Estimate
from dftseq.analysis.style import learner_colour
from dftseq.analysis.survival import AFTFit, fmt_median
from dftseq.study import core
from dftseq.study import measures as M
from dftseq.study import scaling as S
from dftseq.study.execute import CellData, Cost

Z = 1.959963984540054
PD = S.PAPER_DECAY


def ctx(tmp_path, quick=True, seed=0):
    return core.Context(quick=quick, out=tmp_path / "out", sweeps_dir=tmp_path / "sw", seed=seed)


def cell(conv, kind="tlearn", budget=1000, decay=None, disc=None) -> CellData:
    conv = np.asarray(conv, dtype=np.int64)
    disc = conv if disc is None else np.asarray(disc, dtype=np.int64)
    values = {"learner.kind": kind} | ({} if decay is None else {"exploration.decay": decay})
    return CellData(values, Path("run"), disc, conv, conv, np.ones(conv.size), budget)


def test_constants_and_scales():
    assert S.KINDS == ("tlearn", "sarsa")
    assert S.LEARNER == {"tlearn": "T(λ)", "sarsa": "SARSA(λ)"}
    assert (S.PAPER_DECAY, S.SLOW_DECAY) == ("0.9999", "0.99999")
    assert (S.ScalingStudy.name, S.ScalingStudy.title, S.ScalingStudy.summary) == (
        "scaling", "Scaling with sequence length",
        "chains of n behaviours, B = n and n + 5; shaping on/off x T(λ)/SARSA(λ)")
    assert S.Scale.of(True) == S.Scale((3, 4, 5), (0, 5), 10, 10_000, 250, 20_000, 500,
                                       ("0.9999",))
    assert S.Scale.of(False) == S.Scale((3, 4, 5, 7, 10, 14, 20), (0, 5), 100, 200_000, 1000,
                                        1_000_000, 5000, ("0.9999", "0.99999"))


def _record_plans(monkeypatch):
    calls = []
    monkeypatch.setattr(S, "plan", lambda c, study, task, grid, sets, meta:
                        calls.append((study, task, grid, sets, meta)) or meta)
    return calls


def test_plans_quick(tmp_path, monkeypatch):
    calls = _record_plans(monkeypatch)
    c = ctx(tmp_path)
    out = S.ScalingStudy().plans(c)
    assert len(out) == 2 * 3 * 2
    tasks = c.study_dir("scaling") / "tasks"
    kinds = {"learner.kind": ["tlearn", "sarsa"]}
    assert calls[0] == ("scaling", tasks / "chain_n3_b3.yaml", kinds,
                        {"reward.shaping.enabled": True, "run.trials": 10,
                         "run.transitions": 10_000, "run.checkpoint_every": 250},
                        {"n": 3, "B": 3, "extra": 0, "shaping": True, "budget": 10_000})
    assert calls[1] == ("scaling", tasks / "chain_n3_b3.yaml", kinds,
                        {"reward.shaping.enabled": False, "run.trials": 10,
                         "run.transitions": 20_000, "run.checkpoint_every": 500},
                        {"n": 3, "B": 3, "extra": 0, "shaping": False, "budget": 20_000})
    assert calls[11][1] == tasks / "chain_n5_b10.yaml"
    assert calls[11][4] == {"n": 5, "B": 10, "extra": 5, "shaping": False, "budget": 20_000}
    assert (tasks / "chain_n4_b9.yaml").is_file()


def test_plans_full_sweep_the_decay_with_shaping_only(tmp_path, monkeypatch):
    calls = _record_plans(monkeypatch)
    S.ScalingStudy().plans(ctx(tmp_path, quick=False))
    assert len(calls) == 2 * 7 * 2
    assert calls[0][2] == {"learner.kind": ["tlearn", "sarsa"],
                           "exploration.decay": ["0.9999", "0.99999"]}
    assert calls[1][2] == {"learner.kind": ["tlearn", "sarsa"]}
    assert calls[0][3]["run.checkpoint_every"] == 1000
    assert calls[1][3]["run.transitions"] == 1_000_000


def test_row_and_plain():
    p = core.Planned({"n": 4, "B": 4, "extra": 0, "shaping": True, "budget": 1000}, None, "c")
    c = cell([10, 20, -1, 40], kind="sarsa", disc=[1, 2, 3, -1])
    r = S._row(p, c)
    assert (r["n"], r["kind"], r["decay"], r["cell"]) == (4, "sarsa", PD, c)
    assert r["rate"] == M.rate(c) and r["rate"][0] == 0.75
    assert r["discovery"] == [1.0, 2.0, 3.0] and r["correct"] == [10.0, 20.0, 40.0]
    assert r["km"].median == 20.0 and r["km_discovery"].median == 2.0
    assert S._row(p, cell([1], decay="0.99999"))["decay"] == "0.99999"
    plain = S._plain(r)
    assert set(plain) == {"n", "B", "extra", "shaping", "budget", "kind", "decay", "rate",
                          "discovery", "correct", "km_median", "km_discovery_median"}
    assert plain["km_median"] == [20.0, *r["km"].median_ci]
    assert plain["km_discovery_median"] == [2.0, *r["km_discovery"].median_ci]


def aft(slope, se=0.0, loglik=0.0, intercept=0.0, sigma=0.5, n=20, events=15):
    return AFTFit(intercept, slope, se, sigma, n, events, (3.0, 4.0), loglik)


def test_fit_better_and_text():
    assert S.Fit(aft(1, loglik=-3.0), aft(1, loglik=-3.0)).better == "exponential"  # a tie
    assert S.Fit(aft(1, loglik=-3.0), aft(1, loglik=-2.9)).better == "power law"
    assert S.Fit(aft(1, loglik=-2.0), aft(1, loglik=-2.9)).better == "exponential"
    g = S.Fit(aft(0.5, 0.1, loglik=-10.04, sigma=0.345), aft(1.5, 0.25, loglik=-12.36))
    e_lo, e_hi = math.exp(0.5 - Z * 0.1), math.exp(0.5 + Z * 0.1)
    p_lo, p_hi = 1.5 - Z * 0.25, 1.5 + Z * 0.25
    assert S._fmt_fit(g) == (
        f"×{math.exp(0.5):.2f} [{e_lo:.2f}, {e_hi:.2f}] per added behaviour (σ 0.34); "
        f"n^1.5 [{p_lo:.1f}, {p_hi:.1f}]; better: exponential (log-lik -10.0 vs -12.4); "
        "15 of 20 trials learned")
    assert S._fmt_fit(g) == ("×1.65 [1.36, 2.01] per added behaviour (σ 0.34); n^1.5 [1.0, 2.0]; "
                             "better: exponential (log-lik -10.0 vs -12.4); 15 of 20 trials "
                             "learned")
    assert S._fmt_fit(None) == "fewer than two lengths with a learned trial: no fit"


def test_small_texts():
    assert S._fmt_chain(None) == "> 10^15" and S._fmt_chain(1234567) == "1,234,567"
    assert S._b(0) == "n" and S._b(5) == "n + 5"
    assert S._label(0, False, "tlearn", PD) == "T(λ), no shaping"
    assert S._label(5, True, "sarsa", "0.99999") == "SARSA(λ), shaping, decay 0.99999"
    assert S._line((0, True, "sarsa", PD)) == (learner_colour("sarsa"), "-")
    assert S._line((0, False, "tlearn", PD)) == (learner_colour("tlearn"), "--")
    assert S._line((0, False, "tlearn", "0.99999")) == (learner_colour("tlearn"), ":")
    r = {"extra": 5, "shaping": False, "kind": "sarsa", "decay": "x", "n": 3}
    assert S.condition(r) == (5, False, "sarsa", "x")


def test_conditions_keep_their_first_order():
    rows = [{"extra": e, "shaping": s, "kind": k, "decay": PD}
            for e, s, k in ((0, True, "sarsa"), (0, True, "tlearn"), (0, True, "sarsa"),
                            (5, False, "tlearn"))]
    assert S._conditions(rows) == [(0, True, "sarsa", PD), (0, True, "tlearn", PD),
                                   (5, False, "tlearn", PD)]
    assert S._conditions([]) == []


def test_chain_medians(monkeypatch):
    seen = []
    monkeypatch.setattr(S, "discovery_quantile", lambda w: seen.append(
        (len(w.sequence), w.n_behaviours)) or (None if w.n_behaviours > 8 else 7 * w.n_behaviours))
    s = S.Scale((3, 4), (0, 5), 1, 1, 1, 1, 1, (PD,))
    assert S._chain_medians(s) == {"3,3": 21, "4,4": 28, "3,8": 56, "4,9": None}
    assert seen == [(3, 3), (4, 4), (3, 8), (4, 9)]


def _rows():
    """Two conditions of B = n over n 3, 4 (4 trials each) and one of B = n + 5."""
    out = []
    for meta, kind, conv in (
            ({"n": 3, "extra": 0, "shaping": True}, "tlearn", [100] * 4),
            ({"n": 4, "extra": 0, "shaping": True}, "tlearn", [200] * 4),
            ({"n": 4, "extra": 0, "shaping": False}, "tlearn", [-1] * 4),
            ({"n": 3, "extra": 0, "shaping": False}, "tlearn", [500, 500, -1, -1]),
            ({"n": 3, "extra": 5, "shaping": True}, "sarsa", [300, 700, 900, -1])):
        meta = {**meta, "B": meta["n"] + meta["extra"], "budget": 1000}
        out.append(S._row(core.Planned(meta, None, "c"), cell(conv, kind=kind)))
    return out


SCALE = S.Scale((3, 4), (0, 5), 4, 1000, 100, 2000, 200, (PD,))


def test_fits_per_condition_over_every_n(monkeypatch):
    calls = []

    def aft_of(per_n, budget, log_x=False):
        calls.append(({n: v.tolist() for n, v in per_n.items()}, budget, log_x))
        return None if 500 in per_n.get(3, []) and log_x else aft(len(calls))

    monkeypatch.setattr(S.survival, "aft_of", aft_of)
    fits = S._fits(_rows(), SCALE)
    assert list(fits) == [(0, True, "tlearn", PD), (0, False, "tlearn", PD),
                          (5, True, "sarsa", PD)]
    assert calls == [({3: [100] * 4, 4: [200] * 4}, 1000, False),
                     ({3: [100] * 4, 4: [200] * 4}, 1000, True),
                     ({4: [-1] * 4, 3: [500, 500, -1, -1]}, 2000, False),
                     ({4: [-1] * 4, 3: [500, 500, -1, -1]}, 2000, True),
                     ({3: [300, 700, 900, -1]}, 1000, False),
                     ({3: [300, 700, 900, -1]}, 1000, True)]
    assert fits[(0, True, "tlearn", PD)] == S.Fit(aft(1), aft(2))
    assert fits[(0, False, "tlearn", PD)] is None  # one of the two fits failed
    monkeypatch.setattr(S.survival, "aft_of", lambda per_n, budget, log_x=False:
                        None if not log_x else aft(1))
    assert set(S._fits(_rows(), SCALE).values()) == {None}


def test_scores_against_the_shaping_budget():
    sc = S._scores(_rows(), SCALE)
    assert list(sc) == [(0, True, "tlearn", PD), (0, False, "tlearn", PD),
                        (5, True, "sarsa", PD)]
    np.testing.assert_allclose(sc[(0, True, "tlearn", PD)], [[0.9, 0.8]] * 4)
    np.testing.assert_allclose(sc[(0, False, "tlearn", PD)],  # columns sorted by n: 3, 4
                               [[0.5, 0.0], [0.5, 0.0], [0.0, 0.0], [0.0, 0.0]])
    np.testing.assert_allclose(sc[(5, True, "sarsa", PD)], [[0.7], [0.3], [0.1], [0.0]])


def test_headline():
    fits = {(0, True, "tlearn", PD): S.Fit(aft(math.log(3.0), 0.0), aft(1.0)),
            (0, False, "tlearn", PD): None}
    lines = S._headline(fits, SCALE, _rows())
    assert lines == [
        "**Finding.** Longest n learned by at least half the trials within the budget: "
        "T(λ), shaping, B = n: 4; T(λ), no shaping, B = n: 3; SARSA(λ), shaping, B = n + 5: 3.",
        "- B = n, T(λ) (censored AFT): without shaping too few trials learn to fit; with "
        "shaping ×3.00 [3.00, 3.00] per added behaviour.",
        "- B = n + 5, T(λ) (censored AFT): without shaping too few trials learn to fit; with "
        "shaping too few trials learn to fit."]
    fits[(5, False, "tlearn", PD)] = S.Fit(aft(math.log(2.0), 0.1), aft(1.0))
    lo, hi = math.exp(math.log(2) - Z * 0.1), math.exp(math.log(2) + Z * 0.1)
    assert S._headline(fits, SCALE, _rows())[2] == (
        f"- B = n + 5, T(λ) (censored AFT): without shaping the transitions to a correct "
        f"policy grow ×2.00 [{lo:.2f}, {hi:.2f}] per added behaviour; with shaping too few "
        "trials learn to fit.")


def test_analyse(tmp_path, monkeypatch):
    monkeypatch.setattr(S, "_chain_medians", lambda s: {"3,3": 10})
    monkeypatch.setattr(S, "_fits", lambda rows, s: {})
    monkeypatch.setattr(S, "_figure", lambda *a: Path("beyond/scaling.png"))
    monkeypatch.setattr(S, "_profile_figure", lambda *a: Path("beyond/prof.png"))
    monkeypatch.setattr(S, "_markdown", lambda *a: f"MD {len(a[2])}")
    p = core.Planned({"n": 3, "B": 3, "extra": 0, "shaping": True, "budget": 10}, None, "c")
    p.cells = [cell([1, 2]), cell([-1, 2], kind="sarsa")]
    sec = S.ScalingStudy().analyse(ctx(tmp_path), [p], Cost(0, 0, 0, 0))
    assert (sec.name, sec.markdown) == ("scaling", "MD 2")
    assert sec.figures == [Path("beyond/scaling.png"), Path("beyond/prof.png")]
    assert sec.data["chain_medians"] == {"3,3": 10}
    assert [r["kind"] for r in sec.data["rows"]] == ["tlearn", "sarsa"]
    assert all("cell" not in r and "km_median" in r for r in sec.data["rows"])


def test_markdown(tmp_path, monkeypatch):
    monkeypatch.setattr(S, "cost_line", lambda c, cost, name: f"COST {cost.cpu_s} {name}")
    monkeypatch.setattr(S.robust, "backend", lambda: "scipy")
    seen = []
    monkeypatch.setattr(S.robust, "interval", lambda sc: seen.append(sc.tolist()) or Estimate(
        0.25 * len(seen), 0.125, 0.5))
    rows = _rows()
    fits = {(0, True, "tlearn", PD): S.Fit(aft(math.log(3.0)), aft(1.0)),
            (0, False, "tlearn", PD): None, (5, True, "sarsa", PD): None}
    chain = {"3,3": 1234, "4,4": None, "3,8": 99}
    planned = [core.Planned({}, None, "cmd a"), core.Planned({}, None, "cmd b")]
    c = ctx(tmp_path, seed=3)
    md = S._markdown(c, SCALE, rows, fits, chain, planned, Cost(0, 2.5, 0, 0),
                     Path("x/s.png"), Path("x/p.png")).split("\n")
    assert md[:6] == [
        "## 1. Scaling with sequence length", "",
        "**Question.** The paper ends: shaping \"facilitates learning of longer sequences in "
        "large spaces\". How do the transitions to learn grow with the length n of the "
        "sequence, with and without shaping?", "",
        "**Tasks** (generated by `dftseq.study.tasks.chain_task`, validated by the spec "
        "layer, written to the study's `tasks/`): behaviours `s01 … sNN`, the rewarding "
        "sequence in that order. The paper's failure model generalised: the correct next step "
        "fails with p = 0.05; the first behaviour (the search) is possible from every state "
        "(p = 0.05: the reliable wrong option); every other pair is impossible (the timer CoD "
        "after 200 steps). B = n, and B = n + 5 with five distractor behaviours that are never "
        "possible. Paper's rewards and learner (final 100, shaping 1, α 0.05, γ 0.5, λ 0.95, "
        "ε0 0.999, decay 0.9999, random ties).", ""]
    assert md[6] == (
        "**Runs.** 4 trials per cell, root seed 3; budget 1,000 transitions with shaping "
        "(checkpoint every 100), 2,000 without (every 200). *Learned*: the greedy policy is "
        "fully correct from some transition to the end of the run; that transition, recorded "
        "exactly by the engine (not rounded to a checkpoint; checkpoints only sample the "
        "curves), is the *transitions to a correct policy*. *Discovery*: the first completed "
        "sequence. A trial that has not learned by the budget is right-censored there: "
        "medians are Kaplan–Meier medians with 95 % CIs (\"> budget\" when the curve does not "
        "reach 1/2), growth factors come from a log-normal accelerated-failure-time fit of all "
        "trials of all lengths with the censored likelihood (`dftseq.analysis.survival`). "
        "Without shaping every value stays 0 until the first reward, so discovery is a random "
        "walk whose exact median (`dftseq.analysis.random_discovery`) is shown beside it.")
    assert md[7:11] == ["", "COST 2.5 scaling", "", "![scaling](beyond/s.png)"]
    head = S._headline(fits, SCALE, rows)
    assert md[11:12 + len(head)] == ["", *head]
    i = 12 + len(head)
    assert md[i:i + 8] == [
        "", "**Growth fits** (censored log-normal AFT, log T = a + b·n + σZ over every trial of "
        "every n; factor e^b per added behaviour with its Wald 95 % CI; the power law log T = "
        "a + c·log n beside it):", "", "| B | condition | fit |", "|---|---|---|",
        f"| n | T(λ), shaping | {S._fmt_fit(fits[(0, True, 'tlearn', PD)])} |",
        "| n | T(λ), no shaping | fewer than two lengths with a learned trial: no fit |",
        "| n + 5 | SARSA(λ), shaping | fewer than two lengths with a learned trial: no fit |"]
    i += 8
    assert md[i:i + 7] == [
        "", "**The exact random walk** (median transitions until uniformly random choices "
        "first complete the sequence; no-shaping discovery follows it):", "",
        "| n | B = n | B = n + 5 |", "|---|---|---|", "| 3 | 1,234 | 99 |",
        "| 4 | > 10^15 | > 10^15 |"]
    i += 7
    assert md[i:i + 7] == [
        "", "**Robust aggregates over all n** (speed score 1 − transitions to a correct policy "
        "/ 1,000, 0 if not learned by then; IQM with stratified bootstrap 95 % CI, scipy):", "",
        "| B | condition | IQM speed score | mean learned |", "|---|---|---|---|",
        "| n | T(λ), shaping | 0.250 [0.125, 0.500] | 100 % |",
        "| n | T(λ), no shaping | 0.500 [0.125, 0.500] | 25 % |"]
    assert seen[0] == [[0.9, 0.8]] * 4 and len(seen) == 3
    i += 7
    assert md[i:i + 7] == [
        "| n + 5 | SARSA(λ), shaping | 0.750 [0.125, 0.500] | 75 % |", "",
        "![performance profiles](beyond/p.png)", "",
        "**Every cell** (learned: Wilson 95 % interval):", "",
        "| n | B | shaping | learner | decay | learned | discovery: KM median [95 % CI] | "
        "correct policy: KM median [95 % CI] |"]
    i += 7
    r = {(x["n"], x["extra"], x["shaping"]): x for x in rows}

    def line(x):
        return (f"| {x['n']} | {x['B']} | {'on' if x['shaping'] else 'off'} | {x['kind']} | "
                f"{x['decay']} | {M.fmt_rate(x['rate'])} | {fmt_median(x['km_discovery'])} | "
                f"{fmt_median(x['km'])} |")

    assert md[i] == "|---|---|---|---|---|---|---|---|"
    assert md[i + 1:i + 6] == [line(r[k]) for k in ((3, 0, True), (4, 0, True), (3, 0, False),
                                                    (4, 0, False), (3, 5, True))]
    assert md[i + 1] == ("| 3 | 3 | on | tlearn | 0.9999 | 100 % [51, 100] | "
                         f"{fmt_median(r[(3, 0, True)]['km'])} | "
                         f"{fmt_median(r[(3, 0, True)]['km'])} |")
    assert md[i + 3].startswith("| 3 | 3 | off | tlearn | 0.9999 | 50 % [15, 85] | 500 [")
    assert md[i + 4] == "| 4 | 4 | off | tlearn | 0.9999 | 0 % [0, 49] | > budget | > budget |"
    assert md[i + 6:] == [
        "", "<details><summary>The sweeps (each cell reruns alone with the <code>dftseq "
        "train</code> command in its manifest)</summary>", "", "    cmd a", "    cmd b", "",
        "</details>", ""]


def test_markdown_mentions_the_slow_decay_when_swept(tmp_path, monkeypatch):
    monkeypatch.setattr(S, "cost_line", lambda c, cost, name: "COST")
    s = S.Scale((3,), (0,), 4, 1000, 100, 2000, 200, (PD, S.SLOW_DECAY))
    md = S._markdown(ctx(tmp_path), s, [], {}, {}, [], Cost(0, 0, 0, 0), Path("a"), Path("b"))
    assert ("(every 200). With shaping also the ten times slower decay 0.99999. *Learned*: "
            in md)
    assert "| n | B = n |\n|---|---|\n| 3 | > 10^15 |" in md


# ---------------------------------------------------------------- figures


@pytest.fixture
def captured(monkeypatch):
    figs = {}

    def save(fig, out_dir, stem, output=None):
        figs[stem] = (fig, out_dir)
        return [Path(out_dir) / f"{stem}.png"]

    monkeypatch.setattr(S, "save", save)
    return figs


def _bars(container):
    (segs,) = container.lines[2]
    return [float(v) for sg in segs.get_segments() for v in (sg[0][1], sg[1][1])]


def test_figure(tmp_path, captured):
    rows = _rows()
    fit = S.Fit(aft(math.log(2.0), intercept=math.log(10.0)), aft(1.0))
    fits = {(0, True, "tlearn", PD): fit, (0, False, "tlearn", PD): fit}
    chain = {"3,3": 500, "4,4": 0, "3,8": 900, "4,9": None}
    c = ctx(tmp_path)
    assert S._figure(rows, fits, chain, SCALE, c) == c.fig_dir / "scaling.png"
    fig, out_dir = captured["scaling"]
    assert out_dir == c.fig_dir
    assert tuple(fig.get_size_inches()) == pytest.approx((10, 7))
    a_rate, a_med, b_rate, b_med = fig.axes
    assert a_rate.get_title() == "B = n: learned within the budget"
    assert a_med.get_title() == "B = n: KM median [95 % CI], line: AFT fit"
    assert b_rate.get_title() == "B = n + 5: learned within the budget"
    assert b_med.get_title() == "B = n + 5: KM median [95 % CI], line: AFT fit"
    for ax in (a_rate, b_rate):
        assert ax.get_xlabel() == "sequence length n"
        assert ax.get_ylabel() == "fraction learned (Wilson 95 %)"
        assert ax.get_ylim() == pytest.approx((-0.03, 1.03)) and list(ax.get_xticks()) == [3, 4]
        assert ax.get_legend()._loc == 0
    for ax in (a_med, b_med):
        assert ax.get_xlabel() == "sequence length n"
        assert ax.get_ylabel() == "transitions to a correct policy"
        assert ax.get_yscale() == "log" and list(ax.get_xticks()) == [3, 4]
        assert ax.get_legend()._loc == 4
    rates = {ct.get_label(): ct for ct in a_rate.containers}
    assert list(rates) == ["T(λ), shaping", "T(λ), no shaping"]
    sh = rates["T(λ), shaping"].lines[0]
    assert sh.get_xdata().tolist() == [3, 4] and sh.get_ydata().tolist() == [1.0, 1.0]
    assert (sh.get_marker(), sh.get_linestyle()) == ("o", "-")
    assert to_rgba(sh.get_color()) == to_rgba(learner_colour("tlearn"))
    no = rates["T(λ), no shaping"]
    assert no.lines[0].get_marker() == "s" and no.lines[0].get_linestyle() == "--"
    assert no.lines[0].get_ydata().tolist() == [0.5, 0.0]  # sorted by n
    r3 = next(x for x in rows if x["n"] == 3 and not x["shaping"])["rate"]
    r4 = next(x for x in rows if x["n"] == 4 and not x["shaping"])["rate"]
    assert _bars(no) == pytest.approx([r3[1], r3[2], 0.0, r4[2]])
    assert all(cap.get_markersize() == 4 for cap in no.lines[1])
    meds = {ct.get_label(): ct for ct in a_med.containers}
    assert list(meds) == ["T(λ), shaping", "T(λ), no shaping"]
    m = meds["T(λ), shaping"].lines[0]
    assert m.get_xdata().tolist() == [3, 4] and m.get_ydata().tolist() == [100.0, 200.0]
    km3 = next(x for x in rows if x["n"] == 3 and not x["shaping"])["km"]
    nm = meds["T(λ), no shaping"]
    assert nm.lines[0].get_xdata().tolist() == [3] and nm.lines[0].get_ydata().tolist() == [500]
    top = km3.median_ci[1] if math.isfinite(km3.median_ci[1]) else km3.median
    assert _bars(nm) == pytest.approx([km3.median_ci[0], top])
    fit_lines = [ln for ln in a_med.get_lines() if ln.get_alpha() == 0.35]
    assert len(fit_lines) == 2  # shaping, and no shaping (a median at n = 3)
    x = fit_lines[0].get_xdata()
    np.testing.assert_allclose(x, np.linspace(3, 4, 50))
    np.testing.assert_allclose(fit_lines[0].get_ydata(), 10 * 2.0 ** x)
    np.testing.assert_allclose(fit_lines[1].get_xdata(), np.linspace(3, 3, 50))
    assert fit_lines[0].get_linewidth() == 3
    assert to_rgba(fit_lines[0].get_color()) == to_rgba(learner_colour("tlearn"))
    (walk,) = [ln for ln in a_med.get_lines()
               if ln.get_label() == "exact random-walk discovery median"]
    assert walk.get_xdata() == [3] and walk.get_ydata() == [500]  # 0 and None are left out
    assert (walk.get_marker(), walk.get_linestyle(), walk.get_markersize(),
            walk.get_markeredgewidth()) == ("x", "None", 8, 2)
    assert to_rgba(walk.get_color()) == to_rgba("k")
    assert [t.get_text() for t in a_med.get_legend().get_texts()] == [
        "exact random-walk discovery median", "T(λ), shaping", "T(λ), no shaping"]
    assert [t.get_text() for t in b_rate.get_legend().get_texts()] == ["SARSA(λ), shaping"]
    (bw,) = [ln for ln in b_med.get_lines() if ln.get_label().startswith("exact")]
    assert bw.get_xdata() == [3] and bw.get_ydata() == [900]
    assert len([ln for ln in b_med.get_lines() if ln.get_alpha() == 0.35]) == 0  # no fit
    assert to_rgba(b_rate.containers[0].lines[0].get_color()) == to_rgba(learner_colour("sarsa"))
    assert not a_rate.spines["top"].get_visible()


def test_figure_markers_cycle_and_no_fit_without_a_median(tmp_path, captured):
    rows = []
    for j, kind in enumerate(("tlearn", "sarsa", "tlearn", "sarsa", "tlearn", "sarsa")):
        meta = {"n": 3, "B": 3, "extra": 0, "shaping": j % 2 == 0, "budget": 10}
        c = cell([-1] * 4, kind=kind, decay=(PD if j == 0 else f"0.9{j}"))
        rows.append(S._row(core.Planned(meta, None, "c"), c))
    fit = S.Fit(aft(1.0), aft(1.0))
    fits = {S.condition(r): fit for r in rows}
    s = S.Scale((3,), (0,), 4, 10, 1, 10, 1, (PD,))
    S._figure(rows, fits, {}, s, ctx(tmp_path))
    a_rate, a_med = captured["scaling"][0].axes
    assert [ct.lines[0].get_marker() for ct in a_rate.containers] == ["o", "s", "^", "D", "v",
                                                                     "o"]
    assert len(a_med.containers) == 0 and len(a_med.get_lines()) == 1  # only the walk


def test_profile_figure(tmp_path, captured, monkeypatch):
    seen = []

    def band(sc, taus, reps):
        seen.append((sc.tolist(), reps))
        return taus * 0 + 0.5, taus * 0 + 0.25, taus * 0 + 0.75

    monkeypatch.setattr(S.robust, "profile_band", band)
    c = ctx(tmp_path)
    assert S._profile_figure(_rows(), SCALE, c) == c.fig_dir / "scaling_profile.png"
    fig, _ = captured["scaling_profile"]
    assert tuple(fig.get_size_inches()) == pytest.approx((10, 3.4))
    a, b = fig.axes
    assert a.get_title() == "performance profile, B = n"
    assert b.get_title() == "performance profile, B = n + 5"
    for ax in (a, b):
        assert ax.get_xlabel() == "speed score τ (1 − transitions / 1,000)"
        assert ax.get_ylabel() == "fraction of trials (all n) > τ"
    assert seen[0] == ([[0.9, 0.8]] * 4, 200) and len(seen) == 3
    lines = a.get_lines()
    assert [ln.get_label() for ln in lines] == ["T(λ), shaping", "T(λ), no shaping"]
    np.testing.assert_allclose(lines[0].get_xdata(), np.linspace(0, 1, 41))
    np.testing.assert_allclose(lines[0].get_ydata(), 0.5)
    assert [ln.get_linestyle() for ln in lines] == ["-", "--"]
    assert to_rgba(lines[0].get_color()) == to_rgba(learner_colour("tlearn"))
    bands = a.collections
    assert len(bands) == 2
    assert tuple(bands[0].get_facecolor()[0]) == pytest.approx(
        to_rgba(learner_colour("tlearn"), 0.15))
    verts = bands[0].get_paths()[0].vertices
    assert verts[:, 1].min() == pytest.approx(0.25) and verts[:, 1].max() == pytest.approx(0.75)
    assert [t.get_text() for t in a.get_legend().get_texts()] == ["T(λ), shaping",
                                                                  "T(λ), no shaping"]
    assert [t.get_text() for t in b.get_legend().get_texts()] == ["SARSA(λ), shaping"]
    assert to_rgba(b.get_lines()[0].get_color()) == to_rgba(learner_colour("sarsa"))
    assert not any(ax.spines["top"].get_visible() for ax in (a, b))  # styled
