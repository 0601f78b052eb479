"""A study's executor on two small real sweeps, run in this process: every missing cell
runs once, finished cells are reused, a lost cell is recorded as failed, and the cells
read back are the run directories' own per-trial results."""

from __future__ import annotations

from concurrent.futures import Executor, Future
from contextlib import contextmanager

import h5py
import numpy as np
import pytest

from dftseq.run.executors import Workers
from dftseq.study import execute
from dftseq.study.tasks import chain_task, write_task
from dftseq.sweep import layout
from dftseq.sweep.runner import plan_sweep


class InProcess(Executor):
    """Runs each submitted call at once, in this process."""

    def __init__(self, log: list) -> None:
        self.log = log

    def submit(self, fn, *args, **kwargs):  # noqa: ANN001, ANN201
        fut: Future = Future()
        self.log.append(args[0].label)
        try:
            fut.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - the future carries it
            fut.set_exception(exc)
        return fut


@pytest.fixture
def pool(monkeypatch):
    state = {"submitted": [], "opened": [], "stopped": 0}

    @contextmanager
    def opened(n, scheduler):
        state["opened"].append((n, scheduler))

        def stop():
            state["stopped"] += 1

        yield Workers(InProcess(state["submitted"]), stop)

    monkeypatch.setattr(execute, "open_executor", opened)
    monkeypatch.setattr(execute, "warm_kernels", lambda jobs: None)
    return state


def _plans(tmp_path):
    task, _ = write_task(chain_task(2), tmp_path / "tasks")
    sets = ["run.trials=3", "run.transitions=400", "run.checkpoint_every=100"]
    a = plan_sweep(task, ["learner.kind=tlearn,sarsa"], sets, seed=5,
                   sweeps_dir=tmp_path / "sweeps")
    b = plan_sweep(task, ["learner.alpha=0.1"], sets, seed=5, sweeps_dir=tmp_path / "sweeps")
    return a, b


def test_run_plans_runs_missing_cells_once_and_reuses_finished_ones(tmp_path, pool):
    import time

    a, b = _plans(tmp_path)
    t0, c0 = time.perf_counter(), _usage()
    cost = execute.run_plans([a, b], workers=4)
    assert cost.wall_s <= time.perf_counter() - t0  # the time of the call itself
    assert cost.cpu_s <= _usage() - c0
    assert (cost.cells_run, cost.cells_reused) == (3, 0)
    assert cost.wall_s > 0 and cost.cpu_s > 0
    assert pool["opened"] == [(3, None)]  # no more workers than cells
    assert sorted(pool["submitted"]) == sorted([j.label for j in a.jobs + b.jobs])
    results = layout.read_results(a.path)
    assert [r["index"] for r in sorted(results, key=lambda r: r["index"])] == [0, 1]
    assert {r["status"] for r in results} == {"completed"}
    again = execute.run_plans([a, b], workers=4)
    assert (again.cells_run, again.cells_reused) == (0, 3)
    assert pool["opened"] == [(3, None)]  # nothing to run: no pool
    assert all("schema" not in r for r in layout.read_results(a.path))


def test_read_cells_are_the_run_directories_results(tmp_path, pool):
    a, _ = _plans(tmp_path)
    execute.run_plans([a], workers=1)
    cells = execute.read_cells(a)
    assert [c.values for c in cells] == [{"learner.kind": "tlearn"}, {"learner.kind": "sarsa"}]
    for c in cells:
        with h5py.File(c.run_dir / "data.h5", "r") as f:
            t = f["trials"]
            np.testing.assert_array_equal(c.discovery, t["discovery_transition"][()])
            np.testing.assert_array_equal(c.convergence, t["learned_transition"][()])
            np.testing.assert_array_equal(c.checkpoint_convergence,
                                          t["convergence_transition"][()])
            np.testing.assert_array_equal(c.final_pc, f["curves/policy_correctness"][:, -1])
        assert c.transitions == 400 and c.discovery.shape == (3,)


def test_a_lost_cell_is_recorded_as_failed_and_not_read(tmp_path, pool, monkeypatch):
    a, _ = _plans(tmp_path)
    real = execute.run_cell

    def flaky(job):
        if job.index == 0:
            raise RuntimeError("gone")
        return real(job)

    monkeypatch.setattr(execute, "run_cell", flaky)
    cost = execute.run_plans([a], workers=2)
    assert cost.cells_run == 2
    by_index = {r["index"]: r for r in layout.read_results(a.path)}
    assert by_index[1]["status"] == "completed"
    assert by_index[0]["status"] == "failed"
    assert by_index[0]["error"] == "worker lost: RuntimeError: gone"
    # the failed first cell is skipped, the completed second one still read
    assert [c.values for c in execute.read_cells(a)] == [{"learner.kind": "sarsa"}]
    monkeypatch.setattr(execute, "run_cell", real)
    retry = execute.run_plans([a], workers=2)  # the failed cell runs again, alone
    assert (retry.cells_run, retry.cells_reused) == (1, 1)
    assert pool["opened"][-1] == (1, None)
    assert len(execute.read_cells(a)) == 2


def test_an_interrupt_stops_the_pool_and_is_raised(tmp_path, pool, monkeypatch):
    a, _ = _plans(tmp_path)

    def interrupted(job):
        raise KeyboardInterrupt

    monkeypatch.setattr(execute, "run_cell", interrupted)
    with pytest.raises(KeyboardInterrupt):
        execute.run_plans([a], workers=2)
    assert pool["stopped"] == 1
    assert layout.read_results(a.path) == []  # nothing finished, nothing recorded


def test_a_scheduler_gets_no_local_worker_count(tmp_path, pool):
    a, _ = _plans(tmp_path)
    execute.run_plans([a], workers=2, scheduler="tcp://h:1")
    assert pool["opened"] == [(None, "tcp://h:1")]


def test_read_cells_fallbacks_of_older_and_empty_runs(tmp_path, pool, monkeypatch):
    from types import SimpleNamespace

    from dftseq.record import reader

    a, _ = _plans(tmp_path)
    execute.run_plans([a], workers=1)
    conv = np.array([5, -1])
    pc = np.array([[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])
    older = SimpleNamespace(path=tmp_path, n_trials=2, n_checkpoints=3,
                            transitions=np.array([100, 200, 300]), policy_correctness=pc,
                            trials={"discovery_transition": conv, "convergence_transition": conv})
    monkeypatch.setattr(reader, "read_run", lambda path, values: older)
    c = execute.read_cells(a)[0]
    np.testing.assert_array_equal(c.convergence, conv)  # no learned_transition: checkpoints
    np.testing.assert_array_equal(c.final_pc, [0.3, 0.6])  # the last checkpoint
    assert c.transitions == 300
    empty = SimpleNamespace(path=tmp_path, n_trials=2, n_checkpoints=0, transitions=np.array([]),
                            policy_correctness=np.zeros((2, 0)),
                            trials={"discovery_transition": conv, "convergence_transition": conv,
                                    "learned_transition": conv})
    monkeypatch.setattr(reader, "read_run", lambda path, values: empty)
    c = execute.read_cells(a)[0]
    np.testing.assert_array_equal(c.final_pc, [0.0, 0.0])
    assert c.final_pc.shape == (2,) and c.transitions == 0


def _usage() -> float:
    import resource

    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def test_cpu_counts_this_process_and_its_children():
    import subprocess
    import sys

    subprocess.run([sys.executable, "-c", "sum(range(3 * 10**6))"], check=True)
    a = _usage()
    b = execute._cpu()
    c = _usage()
    assert a <= b <= c  # the children's time counts, every term with its sign
