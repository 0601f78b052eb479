"""Orchestration: a run's lifecycle above :mod:`dftseq.build` and :mod:`dftseq.record`.

:func:`train` and :func:`resume` take a run directory through create → running →
checkpoints → completed / interrupted / failed. :mod:`dftseq.run.block` is the seam for
running blocks of trials elsewhere (workers); :mod:`dftseq.run.driver` writes data.h5 and
checkpoints. This is the one layer that starts runners. Importable without typer or rich.
"""

from dftseq.run.block import BlockStep, run_block
from dftseq.run.events import ProgressEvent, RunOutcome
from dftseq.run.lifecycle import resume, train

__all__ = ["BlockStep", "ProgressEvent", "RunOutcome", "resume", "run_block", "train"]
