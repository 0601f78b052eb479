"""Stale numba caches are flushed when an inlined source module changes."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

from dftseq.learn import _jitcache


def _load(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def test_refresh_flushes_on_dependency_change(tmp_path: Path) -> None:
    dep = tmp_path / "jc_dep.py"
    dep.write_text("K = 1\n")
    user = tmp_path / "jc_user.py"
    user.write_text(
        "import numba\nimport jc_dep\n\n"
        "@numba.njit(cache=True)\ndef f(x):\n    return x + jc_dep.K\n"
    )
    sys.path.insert(0, str(tmp_path))
    try:
        dmod = _load(dep, "jc_dep")
        umod = _load(user, "jc_user")
        assert umod.f(1) == 2  # compiled and cached
        assert _jitcache.refresh_if_sources_changed([dmod, umod]) is True  # no stamp yet
        assert _jitcache.refresh_if_sources_changed([dmod, umod]) is False
        dep.write_text("K = 5\n")
        assert _jitcache.refresh_if_sources_changed([dmod, umod]) is True
        _load(dep, "jc_dep")
        fresh = _load(user, "jc_user")
        assert fresh.f(1) == 6  # recompiled: a stale cache would still answer 2
    finally:
        sys.path.remove(str(tmp_path))
        sys.modules.pop("jc_dep", None)
        sys.modules.pop("jc_user", None)
