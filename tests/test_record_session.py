"""The recorder driven by a fake runner: layout, manifest, interrupt + resume, reader errors."""

from __future__ import annotations

import json
import threading

import h5py
import numpy as np
import pytest
from conftest import fake_factory

from dftseq.errors import UserError
from dftseq.record import manifest as M
from dftseq.record.reader import read_events, read_run
from dftseq.run import resume, train


def h5_contents(path) -> dict[str, np.ndarray]:
    """Every dataset's data (only the flushed checkpoints) and the root attributes we keep."""
    out: dict[str, np.ndarray] = {}
    with h5py.File(path / "data.h5", "r") as f:
        f.visititems(lambda k, o: out.__setitem__(k, o[()]) if isinstance(o, h5py.Dataset)
                     else None)
        out["@n_checkpoints"] = f.attrs["n_checkpoints"]
    return out


class StopAfter:
    """A stop event that becomes set once the runner has done ``n`` transitions."""

    def __init__(self, holder: dict, n: int):
        self.holder, self.n = holder, n

    def is_set(self) -> bool:
        runner = self.holder.get("runner")
        return runner is not None and runner.transitions_done >= self.n


@pytest.fixture
def one_step_calls(monkeypatch):
    """Make the driver advance one transition per call (so a stop lands mid-interval)."""
    from dftseq.run import driver

    monkeypatch.setattr(driver, "TARGET_CALL_S", 0.0)


def capturing_factory(holder: dict, **kwargs):
    make = fake_factory(**kwargs)

    def factory(spec, ids):
        holder["runner"] = make(spec, ids)
        return holder["runner"]

    return factory


def test_train_writes_a_complete_run_directory(tmp_path, small_task):
    out = train(small_task, tmp_path, argv=["dftseq", "train", "x.yaml"],
                runner_factory=fake_factory())
    assert out.status == "completed"
    names = sorted(p.name for p in out.path.iterdir())
    assert {"data.h5", "manifest.json", "resume.npz", "spec.resolved.yaml", "spec.yaml",
            "environment.txt"} <= set(names)
    assert "h5py==" in (out.path / "environment.txt").read_text()
    assert (out.path / "spec.yaml").read_text() == small_task.text
    m = json.loads((out.path / "manifest.json").read_text())
    assert m["schema"] == "dftseq.run/1" and m["status"] == "completed"
    assert m["run_id"] == out.path.name and m["command"] == ["dftseq", "train", "x.yaml"]
    assert m["spec"]["sha256"] == small_task.sha256
    assert m["overrides"] == small_task.overrides and m["seed"]["root"] == 0
    assert m["versions"]["h5py"] and m["versions"]["hdf5"] and "pybullet" in m["versions"]
    assert m["stopped_utc"] and m["duration_s"] >= 0 and m["error"] is None
    for key in ("final_policy_correctness_mean", "discovery_rate", "discovery_transition_median",
                "convergence_rate", "convergence_transition_median"):
        assert key in m["result"]
    assert m["result"] == out.result


def test_data_h5_layout_and_names(tmp_path, small_task):
    out = train(small_task, tmp_path, runner_factory=fake_factory())
    run = read_run(out.path)
    assert run.transitions.tolist() == [0, 100, 200, 300]
    assert run.policy_correctness.shape == (4, 4)
    assert run.values.shape == (4, 4, 8, 8)
    assert run.margins.shape == (4, 4, 7)
    assert run.names["states"][-1] == "failure" and run.names["behaviours"][0] == "visual_search"
    with h5py.File(out.path / "data.h5") as f:
        v = f["values"]
        assert v.compression == "gzip" and v.shuffle and v.chunks is not None
        assert list(v.attrs["state_names"]) == run.names["states"]
        assert v.maxshape[1] is None
        assert f.attrs["dftseq_schema"] == "dftseq.h5/1"
        assert "fields" in f and "spec_resolved" in f.attrs
    # the fake runner's values equal a fresh runner advanced in one go
    fresh = fake_factory()(small_task.spec, np.arange(4))
    fresh.advance(300)
    np.testing.assert_array_equal(run.values[:, -1], fresh.values)


def test_interrupt_then_resume_gives_identical_data(tmp_path, small_task_events,
                                                   one_step_calls):
    small_task = small_task_events
    whole = train(small_task, tmp_path / "a", runner_factory=fake_factory(events=True))
    holder: dict = {}
    cut = train(small_task, tmp_path / "b", runner_factory=capturing_factory(holder, events=True),
                stop_event=StopAfter(holder, 150))
    assert cut.status == "interrupted"
    m = M.read_manifest(cut.path)
    assert m["status"] == "interrupted" and m["progress"]["checkpoints"] == 2
    assert read_run(cut.path).n_checkpoints == 2  # valid up to the last checkpoint
    done = resume(cut.path, runner_factory=fake_factory(events=True))
    assert done.status == "completed"
    a, b = h5_contents(whole.path), h5_contents(done.path)
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert done.result == whole.result
    assert len(M.read_manifest(done.path)["resumes"]) == 1
    assert len(a["events/transitions"]) == 4 * 300


def test_resume_after_a_crash_drops_rows_past_the_resume_point(tmp_path, small_task,
                                                               one_step_calls):
    whole = train(small_task, tmp_path / "a", runner_factory=fake_factory())
    holder: dict = {}
    cut = train(small_task, tmp_path / "b", runner_factory=capturing_factory(holder),
                stop_event=StopAfter(holder, 150))
    # simulate a crash after checkpoint 3 was flushed but before resume.npz was replaced
    from dftseq.record.resume import load_resume
    point = load_resume(cut.path)
    with h5py.File(cut.path / "data.h5", "r+") as f:
        for name in ("curves/policy_correctness", "values"):
            shape = list(f[name].shape)
            shape[1] += 1
            f[name].resize(tuple(shape))
    assert point.lengths["curves/policy_correctness"] == 2
    M.load_manifest(cut.path).update(status="running", host={"hostname": "elsewhere"},
                                     heartbeat_utc="2000-01-01T00:00:00Z")
    done = resume(cut.path, runner_factory=fake_factory())
    a, b = h5_contents(whole.path), h5_contents(done.path)
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_events_and_fields_are_recorded(tmp_path, small_task_events):
    small_task = small_task_events
    out = train(small_task, tmp_path, runner_factory=fake_factory(events=True, fields=True))
    events = read_events(out.path)
    assert events is not None and len(events) == 4 * 300
    assert events["transition"].max() == 300 and set(events["trial"]) == {0, 1, 2, 3}
    assert (events["behaviour"] == -1).all()  # columns the runner did not give
    with h5py.File(out.path / "data.h5") as f:
        assert f["fields/nodes/u"].shape == (300,)
        assert f["fields"].attrs["description"] == "fake"


def test_no_events_dataset_unless_asked(tmp_path, small_task):
    out = train(small_task, tmp_path, runner_factory=fake_factory())
    assert read_events(out.path) is None


def test_resume_refuses_a_completed_run(tmp_path, small_task):
    out = train(small_task, tmp_path, runner_factory=fake_factory())
    before = (out.path / "data.h5").read_bytes()
    with pytest.raises(UserError, match="already completed"):
        resume(out.path, runner_factory=fake_factory())
    assert (out.path / "data.h5").read_bytes() == before


def test_failed_run_is_recorded(tmp_path, small_task):
    class Boom(Exception):
        pass

    def factory(spec, ids):
        runner = fake_factory()(spec, ids)

        def advance(n):
            if runner.transitions_done >= 100:
                raise Boom("kaput")
            runner.__class__.advance(runner, n)

        runner.advance = advance
        return runner

    out = train(small_task, tmp_path, runner_factory=factory)
    assert out.status == "failed" and out.error["type"] == "Boom"
    m = M.read_manifest(out.path)
    assert m["status"] == "failed" and "kaput" in m["error"]["message"]
    assert "Traceback" in m["error"]["traceback"]
    assert read_run(out.path).n_checkpoints == 2  # 0 and 100 kept


def test_stop_event_from_another_thread(tmp_path, small_task):
    ev = threading.Event()
    ev.set()
    out = train(small_task, tmp_path, stop_event=ev, runner_factory=fake_factory())
    assert out.status == "interrupted"
    assert read_run(out.path).transitions.tolist() == [0]


def test_stale_running_manifest_is_dead(tmp_path):
    data = {"status": "running", "host": {"hostname": "elsewhere", "pid": 1},
            "heartbeat_utc": "2000-01-01T00:00:00Z"}
    assert M.effective_status(data) == "dead"
    data["heartbeat_utc"] = M.utc_now()
    assert M.effective_status(data) == "running"
    import socket
    data["host"] = {"hostname": socket.gethostname(), "pid": 2**22 + 12345}
    assert M.effective_status(data) == "dead"  # no such process here


def _manifest(path, text):
    (path / "manifest.json").write_text(text)
    return path


@pytest.mark.parametrize("make, message", [
    (lambda p: p / "nope", "no such directory"),
    (lambda p: p, "not a dftseq run directory"),
    (lambda p: _manifest(p, "[1, 2]"), "not a dftseq run manifest"),
    (lambda p: _manifest(p, '{"schema": "other/1"}'), "not a dftseq run manifest"),
    (lambda p: _manifest(p, "{bad"), "unreadable manifest"),
])
def test_reader_rejects_non_runs(tmp_path, make, message):
    with pytest.raises(UserError, match=message):
        read_run(make(tmp_path))


def test_reader_rejects_a_truncated_file(tmp_path, small_task):
    out = train(small_task, tmp_path, runner_factory=fake_factory())
    h5 = out.path / "data.h5"
    h5.write_bytes(h5.read_bytes()[:2000])
    with pytest.raises(UserError, match="corrupt or truncated") as info:
        read_run(out.path)
    assert info.value.hint
    assert (out.path / "manifest.json").exists() and (out.path / "spec.yaml").exists()


def test_background_heartbeat_during_a_long_advance(tmp_path):
    data = {"status": "running", "heartbeat_utc": "2000-01-01T00:00:00Z"}
    m = M.Manifest(tmp_path / "manifest.json", data)
    import time

    def beat_now() -> str | None:
        path = tmp_path / "manifest.json"
        return json.loads(path.read_text())["heartbeat_utc"] if path.exists() else None

    with m.beating(every_s=0.05):
        deadline = time.monotonic() + 30  # a hang guard only: no race with the machine
        while beat_now() in (None, "2000-01-01T00:00:00Z") and time.monotonic() < deadline:
            time.sleep(0.01)
    beat = beat_now()
    assert beat != "2000-01-01T00:00:00Z" and M.effective_status(
        {**data, "heartbeat_utc": beat}) == "running"


def test_the_library_imports_without_typer_rich_or_matplotlib():
    import subprocess
    import sys

    code = ("import sys, dftseq.record, dftseq.run; "
            "bad = [m for m in ('typer', 'rich', 'matplotlib') if m in sys.modules]; "
            "assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_convergence_tracker_equals_the_whole_curve_rescan():
    """The O(trials) per-checkpoint update gives what rescanning the curve gives, also
    when started from a resumed curve."""
    from dftseq.record.result import ConvergenceTracker, convergence

    rng = np.random.default_rng(np.random.SeedSequence(5))
    curve = np.where(rng.random((40, 30)) < 0.7, 1.0, rng.random((40, 30)))
    curve[:5] = 1.0  # always correct: converged at the first checkpoint
    x = np.arange(30, dtype=np.int64) * 200
    fresh = ConvergenceTracker(np.full(40, -1, dtype=np.int64))
    resumed = ConvergenceTracker.from_curve(curve[:, :12], x[:12])
    for c in range(30):
        expected = convergence(curve[:, :c + 1], x[:c + 1])
        np.testing.assert_array_equal(fresh.update(curve[:, c], int(x[c])), expected)
        if c >= 12:
            np.testing.assert_array_equal(resumed.update(curve[:, c], int(x[c])), expected)
    assert (expected == 0).sum() >= 5 and (expected == -1).any() and (expected > 0).any()
