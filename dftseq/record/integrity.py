"""``data.h5`` proves its integrity: damaged bytes and impossible values are named errors.

The writer stores every chunked dataset with HDF5's Fletcher-32 checksum, so a flipped
byte in a chunk fails the read of that chunk. Reading goes through :func:`read` (any HDF5
error, a checksum mismatch, a damaged B-tree or heap, is a
:class:`~dftseq.errors.UserError` naming the file and the dataset) and
:func:`check_domain` (values against :data:`DOMAINS`: policy correctness in [0, 1],
counts >= 0, no NaN where none can arise). :func:`verify` checks a whole file: every
dataset readable (so every checksum verified) and in its domain; it is generic over the
datasets, so ones added later are verified as well.
"""

from __future__ import annotations

import errno
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from dftseq.errors import UserError, os_errno
from dftseq.record.dims import GROUP_COORDINATES

HINT = ("the file was changed or damaged after the run wrote it; restore data.h5 from a "
        "copy, or rerun")


@dataclass(frozen=True)
class Domain:
    """The values a dataset may hold (NaN/inf never, unless ``nan``)."""

    low: float | None = None
    high: float | None = None
    nan: bool = False

    def describe(self) -> str:
        if self.low is not None and self.high is not None:
            return f"values in [{self.low:g}, {self.high:g}]"
        if self.low is not None:
            return f"values >= {self.low:g}"
        return "finite values"


#: the domain of each dataset dftseq reads (columns beyond ``n_checkpoints`` are not data)
DOMAINS: dict[str, Domain] = {
    "checkpoints/transition": Domain(0),
    "curves/policy_correctness": Domain(0, 1),
    "curves/cumulative_reward": Domain(),
    "curves/epsilon": Domain(0, 1),
    "curves/episodes": Domain(0),
    "curves/time_steps": Domain(0),
    "curves/margins": Domain(),
    "values": Domain(),
    "trials/index": Domain(0),
    "trials/discovery_transition": Domain(-1),
    "trials/discovery_time_step": Domain(-1),
    "trials/convergence_transition": Domain(-1),
}


def _short(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    return text[:160]


def damaged(path: Path, what: str, hint: str = HINT) -> UserError:
    return UserError(f"{path}: damaged: {what}", hint=hint)


def read(f: h5py.File | h5py.Group, name: str, path: Path,
         select: Callable[[h5py.Dataset], Any] | None = None) -> np.ndarray:
    """``f[name]`` (or ``select(f[name])``) as an array; a UserError naming the dataset if
    it is missing or HDF5 cannot read it (checksum mismatch, damaged index)."""
    try:
        ds = f[name]
        if not isinstance(ds, h5py.Dataset):
            raise damaged(path, f"{name} is not a dataset")
        return np.asarray(select(ds) if select is not None else ds[()])
    except UserError:
        raise
    except KeyError:
        raise damaged(path, f"dataset {name} is missing") from None
    except (OSError, RuntimeError, ValueError, TypeError, IndexError) as exc:
        raise damaged(path, f"dataset {name} cannot be read ({_short(exc)})") from None


def check_domain(path: Path, name: str, data: np.ndarray) -> np.ndarray:
    """``data`` if every value lies in the domain of dataset ``name``; a UserError naming
    the dataset, the first bad position and value otherwise."""
    domain = DOMAINS.get(name)
    if domain is None or data.dtype.kind not in "fiu" or data.size == 0:
        return data
    values = data.astype(np.float64, copy=False)
    bad = ~np.isfinite(values) if not domain.nan else np.isinf(values)
    if domain.low is not None:
        bad |= values < domain.low
    if domain.high is not None:
        bad |= values > domain.high
    if bad.any():
        where = tuple(int(i) for i in np.argwhere(bad)[0])
        at = f" at {list(where)}" if data.ndim else ""
        raise damaged(path, f"{name} holds {float(values[where])!r}{at}, expected "
                      f"{domain.describe()} ({int(bad.sum())} such value(s))")
    return data


def read_checked(f: h5py.File, name: str, path: Path,
                 select: Callable[[h5py.Dataset], Any] | None = None) -> np.ndarray:
    """:func:`read` then :func:`check_domain`."""
    return check_domain(path, name, read(f, name, path, select))


def n_checkpoints(f: h5py.File, path: Path) -> int:
    """The root attribute ``n_checkpoints``, checked against the checkpoint datasets."""
    try:
        raw = f.attrs["n_checkpoints"]
    except KeyError:
        raise damaged(path, "the root attribute n_checkpoints is missing") from None
    except (OSError, RuntimeError, ValueError, TypeError) as exc:
        raise damaged(path, f"the root attribute n_checkpoints cannot be read "
                      f"({_short(exc)})") from None
    value = np.asarray(raw)
    if value.shape != () or value.dtype.kind not in "iu" or int(value) < 0:
        raise damaged(path, f"n_checkpoints is {raw!r}, expected a count >= 0")
    c = int(value)
    try:
        have = int(f["checkpoints/transition"].shape[0])
    except (KeyError, OSError, RuntimeError, ValueError) as exc:
        raise damaged(path, f"dataset checkpoints/transition cannot be read "
                      f"({_short(exc)})") from None
    if c > have:
        raise damaged(path, f"n_checkpoints is {c} but checkpoints/transition holds {have}")
    return c


#: root coordinate scales and the name lists (root attributes) they must repeat
SCALE_NAMES = {"state": "state_names", "target": "target_names",
               "decision_state": "decision_state_names"}


def _text_list(values: Any) -> list[str]:
    return [v.decode("utf-8", "replace") if isinstance(v, bytes) else str(v)
            for v in np.asarray(values).reshape(-1).tolist()]


def check_names(f: h5py.File, path: Path) -> None:
    """The coordinate scales (``state``, ``target``, ``decision_state``, ``trial``) agree
    with the name lists and trial ids the file records elsewhere (files without scales,
    written before they existed, pass)."""
    for scale, attr in SCALE_NAMES.items():
        if scale in f and attr in f.attrs and \
                _text_list(read(f, scale, path)) != _text_list(f.attrs[attr]):
            raise damaged(path, f"the coordinate {scale} differs from the names in {attr}")
    if "trial" in f and "trials/index" in f and not np.array_equal(
            read(f, "trial", path), read(f, "trials/index", path)):
        raise damaged(path, "the coordinate trial differs from trials/index")
    for group, keys in GROUP_COORDINATES.items():
        for key in keys:
            name = f"{group}/{key}"
            if key == "checkpoint" or name not in f or key not in f:
                continue  # checkpoint scales: checked against the data in check_checkpoints
            if not np.array_equal(read(f, name, path), read(f, key, path)):
                raise damaged(path, f"the coordinate {name} differs from the root's {key}")
    check_checkpoints(f, path, n_checkpoints(f, path))


def checkpoint_axis(name: str, ds: h5py.Dataset) -> int | None:
    """The axis of ``ds`` along checkpoints (only the first ``n_checkpoints`` are data)."""
    if name in ("checkpoints/transition", "checkpoint", "curves/checkpoint",
                "checkpoints/checkpoint"):
        return 0
    if name.startswith("curves/") or name == "values":
        return 1 if ds.ndim >= 2 else None
    return None


def verify(path: Path, f: h5py.File) -> int:
    """Every dataset of ``f`` readable and in its domain, the checkpoint axis increasing;
    the number of complete checkpoints. A UserError naming the first problem."""
    c = n_checkpoints(f, path)
    check_names(f, path)
    names: list[str] = []
    try:
        f.visititems(lambda name, obj: names.append(name)
                     if isinstance(obj, h5py.Dataset) else None)
    except (OSError, RuntimeError, ValueError) as exc:
        raise damaged(path, f"its group index cannot be read ({_short(exc)})") from None
    for name in names:
        axis = checkpoint_axis(name, f[name])
        if axis is None:
            data = read(f, name, path)
        else:
            data = read(f, name, path, lambda ds, a=axis: ds[(slice(None),) * a + (slice(0, c),)])
        check_domain(path, name, data)
        if name == "checkpoints/transition" and np.any(np.diff(data) <= 0):
            raise damaged(path, "checkpoints/transition does not increase")
    return c


def check_checkpoints(f: h5py.File, path: Path, c: int) -> None:
    """Each ``checkpoint`` scale (root and per group) repeats ``checkpoints/transition``
    over the ``c`` complete checkpoints."""
    if "checkpoints/transition" not in f:
        return
    want = read(f, "checkpoints/transition", path)[:c]
    for name in ("checkpoint", "curves/checkpoint", "checkpoints/checkpoint"):
        if name in f and not np.array_equal(read(f, name, path)[:c], want):
            raise damaged(path, f"the coordinate {name} differs from checkpoints/transition")


def open_error(path: Path, exc: BaseException) -> UserError:
    """What is wrong when HDF5 cannot open ``path``: no permission, empty, not HDF5."""
    code = os_errno(exc)
    if code in (errno.EACCES, errno.EPERM):
        return UserError(f"{path}: permission denied (cannot read it)",
                         hint="give yourself read permission (chmod u+r), or run as its owner")
    try:
        size = path.stat().st_size
    except OSError:
        size = None
    if size == 0:
        return UserError(f"{path}: empty file (0 bytes)", hint=HINT)
    return UserError(f"{path}: not a readable HDF5 file: corrupt or truncated "
                     f"({_short(exc)})", hint="the other files of the run directory are "
                     "intact; restore data.h5 from a copy, or rerun")
