"""Worker processes end with the process that started them.

A local worker calls :func:`die_with_parent` first thing. On Linux the kernel sends it
SIGKILL when its parent dies (``prctl(PR_SET_PDEATHSIG)``, through ctypes); everywhere a
daemon thread also watches the parent's pid and kills the worker when the parent is gone
(the fallback, and the guard against a parent that died before ``prctl`` ran). So even
``kill -9`` of a driver leaves no worker running queued work.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import sys
import threading

PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
WATCH_EVERY_S = 0.25


def set_parent_death_signal(sig: int = signal.SIGKILL) -> bool:
    """Ask Linux to send ``sig`` to this process when its parent dies; ``False`` elsewhere."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        return libc.prctl(PR_SET_PDEATHSIG, int(sig), 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _kill_self() -> None:
    os.kill(os.getpid(), signal.SIGKILL)


def watch_parent(parent_pid: int, every_s: float = WATCH_EVERY_S) -> threading.Thread:
    """A daemon thread that kills this process once ``parent_pid`` is no longer its parent."""

    def watch() -> None:
        while os.getppid() == parent_pid:
            threading.Event().wait(every_s)
        _kill_self()

    thread = threading.Thread(target=watch, name="dftseq-parent-watch", daemon=True)
    thread.start()
    return thread


def die_with_parent(parent_pid: int) -> None:
    """Make this (worker) process end when ``parent_pid`` ends, however it ends."""
    set_parent_death_signal()
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        _kill_self()
    watch_parent(parent_pid)
