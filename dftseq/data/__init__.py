"""Files shipped inside the package: the bundled tasks and the youBot URDF.

The one source of each file is the repository's top level (``tasks/*.yaml``,
``robots/youbot.urdf``); ``dftseq/data/tasks`` and ``dftseq/data/robots`` are symlinks to
them, so an editable install reads the checkout's files and a wheel carries copies as
package data. Always read them through :mod:`importlib.resources` (these helpers).
"""

from __future__ import annotations

import atexit
from contextlib import ExitStack
from importlib.resources import as_file, files
from importlib.resources.abc import Traversable
from pathlib import Path

_extracted = ExitStack()
atexit.register(_extracted.close)


def _root() -> Traversable:
    return files(__name__)


def task_files() -> dict[str, Traversable]:
    """Bundled task files by name (file name without ``.yaml``), sorted by name."""
    found = [t for t in _root().joinpath("tasks").iterdir() if t.name.endswith(".yaml")]
    return {t.name.removesuffix(".yaml"): t for t in sorted(found, key=lambda t: t.name)}


def as_path(resource: Traversable) -> Path:
    """A file-system path for a resource (extracted for the process's lifetime if zipped)."""
    if isinstance(resource, Path):
        return resource
    return _extracted.enter_context(as_file(resource))


def tasks_dir() -> Path:
    """The directory of the bundled task files."""
    return as_path(_root().joinpath("tasks"))


def robot_urdf() -> Path:
    """Path of the youBot URDF (``robots/youbot.urdf`` in the repository)."""
    return as_path(_root().joinpath("robots", "youbot.urdf"))
