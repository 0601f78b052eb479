"""Known answers for ``dftseq plot`` of one run (``dftseq.analysis.plots``) on a run whose
shapes tell its axes apart: three checkpoints (the last is not the second), three trials
over two states (a mean over trials is not one over states), a learner colour that is not
matplotlib's default, and the output settings passed on to the field and sweep figures."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from matplotlib.colors import to_hex
from test_known_analysis3_plots import capture

from dftseq.analysis import plots as P
from dftseq.analysis import sweep_plots as SP
from dftseq.analysis import timeline as TL

SARSA = "#d55e00"


def _run(tmp_path):
    final = np.arange(3 * 2 * 2, dtype=np.float64).reshape(3, 2, 2)
    return SimpleNamespace(
        path=tmp_path, n_checkpoints=3, task="pick_place", learner="sarsa",
        transitions=np.array([100, 5_000, 12_000]), n_trials=3,
        policy_correctness=np.array([[0.0, 0.25, 1.0], [0.5, 1.0, 0.5], [0.0, 0.5, 0.75]]),
        trials={"discovery_transition": np.array([50, -1, 700]),
                "convergence_transition": np.array([0, -1, -1])},
        manifest={"transitions": 15_000}, final_values=lambda: final,
        names={"states": ["a", "failure"], "sequence": ["a"], "targets": ["a", "failure"]},
        field_names=["x"]), final


def test_plot_run_reads_its_directory_and_uses_the_last_checkpoint(tmp_path, monkeypatch):
    saved = capture(monkeypatch, P)
    run, final = _run(tmp_path)
    asked = []
    monkeypatch.setattr(P, "read_run", lambda d: asked.append(d) or run)
    fields = []
    monkeypatch.setattr(TL, "plot_fields", lambda r, out, output: fields.append(output)
                        or (out / "f.png",))
    P.plot_run(tmp_path / "run-1", "OUT")
    assert asked == [tmp_path / "run-1"] and fields == ["OUT"]
    stems = [s[2] for s in saved]
    assert stems == ["policy_correctness", "discovery_histogram", "value_graph", "value_table"]
    hist_ax = saved[1][0].get_axes()[0]
    assert {to_hex(p.get_facecolor()) for p in hist_ax.patches} == {SARSA}
    graph = saved[2][0]
    assert graph._suptitle.get_text().endswith("learned values after 12,000 transitions")
    assert [ax.get_title() for ax in graph.get_axes()] == [
        "converged: mean values of 1 of 3 trials\n(final policy correctness 1.00)",
        "not converged: mean values of 2 of 3 trials\n(final policy correctness 0.62)"]
    heat_ax = saved[3][0].get_axes()[0]
    assert heat_ax.get_title().endswith("mean of 3 trials after 12,000 transitions")
    (image,) = heat_ax.get_images()
    np.testing.assert_array_equal(np.asarray(image.get_array()), final.mean(axis=0))


def test_plot_path_passes_the_output_to_a_sweep(tmp_path, monkeypatch):
    seen = []
    monkeypatch.setattr(SP, "plot_sweep", lambda p, o: seen.append((p, o)) or ("s",))
    (tmp_path / "sweep.yaml").write_text("{}")
    assert P.plot_path(tmp_path, "OUT") == ["s"]
    assert seen == [(tmp_path, "OUT")]
