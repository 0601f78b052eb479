"""Run a task into a new run directory, and resume an interrupted one.

:func:`train` is what ``dftseq train`` and the sweep workers call: it builds the runner,
claims a fresh run directory, records the spec and manifest, then hands over to the
:class:`~dftseq.run.driver.Driver`. SIGINT/SIGTERM (or ``stop_event``) stop it within
about a second with status ``interrupted``, keeping everything up to the last
checkpoint; :func:`resume` continues such a run (or a killed one) from that checkpoint
to exactly the result an uninterrupted run gives.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np

from dftseq.errors import UserError
from dftseq.record import manifest as M
from dftseq.record import provenance
from dftseq.record import schema as S
from dftseq.record.resume import load_resume
from dftseq.record.rundir import create_run_dir
from dftseq.record.runlock import RunLock, still_running
from dftseq.record.writer import RunWriter
from dftseq.run.driver import Driver, error_record
from dftseq.run.events import ProgressFn, RunnerFactory, RunOutcome, StopEvent
from dftseq.run.metadata import h5_attrs, new_manifest


def _default_factory(spec: Any, trial_ids: np.ndarray) -> Any:
    from dftseq.build import make_runner

    return make_runner(spec, trial_ids)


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
    lock = RunLock.take(run_dir)  # held until the run ends (the driver releases it)
    (run_dir / "spec.yaml").write_text(loaded.text, encoding="utf-8")
    resolved = dump_resolved(spec)
    (run_dir / "spec.resolved.yaml").write_text(resolved, encoding="utf-8")
    (run_dir / "environment.txt").write_text(provenance.environment_text(), encoding="utf-8")
    git, diff = provenance.git_info()
    if diff:
        (run_dir / "git.diff").write_text(diff, encoding="utf-8")
    manifest = M.Manifest(run_dir / M.FILENAME, new_manifest(run_dir, loaded, argv, git))
    manifest.save()
    try:
        writer = RunWriter.create(
            run_dir / S.FILENAME,
            trial_ids=trial_ids,
            names=_names(spec),
            value_shape=_value_shape(spec) if spec.log.values else None,
            events=spec.log.events,
            attrs=h5_attrs(manifest.data, resolved, git),
        )
    except Exception as exc:
        manifest.finish(M.FAILED, error=error_record(exc))
        if lock is not None:
            lock.release()
        raise
    driver = Driver(runner, writer, manifest, spec, progress, lock)
    return driver.run(stop_event, handle_signals)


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
    if still_running(run_dir, status):
        pid = manifest.data.get("host", {}).get("pid")
        raise UserError(f"{run_dir}: the run is still running (pid {pid})",
                        hint="wait for it, or stop it first")
    lock = RunLock.take(run_dir)
    if lock is None:
        raise UserError(f"{run_dir}: the run is still running (its process holds "
                        f"{run_dir / 'run.lock'})", hint="wait for it, or stop it first")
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
    manifest.update(status=M.RUNNING, stopped_utc=None, duration_s=None, error=None,
                    host=provenance.host_info(), resumes=resumes, heartbeat_utc=M.utc_now())
    driver = Driver(runner, writer, manifest, spec, progress, lock)
    driver.load_curves()
    return driver.run(stop_event, handle_signals)


def _names(spec: Any) -> dict[str, list[str]]:
    from dftseq.build import names

    return names(spec)


def _value_shape(spec: Any) -> tuple[int, int]:
    n = _names(spec)
    return len(n["states"]), len(n["targets"])
