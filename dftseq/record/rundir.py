"""Run directories: ``<runs>/<UTC yyyymmdd-HHMMSS>_<name>_<learner>_<6 hex>/``.

The directory is claimed with an exclusive ``os.mkdir`` (it fails if the path
exists), so two runs started at the same second never share a directory: the loser
draws a new random suffix and tries again. Names sort by start time across machines.
"""

from __future__ import annotations

import os
import re
import secrets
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
    runs_dir = Path(runs_dir)
    try:
        runs_dir.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError) as exc:
        raise UserError(f"runs directory {runs_dir} is not a directory") from exc
    except OSError as exc:
        raise UserError(f"cannot create runs directory {runs_dir}: {exc.strerror}") from exc
    stem = f"{utc_stamp(now)}_{safe_component(name)}_{safe_component(learner)}"
    for _ in range(_MAX_ATTEMPTS):
        path = runs_dir / f"{stem}_{secrets.token_hex(3)}"
        try:
            os.mkdir(path)
        except FileExistsError:
            continue
        except OSError as exc:
            raise UserError(f"cannot create run directory {path}: {exc.strerror}") from exc
        return path
    raise RuntimeError(f"could not create a unique run directory under {runs_dir}")
