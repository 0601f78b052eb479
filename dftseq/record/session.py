"""Run a task into a run directory, and resume an interrupted one.

:func:`train` is what ``dftseq train`` and the sweep workers call: it builds the runner,
claims a fresh run directory, records the spec and manifest, then drives the runner
checkpoint by checkpoint into ``data.h5``, saving a resume point after each one.
SIGINT/SIGTERM (or ``stop_event``) stop it within about a second with status
``interrupted``, keeping everything up to the last checkpoint; :func:`resume` continues
such a run (or a killed one) from that checkpoint to exactly the result an
uninterrupted run gives. Importable without typer or rich.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from dftseq.errors import RunInterrupted, UserError
from dftseq.record import manifest as M
from dftseq.record import provenance
from dftseq.record import schema as S
from dftseq.record.result import ConvergenceTracker, result_summary
from dftseq.record.resume import load_resume, save_resume
from dftseq.record.rundir import create_run_dir
from dftseq.record.writer import RunWriter, json_attr

TARGET_CALL_S = 0.1  # wall time per runner.advance call: bounds the reaction to a stop


class StopEvent(Protocol):
    def is_set(self) -> bool: ...


@dataclass(frozen=True)
class ProgressEvent:
    """Sent to the ``progress`` callback after every ``advance`` call."""

    transitions_done: int  # per trial (trials advance in lock step)
    transitions_total: int
    n_trials: int
    policy_correctness_mean: float | None  # at the latest checkpoint
    checkpoint: bool  # True when this event follows a new checkpoint


@dataclass(frozen=True)
class RunOutcome:
    """How a run ended: its directory, status and the manifest's result summary."""

    path: Path
    status: str  # completed | interrupted | failed
    result: dict[str, Any] | None
    error: dict[str, Any] | None = None


ProgressFn = Callable[[ProgressEvent], None]
RunnerFactory = Callable[[Any, np.ndarray], Any]


def _default_factory(spec: Any, trial_ids: np.ndarray) -> Any:
    from dftseq.build import make_runner

    return make_runner(spec, trial_ids)


# --------------------------------------------------------------------------- public API
def train(
    loaded: Any,
    runs_dir: str | Path = "runs",
    name: str | None = None,
    argv: list[str] | None = None,
    progress: ProgressFn | None = None,
    stop_event: StopEvent | None = None,
    *,
    handle_signals: bool = True,
    runner_factory: RunnerFactory | None = None,
) -> RunOutcome:
    """Run ``loaded`` (a :class:`dftseq.spec.LoadedTask`) into a new run directory.

    Bad input raises :class:`UserError` before anything is written. A run that starts
    always returns a :class:`RunOutcome`; a failure is recorded in the manifest.
    """
    from dftseq.spec import dump_resolved

    spec = loaded.spec
    trial_ids = np.arange(spec.run.trials, dtype=np.int64)
    runner = (runner_factory or _default_factory)(spec, trial_ids)
    run_dir = create_run_dir(Path(runs_dir), name or spec.name, spec.learner.kind)
    (run_dir / "spec.yaml").write_text(loaded.text, encoding="utf-8")
    resolved = dump_resolved(spec)
    (run_dir / "spec.resolved.yaml").write_text(resolved, encoding="utf-8")
    (run_dir / "environment.txt").write_text(provenance.environment_text(), encoding="utf-8")
    git, diff = provenance.git_info()
    if diff:
        (run_dir / "git.diff").write_text(diff, encoding="utf-8")
    manifest = M.Manifest(run_dir / M.FILENAME, _new_manifest(run_dir, loaded, argv, git))
    manifest.save()
    try:
        writer = RunWriter.create(
            run_dir / S.FILENAME,
            trial_ids=trial_ids,
            names=_names(spec),
            value_shape=_value_shape(spec) if spec.log.values else None,
            events=spec.log.events,
            attrs=_h5_attrs(manifest.data, resolved, git),
        )
    except Exception as exc:
        manifest.finish(M.FAILED, error=_error(exc))
        raise
    drive = _Drive(runner, writer, manifest, spec, progress)
    return drive.run(stop_event, handle_signals)


def resume(
    run_dir: str | Path,
    argv: list[str] | None = None,
    progress: ProgressFn | None = None,
    stop_event: StopEvent | None = None,
    *,
    handle_signals: bool = True,
    runner_factory: RunnerFactory | None = None,
) -> RunOutcome:
    """Continue an interrupted (or killed, or failed) run from its last resume point."""
    from dftseq.spec import load_task

    run_dir = Path(run_dir)
    manifest = M.load_manifest(run_dir)
    status = M.effective_status(manifest.data)
    if status == M.COMPLETED:
        raise UserError(f"{run_dir}: the run is already completed; nothing to resume")
    if status == M.RUNNING:
        pid = manifest.data.get("host", {}).get("pid")
        raise UserError(f"{run_dir}: the run is still running (pid {pid})",
                        hint="wait for it, or stop it first")
    point = load_resume(run_dir)
    loaded = load_task(run_dir / "spec.resolved.yaml")
    spec = loaded.spec
    try:
        writer = RunWriter.reopen(run_dir / S.FILENAME, point.lengths)
    except (OSError, KeyError) as exc:
        raise UserError(f"{run_dir / S.FILENAME}: cannot reopen for resuming ({exc})") from exc
    try:
        trial_ids = writer.f["trials/index"][()]
        runner = (runner_factory or _default_factory)(spec, trial_ids)
        runner.load_state_dict(point.runner_state)
    except BaseException:
        writer.close()
        raise
    resumes = [*manifest.data.get("resumes", []),
               {"utc": M.utc_now(), "command": list(argv if argv is not None else sys.argv),
                "from_transition": int(runner.transitions_done)}]
    host = provenance.host_info()
    manifest.update(status=M.RUNNING, stopped_utc=None, duration_s=None, error=None,
                    host=host, resumes=resumes, heartbeat_utc=M.utc_now())
    drive = _Drive(runner, writer, manifest, spec, progress)
    drive.load_curves()
    return drive.run(stop_event, handle_signals)


# ------------------------------------------------------------------------ the run loop
class _Drive:
    """Advance a runner checkpoint by checkpoint, recording as it goes."""

    def __init__(self, runner: Any, writer: RunWriter, manifest: M.Manifest, spec: Any,
                 progress: ProgressFn | None):
        self.runner, self.writer, self.manifest, self.spec = runner, writer, manifest, spec
        self.progress = progress
        self.total = int(spec.run.transitions)
        self.every = int(spec.run.checkpoint_every)
        self.last_pc: np.ndarray | None = None  # policy correctness at the last checkpoint
        self.x: list[int] = []
        self.converged = ConvergenceTracker(np.full(int(runner.n_trials), -1, dtype=np.int64))
        self.chunk = 1
        self.result: dict[str, Any] | None = manifest.data.get("result")

    def load_curves(self) -> None:
        """Recover the policy-correctness curve so far (for convergence) from data.h5."""
        c = self.writer.n_checkpoints
        pc = self.writer.f["curves/policy_correctness"][:, :c]
        self.x = [int(t) for t in self.writer.f["checkpoints/transition"][:c]]
        self.last_pc = pc[:, c - 1] if c else None
        self.converged = ConvergenceTracker.from_curve(pc, np.asarray(self.x, dtype=np.int64))

    def run(self, stop_event: StopEvent | None, handle_signals: bool) -> RunOutcome:
        stop = _Stop(stop_event)
        try:
            with _signals(stop, handle_signals), self.manifest.beating():
                finished = self._loop(stop)
        except (KeyboardInterrupt, RunInterrupted):
            return self._end(M.INTERRUPTED)
        except Exception as exc:  # recorded, not swallowed: the caller reports it
            return self._end(M.FAILED, _error(exc))
        if not finished:
            # The resume point stays at the last checkpoint: the partial interval since
            # then is dropped (and recomputed on resume), so logs drained per interval
            # come out exactly as in an uninterrupted run.
            return self._end(M.INTERRUPTED)
        return self._end(M.COMPLETED)

    def _loop(self, stop: _Stop) -> bool:
        if self.writer.n_checkpoints == 0 and self.runner.transitions_done == 0:
            self._checkpoint()
        self._report(False)  # show the bar at once (the first call may compile kernels)
        while self.runner.transitions_done < self.total:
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

    def _adapt(self, n: int, elapsed: float) -> None:
        if elapsed <= 0:
            self.chunk = max(self.chunk, n) * 8
        else:
            scale = min(8.0, max(0.25, TARGET_CALL_S / elapsed))
            self.chunk = max(1, int(n * scale))

    def _checkpoint(self) -> None:
        self._drain_logs()
        cp = self.runner.snapshot()
        self.last_pc = np.asarray(cp.policy_correctness)
        self.x.append(int(cp.transition))
        summary = self.runner.summary()
        conv = self.converged.update(self.last_pc, self.x[-1])
        trial_fields = {
            "discovery_transition": np.asarray(summary.discovery_transition),
            "discovery_time_step": np.asarray(summary.discovery_time_step),
            "convergence_transition": conv,
        }
        self.writer.append_checkpoint(cp, trial_fields)
        self.result = result_summary(self.last_pc, trial_fields["discovery_transition"], conv,
                                     int(self.runner.transitions_done), len(self.x))
        self._save_resume()
        self.manifest.heartbeat(result=self.result, progress=self._progress_fields())

    def _drain_logs(self) -> None:
        drain_events = getattr(self.runner, "drain_events", None)
        if drain_events is None and getattr(self.runner, "log_events", False):
            drain_events = getattr(self.runner, "events", None)  # TrialBatch's name
        if drain_events is not None:
            events = drain_events()
            if events is not None:
                self.writer.append_events(events)
        drain_fields = getattr(self.runner, "drain_field_log", None)
        if drain_fields is not None:
            log = drain_fields()
            if log is not None:
                from dftseq.record.fields import write_field_log

                write_field_log(self.writer, log)

    def _save_resume(self) -> None:
        """Save the resume point: the runner now, and data.h5 as just flushed."""
        save_resume(self.manifest.path.parent, self.runner.state_dict(), self.writer.lengths())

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
        try:
            self.writer.close()
        finally:
            self.manifest.finish(status, error=error, result=self.result,
                                 progress=self._progress_fields(final=True))
        return RunOutcome(self.manifest.path.parent, status, self.result, error)


class _Stop:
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
def _signals(stop: _Stop, enabled: bool) -> Iterator[None]:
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


# ----------------------------------------------------------------------------- helpers
def _names(spec: Any) -> dict[str, list[str]]:
    from dftseq.build import names

    return names(spec)


def _value_shape(spec: Any) -> tuple[int, int]:
    n = _names(spec)
    return len(n["states"]), len(n["targets"])


def _error(exc: BaseException) -> dict[str, Any]:
    return {"type": type(exc).__name__, "message": str(exc),
            "traceback": "".join(traceback.format_exception(exc))}


def _new_manifest(run_dir: Path, loaded: Any, argv: list[str] | None,
                  git: dict[str, Any] | None) -> dict[str, Any]:
    spec = loaded.spec
    now = M.utc_now()
    return {
        "schema": M.SCHEMA,
        "run_id": run_dir.name,
        "status": M.RUNNING,
        "task": spec.name,
        "learner": spec.learner.kind,
        "agent": spec.agent,
        "world": spec.world,
        "command": list(argv if argv is not None else sys.argv),
        "cwd": os.getcwd(),
        "spec": {"path": str(loaded.path), "abspath": str(Path(loaded.path).resolve()),
                 "sha256": loaded.sha256},
        "overrides": list(loaded.overrides),
        "seed": {"root": int(spec.run.seed),
                 "trials": "trial i uses SeedSequence(root, spawn_key=(i,)), "
                           "i in data.h5:/trials/index"},
        "n_trials": int(spec.run.trials),
        "transitions": int(spec.run.transitions),
        "checkpoint_every": int(spec.run.checkpoint_every),
        "started_utc": now,
        "heartbeat_utc": now,
        "stopped_utc": None,
        "duration_s": None,
        "host": provenance.host_info(),
        "versions": provenance.package_versions(),
        "git": git,
        "progress": {"transitions_done": 0, "checkpoints": 0},
        "result": None,
        "error": None,
        "resumes": [],
    }


def _h5_attrs(manifest: dict[str, Any], resolved: str, git: dict[str, Any] | None
              ) -> dict[str, Any]:
    return {
        "run_id": manifest["run_id"],
        "created_utc": manifest["started_utc"],
        "task": manifest["task"],
        "learner": manifest["learner"],
        "agent": manifest["agent"],
        "world": manifest["world"],
        "seed": manifest["seed"]["root"],
        "transitions": manifest["transitions"],
        "checkpoint_every": manifest["checkpoint_every"],
        "spec_resolved": resolved,
        "git_commit": (git or {}).get("commit") or "",
        "versions": json_attr(manifest["versions"]),
    }
