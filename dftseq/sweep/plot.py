"""``dftseq plot SWEEP_DIR`` entry point (the figures live in dftseq.analysis.sweep_plots)."""

from dftseq.analysis.sweep_plots import plot_sweep

__all__ = ["plot_sweep"]
