"""Known answers for the record package (issue 21, item 5: the mutmut survivors of
``dftseq.record``): atomic writes, the space check, the result summary by hand, run
directory names, resume points, manifests and their checks, provenance."""

from __future__ import annotations

import errno
import json
import os
from datetime import datetime, timedelta, timezone
from pathlib import Path

import numpy as np
import pytest

from dftseq.errors import UserError
from dftseq.record import atomic, resume, rundir, space
from dftseq.record import manifest as M
from dftseq.record import result as R
from dftseq.record import schema as S

# ---------------------------------------------------------------------------- atomic


def test_atomic_writes_replace_and_leave_no_temporary(tmp_path):
    p = tmp_path / "f.json"
    atomic.write_json_atomic(p, {"b": 1, "a": [1, 2]})
    assert p.read_text() == '{\n  "b": 1,\n  "a": [\n    1,\n    2\n  ]\n}\n'
    atomic.write_text_atomic(p, "é\n")
    assert p.read_bytes() == "é\n".encode()
    atomic.write_bytes_atomic(p, b"x", fsync=True)
    assert p.read_bytes() == b"x"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["f.json"]
    with pytest.raises(ValueError):
        atomic.write_json_atomic(p, {"x": float("nan")})
    assert p.read_bytes() == b"x" and sorted(x.name for x in tmp_path.iterdir()) == ["f.json"]


def test_atomic_write_names_its_temporary_beside_the_target(tmp_path, monkeypatch):
    seen = []
    real = os.replace

    def replace(src, dst):
        seen.append((Path(src), Path(dst)))
        assert Path(src).read_bytes() == b"data"
        real(src, dst)

    monkeypatch.setattr(atomic.os, "replace", replace)
    atomic.write_bytes_atomic(tmp_path / "t.bin", b"data")
    (src, dst), = seen
    assert dst == tmp_path / "t.bin" and src.parent == tmp_path
    assert src.name.startswith(".t.bin.") and src.name.endswith(".tmp")
    assert len(src.name) == len(".t.bin.") + 8 + len(".tmp")


def test_a_failed_atomic_write_removes_its_temporary(tmp_path, monkeypatch):
    def fail(src, dst):
        raise OSError(errno.EIO, "io")

    monkeypatch.setattr(atomic.os, "replace", fail)
    with pytest.raises(OSError):
        atomic.write_bytes_atomic(tmp_path / "t", b"d")
    assert list(tmp_path.iterdir()) == []
    atomic._remove_quietly(tmp_path / "missing")  # no error


def test_fsync_is_called_only_when_asked(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(atomic.os, "fsync", lambda fd: calls.append(fd))
    atomic.write_bytes_atomic(tmp_path / "a", b"1")
    assert calls == []
    atomic.write_bytes_atomic(tmp_path / "a", b"1", fsync=True)
    assert len(calls) == 1


# ----------------------------------------------------------------------------- space


def test_free_bytes_is_statvfs(tmp_path):
    st = os.statvfs(tmp_path)
    assert space.free_bytes(tmp_path) == st.f_bavail * st.f_frsize
    assert space.free_bytes(tmp_path / "missing") is None


def test_ensure_space_refuses_with_the_figures(tmp_path, monkeypatch):
    p = tmp_path / "data.h5"
    monkeypatch.setattr(space, "free_bytes", lambda d: 100_000 + space.MARGIN_BYTES)
    space.ensure_space(p, 100_000)  # fits exactly
    with pytest.raises(OSError) as info:
        space.ensure_space(p, 100_001)
    e = info.value
    assert e.errno == errno.ENOSPC and e.filename == str(p)
    assert e.strerror == (f"{os.strerror(errno.ENOSPC)} ({100_000 + space.MARGIN_BYTES:,} "
                          f"bytes free, the run needs about {100_001 + space.MARGIN_BYTES:,} "
                          "more)")
    monkeypatch.setattr(space, "free_bytes", lambda d: None)
    space.ensure_space(p, 10**18)  # unknown: not refused


def test_ensure_space_under_a_file_size_limit(tmp_path, monkeypatch):
    import resource

    p = tmp_path / "data.h5"
    p.write_bytes(b"x" * 1000)
    monkeypatch.setattr(space, "free_bytes", lambda d: None)
    limit = 1000 + 500 + space.MARGIN_BYTES
    monkeypatch.setattr(resource, "getrlimit", lambda which: (limit, resource.RLIM_INFINITY))
    space.ensure_space(p, 500)
    with pytest.raises(OSError) as info:
        space.ensure_space(p, 501)
    assert info.value.errno == errno.EFBIG and info.value.filename == str(p)
    assert info.value.strerror == (f"{os.strerror(errno.EFBIG)} (the file-size limit is "
                                   f"{limit:,} bytes)")
    space.ensure_space(tmp_path / "new.h5", 1500)  # a missing file has size 0
    monkeypatch.setattr(resource, "getrlimit",
                        lambda which: (resource.RLIM_INFINITY, resource.RLIM_INFINITY))
    space.ensure_space(p, 10**18)


# ---------------------------------------------------------------------------- schema


def test_chunk_rows_and_names():
    assert S.chunk_rows(1024, 10**6) == S.MAX_CHUNK_BYTES // 1024 == 256
    assert S.chunk_rows(1024, 7) == 7
    assert S.chunk_rows(0, 5) == 5 and S.chunk_rows(-3, 5) == 5
    assert S.chunk_rows(10**9, 5) == 1
    assert S.chunk_rows(8, 0) == 1
    assert S.CURVES[0].long_name == "policy correctness"


# ---------------------------------------------------------------------------- result


def test_result_summary_by_hand():
    s = R.result_summary(np.array([1.0, 0.5, 1.0, 0.25]), np.array([10, -1, 30, 20]),
                         np.array([-1, 40, -1, -1]), 500, 6)
    assert s == {
        "trials": 4, "transitions_done": 500, "checkpoints": 6,
        "final_policy_correctness_mean": 0.6875, "final_policy_correctness_perfect_rate": 0.5,
        "discovery_rate": 0.75, "discovery_transition_median": 20.0,
        "discovery_transition_iqr": [15.0, 25.0],
        "convergence_rate": 0.25, "convergence_transition_median": 40.0,
        "convergence_transition_iqr": [40.0, 40.0]}
    with_learned = R.result_summary(np.array([1.0, 1.0]), np.array([0, 4]), np.array([0, 8]),
                                    9, 2, learned=np.array([-1, 6]))
    assert with_learned["learned_rate"] == 0.5
    assert with_learned["learned_transition_median"] == 6.0
    assert with_learned["learned_transition_iqr"] == [6.0, 6.0]
    assert with_learned["discovery_rate"] == 1.0  # a discovery at transition 0 counts
    assert with_learned["convergence_transition_iqr"] == [2.0, 6.0]


def test_result_summary_of_nothing():
    e = np.zeros(0, dtype=np.int64)
    s = R.result_summary(np.zeros(0), e, e, 0, 0, learned=e)
    assert s["trials"] == 0 and s["discovery_rate"] == 0.0 and s["convergence_rate"] == 0.0
    assert s["final_policy_correctness_mean"] is None
    assert s["final_policy_correctness_perfect_rate"] is None
    assert s["discovery_transition_median"] is None and s["discovery_transition_iqr"] is None
    assert s["learned_rate"] == 0.0 and s["learned_transition_iqr"] is None


def test_result_uses_the_recorded_float32_precision():
    pc = np.array([1 - 1e-9])  # 1.0 in float32
    assert R.recorded_precision(pc).dtype == np.float64
    assert R.recorded_precision(pc)[0] == 1.0
    s = R.result_summary(pc, np.array([1]), np.array([1]), 1, 1)
    assert s["final_policy_correctness_perfect_rate"] == 1.0
    assert R.recorded_precision(np.array([0.1]))[0] == float(np.float32(0.1))


def test_convergence_and_its_tracker_by_hand():
    x = np.array([10, 20, 30, 40])
    curve = np.array([[1.0, 0.5, 1.0, 1.0],
                      [1.0, 1.0, 1.0, 1.0],
                      [0.0, 0.0, 0.0, 0.5],
                      [1.0, 1.0, 1.0, 0.9]])
    np.testing.assert_array_equal(R.convergence(curve, x), [30, 10, -1, -1])
    assert R.convergence(np.zeros((3, 0)), np.zeros(0)).tolist() == [-1, -1, -1]
    assert R.convergence(np.zeros((3, 0)), np.zeros(0)).dtype == np.int64
    tr = R.ConvergenceTracker(np.full(4, -1))
    got = [tr.update(curve[:, k], int(x[k])).tolist() for k in range(4)]
    assert got == [[10, 10, -1, 10], [-1, 10, -1, 10], [30, 10, -1, 10], [30, 10, -1, -1]]
    assert tr.since.dtype == np.int64
    out = tr.update(np.ones(4), 50)
    out[0] = 99  # a copy: the tracker's state is its own
    assert tr.since.tolist() == [30, 10, 50, 50]
    tr2 = R.ConvergenceTracker.from_curve(curve[:, :2], x[:2])
    assert tr2.since.tolist() == [-1, 10, -1, 10]


# ---------------------------------------------------------------------------- rundir


def test_safe_component_and_utc_stamp():
    assert rundir.safe_component("a b/c:d") == "a-b-c-d"
    assert rundir.safe_component("..x_y=1+2.-") == "x_y=1+2"
    assert rundir.safe_component("///") == "run" and rundir.safe_component("") == "run"
    t = datetime(2026, 1, 2, 3, 4, 5, tzinfo=timezone(timedelta(hours=2)))
    assert rundir.utc_stamp(t) == "20260102-010405"
    assert len(rundir.utc_stamp()) == 15


def test_run_dir_names_and_staging(tmp_path):
    t = datetime(2026, 1, 2, 3, 4, 5, tzinfo=timezone.utc)
    d = rundir.create_run_dir(tmp_path / "runs", "my task", "t/lambda", t)
    assert d.parent == tmp_path / "runs" and d.is_dir() and not any(d.iterdir())
    stem, suffix = d.name.rsplit("_", 1)
    assert stem == "20260102-030405_my-task_t-lambda" and len(suffix) == 6
    int(suffix, 16)
    staging, final = rundir.stage_run_dir(tmp_path / "runs", "x", "y", t)
    assert staging.name.startswith(".20260102-030405_x_y_")
    assert staging.name.endswith(".staging") and final.name == staging.name[1:-8]
    assert final.parent == staging.parent and not final.exists()
    assert rundir.publish_run_dir(staging, final) == final and final.is_dir()
    other, _ = rundir.stage_run_dir(tmp_path / "runs", "x", "y", t)
    with pytest.raises(FileExistsError, match="exists"):
        rundir.publish_run_dir(other, final)
    rundir.discard_staging(other)
    assert not other.exists()
    rundir.discard_staging(other)  # gone already: no error


def test_claim_errors(tmp_path, monkeypatch):
    (tmp_path / "file").write_text("")
    with pytest.raises(UserError) as info:
        rundir.create_run_dir(tmp_path / "file", "n", "l")
    assert info.value.message == f"runs directory {tmp_path / 'file'} is not a directory"
    with pytest.raises(UserError) as info:
        rundir.create_run_dir(tmp_path / "file" / "sub", "n", "l")
    assert info.value.message == f"runs directory {tmp_path / 'file' / 'sub'} is not a directory"
    tries = []

    def taken(path, *a):
        tries.append(path)
        raise FileExistsError(path)

    monkeypatch.setattr(rundir.os, "mkdir", taken)
    with pytest.raises(RuntimeError) as info:
        rundir.create_run_dir(tmp_path, "n", "l")
    assert str(info.value) == f"could not create a unique run directory under {tmp_path}"
    tries = [t for t in tries if Path(t) != tmp_path]  # Path.mkdir of the runs directory
    assert len(tries) == 64 and len(set(tries)) > 1

    def denied(path, *a):
        raise PermissionError(errno.EACCES, "Permission denied")

    monkeypatch.setattr(rundir.os, "mkdir", denied)
    with pytest.raises(UserError) as info:
        rundir.create_run_dir(tmp_path, "n", "l")
    assert info.value.message.startswith(f"cannot create run directory {tmp_path}/")
    assert info.value.message.endswith(": Permission denied")


def test_runs_dir_that_cannot_be_made(tmp_path, monkeypatch):
    real = Path.mkdir

    def denied(self, *a, **k):
        if self == tmp_path / "r":
            raise PermissionError(errno.EACCES, "Permission denied")
        return real(self, *a, **k)

    monkeypatch.setattr(Path, "mkdir", denied)
    with pytest.raises(UserError) as info:
        rundir.create_run_dir(tmp_path / "r", "n", "l")
    assert info.value.message == f"cannot create runs directory {tmp_path / 'r'}: Permission denied"


def test_remove_stale_staging(tmp_path):
    from dftseq.record.lock import RunLock

    assert rundir.remove_stale_staging(tmp_path / "missing") == []
    time_ago = 1000.0
    a = tmp_path / ".a.staging"
    b = tmp_path / ".b.staging"
    c = tmp_path / ".c.staging"
    f = tmp_path / ".f.staging"
    for d in (a, b, c):
        d.mkdir()
    f.write_text("")
    now = __import__("time").time()
    for p in (a, c, f):
        os.utime(p, (now - time_ago, now - time_ago))
    os.utime(b, (now - 10, now - 10))
    with RunLock(c):
        os.utime(c, (now - time_ago, now - time_ago))
        removed = rundir.remove_stale_staging(tmp_path, max_age_s=500)
    assert removed == [a]
    assert not a.exists() and b.exists() and c.exists() and f.exists()
    assert sorted(rundir.remove_stale_staging(tmp_path, max_age_s=5)) == [b, c]  # c unlocked
    assert f.exists()  # not a directory


# ---------------------------------------------------------------------------- resume


def test_resume_round_trip_and_errors(tmp_path):
    state = {"q": np.arange(6.0).reshape(2, 3), "rng": np.array([1, 2], dtype=np.uint64)}
    resume.save_resume(tmp_path, state, {"n_checkpoints": 3, "events": 7}, run_id="r1")
    p = resume.load_resume(tmp_path)
    assert p.run_id == "r1" and p.lengths == {"n_checkpoints": 3, "events": 7}
    assert set(p.runner_state) == {"q", "rng"}
    np.testing.assert_array_equal(p.runner_state["q"], state["q"])
    assert p.runner_state["rng"].dtype == np.uint64
    assert all(type(v) is int for v in p.lengths.values())
    resume.save_resume(tmp_path, {}, {"n_checkpoints": 0})
    assert resume.load_resume(tmp_path).run_id is None
    with np.load(tmp_path / resume.FILENAME) as npz:
        assert npz.files == ["length/n_checkpoints"]
    resume.save_resume(tmp_path, {"a": np.zeros(1)}, {"other": 1})
    with pytest.raises(UserError) as info:
        resume.load_resume(tmp_path)
    assert info.value.message == (f"{tmp_path / resume.FILENAME}: damaged resume state "
                                  "(no checkpoint count)")
    (tmp_path / resume.FILENAME).write_bytes(b"not a zip")
    with pytest.raises(UserError, match="unreadable resume state"):
        resume.load_resume(tmp_path)
    (tmp_path / resume.FILENAME).unlink()
    with pytest.raises(UserError) as info:
        resume.load_resume(tmp_path)
    assert info.value.message == (f"{tmp_path}: cannot resume, no resume.npz (the run stopped "
                                  "before its first checkpoint)")
    assert info.value.hint == "start it again with `dftseq train`"


def test_a_damaged_length_is_a_user_error(tmp_path):
    np.savez(tmp_path / resume.FILENAME, **{"length/n_checkpoints": np.array([1, 2])})
    with pytest.raises(UserError, match="damaged resume state"):
        resume.load_resume(tmp_path)


# -------------------------------------------------------------------------- manifest


def test_utc_now_and_parse_utc():
    now = M.utc_now()
    assert now.endswith("Z") and len(now) == len("2026-01-31T12:00:00.123Z")
    back = M.parse_utc(now)
    assert abs((datetime.now(timezone.utc) - back).total_seconds()) < 60
    assert M.parse_utc("2026-01-31T12:00:00Z") == datetime(2026, 1, 31, 12, tzinfo=timezone.utc)
    assert M.parse_utc("2026-01-31T12:00:00.5Z").microsecond == 500000
    assert M.parse_utc("2026-01-31T12:00:00.123456Z").microsecond == 123456
    for bad in ("2026-01-31T12:00:00", "2026-01-31 12:00:00Z", "x2026-01-31T12:00:00Z",
                "2026-01-31T12:00:00.1234567Z", 5, None, "2026-13-01T00:00:00Z"):
        with pytest.raises(ValueError):
            M.parse_utc(bad)
    with pytest.raises(ValueError) as info:
        M.parse_utc("x")
    assert str(info.value) == "not a UTC time like 2026-01-31T12:00:00Z: 'x'"


def test_manifest_update_heartbeat_and_finish(tmp_path, monkeypatch):
    m = M.Manifest(tmp_path / M.FILENAME, {"schema": M.SCHEMA,
                                           "started_utc": "2026-01-01T00:00:00Z"})
    m.update(status="running", n=1)
    assert json.loads(m.path.read_text()) == {"schema": M.SCHEMA, "n": 1, "status": "running",
                                              "started_utc": "2026-01-01T00:00:00Z"}
    clock = [1000.0]
    monkeypatch.setattr(M.time, "monotonic", lambda: clock[0])
    m.heartbeat(step=1)
    first = m.data["heartbeat_utc"]
    assert m.data["step"] == 1
    clock[0] += M.HEARTBEAT_EVERY_S - 0.01
    m.heartbeat(step=2)
    assert m.data["step"] == 1  # too soon
    m.heartbeat(force=True, step=3)
    assert m.data["step"] == 3
    clock[0] += M.HEARTBEAT_EVERY_S
    m.heartbeat(step=4)
    assert m.data["step"] == 4 and json.loads(m.path.read_text())["step"] == 4
    assert M.parse_utc(m.data["heartbeat_utc"]) >= M.parse_utc(first)
    m.finish("completed", error=None, result={"x": 1})
    d = json.loads(m.path.read_text())
    assert d["status"] == "completed" and d["stopped_utc"] == d["heartbeat_utc"]
    assert d["error"] is None and d["result"] == {"x": 1}
    expect = (M.parse_utc(d["stopped_utc"]) - M.parse_utc("2026-01-01T00:00:00Z"))
    assert d["duration_s"] == expect.total_seconds()


def test_manifest_beating_refreshes_from_a_thread(tmp_path):
    import threading

    m = M.Manifest(tmp_path / M.FILENAME, {"schema": M.SCHEMA})
    beats = threading.Event()
    real = m.heartbeat

    def heartbeat(force=False, **fields):
        assert force is True
        real(force=force, **fields)
        beats.set()

    m.heartbeat = heartbeat
    names = []
    with m.beating(every_s=0.01):
        names = [t.name for t in threading.enumerate()]
        assert beats.wait(30)
    assert "dftseq-heartbeat" in names
    assert "dftseq-heartbeat" not in [t.name for t in threading.enumerate()]
    assert "heartbeat_utc" in json.loads(m.path.read_text())


def _good_manifest(**kw) -> dict:
    d = {"schema": M.SCHEMA, "run_id": "r", "status": "completed",
         "started_utc": "2026-01-01T00:00:00Z", "host": {"hostname": "h", "pid": 3},
         "n_trials": 2, "duration_s": 1.5, "command": ["dftseq"], "resumes": []}
    d.update(kw)
    return d


@pytest.mark.parametrize("change, problem", [
    ({"host": []}, "host: expected a mapping, got []"),
    ({"command": ["a", 1]}, 'command: expected a list of strings, got ["a", 1]'),
    ({"overrides": "a=1"}, 'overrides: expected a list of strings, got "a=1"'),
    ({"resumes": {}}, "resumes: expected a list, got {}"),
    ({"status": 1}, "status: expected a string, got 1"),
    ({"cwd": ["x"]}, 'cwd: expected a string, got ["x"]'),
    ({"n_trials": -1}, "n_trials: expected an integer in [0, 2^63), got -1"),
    ({"n_trials": 2**63}, f"n_trials: expected an integer in [0, 2^63), got {2**63}"),
    ({"n_trials": True}, "n_trials: expected an integer in [0, 2^63), got true"),
    ({"transitions": 1.0}, "transitions: expected an integer in [0, 2^63), got 1.0"),
    ({"duration_s": "1"}, 'duration_s: expected a number, got "1"'),
    ({"duration_s": False}, "duration_s: expected a number, got false"),
    ({"stopped_utc": 3}, "stopped_utc: expected a string, got 3"),
    ({"host": {"pid": "3"}}, 'host.pid: expected an integer in [0, 2^63), got "3"'),
    ({"host": {"hostname": 1}}, "host.hostname: expected a string, got 1"),
    ({"seed": {"root": -2}}, "seed.root: expected an integer in [0, 2^63), got -2"),
    ({"error": {"message": None, "type": 5}}, "error.type: expected a string, got 5"),
    ({"heartbeat_utc": "yesterday"},
     "heartbeat_utc: expected a UTC time like 2026-01-31T12:00:00Z, got 'yesterday'"),
    ({"task": "x" * 100}, None),
    ({"run_id": ["y" * 100]}, "run_id: expected a string, got " + json.dumps(["y" * 100])[:60]),
], ids=[f"case{i}" for i in range(20)])
def test_manifest_problem_names_the_field(change, problem):
    assert M.manifest_problem(_good_manifest(**change)) == problem


def test_manifest_problem_accepts_the_boundaries():
    assert M.manifest_problem(_good_manifest()) is None
    assert M.manifest_problem(_good_manifest(n_trials=0, transitions=2**63 - 1,
                                             duration_s=0)) is None
    assert M.manifest_problem({"schema": M.SCHEMA}) is None
    assert M.manifest_problem(_good_manifest(host={"hostname": None, "pid": None})) is None


def test_load_manifest_file_refusals(tmp_path):
    p = tmp_path / M.FILENAME
    for text, message in [
        ("[1]", f"{p}: not a dftseq run manifest (schema None)"),
        ('{"schema": "other/1"}', f"{p}: not a dftseq run manifest (schema 'other/1')"),
        ('{"schema": ""}', f"{p}: not a dftseq run manifest (schema '')"),
    ]:
        p.write_text(text)
        with pytest.raises(UserError) as info:
            M.load_manifest_file(p)
        assert info.value.message == message
    p.write_text(json.dumps(_good_manifest(status=3)))
    with pytest.raises(UserError) as info:
        M.load_manifest_file(p)
    assert info.value.message == f"{p}: damaged manifest: status: expected a string, got 3"
    assert info.value.hint == ("the run's data.h5 is not affected; restore manifest.json "
                               "from a copy, or rerun")
    p.write_text("{")
    with pytest.raises(UserError) as info:
        M.load_manifest_file(p)
    assert info.value.message.startswith(f"{p}: unreadable manifest (")
    p.write_bytes(b'{"schema": "\xff"}')
    with pytest.raises(UserError, match="unreadable manifest"):
        M.load_manifest_file(p)
    p.write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(UserError) as info:
        M.load_manifest_file(p)
    assert info.value.message == f"{p}: unreadable manifest: nested too deeply"
    p.write_text(json.dumps({"schema": "dftseq.run/2"}))
    assert M.load_manifest_file(p) == {"schema": "dftseq.run/2"}


def test_a_huge_manifest_is_not_read(tmp_path, monkeypatch):
    p = tmp_path / M.FILENAME
    p.write_text(json.dumps(_good_manifest()))
    monkeypatch.setattr(M, "MAX_BYTES", p.stat().st_size)
    assert M.load_manifest_file(p)["run_id"] == "r"
    monkeypatch.setattr(M, "MAX_BYTES", p.stat().st_size - 1)
    with pytest.raises(UserError) as info:
        M.load_manifest_file(p)
    size = p.stat().st_size
    assert info.value.message == (f"{p}: unreadable manifest: {size:,} bytes (a manifest is a "
                                  f"few KB; at most {size - 1:,} are read)")


def test_an_unreadable_manifest_says_permission(tmp_path, monkeypatch):
    p = tmp_path / M.FILENAME
    p.write_text("{}")

    def denied(self, *a, **k):
        raise PermissionError(errno.EACCES, "denied")

    monkeypatch.setattr(Path, "read_text", denied)
    with pytest.raises(UserError) as info:
        M.load_manifest_file(p)
    assert info.value.message == f"{p}: permission denied (cannot read it)"
    assert info.value.hint == "give yourself read permission (chmod u+r)"


def test_read_manifest_directory_checks(tmp_path):
    with pytest.raises(UserError) as info:
        M.read_manifest(tmp_path / "missing")
    assert info.value.message == f"{tmp_path / 'missing'}: no such directory"
    (tmp_path / "f").write_text("")
    with pytest.raises(UserError) as info:
        M.read_manifest(tmp_path / "f")
    assert info.value.message == f"{tmp_path / 'f'}: not a directory"
    with pytest.raises(UserError) as info:
        M.read_manifest(tmp_path)
    assert info.value.message == f"{tmp_path}: not a dftseq run directory (no manifest.json)"
    assert info.value.hint == ("run directories are made by `dftseq train`; `dftseq ls` "
                               "lists them")
    (tmp_path / M.FILENAME).write_text(json.dumps(_good_manifest()))
    assert M.read_manifest(str(tmp_path))["run_id"] == "r"
    m = M.load_manifest(tmp_path)
    assert m.path == tmp_path / M.FILENAME and m.data["run_id"] == "r"


def test_effective_status(monkeypatch):
    import socket

    here = socket.gethostname()
    now = datetime(2026, 1, 1, 0, 10, tzinfo=timezone.utc)
    beat = "2026-01-01T00:09:00Z"  # 60 s before now
    run = {"status": "running", "heartbeat_utc": beat}
    assert M.effective_status({"status": "completed"}) == "completed"
    assert M.effective_status({}) == "?"
    assert M.effective_status(run, now) == "running"  # exactly STALE_AFTER_S old
    assert M.effective_status(run, now + timedelta(seconds=0.001)) == "dead"
    assert M.effective_status({"status": "running"}, now) == "dead"  # never beat
    assert M.effective_status({"status": "running", "started_utc": beat}, now) == "running"
    alive = {**run, "host": {"hostname": here, "pid": os.getpid()}}
    assert M.effective_status(alive, now) == "running"
    monkeypatch.setattr(M, "_pid_alive", lambda pid: False)
    assert M.effective_status(alive, now) == "dead"
    elsewhere = {**run, "host": {"hostname": "elsewhere.invalid", "pid": os.getpid()}}
    assert M.effective_status(elsewhere, now) == "running"
    assert M.effective_status({**run, "host": {"hostname": here, "pid": "1"}}, now) == "running"
    assert M.effective_status({**run, "host": None}, now) == "running"
    assert M.effective_status(alive) == "dead"  # its heartbeat is long past


def test_pid_alive(monkeypatch):
    import subprocess
    import sys

    assert M._pid_alive(os.getpid())
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    assert not M._pid_alive(p.pid)
    z = subprocess.Popen([sys.executable, "-c", "pass"])
    import time

    deadline = time.monotonic() + 60
    while Path(f"/proc/{z.pid}/stat").read_text().rsplit(")", 1)[-1].split()[0] != "Z":
        assert time.monotonic() < deadline
        time.sleep(0.01)
    assert not M._pid_alive(z.pid)  # a zombie
    z.wait()

    def denied(pid, sig):
        raise PermissionError

    monkeypatch.setattr(M.os, "kill", denied)
    assert M._pid_alive(12345)


# ------------------------------------------------------------------------ provenance


def test_provenance(tmp_path):
    import platform
    import socket

    import h5py

    from dftseq.record import provenance as P

    h = P.host_info()
    assert h == {"hostname": socket.gethostname(), "platform": platform.platform(),
                 "python": platform.python_version(), "cpu_count": os.cpu_count(),
                 "pid": os.getpid()}
    v = P.package_versions()
    assert list(v) == [*P.PACKAGES, "hdf5"] and v["hdf5"] == h5py.version.hdf5_version
    import numpy

    assert v["numpy"] == numpy.__version__
    text = P.environment_text()
    lines = text.splitlines()
    assert text.endswith("\n") and lines == sorted(lines, key=lambda ln: ln.split("==")[0].lower())
    assert f"numpy=={numpy.__version__}" in lines
    assert len({ln.split("==")[0].lower() for ln in lines}) == len(lines)
    import dftseq

    assert P.source_root() == Path(dftseq.__file__).resolve().parent.parent
    assert P.git_info(tmp_path) == (None, None)
    assert P._git(tmp_path / "missing", "status") is None


def _git_checkout(path):
    """A git repository at ``path`` with one commit of ``a.txt`` ("one"); returns a
    function that runs git there."""
    import subprocess

    def git(*args):
        subprocess.run(["git", "-C", str(path), *args], check=True, capture_output=True)

    git("init", "-q", "-b", "main")
    git("config", "user.email", "t@t")
    git("config", "user.name", "t")
    (path / "a.txt").write_text("one\n")
    git("add", "a.txt")
    git("commit", "-qm", "c")
    return git


def test_git_info_of_a_checkout(tmp_path, monkeypatch):
    import subprocess

    from dftseq.record import provenance as P

    git = _git_checkout(tmp_path)
    head = subprocess.run(["git", "-C", str(tmp_path), "rev-parse", "HEAD"], check=True,
                          capture_output=True, text=True).stdout.strip()
    (tmp_path / "untracked.txt").write_text("u")
    assert P.git_info(tmp_path) == ({"commit": head, "dirty": False, "branch": "main"}, None)
    (tmp_path / "a.txt").write_text("two\n")
    info, diff = P.git_info(tmp_path)
    assert info == {"commit": head, "dirty": True, "branch": "main"}
    assert "-one\n+two\n" in diff
    monkeypatch.setattr(P, "_MAX_DIFF_BYTES", 10)
    _, short = P.git_info(tmp_path)
    assert short == diff[:10] + "\n[diff truncated]\n"
    git("checkout", "-q", "--detach")
    assert P.git_info(tmp_path)[0]["branch"] == "HEAD"


# ------------------------------------------------------------------------- integrity


def test_domain_descriptions_and_checks(tmp_path):
    """The bad value is shown as a number (``1.5``, as docs/hdf5.md shows it), not as
    numpy 2's ``np.float64(1.5)``."""
    from dftseq.record import integrity as I

    assert I.Domain(0, 1).describe() == "values in [0, 1]"
    assert I.Domain(-1).describe() == "values >= -1"
    assert I.Domain(0.5, 2.25).describe() == "values in [0.5, 2.25]"
    assert I.Domain().describe() == "finite values"
    assert I.Domain(high=3).describe() == "finite values"
    p = tmp_path / "d.h5"
    ok = np.array([[0.0, 1.0], [0.5, 0.25]])
    assert I.check_domain(p, "curves/policy_correctness", ok) is ok
    with pytest.raises(UserError) as info:
        I.check_domain(p, "curves/policy_correctness", np.array([[0.0, 1.5], [2.0, -0.5]]))
    assert info.value.message == (f"{p}: damaged: curves/policy_correctness holds 1.5 at "
                                  "[0, 1], expected values in [0, 1] (3 such value(s))")
    assert info.value.hint == I.HINT
    with pytest.raises(UserError) as info:
        I.check_domain(p, "trials/discovery_transition", np.array([3, -2]))
    assert info.value.message == (f"{p}: damaged: trials/discovery_transition holds -2.0 at "
                                  "[1], expected values >= -1 (1 such value(s))")
    with pytest.raises(UserError, match=r"holds nan at \[0\], expected finite values"):
        I.check_domain(p, "values", np.array([np.nan]))
    with pytest.raises(UserError, match=r"holds inf"):
        I.check_domain(p, "curves/margins", np.array([np.inf]))
    I.check_domain(p, "unknown", np.array([np.nan]))
    I.check_domain(p, "values", np.array(["x"]))
    I.check_domain(p, "values", np.zeros(0))
    I.check_domain(p, "trials/index", np.array([0], dtype=np.uint8))
    with pytest.raises(UserError) as info:
        I.check_domain(p, "trials/index", np.array(-1))
    assert info.value.message == (f"{p}: damaged: trials/index holds -1.0, expected "
                                  "values >= 0 (1 such value(s))")


def test_a_domain_that_allows_nan(tmp_path, monkeypatch):
    from dftseq.record import integrity as I

    monkeypatch.setitem(I.DOMAINS, "x", I.Domain(nan=True))
    I.check_domain(tmp_path, "x", np.array([np.nan, 1.0]))
    with pytest.raises(UserError):
        I.check_domain(tmp_path, "x", np.array([np.nan, -np.inf]))


def test_read_names_what_it_cannot_read(tmp_path):
    import h5py

    from dftseq.record import integrity as I

    p = tmp_path / "f.h5"
    with h5py.File(p, "w") as f:
        f["a"] = np.arange(4)
        f.create_group("g")
        assert I.read(f, "a", p).tolist() == [0, 1, 2, 3]
        assert I.read(f, "a", p, lambda ds: ds[1:3]).tolist() == [1, 2]
        with pytest.raises(UserError) as info:
            I.read(f, "g", p)
        assert info.value.message == f"{p}: damaged: g is not a dataset"
        with pytest.raises(UserError) as info:
            I.read(f, "b", p)
        assert info.value.message == f"{p}: damaged: dataset b is missing"
        with pytest.raises(UserError) as info:
            I.read(f, "a", p, lambda ds: ds[7, 7])
        assert info.value.message.startswith(f"{p}: damaged: dataset a cannot be read (")
        assert info.value.hint == I.HINT
        f["c"] = np.array([5.0])
        with pytest.raises(UserError, match="holds 5.0"):
            f2 = f
            I.DOMAINS["c"] = I.Domain(0, 1)
            try:
                I.read_checked(f2, "c", p)
            finally:
                del I.DOMAINS["c"]


def test_short_error_text():
    from dftseq.record import integrity as I

    assert I._short(ValueError("")) == "ValueError"
    assert I._short(ValueError("  first\nsecond")) == "first"
    assert I._short(ValueError("x" * 300)) == "x" * 160


def _h5(path, c=2, have=None, **attrs):
    import h5py

    with h5py.File(path, "w") as f:
        f.attrs["n_checkpoints"] = c
        for k, v in attrs.items():
            f.attrs[k] = v
        f["checkpoints/transition"] = np.arange(have if have is not None else c) * 10
    return path


def test_n_checkpoints_checks(tmp_path):
    import h5py

    from dftseq.record import integrity as I

    p = _h5(tmp_path / "a.h5", 2, 3)
    with h5py.File(p) as f:
        assert I.n_checkpoints(f, p) == 2
    for value in (-1, 1.5, np.array([1, 2])):
        _h5(p, value, 3)
        with h5py.File(p) as f, pytest.raises(UserError) as info:
            I.n_checkpoints(f, p)
        got = info.value.message
        assert got.startswith(f"{p}: damaged: n_checkpoints is ")
        assert got.endswith(", expected a count >= 0")
    _h5(p, 4, 3)
    with h5py.File(p) as f, pytest.raises(UserError) as info:
        I.n_checkpoints(f, p)
    assert info.value.message == (f"{p}: damaged: n_checkpoints is 4 but "
                                  "checkpoints/transition holds 3")
    _h5(p, 3, 3)
    with h5py.File(p) as f:
        assert I.n_checkpoints(f, p) == 3
    with h5py.File(p, "w") as f:
        pass
    with h5py.File(p) as f, pytest.raises(UserError) as info:
        I.n_checkpoints(f, p)
    assert info.value.message == f"{p}: damaged: the root attribute n_checkpoints is missing"
    with h5py.File(p, "w") as f:
        f.attrs["n_checkpoints"] = np.uint8(0)
    with h5py.File(p) as f, pytest.raises(UserError) as info:
        I.n_checkpoints(f, p)
    assert info.value.message.startswith(f"{p}: damaged: dataset checkpoints/transition "
                                         "cannot be read (")


def test_check_names_and_checkpoints(tmp_path):
    import h5py

    from dftseq.record import integrity as I

    p = tmp_path / "n.h5"
    with h5py.File(p, "w") as f:
        f.attrs["n_checkpoints"] = 2
        f["checkpoints/transition"] = np.array([0, 10, 99])
        f["checkpoint"] = np.array([0, 10, 55])  # beyond n_checkpoints: not data
        f.attrs["state_names"] = np.array([b"a", b"b"])
        f["state"] = np.array([b"a", b"b"])
        f["trial"] = np.array([3, 4])
        f["trials/index"] = np.array([3, 4])
        f["trials/trial"] = np.array([3, 4])
    with h5py.File(p) as f:
        I.check_names(f, p)
    cases = [
        ("state", np.array([b"a", b"c"]), "the coordinate state differs from the names in "
         "state_names"),
        ("trials/index", np.array([3, 5]), "the coordinate trial differs from trials/index"),
        ("trials/trial", np.array([3, 5]), "the coordinate trials/trial differs from the "
         "root's trial"),
        ("checkpoint", np.array([0, 11, 20]), "the coordinate checkpoint differs from "
         "checkpoints/transition"),
    ]
    for name, value, problem in cases:
        with h5py.File(p, "r+") as f:
            old = f[name][()]
            f[name][...] = value
        with h5py.File(p) as f, pytest.raises(UserError) as info:
            I.check_names(f, p)
        assert info.value.message == f"{p}: damaged: {problem}"
        with h5py.File(p, "r+") as f:
            f[name][...] = old
    assert I._text_list(np.array([b"x", "y"], dtype=object)) == ["x", "y"]
    assert I._text_list(np.array([[1, 2]])) == ["1", "2"]
    assert I._text_list(b"\xffa") == ["\ufffda"]


def test_checkpoint_axis():
    from types import SimpleNamespace

    from dftseq.record import integrity as I

    two, one = SimpleNamespace(ndim=2), SimpleNamespace(ndim=1)
    for name in ("checkpoints/transition", "checkpoint", "curves/checkpoint",
                 "checkpoints/checkpoint"):
        assert I.checkpoint_axis(name, one) == 0
    assert I.checkpoint_axis("curves/epsilon", two) == 1
    assert I.checkpoint_axis("curves/trial", one) is None
    assert I.checkpoint_axis("values", two) == 1 and I.checkpoint_axis("values", one) is None
    assert I.checkpoint_axis("trials/index", two) is None


def test_verify_reads_only_complete_checkpoints(tmp_path):
    import h5py

    from dftseq.record import integrity as I

    p = tmp_path / "v.h5"
    with h5py.File(p, "w") as f:
        f.attrs["n_checkpoints"] = 2
        f["checkpoints/transition"] = np.array([0, 10, 5])
        f["curves/policy_correctness"] = np.array([[0.5, 1.0, 7.0]])
        f["trials/index"] = np.array([0])
    with h5py.File(p) as f:
        assert I.verify(p, f) == 2
    with h5py.File(p, "r+") as f:
        f["curves/policy_correctness"][0, 1] = 1.5
    with h5py.File(p) as f, pytest.raises(UserError, match="policy_correctness holds 1.5"):
        I.verify(p, f)
    with h5py.File(p, "r+") as f:
        f["curves/policy_correctness"][0, 1] = 1.0
        f["checkpoints/transition"][1] = 0
    with h5py.File(p) as f, pytest.raises(UserError) as info:
        I.verify(p, f)
    assert info.value.message == f"{p}: damaged: checkpoints/transition does not increase"


def test_open_error(tmp_path):
    from dftseq.record import integrity as I

    e = I.open_error(tmp_path / "x", PermissionError(errno.EACCES, "no"))
    assert e.message == f"{tmp_path / 'x'}: permission denied (cannot read it)"
    assert e.hint == "give yourself read permission (chmod u+r), or run as its owner"
    assert I.open_error(tmp_path / "x", OSError(errno.EPERM, "no")).message.endswith(
        "permission denied (cannot read it)")
    (tmp_path / "empty").write_bytes(b"")
    e = I.open_error(tmp_path / "empty", OSError("bad"))
    assert e.message == f"{tmp_path / 'empty'}: empty file (0 bytes)" and e.hint == I.HINT
    (tmp_path / "junk").write_bytes(b"junk")
    e = I.open_error(tmp_path / "junk", OSError("bad\nmore"))
    assert e.message == f"{tmp_path / 'junk'}: not a readable HDF5 file: corrupt or truncated (bad)"
    assert e.hint == ("the other files of the run directory are intact; restore data.h5 from "
                      "a copy, or rerun")
    e = I.open_error(tmp_path / "missing", OSError("gone"))
    assert e.message.endswith("corrupt or truncated (gone)")


# ------------------------------------------------------------------------------ dims


def test_series_names():
    from dftseq.record import dims as D

    assert D.series_name("trial") == "sample_trial"
    assert D.series_name("nodes/x") == "nodes/x"
    assert D.series_name("timeline/trial") == "timeline/attempt_trial"
    assert D.series_name("a/timeline/state") == "a/timeline/attempt_state"
    assert D.series_name("timeline2/state") == "timeline2/sample_state"
    assert D.series_name("checkpoint") == "sample_checkpoint"
    for name in ("sample_trial", "attempt_state", "sample_x", "trial", "attempt_decision_state"):
        assert D.logical_name(name) == {"sample_trial": "trial", "attempt_state": "state",
                                        "sample_x": "sample_x", "trial": "trial",
                                        "attempt_decision_state": "decision_state"}[name]


def test_find_series_and_scales(tmp_path):
    import h5py

    from dftseq.record import dims as D

    with h5py.File(tmp_path / "s.h5", "w") as f:
        g = f.create_group("fields")
        assert D.find_series(g, "trial") is None
        g["trial"] = np.zeros(1)
        assert D.find_series(g, "trial") == "trial"
        g["sample_trial"] = np.zeros(1)
        assert D.find_series(g, "trial") == "sample_trial"
        root = D.root_scales(f, np.array([4, 5]), {"states": ["a"], "targets": ["t1", "t2"],
                                                   "decision_states": []})
        assert set(root) == {"trial", "checkpoint", "state", "target", "decision_state"}
        assert root["trial"][()].tolist() == [4, 5] and root["trial"].dtype == np.int64
        assert root["checkpoint"].maxshape == (None,) and root["checkpoint"].chunks == (1,)
        assert root["checkpoint"].fletcher32 and root["checkpoint"].shape == (0,)
        assert root["checkpoint"].attrs["units"] == "transitions"
        assert root["trial"].attrs["description"] == "global trial index (the seed's spawn key)"
        assert [x.decode() for x in root["target"][()]] == ["t1", "t2"]
        assert root["state"].is_scale and root["trial"].maxshape == (2,)
        groups = D.group_scales(f, root)
        assert {k: sorted(v) for k, v in groups.items()} == {
            "curves": ["checkpoint", "decision_state", "trial"], "trials": ["trial"],
            "checkpoints": ["checkpoint"]}
        assert groups["trials"]["trial"][()].tolist() == [4, 5]
        assert groups["trials"]["trial"].attrs["description"] == root["trial"].attrs["description"]
        assert groups["curves"]["checkpoint"].maxshape == (None,)
        assert groups["curves"]["trial"].maxshape == (2,)
        d = D.dimension(f, "dim", 3)
        assert d.shape == (3,) and d.maxshape == (3,) and d.chunks != (1024,)
        assert not d.fletcher32
        assert d.dtype == np.float32
        assert d.attrs["NAME"] == D.NOT_A_VARIABLE.encode()
        g2 = D.dimension(f, "grow", 2, growing=True)
        assert g2.maxshape == (None,) and g2.chunks == (1024,) and g2.fletcher32
        ds = f.create_dataset("curves/x", data=np.zeros((2, 0)), maxshape=(2, None))
        assert not D.is_attached(ds) and D.is_attached(root["trial"])
        D.attach(ds, [root["trial"], root["checkpoint"]])
        assert [dm.label for dm in ds.dims] == ["trial", "checkpoint"]
        assert D.is_attached(ds)


def test_label_field_log(tmp_path):
    import h5py

    from dftseq.record import dims as D

    with h5py.File(tmp_path / "l.h5", "w") as f:
        g = f.create_group("fields")
        D.label_field_log(g)  # no time: nothing
        assert list(g) == []
        g["time"] = np.zeros((2, 2))
        D.label_field_log(g)  # a time that is not 1-D: nothing
        assert list(g) == ["time"]
        del g["time"]
        g["time"] = np.arange(3.0)
        g["u"] = np.zeros((3, 4))
        g["short"] = np.zeros(2)
        g["scalar"] = np.float64(1)
        g["timeline/trial"] = np.zeros(5)
        g["timeline/x"] = np.zeros((2, 3))
        g["demo/time"] = np.arange(2.0)
        g["demo/y"] = np.zeros(2)
        D.label_field_log(g)
        assert g["time"].is_scale
        assert [dm.label for dm in g["u"].dims] == ["time", "u_1"]
        assert g["u_1"].shape == (4,)
        assert not D.is_attached(g["short"]) and not D.is_attached(g["demo/y"])
        assert [dm.label for dm in g["timeline/trial"].dims] == ["attempt"]
        assert [dm.label for dm in g["timeline/x"].dims] == ["attempt", "timeline_x_1"]
        assert g["attempt"].shape == (5,)
        del g["timeline/trial"]
        g.create_dataset("timeline/trial", data=np.zeros(7))
        D.label_field_log(g)
        assert g["attempt"].shape == (7,)
        D.label_field_log(g)
        assert g["attempt"].shape == (7,)


# ------------------------------------------------------------- writer and reader


NAMES = {"states": ["s0", "s1", "s2"], "targets": ["t0", "t1"], "behaviours": ["b0", "b1"],
         "decision_states": ["d0"], "sequence": ["b0", "b1"]}


class _CP:
    """One checkpoint of 2 trials with every value known."""

    def __init__(self, k: int, transition: int):
        self.transition = transition
        self.policy_correctness = np.array([0.25 * k, 0.5])
        self.margins = np.array([[k + 0.5], [-1.0]])
        self.cumulative_reward = np.array([k * 1.0, 2.0])
        self.epsilon = np.array([0.5 ** k, 0.1])
        self.episodes = np.array([k, 0])
        self.time_steps = np.array([7 * transition, 3])
        self.values = np.full((2, 3, 2), float(k))


def _trial_fields(k: int) -> dict:
    return {"discovery_transition": [10 * k, -1], "convergence_transition": [-1, -1],
            "discovery_time_step": [70 * k, -1], "learned_transition": [-1, 5],
            "learned_time_step": [-1, 35]}


def _make_run(tmp_path: Path, checkpoints: int = 3, events: bool = False,
              manifest: dict | None = None) -> Path:
    from dftseq.record.writer import RunWriter

    run = tmp_path / "run"
    run.mkdir()
    data = {"schema": M.SCHEMA, "run_id": "r1", "status": "completed", "task": "tk",
            "learner": "tlearn", "transitions": 20, "checkpoint_every": 10}
    data.update(manifest or {})
    (run / M.FILENAME).write_text(json.dumps(data))
    with RunWriter.create(run / S.FILENAME, trial_ids=np.array([4, 9]), names=NAMES,
                          value_shape=(3, 2), events=events, attrs={"note": "x"}) as w:
        for k in range(checkpoints):
            w.append_checkpoint(_CP(k, 10 * k), _trial_fields(k))
    return run


def test_written_run_reads_back_exactly(tmp_path):
    from dftseq.record.reader import read_run

    run = _make_run(tmp_path)
    rec = read_run(run)
    assert rec.n_trials == 2 and rec.n_checkpoints == 3
    assert rec.trial_index.tolist() == [4, 9] and rec.transitions.tolist() == [0, 10, 20]
    np.testing.assert_array_equal(rec.policy_correctness, [[0, 0.25, 0.5], [0.5, 0.5, 0.5]])
    assert rec.curves["policy_correctness"].dtype == np.float32
    np.testing.assert_array_equal(rec.curves["epsilon"], [[1, 0.5, 0.25], [0.1, 0.1, 0.1]])
    np.testing.assert_array_equal(rec.curves["episodes"], [[0, 1, 2], [0, 0, 0]])
    np.testing.assert_array_equal(rec.curves["time_steps"], [[0, 70, 140], [3, 3, 3]])
    np.testing.assert_array_equal(rec.curves["cumulative_reward"], [[0, 1, 2], [2, 2, 2]])
    np.testing.assert_array_equal(rec.margins[:, :, 0], [[0.5, 1.5, 2.5], [-1, -1, -1]])
    assert rec.values.shape == (2, 3, 3, 2) and rec.values[0, 2, 1, 1] == 2.0
    assert rec.final_values().tolist() == np.full((2, 3, 2), 2.0).tolist()
    assert rec.trials["discovery_transition"].tolist() == [20, -1]
    assert rec.trials["learned_time_step"].tolist() == [-1, 35]
    assert set(rec.trials) == set(S.TRIAL_FIELDS) - {"index"}
    assert rec.names == NAMES and rec.attrs["note"] == "x"
    assert rec.attrs["n_checkpoints"] == 3 and rec.attrs["dftseq_schema"] == S.SCHEMA
    assert rec.run_id == "r1" and rec.task == "tk" and rec.learner == "tlearn"
    assert rec.status == "completed" and rec.h5_path == run / S.FILENAME
    assert rec.field_names == []
    assert read_run(run, values=False).values is None
    from dftseq.record.reader import verify_run

    assert verify_run(run) == 3


def test_record_properties_without_manifest_fields(tmp_path):
    from dftseq.record.reader import RunRecord

    r = RunRecord(tmp_path / "name", {}, "?", {}, {}, np.zeros(0), np.zeros(0), {},
                  np.zeros(0), None)
    assert (r.run_id, r.task, r.learner) == ("name", "?", "?")
    assert r.final_values() is None and r.trials == {} and r.field_names == []
    r2 = RunRecord(tmp_path, {}, "?", {}, {}, np.zeros(1), np.zeros(0), {}, np.zeros(0),
                   np.zeros((1, 0, 1, 1)))
    assert r2.final_values() is None


def test_writer_lengths_reopen_and_events(tmp_path):
    import h5py

    from dftseq.record.writer import RunWriter, to_event_rows

    run = _make_run(tmp_path, checkpoints=2, events=True)
    with h5py.File(run / S.FILENAME, "r") as f:
        full = RunWriter(f).lengths()
    with RunWriter.reopen(run / S.FILENAME, {"n_checkpoints": 1}) as w:
        assert w.lengths() == {k: 0 if k != "n_checkpoints" else 1 for k in full}
    with RunWriter.reopen(run / S.FILENAME, full) as w:
        before = w.lengths()
        assert before["n_checkpoints"] == 2 and before["checkpoints/transition"] == 2
        assert before["curves/policy_correctness"] == 2 and before["values"] == 2
        assert before["events/transitions"] == 0
        w.append_events({"trial": np.array([0, 1]), "reward": np.array([0.5, 1.5])})
        w.append_events(np.zeros(0, S.EVENT_DTYPE))
        w.append_series("u", np.arange(6.0).reshape(3, 2))
        w.append_series("u", np.arange(2.0).reshape(1, 2))
        with pytest.raises(ValueError, match="leading time axis"):
            w.append_series("v", np.float64(1))
        w.set_attrs("fields/sub", {"a": 1})
        w.set_attrs("fields/u", {"b": 2})
        assert w.lengths()["fields/u"] == 4 and w.lengths()["events/transitions"] == 2
        w.append_checkpoint(_CP(2, 20), _trial_fields(2))
        mid = w.lengths()
    from dftseq.record.reader import read_events

    ev = read_events(run)
    assert ev["trial"].tolist() == [0, 1] and ev["reward"].tolist() == [0.5, 1.5]
    assert ev["transition"].tolist() == [-1, -1] and ev["outcome"].tolist() == [255, 255]
    with h5py.File(run / S.FILENAME) as f:
        assert f["fields/u"][()].tolist() == [[0, 1], [2, 3], [4, 5], [0, 1]]
        assert f["fields/sub"].attrs["a"] == 1 and f["fields/u"].attrs["b"] == 2
        assert f["fields/u"].chunks[0] == S.chunk_rows(16, 4096)
        assert f["fields/u"].compression is None
    with RunWriter.reopen(run / S.FILENAME, {**before, "n_checkpoints": 2}) as w:
        after = w.lengths()
    assert after == {**before, "fields/u": 0}
    assert mid["n_checkpoints"] == 3
    rows = to_event_rows({"state": [3]})
    assert rows.dtype == S.EVENT_DTYPE and rows["state"].tolist() == [3]
    assert rows["trial"].tolist() == [-1] and len(to_event_rows({})) == 0


def test_writer_layout_attributes(tmp_path):
    import h5py

    run = _make_run(tmp_path, checkpoints=1)
    with h5py.File(run / S.FILENAME) as f:
        assert f["trials/discovery_transition"].attrs["units"] == "transitions"
        assert "units" not in f["trials/index"].attrs
        assert f["trials/index"].attrs["long_name"] == "index"
        assert f["trials/discovery_time_step"].attrs["long_name"] == "discovery time step"
        assert f["checkpoints/transition"].attrs["units"] == "transitions"
        assert f["curves/time_steps"].attrs["units"] == "time steps"
        assert "units" not in f["curves/epsilon"].attrs
        assert f["curves/epsilon"].attrs["dims"] == "trial,checkpoint"
        assert f["curves/margins"].attrs["dims"] == "trial,checkpoint,decision_state"
        assert f["values"].attrs["dims"] == "trial,checkpoint,state,target"
        assert f["curves/policy_correctness"].fillvalue != f["curves/policy_correctness"].fillvalue
        assert f["curves/episodes"].fillvalue == -1
        assert f["curves/epsilon"].compression == "gzip"
        assert f["curves/epsilon"].fletcher32 and f["curves/epsilon"].shuffle
        assert f["curves/epsilon"].chunks == (2, 1)
        assert f["curves/margins"].chunks == (2, 1, 1)
        assert f["values"].chunks == (2, 1, 3, 2)
        assert f["curves/epsilon"].maxshape == (2, None)
        assert [d.label for d in f["values"].dims] == ["trial", "checkpoint", "state", "target"]
        assert list(f.attrs["state_names"]) == ["s0", "s1", "s2"]
        assert "events" not in f and S.FIELDS_GROUP in f
        assert f["trials/index"][()].tolist() == [4, 9]
        assert f["trials/index"].dtype == np.int64 and f["trials/index"].chunks is None


def test_writer_without_values(tmp_path):
    from dftseq.record.writer import RunWriter

    with RunWriter.create(tmp_path / "d.h5", trial_ids=[0], names=NAMES, value_shape=None,
                          events=False, attrs={}) as w:
        assert "values" not in w.f
        assert all(name != "values" for _, _, name in w._rows)
        assert len(w._rows) == 4 + len(S.CURVES) + 1  # transition + 3 scales + curves, margins
    with pytest.raises(FileExistsError):
        RunWriter.create(tmp_path / "d.h5", trial_ids=[0], names=NAMES, value_shape=None,
                         events=False, attrs={})


def test_writer_close_twice_and_json_attr(tmp_path):
    from dftseq.record.writer import RunWriter, json_attr

    w = RunWriter.create(tmp_path / "d.h5", trial_ids=[0], names=NAMES, value_shape=None,
                         events=False, attrs={})
    w.close()
    w.close()
    assert json_attr({"b": 1, "a": [1]}) == '{"a": [1], "b": 1}'


def test_open_h5_refusals(tmp_path):
    import h5py

    from dftseq.record.reader import open_h5

    with pytest.raises(UserError) as info:
        open_h5(tmp_path)
    assert info.value.message == (f"{tmp_path / S.FILENAME}: missing (the run stopped before "
                                  "writing its data)")
    assert info.value.hint == ("`dftseq ls` shows the run's status; manifest.json has the "
                               "error, if any")
    (tmp_path / S.FILENAME).mkdir()
    with pytest.raises(UserError) as info:
        open_h5(tmp_path)
    assert info.value.message == f"{tmp_path / S.FILENAME}: a directory, not the run's data file"
    assert info.value.hint == "`dftseq ls` shows the run's status; rerun it"
    (tmp_path / S.FILENAME).rmdir()
    with h5py.File(tmp_path / S.FILENAME, "w") as f:
        f.attrs["dftseq_schema"] = "other/1"
    with pytest.raises(UserError) as info:
        open_h5(tmp_path)
    assert info.value.message == (f"{tmp_path / S.FILENAME}: not a dftseq data file (schema "
                                  f"'other/1', want {S.SCHEMA})")
    with h5py.File(tmp_path / S.FILENAME, "w"):
        pass
    with pytest.raises(UserError, match=r"\(schema None, want"):
        open_h5(tmp_path)
    (tmp_path / S.FILENAME).write_bytes(b"junk")
    with pytest.raises(UserError, match="not a readable HDF5 file"):
        open_h5(tmp_path)


def test_decode():
    from dftseq.record.reader import _decode

    assert _decode(b"ab") == "ab"
    assert _decode(np.array([b"a", b"b"], dtype=object)) == ["a", "b"]
    assert _decode(np.array(["x"])) == ["x"]
    assert _decode(np.int64(3)) == 3 and type(_decode(np.int64(3))) is int
    assert _decode(np.arange(2)).tolist() == [0, 1]
    assert _decode("s") == "s"


def test_recorded_result_by_hand(tmp_path):
    from dftseq.record.reader import recorded_result

    run = _make_run(tmp_path)
    progress, result = recorded_result(run)
    assert progress == {"transitions_done": 20, "checkpoints": 3}
    assert result["trials"] == 2 and result["final_policy_correctness_mean"] == 0.5
    assert result["discovery_rate"] == 0.5 and result["discovery_transition_median"] == 20.0
    assert result["convergence_rate"] == 0.0 and result["learned_rate"] == 0.5


def test_recorded_result_ignores_discoveries_after_the_last_checkpoint(tmp_path):
    import h5py

    from dftseq.record.reader import recorded_result

    run = _make_run(tmp_path)
    with h5py.File(run / S.FILENAME, "r+") as f:
        f["trials/discovery_transition"][...] = [21, 20]
        f["curves/policy_correctness"][...] = 1.0
    progress, result = recorded_result(run)
    assert result["discovery_rate"] == 0.5 and result["discovery_transition_median"] == 20.0
    assert result["convergence_rate"] == 1.0 and result["convergence_transition_median"] == 0
    with h5py.File(run / S.FILENAME, "r+") as f:
        f.attrs["n_checkpoints"] = 0
    assert recorded_result(run) == ({"transitions_done": 0, "checkpoints": 0}, None)


def test_expected_checkpoints_and_damage():
    from dftseq.record.reader import damage_of, expected_checkpoints

    assert expected_checkpoints({"transitions": 20, "checkpoint_every": 10}) == 3
    assert expected_checkpoints({"transitions": 25, "checkpoint_every": 10}) == 4
    assert expected_checkpoints({"transitions": 0, "checkpoint_every": 1}) == 1
    assert expected_checkpoints({"transitions": 5, "checkpoint_every": 0}) is None
    assert expected_checkpoints({"transitions": "5", "checkpoint_every": 1}) is None
    assert expected_checkpoints({"transitions": 5}) is None
    done = {"status": "completed", "transitions": 20, "checkpoint_every": 10}
    assert damage_of(done, {"checkpoints": 3, "transitions_done": 20}) is None
    assert damage_of(done, {"checkpoints": 2, "transitions_done": 10}) == (
        "data.h5 holds 2 checkpoints, a completed run has 3")
    assert damage_of(done, {"checkpoints": 3, "transitions_done": 19}) == (
        "data.h5 ends at transition 19, the run at 20")
    assert damage_of({**done, "progress": {"checkpoints": 4}},
                     {"checkpoints": 3, "transitions_done": 20}) == (
        "data.h5 holds 3 checkpoints, the manifest records 4")
    assert damage_of({**done, "progress": {"checkpoints": 3}},
                     {"checkpoints": 3, "transitions_done": 20}) is None
    stopped = {"status": "interrupted", "transitions": 20, "checkpoint_every": 10}
    assert damage_of(stopped, {"checkpoints": 1, "transitions_done": 0}) is None
    assert damage_of({"status": "completed", "transitions": 20},
                     {"checkpoints": 0, "transitions_done": 0}) is None
    assert damage_of({"status": "completed", "progress": None},
                     {"checkpoints": 2, "transitions_done": 0}) == (
        "data.h5 ends at transition 0, the run at None")


def test_recorded_state(tmp_path):
    import h5py

    from dftseq.record.reader import recorded_state, with_recorded_result

    run = _make_run(tmp_path)
    m = json.loads((run / M.FILENAME).read_text())
    data, problem = recorded_state(run, m)
    assert problem is None and data["progress"] == {"transitions_done": 20, "checkpoints": 3}
    assert with_recorded_result(run, m) == data
    short = {**m, "transitions": 30}
    assert recorded_state(run, short)[1] == "data.h5 holds 3 checkpoints, a completed run has 4"
    with h5py.File(run / S.FILENAME, "r+") as f:
        f["curves/policy_correctness"][0, 0] = 2.0
    data, problem = recorded_state(run, m)
    assert data is m and problem.startswith("damaged: curves/policy_correctness holds 2.0")
    import socket

    live = {**m, "status": "running", "heartbeat_utc": M.utc_now(),
            "host": {"hostname": socket.gethostname(), "pid": os.getpid()}}
    assert recorded_state(run, live) == (live, None)


def test_read_run_checks_the_transitions(tmp_path):
    import h5py

    from dftseq.record.reader import read_run

    run = _make_run(tmp_path)
    for name in ("checkpoints/transition", "checkpoint", "curves/checkpoint",
                 "checkpoints/checkpoint"):
        with h5py.File(run / S.FILENAME, "r+") as f:
            f[name][2] = 10
    with pytest.raises(UserError) as info:
        read_run(run)
    assert info.value.message == (f"{run / S.FILENAME}: damaged: checkpoints/transition does "
                                  "not increase")


# --------------------------------------------------------------------------- catalog


def test_find_runs_lists_and_explains(tmp_path):
    from dftseq.record import catalog as C

    root = tmp_path / "runs"
    root.mkdir()
    with pytest.raises(UserError) as info:
        C.find_runs(tmp_path / "missing")
    assert info.value.message == f"{tmp_path / 'missing'}: no such directory"
    assert info.value.hint == ("run `dftseq train` first, or pass the directory that holds "
                               "your runs")
    assert C.find_runs(root) == []
    good = _make_run(root)
    (root / "bad").mkdir()
    (root / "bad" / M.FILENAME).write_text("{")
    (root / "figures" / "x").mkdir(parents=True)
    (root / "figures" / "x" / M.FILENAME).write_text("{}")
    (root / ".hidden").mkdir()
    (root / ".hidden" / M.FILENAME).write_text("{}")
    deep = root / "a" / "b" / "c" / "d"  # four levels below: not visited
    deep.mkdir(parents=True)
    (deep / M.FILENAME).write_text("{}")
    (root / "loop").symlink_to(root / "loop")
    (root / "out").symlink_to(tmp_path)
    (root / "zagain").symlink_to(good)
    entries = C.find_runs(root)
    got = {e.name: (e.status, e.problem) for e in entries}
    assert [e.name for e in entries] == sorted(got)
    assert got["run"] == ("completed", None)
    assert got["bad"][0] == C.UNREADABLE and got["bad"][1].startswith("unreadable manifest (")
    assert got["loop"] == (C.SKIPPED, "symlink loop")
    assert got["out"] == (C.SKIPPED, "link to a directory outside the listed one")
    assert got["zagain"] == (C.SKIPPED, "link to run, listed already")
    assert set(got) == {"run", "bad", "loop", "out", "zagain"}
    (root / "a" / "b" / M.FILENAME).write_text(json.dumps({"schema": M.SCHEMA}))
    assert C.find_runs(root)[0].name == "a/b"  # a run hides what is inside it
    (root / "a" / "b" / M.FILENAME).unlink()
    (root / "a" / "b" / "c" / M.FILENAME).write_text(json.dumps({"schema": M.SCHEMA}))
    assert C.find_runs(root)[0].name == "a/b/c"  # three levels below: listed
    alone = C.find_runs(good)
    assert [(e.name, e.status) for e in alone] == [("run", "completed")]


def test_entry_damaged_and_untouched(tmp_path):
    import time

    import h5py

    from dftseq.record import catalog as C

    run = _make_run(tmp_path)
    assert not C.untouched_since_end(tmp_path)
    time.sleep(0.01)
    (run / M.FILENAME).write_text((run / M.FILENAME).read_text())
    assert C.untouched_since_end(run)
    e = C._entry(run, "run")
    assert e.status == "completed" and e.problem is None and "progress" not in e.manifest
    time.sleep(0.05)  # ctime ticks coarser than a nanosecond
    with h5py.File(run / S.FILENAME, "r+") as f:
        f.attrs["n_checkpoints"] = 2
    assert not C.untouched_since_end(run)
    e = C._entry(run, "run")
    assert e.status == C.DAMAGED
    assert e.problem == "data.h5 holds 2 checkpoints, a completed run has 3"
    assert e.manifest["progress"] == {"transitions_done": 10, "checkpoints": 2}
    (run / S.FILENAME).unlink()
    (run / S.FILENAME).write_bytes(b"")
    assert not C.untouched_since_end(run)
    assert C._entry(run, "run").status == C.DAMAGED
    (run / M.FILENAME).write_text(json.dumps({"schema": M.SCHEMA, "status": 5}))
    e = C._entry(run, "run")
    assert (e.status, e.problem) == (C.UNREADABLE, "damaged manifest: status: expected a "
                                     "string, got 5")
    assert C._problem(run, UserError(f"{run}: x")) == "x"
    assert C._problem(run, UserError(f"{run / M.FILENAME}: y")) == "y"
    assert C._problem(run, UserError("z")) == "z"


def test_catalog_helpers(tmp_path):
    from dftseq.record import catalog as C

    assert C._reason(OSError(errno.ELOOP, "Too many levels")) == "symlink loop"
    assert C._reason(OSError(errno.EACCES, "Permission Denied")) == "permission denied"
    assert C._reason(OSError()) == "OSError"
    assert C._inside(tmp_path, tmp_path) and C._inside(tmp_path / "a" / "b", tmp_path)
    assert not C._inside(tmp_path.parent, tmp_path)
    assert not C._inside(Path(str(tmp_path) + "x"), tmp_path)
    assert not C._is_run(tmp_path)
    (tmp_path / M.FILENAME).mkdir()
    assert not C._is_run(tmp_path)


def test_an_unlistable_directory(tmp_path, monkeypatch):
    from dftseq.record import catalog as C

    (tmp_path / "sub").mkdir()
    real = os.scandir

    def scandir(path):
        if Path(path).name == "sub" or Path(path) == tmp_path / "top":
            raise PermissionError(errno.EACCES, "Permission denied")
        return real(path)

    monkeypatch.setattr(C.os, "scandir", scandir)
    entries = C.find_runs(tmp_path)
    assert [(e.name, e.status, e.problem) for e in entries] == [
        ("sub", C.SKIPPED, "cannot list it: permission denied")]
    (tmp_path / "top").mkdir()
    with pytest.raises(UserError) as info:
        C.find_runs(tmp_path / "top")
    assert info.value.message == f"{tmp_path / 'top'}: cannot list it (permission denied)"


# -------------------------------------------------------------------------- labelled


def test_to_dataset_names_units_and_values(tmp_path):
    from dftseq.record.reader import read_run

    rec = read_run(_make_run(tmp_path, manifest={"agent": "abstract", "world": "w"}))
    ds = rec.to_xarray()
    assert dict(ds.sizes) == {"trial": 2, "checkpoint": 3, "decision_state": 1, "state": 3,
                              "target": 2}
    assert ds["trial"].values.tolist() == [4, 9]
    assert ds["transition"].values.tolist() == [0, 10, 20]
    assert ds["transition"].attrs == {"long_name": "transitions per trial",
                                      "units": "transitions"}
    assert ds["trial"].attrs == {"long_name": "global trial index (the seed's spawn key)"}
    assert ds["state"].values.tolist() == ["s0", "s1", "s2"]
    assert ds["target"].values.tolist() == ["t0", "t1"]
    assert ds["decision_state"].values.tolist() == ["d0"]
    pc = ds["policy_correctness"]
    assert pc.dims == ("trial", "checkpoint")
    assert pc.values.tolist() == rec.policy_correctness.tolist()
    assert pc.attrs["long_name"] == "policy correctness" and "units" not in pc.attrs
    assert pc.attrs["description"] == S.CURVES[0].description
    assert ds["time_steps"].attrs["units"] == "time steps"
    assert ds["margins"].dims == ("trial", "checkpoint", "decision_state")
    assert ds["margins"].attrs == {"long_name": "robustness margin", "description": "value of "
                                   "the correct choice minus the best wrong one"}
    assert ds["values"].dims == ("trial", "checkpoint", "state", "target")
    assert ds["values"].attrs["long_name"] == "value"
    assert ds["values"].attrs["description"] == ("value table: T(s, s') for tlearn, Q(s, b) "
                                                 "otherwise")
    d = ds["discovery_transition"]
    assert d.dims == ("trial",) and d.values.tolist() == [20, -1]
    assert d.attrs == {"long_name": "discovery transition", "units": "transitions",
                       "description": S.TRIAL_FIELDS["discovery_transition"][1]}
    assert ds["discovery_time_step"].attrs["units"] == "time steps"
    assert "units" not in ds["learned_transition"].attrs
    assert ds.attrs == {"run_id": "r1", "task": "tk", "learner": "tlearn", "agent": "abstract",
                        "world": "w"}
    assert "nodes" not in ds
    no_values = read_run(rec.path, values=False).to_xarray()
    assert "values" not in no_values and "state" not in no_values.coords


def test_to_dataframe(tmp_path):
    from dftseq.record.reader import read_run

    rec = read_run(_make_run(tmp_path))
    df = rec.to_dataframe()
    assert list(df.index.names) == ["trial", "checkpoint"]
    assert df.index.tolist() == [(4, 0), (4, 1), (4, 2), (9, 0), (9, 1), (9, 2)]
    assert df["transition"].tolist() == [0, 10, 20, 0, 10, 20]
    assert df["episodes"].tolist() == [0, 1, 2, 0, 0, 0]
    assert set(df.columns) == {"transition", *(c.name for c in S.CURVES)}
    t = rec.to_dataframe("trials")
    assert t.index.name == "trial" and t.index.tolist() == [4, 9]
    assert t["discovery_transition"].tolist() == [20, -1]
    with pytest.raises(ValueError) as info:
        rec.to_dataframe("x")
    assert str(info.value) == "kind must be 'curves' or 'trials', got 'x'"


def test_node_log(tmp_path):
    import h5py

    from dftseq.record.fields import write_field_log
    from dftseq.record.reader import read_run
    from dftseq.record.writer import RunWriter

    run = _make_run(tmp_path)
    with h5py.File(run / S.FILENAME, "r") as f:
        lengths = RunWriter(f).lengths()
    with RunWriter.reopen(run / S.FILENAME, lengths) as w:
        write_field_log(w, {"time": np.array([0.0, 1.0]), "trial": np.array([4, 9]),
                            "nodes": {"eb1.int": np.array([0.5, 0.25]),
                                      "cos": np.array([1.0, 2.0])}})
    rec = read_run(run)
    assert rec.field_names == ["nodes", "sample_trial", "time"]
    ds = rec.to_xarray()
    assert ds["nodes"].dims == ("sample", "node")
    assert ds["node"].values.tolist() == ["cos", "eb1.int"]
    assert ds["behaviour"].values.tolist() == ["", "eb1"]
    assert ds["node_kind"].values.tolist() == ["cos", "int"]
    assert ds["nodes"].values.tolist() == [[1.0, 0.5], [2.0, 0.25]]
    assert ds["time"].values.tolist() == [0.0, 1.0]
    assert ds["time"].attrs == {"long_name": "time step of the sample", "units": "time steps"}
    assert ds["sample_trial"].values.tolist() == [4, 9]
    assert ds["sample_trial"].attrs == {"long_name": "trial of the sample"}
    assert ds["nodes"].attrs == {"long_name": "node activation"}
    assert ds.attrs["run_id"] == "r1"  # the run's attributes survive the merge


def test_labelled_without_xarray(monkeypatch, tmp_path):
    import sys

    from dftseq.record import labelled as L

    monkeypatch.setitem(sys.modules, "xarray", None)
    with pytest.raises(UserError) as info:
        L._xarray()
    assert info.value.message == "to_xarray/to_dataframe need xarray and pandas"
    assert info.value.hint == "pip install 'dftseq[xarray]'"
    assert L._attrs("time", "t") == {"long_name": "t", "units": "time steps"}
    assert L._attrs("x", "y") == {"long_name": "y"}


# ---------------------------------------------------------------------------- fields


def test_write_field_log_kinds(tmp_path):
    import dataclasses

    import h5py

    from dftseq.record.fields import _as_mapping, write_field_log
    from dftseq.record.writer import RunWriter

    @dataclasses.dataclass
    class Inner:
        v: np.ndarray

    class WithDict:
        def to_dict(self):
            return {"time": np.array([0.0]), "w": np.array([3])}

    assert _as_mapping({"a": 1}) == {"a": 1}
    assert _as_mapping(Inner(np.zeros(1)))["v"].tolist() == [0.0]
    with pytest.raises(TypeError) as info:
        _as_mapping(5)
    assert str(info.value) == "cannot record a field log of type int"
    with RunWriter.create(tmp_path / "d.h5", trial_ids=[0], names=NAMES, value_shape=None,
                          events=False, attrs={}) as w:
        write_field_log(w, {"time": np.array([0.0, 1.0]), "inner": Inner(np.array([1, 2])),
                            "names": ["a", "b"], "empty": [], "nums": [1, 2], "label": "L",
                            "n": 3, "x": 0.5, "flag": True, "g": np.int32(7),
                            "zero_d": np.array(1.0), "none": None})
        write_field_log(w, WithDict(), prefix="p/", group="demo")
    with h5py.File(tmp_path / "d.h5") as f:
        g = f["fields"]
        assert g["time"][()].tolist() == [0.0, 1.0] and g["inner/v"][()].tolist() == [1, 2]
        assert sorted(g.attrs) == ["description", "flag", "g", "label", "n", "names", "x"]
        assert [g.attrs[k] for k in ("label", "n", "x", "flag", "g")] == ["L", 3, 0.5, True, 7]
        assert list(g.attrs["names"]) == ["a", "b"]
        assert "zero_d" not in g and "empty" not in g.attrs and "nums" not in g.attrs
        assert [d.label for d in g["inner/v"].dims] == ["time"]
        assert f["demo/p/time"][()].tolist() == [0.0] and f["demo/p/w"][()].tolist() == [3]
        assert [d.label for d in f["demo/p/w"].dims] == ["time"]


def test_field_log_keeps_an_older_files_names(tmp_path):
    import h5py

    from dftseq.record.fields import _stored, write_field_log
    from dftseq.record.writer import RunWriter

    with RunWriter.create(tmp_path / "d.h5", trial_ids=[0], names=NAMES, value_shape=None,
                          events=False, attrs={}) as w:
        assert _stored(w, "trial", "fields") == "sample_trial"
        assert _stored(w, "trial", "nothere") == "sample_trial"
        w.append_series("trial", np.array([1]))  # as files before sample_trial were written
        assert _stored(w, "trial", "fields") == "trial"
        write_field_log(w, {"time": np.array([0.0]), "trial": np.array([2])})
        assert _stored(w, "x", "fields") == "x"
    with h5py.File(tmp_path / "d.h5") as f:
        assert f["fields/trial"][()].tolist() == [1, 2] and "sample_trial" not in f["fields"]


# ------------------------------------------------------------------------------ lock


def test_run_lock(tmp_path, monkeypatch):
    from dftseq.record import lock

    lk = lock.RunLock(tmp_path)
    assert lk.path == tmp_path / "run.lock" and lk.fd is None
    assert not lock.is_locked(tmp_path)  # no lock file
    with lk as held:
        assert held is lk and lk.fd is not None
        assert oct(lk.path.stat().st_mode & 0o777) == oct(0o644 & ~_umask())
        assert lock.is_locked(tmp_path)
        with pytest.raises(UserError) as info:
            lock.RunLock(tmp_path).acquire()
        assert info.value.message == f"{tmp_path}: another dftseq process is writing this run"
        assert info.value.hint == "wait for it to finish, or stop it"
    assert lk.fd is None and not lock.is_locked(tmp_path) and lk.path.is_file()
    lk.release()  # twice: nothing
    lk.acquire()
    lk.release()
    monkeypatch.setattr(lock, "fcntl", None)
    assert not lock.is_locked(tmp_path)
    with lock.RunLock(tmp_path), lock.RunLock(tmp_path):
        pass  # no advisory locks on this system: nothing refuses


def _umask() -> int:
    old = os.umask(0)
    os.umask(old)
    return old


def test_is_locked_when_the_lock_file_cannot_be_opened(tmp_path, monkeypatch):
    from dftseq.record import lock

    (tmp_path / lock.FILENAME).write_text("")

    def refuse(path, flags, *a):
        raise PermissionError(errno.EACCES, "no")

    monkeypatch.setattr(lock.os, "open", refuse)
    assert lock.is_locked(tmp_path) is False


# ------------------------------------------------------------------ writer failures


def test_close_raises_the_flush_error_after_closing(tmp_path, monkeypatch):
    from dftseq.record import writer as W

    w = W.RunWriter.create(tmp_path / "d.h5", trial_ids=[0], names=NAMES, value_shape=None,
                           events=False, attrs={})
    real_flush = w.f.flush
    released = []
    monkeypatch.setattr(W, "release", lambda f: (released.append(f), f.close()))

    def full():
        raise OSError(errno.ENOSPC, "full")

    w.f.flush = full
    with pytest.raises(OSError) as info:
        w.close()
    assert info.value.errno == errno.ENOSPC and released == [w.f]
    assert not w.f.id.valid
    w.f.flush = real_flush


def test_release_closes_every_object(tmp_path):
    import h5py

    from dftseq.record.writer import release

    f = h5py.File(tmp_path / "r.h5", "w")
    ds = f.create_dataset("x", data=np.zeros(3))
    g = f.create_group("g")
    release(f)
    assert not f.id.valid and not ds.id.valid and not g.id.valid
    release(f)  # already closed: nothing
    with h5py.File(tmp_path / "r.h5", "r") as again:
        assert again["x"].shape == (3,)


def test_quiet_h5_teardown_filters_only_h5py_release_errors(monkeypatch):
    import sys
    import types

    from dftseq.record import writer as W

    seen = []
    monkeypatch.setattr(sys, "unraisablehook", lambda info: seen.append(("u", info)))
    monkeypatch.setattr(sys, "excepthook", lambda k, v, tb: seen.append(("e", v)))
    W.quiet_h5_teardown()
    hook = sys.unraisablehook
    W.quiet_h5_teardown()  # installed once
    assert sys.unraisablehook is hook
    h5_err = RuntimeError("Can't decrement id ref count (errno = 28, error message = 'No "
                          "space')")

    class H5Obj:
        def __repr__(self):
            return "<h5py._objects.ObjectID>"

    sys.unraisablehook(types.SimpleNamespace(exc_value=h5_err, object=H5Obj()))
    assert seen == []
    other = types.SimpleNamespace(exc_value=RuntimeError("errno = 5"), object=object())
    sys.unraisablehook(other)
    assert seen == [("u", other)]
    plain = types.SimpleNamespace(exc_value=ValueError("errno = 28"), object=H5Obj())
    sys.unraisablehook(plain)
    assert seen[-1] == ("u", plain)
    assert W._h5_teardown_error(OSError("errno = 28"), "h5py x")
    assert not W._h5_teardown_error(OSError("other"), "h5py x")
    assert not W._h5_teardown_error(None, "h5py")
    err = ValueError("x")
    sys.excepthook(ValueError, err, None)
    assert seen[-1] == ("e", err)


# ------------------------------------------------- what the first mutmut pass showed


def test_catalog_entries_keep_their_path_and_links_inside_are_followed(tmp_path):
    from dftseq.record import catalog as C

    root = tmp_path / "runs"
    root.mkdir()
    run = _make_run(root)
    (root / "alink").symlink_to(run)  # inside the root, visited before run itself
    (root / "up").symlink_to(root)  # the root again
    (root / "bad").mkdir()
    (root / "bad" / M.FILENAME).write_text("{")
    entries = {e.name: e for e in C.find_runs(root)}
    assert set(entries) == {"alink", "up", "bad"}
    assert entries["alink"].problem is None
    import time

    time.sleep(0.05)
    (run / M.FILENAME).write_text((run / M.FILENAME).read_text())  # after data.h5: untouched
    again = {e.name: e for e in C.find_runs(root)}["alink"]
    assert (again.path, again.name, again.status) == (root / "alink", "alink", "completed")
    assert "progress" not in again.manifest
    assert entries["alink"].status == "completed" and entries["alink"].path == root / "alink"
    assert entries["alink"].manifest["run_id"] == "r1"
    assert entries["up"].problem == "link to runs, listed already"
    assert entries["up"].path == root / "up" and entries["up"].manifest == {}
    assert entries["bad"].path == root / "bad" and entries["bad"].manifest == {}


def test_untouched_since_end_needs_a_non_empty_file(tmp_path):
    import time

    from dftseq.record import catalog as C

    run = tmp_path / "r"
    run.mkdir()
    (run / S.FILENAME).write_bytes(b"")
    time.sleep(0.05)
    (run / M.FILENAME).write_text("{}")
    assert not C.untouched_since_end(run)  # empty: never trusted
    (run / S.FILENAME).write_bytes(b"x")
    time.sleep(0.05)
    (run / M.FILENAME).write_text("{}")
    assert C.untouched_since_end(run)  # one byte, older than the manifest


def test_pid_alive_without_procfs_and_with_a_parenthesis_in_the_name(monkeypatch):
    real = Path.read_text

    def stat_of(text):
        def read(self, *a, **k):
            if str(self).startswith("/proc/") and str(self).endswith("/stat"):
                if text is None:
                    raise OSError("no procfs")
                return text
            return real(self, *a, **k)
        return read

    monkeypatch.setattr(Path, "read_text", stat_of(None))
    assert M._pid_alive(os.getpid())  # no procfs: the signal check decides
    monkeypatch.setattr(Path, "read_text", stat_of(f"{os.getpid()} (x) Z (y) S 1 1"))
    assert M._pid_alive(os.getpid())  # the state follows the last ")"
    monkeypatch.setattr(Path, "read_text", stat_of(f"{os.getpid()} (x) S (y) Z 1 1"))
    assert not M._pid_alive(os.getpid())


def test_finish_records_the_error(tmp_path):
    m = M.Manifest(tmp_path / M.FILENAME, {"schema": M.SCHEMA,
                                           "started_utc": "2026-01-01T00:00:00Z"})
    m.finish("failed", error={"type": "ValueError", "message": "m"})
    assert json.loads(m.path.read_text())["error"] == {"type": "ValueError", "message": "m"}


def test_git_is_asked_with_a_timeout_and_staged_changes_count(tmp_path, monkeypatch):
    import subprocess

    from dftseq.record import provenance as P

    git = _git_checkout(tmp_path)
    (tmp_path / "a.txt").write_text("two\n")
    git("add", "a.txt")  # staged: `git diff` alone would show nothing
    info, diff = P.git_info(tmp_path)
    assert info["dirty"] and "-one\n+two\n" in diff
    monkeypatch.setattr(P, "_MAX_DIFF_BYTES", len(diff))
    assert P.git_info(tmp_path)[1] == diff  # exactly at the limit: kept whole
    seen = {}
    real = subprocess.run

    def run(*a, **k):
        seen.update(k)
        return real(*a, **k)

    monkeypatch.setattr(P.subprocess, "run", run)
    P._git(tmp_path, "status")
    assert seen["timeout"] == P._GIT_TIMEOUT_S == 5.0


def test_a_trial_converged_at_transition_zero_stays_converged():
    tr = R.ConvergenceTracker(np.array([0, 5]))
    assert tr.update(np.array([1.0, 1.0]), 10).tolist() == [0, 5]


def test_run_dirs_in_a_missing_nested_directory_and_safe_names(tmp_path):
    d = rundir.create_run_dir(tmp_path / "a" / "b", "n", "l")
    assert d.parent == tmp_path / "a" / "b"
    assert rundir.safe_component("X-a-X") == "X-a-X"


def test_utc_stamp_is_utc_whatever_the_local_zone(monkeypatch):
    import time

    monkeypatch.setenv("TZ", "Asia/Tokyo")
    time.tzset()
    try:
        t = datetime(2026, 1, 2, 3, 4, 5, tzinfo=timezone.utc)
        assert rundir.utc_stamp(t) == "20260102-030405"
    finally:
        monkeypatch.undo()
        time.tzset()


def test_ensure_space_asks_the_disk_of_the_file(tmp_path):
    space.ensure_space(tmp_path / "data.h5", 1)  # the real statvfs of tmp_path: room for a byte


def test_second_pass_details(tmp_path):
    import h5py

    from dftseq.record import dims as D

    assert S.chunk_rows(1, 10**6) == S.MAX_CHUNK_BYTES
    assert D.series_name("x/a/timeline/trial") == "x/a/timeline/attempt_trial"
    s = R.result_summary(np.array([1.0]), np.array([3]), np.array([-1]), 5, 2,
                         learned=np.array([0]))
    assert s["discovery_rate"] == 1.0 and s["learned_rate"] == 1.0
    assert s["learned_transition_median"] == 0.0
    assert R.convergence(np.array([[1.0], [0.5]]), np.array([7])).tolist() == [7, -1]
    with h5py.File(tmp_path / "s.h5", "w") as f:
        root = D.root_scales(f, np.array([1]), {"states": [], "targets": [],
                                                "decision_states": []})
        assert root["checkpoint"].dtype == np.int64 and root["trial"].dtype == np.int64
        g = f.create_group("log")
        g.create_group("time")  # not a dataset: nothing to label
        D.label_field_log(g)
        del g["time"]
        g["time"] = np.arange(3.0)
        g["rec"] = np.zeros(3, dtype=[("a", "i4")])  # structured rows: no scales
        g["demo/time"] = np.arange(3.0)  # another log nested here
        g["demo/y"] = np.zeros(3)
        D.label_field_log(g)
        assert not D.is_attached(g["rec"]) and not D.is_attached(g["demo/y"])
