"""File names the analysis writes and recognises inside run, comparison and sweep
directories (shared by :mod:`plots` and :mod:`compare`, which import only this)."""

FIGURES = "figures"
COMPARE_FILE = "compare.json"
SWEEP_FILE = "sweep.yaml"
