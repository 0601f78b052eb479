"""Stopping a run: SIGINT/SIGTERM or the caller's event set a flag the driver polls."""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from dftseq.errors import RunInterrupted
from dftseq.run.events import StopEvent


class Stop:
    """A stop flag set by signals or mirrored from the caller's event."""

    def __init__(self, outer: StopEvent | None):
        self.outer = outer
        self.flag = threading.Event()
        self.count = 0

    def is_set(self) -> bool:
        return self.flag.is_set() or (self.outer is not None and self.outer.is_set())

    def signal(self) -> None:
        self.count += 1
        self.flag.set()
        if self.count > 1:
            raise RunInterrupted("stopped by a second signal")


@contextmanager
def stop_on_signals(stop: Stop, enabled: bool) -> Iterator[None]:
    """SIGINT/SIGTERM set the stop flag (a second one aborts at once); main thread only."""
    if not enabled or threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}

    def handler(signum: int, frame: Any) -> None:
        stop.signal()

    for sig in previous:
        signal.signal(sig, handler)
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
