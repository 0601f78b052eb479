"""The safety mechanisms themselves (issue 21, item 4), not only through their fallbacks:
the parent-death signal and the parent watch that keep workers from outliving the driver,
the local pool's worker start-up, the run lock, and every atomic write and rename."""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys
import time
from pathlib import Path

import pytest

from dftseq.bullet import evaluate as ev
from dftseq.errors import UserError
from dftseq.record import atomic, lock, rundir
from dftseq.run import executors, hygiene

linux = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="prctl is Linux only")
PR_GET_PDEATHSIG = 2


def _pdeathsig() -> int:
    libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    out = ctypes.c_int(-1)
    assert libc.prctl(PR_GET_PDEATHSIG, ctypes.byref(out), 0, 0, 0) == 0
    return out.value


# ------------------------------------------------------------------------ workers die
@linux
def test_parent_death_signal_is_set_in_the_kernel():
    before = _pdeathsig()
    try:
        assert hygiene.set_parent_death_signal(signal.SIGWINCH) is True
        assert _pdeathsig() == signal.SIGWINCH
        assert hygiene.set_parent_death_signal(signal.SIGUSR2) is True
        assert _pdeathsig() == signal.SIGUSR2
    finally:
        hygiene.set_parent_death_signal(before)
    assert _pdeathsig() == before


def test_parent_death_signal_is_refused_off_linux(monkeypatch):
    monkeypatch.setattr(hygiene.sys, "platform", "darwin")
    assert hygiene.set_parent_death_signal() is False


def test_parent_death_signal_is_refused_without_a_loadable_libc(monkeypatch):
    def no_libc(*args, **kwargs):
        raise OSError("libc.so.6: cannot open shared object file")

    monkeypatch.setattr(hygiene.ctypes, "CDLL", no_libc)
    assert hygiene.set_parent_death_signal() is False


def test_die_with_parent_kills_an_orphan_at_once_and_watches_otherwise(monkeypatch):
    calls = []
    monkeypatch.setattr(hygiene, "set_parent_death_signal", lambda: calls.append("prctl"))
    monkeypatch.setattr(hygiene, "_kill_self", lambda: calls.append("kill"))
    monkeypatch.setattr(hygiene, "watch_parent", lambda pid: calls.append(("watch", pid)))
    hygiene.die_with_parent(os.getppid())
    assert calls == ["prctl", ("watch", os.getppid())]
    calls.clear()
    hygiene.die_with_parent(os.getppid() + 12345)  # the parent is already gone
    assert calls == ["prctl", "kill", ("watch", os.getppid() + 12345)]


def test_watch_parent_waits_while_the_parent_lives(monkeypatch):
    seen = iter([7, 7, 7, 1])  # the parent, three checks, then re-parented to init
    checks = []

    def getppid() -> int:
        checks.append(True)
        return next(seen)

    killed = []
    monkeypatch.setattr(hygiene.os, "getppid", getppid)
    monkeypatch.setattr(hygiene, "_kill_self", lambda: killed.append(len(checks)))
    t = hygiene.watch_parent(7, every_s=0.001)
    t.join(timeout=30)
    assert not t.is_alive() and t.daemon
    assert killed == [4]  # only after the fourth check, the first with another parent


def test_kill_self_sends_sigkill_to_this_process(monkeypatch):
    sent = []
    monkeypatch.setattr(hygiene.os, "kill", lambda pid, sig: sent.append((pid, sig)))
    hygiene._kill_self()
    assert sent == [(os.getpid(), signal.SIGKILL)]


def test_worker_init_ties_the_worker_to_its_driver_and_ignores_ctrl_c(monkeypatch):
    tied = []
    monkeypatch.setattr(executors, "die_with_parent", tied.append)
    previous = signal.getsignal(signal.SIGINT)
    token = object()
    try:
        executors.worker_init(token, 4242)
        assert tied == [4242]
        assert executors.worker_stop() is token
        assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN
        executors.worker_init(None)  # Dask-like start-up: no parent to die with
        assert tied == [4242]
    finally:
        signal.signal(signal.SIGINT, previous)
        executors._STOP = None


def _worker_facts() -> tuple[int, bool, bool, bool]:
    stop = executors.worker_stop()
    return (os.getppid(), signal.getsignal(signal.SIGINT) == signal.SIG_IGN,
            stop is not None, bool(stop is not None and stop.wait(30)))


def test_local_pool_workers_know_their_driver_and_its_stop():
    with pytest.raises(UserError, match="at least 1"), executors.local_executor(0):
        pass
    with executors.local_executor(1) as workers:
        workers.stop()  # the driver's Ctrl-C: every worker sees the event
        parent, ignores_int, has_stop, stopped = workers.executor.submit(_worker_facts).result(
            timeout=120)
    assert parent == os.getpid() and ignores_int and has_stop and stopped


# ------------------------------------------------------------------------ run lock
def test_run_lock_is_exclusive_and_released(tmp_path):
    a = lock.RunLock(tmp_path).acquire()
    assert (tmp_path / lock.FILENAME).is_file() and lock.is_locked(tmp_path)
    with pytest.raises(UserError, match="another dftseq process"):
        lock.RunLock(tmp_path).acquire()
    a.release()
    assert a.fd is None and not lock.is_locked(tmp_path)
    a.release()  # twice is harmless
    with lock.RunLock(tmp_path) as b:
        assert b.fd is not None and lock.is_locked(tmp_path)
    assert not lock.is_locked(tmp_path)


def test_a_refused_lock_leaves_no_open_descriptor(tmp_path):
    held = lock.RunLock(tmp_path).acquire()
    fds = len(os.listdir("/proc/self/fd")) if Path("/proc/self/fd").is_dir() else None
    for _ in range(5):
        with pytest.raises(UserError):
            lock.RunLock(tmp_path).acquire()
    if fds is not None:
        assert len(os.listdir("/proc/self/fd")) == fds
    held.release()


def test_is_locked_without_a_lock_file_or_directory(tmp_path):
    assert not lock.is_locked(tmp_path)
    assert not lock.is_locked(tmp_path / "missing")
    (tmp_path / lock.FILENAME).mkdir()  # not a file
    assert not lock.is_locked(tmp_path)


# ------------------------------------------------------------------------ atomic writes
def test_atomic_write_replaces_through_a_hidden_temporary_in_the_same_directory(
        tmp_path, monkeypatch):
    path = tmp_path / "m.json"
    path.write_text("old")
    seen = []
    real = os.replace

    def spy(src, dst):
        seen.append((Path(src), Path(dst), Path(src).read_bytes()))
        real(src, dst)

    monkeypatch.setattr(atomic.os, "replace", spy)
    atomic.write_text_atomic(path, "new ü")
    (src, dst, data), = seen
    assert dst == path and src.parent == tmp_path and src.name.startswith(".m.json.")
    assert src.name.endswith(".tmp") and data == "new ü".encode()
    assert path.read_text(encoding="utf-8") == "new ü" and not src.exists()


def test_a_failed_atomic_write_keeps_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    path = tmp_path / "m.json"
    path.write_text("old")

    def boom(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic.os, "replace", boom)
    with pytest.raises(OSError):
        atomic.write_json_atomic(path, {"a": 1})
    assert path.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.json"]


def test_atomic_write_syncs_when_asked(tmp_path, monkeypatch):
    synced = []
    real = os.fsync
    monkeypatch.setattr(atomic.os, "fsync", lambda fd: (synced.append(fd), real(fd)))
    atomic.write_bytes_atomic(tmp_path / "a", b"x")
    assert synced == []
    atomic.write_bytes_atomic(tmp_path / "a", b"y", fsync=True)
    assert len(synced) == 1 and (tmp_path / "a").read_bytes() == b"y"


def test_atomic_json_refuses_nan_and_writes_nothing(tmp_path):
    with pytest.raises(ValueError):
        atomic.write_json_atomic(tmp_path / "x.json", {"v": float("nan")})
    assert list(tmp_path.iterdir()) == []
    atomic.write_json_atomic(tmp_path / "x.json", {"b": 1, "a": [2]})
    assert (tmp_path / "x.json").read_text() == '{\n  "b": 1,\n  "a": [\n    2\n  ]\n}\n'


# ------------------------------------------------------------------------ directory renames
def test_publish_refuses_a_taken_name_and_keeps_the_staging(tmp_path):
    staging, final = rundir.stage_run_dir(tmp_path, "t", "tlearn")
    assert staging.name.startswith(".") and staging.name.endswith(".staging")
    assert final.name == staging.name[1:-len(".staging")]
    (staging / "data").write_text("x")
    final.mkdir()
    with pytest.raises(FileExistsError):
        rundir.publish_run_dir(staging, final)
    assert (staging / "data").is_file()
    final.rmdir()
    assert rundir.publish_run_dir(staging, final) == final
    assert (final / "data").read_text() == "x" and not staging.exists()


def test_only_old_unlocked_staging_directories_are_removed(tmp_path):
    old = tmp_path / ".a.staging"
    held = tmp_path / ".b.staging"
    fresh = tmp_path / ".c.staging"
    for p in (old, held, fresh):
        p.mkdir()
    past = time.time() - rundir.STALE_STAGING_S - 60
    for p in (old, held):
        os.utime(p, (past, past))
    guard = lock.RunLock(held).acquire()
    os.utime(held, (past, past))  # the lock file touched the directory
    try:
        removed = rundir.remove_stale_staging(tmp_path)
    finally:
        guard.release()
    assert removed == [old] and not old.exists() and held.is_dir() and fresh.is_dir()
    assert rundir.remove_stale_staging(tmp_path / "none") == []
    assert rundir.remove_stale_staging(tmp_path, max_age_s=1e9) == []


def test_evaluation_results_take_the_next_free_name(tmp_path, monkeypatch):
    from dftseq.spec.model import TaskSpec

    spec = TaskSpec(name="t", world="bullet", behaviours=["reach"], sequence=["reach"])
    taken = tmp_path / "taken"
    taken.mkdir()
    (taken / "keep").write_text("older evaluation")
    names = iter([taken, tmp_path / "free"])
    monkeypatch.setattr(ev, "result_dir", lambda *a: next(names))
    summary = {"seed": 0, "perturb": "none", "policy": "scripted",
               **ev.summarise([ev.Episode(0, deposited=True)], 0.1)}
    final = ev.write_results(tmp_path, summary, [ev.Episode(0, deposited=True)], spec, 0.1)
    assert final == tmp_path / "free"
    assert (taken / "keep").read_text() == "older evaluation"
    assert sorted(p.name for p in final.iterdir()) == ["events.h5", "summary.json"]
    assert not list(tmp_path.glob(".tmp-*"))


def test_evaluation_rename_errors_other_than_a_taken_name_are_raised(tmp_path, monkeypatch):
    from dftseq.spec.model import TaskSpec

    spec = TaskSpec(name="t", world="bullet", behaviours=["reach"], sequence=["reach"])
    monkeypatch.setattr(ev, "result_dir", lambda *a: tmp_path / "no" / "such" / "parent")
    summary = {"seed": 0, "perturb": "none", "policy": "scripted",
               **ev.summarise([ev.Episode(0)], 0.1)}
    with pytest.raises(OSError):
        ev.write_results(tmp_path, summary, [ev.Episode(0)], spec, 0.1)


# ------------------------------------------------------------------------ the driver's lock
def test_the_run_is_locked_while_it_runs_and_released_at_its_end(tmp_path, small_task):
    from conftest import fake_factory

    from dftseq.run import train

    seen = []

    def progress(event) -> None:
        runs = [p for p in tmp_path.iterdir() if p.is_dir() and not p.name.startswith(".")]
        seen.append(bool(runs) and lock.is_locked(runs[0]))

    out = train(small_task, tmp_path, progress=progress, runner_factory=fake_factory())
    assert seen and all(seen)
    assert not lock.is_locked(out.path)
