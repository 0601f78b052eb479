"""Properties of the ``data.h5`` writer and reader (``record.writer``, ``record.reader``,
``record.integrity``; hypothesis, the conftest profile: fixed examples, no deadline).

Any run layout (trial ids, name lists, with or without values and events) and any
sequence of checkpoints written with :class:`RunWriter` reads back exactly (in the
file's dtypes), verifies, and gives the progress the checkpoints hold; a reopen at any
earlier resume point reads as the run up to that point; appended series and events
are the concatenation of what was appended; the domain check refuses exactly the
values outside a domain, naming the first one."""

from __future__ import annotations

import json
import tempfile
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dftseq.errors import UserError
from dftseq.record import integrity as I
from dftseq.record import manifest as M
from dftseq.record import schema as S
from dftseq.record.reader import (
    expected_checkpoints,
    read_events,
    read_run,
    recorded_result,
    verify_run,
)
from dftseq.record.writer import RunWriter, to_event_rows

name_text = st.text(st.characters(categories=("L", "N"), include_characters="_-. "),
                    min_size=1, max_size=6)


@dataclass
class _CP:
    transition: int
    policy_correctness: np.ndarray
    margins: np.ndarray
    cumulative_reward: np.ndarray
    epsilon: np.ndarray
    episodes: np.ndarray
    time_steps: np.ndarray
    values: np.ndarray


@st.composite
def layouts(draw):
    n = draw(st.integers(1, 4))
    ids = draw(st.lists(st.integers(0, 10 ** 6), min_size=n, max_size=n, unique=True))
    names = {key: draw(st.lists(name_text, min_size=lo, max_size=3))
             for key, lo in (("states", 1), ("targets", 1), ("behaviours", 1),
                             ("decision_states", 1), ("sequence", 0))}
    with_values = draw(st.booleans())
    events = draw(st.booleans())
    c = draw(st.integers(0, 4))
    steps = draw(st.lists(st.integers(1, 50), min_size=c, max_size=c))
    transitions = np.cumsum([0, *steps])[1:] - steps[0] if c else np.zeros(0, np.int64)
    s, k, d = len(names["states"]), len(names["targets"]), len(names["decision_states"])
    seed = draw(st.integers(0, 2 ** 32 - 1))
    rng = np.random.default_rng(seed)
    cps = []
    trial_fields = []
    for t in transitions:
        cps.append(_CP(
            transition=int(t),
            policy_correctness=rng.integers(0, 5, n) / 4,
            margins=rng.normal(size=(n, d)),
            cumulative_reward=rng.normal(size=n) * 10,
            epsilon=rng.random(n),
            episodes=rng.integers(0, 100, n),
            time_steps=rng.integers(0, 10 ** 6, n),
            values=rng.normal(size=(n, s, k)),
        ))
        trial_fields.append({name: rng.integers(-1, 10 ** 4, n) for name in S.TRIAL_FIELDS
                             if name != "index"})
    return ids, names, (s, k) if with_values else None, events, cps, trial_fields


def _manifest(run: Path) -> None:
    (run / M.FILENAME).write_text(json.dumps({"schema": M.SCHEMA, "run_id": "p",
                                              "status": "interrupted"}))


def _write(run: Path, layout) -> None:
    ids, names, value_shape, events, cps, trial_fields = layout
    run.mkdir()
    _manifest(run)
    with RunWriter.create(run / S.FILENAME, trial_ids=np.array(ids), names=names,
                          value_shape=value_shape, events=events, attrs={"k": 1}) as w:
        for cp, fields in zip(cps, trial_fields, strict=True):
            w.append_checkpoint(cp, fields)


def _check_prefix(run: Path, layout, c: int) -> None:
    """``run`` reads as the first ``c`` checkpoints of ``layout``."""
    ids, names, value_shape, events, cps, trial_fields = layout
    rec = read_run(run)
    assert rec.trial_index.tolist() == ids and rec.n_trials == len(ids)
    assert rec.names == names and rec.attrs["k"] == 1
    assert rec.n_checkpoints == c == rec.attrs["n_checkpoints"]
    assert rec.transitions.tolist() == [cp.transition for cp in cps[:c]]
    for curve in S.CURVES:
        got = rec.curves[curve.name]
        assert got.dtype == np.dtype(curve.dtype) and got.shape == (len(ids), c)
        want = np.array([getattr(cp, curve.name) for cp in cps[:c]],
                        dtype=curve.dtype).reshape(c, len(ids)).T
        np.testing.assert_array_equal(got, want)
    d = len(names["decision_states"])
    want = np.array([cp.margins for cp in cps[:c]]).reshape(c, len(ids), d)
    np.testing.assert_array_equal(rec.margins, want.transpose(1, 0, 2))
    if value_shape is None:
        assert rec.values is None
    else:
        want = np.array([cp.values for cp in cps[:c]]).reshape(c, len(ids), *value_shape)
        np.testing.assert_array_equal(rec.values, want.transpose(1, 0, 2, 3))
        if c:
            np.testing.assert_array_equal(rec.final_values(), cps[c - 1].values)
    assert verify_run(run) == c
    progress, result = recorded_result(run)
    assert progress == {"transitions_done": cps[c - 1].transition if c else 0,
                        "checkpoints": c}
    assert (result is None) == (c == 0)
    assert (read_events(run) is None) != events


@settings(max_examples=12)
@given(layouts())
def test_any_run_reads_back_exactly(layout):
    ids, names, value_shape, events, cps, trial_fields = layout
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        _write(run, layout)
        _check_prefix(run, layout, len(cps))
        rec = read_run(run)
        last = trial_fields[-1] if trial_fields else {}
        for name in S.TRIAL_FIELDS:
            if name == "index":
                continue
            want = last.get(name, np.full(len(ids), -1))
            assert rec.trials[name].tolist() == list(want)
        with h5py.File(run / S.FILENAME) as f:
            lengths = RunWriter(f).lengths()
        c = len(cps)
        assert lengths["n_checkpoints"] == lengths["checkpoints/transition"] == c
        assert all(lengths[f"curves/{curve.name}"] == c for curve in S.CURVES)
        assert lengths["curves/margins"] == c
        assert ("values" in lengths) == (value_shape is not None)
        assert ("events/transitions" in lengths) == events


@settings(max_examples=10)
@given(layouts(), st.data())
def test_a_reopen_at_any_resume_point_reads_as_the_run_up_to_it(layout, data):
    ids, names, value_shape, events, cps, trial_fields = layout
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        run.mkdir()
        _manifest(run)
        points = []
        with RunWriter.create(run / S.FILENAME, trial_ids=np.array(ids), names=names,
                              value_shape=value_shape, events=events, attrs={"k": 1}) as w:
            points.append(w.lengths())
            for cp, fields in zip(cps, trial_fields, strict=True):
                w.append_checkpoint(cp, fields)
                w.append_series("x", np.full((2, 3), cp.transition, dtype=np.float64))
                points.append(w.lengths())
        c = data.draw(st.integers(0, len(cps)), label="resume at")
        with RunWriter.reopen(run / S.FILENAME, points[c]) as w:
            assert w.lengths() == {**points[c], **({"fields/x": 0} if c == 0 and cps
                                                  else {})}
        _check_prefix(run, layout, c)
        with h5py.File(run / S.FILENAME) as f:
            if cps:
                assert f["fields/x"].shape == (2 * c, 3)
                assert f["fields/x"][()].tolist() == [[cp.transition] * 3 for cp in cps[:c]
                                                      for _ in range(2)]


event_columns = st.dictionaries(st.sampled_from(S.EVENT_DTYPE.names),
                                st.just(None), max_size=len(S.EVENT_DTYPE.names))


@settings(max_examples=25)
@given(event_columns, st.integers(0, 6), st.integers(0, 2 ** 32 - 1))
def test_event_rows_keep_every_given_column_and_fill_the_rest(keys, n, seed):
    rng = np.random.default_rng(seed)
    columns = {k: rng.integers(0, 100, n) for k in keys}
    rows = to_event_rows(columns)
    assert rows.dtype == S.EVENT_DTYPE
    assert len(rows) == (n if columns else 0)
    for k in S.EVENT_DTYPE.names:
        want = columns[k] if k in columns else np.full(len(rows), -1)
        np.testing.assert_array_equal(rows[k], np.asarray(want).astype(S.EVENT_DTYPE[k]))
    again = to_event_rows(rows)  # a structured array: the same rows
    np.testing.assert_array_equal(again, rows)


@settings(max_examples=10)
@given(st.lists(st.integers(0, 5), max_size=5), st.integers(1, 3), st.integers(0, 2 ** 32 - 1))
def test_appended_events_and_series_are_the_concatenation(sizes, width, seed):
    rng = np.random.default_rng(seed)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / S.FILENAME
        with RunWriter.create(path, trial_ids=np.arange(2), names={
                "states": ["a"], "targets": ["a"], "behaviours": ["b"],
                "decision_states": ["a"], "sequence": ["b"]}, value_shape=None,
                events=True, attrs={}) as w:
            evs, series = [], []
            for n in sizes:
                ev = {"trial": rng.integers(0, 2, n), "reward": rng.random(n)}
                w.append_events(ev)
                evs.append(to_event_rows(ev))
                part = rng.normal(size=(n, width))
                w.append_series("s", part, chunk_rows=2)
                series.append(part)
                assert w.lengths()["events/transitions"] == sum(len(e) for e in evs)
                assert w.lengths()["fields/s"] == sum(len(p) for p in series)
        with h5py.File(path) as f:
            want = np.concatenate(evs) if evs else np.zeros(0, S.EVENT_DTYPE)
            np.testing.assert_array_equal(f["events/transitions"][()], want)
            if sizes:
                np.testing.assert_array_equal(f["fields/s"][()], np.concatenate(series))
                assert f["fields/s"].chunks == (2, width)
            else:
                assert "fields/s" not in f


@settings(max_examples=40)
@given(st.sampled_from(sorted(I.DOMAINS)),
       st.lists(st.one_of(st.floats(-3, 3), st.sampled_from([np.nan, np.inf, -np.inf, 0.0,
                                                             1.0, -1.0])),
                min_size=1, max_size=8))
def test_the_domain_check_refuses_exactly_the_values_outside(name, items):
    domain = I.DOMAINS[name]
    data = np.array(items, dtype=np.float64)
    bad = [i for i, v in enumerate(items)
           if v != v or v in (np.inf, -np.inf)
           or (domain.low is not None and v < domain.low)
           or (domain.high is not None and v > domain.high)]
    p = Path("x.h5")
    if not bad:
        assert I.check_domain(p, name, data) is data
        return
    with pytest.raises(UserError) as info:
        I.check_domain(p, name, data)
    first = items[bad[0]]
    assert info.value.message == (f"{p}: damaged: {name} holds {float(first)!r} at "
                                  f"[{bad[0]}], expected {domain.describe()} "
                                  f"({len(bad)} such value(s))")


@given(st.integers(0, 200), st.integers(1, 60))
def test_expected_checkpoints_count_zero_every_multiple_and_the_end(total, every):
    points = {0, *range(every, total + 1, every), total}
    assert expected_checkpoints({"transitions": total, "checkpoint_every": every}) == len(points)
