"""Known answers for ``dftseq.analysis.report_levels`` (``dftseq reproduce --level neural``
and ``--level bullet``): the conditions, the measures, the report text line by line, the
figures' artists, the physics summary from a hand-made data.h5, and the orchestration with
the runs replaced by fakes (no engine, no physics, no git subprocess)."""

from __future__ import annotations

import json
import math
from contextlib import contextmanager
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

import dftseq
from dftseq.analysis import report_experiments as RE
from dftseq.analysis import report_levels as RL
from dftseq.analysis import style as S
from dftseq.analysis.figures import PC_LABEL
from dftseq.analysis.survival import kaplan_meier
from dftseq.errors import RunInterrupted, UserError
from dftseq.learn.engine import Results

Z95 = 1.959963984540054
BLUE, VERMILLION = "#0072B2", "#D55E00"


def wilson(k: int, n: int) -> tuple[float, float]:
    p, z = k / n, Z95
    centre = p + z * z / (2 * n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return (centre - half) / (1 + z * z / n), (centre + half) / (1 + z * z / n)


def learned_text(k: int, n: int) -> str:
    lo, hi = wilson(k, n)
    return f"{k}/{n} ({100 * lo:.0f}–{100 * hi:.0f} %)"


def outcome(name: str, pc, transitions, discovery=None, time_steps=None, overrides=(),
            label: str = "", total: int | None = None, wall: float = 1.25) -> RE.Outcome:
    pc = np.asarray(pc, dtype=np.float64)
    t, c = pc.shape
    x = np.asarray(transitions, dtype=np.int64)
    d = np.full(t, -1, dtype=np.int64) if discovery is None else np.asarray(discovery)
    ts = np.zeros((t, c)) if time_steps is None else np.asarray(time_steps, dtype=np.float64)
    res = Results(trial_ids=np.arange(t), transitions=x, policy_correctness=pc,
                  margins=np.zeros((t, c, 1)), cumulative_reward=np.zeros((t, c)),
                  epsilon=np.zeros((t, c)), episodes=np.zeros((t, c)), time_steps=ts,
                  values=np.zeros((t, c, 2, 2)), discovery_transition=d,
                  discovery_time_step=d)
    cond = RE.Condition(name, "pick_place.yaml", tuple(overrides), t,
                        int(x[-1]) if total is None else total, int(x[0]), label)
    return RE.Outcome(cond, res, {}, wall)


@pytest.fixture
def fixed_provenance(monkeypatch):
    """No git subprocess, a fixed host and clock: ``_meta`` is known."""
    from dftseq.record import manifest, provenance

    monkeypatch.setattr(provenance, "git_info",
                        lambda root=None: ({"commit": "0123456789abcdef", "dirty": True}, None))
    monkeypatch.setattr(provenance, "host_info", lambda: {"cpu_count": 3, "python": "3.99"})
    monkeypatch.setattr(manifest, "utc_now", lambda: "2030-01-02T03:04:05.000Z")


@pytest.fixture
def captured(monkeypatch):
    """``style.save`` replaced: the figures are kept, no file is written."""
    saved: list[tuple] = []

    def fake_save(fig, out_dir, stem, output=None):
        saved.append((fig, Path(out_dir), stem, output))
        return [Path(out_dir) / f"{stem}.png"]

    monkeypatch.setattr(S, "save", fake_save)
    return saved


# ----------------------------------------------------------------------------- conditions
def test_constants():
    assert RL.LEVELS == ("transition", "neural", "bullet")
    assert (RL.FIRST_SOLVE, RL.DISCOVERY, RL.FINAL_PC) == (
        "first solve", "discovery", "final policy correctness")
    assert RL.QUICK_TRANSITIONS == {"four_behaviors.yaml": 600, "pick_place.yaml": 1000,
                                    "pick_place_high_failure.yaml": 1000}
    assert RL.QUICK_TRIALS == 4 and RL.BULLET_TASK == "pick_place_bullet.yaml"
    assert RL.NEURAL_CLAIMS["fig3_nosh_0.996_random"] == (
        "IV-A, Fig. 3: without shaping, quick decay fails", "final policy correctness")
    assert RL.NEURAL_CLAIMS["pp_noshaping_tlearn_trace_random"] == (
        "IV-B: without shaping the sequence is rarely found", "discovery")
    assert [v[1] for v in RL.NEURAL_CLAIMS.values()] == [
        "first solve", "first solve", "first solve", "final policy correctness", "first solve",
        "first solve", "discovery", "final policy correctness", "final policy correctness"]


def test_neural_conditions_full_quick_and_given_trials():
    names = list(RL.NEURAL_CLAIMS)
    full = RL.neural_conditions(False)
    assert [c.name for c in full] == names
    by = {c.name: c for c in full}
    assert (by["fig3_sh_0.999_random"].trials, by["fig3_sh_0.999_random"].transitions,
            by["fig3_sh_0.999_random"].checkpoint_every) == (100, 5000, 50)
    assert (by["hf_sarsa"].trials, by["hf_sarsa"].transitions,
            by["hf_sarsa"].checkpoint_every) == (100, 150_000, 1000)
    assert (by["pp_noshaping_tlearn_trace_random"].transitions) == 150_000
    quick = {c.name: c for c in RL.neural_conditions(True)}
    assert (quick["fig3_sh_0.996_random"].trials, quick["fig3_sh_0.996_random"].transitions,
            quick["fig3_sh_0.996_random"].checkpoint_every) == (4, 600, 60)
    assert (quick["pp_tlearn_notrace"].transitions,
            quick["pp_tlearn_notrace"].checkpoint_every) == (1000, 100)
    assert (quick["hf_tlearn"].trials, quick["hf_tlearn"].transitions) == (4, 1000)
    assert quick["hf_tlearn"].overrides == ("learner.kind=tlearn",)
    seven = RL.neural_conditions(True, trials=7)
    assert {c.trials for c in seven} == {7}
    assert {c.trials for c in RL.neural_conditions(False, trials=3)} == {3}
    assert {c.transitions for c in RL.neural_conditions(False, trials=3)} == {5000, 20_000,
                                                                              150_000}


def test_measure_censors_at_the_run_length_plus_one():
    pc = [[0.0, 1.0, 1.0], [0.0, 0.0, 0.5], [1.0, 1.0, 0.0]]
    o = outcome("x", pc, [10, 20, 30], discovery=[5, -1, 0], total=30)
    fs = RL.measure(o, RL.FIRST_SOLVE)
    assert fs.dtype == np.float64
    np.testing.assert_array_equal(fs, [20.0, 31.0, 10.0])
    np.testing.assert_array_equal(RL.measure(o, RL.DISCOVERY), [5.0, 31.0, 0.0])
    fp = RL.measure(o, RL.FINAL_PC)
    assert fp.dtype == np.float64
    np.testing.assert_array_equal(fp, [1.0, 0.5, 0.0])


def test_median_difference_ci_degenerate_y_and_constant_pairs():
    assert RL.median_difference_ci(np.array([1.0, 3.0]), np.array([1.0])) == (1.0, 1.0, 1.0)
    # x constant, y not: a bootstrap interval (y's median resamples to 0, 1/2, 1)
    assert RL.median_difference_ci(np.full(2, 5.0), np.array([0.0, 1.0])) == (4.5, 4.0, 5.0)


def test_compare_levels_skips_missing_conditions():
    x = [100, 200]
    neural = {"hf_tlearn": outcome("hf_tlearn", [[1, 1], [0, 1], [0, 0.5]], x)}
    engine = {"hf_tlearn": outcome("hf_tlearn", [[0, 0], [0, 0.25], [0, 0.75]], x),
              "hf_sarsa": outcome("hf_sarsa", [[0, 0]], x)}
    rows = RL.compare_levels(neural, engine)
    assert len(rows) == 1
    r = rows[0]
    assert (r.condition, r.claim, r.measure) == ("hf_tlearn", "IV-C: high failure, T(λ)",
                                                 "final policy correctness")
    assert r.neural == (1.0, 0.75, 1.0)  # of 1, 1, 0.5
    assert r.transition == (0.25, 0.125, 0.5)  # of 0, 0.25, 0.75
    assert r.difference[0] == 0.75
    assert r.neural_learned == (2, 3) and r.transition_learned == (0, 3)
    # U = 8 of 9 pairs, one tie of two among 6 values: normal approximation with tie and
    # continuity correction, two-sided
    z = (8 - 4.5 - 0.5) / math.sqrt(9 / 12 * (7 - 6 / 30))
    assert r.mann_whitney_p == pytest.approx(math.erfc(z / math.sqrt(2)))


# ----------------------------------------------------------------------------- neural report
def test_fmt_mi_learned():
    assert RL._fmt(0.456, RL.FINAL_PC) == "0.46"
    assert RL._fmt(12345.6, RL.FIRST_SOLVE) == "12,346"
    assert RL._fmt(12345.6, RL.DISCOVERY) == "12,346"
    assert RL._mi(None, RL.FIRST_SOLVE) == "-"
    assert RL._mi((1500.0, 1000.0, 2500.0), RL.FIRST_SOLVE) == "1,500 [1,000, 2,500]"
    assert RL._mi((0.5, 0.25, 1.0), RL.FINAL_PC) == "0.50 [0.25, 1.00]"
    assert RL._learned((3, 4)) == learned_text(3, 4)
    assert RL._learned((0, 10)) == learned_text(0, 10) == "0/10 (0–28 %)"


NEURAL_INTRO = [
    "Each condition is run twice with the same seeds: by the neural agent (every behaviour a "
    "DFT elementary behaviour whose task, intention, CoS and CoD nodes are integrated time "
    "step by time step; a CoS or CoD crossing threshold is the stable state the learner "
    "sees) and by the transition engine (the learner asks the abstract world for the next "
    "stable state). The learner's random stream is the same at both levels; the world's "
    "draws come from a separate stream at the neural level, so single trials differ and the "
    "comparison is between distributions.", "",
    "**Measures.** *first solve*: the first checkpoint with a fully correct greedy policy; "
    "*discovery*: the first completion of the sequence; a trial that never got there counts "
    "as the run's length + 1 (censored), so medians at that value mean 'more than half "
    "never'. *final policy correctness*: at the end of the run. Difference = neural − "
    "transition, median against median, percentile-bootstrap 95 % CI; p: two-sided "
    "Mann–Whitney U. *learned*: fully correct at the end (Wilson 95 %).", "",
    "| claim | condition | trials × transitions | measure | neural median [IQR] | transition "
    "median [IQR] | difference [95 % CI] | Mann–Whitney p | learned neural | learned "
    "transition |",
    "|---|---|---|---|---|---|---|---|---|---|",
]


def _neural_rows():
    rows = [RL.LevelComparison("pp_tlearn_trace", "claim A", RL.FIRST_SOLVE,
                               (1234.0, 1000.0, 2000.0), None, (-5.0, -10.0, 3.0),
                               float("nan"), (3, 4), (0, 4)),
            RL.LevelComparison("hf_sarsa", "claim B", RL.FINAL_PC, (0.5, 0.25, 0.75),
                               (1.0, 1.0, 1.0), (-0.5, -0.75, -0.25), 0.012345, (1, 4),
                               (4, 4))]
    x = [100, 20_000]
    neural = {"pp_tlearn_trace": outcome("pp_tlearn_trace", np.zeros((4, 2)), x,
                                         time_steps=[[0, 10], [0, 20], [0, 30], [0, 40]],
                                         wall=3.25),
              "hf_sarsa": outcome("hf_sarsa", np.zeros((4, 2)), [10, 1500],
                                  time_steps=[[0, 1000], [0, 2001], [0, 0], [0, 0]],
                                  wall=0.04)}
    return rows, neural


def _neural_meta(**kw):
    meta = {"mode": "quick", "utc": "UTC-NOW", "dftseq": "9.8.7", "git": "0123456789abcdef",
            "dirty": True, "seed": 5, "wall_s": 12.6, "cpu_count": 2, "conditions_done": 1,
            "conditions_planned": 2}
    return {**meta, **kw}


def test_render_neural_exact_text(tmp_path):
    rows, neural = _neural_rows()
    text = RL.render_neural(rows, neural, _neural_meta(), tmp_path / "figures" / "levels.png",
                            tmp_path)
    expected = [
        "# The paper's abstract experiments at the neural level", "",
        "Generated by `dftseq reproduce --level neural --quick` on UTC-NOW (dftseq 9.8.7, git "
        "0123456789 (dirty), root seed 5, 13 s on 2 cores).", "",
        "**Partial report: 1 of 2 conditions ran.**", "",
        *NEURAL_INTRO,
        f"| claim A | `pp_tlearn_trace` | 4 × 20,000 | first solve | 1,234 [1,000, 2,000] | - | "
        f"-5 [-10, 3] | - | {learned_text(3, 4)} | {learned_text(0, 4)} |",
        f"| claim B | `hf_sarsa` | 4 × 1,500 | final policy correctness | 0.50 [0.25, 0.75] | "
        f"1.00 [1.00, 1.00] | -0.50 [-0.75, -0.25] | 0.0123 | {learned_text(1, 4)} | "
        f"{learned_text(4, 4)} |", "",
        "Neural time: mean simulated time steps per trial at the end of each run (the "
        "transition level counts the same world durations).", "",
        "| condition | neural wall s | time steps per trial |", "|---|---|---|",
        "| `pp_tlearn_trace` | 3.2 | 25 |", "| `hf_sarsa` | 0.0 | 750 |", "",
        "Mean policy correctness over transitions, neural (solid) and transition level "
        "(dashed), one panel per condition.", "",
        "![levels](figures/levels.png)", "",
        "Commands: each condition is `dftseq train` of the transition-level command "
        "(docs/reproduction) plus `--set agent=neural`; see results.json.", ""]
    assert text.split("\n") == expected


def test_render_neural_full_mode_clean_unknown_git_no_figure(tmp_path):
    rows, neural = _neural_rows()
    meta = _neural_meta(mode="full", git=None, dirty=False, conditions_done=2)
    lines = RL.render_neural(rows, neural, meta, None, tmp_path).split("\n")
    assert lines[2] == ("Generated by `dftseq reproduce --level neural` on UTC-NOW (dftseq "
                        "9.8.7, git unknown, root seed 5, 13 s on 2 cores).")
    assert lines[4] == NEURAL_INTRO[0]
    assert not any(line.startswith("**Partial") for line in lines)
    assert not any("![levels]" in line for line in lines)
    assert lines[-4].startswith("| `hf_sarsa` |")


def test_kind_of_a_condition():
    assert RL._kind(outcome("a", [[0.0]], [1], overrides=("x=1", "learner.kind=sarsa"))) == \
        "sarsa"
    assert RL._kind(outcome("a", [[0.0]], [1], overrides=("learner.lambda=0",))) == "tlearn"


def test_curves_figure_artists(tmp_path, captured):
    x = [1000, 2000]
    names = ["pp_tlearn_trace", "hf_sarsa", "c3", "c4"]
    kinds = ("learner.kind=tlearn", "learner.kind=sarsa", "learner.kind=qlambda", "x=1")
    neural = {n: outcome(n, [[0.0, 1.0], [0.5, 1.0]], x, overrides=(k,),
                         label="" if n == "c4" else f"label {n}")
              for n, k in zip(names, kinds, strict=True)}
    engine = {n: outcome(n, [[0.0, 0.0], [1.0, 0.5]], x) for n in names}
    path = RL._curves_figure(neural, engine, tmp_path / "figures")
    assert path == tmp_path / "figures" / "levels.png"
    fig, out_dir, stem, output = captured[0]
    assert (out_dir, stem, output) == (tmp_path / "figures", "levels", S.Output(("png",), 120))
    assert tuple(fig.get_size_inches()) == pytest.approx((12.6, 6.2))
    axes = fig.get_axes()
    assert len(axes) == 6
    assert [ax.axison for ax in axes] == [True] * 4 + [False] * 2
    assert [ax.get_title() for ax in axes[:4]] == ["label pp_tlearn_trace", "label hf_sarsa",
                                                  "label c3", "c4"]
    colours = [BLUE, VERMILLION, "#009E73", BLUE]
    for ax, colour in zip(axes[:4], colours, strict=True):
        solid, dashed = ax.get_lines()
        assert (solid.get_linestyle(), dashed.get_linestyle()) == ("-", "--")
        assert solid.get_color() == dashed.get_color() == colour
        assert (solid.get_label(), dashed.get_label()) == ("neural agent", "transition level")
        np.testing.assert_array_equal(solid.get_xdata(), x)
        np.testing.assert_array_equal(solid.get_ydata(), [0.25, 1.0])
        np.testing.assert_array_equal(dashed.get_ydata(), [0.5, 0.25])
        assert ax.get_ylim() == pytest.approx((-0.02, 1.02))
        assert ax.get_xlabel() == "behavioural transitions"
        assert ax.get_ylabel() == "policy correctness"
        assert ax.title.get_fontsize() == 8
        assert ax.xaxis.get_major_formatter()(20000, 0) == "20,000"
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == ["neural agent", "transition level"]
    assert legend.get_title().get_text() == (
        "mean over trials (colour: learner; policy correctness: fraction of decision states "
        "with the correct greedy choice)")
    assert legend.get_title().get_fontsize() == 7
    assert legend.get_texts()[0].get_fontsize() == 7
    assert legend._ncols == 2 and not legend.get_frame_on()


def test_curves_figure_of_seven_conditions_has_three_rows(tmp_path, captured):
    x = [10, 20]
    neural = {f"c{i}": outcome(f"c{i}", [[0.0, 1.0]], x) for i in range(7)}
    RL._curves_figure(neural, neural, tmp_path)
    fig = captured[0][0]
    assert tuple(fig.get_size_inches()) == pytest.approx((12.6, 2.9 * 3 + 0.4))
    assert [ax.axison for ax in fig.get_axes()] == [True] * 7 + [False] * 2


# ----------------------------------------------------------------------------- bullet run
def write_run(run: Path, pc, x, disc, episodes, ticks, reset: str | None = "pose",
              manifest: dict | None = None) -> Path:
    run.mkdir(parents=True, exist_ok=True)
    pc = np.asarray(pc, dtype=np.float64)
    t, c = pc.shape
    with h5py.File(run / "data.h5", "w") as f:
        f["curves/policy_correctness"] = pc
        f["checkpoints/transition"] = np.asarray(x, dtype=np.int64)
        f["trials/discovery_transition"] = np.asarray(disc, dtype=np.int64)
        f["curves/episodes"] = np.tile(np.asarray(episodes)[:, None], (1, c))
        f["curves/time_steps"] = np.tile(np.asarray(ticks)[:, None], (1, c))
    bullet = {"substeps": 4, "physics_hz": 240}
    if reset is not None:
        bullet["reset"] = reset
    (run / "spec.resolved.yaml").write_text(yaml.safe_dump({"bullet": bullet}))
    (run / "manifest.json").write_text(json.dumps(manifest or {}))
    return run


PC3 = [[0.0, 1.0, 1.0], [0.0, 0.0, 0.5], [1.0, 1.0, 1.0]]
X3 = [100, 200, 300]


def test_bullet_summary_from_a_hand_made_run(tmp_path):
    run = write_run(tmp_path / "run", PC3, X3, [30, -1, 10], [5, 0, 7], [2400, 4800, 0])
    s = RL.bullet_summary(run)
    km = kaplan_meier(np.array([200.0, 300.0, 100.0]), np.array([False, True, False]))
    assert km.median == 200.0  # S: 2/3 after 100, 1/3 after 200
    assert s["trials"] == 3 and s["transitions"] == 300 and s["reset"] == "pose"
    assert s["first_solve_km"] == {"median": 200.0, "median_ci95": list(km.median_ci),
                                   "events": 2, "censored": 1,
                                   "fraction_by_end": pytest.approx(2 / 3)}
    assert s["first_deposit"] == {"reached": 2, "median_iqr": (20.0, 15.0, 25.0)}
    assert s["first_solve"] == {"reached": 2, "median_iqr": (150.0, 125.0, 175.0)}
    lo, hi = wilson(2, 3)
    assert s["learned"]["count"] == 2 and s["learned"]["fraction"] == 2 / 3
    assert s["learned"]["wilson95"] == pytest.approx((lo, hi))
    assert s["final_policy_correctness"] == [1.0, 0.5, 1.0]
    # a tick is substeps / physics_hz = 4 / 240 s
    assert s["per_trial"] == [
        {"trial": 0, "first_deposit": 30, "first_solve": 200, "final_policy_correctness": 1.0,
         "deposits": 5, "simulated_s": 40.0},
        {"trial": 1, "first_deposit": -1, "first_solve": -1, "final_policy_correctness": 0.5,
         "deposits": 0, "simulated_s": 80.0},
        {"trial": 2, "first_deposit": 10, "first_solve": 100, "final_policy_correctness": 1.0,
         "deposits": 7, "simulated_s": 0.0}]
    for r in s["per_trial"]:
        assert type(r["first_deposit"]) is int and type(r["deposits"]) is int


def test_bullet_summary_default_reset_and_nothing_reached(tmp_path):
    run = write_run(tmp_path / "run", [[0.0, 0.5]], [3, 6], [-1], [0], [60], reset=None)
    s = RL.bullet_summary(run)
    assert s["reset"] == "scene"
    assert s["first_deposit"] == {"reached": 0, "median_iqr": None}
    assert s["first_solve"] == {"reached": 0, "median_iqr": None}
    assert s["first_solve_km"]["median"] == math.inf
    assert s["first_solve_km"]["fraction_by_end"] == 0.0
    assert s["learned"]["count"] == 0 and s["learned"]["fraction"] == 0.0


def test_first_solve_km_censors_at_the_last_checkpoint():
    km = RL.first_solve_km(np.array(PC3), np.array(X3))
    np.testing.assert_array_equal(km.times, [100.0, 200.0, 300.0])
    np.testing.assert_allclose(km.survival, [2 / 3, 1 / 3, 1 / 3])
    assert (km.n, km.events, km.censored) == (3, 2, 1)


def _summary(**kw):
    s = {"trials": 3, "transitions": 12_000, "run": "runs/the-run", "reset": "scene",
         "first_solve_km": {"median": 2500.0, "median_ci95": [1000.0, math.inf],
                            "events": 2, "censored": 1, "fraction_by_end": 2 / 3},
         "first_deposit": {"reached": 2, "median_iqr": (1500.0, 1250.0, 1750.0)},
         "first_solve": {"reached": 0, "median_iqr": None},
         "learned": {"count": 1, "fraction": 1 / 3, "wilson95": (0.0615, 0.7923)},
         "per_trial": [{"trial": 0, "first_deposit": 1234, "first_solve": -1,
                        "final_policy_correctness": 0.5, "deposits": 3, "simulated_s": 150.0},
                       {"trial": 1, "first_deposit": -1, "first_solve": 11000,
                        "final_policy_correctness": 1.0, "deposits": 0, "simulated_s": 29.0}]}
    return {**s, **kw}


BULLET_META = {"dftseq": "9.8.7", "git": "fedcba9876543210", "seed": 11, "wall_s": 99.5,
               "cpu_count": 4, "mode": "quick", "utc": "WHEN"}

BULLET_TABLE = [
    "| measure | value |", "|---|---|",
    "| first correct greedy policy, Kaplan–Meier median [95 % CI] (1 censored at 12,000) | "
    "2,500 [1,000, not reached]; correct by the end: 67 % |",
    "| first correct greedy policy, transition: median [IQR] over the trials that reached "
    "it | 0/3 trials |",
    "| first deposit (first completion of the sequence), transition: median [IQR] over the "
    "trials that reached it | 1,500 [1,250, 1,750] (2/3 trials) |",
    "| learned at the end (fully correct policy) | 1/3 = 33 % (Wilson 95 %: 6–79 %) |",
    "| run length | 12,000 transitions per trial |", "",
    "Each trial is one seed (its streams spawned from the root seed: "
    "`SeedSequence(root, spawn_key=(trial, ...))`), learning from scratch (values 0).", "",
    "| trial | first deposit | first correct greedy policy | final correctness | deposits | "
    "simulated time |", "|---|---|---|---|---|---|",
    "| 0 | 1,234 | not by 12,000 | 0.500 | 3 | 2 min |",
    "| 1 | not by 12,000 | 11,000 | 1.000 | 0 | 0 min |", ""]


def test_render_bullet_of_reproduce_exact_text():
    text = RL.render_bullet(_summary(), BULLET_META, ["run.trials=3", "run.seed=11"],
                            Path("figures/curves.png"))
    assert text.split("\n") == [
        "# The youBot task learned in physics", "",
        "Generated by `dftseq reproduce --level bullet --quick --trials 3` on WHEN (dftseq "
        "9.8.7, git fedcba9876, root seed 11, 100 s on 4 cores). Run: `runs/the-run` = "
        "`dftseq train tasks/pick_place_bullet.yaml --set run.trials=3 --set run.seed=11`.",
        "", *BULLET_TABLE, "![policy correctness per trial](figures/curves.png)", ""]


def test_render_bullet_full_mode_reset_resumed_no_figure_no_km():
    s = _summary(reset="pose")
    del s["first_solve_km"]
    meta = {**BULLET_META, "mode": "full", "git": None, "resumed_from": 6000}
    lines = RL.render_bullet(s, meta, []).split("\n")
    assert lines[2] == (
        "Generated by `dftseq reproduce --level bullet --trials 3 --reset pose` on WHEN "
        "(dftseq 9.8.7, git unknown, root seed 11, 100 s on 4 cores for the transitions after "
        "6,000: the run was resumed there). Run: `runs/the-run` = `dftseq train "
        "tasks/pick_place_bullet.yaml `.")
    assert lines[4:] == [*BULLET_TABLE[:2], *BULLET_TABLE[3:]]


def test_bullet_header_of_a_train_run():
    meta = {**BULLET_META, "command": "dftseq train t.yaml", "task": "pick_place_bullet"}
    assert RL._bullet_header(_summary(), meta, ["x"]) == [
        "# `pick_place_bullet` learned in physics", "",
        "From the run `runs/the-run`: `dftseq train t.yaml`, started WHEN (dftseq 9.8.7, git "
        "fedcba9876, root seed 11, 100 s on 4 cores)."]


def test_km_line_and_per_trial_edges():
    assert RL._km_line({"transitions": 5}) == []
    s = {"transitions": 1500, "first_solve_km": {"median": math.inf,
                                                 "median_ci95": [math.inf, math.inf],
                                                 "censored": 4, "fraction_by_end": 0.0}}
    assert RL._km_line(s) == [
        "| first correct greedy policy, Kaplan–Meier median [95 % CI] (4 censored at 1,500) | "
        "not reached [not reached, not reached]; correct by the end: 0 % |"]
    assert RL._per_trial_lines({"transitions": 10}) == [
        "| trial | first deposit | first correct greedy policy | final correctness | deposits | "
        "simulated time |", "|---|---|---|---|---|---|", ""]
    one = {"transitions": 10, "per_trial": [{"trial": 7, "first_deposit": 0, "first_solve": 0,
                                             "final_policy_correctness": 0.9996,
                                             "deposits": 1, "simulated_s": 90.0}]}
    assert RL._per_trial_lines(one)[2] == "| 7 | 0 | 0 | 1.000 | 1 | 2 min |"
    assert RL._reset_flag({}) == "" and RL._reset_flag({"reset": "scene"}) == ""
    assert RL._reset_flag({"reset": "arm"}) == " --reset arm"
    assert RL._resumed({}) == ""
    assert RL._resumed({"resumed_from": 1234567}) == (
        " for the transitions after 1,234,567: the run was resumed there")


def test_meta_and_run_meta(tmp_path, fixed_provenance):
    assert RL._meta("neural", True, 3, 12.345) == {
        "level": "neural", "mode": "quick", "seed": 3, "wall_s": 12.3,
        "utc": "2030-01-02T03:04:05.000Z", "dftseq": dftseq.__version__,
        "git": "0123456789abcdef", "dirty": True, "cpu_count": 3, "python": "3.99"}
    assert RL._meta("bullet", False, 0, 0.0)["mode"] == "full"
    (tmp_path / "manifest.json").write_text(json.dumps({
        "seed": {"root": "17"}, "duration_s": 61.26, "started_utc": "START", "task": "tk",
        "command": ["dftseq", "train", "a b.yaml"], "host": {"cpu_count": 64}}))
    m = RL.run_meta(tmp_path)
    assert m == {"level": "bullet", "mode": "full", "seed": 17, "wall_s": 61.3,
                 "utc": "START", "dftseq": dftseq.__version__, "git": "0123456789abcdef",
                 "dirty": True, "cpu_count": 64, "python": "3.99", "task": "tk",
                 "command": "dftseq train 'a b.yaml'"}
    (tmp_path / "manifest.json").write_text(json.dumps({
        "seed": {"root": 2}, "duration_s": None, "started_utc": "S", "task": "t",
        "command": ["dftseq"]}))
    m = RL.run_meta(tmp_path)
    assert m["wall_s"] == 0.0 and m["cpu_count"] == 3


def test_bullet_figure_artists(tmp_path, captured):
    run = write_run(tmp_path / "run", PC3, X3, [30, -1, 10], [5, 0, 7], [1, 1, 1])
    path = RL._bullet_figure(run, tmp_path / "figs")
    assert path == tmp_path / "figs" / "curves.png"
    fig, out_dir, stem, output = captured[0]
    assert (stem, output) == ("curves", S.Output(("png",), 150))
    assert tuple(fig.get_size_inches()) == pytest.approx((10.0, 3.6))
    ax, kx = fig.get_axes()
    lines = ax.get_lines()
    assert [ln.get_label() for ln in lines] == [f"trial {t} (seed stream {t})" for t in range(3)]
    assert [ln.get_color() for ln in lines] == list(S.CONDITION_PALETTE[:3])
    assert {ln.get_linewidth() for ln in lines} == {1.4}
    assert {ln.get_alpha() for ln in lines} == {0.8}
    assert {ln.get_linestyle() for ln in lines} == {"-"}
    np.testing.assert_array_equal(lines[1].get_ydata(), [0.0, 0.0, 0.5])
    np.testing.assert_array_equal(lines[1].get_xdata(), X3)
    assert ax.get_xlabel() == "behavioural transitions" and ax.get_ylabel() == PC_LABEL
    assert ax.get_ylim() == pytest.approx((-0.02, 1.03))
    assert ax.get_title() == "greedy-policy correctness, 3 trials (one line each)"
    assert ax.title.get_fontsize() == 9
    assert ax.xaxis.get_major_formatter()(1000, 0) == "1,000"
    assert kx.xaxis.get_major_formatter()(1000, 0) == "1,000"
    legend = ax.get_legend()
    assert legend is not None and not legend.get_frame_on()
    assert legend.get_texts()[0].get_fontsize() == 6
    # the Kaplan–Meier panel: 1 − S as steps from 0 to the end, the band behind it
    (step,) = kx.get_lines()
    np.testing.assert_array_equal(step.get_xdata(), [0.0, 100.0, 200.0, 300.0, 300.0])
    np.testing.assert_allclose(step.get_ydata(), [0.0, 1 / 3, 2 / 3, 2 / 3, 2 / 3])
    assert step.get_drawstyle() == "steps-post"
    assert step.get_label() == "Kaplan–Meier" and step.get_linewidth() == 1.6
    assert step.get_color() == "0.1"
    assert kx.get_xlim() == (0.0, 300.0) and kx.get_ylim() == pytest.approx((-0.02, 1.03))
    assert kx.get_xlabel() == "behavioural transitions"
    assert kx.get_ylabel() == "fraction of trials with a\ncorrect greedy policy"
    assert kx.get_title() == "first correct policy (1 of 3 censored at the end)"
    assert kx.title.get_fontsize() == 9
    assert [t.get_text() for t in kx.get_legend().get_texts()] == [
        "95 % band (log-log)", "Kaplan–Meier"]
    assert kx.get_legend().get_texts()[0].get_fontsize() == 7


def test_bullet_figure_of_many_trials_cycles_the_colours_without_legend(tmp_path, captured):
    pc = np.tile([0.0, 1.0], (12, 1))
    run = write_run(tmp_path / "run", pc, [5, 10], [-1] * 12, [0] * 12, [0] * 12)
    RL._bullet_figure(run, tmp_path)
    ax, kx = captured[0][0].get_axes()
    lines = ax.get_lines()
    assert [ln.get_color() for ln in lines] == [*S.CONDITION_PALETTE] * 2 + list(
        S.CONDITION_PALETTE[:2])
    assert [ln.get_linestyle() for ln in lines] == ["-"] * 5 + ["--"] * 5 + [":"] * 2
    assert {ln.get_linewidth() for ln in lines} == {1.0}
    assert all(ln.get_label().startswith("_") for ln in lines)
    assert ax.get_legend() is None
    assert ax.get_title() == "greedy-policy correctness, 12 trials (one line each)"
    assert kx.get_title() == "first correct policy (0 of 12 censored at the end)"


def test_km_panel_without_events():
    from dftseq.analysis.style import new_figure

    km = kaplan_meier(np.array([9.0, 9.0]), np.array([True, True]))
    ax = new_figure(3, 3).add_subplot()
    RL._km_panel(ax, km, 9.0)
    (step,) = ax.get_lines()
    np.testing.assert_array_equal(step.get_xdata(), [0.0, 9.0])
    np.testing.assert_array_equal(step.get_ydata(), [0.0, 0.0])
    assert ax.get_title() == "first correct policy (2 of 2 censored at the end)"


def test_write_bullet_report_uses_the_runs_commit(tmp_path, captured):
    run = write_run(tmp_path / "run", PC3, X3, [30, -1, 10], [5, 0, 7], [0, 0, 0],
                    manifest={"git": {"commit": "aaaabbbbccccdddd", "dirty": False}})
    out = tmp_path / "report"
    out.mkdir()
    meta = {**BULLET_META, "level": "bullet", "git": "now", "dirty": True}
    RL.write_bullet_report(run, out, meta, ["run.trials=3"])
    report = (out / "report.md").read_text()
    assert "git aaaabbbbcc, root seed 11" in report
    assert report.endswith("![policy correctness per trial](figures/curves.png)\n")
    assert f"Run: `{run}` = `dftseq train tasks/pick_place_bullet.yaml --set run.trials=3`." \
        in report
    data = json.loads((out / "results.json").read_text())
    assert data["schema"] == "dftseq.reproduce-levels/1"
    assert data["git"] == "aaaabbbbccccdddd" and data["dirty"] is False
    assert data["run"] == str(run) and data["trials"] == 3
    assert data["first_solve_km"]["median_ci95"][1] is None or math.isfinite(
        data["first_solve_km"]["median_ci95"][1])
    assert (out / "results.json").read_text().endswith("}\n")
    # no git in the run's manifest: the one of the time of writing
    run2 = write_run(tmp_path / "run2", PC3, X3, [30, -1, 10], [5, 0, 7], [0, 0, 0])
    RL.write_bullet_report(run2, out, meta, [])
    data = json.loads((out / "results.json").read_text())
    assert data["git"] == "now" and data["dirty"] is True


def test_out_dir_and_clean(tmp_path):
    given = tmp_path / "given"
    assert RL._out_dir(given, tmp_path / "runs", "neural", True) == given and given.is_dir()
    made = RL._out_dir(None, tmp_path / "runs", "bullet", False)
    assert made.parent == tmp_path / "runs" and made.is_dir()
    assert "_reproduce-bullet_full_" in made.name
    assert "_reproduce-neural_quick_" in RL._out_dir(None, tmp_path / "runs", "neural",
                                                      True).name
    (given / "other.txt").write_text("x")
    with pytest.raises(UserError):
        RL._out_dir(given, tmp_path, "neural", True)
    assert RL._clean({"a": [1.0, math.inf, (math.nan, 2)]}) == {"a": [1.0, None, [None, 2]]}


# ----------------------------------------------------------------------------- orchestration
def test_reproduce_neural_with_fake_runs(tmp_path, monkeypatch, fixed_provenance):
    conds = RL.neural_conditions(True, trials=2)
    calls = []

    def fake(level):
        def run(cond, seed):
            calls.append((level, cond.name, seed))
            pc = [[0.0, 1.0], [1.0, 1.0]] if level == "neural" else [[0.0, 0.0], [0.0, 1.0]]
            o = outcome(cond.name, pc, [cond.checkpoint_every, cond.transitions],
                        time_steps=[[0, 10], [0, 30]], wall=2.0 if level == "neural" else 0.5)
            return RE.Outcome(cond, o.results, {}, o.wall_s)
        return run

    monkeypatch.setattr(RL, "run_neural", fake("neural"))
    monkeypatch.setattr(RE, "run_condition", fake("transition"))
    monkeypatch.setattr(RL, "_curves_figure", lambda neural, engine, fig_dir: None)
    logs = []
    path = RL.reproduce_neural(tmp_path / "out", True, tmp_path / "runs", 9, 2, logs.append)
    assert path == tmp_path / "out"
    assert calls == [(lv, c.name, 9) for c in conds for lv in ("neural", "transition")]
    assert logs[0] == ("[1/9] fig3_sh_0.999_random: 2 trials x 600 transitions, neural 2.0 s, "
                       "transition level 0.50 s")
    assert logs[-1] == ("[9/9] hf_sarsa: 2 trials x 1,000 transitions, neural 2.0 s, "
                        "transition level 0.50 s")
    data = json.loads((path / "results.json").read_text())
    assert data["schema"] == "dftseq.reproduce-levels/1"
    assert (data["level"], data["mode"], data["seed"]) == ("neural", "quick", 9)
    assert (data["conditions_done"], data["conditions_planned"]) == (9, 9)
    assert data["git"] == "0123456789abcdef" and data["dirty"] is True
    assert len(data["comparisons"]) == 9
    assert data["comparisons"][0]["condition"] == "fig3_sh_0.999_random"
    c = data["conditions"]["hf_sarsa"]
    assert c == {"command": conds[-1].command(9) + " --set agent=neural", "trials": 2,
                 "transitions": 1000, "neural_wall_s": 2.0, "neural_time_steps_mean": 20.0}
    report = (path / "report.md").read_text()
    assert "Partial report" not in report
    assert report.count("| `hf_sarsa` | 2.0 | 20 |") == 1


def test_reproduce_neural_writes_a_partial_report_after_each_condition(tmp_path, monkeypatch,
                                                                      fixed_provenance):
    seen = []

    def run(cond, seed):
        o = outcome(cond.name, [[1.0, 1.0]], [1, cond.transitions])
        return RE.Outcome(cond, o.results, {}, 0.0)

    def write(path, neural, engine, quick, seed, wall, planned, start):
        seen.append((len(neural), planned, start["git"]))

    monkeypatch.setattr(RL, "run_neural", run)
    monkeypatch.setattr(RE, "run_condition", run)
    monkeypatch.setattr(RL, "_write_neural", write)
    RL.reproduce_neural(tmp_path / "o", False, tmp_path, 0, 1, None)
    assert seen == [(i, 9, "0123456789abcdef") for i in range(1, 10)]


class _Outcome:
    def __init__(self, status, path, error=None):
        self.status, self.path, self.error = status, path, error


@contextmanager
def _factory(workers, scheduler):
    yield ("factory", workers, scheduler)


def _patch_bullet(monkeypatch, status, path, record):
    import dftseq.run as run_pkg
    from dftseq.run import parallel

    def train(loaded, runs_dir, name, runner_factory, handle_signals):
        record.append(("train", loaded.spec.run.trials, loaded.spec.run.seed,
                       loaded.spec.run.transitions, name, runner_factory, handle_signals))
        return _Outcome(status, path, "boom")

    def resume(path_, runner_factory, handle_signals):
        record.append(("resume", path_, runner_factory, handle_signals))
        return _Outcome(status, path)

    monkeypatch.setattr(run_pkg, "train", train)
    monkeypatch.setattr(run_pkg, "resume", resume)
    monkeypatch.setattr(parallel, "block_runners", _factory)
    monkeypatch.setattr(RL, "write_bullet_report",
                        lambda run_dir, out, meta, sets: record.append(
                            ("report", run_dir, out, meta["seed"], meta.get("resumed_from"),
                             sets)))


def test_reproduce_bullet_quick_run(tmp_path, monkeypatch, fixed_provenance):
    rec = []
    _patch_bullet(monkeypatch, "completed", tmp_path / "run", rec)
    logs = []
    out = RL.reproduce_bullet(tmp_path / "out", True, tmp_path / "runs", 4, None, 2, None,
                              logs.append, reset="robot")
    assert out == tmp_path / "out"
    assert rec[0] == ("train", 2, 4, 6, "reproduce-bullet-run", ("factory", 2, None), False)
    assert rec[1] == ("report", tmp_path / "run", out, 4, None,
                      ["run.trials=2", "run.seed=4", "bullet.reset=robot", "run.transitions=6",
                       "run.checkpoint_every=3"])
    assert logs == [f"physics: 2 trials in 0 s: {out / 'report.md'}"]


def test_reproduce_bullet_full_run_and_its_failures(tmp_path, monkeypatch, fixed_provenance):
    rec = []
    _patch_bullet(monkeypatch, "completed", tmp_path / "run", rec)
    RL.reproduce_bullet(tmp_path / "o1", False, tmp_path, 1, None, None, "sched", None)
    assert rec[0][1:3] == (8, 1) and rec[0][5] == ("factory", None, "sched")
    assert rec[1][5] == ["run.trials=8", "run.seed=1"]
    RL.reproduce_bullet(tmp_path / "o2", False, tmp_path, 1, 3, None, None, None)
    assert rec[3][5] == ["run.trials=3", "run.seed=1"]
    rec.clear()
    _patch_bullet(monkeypatch, "interrupted", tmp_path / "run", rec)
    with pytest.raises(RunInterrupted) as err:
        RL.reproduce_bullet(tmp_path / "o3", True, tmp_path, 1, None, None, None, None)
    assert str(err.value) == "interrupted"
    assert err.value.hint == (f"continue with `dftseq reproduce --level bullet --quick --resume "
                              f"{tmp_path / 'run'} --out {tmp_path / 'o3'}`")
    with pytest.raises(RunInterrupted) as err:
        RL.reproduce_bullet(tmp_path / "o4", False, tmp_path, 1, None, None, None, None)
    assert err.value.hint == (f"continue with `dftseq reproduce --level bullet --resume "
                              f"{tmp_path / 'run'} --out {tmp_path / 'o4'}`")
    _patch_bullet(monkeypatch, "failed", tmp_path / "run", rec)
    with pytest.raises(RuntimeError, match=r"^the physics run ended failed: boom$"):
        RL.reproduce_bullet(tmp_path / "o5", False, tmp_path, 1, None, None, None, None)
    assert not any(r[0] == "report" for r in rec)


def test_reproduce_bullet_resume_takes_the_runs_settings(tmp_path, monkeypatch,
                                                         fixed_provenance):
    rec = []
    run = tmp_path / "run"
    run.mkdir()
    (run / "manifest.json").write_text(json.dumps({
        "n_trials": 5, "overrides": ["run.trials=5", "run.seed=21"], "seed": {"root": 21},
        "resumes": [{"from_transition": 10}, {"from_transition": 40}]}))
    _patch_bullet(monkeypatch, "completed", run, rec)
    logs = []
    RL.reproduce_bullet(tmp_path / "o", False, tmp_path, 0, None, None, None, logs.append,
                        resume=tmp_path / "old")
    assert rec[0] == ("resume", tmp_path / "old", ("factory", None, None), False)
    assert rec[1] == ("report", run, tmp_path / "o", 21, 40, ["run.trials=5", "run.seed=21"])
    assert logs[0].startswith("physics: 5 trials in ")
