"""Run directories: ``<runs>/<UTC yyyymmdd-HHMMSS>_<name>_<learner>_<6 hex>/``.

The directory is claimed with an exclusive ``os.mkdir`` (it fails if the path
exists), so two runs started at the same second never share a directory: the loser
draws a new random suffix and tries again. Names sort by start time across machines.

A run directory is prepared under a hidden staging name (``.<name>.staging``, which
``dftseq ls`` skips) and renamed into place once it holds its manifest and data file, so
a kill or a full disk never leaves a run directory without a manifest. A process killed
before that rename leaves its staging directory behind; the next run staged in the same
place removes such leftovers (:func:`remove_stale_staging`: unlocked and older than
:data:`STALE_STAGING_S`, so a run being prepared right now is never touched).
"""

from __future__ import annotations

import os
import re
import secrets
import shutil
import time
from datetime import datetime, timezone
from pathlib import Path

from dftseq.errors import UserError
from dftseq.record.lock import is_locked

_UNSAFE = re.compile(r"[^A-Za-z0-9_.=+-]+")
_MAX_ATTEMPTS = 64
STALE_STAGING_S = 600.0  # a staging directory this old and unlocked is a crash's leftover


def safe_component(text: str) -> str:
    """``text`` reduced to characters that are safe in a directory name."""
    cleaned = _UNSAFE.sub("-", text).strip("-.")
    return cleaned or "run"


def utc_stamp(now: datetime | None = None) -> str:
    """The UTC time as ``yyyymmdd-HHMMSS``."""
    now = now or datetime.now(timezone.utc)
    return now.astimezone(timezone.utc).strftime("%Y%m%d-%H%M%S")


def create_run_dir(runs_dir: Path, name: str, learner: str, now: datetime | None = None) -> Path:
    """Create and return a fresh, empty run directory under ``runs_dir`` (made if missing)."""
    return _claim(Path(runs_dir), name, learner, now, "{}")


def stage_run_dir(runs_dir: Path, name: str, learner: str,
                  now: datetime | None = None) -> tuple[Path, Path]:
    """Create a hidden staging directory; return it and the run directory it will become."""
    remove_stale_staging(Path(runs_dir))
    staging = _claim(Path(runs_dir), name, learner, now, ".{}.staging")
    final = staging.parent / staging.name[1:-len(".staging")]
    return staging, final


def publish_run_dir(staging: Path, final: Path) -> Path:
    """Rename a staging directory to its run directory (fails if that name is taken)."""
    if final.exists():
        raise FileExistsError(f"{final} exists")
    os.rename(staging, final)
    return final


def remove_stale_staging(runs_dir: Path, max_age_s: float = STALE_STAGING_S) -> list[Path]:
    """Remove the staging directories under ``runs_dir`` that no live process holds (their
    ``run.lock`` is free) and that were last modified more than ``max_age_s`` ago."""
    if not runs_dir.is_dir():
        return []
    now, removed = time.time(), []
    for path in runs_dir.glob(".*.staging"):
        try:
            old = now - path.stat().st_mtime > max_age_s
        except OSError:
            continue
        if path.is_dir() and old and not is_locked(path):
            shutil.rmtree(path, ignore_errors=True)
            removed.append(path)
    return removed


def discard_staging(staging: Path) -> None:
    """Remove a staging directory that never became a run (nothing in it was recorded)."""
    shutil.rmtree(staging, ignore_errors=True)


def _claim(runs_dir: Path, name: str, learner: str, now: datetime | None, form: str) -> Path:
    try:
        runs_dir.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError) as exc:
        raise UserError(f"runs directory {runs_dir} is not a directory") from exc
    except OSError as exc:
        raise UserError(f"cannot create runs directory {runs_dir}: {exc.strerror}") from exc
    stem = f"{utc_stamp(now)}_{safe_component(name)}_{safe_component(learner)}"
    for _ in range(_MAX_ATTEMPTS):
        path = runs_dir / form.format(f"{stem}_{secrets.token_hex(3)}")
        try:
            os.mkdir(path)
        except FileExistsError:
            continue
        except OSError as exc:
            raise UserError(f"cannot create run directory {path}: {exc.strerror}") from exc
        return path
    raise RuntimeError(f"could not create a unique run directory under {runs_dir}")
