"""More known answers for ``dftseq.analysis``'s report modules: the neural level's run loop
with a fake runner, the bootstrap settings the level report states, boundaries of the
figures (legend at eight trials, colours past the palette, a bar of an unknown outcome)
and the provenance written when git changes during a run."""

from __future__ import annotations

import json
from contextlib import contextmanager

import numpy as np
import pytest
from matplotlib.colors import to_hex
from matplotlib.ticker import NullLocator
from scipy import stats as sst
from test_known_analysis3_plots import capture

from dftseq.analysis import figures as F
from dftseq.analysis import report_claims as RC
from dftseq.analysis import report_experiments as RE
from dftseq.analysis import report_figures as RF
from dftseq.analysis import report_levels as RL
from dftseq.analysis import style as S
from dftseq.analysis import sweep_plots as SP
from dftseq.analysis import timeline as TL
from dftseq.analysis.stats import SEED
from dftseq.errors import UserError
from dftseq.learn.engine import Results
from dftseq.learn.metrics import Checkpoint, TrialSummary


def hx(c) -> str:
    return to_hex(c).upper()


def outcome(name, pc, x, discovery=None, margins=None, overrides=(), label="", total=None,
            wall=1.0, time_steps=None) -> RE.Outcome:
    pc = np.asarray(pc, dtype=np.float64)
    t, c = pc.shape
    d = np.full(t, -1) if discovery is None else np.asarray(discovery)
    m = np.zeros((t, c, 1)) if margins is None else np.asarray(margins, dtype=np.float64)
    ts = np.zeros((t, c)) if time_steps is None else np.asarray(time_steps, dtype=np.float64)
    res = Results(trial_ids=np.arange(t), transitions=np.asarray(x), policy_correctness=pc,
                  margins=m, cumulative_reward=np.zeros((t, c)), epsilon=np.zeros((t, c)),
                  episodes=np.zeros((t, c)), time_steps=ts, values=np.zeros((t, c, 2, 2)),
                  discovery_transition=d, discovery_time_step=d)
    cond = RE.Condition(name, "pick_place.yaml", tuple(overrides), t,
                        int(x[-1]) if total is None else total, int(x[0]), label)
    return RE.Outcome(cond, res, {}, wall)


# ----------------------------------------------------------------------------- neural loop
class _NeuralRunner:
    def __init__(self, spec, ids):
        self.ids = np.asarray(ids)
        self.transitions_done = 0
        self.steps: list[int] = []

    def advance(self, n):
        self.steps.append(n)
        self.transitions_done += n

    def snapshot(self):
        t, k = self.transitions_done, self.ids.size
        return Checkpoint(t, np.full(k, t / 100), np.full((k, 2), float(t)), np.full(k, 1.0 * t),
                          np.full(k, 0.5), np.full(k, t // 10), np.full(k, 3 * t),
                          np.full((k, 2, 2), float(t)))

    def summary(self):
        return TrialSummary(np.arange(self.ids.size) * 7, np.arange(self.ids.size) * 70)


def test_run_neural_advances_to_the_run_length_in_checkpoint_steps(monkeypatch):
    import dftseq.build as build

    seen = []

    def make(spec, ids):
        seen.append((spec.agent, spec.run.trials, spec.run.seed, list(ids)))
        seen.append(runner := _NeuralRunner(spec, ids))
        return runner

    monkeypatch.setattr(build, "make_runner", make)
    cond = RE.Condition("pp", "pick_place.yaml", ("learner.kind=sarsa",), 3, 25, 10, "L")
    o = RL.run_neural(cond, 4)
    (agent, trials, seed, ids), runner = seen
    assert (agent, trials, seed, ids) == ("neural", 3, 4, [0, 1, 2])
    assert runner.steps == [10, 10, 5]
    r = o.results
    np.testing.assert_array_equal(r.trial_ids, [0, 1, 2])
    np.testing.assert_array_equal(r.transitions, [10, 20, 25])
    assert r.policy_correctness.shape == (3, 3)
    np.testing.assert_array_equal(r.policy_correctness[0], [0.1, 0.2, 0.25])
    assert r.margins.shape == (3, 3, 2) and r.values.shape == (3, 3, 2, 2)
    np.testing.assert_array_equal(r.cumulative_reward[1], [10.0, 20.0, 25.0])
    np.testing.assert_array_equal(r.epsilon[2], [0.5, 0.5, 0.5])
    np.testing.assert_array_equal(r.episodes[0], [1, 2, 2])
    np.testing.assert_array_equal(r.time_steps[0], [30, 60, 75])
    np.testing.assert_array_equal(r.discovery_transition, [0, 7, 14])
    np.testing.assert_array_equal(r.discovery_time_step, [0, 70, 140])
    assert o.condition is cond and o.wall_s >= 0.0
    assert o.names["sequence"][:2] == ["visual_search", "approach_target"]


def test_median_difference_ci_is_scipys_percentile_bootstrap_of_the_stated_settings():
    rng = np.random.default_rng(5)
    x, y = rng.normal(10, 3, 15), rng.normal(8, 3, 12)

    def stat(a, b, axis=-1):
        return np.median(a, axis=axis) - np.median(b, axis=axis)

    res = sst.bootstrap((x, y), stat, confidence_level=0.9, n_resamples=2000,
                        method="percentile", vectorized=True, rng=np.random.default_rng(SEED))
    d, lo, hi = RL.median_difference_ci(x, y, confidence=0.9)
    assert d == np.median(x) - np.median(y)
    assert (lo, hi) == (res.confidence_interval.low, res.confidence_interval.high)
    assert RL.median_difference_ci(x, y)[1] < lo  # the 95 % interval is wider


# ----------------------------------------------------------------------------- provenance
@pytest.fixture
def changing_git(monkeypatch):
    """git_info answers "first" at the first call and "later" after: what a report records
    is the commit when the run started."""
    from dftseq.record import manifest, provenance

    calls = []

    def git(root=None):
        calls.append(1)
        return ({"commit": "first" if len(calls) == 1 else "later",
                 "dirty": len(calls) == 1}, None)

    monkeypatch.setattr(provenance, "git_info", git)
    monkeypatch.setattr(provenance, "host_info", lambda: {"cpu_count": 1, "python": "3"})
    monkeypatch.setattr(manifest, "utc_now", lambda: "T")
    return calls


def test_neural_report_records_the_commit_at_the_start(tmp_path, monkeypatch, changing_git):
    def run(cond, seed):
        o = outcome(cond.name, [[1.0, 1.0]], [1, cond.transitions], wall=2.3456,
                    time_steps=[[0, 9]])
        return RE.Outcome(cond, o.results, {}, o.wall_s)

    monkeypatch.setattr(RL, "run_neural", run)
    monkeypatch.setattr(RE, "run_condition", run)
    monkeypatch.setattr(RL, "_curves_figure", lambda n, e, d: None)
    path = RL.reproduce_neural(tmp_path / "o", True, tmp_path, 0, 1, None)
    text = (path / "results.json").read_text()
    assert text.startswith('{\n  "schema": "dftseq.reproduce-levels/1",\n  "level": "neural"')
    data = json.loads(text)
    assert data["git"] == "first" and data["dirty"] is True
    assert data["conditions"]["hf_tlearn"]["neural_wall_s"] == 2.35
    assert data["conditions"]["hf_tlearn"]["neural_time_steps_mean"] == 9.0
    report = (path / "report.md").read_text()
    assert "git first (dirty)" in report
    assert report.endswith("plus `--set agent=neural`; see results.json.\n")


def test_reproduce_neural_checks_the_tasks_before_anything(tmp_path, monkeypatch):
    def refuse():
        raise UserError("no tasks")

    monkeypatch.setattr(RE, "tasks_dir", refuse)
    monkeypatch.setattr(RL, "run_neural", lambda c, s: pytest.fail("ran"))
    with pytest.raises(UserError, match="no tasks"):
        RL.reproduce_neural(tmp_path / "o", True, tmp_path / "runs", 0, 1, None)
    assert not (tmp_path / "o").exists() and not (tmp_path / "runs").exists()


class _Out:
    def __init__(self, status, path):
        self.status, self.path, self.error = status, path, None


def test_reproduce_bullet_passes_runs_dir_and_meta(tmp_path, monkeypatch, changing_git):
    import dftseq.run as run_pkg
    from dftseq.run import parallel

    rec = []

    @contextmanager
    def factory(workers, scheduler):
        yield "F"

    monkeypatch.setattr(parallel, "block_runners", factory)
    monkeypatch.setattr(run_pkg, "train", lambda loaded, runs_dir, **kw: rec.append(runs_dir)
                        or _Out("completed", tmp_path / "run"))
    monkeypatch.setattr(RL, "write_bullet_report",
                        lambda run_dir, out, meta, sets: rec.append(meta))
    RL.reproduce_bullet(None, True, tmp_path / "runs", 3, 1, None, None, None)
    assert rec[0] == tmp_path / "runs"
    meta = rec[1]
    assert (meta["level"], meta["mode"], meta["seed"]) == ("bullet", "quick", 3)
    assert meta["git"] == "first"  # _meta once, after the run
    made = [p.name for p in (tmp_path / "runs").iterdir()]
    assert len(made) == 1 and "_reproduce-bullet_quick_" in made[0]


def test_bullet_resume_without_overrides(tmp_path, monkeypatch, changing_git):
    import dftseq.run as run_pkg
    from dftseq.run import parallel

    run = tmp_path / "run"
    run.mkdir()
    (run / "manifest.json").write_text(json.dumps({
        "n_trials": 2, "seed": {"root": 1}, "resumes": [{"from_transition": 3}]}))
    rec = []

    @contextmanager
    def factory(workers, scheduler):
        yield "F"

    monkeypatch.setattr(parallel, "block_runners", factory)
    monkeypatch.setattr(run_pkg, "resume", lambda p, **kw: _Out("completed", run))
    monkeypatch.setattr(RL, "write_bullet_report",
                        lambda run_dir, out, meta, sets: rec.append((meta, sets)))
    RL.reproduce_bullet(tmp_path / "o", False, tmp_path, 0, None, None, None, None,
                        resume=tmp_path / "x")
    meta, sets = rec[0]
    assert sets == [] and meta["seed"] == 1 and meta["resumed_from"] == 3


# ----------------------------------------------------------------------------- bullet figure
def _write(run, n):
    import h5py
    import yaml

    run.mkdir()
    with h5py.File(run / "data.h5", "w") as f:
        f["curves/policy_correctness"] = np.tile([0.0, 1.0], (n, 1))
        f["checkpoints/transition"] = np.array([5, 10])
    (run / "spec.resolved.yaml").write_text(yaml.safe_dump({"bullet": {"substeps": 1,
                                                                       "physics_hz": 1}}))


@pytest.mark.parametrize(("n", "legend"), [(8, True), (9, False)])
def test_bullet_figure_legend_up_to_eight_trials(tmp_path, monkeypatch, n, legend):
    saved = capture(monkeypatch, S)
    _write(tmp_path / "run", n)
    RL._bullet_figure(tmp_path / "run", tmp_path)
    ax, kx = saved[0][0].get_axes()
    assert (ax.get_legend() is not None) is legend
    assert {ln.get_linewidth() for ln in ax.get_lines()} == {1.4 if legend else 1.0}
    band = kx.collections[0]
    assert hx(band.get_facecolor()[0]) == hx("0.8")
    assert band.get_label() == "95 % band (log-log)"


# ----------------------------------------------------------------------------- claims
def test_pp_notrace_not_held_when_the_margin_never_differs():
    out = {}
    for kind in ("tlearn", "sarsa"):
        for t, row in (("notrace", (1, 0, 1)), ("trace", (1, 1, 1))):
            name = f"pp_{kind}_{t}"
            out[name] = outcome(name, np.tile(row, (4, 1)), [5000, 10000, 20000],
                                margins=np.ones((4, 3, 1)), total=20_000)
    c = RC.pp_notrace(out)
    assert c.verdict == "not held"  # found, corrupted more, but the margin never larger
    assert "the trace gives the larger margin in 0 of 4" in c.measured
    assert "significantly larger without" not in c.measured


def test_pp_seventy_times_base_horizon_censors_the_shaping_run():
    long = outcome("pp_noshaping_long_first", [[0.0]] * 2, [1], discovery=[600_000, 600_000],
                   total=1_000_000)
    base = outcome("pp_tlearn_trace", [[1.0]] * 2, [1], discovery=[10_000, -1], total=20_000)
    c = RC.pp_seventy_times({"pp_noshaping_long_first": long, "pp_tlearn_trace": base},
                            "first")
    # shaping: (10,000 + 20,000) / 1 event; no shaping: 1,200,000 / 2
    assert c.numbers["mean_shaping"] == 30_000.0
    assert c.numbers["mean_no_shaping"] == 600_000.0 and c.numbers["ratio"] == 20.0
    assert c.ties == "first" and c.conditions == ["pp_noshaping_long_first", "pp_tlearn_trace"]


# ----------------------------------------------------------------------------- figures
def test_report_curves_wrap_the_condition_palette_and_stay_solid(tmp_path, monkeypatch):
    saved = capture(monkeypatch, RF)
    names = [f"c{i}" for i in range(6)]
    out = {n: outcome(n, [[0.0, float(i) / 10]], [1, 2], overrides=("learner.lambda=0",),
                      label=n) for i, n in enumerate(names)}
    RF._curves(out, names, "t", "stem", tmp_path, None, by_learner=False)
    ax = saved[0][0].get_axes()[0]
    means = [ln for ln in ax.get_lines() if ln.get_linewidth() == 1.8]
    assert [hx(ln.get_color()) for ln in means] == [*S.CONDITION_PALETTE, S.CONDITION_PALETTE[0]]
    assert {ln.get_linestyle() for ln in means} == {"-"}
    assert saved[0][2] == "stem" and fig_note(saved[0][0]) == ""
    RF._curves(out, names[:1], "t", "s2", tmp_path, None, note="N")
    ax = saved[1][0].get_axes()[0]
    (mean,) = [ln for ln in ax.get_lines() if ln.get_linewidth() == 1.8]
    assert mean.get_linestyle() == "--" and hx(mean.get_color()) == "#0072B2"
    assert fig_note(saved[1][0]) == "N"


def fig_note(fig) -> str:
    return fig.legends[0].get_title().get_text()


def test_curves_figure_colours_past_the_palette():
    x = np.array([0, 1])
    sets = [F.CurveSet(f"s{i}", x, np.full((1, 2), i / 10)) for i in range(8)]
    ax = F.curves_figure(sets, "t", faint=False).get_axes()[0]
    means = [ln for ln in ax.get_lines() if ln.get_linewidth() == 1.8]
    assert [hx(ln.get_color()) for ln in means] == [*S.PALETTE, S.PALETTE[0]]


def test_heatmap_and_histogram_details():
    fig = F.value_heatmap_figure(np.ones((2, 2)), ["a", "b"], ["c", "d"], "t", "Q")
    bar = fig.get_axes()[1]
    assert isinstance(bar.yaxis.get_minor_locator(), NullLocator)
    fig = F.discovery_histogram_figure(np.array([5, 6]), 30, "h")
    bars = fig.get_axes()[0].patches
    assert {b.get_linewidth() for b in bars} == {0.5}
    assert fig.legends[0].get_title().get_text() == ("2 of 2 trials\ndiscovered the sequence\n"
                                                     "median 6 transitions")


# ----------------------------------------------------------------------------- timeline
def test_bars_of_an_unknown_outcome_are_grey_and_zero_line_is_thin():
    tl = {"trial": np.array([0]), "behaviour": np.array([1]), "outcome": np.array([0]),
          "start": np.array([4]), "end": np.array([9]), "transition": np.array([1])}
    ax = S.new_figure(3, 3).add_subplot()
    TL._bars(ax, tl, np.array([0]), ["a", "b"], ["mystery"], 2)
    (bar,) = ax.collections
    assert hx(bar.get_facecolor()[0]) == hx("grey")
    v = bar.get_paths()[0].vertices
    assert (v[:, 0].min(), v[:, 0].max()) == (2.0, 7.0)
    assert v[:, 1].min() == pytest.approx(0.62) and v[:, 1].max() == pytest.approx(1.38)
    assert ax.get_ylim() == (1.5, -0.5)
    data = TL.FieldData(np.arange(3.0), np.zeros(3), {"a.cos": np.ones(3)}, {},
                        behaviours=["a"])
    ax = S.new_figure(3, 3).add_subplot()
    TL._traces(ax, data, 0, 0, 2, "cos")
    trace, zero = ax.get_lines()
    assert zero.get_linewidth() == 0.5 and zero.get_color() == "black"
    assert trace.get_linestyle() == "-"


def test_timeline_legends_font_sizes():
    tl = {"trial": np.array([0, 0]), "behaviour": np.array([0, 0]), "outcome": np.array([0, 0]),
          "start": np.array([0, 5]), "end": np.array([5, 9]), "transition": np.array([1, 2])}
    data = TL.FieldData(np.arange(10.0), np.zeros(10), {"a.intention": np.ones(10)}, tl,
                        behaviours=["a"])
    fig = TL.timeline_figure(data, 0, [0])
    outcomes, nodes = fig.legends
    for legend in (outcomes, nodes):
        assert legend.get_title().get_fontsize() == 7
        assert legend.get_texts()[0].get_fontsize() == 7
        assert not legend.get_frame_on()


# ----------------------------------------------------------------------------- sweeps
def test_sweep_label_rotation_boundary_and_bar_style():
    grid = {"k": ["abcde", "b"]}
    fig = SP.sweep_figure([], grid, "k", "t")
    assert fig.get_axes()[0].get_xticklabels()[0].get_rotation() == 0
    grid = {"k": ["abcdef", "b"]}
    fig = SP.sweep_figure([], grid, "k", "t")
    assert fig.get_axes()[0].get_xticklabels()[0].get_rotation() == 30
    cell = {"status": "completed", "values": {"k": "b"},
            "summary": {"final_policy_correctness_mean": 0.5,
                        "final_policy_correctness_ci": [0.25, 0.75]}}
    ax = SP.sweep_figure([cell], {"k": ["a", "b"]}, "k", "t").get_axes()[0]
    (c,) = ax.containers
    data_line, caps, bars = c.lines
    assert data_line.get_linewidth() == 1.3
    assert {cap.get_markersize() for cap in caps} == {6.0}
