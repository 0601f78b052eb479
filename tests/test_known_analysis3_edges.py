"""Edge cases of ``dftseq.analysis``'s reports and figures that the other known-answer
files leave open: boundaries of the criteria (exactly half found, a first solve at 0),
wall times that must be elapsed times, JSON layout, and the remaining artist details
(dash patterns, cap styles, marker faces, interpolation, legend placement)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from matplotlib.colors import to_hex
from test_known_analysis3_plots import capture

from dftseq.analysis import figures as F
from dftseq.analysis import report as R
from dftseq.analysis import report_claims as RC
from dftseq.analysis import report_experiments as RE
from dftseq.analysis import report_figures as RF
from dftseq.analysis import report_levels as RL
from dftseq.analysis import style as S
from dftseq.analysis import sweep_plots as SP
from dftseq.analysis import timeline as TL
from dftseq.learn.engine import Results


def hx(c) -> str:
    return to_hex(c).upper()


def outcome(name, pc, x, margins=None, total=None, names=None, wall=1.0) -> RE.Outcome:
    pc = np.asarray(pc, dtype=np.float64)
    t, c = pc.shape
    m = np.zeros((t, c, 1)) if margins is None else np.asarray(margins, dtype=np.float64)
    d = np.full(t, -1)
    res = Results(trial_ids=np.arange(t), transitions=np.asarray(x), policy_correctness=pc,
                  margins=m, cumulative_reward=np.zeros((t, c)), epsilon=np.zeros((t, c)),
                  episodes=np.zeros((t, c)), time_steps=np.zeros((t, c)),
                  values=np.zeros((t, c, 3, 3)), discovery_transition=d,
                  discovery_time_step=d)
    cond = RE.Condition(name, "pick_place.yaml", (), t, int(x[-1]) if total is None else total,
                        int(x[0]))
    return RE.Outcome(cond, res, names or {}, wall)


@pytest.fixture
def fixed_provenance(monkeypatch):
    from dftseq.record import manifest, provenance

    monkeypatch.setattr(provenance, "git_info", lambda root=None: ({"commit": "c"}, None))
    monkeypatch.setattr(provenance, "host_info", lambda: {"cpu_count": 1, "python": "3"})
    monkeypatch.setattr(manifest, "utc_now", lambda: "T")


# ----------------------------------------------------------------------------- claims
def test_median_of_counts_a_first_solve_at_zero():
    assert RC.median_of(np.array([0, 0, 5, -1])) == "0"
    assert RC._iqr(np.array([0, 0, 0, 0])) == "0–0"


def test_pp_notrace_exactly_half_found_is_found():
    x = [5000, 10000, 20000]
    out = {}
    for kind in ("tlearn", "sarsa"):
        nt = np.array([[1, 0, 1], [1, 0, 1], [0, 0, 0], [0, 0, 0]], dtype=float)
        out[f"pp_{kind}_notrace"] = outcome(f"pp_{kind}_notrace", nt, x, total=20_000)
        out[f"pp_{kind}_trace"] = outcome(f"pp_{kind}_trace", np.ones((4, 3)), x,
                                          margins=np.ones((4, 3, 1)), total=20_000)
    c = RC.pp_notrace(out)
    assert c.verdict == "held"
    assert "judged: the sequence is found without trace" in c.measured
    assert "policy corrupted (fully correct → not) 0.50 vs 0.00 times per trial" in c.measured


# ----------------------------------------------------------------------------- elapsed times
def test_run_condition_wall_time_is_elapsed(monkeypatch):
    import dftseq.learn.engine as engine

    def fake(world, params, seed, trials, transitions, every):
        pc = np.ones((trials, 1))
        return Results(np.arange(trials), np.array([transitions]), pc, np.zeros((trials, 1, 1)),
                       pc, pc, pc, pc, np.zeros((trials, 1, 1, 1)), np.full(trials, -1),
                       np.full(trials, -1))

    monkeypatch.setattr(engine, "run_trials", fake)
    o = RE.run_condition(RE.Condition("x", "four_behaviors.yaml", (), 1, 10, 10), 0)
    assert 0.0 <= o.wall_s < 60.0


def test_run_neural_wall_time_is_elapsed(monkeypatch):
    import dftseq.build as build
    from dftseq.learn.metrics import Checkpoint, TrialSummary

    class Runner:
        transitions_done = 0

        def advance(self, n):
            self.transitions_done += n

        def snapshot(self):
            z = np.zeros(1)
            return Checkpoint(self.transitions_done, z, np.zeros((1, 1)), z, z, z, z,
                              np.zeros((1, 1, 1)))

        def summary(self):
            return TrialSummary(np.zeros(1), np.zeros(1))

    monkeypatch.setattr(build, "make_runner", lambda spec, ids: Runner())
    o = RL.run_neural(RE.Condition("x", "four_behaviors.yaml", (), 1, 4, 4), 0)
    assert 0.0 <= o.wall_s < 60.0
    assert o.results.transitions.tolist() == [4]


def test_reproduce_and_neural_results_record_elapsed_wall_and_json_layout(
        tmp_path, monkeypatch, fixed_provenance):
    def run(cond, seed):
        o = outcome(cond.name, [[1.0, 1.0]], [1, cond.transitions])
        return RE.Outcome(cond, o.results, {}, 0.0)

    monkeypatch.setattr(RL, "run_neural", run)
    monkeypatch.setattr(RE, "run_condition", run)
    monkeypatch.setattr(RL, "_curves_figure", lambda n, e, d: None)
    path = RL.reproduce_neural(tmp_path / "n", True, tmp_path, 0, 1, None)
    text = (path / "results.json").read_text()
    assert text.endswith("}\n") and 0.0 <= json.loads(text)["wall_s"] < 60.0
    # reproduce: the same checks with every step faked
    out = {n: outcome(n, [[1.0, 1.0]], [1, 2]) for n in
           [f"fig3_{s}_{d}_{t}" for t in ("random", "first") for s in ("sh", "nosh")
            for d in (0.999, 0.996)]}
    monkeypatch.setattr(RE, "tasks_dir", lambda: tmp_path)
    monkeypatch.setattr(R, "run_all", lambda c, s, log: out)
    monkeypatch.setattr(R, "run_events", lambda c, s: RE.EventShares(c, None, None))
    monkeypatch.setattr(R, "all_claims", lambda o, e: [])
    f = tmp_path / "r" / "figures"
    monkeypatch.setattr(R, "_figures", lambda o, d, output: {
        "fig3": {"random": f / "a.png", "first": f / "b.png"}, "pick_place": f / "c.png",
        "discovery": f / "d.png", "high_failure": f / "e.png", "fig4": f / "g.png"})
    monkeypatch.setattr(R, "robust_section", lambda o, d, b: [])
    path = R.reproduce(tmp_path / "r")
    text = (path / "results.json").read_text()
    assert text.startswith('{\n  "schema": "dftseq.reproduce/1",\n  "mode": "full",')
    data = json.loads(text)
    assert 0.0 <= data["wall_s"] < 60.0 and data["seed"] == 0
    assert "on T: dftseq" in (path / "report.md").read_text()


def test_bullet_results_json_layout(tmp_path, monkeypatch):
    import h5py
    import yaml

    capture(monkeypatch, S)
    run = tmp_path / "run"
    run.mkdir()
    with h5py.File(run / "data.h5", "w") as fh:
        fh["curves/policy_correctness"] = np.array([[0.0, 1.0]])
        fh["checkpoints/transition"] = np.array([3, 6])
        fh["trials/discovery_transition"] = np.array([2])
        fh["curves/episodes"] = np.array([[0, 1]])
        fh["curves/time_steps"] = np.array([[0, 60]])
    (run / "spec.resolved.yaml").write_text(yaml.safe_dump({"bullet": {"substeps": 1,
                                                                       "physics_hz": 60}}))
    (run / "manifest.json").write_text("{}")
    out = tmp_path / "o"
    out.mkdir()
    meta = {"dftseq": "1", "git": "g", "dirty": False, "seed": 0, "wall_s": 1.0,
            "cpu_count": 1, "mode": "full", "utc": "T"}
    RL.write_bullet_report(run, out, meta, [])
    text = (out / "results.json").read_text()
    assert text.startswith('{\n  "schema": "dftseq.reproduce-levels/1",\n  "dftseq": "1",')
    data = json.loads(text)
    assert data["per_trial"][0]["simulated_s"] == 1.0
    assert "| 0 | 2 | 6 | 1.000 | 1 | 0 min |" in (out / "report.md").read_text()


# ----------------------------------------------------------------------------- level figures
def test_bullet_figure_panel_widths_and_km_legend_place(tmp_path, monkeypatch):
    import h5py
    import yaml

    saved = capture(monkeypatch, S)
    run = tmp_path / "run"
    run.mkdir()
    with h5py.File(run / "data.h5", "w") as fh:
        fh["curves/policy_correctness"] = np.array([[0.0, 1.0]])
        fh["checkpoints/transition"] = np.array([3, 6])
    (run / "spec.resolved.yaml").write_text(yaml.safe_dump({"bullet": {}}))
    RL._bullet_figure(run, tmp_path)
    ax, kx = saved[0][0].get_axes()
    ratio = ax.get_subplotspec().get_gridspec().get_width_ratios()
    assert list(ratio) == [1.5, 1]
    assert kx.get_legend()._loc == 2  # upper left
    assert not kx.get_legend().get_frame_on()


# ----------------------------------------------------------------------------- report figures
def test_fig4_has_the_value_graph_legend(tmp_path, monkeypatch):
    saved = capture(monkeypatch, RF)
    names = {"states": ["a", "b", "f"], "sequence": ["a", "b"]}
    out = {n: outcome(n, [[0.0, 1.0, 1.0]], [100, 20_000, 150_000], names=names)
           for n in ("pp_tlearn_trace", "pp_sarsa_trace", "pp_noshaping_sarsa_trace_random",
                     "hf_sarsa", "hf_tlearn")}
    RF.fig4(out, tmp_path, S.Output(("svg",)))
    fig, _, _, output = saved[0]
    assert output == S.Output(("svg",))
    (legend,) = fig.legends
    assert legend.get_texts()[0].get_text() == "transition of the rewarding sequence"
    assert legend._ncols == 3 and len(fig.get_axes()) == 6


# ----------------------------------------------------------------------------- figures
def test_curves_figure_bands_and_dash_pattern():
    x = np.array([0, 1])
    a = np.array([[0.0, 1.0], [0.5, 1.0]])
    fig = F.curves_figure([F.CurveSet("A", x, a), F.CurveSet("B", x, a.copy())], "t",
                          faint=False)
    ax = fig.get_axes()[0]
    band = ax.collections[0]
    assert list(band.get_linewidth()) == [0.0]
    assert hx(band.get_facecolor()[0]) == "#0072B2"
    a_line, b_line = ax.get_lines()
    assert a_line._unscaled_dash_pattern == (0, None)
    assert b_line._unscaled_dash_pattern == (0, (3, 3))


def test_value_graph_artist_details():
    from matplotlib.figure import Figure

    ax = Figure().add_subplot()
    F.draw_value_graph(ax, np.array([[0.0, 1.0], [0.0, 0.0]]), ["a", "f"], ["a"], "t")
    (edge,) = ax.get_lines()
    assert edge.get_solid_capstyle() == "round"
    (nodes,) = ax.collections
    assert hx(nodes.get_facecolor()[0]) == "#FFFFFF"
    assert hx(nodes.get_edgecolor()[0]) == hx("0.2")
    assert nodes.get_zorder() == 2
    assert {t.get_zorder() for t in ax.texts} == {3}
    assert {(t.get_ha(), t.get_va()) for t in ax.texts} == {("center", "center")}
    fig = F.value_graph_figure([(np.zeros((2, 2)), "p")], ["a", "f"], ["a"], "T")
    legend = fig.legends[0]
    assert legend.get_texts()[0].get_fontsize() == 7 and not legend.get_frame_on()
    assert legend.get_title().get_fontsize() == 7


def test_heatmap_aspect_and_cell_alignment():
    fig = F.value_heatmap_figure(np.ones((1, 2)), ["a"], ["b", "c"], "t", "Q")
    ax = fig.get_axes()[0]
    assert ax.get_aspect() == "auto"
    assert {(t.get_ha(), t.get_va()) for t in ax.texts} == {("center", "center")}
    assert [t.get_position() for t in ax.texts] == [(0, 0), (1, 0)]


def test_space_time_image_settings():
    fig = TL.space_time_figure(np.zeros((2, 3)), np.array([0.0, 1.0]), "t")
    (im,) = fig.get_axes()[0].get_images()
    assert im.get_interpolation() == "nearest" and im.origin == "lower"
    assert im.get_cmap().name == "viridis" and fig.get_axes()[0].get_aspect() == "auto"
    fig = TL.field_snapshot_figure(np.zeros((2, 3)), "t")
    (im,) = fig.get_axes()[0].get_images()
    assert im.origin == "lower" and fig.get_axes()[0].get_aspect() == "auto"
    assert fig.get_axes()[0].get_xlabel() == "position"
    assert fig.get_axes()[0].get_ylabel() == "feature"


def test_bars_have_no_edge():
    tl = {"trial": np.array([0]), "behaviour": np.array([0]), "outcome": np.array([1]),
          "start": np.array([0]), "end": np.array([3]), "transition": np.array([1])}
    ax = S.new_figure(2, 2).add_subplot()
    TL._bars(ax, tl, np.array([0]), ["a"], ["success", "timer"], 0)
    (bar,) = ax.collections
    assert len(bar.get_edgecolor()) == 0 or bar.get_edgecolor()[0][3] == 0.0
    assert hx(bar.get_facecolor()[0]) == "#D55E00"


# ----------------------------------------------------------------------------- sweeps
def _cell(values, m):
    return {"status": "completed", "values": values,
            "summary": {"final_policy_correctness_mean": m}}


def test_sweep_categorical_groups_are_shifted_and_sorted():
    grid = {"k": ["a", "b"], "g": ["z", "y"], "h": ["1"]}
    results = [_cell({"k": "a", "g": "z", "h": "1"}, 0.5),
               _cell({"k": "a", "g": "y", "h": "1"}, 0.25)]
    fig = SP.sweep_figure(results, grid, "k", "t")
    ax = fig.get_axes()[0]
    first, second = ax.containers
    assert first.get_label() == "g=y, h=1" and second.get_label() == "g=z, h=1"
    # categorical positions 0, 1: width 1, two groups shifted by ∓0.5 · 0.015
    np.testing.assert_allclose(np.asarray(first.lines[0].get_xdata(), float), [-0.0075])
    np.testing.assert_allclose(np.asarray(second.lines[0].get_xdata(), float), [0.0075])
    assert hx(first.lines[0].get_color()) == "#0072B2"
    legend = fig.legends[0]
    assert legend.get_texts()[0].get_fontsize() == 7 and not legend.get_frame_on()
    assert [t.get_text() for t in legend.get_texts()] == ["g=y, h=1", "g=z, h=1"]
