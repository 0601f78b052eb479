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
    old = signal.getsignal(signal.SIGINT)
    try:
        executors.worker_init("S1")
        assert _testhooks.pause_at() == 0 and executors.worker_stop() == "S1"
    finally:
        signal.signal(signal.SIGINT, old)
        monkeypatch.setattr(executors, "_STOP", None)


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
