"""Trials split over workers, in this process: :class:`dftseq.run.parallel.BlockRunner` over
executors that run each block's calls here (a one-thread pool per block), so mutants of the
parallel driver are seen. Property (hypothesis): any split of the trials into contiguous
blocks and any sizes of the ``advance`` calls give the same merged checkpoints, logs and
resume state, in the same order, as one runner holding every trial.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
from contextlib import contextmanager

import h5py
import numpy as np
import pytest
from conftest import TASKS, FakeRunner
from hypothesis import given, settings
from hypothesis import strategies as st

import dftseq.build
from dftseq.behavior.fieldlog import FieldLog
from dftseq.errors import UserError
from dftseq.learn.metrics import Checkpoint
from dftseq.run import executors, lifecycle, parallel
from dftseq.run.block import checkpoint_step
from dftseq.spec import load_task


class Here(cf.Executor):
    """Runs each call at once in this thread; the future it returns is already done."""

    def __init__(self):
        self.calls = []

    def submit(self, fn, *args, **kwargs):
        self.calls.append(args)
        f = cf.Future()
        try:
            f.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller as a thread would
            f.set_exception(exc)
        return f


def _blocks(ids, sizes):
    out, start = [], 0
    for i, n in enumerate(sizes):
        out.append(parallel.Block(i, np.asarray(ids[start:start + n], dtype=np.int64), Here(),
                                  f"here {i}", lambda: True))
        start += n
    return out


class LoggingFake(FakeRunner):
    """FakeRunner with events and a neural-style field log (FieldLog, with a timeline)."""

    def __init__(self, spec, ids):
        super().__init__(spec, ids, events=True)
        self._fl = []
        self.closed = False

    def advance(self, n):
        for _ in range(n):
            t = self.transitions_done
            super().advance(1)
            self._fl.append((t, self.values[:, 0, 0].copy()))

    def drain_field_log(self):
        if not self._fl:
            return None
        rows, self._fl = self._fl, []
        time = np.array([t for t, v in rows for _ in v], dtype=np.int64)
        trial = np.array([i for _, v in rows for i in self.trial_ids], dtype=np.int64)
        u = np.concatenate([v for _, v in rows])
        tl_trial = np.array([i for t, _ in rows for i in self.trial_ids if t % 3 == 0],
                            dtype=np.int64)
        tl_tr = np.array([t for t, _ in rows for _ in self.trial_ids if t % 3 == 0],
                         dtype=np.int64)
        return FieldLog(time=time, trial=trial, nodes={"u": u, "2u": 2 * u},
                        timeline={"trial": tl_trial, "transition": tl_tr},
                        behaviours=("a",), states=("s",), decimation=3)

    def drain_events(self):
        ev = super().drain_events()  # its "trial" column is the row: make it the trial id
        if ev is not None:
            ev["trial"] = self.trial_ids[ev["trial"]]
        return ev

    def state_dict(self):
        return {**{k: np.array(v) for k, v in super().state_dict().items()},
                "trial_ids": self.trial_ids.copy()}

    def close(self):
        self.closed = True


@contextmanager
def fake_runners():
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(dftseq.build, "make_runner", LoggingFake)
        yield


SPEC = load_task(TASKS / "pick_place.yaml", ["run.trials=5", "run.transitions=60",
                                             "run.checkpoint_every=20"]).spec


def _drive(runner, calls):
    """Advance through ``calls`` sizes; at each checkpoint collect what the driver reads."""
    seen = []
    for n in calls:
        runner.advance(n)
        if runner.transitions_done % 20 == 0:
            step = checkpoint_step(runner)
            seen.append((step, runner.state_dict()))
    return seen


def _same(a, b):
    assert len(a) == len(b)
    for (sa, da), (sb, db) in zip(a, b, strict=True):
        for f in Checkpoint.__dataclass_fields__:
            np.testing.assert_array_equal(getattr(sa.checkpoint, f), getattr(sb.checkpoint, f),
                                          err_msg=f)
        np.testing.assert_array_equal(sa.summary.discovery_transition,
                                      sb.summary.discovery_transition)
        np.testing.assert_array_equal(sa.events, sb.events)
        la, lb = sa.field_log, sb.field_log
        for k in ("time", "trial"):
            np.testing.assert_array_equal(getattr(la, k), getattr(lb, k), err_msg=k)
        for k in la.nodes:
            np.testing.assert_array_equal(la.nodes[k], lb.nodes[k], err_msg=k)
        assert la.timeline.keys() == lb.timeline.keys()
        for k in la.timeline:
            np.testing.assert_array_equal(la.timeline[k], lb.timeline[k], err_msg=k)
        assert (la.behaviours, la.states, la.decimation) == (lb.behaviours, lb.states,
                                                             lb.decimation)
        assert da.keys() == db.keys()
        for k in da:
            np.testing.assert_array_equal(da[k], db[k], err_msg=k)


def _canonical(runner, calls):
    """One runner holding every trial, its logs put in (trial, time) order."""
    seen = _drive(runner, calls)
    out = []
    for step, state in seen:
        out.append((parallel.BlockStep(step.checkpoint, step.summary, step.events,
                                       parallel.join_field_logs([step.field_log])), state))
    return out


@st.composite
def splits(draw):
    n = 5
    cuts = sorted(draw(st.sets(st.integers(1, n - 1), max_size=n - 1)))
    sizes = [b - a for a, b in zip([0, *cuts], [*cuts, n], strict=True)]
    calls, left = [], 60
    while left:
        c = draw(st.integers(1, min(left, 25)))
        calls.append(c)
        left -= c
    return sizes, calls


@settings(max_examples=12, deadline=None, derandomize=True, database=None)
@given(splits())
def test_any_split_and_call_sizes_give_the_whole_batch(case):
    sizes, calls = case
    ids = np.arange(5, dtype=np.int64)
    with fake_runners():
        expected = _canonical(LoggingFake(SPEC, ids), calls)
        runner = parallel.BlockRunner(SPEC, ids, _blocks(ids, sizes))
        got = _drive(runner, calls)
        runner.close()
    _same(got, expected)


def test_resume_state_split_over_other_blocks_continues_the_same_run():
    ids = np.arange(5, dtype=np.int64)
    with fake_runners():
        whole = LoggingFake(SPEC, ids)
        whole.advance(20)
        checkpoint_step(whole)
        state = whole.state_dict()
        expected = _canonical(whole, [20, 20])
        runner = parallel.BlockRunner(SPEC, ids, _blocks(ids, [1, 3, 1]))
        runner.load_state_dict(state)
        assert runner.transitions_done == 20
        with pytest.raises(RuntimeError, match="^load_state_dict must come before the first "
                                               "advance$"):
            runner.load_state_dict(state)
        got = _drive(runner, [20, 20])
    _same(got, expected)
    with pytest.raises(ValueError, match="^state_dict belongs to other trial ids$"):
        parallel.BlockRunner(SPEC, ids, _blocks(ids, [5])).load_state_dict(
            {**state, "trial_ids": ids + 1})


def test_calls_carry_the_spec_and_state_only_first_and_close_frees_the_runners():
    ids = np.arange(4, dtype=np.int64)
    blocks = _blocks(ids, [2, 2])
    with fake_runners():
        runner = parallel.BlockRunner(SPEC, ids, blocks)
        assert runner.transitions_done == 0 and runner.n_trials == 4
        runner.close()  # nothing started: no call
        assert blocks[0].executor.calls == []
        runner.advance(7)
        runner.advance(13)
        first, second = (c[0] for c in blocks[1].executor.calls)
        assert first.spec is SPEC and second.spec is None and first.state is None
        assert (first.n, first.checkpoint, second.n, second.checkpoint) == (7, False, 13, True)
        assert first.key == second.key == f"{runner._key}-1"
        assert first.trial_ids.tolist() == [2, 3] and not first.close
        assert runner.time_steps_done == 4 * 20 * 7
        assert first.key in parallel._RUNNERS
        made = parallel._RUNNERS[first.key]
        runner.close()
        last = blocks[1].executor.calls[-1][0]
        assert last.close and last.n == 0 and not last.checkpoint
        assert first.key not in parallel._RUNNERS and made.closed
        with pytest.raises(ValueError, match="^n must be >= 0$"):
            runner.advance(-1)


def test_checkpoint_flags_of_the_calls():
    ids = np.arange(2, dtype=np.int64)
    spec = load_task(TASKS / "pick_place.yaml", ["run.trials=2", "run.transitions=50",
                                                 "run.checkpoint_every=20"]).spec
    blocks = _blocks(ids, [2])
    with fake_runners():
        runner = parallel.BlockRunner(spec, ids, blocks)
        for n in (5, 15, 20, 3, 7):
            runner.advance(n)
        flags = [(c[0].n, c[0].checkpoint) for c in blocks[0].executor.calls]
        assert flags == [(5, False), (15, True), (20, True), (3, False), (7, True)]
        # metrics between checkpoints ask the block for one (n=0)
        runner.advance(0)
        cp = runner.snapshot()
        assert cp.transition == 50
        n_calls = len(blocks[0].executor.calls)
        runner.summary()
        runner.state_dict()
        assert len(blocks[0].executor.calls) == n_calls  # already at a checkpoint
        runner.close()


def test_block_call_without_its_runner_says_so():
    call = parallel.BlockCall("gone", np.arange(2), 1, False)
    with pytest.raises(RuntimeError, match=r"^block gone: its runner is gone from this worker "
                                           r"\(was the worker restarted\?\)$"):
        parallel.block_call(call)


def test_block_call_reports_time_steps_and_cpu():
    with fake_runners():
        r = parallel.block_call(parallel.BlockCall("k1", np.arange(3), 4, False, SPEC))
        assert (r.transitions_done, r.time_steps, r.step, r.state) == (4, 3 * 28, None, None)
        assert r.cpu_s > 0
        r = parallel.block_call(parallel.BlockCall("k1", np.arange(3), 0, True, None, None,
                                                   True))
        assert r.time_steps == 3 * 28 and r.step.checkpoint.transition == 4
        assert int(r.state["transitions_done"]) == 4
        assert "k1" not in parallel._RUNNERS
        src = LoggingFake(SPEC, np.arange(3))
        src.advance(9)
        st0 = src.state_dict()
        r = parallel.block_call(parallel.BlockCall("k2", np.arange(3), 1, True, SPEC, st0,
                                                   True))
        assert r.transitions_done == 10


def test_block_call_advances_on_one_thread(monkeypatch):
    import numba

    seen = []

    class Probe(LoggingFake):
        def advance(self, n):
            seen.append(numba.get_num_threads())
            super().advance(n)

    monkeypatch.setattr(dftseq.build, "make_runner", Probe)
    parallel.block_call(parallel.BlockCall("k3", np.arange(2), 2, False, SPEC, None, True))
    parallel.block_call(parallel.BlockCall("k4", np.arange(2), 0, False, SPEC, None, True))
    assert seen == [1]


# ------------------------------------------------------------------------ failures
class _Pending(cf.Executor):
    def __init__(self):
        self.futures = []

    def submit(self, fn, *a, **k):
        f = cf.Future()
        self.futures.append(f)
        return f


def test_a_block_whose_worker_left_fails_with_its_trials(monkeypatch):
    monkeypatch.setattr(parallel, "POLL_S", 0.001)
    checks = []

    def alive():
        checks.append(1)
        return len(checks) < 3

    ex = _Pending()
    block = parallel.Block(0, np.array([7, 8, 9]), ex, "Dask worker tcp://w:1", alive)
    runner = parallel.BlockRunner(SPEC, np.array([7, 8, 9]), [block])
    with pytest.raises(RuntimeError) as info:
        runner.advance(1)
    assert str(info.value) == ("block 0 (trials 7..9) on Dask worker tcp://w:1: the worker is "
                               "gone")
    assert len(checks) == 3 and ex.futures[0].cancelled()


class _Broken(cf.Executor):
    def __init__(self, at_submit):
        self.at_submit = at_submit

    def submit(self, fn, *a, **k):
        if self.at_submit:
            raise cf.process.BrokenProcessPool("pool broke")
        f = cf.Future()
        f.set_exception(cf.process.BrokenProcessPool("died"))
        return f


@pytest.mark.parametrize(("at_submit", "why"), [(True, "pool broke"), (False, "died")])
def test_a_dead_worker_process_is_named(at_submit, why):
    block = parallel.Block(0, np.array([3, 4]), _Broken(at_submit), "worker process 1",
                           lambda: True)
    runner = parallel.BlockRunner(SPEC, np.array([3, 4]), [block])
    with pytest.raises(RuntimeError) as info:
        runner.advance(2)
    assert str(info.value) == (f"block 0 (trials 3..4) on worker process 1: the worker "
                               f"process died ({why})")
    assert info.value.__cause__ is None and info.value.__suppress_context__


def test_a_cancelled_block_is_named():
    class Cancelled(cf.Executor):
        def submit(self, fn, *a, **k):
            f = cf.Future()
            f.cancel()
            f.set_running_or_notify_cancel()  # as an executor does for a cancelled call
            return f

    block = parallel.Block(0, np.array([0]), Cancelled(), "w", lambda: True)
    with pytest.raises(RuntimeError, match=r"^block 0 \(trials 0..0\) on w: cancelled$"):
        parallel.BlockRunner(SPEC, np.array([0]), [block]).advance(1)


def test_close_after_a_failure_is_quiet():
    block = parallel.Block(0, np.array([0]), _Broken(True), "w", lambda: True)
    runner = parallel.BlockRunner(SPEC, np.array([0]), [block])
    runner._started = True
    runner.close()  # no exception


# ------------------------------------------------------------------------ pieces
def test_split_trials_by_hand():
    ids = np.arange(10, 17)
    assert [b.tolist() for b in parallel.split_trials(ids, 3)] == [[10, 11, 12], [13, 14],
                                                                  [15, 16]]
    assert [b.tolist() for b in parallel.split_trials(ids, 1)] == [list(range(10, 17))]
    assert [b.tolist() for b in parallel.split_trials(ids, 0)] == [list(range(10, 17))]
    assert len(parallel.split_trials(ids, 7)) == 7 and len(parallel.split_trials(ids, 99)) == 7
    assert parallel.split_trials(np.array([1, 2], dtype=np.int32), 2)[0].dtype == np.int64
    assert parallel.split_trials(np.arange(0), 3) == []


def test_rows_and_split_state_by_hand():
    ids = np.array([2, 5, 6, 9])
    assert parallel._rows(ids, np.array([5, 6])) == slice(1, 3)
    assert parallel._rows(ids, np.array([2])) == slice(0, 1)
    d = {"t": np.int64(4), "v": np.arange(8).reshape(4, 2)}
    part = parallel.split_state(d, 4, slice(1, 3))
    assert int(part["t"]) == 4 and part["v"].tolist() == [[2, 3], [4, 5]]
    part["v"][0, 0] = 99
    assert d["v"][1, 0] == 2  # a copy
    with pytest.raises(ValueError, match=r"^resume state 'v' has 4 rows for 3 trials$"):
        parallel.split_state(d, 3, slice(0, 1))
    joined = parallel.join_states([parallel.split_state(d, 4, slice(0, 1)),
                                   parallel.split_state(d, 4, slice(1, 4))], 4)
    assert int(joined["t"]) == 4 and joined["v"].tolist() == d["v"].tolist()


def test_join_field_logs_by_hand():
    a = FieldLog(time=np.array([0, 1, 0]), trial=np.array([1, 1, 0]),
                 nodes={"u": np.array([10.0, 11.0, 0.0])},
                 fields={"f": np.array([[10.0, 10.5], [11.0, 11.5], [0.0, 0.5]])},
                 timeline={"trial": np.array([1, 0]), "transition": np.array([2, 5])},
                 behaviours=("b",), states=("s",), decimation=2)
    b = FieldLog(time=np.array([1]), trial=np.array([0]), nodes={"u": np.array([1.0])},
                 fields={"f": np.array([[1.0, 1.5]])},
                 timeline={"trial": np.array([0]), "transition": np.array([1])})
    out = parallel.join_field_logs([a, b])
    assert out.time.tolist() == [0, 1, 0, 1] and out.trial.tolist() == [0, 0, 1, 1]
    assert out.nodes["u"].tolist() == [0.0, 1.0, 10.0, 11.0]
    assert out.fields["f"].tolist() == [[0.0, 0.5], [1.0, 1.5], [10.0, 10.5], [11.0, 11.5]]
    assert out.timeline["trial"].tolist() == [0, 0, 1]
    assert out.timeline["transition"].tolist() == [1, 5, 2]
    assert (out.behaviours, out.states, out.decimation) == (("b",), ("s",), 2)
    empty = FieldLog(time=np.array([0]), trial=np.array([0]), nodes={"u": np.array([1.0])},
                     timeline={"trial": np.zeros(0, np.int64),
                               "transition": np.zeros(0, np.int64)})
    assert parallel.join_field_logs([empty]).timeline["trial"].tolist() == []
    none = FieldLog(time=np.array([0]), trial=np.array([0]), nodes={})
    assert parallel.join_field_logs([none]).timeline == {}
    assert parallel.join_field_logs([none]).fields == {}


def test_block_runners_remember_what_they_made():
    made = parallel.BlockRunners(lambda spec, ids: f"R{len(ids)}")
    assert made.time_steps_done is None
    assert made(SPEC, np.arange(3)) == "R3" and made.runners == ["R3"]

    class R:
        time_steps_done = 11

    made = parallel.BlockRunners(lambda spec, ids: R())
    made(SPEC, np.arange(1))
    assert made.time_steps_done == 11


@pytest.mark.parametrize("n", [0, -1])
def test_block_runners_refuse_fewer_than_one_worker(n):
    with pytest.raises(UserError, match=rf"^--workers must be at least 1, got {n}$"), \
            parallel.block_runners(workers=n):
        pass


def test_local_block_runners_train_the_same_run(tmp_path, monkeypatch):
    """The local path with its pools replaced by in-process ones: the same data.h5 as a run
    without workers, one pool per block, every runner closed at the end."""
    pools = []

    @contextmanager
    def local(n):
        ex = Here()
        pools.append((n, ex))
        yield executors.Workers(ex, lambda: None)

    monkeypatch.setattr(executors, "local_executor", local)
    monkeypatch.setattr(executors, "default_workers", lambda: 3)
    loaded = load_task(TASKS / "pick_place.yaml", ["run.trials=4", "run.transitions=200",
                                                   "run.checkpoint_every=100"])
    ref = lifecycle.train(loaded, tmp_path / "a", handle_signals=False)
    with parallel.block_runners() as factory:
        out = lifecycle.train(loaded, tmp_path / "b", handle_signals=False,
                              runner_factory=factory)
        assert factory.time_steps_done == factory.runners[0].time_steps_done > 0
        blocks = factory.runners[0].blocks
    assert out.status == "completed"
    assert [n for n, _ in pools] == [1, 1, 1]
    assert [b.trial_ids.tolist() for b in blocks] == [[0, 1], [2], [3]]
    assert [b.where for b in blocks] == ["worker process 0", "worker process 1",
                                         "worker process 2"]
    assert all(b.alive() for b in blocks)
    assert pools[0][1].calls[-1][0].close  # closed when the context ended
    with parallel.block_runners(workers=2) as factory:
        factory(loaded.spec, np.arange(4))
    assert len(pools) == 5
    for name in ("checkpoints/transition", "curves/policy_correctness", "trials/index",
                 "values"):
        with h5py.File(ref.path / "data.h5") as fa, h5py.File(out.path / "data.h5") as fb:
            np.testing.assert_array_equal(fa[name][()], fb[name][()], err_msg=name)
    assert json.loads((out.path / "manifest.json").read_text())["status"] == "completed"


class FakeClient:
    def __init__(self, workers):
        self.workers = dict.fromkeys(workers, {})
        self.made = []

    def scheduler_info(self):
        return {"workers": self.workers}

    def get_executor(self, **kw):
        self.made.append(kw)
        return Here()


def test_dask_blocks_one_per_worker_in_address_order():
    client = FakeClient(["tcp://b:2", "tcp://a:1", "tcp://c:3"])
    blocks = parallel._dask_blocks(client, np.arange(7), None)
    assert [b.trial_ids.tolist() for b in blocks] == [[0, 1, 2], [3, 4], [5, 6]]
    assert [b.where for b in blocks] == ["Dask worker tcp://a:1", "Dask worker tcp://b:2",
                                         "Dask worker tcp://c:3"]
    assert client.made == [{"workers": [a], "allow_other_workers": False, "pure": False}
                           for a in ("tcp://a:1", "tcp://b:2", "tcp://c:3")]
    assert all(b.alive() for b in blocks)
    del client.workers["tcp://b:2"]
    assert [b.alive() for b in blocks] == [True, False, True]
    two = parallel._dask_blocks(client, np.arange(7), 5)
    assert [b.trial_ids.tolist() for b in two] == [[0, 1, 2, 3], [4, 5, 6]]
    one = parallel._dask_blocks(client, np.arange(7), 1)
    assert [b.trial_ids.tolist() for b in one] == [list(range(7))]
    with pytest.raises(UserError) as info:
        parallel._dask_blocks(FakeClient([]), np.arange(3), None)
    assert str(info.value) == "the Dask cluster has no workers"
    assert info.value.hint == "start some with `dask worker tcp://HOST:8786`"


def test_dask_block_runners_use_the_client(monkeypatch):
    client = FakeClient(["tcp://a:1", "tcp://b:2"])
    seen = []

    @contextmanager
    def connect(s):
        seen.append(s)
        yield client

    monkeypatch.setattr(executors, "dask_client", connect)
    with fake_runners(), parallel.block_runners(scheduler="tcp://h:9") as factory:
        r = factory(SPEC, np.arange(5))
        r.advance(20)
        assert [b.where for b in r.blocks] == ["Dask worker tcp://a:1", "Dask worker tcp://b:2"]
    assert seen == ["tcp://h:9"]
    assert r.blocks[0].executor.calls[-1][0].close
