"""The pybullet KUKA youBot world: find, pick and place by neural-dynamic EBs, learned in physics.

The only package that imports pybullet. Public entry points (imported lazily, so importing
``dftseq.bullet`` is cheap): :func:`make_bullet_runner` (the Runner for ``world: bullet``),
:func:`demo` (replay a learned policy into a GIF, timeline and field log) and :func:`calibrate`
(measure the behaviours' success rates in physics and write an abstract task). The functions
live in ``replay.py`` and ``calibration.py`` so that their names never clash with a submodule.

Its own layer, above ``behavior``, ``learn`` and ``record`` (``tests/test_layers.py``), split
as panda-gym splits an environment: ``sim`` (the pybullet client), ``robot`` (the youBot's
joints, motors and senses), ``scene`` (the named bodies of the ``bullet:`` section) and
``task`` (goal check, rewards, resets), composed per trial by ``world.BulletWorld``.
"""

from __future__ import annotations

import importlib.util
from typing import Any

INSTALL_HINT = "install the physics extra: pip install 'dftseq[bullet]'"

_EXPORTS = {
    "make_bullet_runner": "dftseq.bullet.runner",
    "BulletRunner": "dftseq.bullet.runner",
    "BulletWorld": "dftseq.bullet.world",
    "demo": "dftseq.bullet.replay",
    "calibrate": "dftseq.bullet.calibration",
}

__all__ = [*sorted(_EXPORTS), "INSTALL_HINT", "require_pybullet"]


def require_pybullet(what: str = "a youBot (world: bullet) task") -> None:
    """Raise a :class:`~dftseq.errors.UserError` (exit 2, with the install hint) when
    pybullet is not installed; pybullet is the optional extra ``dftseq[bullet]``."""
    try:
        found = importlib.util.find_spec("pybullet") is not None
    except (ImportError, ValueError):
        found = False
    if not found:
        from dftseq.errors import UserError

        raise UserError(f"{what} needs pybullet, which is not installed", hint=INSTALL_HINT)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        import importlib

        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
