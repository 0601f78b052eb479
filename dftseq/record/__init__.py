"""Run directories, manifest, the data.h5 writer and reader, resume state: storage only.

Entry point: :func:`read_run` (read a run back, from :mod:`dftseq.record.reader`).
Running a task into a run directory is :mod:`dftseq.run`'s; this package starts nothing
and imports no layer above it. Importing it does not import typer, rich or matplotlib.
"""

from dftseq.record.reader import RunRecord, read_events, read_run

__all__ = ["RunRecord", "read_events", "read_run"]
