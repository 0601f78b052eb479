"""``dftseq plot``: the figures of a run directory, written into ``<run>/figures/``.

Also dispatches a comparison directory (its combined curves) and a sweep directory
(the metric over each swept key, :mod:`dftseq.analysis.sweep_plots`) to their own figures.
"""

from __future__ import annotations

from pathlib import Path

from dftseq.analysis import figures as F
from dftseq.analysis.style import save
from dftseq.errors import UserError
from dftseq.record.reader import RunRecord, read_run

FIGURES = "figures"
COMPARE_FILE = "compare.json"
SWEEP_FILE = "sweep.yaml"


def value_name(learner: str) -> str:
    return "T(s, s')" if learner == "tlearn" else "Q(s, b)"


def plot_run(run_dir: str | Path) -> list[Path]:
    """Write every figure of one run; returns the files written (PNG and SVG each)."""
    run = read_run(run_dir)
    if run.n_checkpoints == 0:
        raise UserError(f"{run.path}: no checkpoint recorded yet, nothing to plot")
    out = run.path / FIGURES
    head = f"{run.task} · {run.learner}"
    last = int(run.transitions[-1])
    paths = save(F.curves_figure([F.CurveSet(run.learner, run.transitions,
                                             run.policy_correctness)],
                                 f"{head}: policy correctness ({run.n_trials} trials)"),
                 out, "policy_correctness")
    paths += save(F.discovery_histogram_figure(run.trials["discovery_transition"],
                                               int(run.manifest.get("transitions", last)),
                                               f"{head}: transitions to discovery"),
                  out, "discovery_histogram")
    final = run.final_values()
    if final is not None:
        mean = final.mean(axis=0)
        sub = f"mean of {run.n_trials} trials after {last:,} transitions"
        paths += save(F.value_graph_figure(mean, run.names["states"], run.names["sequence"],
                                           f"{head}: value graph\n{sub}"), out, "value_graph")
        paths += save(F.value_heatmap_figure(mean, run.names["states"], run.names["targets"],
                                             f"{head}: {value_name(run.learner)}, {sub}",
                                             value_name(run.learner)), out, "value_table")
    if run.field_names:
        paths += _plot_fields(run, out)
    return paths


def _plot_fields(run: RunRecord, out: Path) -> list[Path]:
    """Neural-dynamics figures (paper Fig. 5), drawn by ``dftseq.analysis.timeline``."""
    from dftseq.analysis.timeline import plot_fields

    return list(plot_fields(run, out))


def plot_path(path: str | Path) -> list[Path]:
    """Plot a run, comparison or sweep directory, whichever ``path`` is."""
    path = Path(path)
    if path.is_dir() and (path / COMPARE_FILE).is_file():
        from dftseq.analysis.compare import plot_comparison_dir

        return plot_comparison_dir(path)
    if path.is_dir() and (path / SWEEP_FILE).is_file():
        from dftseq.analysis.sweep_plots import plot_sweep

        return list(plot_sweep(path))
    return plot_run(path)
