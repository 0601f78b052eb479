"""Task lookup: a task is a file path or the name of a task bundled with dftseq.

``dftseq train pick_place`` and ``dftseq train tasks/pick_place.yaml`` (in a clone) read the
same file; an existing file always wins over a bundled name.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from pathlib import Path

from dftseq import data
from dftseq.errors import SpecError

SCHEMA_MODELINE = "# yaml-language-server: $schema="


@dataclass(frozen=True)
class BundledTask:
    """A task file shipped in the package."""

    name: str
    path: Path
    description: str


def bundled_tasks() -> list[BundledTask]:
    """The bundled tasks, sorted by name, each with its one-line description."""
    out = []
    for name, resource in data.task_files().items():
        path = data.as_path(resource)
        out.append(BundledTask(name, path, describe(path.read_text(encoding="utf-8"))))
    return out


def describe(text: str) -> str:
    """A task file's one-line description: its first comment line after the schema line."""
    for line in text.splitlines():
        stripped = line.strip()
        if not stripped.startswith("#"):
            break
        if not stripped.startswith(SCHEMA_MODELINE):
            return stripped.lstrip("#").strip()
    return ""


def resolve_task(task: str | Path) -> Path:
    """The file a task argument names: an existing path, else a bundled task's file."""
    path = Path(task)
    if path.is_file() or path.is_dir():
        return path  # a directory is reported by the loader as "cannot read"
    files = data.task_files()
    name = path.name.removesuffix(".yaml")
    if str(task) in (name, f"{name}.yaml") and name in files:
        return data.as_path(files[name])
    close = difflib.get_close_matches(name, list(files), n=1)
    hint = (f"did you mean `{close[0]}` (a bundled task)? " if close else "") + \
        "`dftseq tasks` lists the bundled tasks; a path must name an existing file"
    raise SpecError(f"task file not found: {task}", hint=hint)
