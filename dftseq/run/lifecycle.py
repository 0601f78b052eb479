"""Run a task into a new run directory, and resume an interrupted one.

:func:`train` is what ``dftseq train`` and the sweep workers call: it builds the runner,
prepares the run directory under a hidden staging name (spec, manifest, an empty
data.h5), renames it into place and hands over to the
:class:`~dftseq.run.driver.Driver`. SIGINT/SIGTERM (or ``stop_event``) stop it within
about a second with status ``interrupted``, keeping everything up to the last
checkpoint; :func:`resume` continues such a run (or a killed one) from that checkpoint
to exactly the result an uninterrupted run gives.

Everything is validated before anything is written: a resume checks the run's lock,
spec, trial ids, resume point and data.h5 against each other and only then cuts data.h5
back to the resume point. The process writing a run holds its ``run.lock``.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np

from dftseq.errors import StorageError, UserError, is_filesystem_error
from dftseq.record import manifest as M
from dftseq.record import provenance
from dftseq.record import schema as S
from dftseq.record.lock import RunLock
from dftseq.record.resume import ResumePoint, load_resume
from dftseq.record.rundir import discard_staging, publish_run_dir, stage_run_dir
from dftseq.record.space import ensure_space
from dftseq.record.writer import RunWriter
from dftseq.run.driver import Driver
from dftseq.run.events import ProgressFn, RunnerFactory, RunOutcome, StopEvent
from dftseq.run.limits import check_memory
from dftseq.run.metadata import h5_attrs, new_manifest
from dftseq.run.validate import check_resumable
from dftseq.run.warmup import CompileNotice, warm_up


def _default_factory(spec: Any, trial_ids: np.ndarray) -> Any:
    from dftseq.build import make_runner

    return make_runner(spec, trial_ids)


def _check_installed(spec: Any) -> None:
    """A youBot task without pybullet (the ``bullet`` extra): one error line, no run dir."""
    if spec.world == "bullet":
        from dftseq.bullet import require_pybullet

        require_pybullet()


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
    compile_notice: CompileNotice | None = None,
) -> RunOutcome:
    """Run ``loaded`` (a :class:`dftseq.spec.LoadedTask`) into a new run directory.

    On a cold numba cache the kernels are compiled here first, once, before any worker
    starts (:mod:`dftseq.run.warmup`; ``compile_notice`` hears of it).

    Bad input raises :class:`UserError` before anything is written (a full disk while
    the directory is prepared: :class:`StorageError`, and no directory is left). A run
    that starts always returns a :class:`RunOutcome`; a failure is recorded in the
    manifest.
    """
    spec = loaded.spec
    check_memory(spec)
    _check_installed(spec)
    warm_up(spec, compile_notice)
    trial_ids = np.arange(spec.run.trials, dtype=np.int64)
    runner = (runner_factory or _default_factory)(spec, trial_ids)
    staging, final = stage_run_dir(Path(runs_dir), name or spec.name, spec.learner.kind)
    lock = RunLock(staging)
    try:
        lock.acquire()
        # the same clear message as a run that fills the disk later (not HDF5's)
        ensure_space(staging / S.FILENAME, PREPARE_BYTES)
        manifest, writer = _prepare(staging, final, loaded, trial_ids, argv)
        publish_run_dir(staging, final)
    except BaseException as exc:
        lock.release()
        discard_staging(staging)
        if isinstance(exc, OSError) or is_filesystem_error(exc):
            raise StorageError.from_os_error(exc, final / S.FILENAME) from None
        raise
    manifest.path = final / M.FILENAME
    return Driver(runner, writer, manifest, spec, progress, lock).run(stop_event,
                                                                      handle_signals)


PREPARE_BYTES = 96 * 1024  # spec, provenance, manifest and the empty data.h5 (about 60 KB)


def _prepare(staging: Path, final: Path, loaded: Any, trial_ids: np.ndarray,
             argv: list[str] | None) -> tuple[M.Manifest, RunWriter]:
    """Write spec, provenance, manifest and the empty data.h5 into the staging directory."""
    from dftseq.spec import dump_resolved

    spec = loaded.spec
    (staging / "spec.yaml").write_text(loaded.text, encoding="utf-8")
    resolved = dump_resolved(spec)
    (staging / "spec.resolved.yaml").write_text(resolved, encoding="utf-8")
    (staging / "environment.txt").write_text(provenance.environment_text(), encoding="utf-8")
    git, diff = provenance.git_info()
    if diff:
        (staging / "git.diff").write_text(diff, encoding="utf-8")
    manifest = M.Manifest(staging / M.FILENAME, new_manifest(final, loaded, argv, git))
    manifest.save()
    writer = RunWriter.create(
        staging / S.FILENAME,
        trial_ids=trial_ids,
        names=_names(spec),
        value_shape=_value_shape(spec) if spec.log.values else None,
        events=spec.log.events,
        attrs=h5_attrs(manifest.data, resolved, git),
    )
    return manifest, writer


def resume(
    run_dir: str | Path,
    argv: list[str] | None = None,
    progress: ProgressFn | None = None,
    stop_event: StopEvent | None = None,
    *,
    handle_signals: bool = True,
    runner_factory: RunnerFactory | None = None,
    compile_notice: CompileNotice | None = None,
) -> RunOutcome:
    """Continue an interrupted (or killed, or failed) run from its last resume point
    (kernels compiled first on a cold cache, as in :func:`train`)."""
    run_dir = Path(run_dir)
    _check_status(M.load_manifest(run_dir), run_dir)
    lock = RunLock(run_dir).acquire()
    try:
        manifest = M.load_manifest(run_dir)  # again, now that no one else writes it
        _check_status(manifest, run_dir)
        point = load_resume(run_dir)
        spec, runner = _restore(run_dir, manifest, point, runner_factory or _default_factory,
                                compile_notice)
        writer = _reopen(run_dir, point)
    except BaseException:
        lock.release()
        raise
    resumes = [*manifest.data.get("resumes", []),
               {"utc": M.utc_now(), "command": list(argv if argv is not None else sys.argv),
                "from_transition": int(runner.transitions_done)}]
    driver = Driver(runner, writer, manifest, spec, progress, lock)
    driver.load_curves()
    try:
        manifest.update(status=M.RUNNING, stopped_utc=None, duration_s=None, error=None,
                        host=provenance.host_info(), resumes=resumes,
                        heartbeat_utc=M.utc_now())
    except OSError as exc:
        return driver.fail_at_start(exc)
    return driver.run(stop_event, handle_signals)


def _check_status(manifest: M.Manifest, run_dir: Path) -> None:
    status = M.effective_status(manifest.data)
    if status == M.COMPLETED:
        raise UserError(f"{run_dir}: the run is already completed; nothing to resume")
    if status == M.RUNNING:
        pid = (manifest.data.get("host") or {}).get("pid")
        raise UserError(f"{run_dir}: the run is still running (pid {pid})",
                        hint="wait for it, or stop it first")


def _restore(run_dir: Path, manifest: M.Manifest, point: ResumePoint,
             factory: RunnerFactory, compile_notice: CompileNotice | None = None
             ) -> tuple[Any, Any]:
    """The spec and a runner in the state of the resume point, all checked read-only."""
    from dftseq.spec import load_task

    loaded = load_task(run_dir / "spec.resolved.yaml")
    spec = loaded.spec
    check_memory(spec)
    _check_installed(spec)
    trial_ids, expected = check_resumable(run_dir, manifest.data, point, loaded.text)
    warm_up(spec, compile_notice)
    runner = factory(spec, trial_ids)
    try:
        runner.load_state_dict(point.runner_state)
    except (KeyError, ValueError, TypeError) as exc:
        started = manifest.data.get("git") or {}
        raise UserError(f"{run_dir / 'resume.npz'}: a runner state this dftseq cannot load "
                        f"({exc}); the run was started at commit "
                        f"{str(started.get('commit') or 'unknown')[:12]}",
                        hint="resume it with the dftseq that started it (an earlier version "
                        "saved a smaller state), or start the run again") from None
    done = int(runner.transitions_done)
    if done != expected:
        raise UserError(f"{run_dir / 'resume.npz'}: runner state at transition {done}, but "
                        f"its checkpoint is at {expected}")
    return spec, runner


def _reopen(run_dir: Path, point: ResumePoint) -> RunWriter:
    try:
        return RunWriter.reopen(run_dir / S.FILENAME, point.lengths)
    except OSError as exc:
        raise UserError(f"{run_dir / S.FILENAME}: cannot reopen for resuming "
                        f"({str(exc).splitlines()[0] if str(exc) else exc})") from None


def _names(spec: Any) -> dict[str, list[str]]:
    from dftseq.build import names

    return names(spec)


def _value_shape(spec: Any) -> tuple[int, int]:
    n = _names(spec)
    return len(n["states"]), len(n["targets"])
