"""Is a run still running? A killed process that is not reaped yet (a zombie) is dead;
a sweep's attempt with a run.lock is running exactly while a process holds that lock;
without a lock file the manifest's pid and heartbeat decide."""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from pathlib import Path

from dftseq.record import lock
from dftseq.record import manifest as M
from dftseq.sweep.layout import Attempt, still_running


def _state(pid: int) -> str:
    return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]


def test_a_zombie_process_is_dead():
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    try:
        deadline = time.monotonic() + 120  # a hang guard only: the child exits at once
        while _state(child.pid) != "Z" and time.monotonic() < deadline:
            time.sleep(0.01)
        assert _state(child.pid) == "Z"  # exited, not reaped: kill(pid, 0) still succeeds
        data = {"status": M.RUNNING, "heartbeat_utc": M.utc_now(),
                "host": {"hostname": socket.gethostname(), "pid": child.pid}}
        assert M.effective_status(data) == M.DEAD
    finally:
        child.wait()


def test_the_lock_decides_whether_an_attempt_still_runs(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    attempt = Attempt(run, M.RUNNING, None)
    assert still_running(attempt)  # no lock file: trust the manifest's status
    held = lock.RunLock(run).acquire()
    assert still_running(attempt)
    assert not still_running(Attempt(run, M.INTERRUPTED, None))
    held.release()
    assert not still_running(attempt)  # its process let go (or died): not running
