"""Keep numba's on-disk cache honest across modules.

numba invalidates a cached function only when ITS OWN source file changes, but the
kernels inline functions from other modules (rules, rng, dynamics, metrics). After an
edit of ``rules.py`` the cached ``batch.advance_batch`` would silently run the old rules.
:func:`refresh_if_sources_changed` hashes all the sources involved and flushes the caches
of the given modules' dispatchers when the hash differs from the one stored last time.
"""

from __future__ import annotations

import hashlib
import inspect
from pathlib import Path
from types import ModuleType

from numba.core.dispatcher import Dispatcher

_STAMP = "dftseq_sources.sha256"


def _dispatchers(modules: list[ModuleType]) -> list[Dispatcher]:
    found = []
    for mod in modules:
        for obj in vars(mod).values():
            if isinstance(obj, Dispatcher) and obj.__module__ == mod.__name__:
                found.append(obj)
    return found


def refresh_if_sources_changed(modules: list[ModuleType],
                               sources: list[ModuleType] | None = None) -> bool:
    """Flush the cached machine code of ``modules`` if any of their sources changed.

    ``sources``: further modules whose source is hashed too but whose caches are left
    alone (code compiled into ``modules``' kernels from modules another refresh owns).
    Returns True if caches were flushed. Errors (read-only installs, numba internals
    changing) are ignored: the cost is at worst a stale developer cache, as without this.
    """
    try:
        digest = hashlib.sha256()
        for mod in [*modules, *(sources or [])]:
            digest.update(Path(inspect.getfile(mod)).read_bytes())
        dispatchers = [d for d in _dispatchers(modules) if d._cache is not None]
        cache_dirs = {Path(d._cache._cache_path) for d in dispatchers}
        stale = False
        for cdir in cache_dirs:
            stamp = cdir / _STAMP
            if not stamp.exists() or stamp.read_text() != digest.hexdigest():
                stale = True
        if not stale:
            return False
        for d in dispatchers:
            d._cache.flush()
        for cdir in cache_dirs:
            cdir.mkdir(parents=True, exist_ok=True)
            (cdir / _STAMP).write_text(digest.hexdigest())
        return True
    except (OSError, AttributeError):
        return False
