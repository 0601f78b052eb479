"""``dftseq study``: questions the paper leaves open, answered with sweeps.

Each study (:mod:`scaling`, :mod:`failure`, :mod:`landscape`) plans ordinary sweeps,
runs them (resumable, local cores or Dask) and writes its section of
``docs/reproduction/beyond.md`` with figures (:mod:`dftseq.study.run`).
"""
