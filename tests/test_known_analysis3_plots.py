"""Known answers for ``dftseq plot`` (``dftseq.analysis.plots``), the neural-dynamics
figures (``timeline``, paper Fig. 5, from a hand-written data.h5 ``fields/`` group) and the
sweep figures (``sweep_plots``): which figures are written under which names, their
titles, bars, traces, error bars and legends, on inputs worked out by hand."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import h5py
import numpy as np
import pytest
from matplotlib.colors import to_hex

from dftseq.analysis import plots as P
from dftseq.analysis import sweep_plots as SP
from dftseq.analysis import timeline as TL
from dftseq.errors import UserError

BLUE, VERMILLION, ORANGE = "#0072B2", "#D55E00", "#E69F00"


def hx(c) -> str:
    return to_hex(c).upper()


def capture(monkeypatch, module):
    """``module.save`` replaced: figures kept, no file written."""
    saved: list[tuple] = []

    def fake_save(fig, out_dir, stem, output=None):
        saved.append((fig, Path(out_dir), stem, output))
        return [Path(out_dir) / f"{stem}.png"]

    monkeypatch.setattr(module, "save", fake_save)
    return saved


# ----------------------------------------------------------------------------- plots
def test_value_name_and_heading():
    assert P.value_name("tlearn") == "T(s, s')"
    assert P.value_name("sarsa") == "Q(s, b)" and P.value_name("qlambda") == "Q(s, b)"
    run = SimpleNamespace(task="pick_place_high_failure", learner="sarsa")
    assert P.heading(run) == "Pick and place, high failure, SARSA(λ)"
    assert P.heading(SimpleNamespace(task="my_task", learner="x")) == "My task, x"


def test_value_graph_panels_by_hand():
    final = np.arange(4 * 2 * 2, dtype=np.float64).reshape(4, 2, 2)
    pc = np.array([1.0, 0.5, 1.0, 0.25])
    mixed = P.value_graph_panels(final, np.array([True, False, True, False]), pc)
    assert [t for _, t in mixed] == [
        "converged: mean values of 2 of 4 trials\n(final policy correctness 1.00)",
        "not converged: mean values of 2 of 4 trials\n(final policy correctness 0.38)"]
    np.testing.assert_array_equal(mixed[0][0], (final[0] + final[2]) / 2)
    np.testing.assert_array_equal(mixed[1][0], (final[1] + final[3]) / 2)
    (one,) = P.value_graph_panels(final, np.ones(4, bool), pc)
    assert one[1] == "all 4 trials converged: mean values\n(final policy correctness 0.69)"
    np.testing.assert_array_equal(one[0], final.mean(axis=0))
    (none,) = P.value_graph_panels(final, np.zeros(4, bool), pc)
    assert none[1] == ("all 4 trials did not converge: mean values\n(final policy correctness "
                       "0.69)")
    big = P.value_graph_panels(np.zeros((1234, 1, 1)), np.zeros(1234, bool), np.zeros(1234))
    assert big[0][1].startswith("all 1,234 trials did not converge")


def _fake_run(tmp_path, values=True, fields=()):
    final = np.zeros((2, 3, 3))
    final[:, 2, 0] = 1.0
    return SimpleNamespace(
        path=tmp_path, n_checkpoints=2, task="pick_place", learner="tlearn",
        transitions=np.array([100, 12_000]), n_trials=2,
        policy_correctness=np.array([[0.0, 1.0], [0.5, 0.5]]),
        trials={"discovery_transition": np.array([50, -1]),
                "convergence_transition": np.array([0, -1])},
        manifest={"transitions": 15_000},
        final_values=lambda: final if values else None,
        names={"states": ["a", "b", "failure"], "sequence": ["a", "b"],
               "targets": ["a", "b", "failure"]},
        field_names=list(fields))


def test_plot_run_writes_each_figure(tmp_path, monkeypatch):
    saved = capture(monkeypatch, P)
    run = _fake_run(tmp_path)
    monkeypatch.setattr(P, "read_run", lambda d: run)
    paths = P.plot_run(tmp_path, "OUT")
    figs = tmp_path / "figures"
    assert paths == [figs / f"{s}.png" for s in ("policy_correctness", "discovery_histogram",
                                                 "value_graph", "value_table")]
    assert [(s[1], s[3]) for s in saved] == [(figs, "OUT")] * 4
    pc_ax = saved[0][0].get_axes()[0]
    assert pc_ax.get_title() == ("Pick and place (7 behaviours), T(λ): policy correctness, "
                                 "2 trials")
    mean = [ln for ln in pc_ax.get_lines() if ln.get_linewidth() == 1.8][0]
    assert hx(mean.get_color()) == BLUE and mean.get_label().startswith("T(λ) (mean of 2")
    hist_ax = saved[1][0].get_axes()[0]
    assert hist_ax.get_title() == "Pick and place (7 behaviours), T(λ): transitions to discovery"
    assert hist_ax.get_xlim() == (0.0, 15_000.0)  # the manifest's run length
    assert hx(hist_ax.patches[0].get_facecolor()) == BLUE
    graph = saved[2][0]
    assert graph._suptitle.get_text() == ("Pick and place (7 behaviours), T(λ)\nlearned values "
                                          "after 12,000 transitions")
    assert [ax.get_title() for ax in graph.get_axes()] == [
        "converged: mean values of 1 of 2 trials\n(final policy correctness 1.00)",
        "not converged: mean values of 1 of 2 trials\n(final policy correctness 0.50)"]
    heat_ax = saved[3][0].get_axes()[0]
    assert heat_ax.get_title() == ("Pick and place (7 behaviours), T(λ): T(s, s')\nmean of 2 "
                                   "trials after 12,000 transitions")
    assert saved[3][0].get_axes()[1].get_ylabel() == "T(s, s') (symmetric log scale)"
    assert heat_ax.get_xlabel() == "target (next stable state)"


def test_plot_run_without_values_with_fields_and_default_length(tmp_path, monkeypatch):
    saved = capture(monkeypatch, P)
    run = _fake_run(tmp_path, values=False, fields=["x"])
    run.manifest = {}
    run.learner = "sarsa"
    monkeypatch.setattr(P, "read_run", lambda d: run)
    seen = []
    monkeypatch.setattr(TL, "plot_fields", lambda r, out, output: seen.append((r, out, output))
                        or (out / "f.png",))
    paths = P.plot_run(tmp_path)
    assert [s[2] for s in saved] == ["policy_correctness", "discovery_histogram"]
    assert paths[-1] == tmp_path / "figures" / "f.png" and len(paths) == 3
    assert seen == [(run, tmp_path / "figures", None)]
    assert saved[1][0].get_axes()[0].get_xlim() == (0.0, 12_000.0)
    mean = [ln for ln in saved[0][0].get_axes()[0].get_lines() if ln.get_linewidth() == 1.8][0]
    assert hx(mean.get_color()) == VERMILLION


def test_plot_run_refuses_a_run_without_checkpoints(tmp_path, monkeypatch):
    run = _fake_run(tmp_path)
    run.n_checkpoints = 0
    monkeypatch.setattr(P, "read_run", lambda d: run)
    with pytest.raises(UserError) as err:
        P.plot_run(tmp_path)
    assert str(err.value).startswith(f"{tmp_path}: no checkpoint recorded yet, nothing to plot")


def test_plot_path_dispatch(tmp_path, monkeypatch):
    import dftseq.analysis.sweep_plots as sweep

    calls = []
    monkeypatch.setattr(P, "plot_comparison_dir", lambda p, o: calls.append(("cmp", p, o))
                        or ["c"])
    monkeypatch.setattr(sweep, "plot_sweep", lambda p, o: calls.append(("sweep", p, o))
                        or ("s",))
    monkeypatch.setattr(P, "plot_run", lambda p, o: calls.append(("run", p, o)) or ["r"])
    cmp_dir, sweep_dir, run_dir = tmp_path / "c", tmp_path / "s", tmp_path / "r"
    for d in (cmp_dir, sweep_dir, run_dir):
        d.mkdir()
    (cmp_dir / "compare.json").write_text("{}")
    (sweep_dir / "sweep.yaml").write_text("{}")
    (run_dir / "compare.json").mkdir()  # a directory of that name is not a comparison
    assert P.plot_path(str(cmp_dir), "O") == ["c"]
    assert P.plot_path(sweep_dir) == ["s"]
    assert P.plot_path(run_dir, "O") == ["r"]
    assert P.plot_path(tmp_path / "missing") == ["r"]
    assert calls == [("cmp", cmp_dir, "O"), ("sweep", sweep_dir, None), ("run", run_dir, "O"),
                     ("run", tmp_path / "missing", None)]
    assert P.__all__ == ["COMPARE_FILE", "FIGURES", "SWEEP_FILE", "plot_path", "plot_run"]


# ----------------------------------------------------------------------------- timeline
BEHAVIOURS = ["find_object", "grab", "place"]


def _timeline():
    # trial 0: attempts (behaviour, outcome, start, end, transition); trial 1: two attempts
    rows = [(0, 0, 0, 0, 10, 1), (0, 1, 1, 10, 15, 2), (0, 0, 0, 15, 30, 3),
            (1, 2, 2, 0, 40, 1), (0, 1, 0, 30, 30, 4), (0, 2, 0, 45, 60, 5),
            (1, 0, 0, 40, 50, 2)]
    a = np.array(rows)
    return {"trial": a[:, 0], "behaviour": a[:, 1], "outcome": a[:, 2], "start": a[:, 3],
            "end": a[:, 4], "transition": a[:, 5]}


def _data(**kw) -> TL.FieldData:
    time = np.arange(0, 61, dtype=np.float64)
    trial = np.zeros_like(time)
    nodes = {"find_object.intention": np.sin(time), "grab.intention": np.cos(time),
             "find_object.cos": time / 60}
    return TL.FieldData(time=time, trial=trial, nodes=nodes, timeline=_timeline(),
                        behaviours=BEHAVIOURS, **kw)


def test_strings_and_field_data_defaults():
    assert TL._strings(b"x") == ["x"] and TL._strings(np.array([b"a", "b"])) == ["a", "b"]
    assert TL._strings(3) == ["3"]
    d = TL.FieldData(np.zeros(1), np.zeros(1), {}, {})
    assert d.outcomes == ["success", "timer", "precondition"]
    assert d.fields == {} and d.behaviours == [] and d.states == []
    assert TL.EXPLORATION_ATTEMPTS == 14 and TL.LINESTYLES == ("-", "--", ":")


def test_last_sequence_by_hand():
    tl = _timeline()
    # trial 0 rows 0, 1, 2, 4, 5: behaviours 0 1 0 1 2, outcomes 0 1 0 0 0
    np.testing.assert_array_equal(TL.last_sequence(tl, 0, [0, 1]), [2, 4])
    np.testing.assert_array_equal(TL.last_sequence(tl, 0, [0, 1, 2]), [2, 4, 5])
    np.testing.assert_array_equal(TL.last_sequence(tl, 0, [0]), [2])
    assert TL.last_sequence(tl, 0, [1, 0]) is None  # 1 then 0 only with the 1 failed
    np.testing.assert_array_equal(TL.last_sequence(tl, 0, [2]), [5])
    assert TL.last_sequence(tl, 1, [2]) is None  # its only 2 failed
    np.testing.assert_array_equal(TL.last_sequence(tl, 1, [0]), [6])
    assert TL.last_sequence(tl, 1, [2, 0]) is None
    assert TL.last_sequence(tl, 5, [0]) is None
    assert TL.last_sequence(tl, 1, [0, 0, 0]) is None  # longer than the trial
    one = {k: v[:1] for k, v in tl.items()}
    np.testing.assert_array_equal(TL.last_sequence(one, 0, [0]), [0])


def test_timeline_figure_artists():
    fig = TL.timeline_figure(_data(), 0, [0, 1], n_explore=3)
    assert tuple(fig.get_size_inches()) == pytest.approx((11.0, 6.2))
    axes = np.array(fig.get_axes()).reshape(3, 2)
    bars_l, bars_r = axes[0]
    assert bars_l.get_title() == "exploration: transitions 1–3"
    assert bars_r.get_title() == "learned sequence: transitions 3–4"
    colls = bars_l.collections  # one per attempt
    paths = [c.get_paths()[0].vertices for c in colls]
    assert len(paths) == 3
    # attempt 0: behaviour 0 from 0 to 10 (a bar on row 0, height 0.76)
    assert paths[0][:, 0].min() == 0.0 and paths[0][:, 0].max() == 10.0
    assert paths[0][:, 1].min() == pytest.approx(-0.38) and paths[0][:, 1].max() == \
        pytest.approx(0.38)
    assert paths[1][:, 1].min() == pytest.approx(0.62)
    assert [hx(c.get_facecolor()[0]) for c in colls] == [BLUE, VERMILLION, BLUE]
    right = [c.get_paths()[0].vertices for c in bars_r.collections]
    # window of rows 2 and 4 starts at step 15: attempt 4 (30–30) is drawn 1 step wide
    assert right[0][:, 0].min() == 0.0 and right[0][:, 0].max() == 15.0
    assert right[1][:, 0].min() == 15.0 and right[1][:, 0].max() == 16.0
    assert [t.get_text() for t in bars_l.get_yticklabels()] == ["find object", "grab", "place"]
    assert bars_l.get_ylim() == (2.5, -0.5)
    assert bars_l.get_xlim() == (0.0, 30.0) and bars_r.get_xlim() == (0.0, 15.0)
    assert [t.get_text() for t in bars_r.get_yticklabels()] == ["", "", ""]
    intention_l, cos_l = axes[1, 0], axes[2, 0]
    lines = intention_l.get_lines()
    assert [ln.get_label() for ln in lines[:2]] == ["find object", "grab"]
    assert [hx(ln.get_color()) for ln in lines[:2]] == [BLUE, VERMILLION]
    assert {ln.get_linewidth() for ln in lines[:2]} == {0.9}
    np.testing.assert_array_equal(lines[0].get_xdata(), np.arange(0, 31))
    np.testing.assert_allclose(lines[0].get_ydata(), np.sin(np.arange(0, 31)))
    zero = lines[2]
    assert zero.get_ydata()[0] == 0.0 and zero.get_linestyle() == ":"
    assert intention_l.get_ylabel() == "intention node\nactivation u"
    assert cos_l.get_ylabel() == "CoS node\nactivation u"
    assert [ln.get_label() for ln in cos_l.get_lines()][:1] == ["find object"]
    np.testing.assert_allclose(axes[2, 1].get_lines()[0].get_xdata(), np.arange(0, 16))
    assert cos_l.get_xlabel() == "time step"
    assert axes[2, 1].get_xlabel() == "time steps after step 15"
    outcome_legend, node_legend = fig.legends
    assert outcome_legend.get_title().get_text() == "attempt ended by"
    assert [t.get_text() for t in outcome_legend.get_texts()] == ["success", "timer",
                                                                 "precondition"]
    assert [hx(h.get_facecolor()) for h in outcome_legend.legend_handles] == [
        BLUE, VERMILLION, ORANGE]
    assert node_legend.get_title().get_text() == "node of"
    assert [t.get_text() for t in node_legend.get_texts()] == ["find object", "grab"]
    assert fig._suptitle.get_text() == "elementary behaviours over time, trial 0"


def test_timeline_figure_without_sequence_or_activations():
    data = _data()
    data.trial = np.ones_like(data.time)  # activations only of trial 1
    fig = TL.timeline_figure(data, 0, [2, 2], title="T")
    axes = np.array(fig.get_axes()).reshape(3, 2)
    assert axes[0, 1].get_title() == ("last attempts (sequence not performed): transitions "
                                      "4–5")
    assert axes[0, 0].get_title() == "exploration: transitions 1–5"
    for ax in axes[1:].flat:
        assert [t.get_text() for t in ax.texts] == ["activations not logged here"]
        assert ax.texts[0].get_transform() == ax.transAxes
    assert len(fig.legends) == 1  # no node legend without traces
    assert fig._suptitle.get_text() == "T"
    # no sequence at all: the last n_explore attempts
    fig = TL.timeline_figure(_data(), 0, None, n_explore=2)
    axes = np.array(fig.get_axes()).reshape(3, 2)
    assert axes[0, 0].get_title() == "exploration: transitions 1–2"
    assert axes[0, 1].get_title() == ("last attempts (sequence not performed): transitions "
                                      "4–5")
    with pytest.raises(ValueError, match="^trial 7 has no timeline records$"):
        TL.timeline_figure(_data(), 7)


def test_traces_past_the_palette_change_line_style():
    names = [f"b{i}" for i in range(8)]
    time = np.arange(3.0)
    data = TL.FieldData(time, np.zeros(3), {f"{b}.cos": time for b in names}, {},
                        behaviours=names)
    from dftseq.analysis.style import PALETTE, new_figure

    ax = new_figure(3, 3).add_subplot()
    assert TL._traces(ax, data, 0, 1, 2, "cos")
    lines = ax.get_lines()[:8]
    assert [ln.get_linestyle() for ln in lines] == ["-"] * 7 + ["--"]
    assert hx(lines[7].get_color()) == PALETTE[0]
    np.testing.assert_array_equal(lines[0].get_xdata(), [0.0, 1.0])
    assert not TL._traces(ax, data, 1, 0, 2, "cos")


def test_field_snapshot_and_space_time_figures():
    fig = TL.field_snapshot_figure(np.array([0.0, 1.0, -1.0]), "snap")
    (ax,) = fig.get_axes()
    line, zero = ax.get_lines()
    np.testing.assert_array_equal(line.get_ydata(), [0.0, 1.0, -1.0])
    assert hx(line.get_color()) == BLUE and zero.get_linestyle() == ":"
    assert ax.get_ylabel() == "activation u" and ax.get_xlabel() == "position"
    assert ax.get_title() == "snap"
    assert tuple(fig.get_size_inches()) == pytest.approx((5.5, 3.4))
    fig = TL.field_snapshot_figure(np.zeros((2, 3)), "img", "x", "y")
    ax, bar = fig.get_axes()
    assert ax.get_images()[0].get_cmap().name == "viridis"
    assert ax.get_ylabel() == "y" and ax.get_xlabel() == "x"
    assert bar.get_ylabel() == "activation u"
    frames = np.zeros((4, 2, 5))
    frames[1, 1, 3] = 2.0
    fig = TL.space_time_figure(frames, np.array([10.0, 11.0, 12.0, 13.0]), "st")
    ax, bar = fig.get_axes()
    (im,) = ax.get_images()
    assert im.get_array().shape == (4, 5) and im.get_array()[1, 3] == 2.0
    assert im.get_extent() == [-0.5, 4.5, 10.0, 13.0]
    assert ax.get_xlabel() == "position" and ax.get_ylabel() == "time step"
    assert ax.get_title() == "st" and bar.get_ylabel() == "activation u"
    assert tuple(fig.get_size_inches()) == pytest.approx((6.4, 3.6))


def _write_fields(path: Path, timeline: bool = True, trial_name: str = "sample_trial"):
    with h5py.File(path, "w") as f:
        g = f.create_group("fields")
        g["time"] = np.arange(0, 61, dtype=np.float64)
        g[trial_name] = np.zeros(61)
        g["nodes/find_object.intention"] = np.zeros(61)
        if timeline:
            for k, v in _timeline().items():
                g[f"timeline/{'attempt_trial' if k == 'trial' else k}"] = v
        frames = np.zeros((3, 4))
        frames[1, 2] = 5.0
        g["fields/arm.field"] = frames
        g["fields/empty"] = np.zeros((0, 4))
        g.attrs["behaviours"] = np.array([b.encode() for b in BEHAVIOURS])
        g.attrs["states"] = np.array([b"s1", b"s2"])


def test_read_fields(tmp_path):
    with h5py.File(tmp_path / "none.h5", "w") as f:
        f.create_group("fields")
    assert TL.read_fields(tmp_path / "none.h5") is None
    with h5py.File(tmp_path / "data.h5", "w") as f:
        f["x"] = 1
    assert TL.read_fields(tmp_path) is None
    _write_fields(tmp_path / "data.h5")
    d = TL.read_fields(tmp_path)
    assert d.behaviours == BEHAVIOURS and d.states == ["s1", "s2"]
    assert d.outcomes == ["success", "timer", "precondition"]
    assert sorted(d.timeline) == ["behaviour", "end", "outcome", "start", "transition", "trial"]
    np.testing.assert_array_equal(d.timeline["trial"], _timeline()["trial"])
    assert list(d.nodes) == ["find_object.intention"]
    assert sorted(d.fields) == ["arm.field", "empty"]
    assert d.fields["arm.field"][1, 2] == 5.0 and d.fields["empty"].shape == (0, 4)
    assert d.time.shape == (61,) and d.trial.shape == (61,)
    _write_fields(tmp_path / "old.h5", timeline=False, trial_name="trial")
    d = TL.read_fields(tmp_path / "old.h5")
    assert d.timeline == {} and d.trial.shape == (61,)


def _fake_timeline_figure(monkeypatch):
    """``timeline_figure`` replaced (drawn and checked in the tests above)."""
    drawn = []

    def fake(data, trial, sequence=None, n_explore=14, title=""):
        assert n_explore == 14
        drawn.append((trial, sequence, title))
        return f"FIG{trial}"

    monkeypatch.setattr(TL, "timeline_figure", fake)
    return drawn


def test_plot_fields_names_and_titles(tmp_path, monkeypatch):
    saved = capture(monkeypatch, TL)
    with h5py.File(tmp_path / "data.h5", "w") as f:
        g = f.create_group("fields")
        g["time"] = np.arange(0, 61, dtype=np.float64)
        g["trial"] = np.zeros(61)
        for k, v in _timeline().items():
            g[f"timeline/{k}"] = v
        frames = np.zeros((3, 4))
        frames[1, 2] = 5.0
        g["fields/arm.field"] = frames
        g["fields/empty"] = np.zeros((0, 4))
        g.attrs["behaviours"] = np.array([b.encode() for b in BEHAVIOURS])
    drawn = _fake_timeline_figure(monkeypatch)
    run = SimpleNamespace(path=str(tmp_path), names={"sequence": ["grab", "nope"]},
                          task="pick_place_neural")
    paths = TL.plot_fields(run, tmp_path / "out", "O")
    stems = [s[2] for s in saved]
    assert stems == ["timeline_trial0", "timeline_trial1", "field_arm_field_snapshot",
                     "field_arm_field_spacetime"]
    assert paths == [tmp_path / "out" / f"{s}.png" for s in stems]
    assert {s[3] for s in saved} == {"O"}
    # the sequence is the known names only: [grab] = behaviour 1
    assert drawn == [(0, [1], "Pick and place, neural agent: elementary behaviours, trial 0"),
                     (1, [1], "Pick and place, neural agent: elementary behaviours, trial 1")]
    assert [type(t) for t, _, _ in drawn] == [int, int]
    assert saved[0][0] == "FIG0" and saved[1][0] == "FIG1"
    snap = saved[2][0].get_axes()[0]
    assert snap.get_title() == "arm.field at its strongest peak"
    np.testing.assert_array_equal(snap.get_lines()[0].get_ydata(), [0.0, 0.0, 5.0, 0.0])
    st = saved[3][0].get_axes()[0]
    assert st.get_title() == "arm.field over time"
    assert st.get_images()[0].get_extent() == [-0.5, 3.5, 0.0, 2.0]


def test_plot_fields_without_timeline_or_names(tmp_path, monkeypatch):
    saved = capture(monkeypatch, TL)
    with h5py.File(tmp_path / "data.h5", "w") as f:
        f["fields/time"] = np.zeros(2)
        f["fields/trial"] = np.zeros(2)
    assert TL.plot_fields(SimpleNamespace(path=tmp_path), tmp_path) == []
    with h5py.File(tmp_path / "data.h5", "w") as f:
        f["x"] = 0
    assert TL.plot_fields(SimpleNamespace(path=tmp_path), tmp_path) == []
    _write_fields(tmp_path / "data.h5", trial_name="trial")
    drawn = _fake_timeline_figure(monkeypatch)
    paths = TL.plot_fields(SimpleNamespace(path=tmp_path, names=None), tmp_path / "o")
    assert [p.name for p in paths][:2] == ["timeline_trial0.png", "timeline_trial1.png"]
    assert drawn[0] == (0, None, ": elementary behaviours, trial 0")
    assert saved[0][3] is None


# ----------------------------------------------------------------------------- sweeps
def test_number_and_positions():
    assert SP._number("1e3") == 1000.0 and SP._number("x") is None
    x, numeric = SP._positions(["0.1", "1", "10"])
    assert numeric and x.tolist() == [0.1, 1.0, 10.0]
    x, numeric = SP._positions(["a", "1"])
    assert not numeric and x.tolist() == [0.0, 1.0]
    assert SP._positions(["nan", "1"])[1] is False
    assert SP._positions(["1", "INF"])[1] is False
    x, numeric = SP._positions([])
    assert not numeric and x.size == 0
    assert SP.MARKERS == ("o", "s", "^", "D", "v", "P", "X")
    assert [p[2] for p in SP.PANELS] == ["final policy correctness", "convergence rate",
                                         "discovery rate"]
    assert [p[:2] for p in SP.PANELS] == [
        ("final_policy_correctness_mean", "final_policy_correctness_ci"),
        ("convergence_rate", "convergence_rate_ci"), ("discovery_rate", "discovery_rate_ci")]


def xs(container) -> np.ndarray:
    return np.asarray(container.lines[0].get_xdata(), dtype=np.float64)


def ys(container) -> np.ndarray:
    return np.asarray(container.lines[0].get_ydata(), dtype=np.float64)


def _cell(values, fpc, ci=None, status="completed", conv=0.5):
    s = {"final_policy_correctness_mean": fpc, "final_policy_correctness_ci": ci,
         "convergence_rate": conv, "convergence_rate_ci": [0.25, 0.75],
         "discovery_rate": None}
    return {"status": status, "values": values, "summary": s}


def test_lines_group_completed_cells():
    results = [_cell({"a": 1, "b": "x"}, 0.5), _cell({"a": 2, "b": "x"}, 0.6),
               _cell({"a": 1, "b": "y"}, 0.7), _cell({"a": 3, "b": "y"}, 0.1, status="failed"),
               {"status": "completed", "values": {"a": 9, "b": "y"}, "summary": {}}]
    groups = SP._lines(results, "a", ["b"])
    assert list(groups) == [("x",), ("y",)]
    assert list(groups[("x",)]) == ["1", "2"] and list(groups[("y",)]) == ["1"]
    assert groups[("x",)]["2"] is results[1]
    assert list(SP._lines(results, "b", [])) == [()]


def test_sweep_figure_error_bars_and_labels():
    grid = {"learner.alpha": ["0.1", "1", "10"], "run.kind": ["p", "q"]}
    results = [_cell({"learner.alpha": "0.1", "run.kind": "p"}, 0.5, [0.4, 0.7]),
               _cell({"learner.alpha": "10", "run.kind": "p"}, 0.8),
               _cell({"learner.alpha": "1", "run.kind": "q"}, 0.2, [0.3, 0.1])]
    fig = SP.sweep_figure(results, grid, "learner.alpha", "Sweep title")
    assert tuple(fig.get_size_inches()) == pytest.approx((11.0, 3.6))
    assert fig._suptitle.get_text() == "Sweep title"
    axes = fig.get_axes()
    assert [ax.get_ylabel() for ax in axes] == ["final policy correctness", "convergence rate",
                                                "discovery rate"]
    # 0.1 .. 10 spans a factor of 100 >= 20: log positions, labelled as typed
    assert [ax.get_xlabel() for ax in axes] == ["learner.alpha (log scale)"] * 3
    np.testing.assert_allclose(axes[0].get_xticks(), [-1.0, 0.0, 1.0])
    assert [t.get_text() for t in axes[0].get_xticklabels()] == ["0.1", "1", "10"]
    assert axes[0].get_xticklabels()[0].get_rotation() == 0
    assert axes[0].get_ylim() == pytest.approx((-0.03, 1.03))
    first, second = axes[0].containers
    # two groups: shifted by ∓0.5 · 0.015 · width (width 2 on the log axis)
    np.testing.assert_allclose(xs(first), [-1.015, 0.985])
    np.testing.assert_allclose(ys(first), [0.5, 0.8])
    np.testing.assert_allclose(xs(second), [0.015])
    assert hx(first.lines[0].get_color()) == BLUE and hx(second.lines[0].get_color()) == \
        VERMILLION
    assert first.lines[0].get_marker() == "o" and first.lines[0].get_markersize() == 4
    # yerr: below = max(0, m − lo), above = max(0, hi − m); no CI: zero-length bars
    seg = first.lines[2][0].get_segments()
    np.testing.assert_allclose([s[:, 1] for s in seg], [[0.4, 0.7], [0.8, 0.8]])
    seg = second.lines[2][0].get_segments()
    np.testing.assert_allclose([s[:, 1] for s in seg], [[0.2, 0.2]])  # lo above m: 0
    assert first.get_label() == "kind=p" and second.get_label() == "kind=q"
    assert len(axes[2].containers[0].lines[0].get_xdata()) == 0  # discovery_rate is None
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == ["kind=p", "kind=q"]


def test_sweep_figure_categorical_and_linear():
    grid = {"task.mode": ["alpha", "beta_long"]}
    results = [_cell({"task.mode": "alpha"}, 0.5), _cell({"task.mode": "beta_long"}, 0.25)]
    fig = SP.sweep_figure(results, grid, "task.mode", "T")
    ax = fig.get_axes()[0]
    assert ax.get_xlabel() == "task.mode"
    assert [t.get_text() for t in ax.get_xticklabels()] == ["alpha", "beta_long"]
    assert ax.get_xticklabels()[0].get_rotation() == 30  # a label longer than 5
    (c,) = ax.containers
    np.testing.assert_allclose(xs(c), [0.0, 1.0])  # one group: no shift
    assert fig.legends == []  # no other key: no legend
    grid = {"x": ["1", "2", "19"]}  # a factor of 19 < 20: linear
    fig = SP.sweep_figure([_cell({"x": "2"}, 0.5)], grid, "x", "T")
    assert fig.get_axes()[0].get_xlabel() == "x"
    np.testing.assert_allclose(fig.get_axes()[0].get_xticks(), [1.0, 2.0, 19.0])
    grid = {"x": ["1", "20"]}  # two values: never log
    assert SP.sweep_figure([], grid, "x", "T").get_axes()[0].get_xlabel() == "x"
    grid = {"x": ["1", "2", "20"]}
    assert SP.sweep_figure([], grid, "x", "T").get_axes()[0].get_xlabel() == "x (log scale)"
    grid = {"x": ["0", "2", "200"]}  # a zero: no log
    assert SP.sweep_figure([], grid, "x", "T").get_axes()[0].get_xlabel() == "x"


def test_sweep_figure_eight_groups_change_marker():
    grid = {"k": ["1", "2"], "g": [str(i) for i in range(8)]}
    results = [_cell({"k": "1", "g": str(i)}, 0.5) for i in range(8)]
    ax = SP.sweep_figure(results, grid, "k", "T").get_axes()[0]
    markers = [c.lines[0].get_marker() for c in ax.containers]
    assert markers == ["o"] * 7 + ["s"]
    assert hx(ax.containers[7].lines[0].get_color()) == BLUE


def test_plot_sweep(tmp_path, monkeypatch):
    from dftseq.sweep import layout

    saved = capture(monkeypatch, SP)
    config = {"grid": {"learner.alpha": [0.1, 0.2], "exploration.decay": [0.9]},
              "task": {"name": "pick_place"}, "trials": 5, "cells": [1, 2, 3]}
    results = [_cell({"learner.alpha": "0.1", "exploration.decay": "0.9"}, 0.5),
               _cell({"learner.alpha": "0.2", "exploration.decay": "0.9"}, 0.5,
                     status="running")]
    monkeypatch.setattr(layout, "read_config", lambda p: config)
    monkeypatch.setattr(layout, "read_results", lambda p: results)
    paths = SP.plot_sweep(str(tmp_path), "O")
    assert [s[2] for s in saved] == ["sweep_alpha", "sweep_decay"]
    assert paths == [tmp_path / "figures" / "sweep_alpha.png",
                     tmp_path / "figures" / "sweep_decay.png"]
    assert {s[3] for s in saved} == {"O"}
    assert saved[0][0]._suptitle.get_text() == (
        "Pick and place (7 behaviours): metrics over learner.alpha (5 trials per cell, 1 of 3 "
        "cells finished, 95 % CIs)")
    config2 = {"grid": {"a.x": [1], "b.x": [2]}, "cells": [1]}
    monkeypatch.setattr(layout, "read_config", lambda p: config2)
    monkeypatch.setattr(layout, "read_results", lambda p: [_cell({"a.x": "1", "b.x": "2"}, 1)])
    SP.plot_sweep(tmp_path)
    assert [s[2] for s in saved[2:]] == ["sweep_a_x", "sweep_b_x"]
    assert saved[2][0]._suptitle.get_text() == ("Sweep: metrics over a.x (None trials per cell, "
                                                "1 of 1 cells finished, 95 % CIs)")
    monkeypatch.setattr(layout, "read_results", lambda p: results[1:])
    with pytest.raises(UserError) as err:
        SP.plot_sweep(tmp_path)
    assert str(err.value).startswith(f"{tmp_path}: no finished cell yet, nothing to plot")
    assert err.value.hint == f"run or resume it: `dftseq sweep --resume {tmp_path}`"
