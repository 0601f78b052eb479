"""Resume points: ``resume.npz``, the runner's full state plus the HDF5 lengths.

Written atomically (temporary file + ``os.replace``) right after each checkpoint is
flushed to ``data.h5``; an interrupted or killed run resumes from its last checkpoint.
On resume the writer
cuts ``data.h5`` back to the recorded lengths (dropping anything written after the
resume point) and the runner continues from exactly the saved random-generator
states, values, traces, epsilon and world state.
"""

from __future__ import annotations

import io
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dftseq.errors import UserError
from dftseq.record.atomic import write_bytes_atomic

FILENAME = "resume.npz"
_RUNNER = "runner/"
_LENGTH = "length/"
_RUN_ID = "meta/run_id"


@dataclass
class ResumePoint:
    """A saved runner state and the ``data.h5`` lengths that go with it."""

    runner_state: dict[str, np.ndarray]
    lengths: dict[str, int]
    run_id: str | None = None  # the run that saved it (None: written by dftseq < 0.2)


def save_resume(run_dir: Path, runner_state: dict[str, np.ndarray],
                lengths: dict[str, int], run_id: str | None = None) -> None:
    """Atomically replace ``run_dir/resume.npz``."""
    arrays = {_RUNNER + k: np.asarray(v) for k, v in runner_state.items()}
    arrays.update({_LENGTH + k: np.int64(v) for k, v in lengths.items()})
    if run_id is not None:
        arrays[_RUN_ID] = np.array(run_id)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    write_bytes_atomic(Path(run_dir) / FILENAME, buf.getvalue())


def load_resume(run_dir: Path) -> ResumePoint:
    """Read ``run_dir/resume.npz``; :class:`UserError` if it is missing or unreadable."""
    path = Path(run_dir) / FILENAME
    if not path.is_file():
        raise UserError(
            f"{run_dir}: cannot resume, no {FILENAME} (the run stopped before its first "
            "checkpoint)",
            hint="start it again with `dftseq train`",
        )
    try:
        with np.load(path, allow_pickle=False) as npz:
            items = {k: npz[k] for k in npz.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise UserError(f"{path}: unreadable resume state ({exc})") from exc
    try:
        runner = {k[len(_RUNNER):]: v for k, v in items.items() if k.startswith(_RUNNER)}
        lengths = {k[len(_LENGTH):]: int(v) for k, v in items.items()
                   if k.startswith(_LENGTH)}
        run_id = str(items[_RUN_ID]) if _RUN_ID in items else None
    except (TypeError, ValueError) as exc:
        raise UserError(f"{path}: damaged resume state ({exc})") from exc
    if "n_checkpoints" not in lengths:
        raise UserError(f"{path}: damaged resume state (no checkpoint count)")
    return ResumePoint(runner, lengths, run_id)
