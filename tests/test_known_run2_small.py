"""Known answers for the small modules of :mod:`dftseq.run`: the test-only hooks, the memory
estimate, a new run's metadata, stopping, the block seam, and the executors' helpers.

Everything runs in this process (so mutants are seen), with hand-computed answers.
"""

from __future__ import annotations

import os
import signal
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest
from conftest import TASKS

from dftseq.errors import RunInterrupted, UserError
from dftseq.learn.metrics import Checkpoint, TrialSummary
from dftseq.record import manifest as M
from dftseq.run import _testhooks, block, executors, limits, metadata, stopping
from dftseq.run.events import ProgressEvent, RunOutcome
from dftseq.spec import load_task


@pytest.fixture(autouse=True)
def _no_pause():
    yield
    _testhooks.install(0)


# ------------------------------------------------------------------------ _testhooks
@pytest.mark.parametrize("bad", [-1, True, False, 1.0, "2", None])
def test_install_refuses_anything_but_a_non_negative_int(bad):
    _testhooks.install(3)
    with pytest.raises(ValueError) as info:
        _testhooks.install(bad)
    assert str(info.value) == f"pause_at must be an integer >= 0, got {bad!r}"
    assert _testhooks.pause_at() == 3  # unchanged


@pytest.mark.parametrize("k", [0, 1, 7])
def test_install_state_and_restore_carry_the_pause(k):
    _testhooks.install(k)
    assert _testhooks.pause_at() == k
    saved = _testhooks.state()
    assert saved == k
    _testhooks.install(0)
    assert _testhooks.pause_at() == 0
    _testhooks.restore(saved)
    assert _testhooks.pause_at() == k
    assert _testhooks.PAUSE_FILE == "test-paused"


def test_restore_validates_like_install():
    with pytest.raises(ValueError):
        _testhooks.restore(-2)


# ------------------------------------------------------------------------ limits
def test_physical_memory_is_page_size_times_pages():
    expected = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    assert limits.physical_memory() == expected


@pytest.mark.parametrize("exc", [AttributeError, ValueError, OSError])
def test_physical_memory_is_none_where_it_cannot_be_asked(monkeypatch, exc):
    def refuse(name):
        raise exc(name)

    monkeypatch.setattr(limits.os, "sysconf", refuse)
    assert limits.physical_memory() is None


def _spec(overrides=(), task="pick_place.yaml"):
    return load_task(TASKS / task, list(overrides)).spec


def test_estimate_bytes_by_hand_for_both_learners():
    spec = _spec(["run.trials=3"])
    b = len(spec.behaviours)
    assert limits.TABLES_PER_TRIAL == 4 and limits.BYTES_PER_TRIAL == 4096
    if spec.learner.kind == "tlearn":
        per = 4 * (b + 1) * (b + 1) * 8 + 4096
    else:
        per = 4 * (b + 1) * b * 8 + 4096
    assert limits.estimate_bytes(spec) == 3 * per
    # the other learner: targets are the behaviours, one fewer than the states
    other = "sarsa" if spec.learner.kind == "tlearn" else "tlearn"
    spec2 = _spec(["run.trials=5", f"learner.kind={other}"])
    k = (b + 1) if other == "tlearn" else b
    assert limits.estimate_bytes(spec2) == 5 * (32 * (b + 1) * k + 4096)


def test_check_memory_refuses_only_above_what_there_is():
    spec = _spec(["run.trials=2"])
    need = limits.estimate_bytes(spec)
    limits.check_memory(spec, available=need)  # exactly enough: fine
    with pytest.raises(UserError) as info:
        limits.check_memory(spec, available=need - 1)
    assert str(info.value) == (f"run.trials=2: the trials need at least {need / 2**30:.1f} GiB "
                               f"of memory, this machine has {(need - 1) / 2**30:.1f} GiB")
    assert info.value.hint == ("run fewer trials, or split them over several runs with "
                               "different seeds")


def test_check_memory_asks_the_machine_when_not_told(monkeypatch):
    spec = _spec(["run.trials=2"])
    need = limits.estimate_bytes(spec)
    monkeypatch.setattr(limits, "physical_memory", lambda: need - 1)
    with pytest.raises(UserError):
        limits.check_memory(spec)
    monkeypatch.setattr(limits, "physical_memory", lambda: None)  # unknown: no refusal
    limits.check_memory(spec)
    monkeypatch.setattr(limits, "physical_memory", lambda: 2**40)
    limits.check_memory(spec)
    with pytest.raises(UserError):  # an explicit 0 is not "unknown"
        limits.check_memory(spec, available=0)


# ------------------------------------------------------------------------ metadata
def test_new_manifest_and_h5_attrs_by_hand(tmp_path, monkeypatch):
    loaded = load_task(TASKS / "pick_place.yaml", ["run.trials=3", "run.transitions=50",
                                                   "run.checkpoint_every=10"])
    spec = loaded.spec
    monkeypatch.setattr(M, "utc_now", lambda: "2026-01-02T03:04:05Z")
    run_dir = tmp_path / "my-run"
    git = {"commit": "abc123", "dirty": False}
    m = metadata.new_manifest(run_dir, loaded, ["dftseq", "train", "x"], git)
    assert m["schema"] == M.SCHEMA == "dftseq.run/1"
    assert m["run_id"] == "my-run"
    assert m["status"] == M.RUNNING
    assert m["task"] == spec.name
    assert m["learner"] == spec.learner.kind
    assert m["agent"] == spec.agent and m["world"] == spec.world
    assert m["command"] == ["dftseq", "train", "x"]
    assert m["cwd"] == os.getcwd()
    assert m["spec"] == {"path": str(loaded.path), "abspath": str(Path(loaded.path).resolve()),
                         "sha256": loaded.sha256}
    assert m["overrides"] == loaded.overrides and m["overrides"] == ["run.trials=3",
                                                                     "run.transitions=50",
                                                                     "run.checkpoint_every=10"]
    assert m["seed"] == {"root": int(spec.run.seed),
                         "trials": "trial i uses SeedSequence(root, spawn_key=(i,)), "
                                   "i in data.h5:/trials/index"}
    assert (m["n_trials"], m["transitions"], m["checkpoint_every"]) == (3, 50, 10)
    assert m["started_utc"] == m["heartbeat_utc"] == "2026-01-02T03:04:05Z"
    for k in ("stopped_utc", "duration_s", "result", "error"):
        assert m[k] is None, k
    assert m["host"]["pid"] == os.getpid()
    assert "numpy" in m["versions"]
    assert m["git"] == git
    assert m["progress"] == {"transitions_done": 0, "checkpoints": 0}
    assert m["resumes"] == []
    assert len(m) == 26

    attrs = metadata.h5_attrs(m, "RESOLVED", git)
    assert attrs == {"run_id": "my-run", "created_utc": "2026-01-02T03:04:05Z",
                     "task": spec.name, "learner": spec.learner.kind, "agent": spec.agent,
                     "world": spec.world, "seed": int(spec.run.seed), "transitions": 50,
                     "checkpoint_every": 10, "spec_resolved": "RESOLVED",
                     "git_commit": "abc123",
                     "versions": metadata.json_attr(m["versions"])}
    assert metadata.h5_attrs(m, "R", None)["git_commit"] == ""
    assert metadata.h5_attrs(m, "R", {"commit": None})["git_commit"] == ""


def test_new_manifest_takes_sys_argv_when_not_told(tmp_path, monkeypatch):
    loaded = load_task(TASKS / "pick_place.yaml")
    monkeypatch.setattr(metadata.sys, "argv", ["prog", "--flag"])
    m = metadata.new_manifest(tmp_path / "r", loaded, None, None)
    assert m["command"] == ["prog", "--flag"]
    assert m["git"] is None
    assert metadata.new_manifest(tmp_path / "r", loaded, [], None)["command"] == []


# ------------------------------------------------------------------------ stopping
class _Outer:
    def __init__(self, value):
        self.value = value

    def is_set(self):
        return self.value


def test_stop_mirrors_the_outer_event_and_counts_signals():
    s = stopping.Stop(None)
    assert not s.is_set() and s.count == 0
    s2 = stopping.Stop(_Outer(True))
    assert s2.is_set()
    outer = _Outer(False)
    s3 = stopping.Stop(outer)
    assert not s3.is_set()
    s3.signal()
    assert s3.is_set() and s3.count == 1
    with pytest.raises(RunInterrupted, match="^stopped by a second signal$"):
        s3.signal()
    assert s3.count == 2


def test_stop_on_signals_sets_the_flag_and_restores_the_handlers():
    before = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    for sig in (signal.SIGINT, signal.SIGTERM):
        s = stopping.Stop(None)
        with stopping.stop_on_signals(s, True):
            assert signal.getsignal(signal.SIGINT) is signal.getsignal(signal.SIGTERM)
            assert signal.getsignal(sig) not in (before[sig], signal.SIG_DFL)
            signal.raise_signal(sig)
            assert s.is_set() and s.count == 1
            with pytest.raises(RunInterrupted):
                signal.raise_signal(sig)
        after = {g: signal.getsignal(g) for g in (signal.SIGINT, signal.SIGTERM)}
        assert after == before


def test_stop_on_signals_does_nothing_when_disabled_or_off_the_main_thread():
    before = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    s = stopping.Stop(None)
    with stopping.stop_on_signals(s, False):
        assert {g: signal.getsignal(g) for g in before} == before
    seen = {}

    def other():
        with stopping.stop_on_signals(s, True):
            seen["in"] = {g: signal.getsignal(g) for g in before}
        seen["out"] = True

    t = threading.Thread(target=other)
    t.start()
    t.join()
    assert seen == {"in": before, "out": True}


def test_events_are_plain_frozen_records(tmp_path):
    e = ProgressEvent(3, 10, 2, 0.5, True)
    assert (e.transitions_done, e.transitions_total, e.n_trials, e.policy_correctness_mean,
            e.checkpoint) == (3, 10, 2, 0.5, True)
    o = RunOutcome(tmp_path, "completed", None)
    assert o.error is None
    with pytest.raises(AttributeError):
        o.status = "failed"


# ------------------------------------------------------------------------ block
def _events(trial, transition):
    ev = np.zeros(len(trial), dtype=[("trial", "i4"), ("transition", "i8"), ("v", "f8")])
    ev["trial"], ev["transition"] = trial, transition
    ev["v"] = np.arange(len(trial))
    return ev


def test_join_events_orders_by_trial_then_transition():
    a = _events([1, 0, 1], [2, 5, 1])
    b = _events([0, 0], [1, 9])
    out = block.join_events([a, b])
    assert out["trial"].tolist() == [0, 0, 0, 1, 1]
    assert out["transition"].tolist() == [1, 5, 9, 1, 2]
    assert out["v"].tolist() == [0, 1, 1, 2, 0]
    cols = block.join_events([{"trial": [2, 0], "transition": [1, 3], "x": [10, 20]},
                              {"trial": [0, 2], "transition": [2, 0], "x": [30, 40]}])
    assert cols["trial"].tolist() == [0, 0, 2, 2]
    assert cols["transition"].tolist() == [2, 3, 0, 1]
    assert cols["x"].tolist() == [30, 20, 40, 10]


class _Logs:
    def __init__(self, **attrs):
        self.__dict__.update(attrs)


def test_drain_logs_of_each_kind_of_runner():
    raw = _events([1, 0], [1, 1])
    events, fl = block.drain_logs(_Logs(drain_events=lambda: raw))
    assert events["trial"].tolist() == [0, 1] and fl is None
    events, fl = block.drain_logs(_Logs(drain_events=lambda: None,
                                        drain_field_log=lambda: "FL"))
    assert events is None and fl == "FL"
    # TrialBatch: events() when log_events is on, nothing when it is off
    events, _ = block.drain_logs(_Logs(log_events=True, events=lambda: raw))
    assert events["trial"].tolist() == [0, 1]
    assert block.drain_logs(_Logs(log_events=False, events=lambda: raw)) == (None, None)
    assert block.drain_logs(_Logs(events=lambda: raw)) == (None, None)
    assert block.drain_logs(_Logs()) == (None, None)


def test_checkpoint_step_drains_before_the_metrics():
    order = []
    cp, summ = object(), object()
    r = _Logs(drain_events=lambda: order.append("events"),
              drain_field_log=lambda: order.append("fields") or "F",
              snapshot=lambda: order.append("snapshot") or cp,
              summary=lambda: order.append("summary") or summ)
    step = block.checkpoint_step(r)
    assert order == ["events", "fields", "snapshot", "summary"]
    assert step.checkpoint is cp and step.summary is summ
    assert step.events is None and step.field_log == "F"


def _cp(t, ids):
    n = len(ids)
    ids = np.asarray(ids, dtype=np.float64)
    return Checkpoint(t, ids / 10, np.stack([ids, ids + 1], 1), ids * 2, ids * 3,
                      ids.astype(np.int64), ids.astype(np.int64) * 7,
                      np.arange(n * 4, dtype=np.float64).reshape(n, 2, 2) + ids[:, None, None])


def test_concat_steps_joins_in_block_order():
    s1 = block.BlockStep(_cp(40, [0, 1]), TrialSummary(np.array([1, 2]), np.array([3, 4])))
    s2 = block.BlockStep(_cp(40, [2]), TrialSummary(np.array([5]), np.array([6])))
    out = block.concat_steps([s1, s2])
    whole = _cp(40, [0, 1, 2])
    assert out.checkpoint.transition == 40
    for f in fields(Checkpoint):
        if f.name != "transition":
            np.testing.assert_array_equal(
                getattr(out.checkpoint, f.name),
                np.concatenate([getattr(s1.checkpoint, f.name), getattr(s2.checkpoint, f.name)]),
                err_msg=f.name)
    np.testing.assert_array_equal(out.checkpoint.policy_correctness,
                                  whole.policy_correctness)
    assert out.summary.discovery_transition.tolist() == [1, 2, 5]
    assert out.summary.discovery_time_step.tolist() == [3, 4, 6]
    assert out.summary.learned_transition is None and out.summary.learned_time_step is None
    assert out.events is None and out.field_log is None
    s3 = block.BlockStep(_cp(40, [0]), TrialSummary(np.array([1]), np.array([2]),
                                                    np.array([7]), np.array([8])))
    s4 = block.BlockStep(_cp(40, [1]), TrialSummary(np.array([3]), np.array([4]),
                                                    np.array([9]), np.array([10])))
    out = block.concat_steps([s3, s4])
    assert out.summary.learned_transition.tolist() == [7, 9]
    assert out.summary.learned_time_step.tolist() == [8, 10]


def test_run_block_with_no_transitions_and_no_state_is_the_fresh_runner():
    spec = _spec(["run.trials=3"])
    res = block.run_block(spec, [1, 2], 0)
    assert res.trial_ids.dtype == np.int64 and res.trial_ids.tolist() == [1, 2]
    assert res.transitions_done == 0 and res.step.checkpoint.transition == 0
    np.testing.assert_array_equal(res.state["trial_ids"], [1, 2])
    res2 = block.run_block(spec, [1, 2], 5, res.state)
    assert res2.transitions_done == 5
    res3 = block.run_block(spec, [1, 2], 5)
    np.testing.assert_array_equal(res2.step.checkpoint.values, res3.step.checkpoint.values)


# ------------------------------------------------------------------------ executors
def test_worker_init_without_a_parent_sets_the_stop_and_hooks(monkeypatch):
    calls = []
    monkeypatch.setattr(executors, "die_with_parent", calls.append)
    monkeypatch.setattr(executors, "_STOP", None)  # restored to None at teardown
    old = signal.getsignal(signal.SIGINT)
    try:
        executors.worker_init("STOP", None, 0)
        assert calls == [] and executors.worker_stop() == "STOP"
        assert _testhooks.pause_at() == 0
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
        executors.worker_init("S2", 1234, 5)
        assert calls == [1234] and executors.worker_stop() == "S2"
        assert _testhooks.pause_at() == 5
    finally:
        signal.signal(signal.SIGINT, old)
        executors._STOP = None


def test_one_thread_sets_one_numba_thread_and_restores():
    import numba

    before = numba.get_num_threads()
    with executors.one_thread():
        assert numba.get_num_threads() == 1
    assert numba.get_num_threads() == before
    with pytest.raises(KeyError), executors.one_thread():
        raise KeyError("x")
    assert numba.get_num_threads() == before


def test_one_thread_without_numba_just_runs(monkeypatch):
    import numba

    def refuse(*a):
        raise ValueError("no")

    monkeypatch.setattr(numba, "get_num_threads", refuse)
    ran = []
    with executors.one_thread():
        ran.append(1)
    assert ran == [1]


def test_default_workers_counts_the_allowed_cores(monkeypatch):
    assert executors.default_workers() == len(os.sched_getaffinity(0))
    monkeypatch.setattr(executors.os, "sched_getaffinity", lambda pid: set())
    assert executors.default_workers() == 1

    def missing(pid):
        raise AttributeError

    monkeypatch.setattr(executors.os, "sched_getaffinity", missing)
    monkeypatch.setattr(executors.os, "cpu_count", lambda: 6)
    assert executors.default_workers() == 6
    monkeypatch.setattr(executors.os, "cpu_count", lambda: None)
    assert executors.default_workers() == 1
    monkeypatch.setattr(executors.os, "cpu_count", lambda: 0)
    assert executors.default_workers() == 1


@pytest.mark.parametrize("n", [0, -3])
def test_local_executor_refuses_fewer_than_one_worker(n):
    with pytest.raises(UserError, match=rf"^--workers must be at least 1, got {n}$"), \
            executors.local_executor(n):
        pass


def test_local_executor_pool_shape(monkeypatch):
    made = {}

    class Pool:
        def __init__(self, **kw):
            made.update(kw)

        def shutdown(self, wait, cancel_futures):
            made["shutdown"] = (wait, cancel_futures)

    monkeypatch.setattr(executors, "ProcessPoolExecutor", Pool)
    monkeypatch.setattr(executors, "default_workers", lambda: 3)
    _testhooks.install(4)
    with executors.local_executor() as w:
        assert isinstance(w.executor, Pool)
        assert made["max_workers"] == 3
        assert made["mp_context"].get_start_method() == "spawn"
        assert made["initializer"] is executors.worker_init
        stop, pid, hooks = made["initargs"]
        assert pid == os.getpid() and hooks == 4
        assert not stop.is_set()
        w.stop()
        assert stop.is_set()
        assert "shutdown" not in made
    assert made["shutdown"] == (True, True)
    with executors.local_executor(2):
        assert made["max_workers"] == 2


def test_open_executor_picks_dask_only_with_a_scheduler(monkeypatch):
    class Client:
        def get_executor(self, **kw):
            self.kw = kw
            return "EX"

    client = Client()
    entered = []

    from contextlib import contextmanager

    @contextmanager
    def connect(s):
        entered.append(s)
        yield client

    import dftseq.run.cluster as cluster

    monkeypatch.setattr(cluster, "dask_client", connect)
    with executors.open_executor(scheduler="tcp://h:1") as w:
        assert w.executor == "EX" and client.kw == {"pure": False}
        assert w.stop() is None
    assert entered == ["tcp://h:1"]
    with executors.dask_client("tcp://h:2") as c:
        assert c is client
    assert executors._nothing() is None

    @contextmanager
    def local(workers=None):
        entered.append(("local", workers))
        yield executors.Workers(ThreadPoolExecutor(1), lambda: None)

    monkeypatch.setattr(executors, "local_executor", local)
    with executors.open_executor(workers=3) as w:
        assert isinstance(w.executor, ThreadPoolExecutor)
    assert entered[-1] == ("local", 3)
