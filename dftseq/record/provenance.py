"""What ran where: host, package versions and the git state of the dftseq checkout.

Versions come from ``importlib.metadata`` (pybullet is never imported here; read once
per process); git from
``git`` subprocesses, skipped quietly outside a checkout or without git.
"""

from __future__ import annotations

import functools
import importlib.metadata as metadata
import os
import platform
import socket
import subprocess
from pathlib import Path
from typing import Any

import h5py

import dftseq

PACKAGES = ("dftseq", "numpy", "scipy", "numba", "h5py", "pydantic", "matplotlib", "pybullet")
_GIT_TIMEOUT_S = 5.0
_MAX_DIFF_BYTES = 2_000_000


def host_info() -> dict[str, Any]:
    """Host name, platform, Python version, CPU count and process id."""
    return {
        "hostname": socket.gethostname(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
        "pid": os.getpid(),
    }


@functools.lru_cache(maxsize=1)
def _versions() -> tuple[tuple[str, str | None], ...]:
    out = []
    for name in PACKAGES:
        try:
            out.append((name, metadata.version(name)))
        except metadata.PackageNotFoundError:
            out.append((name, None))
    return tuple(out)


def package_versions() -> dict[str, str | None]:
    """Installed versions of the packages that shape a run, plus the HDF5 library."""
    versions: dict[str, str | None] = dict(_versions())
    versions["hdf5"] = h5py.version.hdf5_version
    return versions


@functools.lru_cache(maxsize=1)
def environment_text() -> str:
    """Every installed distribution as ``name==version``, sorted (like ``pip freeze``)."""
    seen: dict[str, str] = {}
    for dist in metadata.distributions():
        name = dist.metadata.get("Name")
        if name and name.lower() not in seen:
            seen[name.lower()] = f"{name}=={dist.version}"
    return "".join(f"{line}\n" for _, line in sorted(seen.items()))


def source_root() -> Path:
    """The directory that holds the ``dftseq`` package (a checkout for editable installs)."""
    return Path(dftseq.__file__).resolve().parent.parent


def _git(root: Path, *args: str) -> str | None:
    try:
        done = subprocess.run(
            ["git", "-C", str(root), *args],
            capture_output=True,
            text=True,
            timeout=_GIT_TIMEOUT_S,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout if done.returncode == 0 else None


def git_info(root: Path | None = None) -> tuple[dict[str, Any] | None, str | None]:
    """``({commit, dirty, branch}, diff)`` of the checkout at ``root``, or ``(None, None)``."""
    root = root or source_root()
    commit = _git(root, "rev-parse", "HEAD")
    if commit is None:
        return None, None
    status = _git(root, "status", "--porcelain", "--untracked-files=no") or ""
    branch = (_git(root, "rev-parse", "--abbrev-ref", "HEAD") or "").strip() or None
    dirty = bool(status.strip())
    diff = _git(root, "diff", "HEAD") if dirty else None
    if diff is not None and len(diff) > _MAX_DIFF_BYTES:
        diff = diff[:_MAX_DIFF_BYTES] + "\n[diff truncated]\n"
    return {"commit": commit.strip(), "dirty": dirty, "branch": branch}, diff
