"""What a new run records about itself: the manifest's first version and data.h5's
root attributes (schema ``dftseq.run/1``, docs/hdf5.md)."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

from dftseq.record import manifest as M
from dftseq.record import provenance
from dftseq.record.writer import json_attr


def new_manifest(run_dir: Path, loaded: Any, argv: list[str] | None,
                 git: dict[str, Any] | None) -> dict[str, Any]:
    """The manifest of a run that starts now (status ``running``)."""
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


def h5_attrs(manifest: dict[str, Any], resolved: str, git: dict[str, Any] | None
             ) -> dict[str, Any]:
    """Root attributes of data.h5, so the file describes itself without the manifest."""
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
