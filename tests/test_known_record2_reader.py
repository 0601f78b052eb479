"""Known answers for ``record.reader``, ``record.integrity`` and ``record.labelled``:
reading a file a writer holds (the unlocked open and its retries), every refusal's text,
the recorded result's inputs by hand, and the labelled views of older and partial files."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import h5py
import numpy as np
import pytest

from dftseq.errors import UserError
from dftseq.record import integrity as I
from dftseq.record import manifest as M
from dftseq.record import reader as R
from dftseq.record import schema as S
from dftseq.record.writer import RunWriter

NAMES = {"states": ["s0", "s1"], "targets": ["t0", "t1", "t2"], "behaviours": ["b0"],
         "decision_states": ["d0"], "sequence": ["b0"]}


def _cp(k: int, transition: int, pc=(0.5, 1.0)):
    return SimpleNamespace(transition=transition, policy_correctness=np.array(pc),
                           margins=np.array([[k], [-k]], dtype=float),
                           cumulative_reward=np.array([k, 2.0 * k]),
                           epsilon=np.array([0.5, 0.25]), episodes=np.array([k, 0]),
                           time_steps=np.array([transition, 2 * transition]),
                           values=np.full((2, 2, 3), float(k)))


def _run(tmp_path: Path, transitions=(0, 10, 20), manifest=None, fields=None, pcs=None) -> Path:
    run = tmp_path / "run"
    run.mkdir()
    data = {"schema": M.SCHEMA, "run_id": "r7", "status": "interrupted"}
    data.update(manifest or {})
    (run / M.FILENAME).write_text(json.dumps(data))
    with RunWriter.create(run / S.FILENAME, trial_ids=np.array([2, 3]), names=NAMES,
                          value_shape=(2, 3), events=False, attrs={}) as w:
        for k, t in enumerate(transitions):
            w.append_checkpoint(_cp(k, t, pcs[k] if pcs else (0.5, 1.0)),
                                fields[k] if fields else {})
    return run


# ----------------------------------------------------------- a file being written


def _locked_open(monkeypatch, fail_unlocked=None):
    """h5py.File as if another process held the file's lock: the first open fails,
    the unlocked one opens (or fails with ``fail_unlocked``)."""
    real = h5py.File
    calls = []

    def fake(path, mode="r", **kw):
        calls.append(kw.get("locking"))
        if kw.get("locking") is None:
            raise OSError("Unable to open file (unable to lock file, errno = 11, error "
                          "message = 'Resource temporarily unavailable')")
        if fail_unlocked is not None:
            raise fail_unlocked
        return real(path, mode, **kw)

    monkeypatch.setattr(R.h5py, "File", fake)
    return calls


def test_a_locked_file_is_read_unlocked(tmp_path, monkeypatch):
    run = _run(tmp_path)
    calls = _locked_open(monkeypatch)
    rec = R.read_run(run)
    assert rec.transitions.tolist() == [0, 10, 20] and calls == [None, False]


def test_a_live_read_retries_while_the_writer_is_mid_flush(tmp_path, monkeypatch):
    run = _run(tmp_path)
    _locked_open(monkeypatch)
    real, tries, sleeps = R._read, [], []
    monkeypatch.setattr(R.time, "sleep", sleeps.append)

    def flaky(*args):
        tries.append(1)
        if len(tries) < 3:
            raise UserError("mid-flush")
        return real(*args)

    monkeypatch.setattr(R, "_read", flaky)
    assert R.read_run(run).n_checkpoints == 3
    assert len(tries) == 3 and sleeps == [0.1, 0.1]
    tries.clear()
    sleeps.clear()

    def broken(*args):
        tries.append(1)
        raise UserError(f"damaged {len(tries)}")

    monkeypatch.setattr(R, "_read", broken)
    with pytest.raises(UserError, match="damaged 20$"):
        R.read_run(run)
    assert len(tries) == R.LIVE_ATTEMPTS == 20 and sleeps == [R.LIVE_RETRY_S] * 19
    assert R.LIVE_RETRY_S == 0.1


def test_a_locked_read_of_a_finished_file_does_not_retry(tmp_path, monkeypatch):
    run = _run(tmp_path)
    tries, sleeps = [], []
    monkeypatch.setattr(R.time, "sleep", sleeps.append)

    def broken(*args):
        tries.append(1)
        raise UserError("damaged")

    monkeypatch.setattr(R, "_read", broken)
    with pytest.raises(UserError, match="damaged"):
        R.read_run(run)
    assert tries == [1] and sleeps == []


def test_a_file_that_cannot_be_opened_unlocked_says_so(tmp_path, monkeypatch):
    run = _run(tmp_path)
    _locked_open(monkeypatch, fail_unlocked=OSError("no lock support\nsecond line"))
    with pytest.raises(UserError) as info:
        R.open_h5(run)
    path = run / S.FILENAME
    assert info.value.message == (f"{path}: cannot read while it is being written "
                                  "(no lock support)")
    assert info.value.hint == ("try again at the next checkpoint, or wait for the run to "
                               "finish; on NFS/Lustre set HDF5_USE_FILE_LOCKING=FALSE")
    assert isinstance(info.value.__cause__, OSError)


@pytest.mark.parametrize("exc", [RuntimeError("rt boom"), ValueError("v boom"),
                                 OSError("os boom")])
def test_an_open_error_is_a_user_error(tmp_path, monkeypatch, exc):
    run = _run(tmp_path)

    def fail(*a, **k):
        raise exc

    monkeypatch.setattr(R.h5py, "File", fail)
    with pytest.raises(UserError) as info:
        R.open_h5(run)
    assert info.value.message == (f"{run / S.FILENAME}: not a readable HDF5 file: corrupt or "
                                  f"truncated ({exc})")
    assert info.value.__cause__ is None


@pytest.mark.parametrize("kind", [OSError, RuntimeError, ValueError])
def test_unreadable_root_attributes_close_the_file(tmp_path, monkeypatch, kind):
    run = _run(tmp_path)
    closed = []

    class Attrs:
        def get(self, key):
            raise kind("bad attribute\nmore")

    fake = SimpleNamespace(attrs=Attrs(), close=lambda: closed.append(1))
    monkeypatch.setattr(R.h5py, "File", lambda *a, **k: fake)
    with pytest.raises(UserError) as info:
        R.open_h5(run)
    assert info.value.message == (f"{run / S.FILENAME}: damaged: its root attributes cannot "
                                  "be read (bad attribute)")
    assert info.value.hint == I.HINT and closed == [1]


def test_another_schema_closes_the_file(tmp_path, monkeypatch):
    run = _run(tmp_path)
    closed = []
    fake = SimpleNamespace(attrs={"dftseq_schema": b"x/2"}, close=lambda: closed.append(1))
    monkeypatch.setattr(R.h5py, "File", lambda *a, **k: fake)
    with pytest.raises(UserError) as info:
        R.open_h5(run)
    assert info.value.message == (f"{run / S.FILENAME}: not a dftseq data file (schema 'x/2', "
                                  f"want {S.SCHEMA})")
    assert closed == [1]


def test_short_keeps_the_first_line_and_200_characters():
    assert R._short(OSError("a\nb")) == "a" and R._short(KeyError()) == "KeyError"
    assert R._short(ValueError("  \n ")) == "ValueError"
    assert R._short(ValueError("y" * 250)) == "y" * 200


# ------------------------------------------------------------------ what is read


def test_read_run_of_an_older_file_without_optional_fields(tmp_path):
    run = _run(tmp_path)
    with h5py.File(run / S.FILENAME, "r+") as f:
        for name in S.OPTIONAL_TRIAL_FIELDS:
            del f[f"trials/{name}"]
        del f.attrs["sequence"]
        del f[S.FIELDS_GROUP]
        f.create_group("fields")
        f["fields/b"] = np.zeros(2)
        f["fields/a"] = np.zeros(2)
    rec = R.read_run(run)
    assert set(rec.trials) == {"discovery_transition", "discovery_time_step",
                               "convergence_transition"}
    assert rec.names["sequence"] == [] and rec.names["states"] == ["s0", "s1"]
    assert rec.field_names == ["a", "b"]
    with h5py.File(run / S.FILENAME, "r+") as f:
        del f["fields"]
    assert R.read_run(run).field_names == []
    with h5py.File(run / S.FILENAME, "r+") as f:
        del f["trials/discovery_time_step"]  # not optional: damaged
    with pytest.raises(UserError, match="dataset trials/discovery_time_step is missing"):
        R.read_run(run)


def test_read_run_reads_only_counted_checkpoints(tmp_path):
    run = _run(tmp_path)
    with h5py.File(run / S.FILENAME, "r+") as f:
        f.attrs["n_checkpoints"] = 2
        f["curves/policy_correctness"][:, 2] = 7.0  # beyond the count: not data
        f["values"][:, 2] = np.nan
    rec = R.read_run(run)
    assert rec.n_checkpoints == 2 and rec.transitions.tolist() == [0, 10]
    assert rec.curves["epsilon"].shape == (2, 2) and rec.margins.shape == (2, 2, 1)
    assert rec.values.shape == (2, 2, 2, 3) and rec.final_values().tolist() == [
        np.full((2, 3), 1.0).tolist()] * 2
    assert rec.status == "interrupted" and rec.manifest["run_id"] == "r7"
    assert R.verify_run(run) == 2


def test_record_views_pass_their_kind(tmp_path):
    rec = R.read_run(_run(tmp_path))
    assert rec.to_dataframe("trials").index.tolist() == [2, 3]
    assert rec.to_dataframe().shape == (6, 1 + len(S.CURVES))
    assert rec.policy_correctness is rec.curves["policy_correctness"]
    assert rec.h5_path == rec.path / "data.h5"


def test_recorded_result_hands_the_summary_what_the_file_holds(tmp_path, monkeypatch):
    from dftseq.record import result

    fields = [{"discovery_transition": [-1, -1], "learned_transition": [-1, -1]},
              {"discovery_transition": [10, -1], "learned_transition": [-1, 10]},
              {"discovery_transition": [10, 21], "learned_transition": [20, 0]}]
    run = _run(tmp_path, fields=fields, pcs=[(0.0, 0.5), (0.5, 1.0), (1.0, 1.0)])
    seen = {}

    def summary(pc, discovery, conv, done, c, learned):
        seen.update(pc=pc, discovery=discovery, conv=conv, done=done, c=c, learned=learned)
        return {"ok": 1}

    def convergence(pc, x):
        seen.update(conv_pc=pc, x=x)
        return np.array([5, 6])

    monkeypatch.setattr(result, "result_summary", summary)
    monkeypatch.setattr(result, "convergence", convergence)
    progress, got = R.recorded_result(run)
    assert progress == {"transitions_done": 20, "checkpoints": 3} and got == {"ok": 1}
    assert seen["pc"].tolist() == [1.0, 1.0] and seen["done"] == 20 and seen["c"] == 3
    assert seen["discovery"].tolist() == [10, -1]  # 21 is after the last checkpoint
    assert seen["discovery"].dtype == np.int64
    assert seen["conv"].tolist() == [5, 6] and seen["learned"].tolist() == [20, 0]
    assert seen["learned"].dtype == np.int64
    assert seen["conv_pc"].dtype == np.float64
    assert seen["conv_pc"].tolist() == [[0.0, 0.5, 1.0], [0.5, 1.0, 1.0]]
    assert seen["x"].tolist() == [0, 10, 20] and seen["x"].dtype == np.int64
    with h5py.File(run / S.FILENAME, "r+") as f:
        del f["trials/learned_transition"]
        f["trials/discovery_transition"][...] = [20, 0]
    R.recorded_result(run)
    assert seen["learned"] is None and seen["discovery"].tolist() == [20, 0]
    with h5py.File(run / S.FILENAME, "r+") as f:
        f.attrs["n_checkpoints"] = 1
    assert R.recorded_result(run) == ({"transitions_done": 0, "checkpoints": 1}, {"ok": 1})
    assert seen["pc"].tolist() == [0.0, 0.5] and seen["done"] == 0 and seen["c"] == 1
    assert seen["discovery"].tolist() == [-1, 0]


def test_recorded_result_refuses_a_transition_axis_that_does_not_increase(tmp_path):
    run = _run(tmp_path)
    with h5py.File(run / S.FILENAME, "r+") as f:
        f["checkpoints/transition"][2] = 10
    with pytest.raises(UserError) as info:
        R.recorded_result(run)
    assert info.value.message == (f"{run / S.FILENAME}: damaged: checkpoints/transition does "
                                  "not increase")


def test_recorded_state_of_a_damaged_file_without_its_path(tmp_path):
    run = _run(tmp_path, manifest={"status": "completed", "transitions": 20,
                                   "checkpoint_every": 10})
    m = json.loads((run / M.FILENAME).read_text())
    with h5py.File(run / S.FILENAME, "r+") as f:
        f.attrs["n_checkpoints"] = 9
    data, problem = R.recorded_state(run, m)
    assert data is m
    assert problem == "damaged: n_checkpoints is 9 but checkpoints/transition holds 3"
    with h5py.File(run / S.FILENAME, "r+") as f:
        f.attrs["n_checkpoints"] = 2
    data, problem = R.recorded_state(run, m)
    assert problem == "data.h5 holds 2 checkpoints, a completed run has 3"
    assert data["progress"] == {"transitions_done": 10, "checkpoints": 2}
    assert data["result"]["trials"] == 2 and data is not m and "progress" not in m
    assert R.with_recorded_result(run, m) == data


def test_damage_of_at_its_boundaries():
    done = {"status": "completed", "transitions": 10, "checkpoint_every": 10}
    assert R.damage_of(done, {"checkpoints": 2, "transitions_done": 10}) is None
    assert R.damage_of({**done, "progress": {"checkpoints": "9"}},
                       {"checkpoints": 2, "transitions_done": 10}) is None
    assert R.damage_of({**done, "progress": {"checkpoints": 3}},
                       {"checkpoints": 2, "transitions_done": 10}) == (
        "data.h5 holds 2 checkpoints, the manifest records 3")
    assert R.damage_of({**done, "checkpoint_every": 0},
                       {"checkpoints": 2, "transitions_done": 10}) is None
    assert R.damage_of({**done, "checkpoint_every": 3},
                       {"checkpoints": 5, "transitions_done": 10}) is None
    assert R.damage_of({**done, "status": "failed"},
                       {"checkpoints": 1, "transitions_done": 3}) is None
    assert R.expected_checkpoints({"transitions": 10, "checkpoint_every": 1}) == 11
    assert R.expected_checkpoints({"transitions": 10, "checkpoint_every": 10.0}) is None
    assert R.expected_checkpoints({"transitions": 10.0, "checkpoint_every": 10}) is None
    assert R.expected_checkpoints({"checkpoint_every": 10}) is None


# ------------------------------------------------------------------------ integrity


def test_check_names_compares_every_scale_and_group_copy(tmp_path):
    p = tmp_path / "n.h5"
    with RunWriter.create(p, trial_ids=np.array([2, 3]), names=NAMES, value_shape=(2, 3),
                          events=False, attrs={}) as w:
        w.append_checkpoint(_cp(0, 0), {})
    with h5py.File(p) as f:
        I.check_names(f, p)
    cases = [("target", [b"t0", b"t1", b"tX"], "the coordinate target differs from the "
              "names in target_names"),
             ("decision_state", [b"dX"], "the coordinate decision_state differs from the "
              "names in decision_state_names"),
             ("trial", [2, 4], "the coordinate trial differs from trials/index"),
             ("curves/decision_state", [b"dY"], "the coordinate curves/decision_state "
              "differs from the root's decision_state"),
             ("curves/trial", [2, 5], "the coordinate curves/trial differs from the root's "
              "trial"),
             ("curves/checkpoint", [3], "the coordinate curves/checkpoint differs from "
              "checkpoints/transition"),
             ("checkpoints/checkpoint", [4], "the coordinate checkpoints/checkpoint differs "
              "from checkpoints/transition")]
    for name, value, problem in cases:
        with h5py.File(p, "r+") as f:
            old = f[name][()]
            f[name][...] = np.array(value, dtype=old.dtype)
        with h5py.File(p) as f, pytest.raises(UserError) as info:
            I.check_names(f, p)
        assert info.value.message == f"{p}: damaged: {problem}", name
        with h5py.File(p, "r+") as f:
            f[name][...] = old
    with h5py.File(p, "r+") as f:
        f.attrs["n_checkpoints"] = 5
    with h5py.File(p) as f, pytest.raises(UserError, match="n_checkpoints is 5 but"):
        I.check_names(f, p)


def test_verify_reads_the_complete_checkpoints_of_values_and_every_dataset(tmp_path):
    p = tmp_path / "v.h5"
    with RunWriter.create(p, trial_ids=np.array([2, 3]), names=NAMES, value_shape=(2, 3),
                          events=True, attrs={}) as w:
        for k in range(3):
            w.append_checkpoint(_cp(k, 10 * k), {})
        w.append_series("extra", np.array([1.0, np.inf]))
    with h5py.File(p, "r+") as f:
        f.attrs["n_checkpoints"] = 2
        f["values"][:, 2] = np.nan  # beyond the count
        f["curves/margins"][:, 2] = np.inf
        f["curves/epsilon"][:, 2] = 5.0
    with h5py.File(p) as f:
        assert I.verify(p, f) == 2
    with h5py.File(p, "r+") as f:
        f["values"][0, 1, 1, 2] = np.nan
    with h5py.File(p) as f, pytest.raises(UserError) as info:
        I.verify(p, f)
    assert info.value.message == (f"{p}: damaged: values holds nan at [0, 1, 1, 2], expected "
                                  "finite values (1 such value(s))")
    with h5py.File(p, "r+") as f:
        f["values"][0, 1, 1, 2] = 0.0
        f["trials/discovery_transition"][1] = -2
    with h5py.File(p) as f, pytest.raises(UserError, match="discovery_transition holds -2.0"):
        I.verify(p, f)


def test_verify_names_an_unreadable_group_index(tmp_path, monkeypatch):
    p = tmp_path / "g.h5"
    with h5py.File(p, "w") as f:
        f.attrs["n_checkpoints"] = 0
        f["checkpoints/transition"] = np.zeros(0, np.int64)
    with h5py.File(p) as f:
        monkeypatch.setattr(h5py.Group, "visititems",
                            lambda self, fn: (_ for _ in ()).throw(RuntimeError("idx\nx")))
        with pytest.raises(UserError) as info:
            I.verify(p, f)
    assert info.value.message == f"{p}: damaged: its group index cannot be read (idx)"


class _File(dict):
    """A file's datasets by name, with root attributes ``attrs``."""

    def __init__(self, attrs, datasets=None, error=None):
        super().__init__(datasets or {})
        self.attrs, self.error = attrs, error

    def __getitem__(self, key):
        if self.error is not None:
            raise self.error
        return super().__getitem__(key)


def test_n_checkpoints_refuses_unreadable_attributes_and_datasets(tmp_path):
    p = tmp_path / "a.h5"

    class Attrs:
        def __getitem__(self, key):
            raise OSError("attr broken\nmore")

    with pytest.raises(UserError) as info:
        I.n_checkpoints(_File(Attrs()), p)
    assert info.value.message == (f"{p}: damaged: the root attribute n_checkpoints cannot be "
                                  "read (attr broken)")
    for error in (RuntimeError("tree broken"), OSError("tree broken"),
                  ValueError("tree broken")):
        with pytest.raises(UserError) as info:
            I.n_checkpoints(_File({"n_checkpoints": np.int32(0)}, error=error), p)
        assert info.value.message == (f"{p}: damaged: dataset checkpoints/transition cannot "
                                      "be read (tree broken)")
    have = {"checkpoints/transition": SimpleNamespace(shape=(4,))}
    assert I.n_checkpoints(_File({"n_checkpoints": np.uint16(4)}, have), p) == 4
    assert I.n_checkpoints(_File({"n_checkpoints": np.int64(0)}, have), p) == 0
    with pytest.raises(UserError, match=r"n_checkpoints is True, expected a count >= 0"):
        I.n_checkpoints(_File({"n_checkpoints": True}, have), p)


def test_domain_descriptions_use_the_shortest_form():
    assert I.Domain(0, 1e-7).describe() == "values in [0, 1e-07]"
    assert I.Domain(1e6).describe() == "values >= 1e+06"
    assert I.Domain(low=None, high=None, nan=True).describe() == "finite values"
    assert I.DOMAINS["curves/epsilon"] == I.Domain(0, 1)
    assert I.DOMAINS["trials/convergence_transition"] == I.Domain(-1)
    assert I.DOMAINS["curves/time_steps"] == I.Domain(0)


def test_check_domain_reports_the_first_bad_value_of_a_large_array(tmp_path):
    data = np.zeros((3, 4), dtype=np.float32)
    data[1, 2], data[2, 0] = -0.5, 2.0
    with pytest.raises(UserError) as info:
        I.check_domain(tmp_path, "curves/policy_correctness", data)
    assert info.value.message == (f"{tmp_path}: damaged: curves/policy_correctness holds -0.5 "
                                  "at [1, 2], expected values in [0, 1] (2 such value(s))")
    ints = np.array([0, 1, -1], dtype=np.int8)
    with pytest.raises(UserError, match=r"holds -1.0 at \[2\], expected values >= 0"):
        I.check_domain(tmp_path, "curves/episodes", ints)
    assert I.check_domain(tmp_path, "trials/discovery_transition", ints) is ints


# ------------------------------------------------------------------------- labelled


def test_to_dataset_of_a_run_without_manifest_fields_or_values(tmp_path):
    rec = R.read_run(_run(tmp_path), values=False)
    ds = rec.to_xarray()
    assert ds.attrs == {"run_id": "r7", "task": "?", "learner": "?", "agent": "None",
                        "world": "None"}
    assert "values" not in ds and "state" not in ds.coords and "target" not in ds.coords
    assert ds["decision_state"].values.tolist() == ["d0"]
    assert ds["margins"].values.tolist() == rec.margins.tolist()
    assert ds["episodes"].attrs == {"long_name": "episodes",
                                    "description": S.CURVES[3].description}
    assert ds["convergence_transition"].attrs["units"] == "transitions"
    assert ds["learned_time_step"].attrs == {
        "long_name": "learned time step", "description": S.TRIAL_FIELDS["learned_time_step"][1]}


def test_to_dataset_with_values_and_a_trial_field_the_schema_does_not_know(tmp_path):
    rec = R.read_run(_run(tmp_path))
    rec.trials["extra_count"] = np.array([1, 2])
    ds = rec.to_xarray()
    assert ds["values"].values.tolist() == rec.values.tolist()
    assert ds["state"].values.tolist() == ["s0", "s1"]
    assert ds["target"].values.tolist() == ["t0", "t1", "t2"]
    assert ds["extra_count"].attrs == {"long_name": "extra count", "description": "extra_count"}
    assert ds["transition"].dims == ("checkpoint",)


def _nodes(run: Path, trial: bool = True, keys=("a.u", "b")) -> None:
    with h5py.File(run / S.FILENAME, "r+") as f:
        g = f["fields"].create_group("nodes")
        for i, k in enumerate(keys):
            g[k] = np.arange(3.0) + 10 * i
        f["fields/time"] = np.array([0.0, 2.0, 4.0])
        if trial:
            f["fields/trial"] = np.array([2, 2, 3])  # an older file's name


def test_node_log_of_an_older_file_and_of_an_empty_log(tmp_path):
    run = _run(tmp_path)
    _nodes(run, trial=True)
    ds = R.read_run(run).to_xarray()
    assert ds["nodes"].values.tolist() == [[0, 10], [1, 11], [2, 12]]
    assert ds["sample_trial"].values.tolist() == [2, 2, 3]
    assert ds["behaviour"].values.tolist() == ["a", ""]
    assert ds["node_kind"].values.tolist() == ["u", "b"]
    assert ds["time"].dims == ("sample",) and ds["nodes"].dims == ("sample", "node")
    with h5py.File(run / S.FILENAME, "r+") as f:
        del f["fields/trial"]
    ds = R.read_run(run).to_xarray()
    assert "sample_trial" not in ds.coords and ds["nodes"].shape == (3, 2)
    with h5py.File(run / S.FILENAME, "r+") as f:
        del f["fields/nodes"]
        f["fields"].create_group("nodes")
    from dftseq.record.labelled import node_log

    assert node_log(R.read_run(run)) is None
    assert "nodes" not in R.read_run(run).to_xarray()


def test_node_log_of_an_unreadable_file(tmp_path):
    from dftseq.record.labelled import node_log

    rec = SimpleNamespace(field_names=["nodes"], path=tmp_path)
    (tmp_path / S.FILENAME).write_bytes(b"not hdf5")
    with pytest.raises(UserError) as info:
        node_log(rec)
    assert info.value.message.startswith(f"{tmp_path / S.FILENAME}: not a readable HDF5 "
                                          "file: corrupt or truncated (")
    assert node_log(SimpleNamespace(field_names=["time"], path=tmp_path)) is None


def test_labelled_to_dataframe_gives_the_curves_unless_told(tmp_path):
    from dftseq.record.labelled import to_dataframe

    rec = R.read_run(_run(tmp_path))
    df = to_dataframe(rec)
    assert list(df.index.names) == ["trial", "checkpoint"] and len(df) == 6
    assert df["time_steps"].tolist() == [0, 10, 20, 0, 20, 40]


def test_a_running_run_is_never_called_damaged(tmp_path):
    import os
    import socket

    run = _run(tmp_path)
    m = json.loads((run / M.FILENAME).read_text())
    live = {**m, "status": "running", "heartbeat_utc": M.utc_now(),
            "progress": {"checkpoints": 9},
            "host": {"hostname": socket.gethostname(), "pid": os.getpid()}}
    data, problem = R.recorded_state(run, live)
    assert problem is None and data["progress"] == {"transitions_done": 20, "checkpoints": 3}
    assert R.damage_of(live, data["progress"]) == ("data.h5 holds 3 checkpoints, the manifest "
                                                   "records 9")


def test_to_dataset_names_are_object_strings_and_missing_lists_are_empty(tmp_path):
    rec = R.read_run(_run(tmp_path))
    ds = rec.to_xarray()
    for name in ("state", "target", "decision_state"):
        assert ds[name].dtype == object
    rec.names = {}
    rec.margins = rec.margins[:, :, :0]
    rec.values = rec.values[:, :, :0, :0]
    ds = rec.to_xarray()
    assert ds.sizes["decision_state"] == 0 and ds.sizes["state"] == 0
    assert ds.sizes["target"] == 0 and ds["values"].shape == (2, 3, 0, 0)
    _nodes(rec.path, trial=False)
    rec.field_names = ["nodes"]
    ds = rec.to_xarray()
    for name in ("node", "behaviour", "node_kind"):
        assert ds[name].dtype == object


# ------------------------------------------- errors name the file (third pass)


def _chunk_offset(path: Path, name: str) -> int:
    with h5py.File(path) as f:
        return f[name].id.get_chunk_info(0).byte_offset


def _flip(path: Path, offset: int) -> None:
    with open(path, "r+b") as fh:
        fh.seek(offset)
        byte = fh.read(1)
        fh.seek(offset)
        fh.write(bytes([byte[0] ^ 0xFF]))


def test_verify_names_the_file_of_every_problem(tmp_path):
    run = _run(tmp_path)
    path = run / S.FILENAME
    with h5py.File(path) as f:
        lengths = RunWriter(f).lengths()
    with RunWriter.reopen(path, lengths) as w:
        w.append_series("u", np.arange(8.0))
    with h5py.File(path, "r+") as f:
        f.attrs["n_checkpoints"] = 7
    with pytest.raises(UserError) as info:
        R.verify_run(run)
    assert info.value.message == (f"{path}: damaged: n_checkpoints is 7 but "
                                  "checkpoints/transition holds 3")
    with h5py.File(path, "r+") as f:
        f.attrs["n_checkpoints"] = 3
        f["trial"][0] = 99
    with pytest.raises(UserError) as info:
        R.verify_run(run)
    assert info.value.message == f"{path}: damaged: the coordinate trial differs from trials/index"
    with h5py.File(path, "r+") as f:
        f["trial"][0] = 2
    assert R.verify_run(run) == 3
    _flip(path, _chunk_offset(path, "fields/u"))  # a series: read whole
    with pytest.raises(UserError) as info:
        R.verify_run(run)
    assert info.value.message.startswith(f"{path}: damaged: dataset fields/u cannot be read (")


def test_verify_names_the_file_of_a_damaged_curve_chunk(tmp_path):
    run = _run(tmp_path)
    path = run / S.FILENAME
    _flip(path, _chunk_offset(path, "curves/epsilon"))  # along the checkpoints: sliced
    with pytest.raises(UserError) as info:
        R.verify_run(run)
    assert info.value.message.startswith(f"{path}: damaged: dataset curves/epsilon cannot be "
                                         "read (")


def test_checkpoints_one_transition_apart_increase(tmp_path):
    run = _run(tmp_path, transitions=(0, 1, 2))
    assert R.verify_run(run) == 3
    assert R.recorded_result(run)[0] == {"transitions_done": 2, "checkpoints": 3}
    assert R.read_run(run).transitions.tolist() == [0, 1, 2]


def test_read_events_of_a_run_without_an_event_log(tmp_path):
    assert R.read_events(_run(tmp_path)) is None


@pytest.mark.parametrize("name, value", [("checkpoints/transition", -3),
                                         ("trials/discovery_transition", -5),
                                         ("trials/learned_transition", -5)])
def test_recorded_result_names_the_file_of_a_value_out_of_its_domain(tmp_path, monkeypatch,
                                                                     name, value):
    run = _run(tmp_path)
    path = run / S.FILENAME
    with h5py.File(path, "r+") as f:
        f[name][0] = value
    if name == "trials/learned_transition":  # no domain of its own: given one here
        monkeypatch.setitem(I.DOMAINS, name, I.Domain(-1))
    with pytest.raises(UserError) as info:
        R.recorded_result(run)
    assert info.value.message.startswith(f"{path}: damaged: {name} holds {float(value)!r}")


def test_recorded_result_reads_trial_transitions_as_integers(tmp_path):
    """A file whose trial summaries are stored as floats (another writer): read as int64,
    as the writer stores them."""
    run = _run(tmp_path)
    with h5py.File(run / S.FILENAME, "r+") as f:
        for name, values in (("discovery_transition", [10.0, 19.9]),
                             ("learned_transition", [-0.5, 3.7])):
            del f[f"trials/{name}"]
            f[f"trials/{name}"] = np.array(values)
    progress, result = R.recorded_result(run)
    assert result["discovery_transition_median"] == 14.5  # 10 and 19
    assert result["learned_rate"] == 1.0  # -0.5 reads as 0: learned at transition 0


def test_recorded_result_hands_convergence_integer_transitions(tmp_path, monkeypatch):
    from dftseq.record import result

    run = _run(tmp_path)
    with h5py.File(run / S.FILENAME, "r+") as f:
        del f["checkpoints/transition"]
        f["checkpoints/transition"] = np.array([0.0, 10.5, 20.0])  # another writer's floats
    seen = []
    monkeypatch.setattr(result, "convergence", lambda pc, x: seen.append(x) or np.array([-1, -1]))
    R.recorded_result(run)
    assert seen[0].dtype == np.int64 and seen[0].tolist() == [0, 10, 20]
