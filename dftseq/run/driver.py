"""The run loop: advance a runner checkpoint by checkpoint, recording into data.h5.

After every checkpoint the rows are flushed to ``data.h5``, a resume point is saved and
the manifest's heartbeat carries progress and result. A stop (signal or the caller's
event) is honoured between ``advance`` calls, which are sized to take about
``TARGET_CALL_S`` of wall time.
"""

from __future__ import annotations

import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np

from dftseq.errors import RunInterrupted, StorageError, is_filesystem_error, os_errno
from dftseq.record import manifest as M
from dftseq.record import schema as S
from dftseq.record.lock import RunLock
from dftseq.record.result import ConvergenceTracker, result_summary
from dftseq.record.resume import FILENAME as RESUME_FILE
from dftseq.record.resume import save_resume
from dftseq.record.space import ensure_space
from dftseq.record.writer import RunWriter, quiet_h5_teardown
from dftseq.run import _testhooks
from dftseq.run.block import BlockStep, checkpoint_step
from dftseq.run.events import ProgressEvent, ProgressFn, RunOutcome, StopEvent
from dftseq.run.executors import one_thread
from dftseq.run.stopping import Stop, stop_on_signals

TARGET_CALL_S = 0.1  # wall time per runner.advance call: bounds the reaction to a stop
# Test-only pause (dftseq.run._testhooks; installed by the test suite only, never by an
# environment variable): after checkpoint k the run waits until the test deletes
# <run_dir>/test-paused, so a test meets the run at a known point on any machine.
TEST_PAUSE_FILE = _testhooks.PAUSE_FILE


def error_record(exc: BaseException, path: Path | None = None) -> dict[str, Any]:
    """The manifest's ``error`` field for an exception (file-system errors: with the
    errno and a one-line ``path: errno text`` message, which the CLI shows)."""
    record = {"type": type(exc).__name__, "message": str(exc),
              "traceback": "".join(traceback.format_exception(exc))}
    if is_filesystem_error(exc):
        where = getattr(exc, "filename", None) or path
        record.update(errno=os_errno(exc), storage=str(StorageError.from_os_error(exc, where)))
        quiet_h5_teardown()
    return record


class Driver:
    """Advance a runner checkpoint by checkpoint, recording as it goes."""

    def __init__(self, runner: Any, writer: RunWriter, manifest: M.Manifest, spec: Any,
                 progress: ProgressFn | None, lock: RunLock | None = None):
        self.runner, self.writer, self.manifest, self.spec = runner, writer, manifest, spec
        self.progress = progress
        self.lock = lock  # released when the run ends
        self.pause_at = _testhooks.pause_at()  # 0 unless the test suite installed a pause
        self.total = int(spec.run.transitions)
        self.every = int(spec.run.checkpoint_every)
        self.last_pc: np.ndarray | None = None  # policy correctness at the last checkpoint
        self.x: list[int] = []
        self.converged = ConvergenceTracker(np.full(int(runner.n_trials), -1, dtype=np.int64))
        self.chunk = 1
        self.resume_bytes = 0  # size of the last resume.npz (the next one is as large)
        self.result: dict[str, Any] | None = None

    def load_curves(self) -> None:
        """Recover the curve so far (for convergence) from data.h5 and recompute the result
        from it and the restored runner, never from the manifest (which can lag)."""
        c = self.writer.n_checkpoints
        pc = self.writer.f["curves/policy_correctness"][:, :c].astype(np.float64)
        self.x = [int(t) for t in self.writer.f["checkpoints/transition"][:c]]
        self.last_pc = pc[:, c - 1] if c else None
        self.converged = ConvergenceTracker.from_curve(pc, np.asarray(self.x, dtype=np.int64))
        if self.last_pc is not None:
            discovery = np.asarray(self.runner.summary().discovery_transition)
            self.result = result_summary(self.last_pc, discovery, self.converged.since,
                                         int(self.runner.transitions_done), c,
                                         _learned(self.runner.summary(),
                                                  self.converged.since)["learned_transition"])

    def fail_at_start(self, exc: BaseException) -> RunOutcome:
        """End a run that could not start (e.g. its manifest could not be rewritten)."""
        return self._end(M.FAILED, error_record(exc, self.manifest.path))

    @property
    def h5_path(self) -> Path:
        return self.manifest.path.parent / S.FILENAME

    def run(self, stop_event: StopEvent | None, handle_signals: bool) -> RunOutcome:
        stop = Stop(stop_event)
        try:
            # an in-process runner advances on one thread, as a worker does (the same
            # kernels the warm-up compiled; more cores: --workers); workers are unaffected
            with stop_on_signals(stop, handle_signals), self.manifest.beating(), one_thread():
                finished = self._loop(stop)
        except (KeyboardInterrupt, RunInterrupted):
            return self._end(M.INTERRUPTED)
        except Exception as exc:  # recorded, not swallowed: the caller reports it
            return self._end(M.FAILED, error_record(exc, self.h5_path))
        if not finished:
            # The resume point stays at the last checkpoint: the partial interval since
            # then is dropped (and recomputed on resume), so logs drained per interval
            # come out exactly as in an uninterrupted run.
            return self._end(M.INTERRUPTED)
        return self._end(M.COMPLETED)

    def _loop(self, stop: Stop) -> bool:
        if self.writer.n_checkpoints == 0 and self.runner.transitions_done == 0:
            self._checkpoint()
        self._report(False)  # show the bar at once (the first call may compile kernels)
        while self.runner.transitions_done < self.total:
            self._test_pause(stop)
            if stop.is_set():
                return False
            done = int(self.runner.transitions_done)
            target = min(self.total, (done // self.every + 1) * self.every)
            n = min(self.chunk, target - done)
            t0 = time.perf_counter()
            self.runner.advance(n)
            self._adapt(n, time.perf_counter() - t0)
            at_checkpoint = int(self.runner.transitions_done) == target
            if at_checkpoint:
                self._checkpoint()
            self.manifest.heartbeat(progress=self._progress_fields())
            self._report(at_checkpoint)
        return True

    def _test_pause(self, stop: Stop) -> None:
        """The test-only pause (:mod:`dftseq.run._testhooks`; once, at checkpoint k)."""
        if not self.pause_at or self.writer.n_checkpoints != self.pause_at:
            return
        self.pause_at = 0
        self.manifest.heartbeat(force=True, progress=self._progress_fields())
        marker = self.manifest.path.parent / TEST_PAUSE_FILE
        marker.touch()
        while marker.exists() and not stop.is_set():
            time.sleep(0.01)
        marker.unlink(missing_ok=True)

    def _adapt(self, n: int, elapsed: float) -> None:
        if elapsed <= 0:
            self.chunk = max(self.chunk, n) * 8
        else:
            scale = min(8.0, max(0.25, TARGET_CALL_S / elapsed))
            self.chunk = max(1, int(n * scale))

    def _checkpoint(self) -> None:
        self._record(checkpoint_step(self.runner))
        self._save_resume()
        self.manifest.heartbeat(result=self.result, progress=self._progress_fields())

    def _record(self, step: BlockStep) -> None:
        """Write one checkpoint's logs, rows and per-trial summaries into data.h5."""
        ensure_space(self.h5_path, _step_bytes(step) + self.resume_bytes)
        if step.events is not None:
            self.writer.append_events(step.events)
        if step.field_log is not None:
            from dftseq.record.fields import write_field_log

            write_field_log(self.writer, step.field_log)
        cp = step.checkpoint
        self.last_pc = np.asarray(cp.policy_correctness)
        self.x.append(int(cp.transition))
        conv = self.converged.update(self.last_pc, self.x[-1])
        trial_fields = {
            "discovery_transition": np.asarray(step.summary.discovery_transition),
            "discovery_time_step": np.asarray(step.summary.discovery_time_step),
            "convergence_transition": conv,
            **_learned(step.summary, conv),
        }
        self.writer.append_checkpoint(cp, trial_fields)
        self.result = result_summary(self.last_pc, trial_fields["discovery_transition"], conv,
                                     int(self.runner.transitions_done), len(self.x),
                                     trial_fields["learned_transition"])

    def _save_resume(self) -> None:
        """Save the resume point: the runner now, and data.h5 as just flushed."""
        run_dir = self.manifest.path.parent
        save_resume(run_dir, self.runner.state_dict(), self.writer.lengths(),
                    run_id=self.manifest.data.get("run_id"))
        self.resume_bytes = (run_dir / RESUME_FILE).stat().st_size

    def _progress_fields(self, final: bool = False) -> dict[str, int]:
        done = int(self.runner.transitions_done)
        if final and self.x:  # an interrupted run resumes from its last checkpoint
            done = self.x[-1]
        return {"transitions_done": done, "checkpoints": self.writer.n_checkpoints}

    def _report(self, at_checkpoint: bool) -> None:
        if self.progress is None:
            return
        pc = float(np.mean(self.last_pc)) if self.last_pc is not None else None
        self.progress(ProgressEvent(int(self.runner.transitions_done), self.total,
                                    int(self.runner.n_trials), pc, at_checkpoint))

    def _end(self, status: str, error: dict[str, Any] | None = None) -> RunOutcome:
        """Close data.h5 and record the end; on a full disk each step that still can."""
        try:
            self.writer.close()
        except Exception as exc:  # h5py: RuntimeError or OSError on a full disk
            if status != M.FAILED:
                status, error = M.FAILED, error_record(exc, self.h5_path)
        try:
            self.manifest.finish(status, error=error, result=self.result,
                                 progress=self._progress_fields(final=True))
        except OSError as exc:  # the manifest keeps its last version (status running: dead)
            if error is None or not is_filesystem_error(exc):
                status, error = M.FAILED, error_record(exc, self.manifest.path)
        finally:
            if self.lock is not None:
                self.lock.release()
        return RunOutcome(self.manifest.path.parent, status, self.result, error)


def _learned(summary: Any, conv: np.ndarray) -> dict[str, np.ndarray]:
    """The exact learned transition and time step of a summary; a runner that does not
    track them (test doubles) gets the checkpoint estimate and -1."""
    if summary.learned_transition is None:
        return {"learned_transition": np.asarray(conv),
                "learned_time_step": np.full(len(conv), -1, dtype=np.int64)}
    return {"learned_transition": np.asarray(summary.learned_transition),
            "learned_time_step": np.asarray(summary.learned_time_step)}


def _step_bytes(step: BlockStep) -> int:
    """Uncompressed bytes a checkpoint adds to data.h5 (an upper bound of the real size)."""
    cp = step.checkpoint
    arrays = [cp.policy_correctness, cp.margins, cp.cumulative_reward, cp.epsilon,
              cp.episodes, cp.time_steps, cp.values]
    total = sum(int(np.asarray(a).nbytes) for a in arrays)
    if step.events is not None:
        events = step.events
        columns = [events[k] for k in events.dtype.names] if getattr(events, "dtype", None) \
            is not None and events.dtype.names else list(dict(events).values())
        total += sum(int(np.asarray(c).nbytes) for c in columns)
    return total
