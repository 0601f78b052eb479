"""Signals on a real `dftseq train` process: SIGINT/SIGTERM stop it within about a second
with status interrupted and exit 130, and --resume gives exactly the data of an
uninterrupted run; after SIGKILL the data.h5 still plots, ls shows the run as dead, and
it resumes to the same data too."""

from __future__ import annotations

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
from conftest import TASKS
from typer.testing import CliRunner

from dftseq.cli.main import app
from dftseq.record.reader import read_run
from dftseq.run import train
from dftseq.spec import load_task

pytestmark = pytest.mark.slow

OVERRIDES = ["run.trials=20", "run.transitions=3000000", "run.checkpoint_every=50000"]
ARGS = [a for o in OVERRIDES for a in ("--set", o)]


def start(runs: Path) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "dftseq.cli.main", "-q", "train", str(TASKS / "pick_place.yaml"),
           *ARGS, "--runs-dir", str(runs)]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_checkpoints(runs: Path, proc: subprocess.Popen, n: int, timeout: float = 60.0
                         ) -> Path:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        for m in runs.glob("*/manifest.json"):
            try:
                if json.loads(m.read_text())["progress"]["checkpoints"] >= n:
                    return m.parent
            except (json.JSONDecodeError, KeyError):
                pass
        time.sleep(0.05)
    raise AssertionError("the run did not reach its checkpoints in time")


def contents(run: Path) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    with h5py.File(run / "data.h5", "r") as f:
        f.visititems(lambda k, o: out.__setitem__(k, o[()]) if isinstance(o, h5py.Dataset)
                     else None)
    return out


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> dict[str, np.ndarray]:
    runs = tmp_path_factory.mktemp("ref")
    outcome = train(load_task(TASKS / "pick_place.yaml", OVERRIDES), runs, handle_signals=False)
    assert outcome.status == "completed"
    return contents(outcome.path)


def assert_same(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def cli(*args):
    return CliRunner().invoke(app, [str(a) for a in args], catch_exceptions=False)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_interrupts_then_resume_is_identical(tmp_path, reference, sig):
    proc = start(tmp_path)
    run = wait_for_checkpoints(tmp_path, proc, 3)
    assert read_run(run, values=False).n_checkpoints >= 3  # readable while being written
    t0 = time.monotonic()
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=30)
    stopped_after = time.monotonic() - t0
    assert proc.returncode == 130, stderr
    assert stopped_after < 1.0, stopped_after  # "within a second", process exit included
    assert stdout.strip().splitlines()[-1] == str(run)
    assert "--resume" in stderr
    m = json.loads((run / "manifest.json").read_text())
    assert m["status"] == "interrupted" and m["stopped_utc"]
    assert 0 < m["progress"]["transitions_done"] < 3000000
    with h5py.File(run / "data.h5", "r") as f:  # valid, with every checkpoint so far
        c = int(f.attrs["n_checkpoints"])
        assert c >= 3 and f["curves/policy_correctness"].shape[1] == c
    res = cli("train", "--resume", run)
    assert res.exit_code == 0, res.output
    assert_same(reference, contents(run))
    assert json.loads((run / "manifest.json").read_text())["status"] == "completed"


def test_sigkill_leaves_a_plottable_file_and_a_dead_run(tmp_path, reference):
    proc = start(tmp_path)
    run = wait_for_checkpoints(tmp_path, proc, 2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    res = cli("plot", run)
    assert res.exit_code == 0, res.output
    assert (run / "figures" / "policy_correctness.png").stat().st_size > 1000
    listing = cli("ls", tmp_path)
    assert "dead?" in listing.stdout
    res = cli("train", "--resume", run)
    assert res.exit_code == 0, res.output
    assert_same(reference, contents(run))


@pytest.mark.parametrize("delay", [0.0, 0.13, 0.31])
def test_sigkill_at_any_moment_leaves_a_readable_file(tmp_path, delay):
    proc = start(tmp_path)
    run = wait_for_checkpoints(tmp_path, proc, 1)
    time.sleep(delay)
    os.kill(proc.pid, signal.SIGKILL)
    proc.communicate(timeout=30)
    record = read_run(run)  # opens; every flushed checkpoint is there and consistent
    c = record.n_checkpoints
    assert c >= 1 and record.values.shape[1] == c and not np.isnan(record.values).any()
    np.testing.assert_array_equal(record.transitions, 50000 * np.arange(c))
