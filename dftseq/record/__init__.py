"""Run directories, manifest, the data.h5 writer and reader, resume state.

Entry points: :func:`dftseq.record.session.train` / :func:`~dftseq.record.session.resume`
(run a task into a run directory) and :func:`dftseq.record.reader.read_run` (read one
back). Importing this package does not import typer, rich or matplotlib.
"""
