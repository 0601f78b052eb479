"""Trials on workers: the same data.h5 whatever the split; workers end with the driver;
a dead worker fails the run cleanly; bad options are one error line."""

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from dftseq.run import resume, train
from dftseq.run.parallel import block_runners, join_states, split_state, split_trials
from dftseq.spec import load_task

ROOT = Path(__file__).resolve().parents[1]
NEURAL = ["run.trials=3", "run.transitions=120", "run.checkpoint_every=40"]


def _datasets(run_dir: Path) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    with h5py.File(run_dir / "data.h5", "r") as f:
        f.visititems(lambda k, o: out.__setitem__(k, o[()]) if isinstance(o, h5py.Dataset)
                     else None)
    return out


def _assert_same_data(a: Path, b: Path) -> None:
    da, db = _datasets(a), _datasets(b)
    assert da.keys() == db.keys()
    for k in da:
        np.testing.assert_array_equal(da[k], db[k], err_msg=k)


def _cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "dftseq.cli.main", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def _train(tmp: Path, name: str, task: str, overrides: list[str], **kw) -> Path:
    loaded = load_task(ROOT / task, overrides)
    if not kw:
        return train(loaded, tmp, name=name, handle_signals=False).path
    with block_runners(**kw) as factory:
        out = train(loaded, tmp, name=name, handle_signals=False, runner_factory=factory)
    assert out.status == "completed", out.error
    return out.path


@pytest.fixture(scope="module")
def neural_in_process(tmp_path_factory) -> Path:
    return _train(tmp_path_factory.mktemp("inproc"), "one", "tasks/pick_place_neural.yaml",
                  NEURAL)


@pytest.mark.parametrize("workers", [1, 2])
def test_neural_run_is_the_same_on_any_number_of_workers(tmp_path, neural_in_process, workers):
    run = _train(tmp_path, f"w{workers}", "tasks/pick_place_neural.yaml", NEURAL,
                 workers=workers)
    _assert_same_data(neural_in_process, run)


@pytest.mark.slow
def test_cli_workers_and_resume_with_another_split(tmp_path, neural_in_process):
    """`dftseq train --workers 2`, stopped after the first checkpoint, resumed on 1 worker."""
    loaded = load_task(ROOT / "tasks/pick_place_neural.yaml", NEURAL)

    class StopAfterCheckpoint:
        def __init__(self):
            self.seen = 0

        def is_set(self):
            return self.seen >= 2  # the initial checkpoint and the first one after it

    stop = StopAfterCheckpoint()

    def progress(event):
        stop.seen += int(event.checkpoint)

    with block_runners(workers=2) as factory:
        out = train(loaded, tmp_path, name="part", progress=progress, stop_event=stop,
                    handle_signals=False, runner_factory=factory)
    assert out.status == "interrupted"
    with block_runners(workers=1) as factory:
        done = resume(out.path, handle_signals=False, runner_factory=factory)
    assert done.status == "completed"
    _assert_same_data(neural_in_process, done.path)
    r = _cli("train", "tasks/pick_place_neural.yaml", *sum((["--set", o] for o in NEURAL), []),
             "--workers", "2", "--runs-dir", str(tmp_path), "--progress-every", "0.01")
    assert r.returncode == 0, r.stderr
    assert "transitions x 3 trials" in r.stderr and "sim " in r.stderr  # plain progress
    _assert_same_data(neural_in_process, Path(r.stdout.strip().splitlines()[-1]))


def test_state_split_and_join_are_inverse():
    ids = np.arange(7)
    d = {"trial_ids": ids, "root_seed": np.asarray(3), "u": np.arange(14.0).reshape(7, 2)}
    blocks = split_trials(ids, 3)
    assert [b.tolist() for b in blocks] == [[0, 1, 2], [3, 4], [5, 6]]
    parts = [split_state(d, 7, slice(int(b[0]), int(b[-1]) + 1)) for b in blocks]
    joined = join_states(parts, 7)
    for k in d:
        np.testing.assert_array_equal(joined[k], d[k])
    assert len(split_trials(np.arange(2), 8)) == 2  # never an empty block


@pytest.mark.slow
def test_physics_and_dask_runs_are_the_same_on_any_split(tmp_path, neural_in_process):
    from distributed import LocalCluster

    bullet = ["run.trials=2", "run.transitions=4", "run.checkpoint_every=2"]
    task = "tasks/pick_place_bullet.yaml"
    one = _train(tmp_path, "b1", task, bullet, workers=1)
    _assert_same_data(one, _train(tmp_path, "b2", task, bullet, workers=2))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        addr = cluster.scheduler_address
        _assert_same_data(one, _train(tmp_path, "bd", task, bullet, scheduler=addr))
        _assert_same_data(neural_in_process, _train(tmp_path, "nd",
                                                    "tasks/pick_place_neural.yaml", NEURAL,
                                                    scheduler=addr))


# ------------------------------------------------------------------ processes and failures
def _children(pid: int) -> set[int]:
    """Every live descendant of ``pid`` (from /proc)."""
    parents: dict[int, int] = {}
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            with contextlib.suppress(OSError, IndexError, ValueError):
                parents[int(p.name)] = int((p / "stat").read_text().rsplit(")", 1)[1].split()[1])
    found, frontier = set(), {pid}
    while frontier:
        frontier = {c for c, pp in parents.items() if pp in frontier} - found
        found |= frontier
    return found


def _alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def _wait_for(cond, timeout: float, what: str):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = cond()
        if value:
            return value
        time.sleep(0.2)
    raise AssertionError(f"timed out waiting for {what}")


def _start_long_run(tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "dftseq.cli.main", "train", "tasks/pick_place_neural.yaml",
         "--trials", "4", "--transitions", "1000000", "--set", "run.checkpoint_every=20",
         "--workers", "2", "--runs-dir", str(tmp_path), "--progress-every", "0"],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)

    def checkpointed():
        for m in tmp_path.glob("*/manifest.json"):
            try:
                data = json.loads(m.read_text())
            except ValueError:
                continue
            if (data.get("progress") or {}).get("checkpoints", 0) >= 2:
                return m.parent
        return None

    run_dir = _wait_for(checkpointed, 240, "two checkpoints")
    return proc, run_dir


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_killing_the_driver_leaves_no_worker(tmp_path):
    proc, _ = _start_long_run(tmp_path)
    workers = _children(proc.pid)
    assert len(workers) >= 2
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    _wait_for(lambda: not any(_alive(p) for p in workers), 60, "the workers to end")


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_dead_worker_fails_the_run_and_keeps_the_checkpoints(tmp_path):
    proc, run_dir = _start_long_run(tmp_path)
    workers = [p for p in _children(proc.pid)
               if b"spawn_main" in Path(f"/proc/{p}/cmdline").read_bytes()]
    assert workers
    os.kill(workers[0], signal.SIGKILL)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 1, stderr
    manifest = json.loads((run_dir / "manifest.json").read_text())
    assert manifest["status"] == "failed"
    assert "worker process died" in manifest["error"]["message"]
    assert "trials" in manifest["error"]["message"]
    with h5py.File(run_dir / "data.h5", "r") as f:
        assert f["checkpoints/transition"].shape[0] >= 2
    _wait_for(lambda: not any(_alive(p) for p in workers), 60, "the workers to end")


@pytest.mark.parametrize("args", [
    ["--workers", "0"], ["--workers", "-1"],
    pytest.param(["--scheduler", "tcp://127.0.0.1:9"], marks=pytest.mark.slow),  # 10 s wait
])
def test_bad_worker_options_are_one_error_line_and_leave_nothing(tmp_path, args):
    r = _cli("train", "tasks/pick_place_neural.yaml", "--trials", "1", "--transitions", "5",
             "--runs-dir", str(tmp_path / "runs"), *args)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1, r.stderr
    assert "Traceback" not in r.stderr
    assert not (tmp_path / "runs").exists() or not any((tmp_path / "runs").iterdir())
