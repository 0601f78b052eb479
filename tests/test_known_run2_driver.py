"""Known answers for a run's driver, lifecycle and resume checks, all in this process.

The runner is the test double of ``conftest.FakeRunner`` (cheap, chunking-invariant), and
the driver's clock is replaced by one that makes every ``advance`` call take exactly
``TARGET_CALL_S``: then every call advances one transition, so a stop lands at a known
transition. Expected data come from a ``FakeRunner`` advanced by hand.
"""

from __future__ import annotations

import dataclasses
import errno
import json
import types
from pathlib import Path

import h5py
import numpy as np
import pytest
from conftest import TASKS, FakeRunner, fake_factory

from dftseq.errors import RunInterrupted, StorageError, UserError
from dftseq.learn.metrics import Checkpoint, TrialSummary
from dftseq.record import lock as L
from dftseq.record import manifest as M
from dftseq.record.resume import load_resume
from dftseq.run import _testhooks, driver, lifecycle, validate
from dftseq.run.block import BlockStep
from dftseq.spec import load_task

SMALL = ["run.trials=4", "run.transitions=300", "run.checkpoint_every=100"]


@pytest.fixture
def steady_clock(monkeypatch):
    """Every advance call of the driver takes exactly TARGET_CALL_S: one transition each."""
    ticks = iter([0.0, driver.TARGET_CALL_S] * 100000)
    fake = types.SimpleNamespace(perf_counter=lambda: next(ticks), sleep=driver.time.sleep)
    monkeypatch.setattr(driver, "time", fake)


class StopAt:
    """A stop event set once the run's runner has done ``at`` transitions."""

    def __init__(self, at: int):
        self.at, self.runner = at, None

    def is_set(self) -> bool:
        return self.runner is not None and self.runner.transitions_done >= self.at


def _factory(made: list, **kw):
    def make(spec, ids):
        r = FakeRunner(spec, ids, **kw)
        made.append(r)
        return r

    return make


def _h5(run_dir: Path) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    with h5py.File(run_dir / "data.h5", "r") as f:
        f.visititems(lambda k, o: out.__setitem__(k, o[()]) if isinstance(o, h5py.Dataset)
                     else None)
    return out


def _manifest(run_dir: Path) -> dict:
    return json.loads((run_dir / "manifest.json").read_text())


def _load(overrides=SMALL):
    return load_task(TASKS / "pick_place.yaml", list(overrides))


# ------------------------------------------------------------------------ a whole run
def test_a_run_records_every_checkpoint_and_reports_every_call(tmp_path, steady_clock):
    loaded = _load(["run.trials=3", "run.transitions=250", "run.checkpoint_every=100"])
    events, made, locked = [], [], []

    def progress(e):
        events.append(e)
        runs = [p for p in tmp_path.iterdir() if not p.name.startswith(".")]
        locked.append(L.is_locked(runs[0]))

    out = lifecycle.train(loaded, tmp_path, name="k", argv=["a", "b"], progress=progress,
                          handle_signals=False, runner_factory=_factory(made))
    assert out.status == "completed" and out.error is None
    assert out.path.parent == tmp_path and "_k_" in out.path.name
    assert all(locked) and not L.is_locked(out.path)
    # one event before the first call, then one per call of one transition each
    assert [e.transitions_done for e in events] == list(range(251))
    assert [e.transitions_done for e in events if e.checkpoint] == [100, 200, 250]
    assert {(e.transitions_total, e.n_trials) for e in events} == {(250, 3)}
    # the expected run: the same double advanced by hand
    ref = FakeRunner(loaded.spec, np.arange(3))
    pcs = [ref.snapshot().policy_correctness]
    for n in (100, 100, 50):
        ref.advance(n)
        pcs.append(ref.snapshot().policy_correctness)
    assert events[0].policy_correctness_mean == pytest.approx(float(np.mean(pcs[0])))
    assert events[-1].policy_correctness_mean == pytest.approx(float(np.mean(pcs[-1])))
    assert events[150].policy_correctness_mean == pytest.approx(float(np.mean(pcs[1])))
    data = _h5(out.path)
    np.testing.assert_array_equal(data["checkpoints/transition"], [0, 100, 200, 250])
    np.testing.assert_array_equal(data["curves/policy_correctness"], np.stack(pcs, axis=1))
    np.testing.assert_array_equal(data["trials/discovery_transition"], ref.discovery)
    np.testing.assert_array_equal(data["trials/learned_time_step"], [-1, -1, -1])
    from dftseq.record.result import convergence, result_summary

    conv = convergence(np.stack(pcs, axis=1), np.array([0, 100, 200, 250]))
    np.testing.assert_array_equal(data["trials/convergence_transition"], conv)
    np.testing.assert_array_equal(data["trials/learned_transition"], conv)
    assert out.result == result_summary(pcs[-1], ref.discovery, conv, 250, 4, conv)
    m = _manifest(out.path)
    assert m["status"] == "completed" and m["command"] == ["a", "b"]
    assert m["progress"] == {"transitions_done": 250, "checkpoints": 4}
    assert m["result"] == out.result and m["result"]["transitions_done"] == 250
    assert m["error"] is None
    state = load_resume(out.path)
    assert state.run_id == out.path.name
    assert int(state.runner_state["transitions_done"]) == 250
    assert (out.path / "spec.yaml").read_text() == loaded.text
    from dftseq.spec import dump_resolved

    assert (out.path / "spec.resolved.yaml").read_text() == dump_resolved(loaded.spec)
    assert (out.path / "environment.txt").stat().st_size > 0
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left


def test_no_progress_callback_and_a_git_diff(tmp_path, monkeypatch):
    monkeypatch.setattr(lifecycle.provenance, "git_info",
                        lambda: ({"commit": "c0ffee"}, "THE DIFF"))
    out = lifecycle.train(_load(), tmp_path, handle_signals=False,
                          runner_factory=fake_factory())
    assert out.status == "completed"
    assert (out.path / "git.diff").read_text() == "THE DIFF"
    with h5py.File(out.path / "data.h5", "r") as f:
        assert f.attrs["git_commit"] == "c0ffee"
        assert f.attrs["run_id"] == out.path.name
    monkeypatch.setattr(lifecycle.provenance, "git_info", lambda: (None, ""))
    out = lifecycle.train(_load(), tmp_path, handle_signals=False,
                          runner_factory=fake_factory())
    assert not (out.path / "git.diff").exists()


def test_values_and_events_logged_when_the_spec_asks(tmp_path):
    loaded = _load([*SMALL, "log.events=true", "log.values=true"])
    out = lifecycle.train(loaded, tmp_path, handle_signals=False,
                          runner_factory=fake_factory(events=True))
    data = _h5(out.path)
    ref = FakeRunner(loaded.spec, np.arange(4))
    assert data["values"].shape == (4, 4, ref.S, ref.K)
    ev = data["events/transitions"]
    assert len(ev) == 4 * 300
    # each checkpoint's events in (trial, transition) order
    for k in range(3):
        part = ev[k * 400:(k + 1) * 400]
        assert part["trial"].tolist() == [i for i in range(4) for _ in range(100)]
        assert part["transition"].tolist() == list(range(k * 100 + 1, k * 100 + 101)) * 4
    plain = lifecycle.train(_load([*SMALL, "log.values=false"]), tmp_path, handle_signals=False,
                            runner_factory=fake_factory())
    assert "values" not in _h5(plain.path)


def test_a_stop_between_checkpoints_then_resume_equals_the_uninterrupted_run(
        tmp_path, steady_clock):
    loaded = _load()
    whole = lifecycle.train(loaded, tmp_path / "a", handle_signals=False,
                            runner_factory=fake_factory())
    stop, made = StopAt(150), []

    def make(spec, ids):
        r = FakeRunner(spec, ids)
        stop.runner = r
        made.append(r)
        return r

    cut = lifecycle.train(loaded, tmp_path / "b", stop_event=stop, handle_signals=False,
                          runner_factory=make)
    assert cut.status == "interrupted" and made[0].transitions_done == 150
    m = _manifest(cut.path)
    assert m["status"] == "interrupted"
    assert m["progress"] == {"transitions_done": 100, "checkpoints": 2}
    assert not L.is_locked(cut.path)
    events, during = [], []

    def progress(e):
        events.append(e)
        during.append(_manifest(cut.path))

    again = lifecycle.resume(cut.path, argv=["r"], progress=progress,
                             handle_signals=False, runner_factory=fake_factory())
    first = during[0]
    assert first["status"] == "running" and first["error"] is None
    assert first["stopped_utc"] is None and first["duration_s"] is None
    assert first["heartbeat_utc"] >= m["stopped_utc"]
    assert again.status == "completed"
    assert events[0].transitions_done == 100
    m = _manifest(cut.path)
    assert [r["from_transition"] for r in m["resumes"]] == [100]
    assert m["resumes"][0]["command"] == ["r"]
    assert m["stopped_utc"] is not None and m["error"] is None
    assert m["host"]["pid"] > 0
    a, b = _h5(whole.path), _h5(cut.path)
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    assert again.result == whole.result
    with pytest.raises(UserError) as info:
        lifecycle.resume(cut.path, handle_signals=False, runner_factory=fake_factory())
    assert str(info.value) == f"{cut.path}: the run is already completed; nothing to resume"


def _interrupted(tmp_path, steady_clock_unused=None, at=150):
    loaded = _load()
    stop = StopAt(at)

    def make(spec, ids):
        r = FakeRunner(spec, ids)
        stop.runner = r
        return r

    return lifecycle.train(loaded, tmp_path, stop_event=stop, handle_signals=False,
                           runner_factory=make).path


def test_resume_uses_sys_argv_and_a_stop_at_a_checkpoint_keeps_it(tmp_path, steady_clock,
                                                                  monkeypatch):
    run = _interrupted(tmp_path, at=200)
    assert _manifest(run)["progress"] == {"transitions_done": 200, "checkpoints": 3}
    monkeypatch.setattr(lifecycle.sys, "argv", ["dftseq", "train", "--resume"])
    out = lifecycle.resume(run, handle_signals=False, runner_factory=fake_factory())
    assert out.status == "completed"
    m = _manifest(run)
    assert m["resumes"][0]["command"] == ["dftseq", "train", "--resume"]
    assert m["resumes"][0]["from_transition"] == 200


def test_a_running_run_is_not_resumed(tmp_path, steady_clock):
    run = _interrupted(tmp_path)
    m = M.load_manifest(run)
    m.update(status="running", host=dict(m.data["host"]), heartbeat_utc=M.utc_now())
    with pytest.raises(UserError) as info:
        lifecycle.resume(run, handle_signals=False, runner_factory=fake_factory())
    assert str(info.value) == f"{run}: the run is still running (pid {m.data['host']['pid']})"
    assert info.value.hint == "wait for it, or stop it first"
    m.update(host=None)
    with pytest.raises(UserError, match=r"still running \(pid None\)"):
        lifecycle._check_status(m, run)
    m.update(status="interrupted")
    lifecycle._check_status(m, run)  # no error


def test_a_held_lock_refuses_the_resume_and_failures_release_it(tmp_path, steady_clock):
    run = _interrupted(tmp_path)
    held = L.RunLock(run).acquire()
    try:
        with pytest.raises(UserError, match="another dftseq process"):
            lifecycle.resume(run, handle_signals=False, runner_factory=fake_factory())
    finally:
        held.release()

    class BadState(FakeRunner):
        def load_state_dict(self, d):
            raise KeyError("greedy")

    m = M.load_manifest(run)
    m.update(git={"commit": "0123456789abcdef0123"})
    with pytest.raises(UserError) as info:
        lifecycle.resume(run, handle_signals=False, runner_factory=BadState)
    assert str(info.value) == (f"{run / 'resume.npz'}: a runner state this dftseq cannot load "
                               "('greedy'); the run was started at commit 0123456789ab")
    assert info.value.hint.startswith("resume it with the dftseq that started it")
    assert not L.is_locked(run)
    m.update(git=None)
    with pytest.raises(UserError, match="started at commit unknown$"):
        lifecycle.resume(run, handle_signals=False, runner_factory=BadState)

    class Behind(FakeRunner):
        def load_state_dict(self, d):
            super().load_state_dict(d)
            self.transitions_done -= 1

    with pytest.raises(UserError) as info:
        lifecycle.resume(run, handle_signals=False, runner_factory=Behind)
    assert str(info.value) == (f"{run / 'resume.npz'}: runner state at transition 99, but its "
                               "checkpoint is at 100")
    assert not L.is_locked(run)
    # nothing was changed by the refused resumes
    assert _manifest(run)["status"] == "interrupted"
    out = lifecycle.resume(run, handle_signals=False, runner_factory=fake_factory())
    assert out.status == "completed"


@pytest.mark.parametrize(("message", "shown"), [("line one\nline two", "line one"),
                                                ("", "")])
def test_a_data_file_that_cannot_be_reopened(tmp_path, steady_clock, monkeypatch, message,
                                             shown):
    run = _interrupted(tmp_path)

    def refuse(path, lengths):
        raise OSError(message)

    monkeypatch.setattr(lifecycle.RunWriter, "reopen", staticmethod(refuse))
    with pytest.raises(UserError) as info:
        lifecycle.resume(run, handle_signals=False, runner_factory=fake_factory())
    assert str(info.value) == f"{run / 'data.h5'}: cannot reopen for resuming ({shown})"
    assert not L.is_locked(run)


def test_a_manifest_that_cannot_be_rewritten_fails_the_resume(tmp_path, steady_clock,
                                                              monkeypatch):
    run = _interrupted(tmp_path)
    real = M.Manifest.update

    def update(self, **fields):
        if fields.get("status") == M.RUNNING:
            raise OSError(errno.EACCES, "Permission denied", str(self.path))
        real(self, **fields)

    monkeypatch.setattr(M.Manifest, "update", update)
    out = lifecycle.resume(run, handle_signals=False, runner_factory=fake_factory())
    assert out.status == "failed"
    assert out.error["errno"] == errno.EACCES and out.error["type"] == "PermissionError"
    assert not L.is_locked(run)


# ------------------------------------------------------------------------ failures
class Boom(FakeRunner):
    exc: BaseException = ValueError("bad value")

    def advance(self, n):
        if self.transitions_done >= 120:
            raise type(self).exc
        super().advance(n)


def test_an_error_in_the_runner_fails_the_run_and_keeps_the_checkpoints(tmp_path,
                                                                       steady_clock):
    out = lifecycle.train(_load(), tmp_path, handle_signals=False, runner_factory=Boom)
    assert out.status == "failed"
    assert out.error["type"] == "ValueError" and out.error["message"] == "bad value"
    assert "Traceback" in out.error["traceback"] and "bad value" in out.error["traceback"]
    assert "errno" not in out.error
    m = _manifest(out.path)
    assert m["status"] == "failed" and m["error"]["message"] == "bad value"
    assert m["progress"] == {"transitions_done": 100, "checkpoints": 2}
    assert not L.is_locked(out.path)
    np.testing.assert_array_equal(_h5(out.path)["checkpoints/transition"], [0, 100])


@pytest.mark.parametrize("exc", [KeyboardInterrupt(), RunInterrupted("x")])
def test_an_interrupt_in_the_runner_is_an_interrupted_run(tmp_path, steady_clock, exc,
                                                          monkeypatch):
    monkeypatch.setattr(Boom, "exc", exc)
    out = lifecycle.train(_load(), tmp_path, handle_signals=False, runner_factory=Boom)
    assert out.status == "interrupted" and out.error is None
    assert _manifest(out.path)["progress"] == {"transitions_done": 100, "checkpoints": 2}


def test_a_full_disk_in_the_runner_is_a_storage_error_record(tmp_path, steady_clock,
                                                             monkeypatch):
    monkeypatch.setattr(Boom, "exc", RuntimeError("Can't write data (errno = 28, error "
                                                  "message = 'No space left on device')"))
    out = lifecycle.train(_load(), tmp_path, handle_signals=False, runner_factory=Boom)
    assert out.status == "failed"
    assert out.error["errno"] == errno.ENOSPC
    assert out.error["storage"].startswith(str(out.path / "data.h5"))


def test_error_record_by_hand(tmp_path):
    exc = ValueError("v")
    rec = driver.error_record(exc)
    assert rec == {"type": "ValueError", "message": "v", "traceback": "ValueError: v\n"}
    full = OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "f"))
    rec = driver.error_record(full, tmp_path / "other")
    assert rec["errno"] == errno.ENOSPC and rec["type"] == "OSError"
    assert rec["storage"] == str(StorageError.from_os_error(full, str(tmp_path / "f")))
    nameless = OSError(errno.EROFS, "Read-only file system")
    rec = driver.error_record(nameless, tmp_path / "other")
    assert rec["storage"] == str(StorageError.from_os_error(nameless, tmp_path / "other"))
    assert str(tmp_path / "other") in rec["storage"]


def test_a_data_file_that_cannot_be_closed_fails_a_completed_run(tmp_path, monkeypatch):
    def close(self):
        raise RuntimeError("close failed (errno = 28)")

    made = []
    real_run = driver.Driver.run

    def run(self, stop_event, handle_signals):
        made.append(self)
        monkeypatch.setattr(self.writer, "close", types.MethodType(close, self.writer))
        return real_run(self, stop_event, handle_signals)

    monkeypatch.setattr(driver.Driver, "run", run)
    out = lifecycle.train(_load(), tmp_path, handle_signals=False,
                          runner_factory=fake_factory())
    assert out.status == "failed" and out.error["errno"] == errno.ENOSPC
    assert _manifest(out.path)["status"] == "failed"
    made[0].writer.f.close()


def test_a_manifest_that_cannot_be_finished(tmp_path, monkeypatch):
    real = M.Manifest.finish
    calls = []

    def finish(self, status, error=None, **fields):
        calls.append((status, error))
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(M.Manifest, "finish", finish)
    out = lifecycle.train(_load(), tmp_path, handle_signals=False,
                          runner_factory=fake_factory())
    assert calls[0] == ("completed", None)
    assert out.status == "failed" and out.error["type"] == "OSError"
    assert not L.is_locked(out.path)
    # a run that already failed on a full disk keeps that error
    monkeypatch.setattr(M.Manifest, "finish", real)

    class Full(FakeRunner):
        def advance(self, n):
            raise OSError(errno.ENOSPC, "No space left on device")

    def finish_full(self, status, error=None, **fields):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(M.Manifest, "finish", finish_full)
    out = lifecycle.train(_load(), tmp_path, handle_signals=False, runner_factory=Full)
    assert out.status == "failed" and out.error["type"] == "OSError"
    assert "advance" in out.error["traceback"]


def test_a_full_disk_while_preparing_leaves_nothing(tmp_path, monkeypatch):
    def full(path, need):
        raise OSError(errno.ENOSPC, "No space left on device")

    seen = []
    monkeypatch.setattr(lifecycle, "ensure_space", lambda p, n: seen.append(n) or full(p, n))
    with pytest.raises(StorageError) as info:
        lifecycle.train(_load(), tmp_path, handle_signals=False, runner_factory=fake_factory())
    assert seen == [lifecycle.PREPARE_BYTES] == [96 * 1024]
    assert "No space left on device" in str(info.value)
    assert ".staging" not in str(info.value) and "data.h5" in str(info.value)
    assert list(tmp_path.iterdir()) == []


def test_another_error_while_preparing_is_raised_as_it_is(tmp_path, monkeypatch):
    def bad(*a, **k):
        raise ZeroDivisionError("oops")

    monkeypatch.setattr(lifecycle, "_prepare", bad)
    with pytest.raises(ZeroDivisionError):
        lifecycle.train(_load(), tmp_path, handle_signals=False, runner_factory=fake_factory())
    assert list(tmp_path.iterdir()) == []


def test_train_checks_memory_and_the_physics_install_first(tmp_path, monkeypatch):
    monkeypatch.setattr(lifecycle, "check_memory", lambda spec: (_ for _ in ()).throw(
        UserError("too big")))
    with pytest.raises(UserError, match="too big"):
        lifecycle.train(_load(), tmp_path, runner_factory=fake_factory())
    assert list(tmp_path.iterdir()) == []
    called = []
    import dftseq.bullet as bullet

    monkeypatch.setattr(bullet, "require_pybullet", lambda: called.append(1))
    lifecycle._check_installed(types.SimpleNamespace(world="bullet"))
    lifecycle._check_installed(types.SimpleNamespace(world="abstract"))
    assert called == [1]


def test_train_warms_up_before_the_runner_is_made(tmp_path, monkeypatch):
    order = []
    monkeypatch.setattr(lifecycle, "warm_up", lambda spec, notice: order.append(("warm",
                                                                                  notice)))
    notice = object()

    def make(spec, ids):
        order.append(("make", ids.tolist(), ids.dtype))
        return FakeRunner(spec, ids)

    lifecycle.train(_load(), tmp_path, handle_signals=False, runner_factory=make,
                    compile_notice=notice)
    assert order == [("warm", notice), ("make", [0, 1, 2, 3], np.int64)]


def test_default_factory_and_names():
    spec = _load().spec
    r = lifecycle._default_factory(spec, np.arange(2))
    assert r.n_trials == 2
    from dftseq.build import names

    assert lifecycle._names(spec) == names(spec)
    n = names(spec)
    assert lifecycle._value_shape(spec) == (len(n["states"]), len(n["targets"]))


# ------------------------------------------------------------------------ test pause
def test_the_test_pause_waits_at_its_checkpoint_once(tmp_path, steady_clock):
    """A stop event that reads the pause marker: seen once, after checkpoint 2 (at 100)."""
    seen = []

    class Watch:
        def is_set(self):
            markers = list(tmp_path.glob("*/test-paused"))
            if markers:
                seen.append(_manifest(markers[0].parent)["progress"])
            return bool(markers)

    _testhooks.install(2)
    try:
        out = lifecycle.train(_load(), tmp_path, stop_event=Watch(), handle_signals=False,
                              runner_factory=fake_factory())
    finally:
        _testhooks.install(0)
    assert out.status == "completed"
    assert seen == [{"transitions_done": 100, "checkpoints": 2}]
    assert not (out.path / driver.TEST_PAUSE_FILE).exists()
    assert driver.TEST_PAUSE_FILE == "test-paused"


def test_the_test_pause_ends_when_its_file_is_deleted(tmp_path, monkeypatch):
    """Without a stop: the pause polls until the marker is gone (deleted by 'the test')."""
    polls = []

    def sleep(s):
        polls.append(s)
        for p in tmp_path.glob("*/test-paused"):
            p.unlink()

    monkeypatch.setattr(driver, "time", types.SimpleNamespace(perf_counter=driver.time
                                                              .perf_counter, sleep=sleep))
    _testhooks.install(1)
    try:
        out = lifecycle.train(_load(), tmp_path, handle_signals=False,
                              runner_factory=fake_factory())
    finally:
        _testhooks.install(0)
    assert out.status == "completed" and polls == [0.01]


# ------------------------------------------------------------------------ pieces
def _cp(n=2, d=3, s=2, k=2):
    return Checkpoint(5, np.zeros(n), np.zeros((n, d)), np.zeros(n), np.zeros(n),
                      np.zeros(n, np.int64), np.zeros(n, np.int64), np.zeros((n, s, k)))


def test_step_bytes_by_hand():
    cp = _cp()
    base = 2 * 8 + 6 * 8 + 2 * 8 + 2 * 8 + 2 * 8 + 2 * 8 + 8 * 8
    assert driver._step_bytes(BlockStep(cp, None)) == base
    ev = np.zeros(5, dtype=[("trial", "i4"), ("transition", "i8")])
    assert driver._step_bytes(BlockStep(cp, None, ev)) == base + 5 * 12
    cols = {"trial": np.zeros(3, np.int32), "x": np.zeros(3, np.float64)}
    assert driver._step_bytes(BlockStep(cp, None, cols)) == base + 3 * 12


def test_learned_fields_with_and_without_tracking():
    conv = np.array([3, -1])
    out = driver._learned(TrialSummary(np.zeros(2), np.zeros(2)), conv)
    assert out["learned_transition"].tolist() == [3, -1]
    assert out["learned_time_step"].tolist() == [-1, -1]
    assert out["learned_time_step"].dtype == np.int64
    out = driver._learned(TrialSummary(np.zeros(2), np.zeros(2), np.array([7, 8]),
                                       np.array([70, 80])), conv)
    assert out["learned_transition"].tolist() == [7, 8]
    assert out["learned_time_step"].tolist() == [70, 80]


def test_progress_fields_final_uses_the_last_checkpoint():
    d = driver.Driver.__new__(driver.Driver)
    d.runner = types.SimpleNamespace(transitions_done=150)
    d.writer = types.SimpleNamespace(n_checkpoints=2)
    d.x = [0, 100]
    assert d._progress_fields() == {"transitions_done": 150, "checkpoints": 2}
    assert d._progress_fields(final=True) == {"transitions_done": 100, "checkpoints": 2}
    d.x = []
    assert d._progress_fields(final=True) == {"transitions_done": 150, "checkpoints": 2}


@pytest.mark.parametrize(("n", "elapsed", "chunk"), [(4, 0.1, 4), (4, 0.4, 1), (8, 0.4, 2),
                                                     (10, 1.0, 2), (3, -1.0, 24), (1, 0.0, 8)])
def test_adapt_by_hand(n, elapsed, chunk):
    d = driver.Driver.__new__(driver.Driver)
    d.chunk = 1
    d._adapt(n, elapsed)
    assert d.chunk == chunk


def test_adapt_with_no_time_keeps_the_larger_chunk():
    d = driver.Driver.__new__(driver.Driver)
    d.chunk = 5
    d._adapt(2, 0.0)
    assert d.chunk == 40


# ------------------------------------------------------------------------ validate
def test_check_resumable_accepts_the_run_and_names_each_mismatch(tmp_path, steady_clock):
    run = _interrupted(tmp_path)
    manifest = M.load_manifest(run).data
    point = load_resume(run)
    text = (run / "spec.resolved.yaml").read_text()
    ids, at = validate.check_resumable(run, manifest, point, text)
    assert ids.tolist() == [0, 1, 2, 3] and ids.dtype == np.int64 and at == 100
    h5, res = run / "data.h5", run / "resume.npz"

    def refused(m=manifest, p=point, t=text):
        with pytest.raises(UserError) as info:
            validate.check_resumable(run, m, p, t)
        return info.value

    e = refused(p=dataclasses.replace(point, run_id="other"))
    assert str(e) == f"{res}: saved by run other, not by {run.name}"
    # an old resume point without a run id is accepted
    assert validate.check_resumable(run, manifest, dataclasses.replace(point, run_id=None),
                                    text)[1] == 100
    e = refused(m={**manifest, "run_id": "x"}, p=dataclasses.replace(point, run_id=None))
    assert str(e) == f"{h5}: belongs to run {run.name}, not to x"
    assert e.hint == "data.h5 must be the one this run wrote"
    e = refused(t=text + "# edited\n")
    assert str(e) == f"{run / 'spec.resolved.yaml'}: differs from the spec recorded in data.h5"
    assert e.hint == "restore the run's own spec.resolved.yaml"
    e = refused(m={**manifest, "n_trials": 3})
    assert str(e) == f"{h5}: 4 trials, the manifest says 3"
    assert validate.check_resumable(run, {**manifest, "n_trials": None}, point, text)[1] == 100
    for want in (0, 3, -1):
        lengths = {**point.lengths, "n_checkpoints": want}
        e = refused(p=dataclasses.replace(point, lengths=lengths))
        assert str(e) == (f"{res}: resume point at checkpoint {want}, but data.h5 holds 2")
        assert e.hint == "resume.npz must be the one this run saved"
    lengths = {**point.lengths, "n_checkpoints": 1}
    assert validate.check_resumable(run, manifest, dataclasses.replace(point, lengths=lengths),
                                    text)[1] == 0
    name = next(k for k in point.lengths if k != "n_checkpoints")
    have = point.lengths[name]
    e = refused(p=dataclasses.replace(point, lengths={**point.lengths, name: have + 1}))
    assert str(e) == f"{res}: resume point needs {have + 1} rows of {name}, data.h5 has {have}"
    e = refused(p=dataclasses.replace(point, lengths={**point.lengths, "nothing/here": 2}))
    assert str(e) == f"{res}: resume point needs 2 rows of nothing/here, data.h5 has 0"
    # exactly as many rows as data.h5 holds is fine
    assert validate.check_resumable(run, manifest, dataclasses.replace(
        point, lengths={**point.lengths, name: have}), text)[1] == 100


def test_check_resumable_reads_the_file_lengths(tmp_path, steady_clock):
    run = _interrupted(tmp_path)
    with h5py.File(run / "data.h5", "r") as f:
        lengths = validate._lengths(f)
        assert lengths["checkpoints/transition"] == 2
        assert lengths["curves/policy_correctness"] == 2
        assert "trials/index" not in lengths  # fixed size
    assert validate._text(b"abc") == "abc" and validate._text(None) is None
    assert validate._text(5) == "5"


def test_check_resumable_refuses_a_file_without_the_run_attributes(tmp_path, steady_clock):
    run = _interrupted(tmp_path)
    manifest = M.load_manifest(run).data
    point = load_resume(run)
    text = (run / "spec.resolved.yaml").read_text()
    from dftseq.record import integrity

    with h5py.File(run / "data.h5", "r+") as f:
        del f.attrs["n_checkpoints"]
    orig = integrity.verify
    try:
        integrity.verify = lambda *a: None
        with pytest.raises(UserError) as info:
            validate.check_resumable(run, manifest, point, text)
    finally:
        integrity.verify = orig
    assert str(info.value).startswith(f"{run / 'data.h5'}: corrupt or incomplete data (")
    with h5py.File(run / "data.h5", "r+") as f:
        f.attrs["n_checkpoints"] = 2
        del f.attrs["spec_resolved"]
    # no recorded spec: nothing to compare against
    assert validate.check_resumable(run, manifest, point, "anything")[1] == 100


def test_defaults_runs_dir_name_and_signal_handlers(tmp_path, monkeypatch, steady_clock):
    """By default a run goes to ./runs under the task's name and handles SIGINT/SIGTERM
    itself (a first signal stops it at the next call: interrupted, not an exception)."""
    import signal

    monkeypatch.chdir(tmp_path)
    handlers, sent = [], []

    def progress(e):
        handlers.append(signal.getsignal(signal.SIGINT))
        if e.transitions_done == 150 and not sent:
            sent.append(1)
            signal.raise_signal(signal.SIGTERM)

    before = signal.getsignal(signal.SIGINT)
    out = lifecycle.train(_load(), progress=progress, runner_factory=fake_factory())
    assert out.status == "interrupted"
    assert out.path.parent == Path("runs") and (tmp_path / out.path).is_dir()
    assert out.path.name.split("_")[1:3] == ["pick", "place"]
    assert before not in handlers and len(set(handlers)) == 1
    assert signal.getsignal(signal.SIGINT) is before
    assert _manifest(out.path)["progress"] == {"transitions_done": 100, "checkpoints": 2}
    handlers.clear()
    again = lifecycle.resume(out.path, progress=progress, runner_factory=fake_factory())
    assert again.status == "completed"
    assert before not in handlers and signal.getsignal(signal.SIGINT) is before


def test_a_failed_run_keeps_its_error_over_later_ones(tmp_path, steady_clock, monkeypatch):
    """The runner's error stays the run's error when data.h5 then cannot be closed; a
    manifest that cannot be finished for another reason (not the disk) replaces it."""
    made = []
    real_run = driver.Driver.run

    def run(self, stop_event, handle_signals):
        made.append(self)

        def close():
            raise RuntimeError("close failed (errno = 28)")

        monkeypatch.setattr(self.writer, "close", close)
        return real_run(self, stop_event, handle_signals)

    monkeypatch.setattr(driver.Driver, "run", run)
    out = lifecycle.train(_load(), tmp_path / "a", handle_signals=False, runner_factory=Boom)
    assert out.status == "failed" and out.error["type"] == "ValueError"
    made[0].writer.f.close()
    monkeypatch.setattr(driver.Driver, "run", real_run)

    def finish(self, status, error=None, **fields):
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(M.Manifest, "finish", finish)
    out = lifecycle.train(_load(), tmp_path / "b", handle_signals=False, runner_factory=Boom)
    assert out.status == "failed" and out.error["type"] == "OSError"
    assert out.error["message"] == "[Errno 5] Input/output error"
