"""Run directories, manifest, the data.h5 writer and reader, resume state.

Entry points: :func:`train` / :func:`resume` (run a task into a run directory, from
:mod:`dftseq.record.session`) and :func:`read_run` (read one back, from
:mod:`dftseq.record.reader`). Importing this package does not import typer, rich or
matplotlib.
"""

from dftseq.record.reader import RunRecord, read_events, read_run
from dftseq.record.session import ProgressEvent, RunOutcome, resume, train

__all__ = ["ProgressEvent", "RunOutcome", "RunRecord", "read_events", "read_run", "resume",
           "train"]
