"""The ``data.h5`` writer: pre-created, chunked, compressed datasets appended per checkpoint.

Crash safety (reference/runs-cli-hdf5.md, sec. 3): every dataset of the checkpoint
schema is created before the first append, appends only resize existing datasets,
and the file is flushed at each checkpoint, so a ``kill -9`` at any moment leaves a
file that opens with every flushed checkpoint readable. The root attribute
``n_checkpoints`` is raised only after a checkpoint's rows are all written; readers
trust it over the datasets' lengths. There is never one group per trial.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

import h5py
import numpy as np

from dftseq.record import dims
from dftseq.record import schema as S


class CheckpointLike(Protocol):
    """What :meth:`RunWriter.append_checkpoint` reads (``dftseq.learn.metrics.Checkpoint``)."""

    transition: int
    policy_correctness: np.ndarray
    margins: np.ndarray
    cumulative_reward: np.ndarray
    epsilon: np.ndarray
    episodes: np.ndarray
    time_steps: np.ndarray
    values: np.ndarray


#: keys of ``build.names(spec)`` -> root attribute names
NAME_ATTRS = {
    "states": "state_names",
    "targets": "target_names",
    "behaviours": "behaviour_names",
    "decision_states": "decision_state_names",
    "sequence": "sequence",
}


#: CF ``units`` of the per-trial summaries (the others are dimensionless or indices)
TRIAL_UNITS = {"discovery_transition": "transitions", "convergence_transition": "transitions",
               "discovery_time_step": "time steps"}


def _str_list(items: Sequence[str]) -> np.ndarray:
    return np.array(list(items), dtype=h5py.string_dtype())


def _appendable(group: h5py.Group, name: str, shape: tuple[int, ...], dtype: Any, axis: int,
                chunks: tuple[int, ...], fill: Any, compressed: bool = True) -> h5py.Dataset:
    """A dataset that grows along ``axis``.

    Crash safety (kill -9 at any moment): a compressed chunk is only ever written once, so
    compressed datasets get chunks one checkpoint long along the growing axis. Logs that
    append a variable number of rows into partly filled chunks are stored uncompressed:
    rewriting such a chunk rewrites the same bytes for the rows already flushed. Every
    chunk carries a Fletcher-32 checksum (``record.integrity``: damage fails the read).
    """
    maxshape = tuple(None if i == axis else n for i, n in enumerate(shape))
    filters = S.COMPRESSION if compressed else {}
    return group.create_dataset(name, shape=shape, maxshape=maxshape, dtype=dtype,
                                chunks=chunks, fillvalue=fill, fletcher32=S.CHECKSUM,
                                **filters)


def _fill(dtype: str) -> Any:
    return np.nan if np.dtype(dtype).kind == "f" else -1


class RunWriter:
    """Owns one open ``data.h5`` for writing; one writer per file, one process."""

    def __init__(self, file: h5py.File):
        self.f = file
        self.n_checkpoints = int(file.attrs["n_checkpoints"])
        self.n_trials = int(file["trials/index"].shape[0])
        self._appendable: dict[str, h5py.Dataset] = {}
        file.visititems(self._register)
        self._rows = [(file["checkpoints/transition"], 0, "transition")]
        for group in ("", "curves/", "checkpoints/"):  # the checkpoint axis' scales
            if f"{group}{dims.CHECKPOINT}" in file:  # (root since 0.1, per group since 0.2)
                self._rows.append((file[f"{group}{dims.CHECKPOINT}"], 0, "transition"))
        self._rows += [(file[f"curves/{c.name}"], 1, c.name) for c in S.CURVES]
        self._rows.append((file["curves/margins"], 1, "margins"))
        if "values" in file:
            self._rows.append((file["values"], 1, "values"))
        self._trials = {name: file[f"trials/{name}"] for name in S.TRIAL_FIELDS}

    def _register(self, name: str, obj: Any) -> None:
        if isinstance(obj, h5py.Dataset) and obj.maxshape and None in obj.maxshape:
            self._appendable[name] = obj

    # ----------------------------------------------------------------- creation
    @classmethod
    def create(
        cls,
        path: Path,
        *,
        trial_ids: np.ndarray,
        names: Mapping[str, Sequence[str]],
        value_shape: tuple[int, int] | None,
        events: bool,
        attrs: Mapping[str, Any],
    ) -> RunWriter:
        """Create ``path`` (which must not exist) with every checkpoint dataset in place.

        ``names`` holds ``states``, ``targets``, ``behaviours``, ``decision_states`` and
        ``sequence``; ``value_shape`` is (states, targets) or ``None`` to skip values.
        """
        f = h5py.File(path, "w-", libver=("earliest", "v110"))
        try:
            cls._layout(f, np.asarray(trial_ids, np.int64), names, value_shape, events, attrs)
            f.flush()
        except BaseException:
            release(f)
            raise
        return cls(f)

    @staticmethod
    def _layout(f: h5py.File, trial_ids: np.ndarray, names: Mapping[str, Sequence[str]],
                value_shape: tuple[int, int] | None, events: bool,
                attrs: Mapping[str, Any]) -> None:
        n = len(trial_ids)
        f.attrs["dftseq_schema"] = S.SCHEMA
        for key, value in attrs.items():
            f.attrs[key] = value
        for key, attr in NAME_ATTRS.items():
            f.attrs[attr] = _str_list(names[key])
        f.attrs["n_checkpoints"] = 0
        scale = dims.root_scales(f, trial_ids, names)
        local = dims.group_scales(f, scale)  # the same coordinates in each data group

        trials = f["trials"]
        trials.attrs["description"] = "per-trial summaries, rewritten at every checkpoint"
        for name, (dtype, desc) in S.TRIAL_FIELDS.items():
            data = trial_ids if name == "index" else np.full(n, -1, dtype=dtype)
            # rewritten in place at every checkpoint: contiguous, unfiltered (crash safety)
            ds = trials.create_dataset(name, data=data.astype(dtype))
            ds.attrs.update(description=desc, long_name=name.replace("_", " "),
                            **({"units": TRIAL_UNITS[name]} if name in TRIAL_UNITS else {}))
            dims.attach(ds, [local["trials"]["trial"]])

        cps = f["checkpoints"]
        ds = _appendable(cps, "transition", (0,), "i8", 0, (S.CHECKPOINT_CHUNK,), -1)
        ds.attrs["description"] = "per-trial transition count at each checkpoint (x axis)"
        ds.attrs.update(units="transitions", long_name="transitions per trial")
        dims.attach(ds, [local["checkpoints"]["checkpoint"]])

        rows = S.chunk_rows(S.CHECKPOINT_CHUNK * 8, n)
        curves = f["curves"]
        cs = local["curves"]
        curves.attrs["description"] = "metrics per trial (axis 0) and checkpoint (axis 1)"
        for curve in S.CURVES:
            ds = _appendable(curves, curve.name, (n, 0), curve.dtype, 1,
                             (rows, S.CHECKPOINT_CHUNK), _fill(curve.dtype))
            ds.attrs.update(description=curve.description, long_name=curve.long_name,
                            dims="trial,checkpoint", **({"units": curve.unit} if curve.unit
                                                        else {}))
            dims.attach(ds, [cs["trial"], cs["checkpoint"]])
        d = len(names["decision_states"])
        ds = _appendable(curves, "margins", (n, 0, d), "f8", 1,
                         (S.chunk_rows(S.CHECKPOINT_CHUNK * d * 8, n), S.CHECKPOINT_CHUNK, d),
                         np.nan)
        ds.attrs.update(long_name="robustness margin",
                        description="robustness margin per decision state: value of the "
                        "correct choice minus the best wrong one", dims="trial,checkpoint,"
                        "decision_state", decision_state_names=_str_list(names["decision_states"]))
        dims.attach(ds, [cs["trial"], cs["checkpoint"], cs["decision_state"]])

        if value_shape is not None:
            s, k = value_shape
            ds = _appendable(f, "values", (n, 0, s, k), "f8", 1,
                             (S.chunk_rows(s * k * 8, n), 1, s, k), np.nan)
            ds.attrs.update(long_name="value",
                            description="value tables at checkpoints: T(s, s') for tlearn, "
                            "Q(s, b) for sarsa/qlambda", dims="trial,checkpoint,state,target",
                            state_names=_str_list(names["states"]),
                            target_names=_str_list(names["targets"]))
            dims.attach(ds, [scale[k] for k in ("trial", "checkpoint", "state", "target")])

        if events:
            ev = f.create_group("events")
            ds = _appendable(ev, "transitions", (0,), S.EVENT_DTYPE, 0, (S.EVENT_CHUNK,),
                             None, compressed=False)
            ds.attrs.update(description="one row per behavioural transition",
                            outcome_names=_str_list(S.OUTCOMES),
                            state_names=_str_list(names["states"]),
                            behaviour_names=_str_list(names["behaviours"]))
        fields = f.create_group(S.FIELDS_GROUP)
        fields.attrs["description"] = "neural-dynamics logs (filled by neural agents)"

    # ------------------------------------------------------------------- reopen
    @classmethod
    def reopen(cls, path: Path, lengths: Mapping[str, int]) -> RunWriter:
        """Open an existing file for appending, cut back to ``lengths`` (a resume point)."""
        f = h5py.File(path, "r+")
        try:
            # datasets created after the resume point (e.g. a first field log) go back to 0
            for name in cls(f).lengths():
                if name == "n_checkpoints":
                    continue
                ds = f[name]
                axis = _append_axis(ds)
                length = int(lengths.get(name, 0))
                if ds.shape[axis] != length:
                    shape = list(ds.shape)
                    shape[axis] = length
                    ds.resize(tuple(shape))
            f.attrs["n_checkpoints"] = int(lengths["n_checkpoints"])
            f.flush()
        except BaseException:
            f.close()
            raise
        return cls(f)

    # ------------------------------------------------------------------ appends
    def append_checkpoint(self, cp: CheckpointLike, trial_fields: Mapping[str, np.ndarray]) -> None:
        """Append one checkpoint's rows, rewrite the per-trial summaries, then flush."""
        c = self.n_checkpoints
        for ds, axis, attr in self._rows:
            self._grow(ds, axis, c, getattr(cp, attr))
        for name, values in trial_fields.items():
            self._trials[name][...] = np.asarray(values, dtype=np.int64)
        self.n_checkpoints = c + 1
        self.f.attrs["n_checkpoints"] = self.n_checkpoints
        self.f.flush()

    @staticmethod
    def _grow(ds: h5py.Dataset, axis: int, index: int, row: Any) -> None:
        shape = list(ds.shape)
        shape[axis] = index + 1
        ds.resize(tuple(shape))
        where: list[Any] = [slice(None)] * ds.ndim
        where[axis] = index
        ds[tuple(where)] = row

    def append_events(self, events: Mapping[str, np.ndarray] | np.ndarray) -> None:
        """Append transition events (a structured array or a dict of equal-length arrays)."""
        if "events/transitions" not in self.f:
            return
        rows = to_event_rows(events)
        if len(rows):
            ds = self.f["events/transitions"]
            start = ds.shape[0]
            ds.resize((start + len(rows),))
            ds[start:] = rows

    def append_series(self, name: str, data: np.ndarray, attrs: Mapping[str, Any] | None = None,
                      chunk_rows: int | None = None, group: str = S.FIELDS_GROUP) -> None:
        """Append rows (axis 0) to ``<group>/<name>`` (``fields/`` unless told), creating it
        on first use."""
        data = np.asarray(data)
        if data.ndim == 0:
            raise ValueError("a field series needs a leading time axis")
        path = f"{group}/{name}"
        if path not in self.f:
            row_bytes = max(int(np.prod(data.shape[1:], dtype=np.int64)) * data.itemsize, 1)
            rows = chunk_rows or S.chunk_rows(row_bytes, 4096)
            ds = _appendable(self.f, path, (0, *data.shape[1:]), data.dtype, 0,
                             (rows, *data.shape[1:]), None if data.dtype.kind == "V" else
                             _fill(data.dtype.str), compressed=False)
            for key, value in (attrs or {}).items():
                ds.attrs[key] = value
            self._appendable[path] = ds
        ds = self._appendable[path]
        start = ds.shape[0]
        ds.resize((start + len(data), *ds.shape[1:]))
        ds[start:] = data

    def label_field_log(self, root: str) -> None:
        """Dimension scales for the field log just written under ``root`` (see ``dims``)."""
        group = self.f.get(root)
        if isinstance(group, h5py.Group):
            dims.label_field_log(group)  # may add a growing scale (``attempt``): register it
            group.visititems(lambda _, obj: self._register(obj.name.lstrip("/"), obj))

    def set_attrs(self, path: str, attrs: Mapping[str, Any]) -> None:
        """Set attributes on a group or dataset (created as a group if missing)."""
        obj = self.f.require_group(path) if path not in self.f else self.f[path]
        for key, value in attrs.items():
            obj.attrs[key] = value

    # ------------------------------------------------------------------- status
    def lengths(self) -> dict[str, int]:
        """Length of every appendable dataset along its growing axis (a resume point)."""
        out: dict[str, int] = {"n_checkpoints": self.n_checkpoints}
        for name, ds in self._appendable.items():
            out[name] = int(ds.shape[_append_axis(ds)])
        return out

    def flush(self) -> None:
        self.f.flush()

    def close(self) -> None:
        """Flush and close; the file is closed even when the flush fails (disk full), and
        the first error is raised after that."""
        if not self.f.id.valid:
            return
        error: OSError | None = None
        try:
            self.f.flush()
        except OSError as exc:
            error = exc
        if error is not None:
            release(self.f)
            raise error
        try:
            self.f.close()
        except OSError as exc:
            release(self.f)
            raise exc from None

    def __enter__(self) -> RunWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def release(f: h5py.File) -> None:
    """Close ``f`` and every HDF5 object still open in it, whatever fails (a write cut
    short by a full disk): nothing of that file stays in the HDF5 library's state, so the
    next file this process writes (the next sweep cell on the same worker) starts clean."""
    fid = f.id
    for types in (h5py.h5f.OBJ_LOCAL | ~h5py.h5f.OBJ_FILE, h5py.h5f.OBJ_LOCAL | h5py.h5f.OBJ_FILE):
        with contextlib.suppress(Exception):
            if fid.valid:
                fid._close_open_objects(types)
    with contextlib.suppress(Exception):
        f.close()


def _append_axis(ds: h5py.Dataset) -> int:
    return list(ds.maxshape).index(None)


def to_event_rows(events: Mapping[str, np.ndarray] | np.ndarray) -> np.ndarray:
    """Events as rows of :data:`schema.EVENT_DTYPE`; missing columns are -1."""
    if isinstance(events, np.ndarray) and events.dtype.names:
        columns = {k: events[k] for k in events.dtype.names}
    else:
        columns = dict(events)
    n = len(next(iter(columns.values()))) if columns else 0
    rows = np.full(n, -1, dtype=S.EVENT_DTYPE) if n else np.zeros(0, S.EVENT_DTYPE)
    for key in S.EVENT_DTYPE.names:
        if key in columns:
            rows[key] = np.asarray(columns[key])
    return rows


def json_attr(obj: Any) -> str:
    """A JSON string for a root attribute."""
    return json.dumps(obj, sort_keys=True)


def _h5_teardown_error(exc: BaseException | None, where: object) -> bool:
    """h5py failing to release an object of a file whose last write failed (disk full)."""
    return (isinstance(exc, RuntimeError | OSError) and "errno = " in str(exc)
            and "h5py" in repr(where))


def quiet_h5_teardown() -> None:
    """After a failed write, keep h5py's complaints about releasing that file's objects
    (printed from ``__dealloc__``, long after the error was reported) off stderr."""
    import sys

    if getattr(sys.unraisablehook, "_dftseq", False):
        return
    unraisable, excepthook = sys.unraisablehook, sys.excepthook

    def on_unraisable(info: Any) -> None:
        if not _h5_teardown_error(info.exc_value, info.object):
            unraisable(info)

    def on_exception(kind: Any, value: BaseException, tb: Any) -> None:
        import traceback

        if not _h5_teardown_error(value, traceback.extract_tb(tb)):
            excepthook(kind, value, tb)

    on_unraisable._dftseq = True  # type: ignore[attr-defined]
    sys.unraisablehook, sys.excepthook = on_unraisable, on_exception
