"""Find run directories under a root (``dftseq ls``): runs, runs inside comparison and
sweep directories, each with its manifest and effective status (progress and result
recomputed from data.h5, which the manifest's copies can lag behind)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dftseq.errors import UserError
from dftseq.record.manifest import FILENAME, effective_status, read_manifest
from dftseq.record.reader import with_recorded_result

MAX_DEPTH = 3
UNREADABLE = "unreadable"  # the status listed for a run whose manifest.json cannot be read
_SKIP = {"figures", "__pycache__"}


@dataclass(frozen=True)
class RunEntry:
    path: Path
    name: str  # relative to the root
    manifest: dict[str, Any]
    status: str


def find_runs(root: Path) -> list[RunEntry]:
    """Every run directory up to ``MAX_DEPTH`` levels below ``root``, sorted by path."""
    root = Path(root)
    if not root.is_dir():
        raise UserError(f"{root}: no such directory", hint="run `dftseq train` first, or "
                        "pass the directory that holds your runs")
    entries: list[RunEntry] = []
    _walk(root.parent if _is_run(root) else root, root, 0, entries)  # a run lists itself
    return sorted(entries, key=lambda e: e.name)


def _is_run(path: Path) -> bool:
    return (path / FILENAME).is_file()


def _walk(root: Path, here: Path, depth: int, out: list[RunEntry]) -> None:
    if _is_run(here) and here != root:
        try:
            data = read_manifest(here)
            status = effective_status(data)
            data = with_recorded_result(here, data)
        except UserError:  # listed, so a damaged run does not silently disappear
            data, status = {}, UNREADABLE
        out.append(RunEntry(here, str(here.relative_to(root)), data, status))
        return
    if depth >= MAX_DEPTH:
        return
    try:
        children = sorted(p for p in here.iterdir() if p.is_dir())
    except OSError:
        return
    for child in children:
        if child.name not in _SKIP and not child.name.startswith("."):
            _walk(root, child, depth + 1, out)
