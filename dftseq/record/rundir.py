"""Run directories: ``<runs>/<UTC yyyymmdd-HHMMSS>_<name>_<learner>_<6 hex>/``.

The directory is claimed with an exclusive ``os.mkdir`` (it fails if the path
exists), so two runs started at the same second never share a directory: the loser
draws a new random suffix and tries again. Names sort by start time across machines.

A run directory is prepared under a hidden staging name (``.<name>.staging``, which
``dftseq ls`` skips) and renamed into place once it holds its manifest and data file, so
a kill or a full disk never leaves a run directory without a manifest.
"""

from __future__ import annotations

import os
import re
import secrets
import shutil
from datetime import datetime, timezone
from pathlib import Path

from dftseq.errors import UserError

_UNSAFE = re.compile(r"[^A-Za-z0-9_.=+-]+")
_MAX_ATTEMPTS = 64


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
    staging = _claim(Path(runs_dir), name, learner, now, ".{}.staging")
    final = staging.parent / staging.name[1:-len(".staging")]
    return staging, final


def publish_run_dir(staging: Path, final: Path) -> Path:
    """Rename a staging directory to its run directory (fails if that name is taken)."""
    if final.exists():
        raise FileExistsError(f"{final} exists")
    os.rename(staging, final)
    return final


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
