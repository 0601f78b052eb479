"""Study 4 (why learning stops on long chains, ``study.remedies``) on hand-made cells and
frontiers: its plans, the frontier runs (engine stubbed), the mechanism table, the target
verdict, the section text and both figures' artists."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import to_rgba

from dftseq.analysis.style import CONDITION_PALETTE, learner_colour
from dftseq.analysis.survival import KaplanMeier
from dftseq.study import core
from dftseq.study import remedies as R
from dftseq.study.execute import CellData, Cost
from dftseq.study.mechanism import Frontier


def ctx(tmp_path, quick=True, seed=0):
    return core.Context(quick=quick, out=tmp_path / "out", sweeps_dir=tmp_path / "sw", seed=seed)


def cell(conv, kind="tlearn", budget=1000) -> CellData:
    conv = np.asarray(conv, dtype=np.int64)
    return CellData({"learner.kind": kind}, Path("run"), conv, conv, conv, np.ones(conv.size),
                    budget)


def test_constants_and_scales():
    assert R.KINDS == ("tlearn", "sarsa")
    assert R.LEARNER == {"tlearn": "T(λ)", "sarsa": "SARSA(λ)"}
    assert R.REMEDIES == {
        "paper": ("paper", {}),
        "potential": ("potential shaping Φ = progress", {"reward.shaping.potential": 1.0}),
        "per_state": ("ε per state, decay 0.999 per visit",
                      {"exploration.per_state": True, "exploration.decay": 0.999}),
        "optimistic": ("optimistic initial values 2", {"learner.initial_value": 2.0}),
        "per_state_fast": ("ε per state, decay 0.998 per visit, α 0.2",
                           {"exploration.per_state": True, "exploration.decay": 0.998,
                            "learner.alpha": 0.2})}
    assert R.BEST == ("per_state_fast", "tlearn")
    assert (R.TARGET_N, R.TARGET_RATE, R.MARKERS) == (20, 0.95, "os^Dv")
    assert R.LINES == ("-", "--", ":", "-.", (0, (5, 1, 1, 1, 1, 1)))
    assert R.PAPER_TASKS == ("pick_place", "pick_place_high_failure")
    assert R.Scale.of(True) == R.Scale((7, 10), (0,), 10, 50_000, 5000, (10,))
    assert R.Scale.of(False) == R.Scale((7, 10, 14, 20), (0, 5), 100, 200_000, 10_000,
                                        (10, 14, 20))
    assert R._tasks_dir() == Path(R.__file__).resolve().parents[2] / "tasks"
    assert (R.RemediesStudy.name, R.RemediesStudy.title, R.RemediesStudy.summary) == (
        "remedies", "Why learning stops on long chains, and what learns n = 20",
        "the frontier of the learned prefix; potential shaping, ε per state, optimism")


def test_plans(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(R, "plan", lambda c, study, task, grid, sets, meta:
                        calls.append((study, task, grid, sets, meta)) or meta)
    shipped = tmp_path / "shipped"
    shipped.mkdir()
    (shipped / "pick_place.yaml").write_text("x")
    monkeypatch.setattr(R, "_tasks_dir", lambda: shipped)
    c = ctx(tmp_path)
    out = R.RemediesStudy().plans(c)
    assert len(out) == 2 * 5 + 2 * 2
    tasks = c.study_dir("remedies") / "tasks"
    assert (tasks / "chain_n7_b7.yaml").is_file() and (tasks / "chain_n10_b10.yaml").is_file()
    kinds = {"learner.kind": ["tlearn", "sarsa"]}
    run = {"run.trials": 10, "run.transitions": 50_000, "run.checkpoint_every": 5000}
    assert calls[0] == ("remedies", tasks / "chain_n7_b7.yaml", kinds, run,
                        {"n": 7, "B": 7, "extra": 0, "remedy": "paper"})
    assert calls[9] == ("remedies", tasks / "chain_n10_b10.yaml", kinds,
                        {**R.REMEDIES["per_state_fast"][1], **run},
                        {"n": 10, "B": 10, "extra": 0, "remedy": "per_state_fast"})
    assert [m["remedy"] for m in out[:5]] == list(R.REMEDIES)
    assert calls[10] == ("remedies", shipped / "pick_place.yaml", kinds, {"run.trials": 10},
                         {"task": "pick_place", "remedy": "paper"})
    assert calls[13] == ("remedies", shipped / "pick_place_high_failure.yaml", kinds,
                         {**R.REMEDIES["per_state_fast"][1], "run.trials": 10},
                         {"task": "pick_place_high_failure", "remedy": "per_state_fast"})
    (shipped / "pick_place.yaml").unlink()  # an installed package without the tasks
    calls.clear()
    assert len(R.RemediesStudy().plans(c)) == 10


def test_plans_full_scale_has_distractor_chains(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(R, "plan", lambda c, study, task, grid, sets, meta:
                        calls.append((task.name, meta)) or meta)
    monkeypatch.setattr(R, "_tasks_dir", lambda: tmp_path / "none")
    R.RemediesStudy().plans(ctx(tmp_path, quick=False))
    assert len(calls) == 2 * 4 * 5
    assert calls[20] == ("chain_n7_b12.yaml", {"n": 7, "B": 12, "extra": 5, "remedy": "paper"})


def test_frontiers_run_the_paper_learner_in_process(tmp_path, monkeypatch):
    from dftseq.learn import engine

    runs = []
    monkeypatch.setattr(engine, "run_trials", lambda *a: runs.append(a) or f"res{len(runs)}")
    monkeypatch.setattr(R, "frontier", lambda w, p, res: (w.n_behaviours, p.alpha, res))
    s = R.Scale((7,), (0, 2), 3, 900, 300, (4, 5))
    out = R._frontiers(ctx(tmp_path, seed=6), s)
    assert out == {(4, 4): (4, 0.05, "res1"), (5, 5): (5, 0.05, "res2"),
                   (4, 6): (6, 0.05, "res3"), (5, 7): (7, 0.05, "res4")}
    assert [a[2:] for a in runs] == [(6, 3, 900, 300)] * 4
    assert [len(a[0].sequence) for a in runs] == [4, 5, 4, 5]


def front(n=10, trials=4, unlearned=(0, 2, 3), position=(2, 3, 5), greedy=(0, 0, 1),
          gv=(0.5, 0.25, 1.0), cv=(0.1, 0.2, 0.3), untried=(True, False, False),
          eps_final=(1e-9, 2e-9, 3e-9), eps_stalled=(0.5, 0.25, 0.125),
          stalled=(1000, 2000, 3500)) -> Frontier:
    a = np.asarray
    return Frontier(n, trials, a(unlearned, dtype=np.int64), a(position, dtype=np.int64),
                    a(greedy, dtype=np.int64), a(gv, float), a(cv, float), a(untried, bool),
                    a(eps_final, float), a(eps_stalled, float), a(stalled, dtype=np.int64))


EMPTY = front(n=7, trials=5, unlearned=(), position=(), greedy=(), gv=(), cv=(), untried=(),
              eps_final=(), eps_stalled=(), stalled=())


def test_plain_fronts():
    out = R._plain_fronts({(10, 15): front(), (7, 7): EMPTY})
    assert list(out) == ["10,15", "7,7"]
    assert out["10,15"] == {"n": 10, "trials": 4, "unlearned": [0, 2, 3], "position": [2, 3, 5],
                            "greedy": [0, 0, 1], "greedy_value": [0.5, 0.25, 1.0],
                            "correct_value": [0.1, 0.2, 0.3], "untried": [True, False, False],
                            "eps_final": [1e-9, 2e-9, 3e-9], "eps_stalled": [0.5, 0.25, 0.125],
                            "stalled_at": [1000, 2000, 3500]}
    assert out["7,7"]["unlearned"] == [] and out["7,7"]["n"] == 7


def test_mechanism_lines():
    lines = R._mechanism_lines({(10, 10): front(), (7, 12): EMPTY}, R.Scale.of(True))
    assert lines == [
        "| n | B | unlearned | frontier k: median [range] | greedy choice = search again | "
        "correct step untried | greedy value: median | correct value: median | prefix stopped "
        "at (transition, median) | ε then: median | ε at the end |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
        "| 10 | 10 | 3 of 4 | 3 [2, 5] | 67 % | 33 % | 0.500 | 0.200 | 2,000 | 0.250 | "
        "2.0e-09 |",
        "| 7 | 12 | 0 of 5 | - | - | - | - | - | - | - | - |"]


def test_label_and_series():
    assert R._label("potential", "sarsa") == "SARSA(λ), potential shaping Φ = progress"
    assert R._label("paper", "tlearn") == "T(λ), paper"
    rows = [{"remedy": "paper", "kind": "tlearn", "extra": 0, "n": 10},
            {"remedy": "paper", "kind": "tlearn", "extra": 0, "n": 7},
            {"remedy": "paper", "kind": "sarsa", "extra": 0, "n": 5},
            {"remedy": "paper", "kind": "tlearn", "extra": 5, "n": 3},
            {"remedy": "optimistic", "kind": "tlearn", "extra": 0, "n": 2}]
    assert R._series(rows, "paper", "tlearn", 0) == [rows[1], rows[0]]
    assert R._series(rows, "paper", "tlearn", 5) == [rows[3]]
    assert R._series(rows, "per_state", "tlearn", 0) == []


def _km(median, ci=(0.0, 0.0)):
    e = np.zeros(0)
    return KaplanMeier(e, e, e, e, median, ci, 10, 10)


def _remedy_row(B, rate, n=R.TARGET_N, km=None):
    rem, kind = R.BEST
    return {"n": n, "B": B, "extra": B - n, "remedy": rem, "kind": kind,
            "rate": (rate, rate - 0.04, 1.0), "km": km or _km(108_771.0, (107_261.0, 110_753.0))}


def test_target_text():
    met = R._target([_remedy_row(20, 0.95), _remedy_row(25, 1.0, km=_km(np.inf))])
    assert met == ("T(λ), ε per state, decay 0.998 per visit, α 0.2 at n = 20: B = 20: 95 % "
                   "[91, 100] learned, KM median 108,771 [107,261, 110,753]; B = 25: 100 % [96, "
                   "100] learned, KM median > budget. Target (≥ 95 % of the trials within the "
                   "budget): met.")
    missed = R._target([_remedy_row(20, 1.0), _remedy_row(25, 0.949)])  # every B must
    assert missed.endswith("Target (≥ 95 % of the trials within the budget): not met.")
    other = dict(_remedy_row(20, 1.0), kind="sarsa")
    assert R._target([other, _remedy_row(20, 1.0, n=14)]) == \
        "n = 20 was not run at this scale."
    assert R._target([]) == "n = 20 was not run at this scale."


# ---------------------------------------------------------------- analyse and the section


def test_analyse(tmp_path, monkeypatch):
    monkeypatch.setattr(R, "_frontiers", lambda c, s: {(10, 10): front()})
    monkeypatch.setattr(R, "_figure", lambda rows, s, c: Path("beyond/remedies.png"))
    monkeypatch.setattr(R, "_mechanism_figure", lambda fronts, c: Path("beyond/mech.png"))
    monkeypatch.setattr(R, "cost_line", lambda c, cost, name: f"COST {name}")
    chain = core.Planned({"n": 7, "B": 7, "extra": 0, "remedy": "paper"}, None, "c1")
    chain.cells = [cell([10, 20, -1, 30]), cell([-1] * 4, kind="sarsa")]
    paper = core.Planned({"task": "pick_place", "remedy": "paper"}, None, "c2")
    paper.cells = [cell([5, 5, 5, 5])]
    sec = R.RemediesStudy().analyse(ctx(tmp_path), [chain, paper], Cost(1, 1, 0, 3))
    assert sec.name == "remedies"
    assert sec.figures == [Path("beyond/remedies.png"), Path("beyond/mech.png")]
    rows = sec.data["rows"]
    assert [r["kind"] for r in rows] == ["tlearn", "sarsa", "tlearn"]
    assert all("cell" not in r for r in rows)
    assert rows[0]["rate"][0] == 0.75 and rows[0]["km"][0] == 20.0 and len(rows[0]["km"]) == 3
    assert rows[1]["km"] == [np.inf, np.inf, np.inf]
    assert rows[2]["task"] == "pick_place" and rows[2]["km"][0] == 5.0
    assert sec.data["frontiers"] == R._plain_fronts({(10, 10): front()})
    md = sec.markdown.split("\n")
    from dftseq.analysis.survival import fmt_median
    from dftseq.study import measures as M

    c0, c1, c2 = chain.cells + paper.cells
    assert f"| paper | T(λ) | 7 | 7 | {M.fmt_rate(M.rate(c0))} | {fmt_median(M.km(c0))} |" in md
    assert f"| paper | SARSA(λ) | 7 | 7 | {M.fmt_rate(M.rate(c1))} | > budget |" in md
    assert f"| pick_place | paper | T(λ) | {M.fmt_rate(M.rate(c2))} | 5 [" in md[-9]
    assert md[4].startswith("**The mechanism, measured** (the paper's T(λ) on the chains of "
                            "study 1, 10 trials, seed 0, 50,000 transitions,")
    assert "COST remedies" in md


def _chain_row(rem, kind, n, extra, rate, km):
    return {"remedy": rem, "kind": kind, "n": n, "B": n + extra, "extra": extra,
            "rate": rate, "km": km}


def test_markdown(tmp_path, monkeypatch):
    monkeypatch.setattr(R, "cost_line", lambda c, cost, name: f"COST {cost.wall_s} {name}")
    s = R.Scale((7, 20), (0,), 10, 50_000, 5000, (10,))
    r = (0.5, 0.25, 0.75)
    chains = [_chain_row("per_state_fast", "tlearn", 20, 0, (1.0, 0.9, 1.0), _km(1234.0)),
              _chain_row("paper", "sarsa", 7, 0, r, _km(np.inf)),
              _chain_row("paper", "tlearn", 20, 0, r, _km(np.inf)),
              _chain_row("paper", "tlearn", 7, 0, r, _km(500.0, (400.0, np.inf)))]
    paper = [{"task": "pick_place_high_failure", "remedy": "paper", "kind": "tlearn",
              "rate": r, "km": _km(np.inf)},
             {"task": "pick_place", "remedy": "per_state_fast", "kind": "tlearn", "rate": r,
              "km": _km(np.inf)},
             {"task": "pick_place", "remedy": "paper", "kind": "sarsa", "rate": r,
              "km": _km(np.inf)},
             {"task": "pick_place", "remedy": "paper", "kind": "tlearn", "rate": r,
              "km": _km(300.0, (200.0, 400.0))}]
    planned = [core.Planned({}, None, "cmd 1"), core.Planned({}, None, "cmd 2")]
    c = ctx(tmp_path, seed=9)
    md = R._markdown(c, s, chains, paper, {(20, 20): front(n=20)}, planned, Cost(4.0, 0, 0, 0),
                     Path("x/remedies.png"), Path("y/mech.png")).split("\n")
    assert md[:6] == [
        "## 4. Why learning stops on long chains, and what learns n = 20", "",
        "**Question.** With the paper's settings no learner learns the 20-chain in 2·10⁵ "
        "transitions (study 1). What does the learner do when it stops progressing, and which "
        "change, kept as an option beside the paper's default, makes n = 20 learnable?", "",
        "**The mechanism, measured** (the paper's T(λ) on the chains of study 1, 10 trials, "
        "seed 9, 50,000 transitions, tables every 5,000; `dftseq.study.mechanism`). The "
        "decision states are visited in order; the *learned prefix* is the leading run of "
        "states whose correct choice is the unique maximum, the *frontier* the first state "
        "after it:", ""]
    mech = R._mechanism_lines({(20, 20): front(n=20)}, s)
    assert md[6:9] == mech
    assert md[9:13] == ["", "![mechanism](beyond/mech.png)", "",
                        "At the frontier the greedy choice is to search again (s01): the prefix "
                        "the learner already knows props its value up (it leads back into the "
                        "learned path, shaping 1 per step, γ = 0.5), while the correct next "
                        "step has a value from a few updates at α = 0.05 — below it. Only "
                        "ε-exploration can try the correct step, 1/B of the exploratory "
                        "choices made there, and ε decays with every transition of the whole "
                        "trial: by the time the prefix stops growing ε is already small, and "
                        "it falls to ~10⁻⁹ by the budget. The frontier then stays where it "
                        "is: learning stops because exploration runs out before the frontier "
                        "reaches the end, not because the correct step is unattractive once "
                        "learned."]
    assert md[13:15] == ["", (
        "**Remedies** (spec options; defaults = the paper, bit-identical): potential-based "
        "shaping F = γΦ(s′) − Φ(s) with Φ = the progress the CoS state reveals "
        "(`reward.shaping.potential: 1`); ε per state decaying with its own visits "
        "(`exploration.per_state: true`, `exploration.decay: 0.999`); optimistic initial "
        "values (`learner.initial_value: 2`, above the value any choice reaches on the chain "
        "except next to the goal); ε per state with a faster decay and a larger step size "
        "(`exploration.decay: 0.998`, `learner.alpha: 0.2`: the prefix turns greedy sooner, "
        "so the frontier is reached, and a few successes there outweigh searching again "
        "while the frontier's own ε is still high). Each for T(λ) and SARSA(λ), 10 trials × "
        "50,000 transitions per cell, seed 9.")]
    assert md[15:23] == [
        "", "COST 4.0 remedies", "", "![remedies](beyond/remedies.png)", "",
        "**Finding.** T(λ), ε per state, decay 0.998 per visit, α 0.2 at n = 20: B = 20: 100 % "
        "[90, 100] learned, KM median 1,234 [0, 0]. Target (≥ 95 % of the trials within the "
        "budget): met.", "",
        "| remedy | learner | n | B | learned (Wilson 95 %) | transitions to a correct policy: "
        "KM median [95 % CI] |"]
    assert md[23:28] == [
        "|---|---|---|---|---|---|",
        "| paper | T(λ) | 7 | 7 | 50 % [25, 75] | 500 [400, > budget] |",
        "| paper | T(λ) | 20 | 20 | 50 % [25, 75] | > budget |",
        "| paper | SARSA(λ) | 7 | 7 | 50 % [25, 75] | > budget |",
        "| ε per state, decay 0.998 per visit, α 0.2 | T(λ) | 20 | 20 | 100 % [90, 100] | "
        "1,234 [0, 0] |"]
    assert md[28:34] == [
        "", "**The paper's 7-behaviour tasks** with the documented configuration against the "
        "paper's (shipped task files, their run lengths):", "",
        "| task | remedy | learner | learned (Wilson 95 %) | KM median [95 % CI] |",
        "|---|---|---|---|---|",
        "| pick_place | paper | T(λ) | 50 % [25, 75] | 300 [200, 400] |"]
    assert md[34:37] == [
        "| pick_place | paper | SARSA(λ) | 50 % [25, 75] | > budget |",
        "| pick_place | ε per state, decay 0.998 per visit, α 0.2 | T(λ) | 50 % [25, 75] | "
        "> budget |",
        "| pick_place_high_failure | paper | T(λ) | 50 % [25, 75] | > budget |"]
    assert md[37:] == ["", "<details><summary>The sweeps</summary>", "", "    cmd 1",
                       "    cmd 2", "", "</details>", ""]


def test_markdown_without_the_paper_tasks(tmp_path, monkeypatch):
    monkeypatch.setattr(R, "cost_line", lambda c, cost, name: "COST")
    md = R._markdown(ctx(tmp_path), R.Scale.of(True), [], [], {}, [], Cost(0, 0, 0, 0),
                     Path("a.png"), Path("b.png"))
    assert "**The paper's 7-behaviour tasks**" not in md
    assert "**Finding.** n = 20 was not run at this scale." in md
    assert md.endswith("|---|---|---|---|---|---|\n\n<details><summary>The sweeps</summary>\n\n"
                       "\n</details>\n")


# ---------------------------------------------------------------- figures


@pytest.fixture
def captured(monkeypatch):
    figs = {}

    def save(fig, out_dir, stem, output=None):
        figs[stem] = (fig, out_dir)
        return [Path(out_dir) / f"{stem}.png"]

    monkeypatch.setattr(R, "save", save)
    return figs


def _bars(container):
    (segs,) = container.lines[2]
    return [(float(sg[0][1]), float(sg[1][1])) for sg in segs.get_segments()]


def test_figure(tmp_path, captured):
    s = R.Scale((7, 10), (0, 5), 10, 50_000, 5000, (10,))
    rows = [_chain_row("paper", "tlearn", 10, 0, (0.5, 0.6, 0.7), _km(np.inf)),
            _chain_row("paper", "tlearn", 7, 0, (1.0, 0.8, 1.0), _km(400.0, (300.0, np.inf))),
            _chain_row("per_state_fast", "sarsa", 7, 0, (0.9, 0.7, 1.0),
                       _km(2000.0, (1500.0, 2500.0))),
            _chain_row("optimistic", "tlearn", 7, 5, (0.0, 0.0, 0.3), _km(np.inf))]
    c = ctx(tmp_path)
    assert R._figure(rows, s, c) == c.fig_dir / "remedies.png"
    fig, out_dir = captured["remedies"]
    assert out_dir == c.fig_dir
    assert tuple(fig.get_size_inches()) == pytest.approx((10, 3.6 * 2 + 1.2))
    a_rate, a_med, b_rate, b_med = fig.axes
    assert a_rate.get_title() == "B = n: learned within 50,000"
    assert a_med.get_title() == "B = n: KM median [95 % CI]"
    assert b_rate.get_title() == "B = n + 5: learned within 50,000"
    assert b_med.get_title() == "B = n + 5: KM median [95 % CI]"
    for ax in (a_rate, b_rate):
        assert ax.get_xlabel() == "sequence length n"
        assert ax.get_ylabel() == "fraction learned (Wilson 95 %)"
        assert ax.get_ylim() == pytest.approx((-0.03, 1.03))
        assert list(ax.get_xticks()) == [7, 10]
        (h,) = [ln for ln in ax.get_lines() if list(ln.get_ydata()) == [0.95, 0.95]]
        assert to_rgba(h.get_color()) == to_rgba("black") and h.get_linewidth() == 0.5
    for ax in (a_med, b_med):
        assert ax.get_xlabel() == "sequence length n"
        assert ax.get_ylabel() == "transitions to a correct policy"
        assert ax.get_yscale() == "log" and list(ax.get_xticks()) == [7, 10]
    rate = {ct.get_label(): ct for ct in a_rate.containers}
    assert list(rate) == ["T(λ), paper", "SARSA(λ), ε per state, decay 0.998 per visit, α 0.2"]
    t = rate["T(λ), paper"]
    line = t.lines[0]
    assert line.get_xdata().tolist() == [7, 10] and line.get_ydata().tolist() == [1.0, 0.5]
    assert np.ravel(_bars(t)) == pytest.approx([0.8, 1.0, 0.5, 0.7])  # negative: clipped
    assert line.get_marker() == "o" and line.get_linestyle() == "-"
    assert to_rgba(line.get_color()) == to_rgba(learner_colour("tlearn"))
    assert all(cap.get_markersize() == 4 for cap in t.lines[1])
    sl = rate["SARSA(λ), ε per state, decay 0.998 per visit, α 0.2"].lines[0]
    assert sl.get_marker() == "v" and to_rgba(sl.get_color()) == to_rgba(learner_colour("sarsa"))
    assert sl._unscaled_dash_pattern[1] == (5, 1, 1, 1, 1, 1)
    med = {ct.get_label(): ct for ct in a_med.containers}
    tm = med["T(λ), paper"]
    assert tm.lines[0].get_xdata().tolist() == [7] and tm.lines[0].get_ydata().tolist() == [400]
    assert _bars(tm) == [(300.0, 400.0)]  # the open upper bound falls back to the median
    assert _bars(med["SARSA(λ), ε per state, decay 0.998 per visit, α 0.2"]) == [
        (1500.0, 2500.0)]
    assert all(cap.get_markersize() == 4 for cap in tm.lines[1])
    (opt,) = b_rate.containers
    assert opt.get_label() == "T(λ), optimistic initial values 2"
    assert opt.lines[0].get_marker() == "D" and opt.lines[0].get_linestyle() == "-."
    assert len(b_med.containers) == 0  # no finite median
    (legend,) = fig.legends
    assert [x.get_text() for x in legend.get_texts()] == list(rate)
    assert legend._ncols == 3 and legend.get_texts()[0].get_fontsize() == 7
    assert not a_rate.spines["top"].get_visible()


def test_mechanism_figure(tmp_path, captured):
    f1 = front()
    f2 = front(n=10, trials=6, unlearned=(1,), position=(5,), greedy=(0,), gv=(2.0,),
               cv=(0.5,), untried=(False,), eps_final=(0.1,), eps_stalled=(0.0,),
               stalled=(10,))
    fronts = {(10, 10): f1, (14, 14): EMPTY, (10, 15): f2, (20, 20): front(n=20)}
    c = ctx(tmp_path)
    assert R._mechanism_figure(fronts, c) == c.fig_dir / "remedies_mechanism.png"
    fig, _ = captured["remedies_mechanism"]
    assert tuple(fig.get_size_inches()) == pytest.approx((10, 3.4))
    a_pos, a_val, a_eps = fig.axes
    assert (a_pos.get_xlabel(), a_pos.get_ylabel(), a_pos.get_title()) == (
        "frontier k / n (learned prefix)", "unlearned trials", "where the prefix stops")
    assert (a_val.get_xlabel(), a_val.get_ylabel(), a_val.get_title()) == (
        "value of the correct next step", "value of the greedy choice",
        "at the frontier (greedy: search again)")
    assert (a_eps.get_xlabel(), a_eps.get_ylabel(), a_eps.get_title()) == (
        "log10 ε when the prefix stopped growing", "unlearned trials", "exploration left")
    labels = ["n = 10, B = 10 (3 of 4 unlearned)", "n = 10, B = 15 (1 of 6 unlearned)",
              "n = 20, B = 20 (3 of 4 unlearned)"]
    (legend,) = fig.legends
    assert [x.get_text() for x in legend.get_texts()] == labels and legend._ncols == 3
    assert legend.get_texts()[0].get_fontsize() == 7
    from matplotlib.figure import Figure

    ref = Figure().subplots()  # the same histograms drawn directly
    ref.hist(np.array([2, 3, 5]) / 10, bins=np.linspace(0, 1, 21), histtype="step")
    ref.hist(np.log10(np.array([0.5, 0.25, 0.125])), bins=20, histtype="step")
    np.testing.assert_allclose(a_pos.patches[0].get_xy(), ref.patches[0].get_xy())
    np.testing.assert_allclose(a_eps.patches[0].get_xy(), ref.patches[1].get_xy())
    hists = a_pos.patches
    assert [p.get_label() for p in hists] == labels
    ns = [10, 14, 20]  # colour by the index of n among every n (with or without unlearned)
    assert [to_rgba(p.get_edgecolor()) for p in hists] == [
        to_rgba(CONDITION_PALETTE[ns.index(n)]) for n in (10, 10, 20)]
    from matplotlib.patches import Polygon

    styles = [Polygon([[0, 0]], ls=ls, lw=1.5)._unscaled_dash_pattern for ls in ("-", "--", "-")]
    assert [p._unscaled_dash_pattern for p in hists] == styles
    assert [p._unscaled_dash_pattern for p in a_eps.patches] == styles
    assert styles[0] != styles[1]
    assert all(p.get_linewidth() == 1.5 and not p.get_fill() for p in hists)
    # the histogram of k / n over 20 bins of [0, 1]: the top of each bin
    ys = hists[0].get_xy()[:, 1]
    counts, _ = np.histogram(np.array([2, 3, 5]) / 10, bins=np.linspace(0, 1, 21))
    assert sorted(set(ys)) == sorted(set(counts.tolist()) | {0.0})
    xs = hists[0].get_xy()[:, 0]
    assert xs.min() == 0.0 and xs.max() == 1.0
    eps = a_eps.patches
    assert [p.get_label() for p in eps] == labels
    assert eps[1].get_xy()[:, 0].min() == pytest.approx(-12.5)  # ε 0 at 1e-12, bin ± 0.5
    assert eps[0].get_xy()[:, 0].min() == pytest.approx(np.log10(0.125))
    assert eps[0].get_xy()[:, 0].max() == pytest.approx(np.log10(0.5))
    assert all(p.get_linewidth() == 1.5 for p in eps)
    pts = a_val.collections
    assert [p.get_label() for p in pts] == labels
    np.testing.assert_array_equal(pts[0].get_offsets(), [[0.1, 0.5], [0.2, 0.25], [0.3, 1.0]])
    assert list(pts[0].get_sizes()) == [8] and pts[0].get_alpha() == 0.6
    (diag,) = a_val.get_lines()
    assert list(diag.get_xdata()) == list(diag.get_ydata())
    assert to_rgba(diag.get_color()) == to_rgba("black") and diag.get_linewidth() == 0.5
    lo, hi = diag.get_xdata()
    assert lo < 0.1 and hi >= 2.0  # from the left edge to past every point
    assert not any(ax.spines["right"].get_visible() for ax in fig.axes)  # styled


def test_mechanism_figure_markers_follow_B(tmp_path, captured):
    f2 = front(n=10, trials=6, unlearned=(1,), position=(5,), greedy=(0,), gv=(2.0,),
               cv=(0.5,), untried=(False,), eps_final=(0.1,), eps_stalled=(0.1,),
               stalled=(10,))
    R._mechanism_figure({(10, 10): front(), (10, 15): f2}, ctx(tmp_path))
    _, a_val, _ = captured["remedies_mechanism"][0].axes
    same, more = a_val.collections
    from matplotlib.markers import MarkerStyle

    for coll, m in ((same, "o"), (more, "x")):
        want = MarkerStyle(m).get_path().transformed(MarkerStyle(m).get_transform())
        np.testing.assert_allclose(coll.get_paths()[0].vertices, want.vertices)
    assert to_rgba(same.get_facecolor()[0], None)[:3] == to_rgba(CONDITION_PALETTE[0])[:3]


def test_mechanism_figure_of_fully_learned_chains_has_no_entries(tmp_path, captured):
    R._mechanism_figure({(7, 7): EMPTY}, ctx(tmp_path))
    fig, _ = captured["remedies_mechanism"]
    a_pos, a_val, _ = fig.axes
    assert len(a_pos.patches) == 0 and len(a_val.collections) == 0
    assert len(a_val.get_lines()) == 1
