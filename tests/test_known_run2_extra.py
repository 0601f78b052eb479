"""Follow-ups for survivors of mutmut over :mod:`dftseq.run` (slice run2): defaults a caller
sees and the calls a parallel resume makes."""

from __future__ import annotations

import signal

import numpy as np
import pytest
from test_known_run2_parallel import SPEC, _blocks, fake_runners
from test_known_run2_parallel import LoggingFake as Fake

from dftseq.run import _testhooks, executors, parallel


@pytest.fixture(autouse=True)
def _no_pause():
    yield
    _testhooks.install(0)


def test_worker_init_installs_no_hooks_by_default(monkeypatch):
    monkeypatch.setattr(executors, "die_with_parent", lambda pid: None)
    monkeypatch.setattr(executors, "_STOP", None)  # restored to None at teardown
    old = signal.getsignal(signal.SIGINT)
    try:
        executors.worker_init("S1")
        assert _testhooks.pause_at() == 0 and executors.worker_stop() == "S1"
    finally:
        signal.signal(signal.SIGINT, old)
        executors._STOP = None


def test_a_resumed_block_runner_is_built_at_its_checkpoint():
    ids = np.arange(5, dtype=np.int64)
    with fake_runners():
        whole = Fake(SPEC, ids)
        whole.advance(20)
        runner = parallel.BlockRunner(SPEC, ids, _blocks(ids, [1, 3, 1]))
        runner.load_state_dict(whole.state_dict())
        calls = [len(b.executor.calls) for b in runner.blocks]
        assert calls == [1, 1, 1] and runner.blocks[1].executor.calls[0][0].checkpoint
        # reading the checkpoint asks the blocks nothing more
        assert runner.snapshot().transition == 20
        runner.state_dict()
        assert [len(b.executor.calls) for b in runner.blocks] == calls


def test_a_manifest_that_cannot_be_rewritten_on_resume_names_the_manifest(tmp_path,
                                                                         monkeypatch):
    """The error has no file name of its own: the failure record names the manifest."""
    import errno

    from test_known_run2_driver import _interrupted

    from dftseq.record import manifest as M
    from dftseq.run import lifecycle

    run = _interrupted(tmp_path, at=100)
    real = M.Manifest.update

    def update(self, **fields):
        if fields.get("status") == M.RUNNING:
            raise OSError(errno.EACCES, "Permission denied")
        real(self, **fields)

    monkeypatch.setattr(M.Manifest, "update", update)
    from conftest import fake_factory

    out = lifecycle.resume(run, handle_signals=False, runner_factory=fake_factory())
    assert out.status == "failed"
    assert out.error["storage"].startswith(str(run / "manifest.json"))


def test_run_block_returns_int64_trial_ids_whatever_it_is_given():
    from conftest import TASKS

    from dftseq.run.block import run_block
    from dftseq.spec import load_task

    spec = load_task(TASKS / "pick_place.yaml", ["run.trials=3"]).spec
    res = run_block(spec, np.array([0, 2], dtype=np.int32), 1)
    assert res.trial_ids.dtype == np.int64 and res.trial_ids.tolist() == [0, 2]
    assert res.transitions_done == 1 and res.step.checkpoint.transition == 1


def test_a_physics_stamp_holds_the_extra_sources(tmp_path, monkeypatch):
    from dftseq.run import warmup as W

    sources, mine = tmp_path / "sources", tmp_path / "mine"
    sources.write_text("D")
    monkeypatch.setattr(W, "_stamps", lambda module, kind: (sources, mine))
    W._mark_warm("bullet")
    assert mine.read_text() == W._expected("bullet", "D") + "\n"
    assert W._expected("bullet", "D") != W._expected("transition", "D")
    assert not W.is_cold("bullet")


def test_a_resume_recomputes_the_result_from_the_file(tmp_path):
    """A completed run marked failed (as after a crash past its last checkpoint) resumes with
    nothing left to run: its result comes from data.h5 alone; a resumed run's first event
    shows the policy correctness of the checkpoint it resumes from."""
    import h5py
    from conftest import fake_factory
    from test_known_run2_driver import _interrupted, _load

    from dftseq.record import manifest as M
    from dftseq.run import lifecycle

    done = lifecycle.train(_load(), tmp_path / "a", handle_signals=False,
                           runner_factory=fake_factory())
    m = M.load_manifest(done.path)
    m.update(status="failed", result=None)
    again = lifecycle.resume(done.path, handle_signals=False, runner_factory=fake_factory())
    assert again.status == "completed" and again.result == done.result

    run = _interrupted(tmp_path / "b", at=100)
    with h5py.File(run / "data.h5", "r") as f:
        pc = f["curves/policy_correctness"][:, 1].astype(np.float64)
        first = f["curves/policy_correctness"][:, 0].astype(np.float64)
    assert np.mean(first) != np.mean(pc)
    events = []
    lifecycle.resume(run, progress=events.append, handle_signals=False,
                     runner_factory=fake_factory())
    assert events[0].transitions_done == 100
    assert events[0].policy_correctness_mean == float(np.mean(pc))


def test_error_record_keeps_the_whole_traceback():
    import traceback

    from dftseq.run import driver

    try:
        raise ValueError("deep")
    except ValueError as exc:
        caught = exc
    rec = driver.error_record(caught)
    assert rec["traceback"] == "".join(traceback.format_exception(caught))
    assert rec["traceback"].startswith("Traceback (most recent call last):\n")


def test_a_resume_of_a_real_run_recomputes_its_learned_result(tmp_path, monkeypatch):
    from test_known_run2_driver import _load

    from dftseq.record import manifest as M
    from dftseq.run import lifecycle

    done = lifecycle.train(_load(), tmp_path, handle_signals=False)
    M.load_manifest(done.path).update(status="failed", result=None)
    notices = []
    monkeypatch.setattr(lifecycle, "warm_up", lambda spec, notice: notices.append(notice))
    heard = object()
    again = lifecycle.resume(done.path, handle_signals=False, compile_notice=heard)
    assert again.result == done.result and notices == [heard]


def test_the_hint_of_a_state_that_cannot_be_loaded_and_a_status_seen_under_the_lock(
        tmp_path, monkeypatch):
    from conftest import FakeRunner, fake_factory
    from test_known_run2_driver import _interrupted

    from dftseq.errors import UserError
    from dftseq.record import manifest as M
    from dftseq.run import lifecycle

    run = _interrupted(tmp_path, at=100)

    class BadState(FakeRunner):
        def load_state_dict(self, d):
            raise KeyError("x")

    with pytest.raises(UserError) as info:
        lifecycle.resume(run, handle_signals=False, runner_factory=BadState)
    assert info.value.hint == ("resume it with the dftseq that started it (an earlier version "
                               "saved a smaller state), or start the run again")
    # the run completed between the first look and the lock: the second look says so
    real, calls = M.load_manifest, []

    def load(d):
        m = real(d)
        calls.append(1)
        if len(calls) == 2:
            m.data["status"] = M.COMPLETED
        return m

    monkeypatch.setattr(M, "load_manifest", load)
    with pytest.raises(UserError) as info:
        lifecycle.resume(run, handle_signals=False, runner_factory=fake_factory())
    assert str(info.value) == f"{run}: the run is already completed; nothing to resume"
