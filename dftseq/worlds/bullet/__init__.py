"""The pybullet KUKA youBot world: find, pick and place by neural-dynamic EBs, learned in physics.

The only package that imports pybullet. Public entry points (imported lazily, so importing
``dftseq.worlds.bullet`` is cheap): :func:`make_bullet_runner` (the Runner for ``world: bullet``),
:func:`demo` (replay a learned policy into a GIF, timeline and field log) and :func:`calibrate`
(measure the behaviours' success rates in physics and write an abstract task). The functions
live in ``replay.py`` and ``calibration.py`` so that their names never clash with a submodule.
"""

from __future__ import annotations

from typing import Any

_EXPORTS = {
    "make_bullet_runner": "dftseq.worlds.bullet.runner",
    "BulletRunner": "dftseq.worlds.bullet.runner",
    "BulletWorld": "dftseq.worlds.bullet.world",
    "demo": "dftseq.worlds.bullet.replay",
    "calibrate": "dftseq.worlds.bullet.calibration",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        import importlib

        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
