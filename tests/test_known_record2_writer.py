"""Known answers for ``record.writer``: the attributes a user sees with h5dump/xarray,
chunk shapes by hand from ``MAX_CHUNK_BYTES``, the event log's layout, series and their
fill values, reopen, set_attrs, and close when the flush or the close fails."""

from __future__ import annotations

import errno

import h5py
import numpy as np
import pytest

from dftseq.record import schema as S
from dftseq.record import writer as W
from dftseq.record.writer import RunWriter

NAMES = {"states": ["s0", "s1", "s2"], "targets": ["t0", "t1"], "behaviours": ["b0", "b1"],
         "decision_states": ["d0", "d1"], "sequence": ["b1", "b0"]}


def _create(path, n=2, value_shape=(3, 2), events=True, names=NAMES, attrs=None):
    return RunWriter.create(path, trial_ids=np.arange(n) + 5, names=names,
                            value_shape=value_shape, events=events, attrs=attrs or {})


def _text(values):
    return [v.decode() if isinstance(v, bytes) else v for v in np.asarray(values).tolist()]


def test_every_group_and_dataset_describes_itself(tmp_path):
    with _create(tmp_path / "d.h5", attrs={"run_id": "r", "n": 3}) as w:
        f = w.f
        assert w.n_trials == 2 and w.n_checkpoints == 0
        assert f.libver == ("earliest", "v110")  # readable by HDF5 1.10 tools
        assert f.attrs["dftseq_schema"] == S.SCHEMA and f.attrs["n_checkpoints"] == 0
        assert f.attrs["run_id"] == "r" and f.attrs["n"] == 3
        for key, attr in (("states", "state_names"), ("targets", "target_names"),
                          ("behaviours", "behaviour_names"),
                          ("decision_states", "decision_state_names"),
                          ("sequence", "sequence")):
            assert _text(f.attrs[attr]) == NAMES[key]
            assert h5py.check_string_dtype(f.attrs[attr].dtype) is not None
        assert f["trials"].attrs["description"] == ("per-trial summaries, rewritten at every "
                                                    "checkpoint")
        for name, (dtype, desc) in S.TRIAL_FIELDS.items():
            ds = f[f"trials/{name}"]
            assert ds.dtype == np.dtype(dtype) and ds.shape == (2,)
            assert ds.attrs["description"] == desc
            assert ds.attrs["long_name"] == name.replace("_", " ")
            assert ds.attrs.get("units") == W.TRIAL_UNITS.get(name)
            assert ds[()].tolist() == ([5, 6] if name == "index" else [-1, -1])
            assert [d.label for d in ds.dims] == ["trial"]
        assert W.TRIAL_UNITS == {"discovery_transition": "transitions",
                                 "convergence_transition": "transitions",
                                 "discovery_time_step": "time steps"}
        t = f["checkpoints/transition"]
        assert dict(t.attrs.items()).keys() >= {"description", "units", "long_name"}
        assert t.attrs["description"] == ("per-trial transition count at each checkpoint "
                                          "(x axis)")
        assert t.attrs["units"] == "transitions"
        assert t.attrs["long_name"] == "transitions per trial"
        assert t.dtype == np.int64 and t.fillvalue == -1 and t.chunks == (1,)
        assert t.maxshape == (None,) and t.compression == "gzip" and t.fletcher32
        assert [d.label for d in t.dims] == ["checkpoint"]
        assert f["curves"].attrs["description"] == ("metrics per trial (axis 0) and checkpoint "
                                                    "(axis 1)")
        for curve in S.CURVES:
            ds = f[f"curves/{curve.name}"]
            assert ds.dtype == np.dtype(curve.dtype) and ds.shape == (2, 0)
            assert ds.attrs["description"] == curve.description
            assert ds.attrs["long_name"] == curve.long_name
            assert ds.attrs["dims"] == "trial,checkpoint"
            assert ds.attrs.get("units") == (curve.unit or None)
            assert [d.label for d in ds.dims] == ["trial", "checkpoint"]
        m = f["curves/margins"]
        assert m.dtype == np.float64 and m.shape == (2, 0, 2) and m.maxshape == (2, None, 2)
        assert np.isnan(m.fillvalue) and m.fletcher32 and m.compression == "gzip"
        assert m.attrs["long_name"] == "robustness margin"
        assert m.attrs["description"] == ("robustness margin per decision state: value of the "
                                          "correct choice minus the best wrong one")
        assert m.attrs["dims"] == "trial,checkpoint,decision_state"
        assert _text(m.attrs["decision_state_names"]) == ["d0", "d1"]
        assert [d.label for d in m.dims] == ["trial", "checkpoint", "decision_state"]
        v = f["values"]
        assert v.dtype == np.float64 and v.shape == (2, 0, 3, 2)
        assert v.maxshape == (2, None, 3, 2) and np.isnan(v.fillvalue) and v.fletcher32
        assert v.attrs["long_name"] == "value"
        assert v.attrs["description"] == ("value tables at checkpoints: T(s, s') for tlearn, "
                                          "Q(s, b) for sarsa/qlambda")
        assert v.attrs["dims"] == "trial,checkpoint,state,target"
        assert _text(v.attrs["state_names"]) == NAMES["states"]
        assert _text(v.attrs["target_names"]) == NAMES["targets"]
        e = f["events/transitions"]
        assert e.dtype == S.EVENT_DTYPE and e.shape == (0,) and e.maxshape == (None,)
        assert e.chunks == (S.EVENT_CHUNK,) and e.compression is None and e.fletcher32
        assert e.attrs["description"] == "one row per behavioural transition"
        assert _text(e.attrs["outcome_names"]) == list(S.OUTCOMES)
        assert _text(e.attrs["state_names"]) == NAMES["states"]
        assert _text(e.attrs["behaviour_names"]) == NAMES["behaviours"]
        assert f[S.FIELDS_GROUP].attrs["description"] == ("neural-dynamics logs (filled by "
                                                          "neural agents)")
        assert set(f) >= {"trials", "checkpoints", "curves", "values", "events", "fields"}


def test_chunks_stay_under_the_chunk_limit_for_many_trials(tmp_path):
    """``MAX_CHUNK_BYTES`` (256 KiB) over the row bytes: curves 8 B per trial and checkpoint,
    margins 8 B per decision state, values 8 B per (state, target) cell."""
    n = 40_000
    names = {**NAMES, "decision_states": ["d0", "d1", "d2"]}
    with _create(tmp_path / "big.h5", n=n, value_shape=(3, 2), events=False,
                 names=names) as w:
        f = w.f
        assert 256 * 1024 // 8 == 32768 < n
        for curve in S.CURVES:
            assert f[f"curves/{curve.name}"].chunks == (32768, 1)
        assert f["curves/margins"].chunks == (256 * 1024 // 24, 1, 3)
        assert f["values"].chunks == (256 * 1024 // 48, 1, 3, 2)
        assert "events" not in f


def test_a_float_curve_fills_with_nan_and_a_count_with_minus_one():
    assert np.isnan(W._fill("f4")) and np.isnan(W._fill("f8"))
    assert W._fill("i8") == -1 and W._fill("u1") == -1 and W._fill("<i4") == -1


def test_series_chunks_fill_values_and_a_structured_series(tmp_path):
    with _create(tmp_path / "s.h5", events=False) as w:
        w.append_series("wide", np.zeros((2, 100)))  # 800 B per row
        w.append_series("flat", np.arange(3, dtype=np.int32))  # 4 B per row
        rec = np.zeros(2, dtype=[("a", "i4"), ("b", "f8")])
        rec["a"] = [1, 2]
        w.append_series("rec", rec, attrs={"unit": "x", "n": 2})
        w.append_series("other", np.ones((1, 2)), group="timeline", chunk_rows=7)
        f = w.f
        assert f["fields/wide"].chunks == (256 * 1024 // 800, 100)
        assert f["fields/flat"].chunks == (4096,) and f["fields/flat"].fillvalue == -1
        assert np.isnan(f["fields/wide"].fillvalue)
        assert f["fields/rec"][()].tolist() == [(1, 0.0), (2, 0.0)]
        assert f["fields/rec"].attrs["unit"] == "x" and f["fields/rec"].attrs["n"] == 2
        assert f["fields/rec"].chunks == (256 * 1024 // 12 if 256 * 1024 // 12 < 4096
                                          else 4096,)
        assert f["timeline/other"].chunks == (7, 2) and "fields/other" not in f
        assert f["timeline/other"].compression is None and f["timeline/other"].fletcher32
        assert f["fields/wide"].maxshape == (None, 100)
        lengths = w.lengths()
        assert lengths["fields/wide"] == 2 and lengths["fields/flat"] == 3
        assert lengths["fields/rec"] == 2 and lengths["timeline/other"] == 1
        w.append_series("flat", np.array([7], dtype=np.int32))
        assert f["fields/flat"][()].tolist() == [0, 1, 2, 7]


def test_append_events_without_an_event_log_is_a_no_op(tmp_path):
    with _create(tmp_path / "e.h5", events=False) as w:
        w.append_events({"trial": np.array([1])})
        assert "events" not in w.f and "events/transitions" not in w.lengths()


def test_append_checkpoint_writes_counts_as_int64_and_flushes(tmp_path, monkeypatch):
    from types import SimpleNamespace

    path = tmp_path / "c.h5"
    flushed = []
    with _create(path, events=False) as w:
        monkeypatch.setattr(w.f, "flush", lambda: flushed.append(w.f.attrs["n_checkpoints"]))
        cp = SimpleNamespace(transition=0, policy_correctness=[0.5, 1.0], margins=[[1, 2]] * 2,
                             cumulative_reward=[1, 2], epsilon=[0.5, 0.5], episodes=[1, 2],
                             time_steps=[3, 4], values=np.ones((2, 3, 2)))
        w.append_checkpoint(cp, {"discovery_transition": [2.9, 3]})
        assert flushed == [1] and w.n_checkpoints == 1
        assert w.f["trials/discovery_transition"][()].tolist() == [2, 3]
        for name in ("checkpoint", "curves/checkpoint", "checkpoints/checkpoint"):
            assert w.f[name][()].tolist() == [0]
        cp.transition = 5
        w.append_checkpoint(cp, {})
        assert flushed == [1, 2]
        assert w.f["checkpoints/transition"][()].tolist() == [0, 5]
        assert w.f["checkpoint"][()].tolist() == [0, 5]
        assert w.f["curves/margins"][()].tolist() == [[[1, 2]] * 2] * 2
        monkeypatch.undo()


def test_reopen_cuts_every_growing_dataset_back(tmp_path):
    from types import SimpleNamespace

    path = tmp_path / "r.h5"
    cp = SimpleNamespace(transition=0, policy_correctness=[0.5, 1.0], margins=[[1, 2]] * 2,
                         cumulative_reward=[1, 2], epsilon=[0.5, 0.5], episodes=[1, 2],
                         time_steps=[3, 4], values=np.ones((2, 3, 2)))
    with _create(path) as w:
        w.append_checkpoint(cp, {})
        point = w.lengths()
        cp.transition = 3
        w.append_checkpoint(cp, {})
        w.append_events({"trial": np.array([0, 1, 0])})
        w.append_series("u", np.zeros((4, 2)))
    assert point["events/transitions"] == 0 and "fields/u" not in point
    with RunWriter.reopen(path, point) as w:
        assert w.n_checkpoints == 1 and w.f.attrs["n_checkpoints"] == 1
        assert w.f["curves/epsilon"].shape == (2, 1) and w.f["values"].shape == (2, 1, 3, 2)
        assert w.f["checkpoint"].shape == (1,) and w.f["curves/checkpoint"].shape == (1,)
        assert w.f["fields/u"].shape == (0, 2) and w.f["events/transitions"].shape == (0,)
        assert w.lengths() == {**point, "fields/u": 0}
    with h5py.File(path) as f:
        assert f.attrs["n_checkpoints"] == 1 and f["checkpoints/transition"][()].tolist() == [0]


def test_reopen_of_a_file_that_is_no_run_closes_it(tmp_path):
    path = tmp_path / "x.h5"
    with h5py.File(path, "w") as f:
        f.attrs["n_checkpoints"] = 0
    with pytest.raises(KeyError):
        RunWriter.reopen(path, {"n_checkpoints": 0})
    with h5py.File(path, "w") as f:  # the file was closed: it can be opened for writing
        f.attrs["ok"] = 1


def test_create_removes_nothing_and_closes_on_a_layout_error(tmp_path):
    path = tmp_path / "bad.h5"
    with pytest.raises(KeyError):
        RunWriter.create(path, trial_ids=np.arange(2), names={"states": ["a"]},
                         value_shape=None, events=False, attrs={})
    with h5py.File(path, "w") as f:  # closed: writable again
        f.attrs["ok"] = 1


def test_set_attrs_on_a_dataset_an_existing_group_and_a_new_group(tmp_path):
    with _create(tmp_path / "a.h5", events=False) as w:
        w.set_attrs("curves/epsilon", {"note": "n"})
        w.set_attrs("curves", {"g": 1, "h": "x"})
        w.set_attrs("fields/new/deeper", {"k": 2})
        assert w.f["curves/epsilon"].attrs["note"] == "n"
        assert w.f["curves"].attrs["g"] == 1 and w.f["curves"].attrs["h"] == "x"
        assert isinstance(w.f["fields/new/deeper"], h5py.Group)
        assert w.f["fields/new/deeper"].attrs["k"] == 2
        assert isinstance(w.f["curves/epsilon"], h5py.Dataset)


def test_label_field_log_registers_the_attempt_scale(tmp_path):
    with _create(tmp_path / "l.h5", events=False) as w:
        w.append_series("time", np.arange(3.0))
        w.append_series("timeline/trial", np.arange(4))
        w.label_field_log("fields")
        assert w.lengths()["fields/attempt"] == 4
        w.label_field_log("nothing/here")  # no such group: nothing
        assert "nothing" not in w.f


def test_close_raises_a_close_error_after_releasing(tmp_path, monkeypatch):
    w = _create(tmp_path / "c.h5", events=False)
    released = []
    real_close = w.f.close

    def fail():
        raise OSError(errno.EIO, "close failed")

    monkeypatch.setattr(w.f, "close", fail)
    monkeypatch.setattr(W, "release", lambda f: (released.append(f), real_close()))
    with pytest.raises(OSError, match="close failed") as info:
        w.close()
    assert released == [w.f] and info.value.__cause__ is None
    assert info.value.__suppress_context__


def test_close_of_a_healthy_file_releases_nothing(tmp_path, monkeypatch):
    w = _create(tmp_path / "ok.h5", events=False)
    monkeypatch.setattr(W, "release", lambda f: pytest.fail("released"))
    w.close()
    assert not w.f.id.valid


def test_release_closes_a_file_whose_objects_are_open(tmp_path):
    f = h5py.File(tmp_path / "o.h5", "w")
    ds = f.create_dataset("a", data=np.arange(3))
    g = f.create_group("g")
    W.release(f)
    assert not f.id.valid and not ds.id.valid and not g.id.valid
    W.release(f)  # a closed file: nothing to do, no error
    with h5py.File(tmp_path / "o.h5", "w") as again:
        again["b"] = 1


def test_json_attr_is_sorted_compact_json():
    assert W.json_attr({"z": [1, {"b": None, "a": 1.5}], "a": "é"}) == (
        '{"a": "\\u00e9", "z": [1, {"a": 1.5, "b": null}]}')


def test_h5_teardown_errors_are_told_from_others():
    assert W._h5_teardown_error(RuntimeError("Can't decrement id (errno = 28)"),
                                "<h5py._objects.ObjectID>")
    assert W._h5_teardown_error(OSError("x errno = 5"), "in h5py/_objects.pyx")
    assert not W._h5_teardown_error(ValueError("errno = 5"), "h5py")
    assert not W._h5_teardown_error(OSError("errno 5"), "h5py")
    assert not W._h5_teardown_error(OSError("errno = 5"), "numpy")
    assert not W._h5_teardown_error(None, "h5py")


def test_release_closes_the_objects_and_the_file_when_close_fails(tmp_path):
    from types import SimpleNamespace

    f = h5py.File(tmp_path / "c.h5", "w")
    ds = f.create_dataset("a", data=np.arange(3))
    g = f.create_group("g")
    closes = []

    def failing_close():
        closes.append(1)
        raise OSError(errno.ENOSPC, "full")

    W.release(SimpleNamespace(id=f.id, close=failing_close))  # no error escapes
    assert closes == [1] and not ds.id.valid and not g.id.valid and not f.id.valid

    def refuse(types):
        raise RuntimeError("cannot close")

    closed = []
    W.release(SimpleNamespace(id=SimpleNamespace(valid=True, _close_open_objects=refuse),
                              close=lambda: closed.append(1)))
    assert closed == [1]


def test_quiet_excepthook_passes_other_errors_on_unchanged(monkeypatch):
    import sys
    import traceback

    seen = []
    monkeypatch.setattr(sys, "unraisablehook", lambda info: seen.append(("u", info)))
    monkeypatch.setattr(sys, "excepthook", lambda k, v, tb: seen.append(("e", k, v, tb)))
    W.quiet_h5_teardown()
    namespace = {}
    exec(compile("def release():\n    raise RuntimeError('Can\\'t decrement id ref count "
                 "(errno = 28)')\n", "h5py/_objects.pyx", "exec"), namespace)
    try:
        namespace["release"]()
    except RuntimeError as exc:
        h5_error, h5_tb = exc, exc.__traceback__
    assert "h5py" in repr(traceback.extract_tb(h5_tb))
    sys.excepthook(RuntimeError, h5_error, h5_tb)
    assert seen == []  # h5py's release error after a failed write: kept off stderr
    sys.excepthook(RuntimeError, h5_error, None)  # no h5py frame: shown
    assert seen == [("e", RuntimeError, h5_error, None)]
    try:
        raise OSError("errno = 5")
    except OSError as exc:
        other, tb = exc, exc.__traceback__
    sys.excepthook(OSError, other, tb)
    assert seen[-1] == ("e", OSError, other, tb)


def test_label_field_log_registers_under_a_root_whose_name_starts_with_x(tmp_path):
    with _create(tmp_path / "x.h5", events=False) as w:
        w.append_series("time", np.arange(2.0), group="Xlog")
        w.append_series("timeline/trial", np.arange(3), group="Xlog")
        w.label_field_log("Xlog")
        assert w.lengths()["Xlog/attempt"] == 3 and "log/attempt" not in w.lengths()


def test_a_series_without_a_time_axis_is_refused_with_its_message(tmp_path):
    with _create(tmp_path / "t.h5", events=False) as w, pytest.raises(ValueError) as info:
        w.append_series("v", np.float64(1))
    assert str(info.value) == "a field series needs a leading time axis"
