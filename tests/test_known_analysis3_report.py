"""Known answers for ``dftseq reproduce``'s report (``dftseq.analysis.report``), its robust
statistics section (``report_robust``) and its figures (``report_figures``): the Markdown
line by line, results.json, the ``--out`` checks, and the figures' artists (titles, labels,
line data, colours, legend texts, file stems) on small hand-made outcomes."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import dftseq
from dftseq.analysis import report as R
from dftseq.analysis import report_experiments as RE
from dftseq.analysis import report_figures as RF
from dftseq.analysis import report_robust as RR
from dftseq.analysis import robust
from dftseq.analysis import style as S
from dftseq.analysis.report_claims import Claim
from dftseq.errors import UserError
from dftseq.learn.engine import Results

BLUE, VERMILLION, GREEN = "#0072B2", "#D55E00", "#009E73"
ROBUST_BACKEND = robust.backend()
# (the optional rliable backend imports in seconds: once, when the file is collected)


def outcome(name: str, pc, transitions, discovery=None, margins=None, values=None,
            overrides=(), label: str = "", total: int | None = None, wall: float = 1.25,
            trials: int | None = None, names=None) -> RE.Outcome:
    pc = np.asarray(pc, dtype=np.float64)
    t, c = pc.shape
    x = np.asarray(transitions, dtype=np.int64)
    d = np.full(t, -1, dtype=np.int64) if discovery is None else np.asarray(discovery)
    m = np.zeros((t, c, 1)) if margins is None else np.asarray(margins, dtype=np.float64)
    v = np.zeros((t, c, 3, 3)) if values is None else np.asarray(values, dtype=np.float64)
    res = Results(trial_ids=np.arange(t), transitions=x, policy_correctness=pc, margins=m,
                  cumulative_reward=np.zeros((t, c)), epsilon=np.zeros((t, c)),
                  episodes=np.zeros((t, c)), time_steps=np.zeros((t, c)), values=v,
                  discovery_transition=d, discovery_time_step=d)
    cond = RE.Condition(name, "pick_place.yaml", tuple(overrides), trials or t,
                        int(x[-1]) if total is None else total, int(x[0]), label)
    return RE.Outcome(cond, res, names or {}, wall)


@pytest.fixture
def fixed_provenance(monkeypatch):
    from dftseq.record import manifest, provenance

    monkeypatch.setattr(provenance, "git_info",
                        lambda root=None: ({"commit": "0123456789abcdef", "dirty": False}, None))
    monkeypatch.setattr(provenance, "host_info", lambda: {"cpu_count": 3, "python": "3.99"})
    monkeypatch.setattr(manifest, "utc_now", lambda: "2030-01-02T03:04:05.000Z")


@pytest.fixture
def captured(monkeypatch):
    """``save`` of report_figures and report_robust replaced: figures kept, no file."""
    saved: list[tuple] = []

    def fake_save(fig, out_dir, stem, output=None):
        saved.append((fig, Path(out_dir), stem, output))
        return [Path(out_dir) / f"{stem}.svg", Path(out_dir) / f"{stem}.png"]

    monkeypatch.setattr(RF, "save", fake_save)
    monkeypatch.setattr(RR, "save", fake_save)
    return saved


# ----------------------------------------------------------------------------- report.py
def test_report_constants():
    assert (R.REPORT, R.RESULTS, R.FIGURES) == ("report.md", "results.json", "figures")
    assert R.LEVEL_DIRS == ("neural", "bullet") and R.STUDY_FILES == ("beyond.md", "beyond")
    assert R.MARK == {"held": "✅ held", "not held": "❌ not held"}
    assert R.TIE_SENSITIVE == (
        "fig3_shaping_faster", "fig3_fast_decay_fails", "fig3_quick_shaping_faster",
        "fig3_noshaping_fast_fails_half", "fig3_learning_rates", "pp_noshaping_not_found",
        "pp_seventy_times")


def test_verdict_marks():
    assert R._verdict("held") == "✅ held"
    assert R._verdict("not held") == "❌ not held"
    assert R._verdict("partly held") == "◐ partly held"
    assert R._verdict("anything") == "◐ partly held"


def test_report_dir_checks(tmp_path):
    new = tmp_path / "a" / "b"
    assert R._report_dir(new) == new and new.is_dir()
    old = tmp_path / "old"
    for name in ("report.md", "results.json", "figures", "neural", "bullet", "beyond.md",
                 "beyond"):
        (old / name).parent.mkdir(parents=True, exist_ok=True)
        (old / name).write_text("x")
    assert R._report_dir(old) == old
    (old / "b.txt").write_text("x")
    with pytest.raises(UserError) as err:
        R._report_dir(old)
    assert str(err.value).startswith(f"--out {old}: holds other files (b.txt); the report "
                                     "would mix with them")
    assert err.value.hint == "give a new or empty directory, or one with an earlier report"
    for name in ("a.txt", "c.txt", "d.txt"):
        (old / name).write_text("x")
    with pytest.raises(UserError) as err:
        R._report_dir(old)
    assert str(err.value).startswith(f"--out {old}: holds other files (a.txt, b.txt, c.txt, "
                                     "...); the report")
    (old / "a.txt").unlink()
    with pytest.raises(UserError) as err:
        R._report_dir(old)
    assert str(err.value).startswith(f"--out {old}: holds other files (b.txt, c.txt, d.txt); ")
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(UserError) as err:
        R._report_dir(f)
    assert str(err.value).startswith(f"--out {f}: not a directory")


def test_out_dir(tmp_path):
    assert R._out_dir(tmp_path / "x", tmp_path / "runs", True) == tmp_path / "x"
    made = R._out_dir(None, tmp_path / "runs", True)
    assert made.parent == tmp_path / "runs" and "_reproduce_quick_" in made.name
    assert "_reproduce_full_" in R._out_dir(None, tmp_path / "runs", False).name


def test_meta(fixed_provenance):
    assert R._meta(True, 4) == {"mode": "quick", "seed": 4, "wall_s": None,
                                "utc": "2030-01-02T03:04:05.000Z",
                                "dftseq": dftseq.__version__, "git": "0123456789abcdef",
                                "dirty": False, "cpu_count": 3, "python": "3.99"}
    assert R._meta(False, 0)["mode"] == "full"


def test_meta_without_git(monkeypatch, fixed_provenance):
    from dftseq.record import provenance

    monkeypatch.setattr(provenance, "git_info", lambda root=None: (None, None))
    m = R._meta(False, 1)
    assert m["git"] is None and m["dirty"] is None


def test_clean_and_rel(tmp_path):
    assert R._clean(math.inf) is None and R._clean(-math.inf) is None
    assert R._clean(math.nan) is None and R._clean(1.5) == 1.5
    assert R._clean({"a": (1, math.nan), "b": {"c": [math.inf, "s"]}}) == {
        "a": [1, None], "b": {"c": [None, "s"]}}
    assert R._clean(3) == 3 and R._clean("x") == "x"
    assert R._rel(tmp_path / "f" / "a.png", tmp_path) == "f/a.png"
    assert R._rel(Path("/elsewhere/a.png"), tmp_path) == "/elsewhere/a.png"


def _claim(key, verdict, ties="random", **kw) -> Claim:
    base = {"section": "IV-A", "paper": f"paper {key}", "criterion": f"crit {key}",
            "measured": f"meas {key}", "conditions": ["c1", "c2"], "headline": f"head {key}"}
    return Claim(key=key, verdict=verdict, ties=ties, **{**base, **kw})


def test_json_of_claims_and_conditions():
    o = outcome("hf_tlearn", [[1.0, 1.0], [0.0, 0.5]], [10, 20], discovery=[3, -1],
                label="T", wall=1.2345)
    c = _claim("k", "held", numbers={"r": math.inf})
    meta = {"seed": 2, "mode": "quick"}
    data = R._json([c], {"hf_tlearn": o}, meta)
    assert data == {
        "schema": "dftseq.reproduce/1", "seed": 2, "mode": "quick",
        "conditions": {"hf_tlearn": {"command": o.condition.command(2), "label": "T",
                                     "trials": 2, "transitions": 20, "wall_s": 1.23,
                                     "learned_rate": 0.5, "discovery_rate": 0.5,
                                     "final_policy_correctness_mean": 0.75}},
        "claims": [{"key": "k", "section": "IV-A", "paper": "paper k", "criterion": "crit k",
                    "measured": "meas k", "verdict": "held", "ties": "random",
                    "conditions": ["c1", "c2"], "numbers": {"r": None}, "headline": "head k"}]}


def test_ties_section():
    claims = [_claim("fig3_shaping_faster", "held"), _claim("fig3_shaping_faster", "held",
                                                             "first"),
              _claim("pp_seventy_times", "held"), _claim("pp_seventy_times", "not held",
                                                          "first"),
              _claim("fig3_learning_rates", "held"),  # no "first": left out
              _claim("pp_notrace", "held"), _claim("pp_notrace", "not held", "first")]
    assert R._ties_section(claims) == [
        "## Does the conclusion depend on tie-breaking?", "",
        "The paper does not say how ties between equal values are broken. With "
        "zero-initialised tables every choice is tied until a reward arrives: `random` keeps "
        "choosing uniformly (so a greedy agent still explores), `first` (a plain argmax) "
        "repeats the lowest-index behaviour.", "",
        "| claim | ties random | ties first | depends on ties |", "|---|---|---|---|",
        "| fig3_shaping_faster | ✅ held | ✅ held | no |",
        "| pp_seventy_times | ✅ held | ❌ not held | **yes** |"]


NOTE = (" Without shaping the two decays give identical curves (one hides the other): until "
        "the first completion every value is 0, so the greedy choice with random tie-breaking "
        "is as random as the exploratory one and draws the same random numbers; after it the "
        "decay changes the trajectories but, here, at no checkpoint which choice ranks first.")


def _fig3_all(same_random: bool = True, same_first: bool = False) -> dict[str, RE.Outcome]:
    out = {}
    for ties, same in (("random", same_random), ("first", same_first)):
        for key in ("sh_0.999", "sh_0.996", "nosh_0.999", "nosh_0.996"):
            name = f"fig3_{key}_{ties}"
            pc = [[0.0, 1.0], [0.5, 1.0]]
            if key == "nosh_0.996" and not same:
                pc = [[0.0, 1.0], [0.5, 0.75]]
            out[name] = outcome(name, pc, [50, 5000], label=f"L {name}", wall=0.25)
    return out


def test_fig3_notes_only_where_the_curves_are_identical():
    assert R._fig3_notes(_fig3_all(True, False)) == {"random": NOTE}
    assert R._fig3_notes(_fig3_all(False, True)) == {"first": NOTE}
    assert R._fig3_notes(_fig3_all(False, False)) == {}


FIGS_EXPECTED = [
    "## Figures", "",
    "Fig. 3, ties random: mean policy correctness of the four conditions over behavioural "
    "transitions (95 % bootstrap band)." + NOTE, "",
    "![Fig. 3, ties random](figures/fig3_ties_random.png)", "",
    "Fig. 3, ties first: mean policy correctness of the four conditions over behavioural "
    "transitions (95 % bootstrap band).", "",
    "![Fig. 3, ties first](figures/fig3_ties_first.png)", "",
    "Seven behaviours with shaping, with and without trace.", "",
    "![pick_place](figures/pp.png)", "",
    "Time to the first completion of the sequence with shaping and without (long runs, both "
    "tie-breaking rules).", "", "![discovery](figures/disc.png)", "",
    "High failure: T(λ) against SARSA(λ); the legend gives the Mann–Whitney test of the final "
    "policy correctness.", "", "![high_failure](/abs/hf.png)", "",
    "Fig. 4 (a)–(f): value graphs. Each panel is one trial's value table, the median trial "
    "when the trials are ranked by policy correctness (then by robustness margin), so a "
    "condition in which most trials fail shows a failing trial; its caption gives how many "
    "trials are fully correct. Edges: symmetric, row-normalised adjacency, width by weight; "
    "edges of the rewarding sequence in red.", "", "![Fig. 4](figures/fig4.png)", ""]


def _figure_paths(base: Path) -> dict:
    f = base / "figures"
    return {"fig3": {"random": f / "fig3_ties_random.png", "first": f / "fig3_ties_first.png"},
            "pick_place": f / "pp.png", "discovery": f / "disc.png",
            "high_failure": Path("/abs/hf.png"), "fig4": f / "fig4.png"}


def test_figures_section(tmp_path):
    assert R._figures_section(_figure_paths(tmp_path), tmp_path, {"random": NOTE}) == \
        FIGS_EXPECTED


def test_render_exact_text(tmp_path, monkeypatch):
    seen = []

    def robust(out, fig_dir, base):
        seen.append((fig_dir, base))
        return ["ROBUST", ""]

    monkeypatch.setattr(R, "robust_section", robust)
    out = _fig3_all()
    claims = [_claim("fig3_shaping_faster", "held"),
              _claim("fig3_shaping_faster", "partly held", "first", section="IV-B",
                     conditions=["x"])]
    meta = {"mode": "quick", "utc": "NOW", "dftseq": "1.2.3", "git": "abcdefabcdef99",
            "dirty": True, "seed": 8, "wall_s": 7.5, "cpu_count": 2}
    extra = [RE.Condition("ev", "pick_place.yaml", ("log.events=true",), 3, 12_000, 1000)]
    lines = R.render(claims, out, _figure_paths(tmp_path), meta, tmp_path, extra).split("\n")
    assert seen == [(tmp_path / "figures", tmp_path)]
    head = [
        "# Reproduction of the paper's experiments (Sec. IV)", "",
        "Generated by `dftseq reproduce --quick` (quick mode) on NOW: dftseq 1.2.3, git "
        "abcdefabcd (dirty), root seed 8, 8 s on 2 cores. Every condition is a shipped task "
        "plus `--set` overrides and reruns alone with `dftseq train` (the commands are listed "
        "at the end). Figures are honest whatever the verdict.", "",
        "**Measures.** *Policy correctness*: fraction of decision states whose correct "
        "behaviour is the unique maximum of its row (paper: 0.25 per state with four). A trial "
        "has *learned* when its greedy policy is fully correct at the end of the run; its "
        "*first solve* is the first checkpoint with a fully correct policy; *discovery* is the "
        "first completion of the whole sequence; the *robustness margin* is the smallest "
        "(correct value − best wrong value) over decision states. Rates carry Wilson 95 % "
        "intervals, means percentile-bootstrap 95 % intervals.", "",
        "## Summary", "",
        "| # | section | claim | ties | measured | verdict |", "|---|---|---|---|---|---|",
        "| 1 | IV-A | paper fig3_shaping_faster | random | head fig3_shaping_faster | ✅ held |",
        "| 2 | IV-B | paper fig3_shaping_faster | first | head fig3_shaping_faster | "
        "◐ partly held |", ""]
    ties = R._ties_section(claims)
    detail = [
        "## Claims in detail", "",
        "### 1. IV-A: fig3_shaping_faster (ties random)", "", "> paper fig3_shaping_faster", "",
        "- **Criterion:** crit fig3_shaping_faster.", "- **Measured:** meas fig3_shaping_faster.",
        "- **Verdict:** ✅ held.", "- Conditions: `c1`, `c2`.", "",
        "### 2. IV-B: fig3_shaping_faster (ties first)", "", "> paper fig3_shaping_faster", "",
        "- **Criterion:** crit fig3_shaping_faster.", "- **Measured:** meas fig3_shaping_faster.",
        "- **Verdict:** ◐ partly held.", "- Conditions: `x`.", ""]
    conds = ["## Conditions", "",
             "| condition | trials | transitions | wall s | learned | command |",
             "|---|---|---|---|---|---|"]
    for n, o in out.items():
        learned = "50 %" if n == "fig3_nosh_0.996_first" else "100 %"
        conds.append(f"| `{n}` | 2 | 5,000 | 0.2 | {learned} | `{o.condition.command(8)}` |")
    conds += [f"| `ev` | 3 | 12,000 | | | `{extra[0].command(8)}` |", ""]
    assert lines == [*head, *ties, "", *detail, *FIGS_EXPECTED, "ROBUST", "", *conds]
    assert ties[-1] == "| fig3_shaping_faster | ✅ held | ◐ partly held | **yes** |"


def test_render_full_mode_clean_unknown_git(tmp_path, monkeypatch):
    monkeypatch.setattr(R, "robust_section", lambda out, fig_dir, base: [])
    meta = {"mode": "full", "utc": "NOW", "dftseq": "1", "git": None, "dirty": False,
            "seed": 0, "wall_s": 0.4, "cpu_count": 1}
    lines = R.render([], _fig3_all(), _figure_paths(tmp_path), meta, tmp_path).split("\n")
    assert lines[2].startswith("Generated by `dftseq reproduce` (full mode) on NOW: dftseq 1, "
                               "git unknown, root seed 0, 0 s on 1 cores. Every")
    assert lines[-2].startswith("| `fig3_nosh_0.996_first` |")  # no extra rows


def test_figures_draws_every_figure_and_links_the_png(tmp_path, monkeypatch):
    calls = []

    def fake(name):
        def draw(*args):
            calls.append((name, args))
            return [tmp_path / f"{name}.svg", tmp_path / f"{name}.png"]
        return draw

    for name in ("fig3", "pick_place", "discovery", "high_failure", "fig4"):
        monkeypatch.setattr(RF, name, fake(name))
    out, output = {"o": 1}, S.Output(("svg", "png"))
    figs = R._figures(out, tmp_path, output)
    assert figs == {"fig3": {"random": tmp_path / "fig3.png", "first": tmp_path / "fig3.png"},
                    "pick_place": tmp_path / "pick_place.png",
                    "discovery": tmp_path / "discovery.png",
                    "high_failure": tmp_path / "high_failure.png", "fig4": tmp_path / "fig4.png"}
    assert calls[0] == ("fig3", (out, "random", tmp_path, output))
    assert calls[1] == ("fig3", (out, "first", tmp_path, output))
    assert [c[0] for c in calls[2:]] == ["pick_place", "discovery", "high_failure", "fig4"]
    assert all(c[1] == (out, tmp_path, output) for c in calls[2:])


def test_reproduce_with_fakes(tmp_path, monkeypatch, fixed_provenance):
    out = _fig3_all()
    ev = RE.events_condition(True)
    calls = []
    monkeypatch.setattr(RE, "tasks_dir", lambda: calls.append("tasks") or tmp_path)
    monkeypatch.setattr(R, "run_all", lambda conds, seed, log: calls.append(
        ("run_all", len(conds), seed, log)) or out)
    monkeypatch.setattr(R, "run_events", lambda cond, seed: calls.append(
        ("events", cond.name, seed)) or RE.EventShares(cond, np.zeros((1, 3)), np.zeros((1, 3))))
    claims = [_claim("fig3_shaping_faster", "held")]
    monkeypatch.setattr(R, "all_claims", lambda o, e: calls.append(("claims", e.condition.name))
                        or claims)
    monkeypatch.setattr(R, "_figures", lambda o, fig_dir, output: calls.append(
        ("figures", fig_dir, output)) or _figure_paths(tmp_path / "r"))
    monkeypatch.setattr(R, "robust_section", lambda o, fig_dir, base: [])
    logs = []
    path = R.reproduce(tmp_path / "r", quick=True, runs_dir=tmp_path / "runs", seed=6,
                       log=logs.append, output=S.Output(("png",)))
    assert path == tmp_path / "r"
    assert calls == ["tasks", ("run_all", 34, 6, logs.append), ("events", ev.name, 6),
                     ("claims", ev.name), ("figures", path / "figures", S.Output(("png",)))]
    assert len(logs) == 1 and logs[0].startswith("report written in ")
    assert logs[0].endswith(f" s: {path / 'report.md'}")
    report = (path / "report.md").read_text()
    assert report.startswith("# Reproduction of the paper's experiments (Sec. IV)\n")
    assert f"| `{ev.name}` | 20 | 12,000 | | | `{ev.command(6)}` |" in report
    data = json.loads((path / "results.json").read_text())
    assert (path / "results.json").read_text().endswith("}\n")
    assert data["schema"] == "dftseq.reproduce/1" and data["seed"] == 6
    assert data["mode"] == "quick" and data["git"] == "0123456789abcdef"
    assert isinstance(data["wall_s"], float) and data["wall_s"] >= 0.0
    assert [c["key"] for c in data["claims"]] == ["fig3_shaping_faster"]
    assert list(data["conditions"]) == list(out)


# ----------------------------------------------------------------------------- robust
def test_speed_score():
    o = outcome("x", [[0.0, 1.0, 1.0], [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]], [100, 200, 400],
                total=400)
    np.testing.assert_allclose(RR.speed(o), [0.5, 0.0, 0.75])
    from dftseq.analysis.robust import Estimate

    assert RR._est(Estimate(0.12345, 0.1, 1.0)) == "0.123 [0.100, 1.000]"


def _robust_out():
    x = [100, 1000]
    return {"pp_tlearn_trace": outcome("pp_tlearn_trace", [[1.0, 1.0]] * 4, x,
                                       label="T(λ), shaping + trace"),
            "pp_sarsa_trace": outcome("pp_sarsa_trace", [[1.0, 0.0]] * 4, x),
            "zzz": outcome("zzz", [[0.0, 0.0]] * 4, x)}


ROBUST_HEAD = [
    "## Robust statistics", "",
    "After Agarwal et al. (NeurIPS 2021): interquartile mean (IQM) over trials with a "
    "stratified bootstrap 95 % CI, and the probability of improvement P(a > b) (a random "
    "trial of a beats one of b; 0.5 = no difference) with its CI (`dftseq.analysis.robust`, "
    "backend {}). *Final*: policy correctness at the end of the run; *speed*: 1 − (first "
    "fully correct checkpoint) / (run length), 0 if never correct.", "",
    "| comparison (a vs b) | IQM final a | IQM final b | P(a > b) final | IQM speed a | IQM "
    "speed b | P(a > b) speed |", "|---|---|---|---|---|---|---|"]


def test_robust_section_of_constant_scores(tmp_path, captured):
    lines = RR.section(_robust_out(), tmp_path / "figures", tmp_path)
    head = [*ROBUST_HEAD]
    head[2] = head[2].format(robust.backend())
    assert lines == [
        *head,
        "| pick_place: T(λ) vs SARSA(λ) (`pp_tlearn_trace` vs `pp_sarsa_trace`) | "
        "1.000 [1.000, 1.000] | 0.000 [0.000, 0.000] | 1.000 [1.000, 1.000] | "
        "0.900 [0.900, 0.900] | 0.900 [0.900, 0.900] | 0.500 [0.500, 0.500] |", "",
        "Performance profiles of the speed score (fraction of trials above τ, stratified "
        "bootstrap 95 % bands):", "", "![performance profiles](figures/robust_profiles.svg)",
        ""]
    fig, out_dir, stem, output = captured[0]
    assert (out_dir, stem, output) == (tmp_path / "figures", "robust_profiles", None)
    (ax,) = fig.get_axes()
    t, s = ax.get_lines()
    taus = np.linspace(0.0, 1.0, 41)
    np.testing.assert_array_equal(t.get_xdata(), taus)
    np.testing.assert_array_equal(t.get_ydata(), (taus < 0.9).astype(float))
    np.testing.assert_array_equal(s.get_ydata(), (taus < 0.9).astype(float))
    assert (t.get_color(), s.get_color()) == (BLUE, VERMILLION)
    assert (t.get_linestyle(), s.get_linestyle()) == ("-", "-")
    assert (t.get_label(), s.get_label()) == ("T(λ), shaping + trace", "pp_sarsa_trace")
    assert t.get_linewidth() == 1.6
    assert [c.get_alpha() for c in ax.collections] == [0.12, 0.12]
    assert ax.get_xlabel() == (
        "speed score τ\n(speed score of a trial = 1 − (first checkpoint with a fully correct "
        "policy) / (run length),\n0 if the policy is never fully correct)")
    assert ax.get_ylabel() == "fraction of trials with\nspeed score above τ"
    assert ax.get_xlim() == (0.0, 1.0) and ax.get_ylim() == pytest.approx((-0.02, 1.02))
    assert ax.get_title() == ("Performance profiles of the speed score (stratified bootstrap "
                              "95 % bands)")
    (legend,) = fig.legends
    assert legend.get_title().get_text() == (
        "condition (colour: learner; dashed: no trace; dotted: high failure)")
    assert [x.get_text() for x in legend.get_texts()] == ["T(λ), shaping + trace",
                                                         "pp_sarsa_trace"]
    assert legend._ncols == 2


def test_robust_section_without_profiled_conditions_and_outside_base(tmp_path, captured):

    lines = RR.section({"zzz": _robust_out()["zzz"]}, tmp_path, tmp_path)
    assert lines == [*ROBUST_HEAD[:2], ROBUST_HEAD[2].format(robust.backend()),
                     *ROBUST_HEAD[3:], ""]
    assert captured == []
    lines = RR.section(_robust_out(), tmp_path / "figs", tmp_path / "elsewhere")
    assert lines[-2] == f"![performance profiles]({tmp_path / 'figs' / 'robust_profiles.svg'})"


def test_profile_styles():
    assert RR.PROFILE_STYLE == {"pp_tlearn_trace": ("tlearn", "-"),
                                "pp_sarsa_trace": ("sarsa", "-"),
                                "pp_tlearn_notrace": ("tlearn", "--"),
                                "hf_tlearn": ("tlearn", ":"), "hf_sarsa": ("sarsa", ":")}
    assert RR.PROFILED == ("pp_tlearn_trace", "pp_sarsa_trace", "pp_tlearn_notrace",
                           "hf_tlearn", "hf_sarsa")
    assert [p[:2] for p in RR.PAIRS] == [
        ("fig3_sh_0.999_random", "fig3_nosh_0.999_random"),
        ("fig3_sh_0.996_first", "fig3_nosh_0.996_first"),
        ("pp_tlearn_trace", "pp_sarsa_trace"), ("pp_tlearn_trace", "pp_tlearn_notrace"),
        ("pp_tlearn_trace", "pp_noshaping_tlearn_trace_random"), ("hf_tlearn", "hf_sarsa")]


# ----------------------------------------------------------------------------- figures
def test_kind_and_trace_of_a_condition():
    def o(*ov):
        return outcome("x", [[0.0]], [1], overrides=ov)

    assert RF._kind_of(o("a=1", "learner.kind=sarsa")) == "sarsa"
    assert RF._kind_of(o("learner.kinds=x")) == "tlearn"
    assert RF._no_trace(o("learner.lambda=0")) and RF._no_trace(o("learner.lambda = 0.0"))
    assert not RF._no_trace(o("learner.lambda=0.5")) and not RF._no_trace(o())
    assert RF._learner_of(o("learner.kind=sarsa")) == "SARSA(λ)"
    assert RF.TIES_WORDS == {"random": "at random", "first": "by the first maximum"}


def _means(ax):
    return [ln for ln in ax.get_lines() if ln.get_linewidth() == 1.8]


def test_fig3_figure(tmp_path, captured):
    out = _fig3_all()
    paths = RF.fig3(out, "first", tmp_path, S.Output(("png",)))
    assert paths == [tmp_path / "fig3_ties_first.svg", tmp_path / "fig3_ties_first.png"]
    fig, out_dir, stem, output = captured[0]
    assert (out_dir, stem, output) == (tmp_path, "fig3_ties_first", S.Output(("png",)))
    (ax,) = fig.get_axes()
    assert ax.get_title() == ("Fig. 3: four behaviours, T(λ), shaping × exploration decay\n"
                              "2 trials per condition, ties broken by the first maximum")
    means = _means(ax)
    assert [ln.get_color() for ln in means] == list(S.CONDITION_PALETTE[:4])
    assert means[0].get_label() == "L fig3_sh_0.999_first (mean of 2, 95 % CI)"
    assert len(ax.get_lines()) == 4  # no faint single trials
    RF.fig3(out, "random", tmp_path)
    assert captured[1][0].get_axes()[0].get_title().endswith("ties broken at random")


def test_pick_place_figure_colours_by_learner_dashed_without_trace(tmp_path, captured):
    out = {f"pp_{k}_{t}": outcome(f"pp_{k}_{t}", [[0.0, 1.0]], [200, 20_000], label=f"{k} {t}",
                                  overrides=(f"learner.kind={k}",
                                             *(("learner.lambda=0",) if t == "notrace" else ())))
           for k in ("tlearn", "sarsa") for t in ("trace", "notrace")}
    RF.pick_place(out, tmp_path)
    fig, _, stem, _ = captured[0]
    assert stem == "pick_place_shaping"
    (ax,) = fig.get_axes()
    assert ax.get_title() == ("Pick and place (7 behaviours) with shaping: with and without the "
                              "trace")
    means = _means(ax)
    assert [ln.get_color() for ln in means] == [BLUE, BLUE, VERMILLION, VERMILLION]
    assert [ln.get_linestyle() for ln in means][0] == "-"
    assert means[1].get_linestyle() == "--" and means[3].get_linestyle() == "--"
    assert [ln.get_label().split(" (")[0] for ln in means] == [
        "tlearn trace", "tlearn notrace", "sarsa trace", "sarsa notrace"]


def test_high_failure_figure_note(tmp_path, captured):
    x = [1000, 150_000]
    out = {"hf_tlearn": outcome("hf_tlearn", [[0, 1.0], [0, 1.0], [0, 1.0], [0, 0.5]], x,
                                overrides=("learner.kind=tlearn",), label="T"),
           "hf_sarsa": outcome("hf_sarsa", [[0, 0.0], [0, 0.25], [0, 0.1], [0, 0.2]], x,
                               overrides=("learner.kind=sarsa",), label="S")}
    RF.high_failure(out, tmp_path)
    fig, _, stem, _ = captured[0]
    assert stem == "high_failure"
    (ax,) = fig.get_axes()
    assert ax.get_title() == ("Pick and place, high failure\n(70 % failure at orient arm → "
                              "reach and at reach → close gripper)")
    # every T(λ) value beats every SARSA(λ) one: U = 16 of 16; the exact test of 4 and 4 would
    # give 2/70, scipy's asymptotic one (ties among T's) is what p_text prints
    from scipy import stats

    p = stats.mannwhitneyu([1, 1, 1, 0.5], [0, 0.25, 0.1, 0.2]).pvalue
    ptxt = f"p = {p:.3f}" if p < 0.01 else f"p = {p:.2f}"
    assert fig.legends[0].get_title().get_text() == (
        "final policy correctness, two-sided Mann–Whitney U:\n"
        f"P(T(λ) better than SARSA(λ)) = 1.00, {ptxt}\n"
        "fully correct: 75 % vs 0 % of 4 trials")
    assert [ln.get_color() for ln in _means(ax)] == [BLUE, VERMILLION]


def test_discovery_figure(tmp_path, captured):
    out = {"pp_tlearn_trace": outcome("pp_tlearn_trace", [[0.0]] * 4, [20_000],
                                      discovery=[3000, 1000, -1, 2000], label="A"),
           "pp_noshaping_long_random": outcome("pp_noshaping_long_random", [[0.0]] * 2,
                                               [600_000], discovery=[-1, -1], label="B"),
           "pp_noshaping_long_first": outcome("pp_noshaping_long_first", [[0.0]] * 2,
                                              [600_000], discovery=[500, -1], label="C",
                                              trials=4)}
    RF.discovery(out, tmp_path)
    fig, _, stem, _ = captured[0]
    assert stem == "discovery_no_shaping"
    assert tuple(fig.get_size_inches()) == pytest.approx((6.4, 3.6))
    (ax,) = fig.get_axes()
    a, b, c = ax.get_lines()
    np.testing.assert_array_equal(a.get_xdata(), [1.0, 1000.0, 2000.0, 3000.0, 20_000.0])
    np.testing.assert_array_equal(a.get_ydata(), [0.0, 0.25, 0.5, 0.75, 0.75])
    np.testing.assert_array_equal(b.get_xdata(), [1.0, 600_000.0])
    np.testing.assert_array_equal(b.get_ydata(), [0.0, 0.0])
    np.testing.assert_array_equal(c.get_ydata(), [0.0, 0.25, 0.25])  # of 4 trials
    assert a.get_drawstyle() == "steps-post" and a.get_linewidth() == 1.6
    assert [ln.get_color() for ln in (a, b, c)] == list(S.CONDITION_PALETTE[:3])
    assert [ln.get_label() for ln in (a, b, c)] == ["A, 4 trials", "B, 2 trials", "C, 4 trials"]
    assert ax.get_xscale() == "log" and ax.get_xlim()[0] == 100
    assert ax.get_ylim() == pytest.approx((-0.02, 1.02))
    assert ax.get_xlabel() == "behavioural transitions (log scale)"
    assert ax.get_ylabel() == "fraction of trials that\ncompleted the sequence"
    assert ax.get_title() == ("First completion of the 7-behaviour sequence, with and without "
                              "shaping")
    assert ax.xaxis.get_major_formatter()(10_000, 0) == "10,000"
    assert ax.xaxis.get_minor_formatter()(200, 0) == ""
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["A, 4 trials", "B, 2 trials",
                                                                 "C, 4 trials"]


def test_median_trial_ranks_by_correctness_then_margin_then_index():
    x = [100, 200]
    pc = [[0, 0.5], [0, 1.0], [0, 0.5], [0, 0.25], [0, 1.0]]
    margins = np.array([[[0.0]] * 2, [[0.0]] * 2, [[0.0]] * 2, [[0.0]] * 2, [[0.0]] * 2])
    margins[0, 1, 0], margins[2, 1, 0] = 3.0, -1.0
    o = outcome("x", pc, x, margins=margins)
    # ranked: 3 (0.25), 2 (0.5, margin −1), 0 (0.5, margin 3), 1, 4: the middle is trial 0
    assert RF.median_trial(o, 200) == 0
    # an even count: the lower median; at 100 all tie: by index, trials 0, 1, 2, 3 -> 1
    o4 = outcome("x", pc[:4], x, margins=margins[:4])
    assert RF.median_trial(o4, 100) == 1
    assert RF.median_trial(o4, 200) == 2  # 3, 2, 0, 1


def test_fig4_panels_captions():
    values = np.zeros((3, 2, 3, 3))
    values[1, 1] = np.eye(3)
    o = outcome("x", [[0, 0.5], [0, 1.0], [0, 1.0]], [100, 20_000], values=values)
    v, cap = RF._fig4_panel(o, "a", "initial", 0)
    assert cap == "(a) initial" and v.shape == (3, 3) and not v.any()
    v, cap = RF._fig4_panel(o, "c", "T(λ)", 20_000)
    np.testing.assert_array_equal(v, np.eye(3))  # the median trial is trial 1
    assert cap == ("(c) T(λ), 20,000 transitions\nmedian trial: policy correctness 1.00\n"
                   "(2 of 3 trials fully correct)")
    o0 = outcome("x", [[0, 0.5]], [100, 20_000])
    assert RF._fig4_panel(o0, "d", "D", 20_000)[1] == (
        "(d) D, 20,000 transitions\nmedian trial: policy correctness 0.50; every value 0\n"
        "(0 of 1 trials fully correct)")


def test_fig4_figure(tmp_path, captured):
    names = {"states": ["s0", "s1", "fail"], "sequence": ["s0", "s1"]}
    x = [100, 20_000, 150_000]
    out = {n: outcome(n, [[0, 1.0, 1.0]], x, names=names)
           for n in ("pp_tlearn_trace", "pp_sarsa_trace", "pp_noshaping_sarsa_trace_random",
                     "hf_sarsa", "hf_tlearn")}
    RF.fig4(out, tmp_path)
    fig, _, stem, _ = captured[0]
    assert stem == "fig4"
    assert tuple(fig.get_size_inches()) == pytest.approx((12.0, 10.4))
    assert fig._suptitle.get_text() == (
        "Fig. 4: learned value graphs of pick and place (7 behaviours); each panel one trial, "
        "the median by policy correctness")
    titles = [ax.get_title() for ax in fig.get_axes()]
    assert titles[0] == "(a) initial values (zeros)"
    assert titles[1].startswith("(b) SARSA(λ), shaping + trace, 20,000 transitions\n")
    assert titles[4].startswith("(e) SARSA(λ), high failure, 150,000 transitions\n")
    assert titles[5].startswith("(f) T(λ), high failure, 150,000 transitions\n")
    assert [f[:4] for f in RF.FIG4] == [
        ("a", "initial values (zeros)", "pp_tlearn_trace", 0),
        ("b", "SARSA(λ), shaping + trace", "pp_sarsa_trace", 20_000),
        ("c", "T(λ), shaping + trace", "pp_tlearn_trace", 20_000),
        ("d", "SARSA(λ), no shaping", "pp_noshaping_sarsa_trace_random", 20_000),
        ("e", "SARSA(λ), high failure", "hf_sarsa", 150_000),
        ("f", "T(λ), high failure", "hf_tlearn", 150_000)]
