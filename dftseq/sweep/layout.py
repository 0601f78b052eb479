"""The sweep directory: ``sweep.yaml``, one run directory per cell, results, a lock.

::

    sweeps/<name>/
      sweep.yaml        base spec (verbatim), base overrides, grid, seeds, the cells
      results.json      one summary per cell, rewritten atomically as cells finish
      results.csv       the same as a table (one row per cell), for notebooks
      runs/<run>/       a normal run directory per cell (as `dftseq train` makes it),
                        plus sweep_cell.json: which cell it is and its summary
      stale/<run>/      unfinished or failed attempts, moved aside when a sweep resumes
      figures/          written by `dftseq plot SWEEP_DIR`
      sweep.lock        held while a sweep process drives the directory

A cell counts as done when a run directory holds a ``sweep_cell.json`` with the cell's
key (the sha256 of its resolved spec) and its manifest says ``completed``.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import shutil
import socket
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ruamel.yaml import YAML
from ruamel.yaml.error import YAMLError

from dftseq.errors import SpecError, UserError
from dftseq.record import lock
from dftseq.record import manifest as M
from dftseq.record.atomic import write_json_atomic, write_text_atomic
from dftseq.spec.limits import check_flow_depth, check_overridden, read_task_text

SCHEMA = "dftseq.sweep/1"
CELL_SCHEMA = "dftseq.sweep-cell/1"
SWEEP_FILE = "sweep.yaml"
RESULTS_FILE = "results.json"
CELL_FILE = "sweep_cell.json"
LOCK_FILE = "sweep.lock"
RUNS, STALE, FIGURES = "runs", "stale", "figures"


def config_hash(config: dict[str, Any]) -> str:
    """A short, stable hash of what defines a sweep (spec text, overrides, grid)."""
    keys = ("spec_text", "base_overrides", "grid")
    blob = json.dumps({k: config[k] for k in keys}, sort_keys=True).encode()
    return hashlib.sha256(blob).hexdigest()[:8]


def is_sweep_dir(path: Path) -> bool:
    return (Path(path) / SWEEP_FILE).is_file()


def _yaml() -> YAML:
    yaml = YAML(typ="rt")
    yaml.width = 100
    return yaml


def _literal(config: dict[str, Any]) -> dict[str, Any]:
    from ruamel.yaml.scalarstring import LiteralScalarString

    out = dict(config)
    out["spec_text"] = LiteralScalarString(config["spec_text"])
    return out


def write_config(sweep_dir: Path, config: dict[str, Any]) -> None:
    buf = io.StringIO()
    buf.write("# dftseq sweep: the base task (verbatim), its overrides, the grid and the seeds.\n")
    buf.write("# Do not edit: resume with `dftseq sweep --resume <this directory>`.\n")
    _yaml().dump(_literal(config), buf)
    write_text_atomic(sweep_dir / SWEEP_FILE, buf.getvalue())


def read_config(sweep_dir: Path) -> dict[str, Any]:
    """``sweep.yaml`` as plain data; :class:`UserError` if ``sweep_dir`` is not a sweep."""
    path = Path(sweep_dir) / SWEEP_FILE
    if not path.is_file():
        raise UserError(f"{sweep_dir}: not a dftseq sweep directory (no {SWEEP_FILE})",
                        hint="sweep directories are made by `dftseq sweep TASK.yaml --grid ...`")
    try:
        text = read_task_text(path)
        check_flow_depth(text, str(path))
        data = YAML(typ="safe", pure=True).load(text)
        check_overridden(data, str(path))  # the node limit, aliases expanded
    except SpecError as exc:
        raise UserError(f"{path}: {exc.message}") from None
    except (YAMLError, RecursionError) as exc:
        raise UserError(f"{path}: damaged sweep file ({str(exc).splitlines()[0]})") from None
    if not isinstance(data, dict) or data.get("schema") != SCHEMA:
        raise UserError(f"{path}: not a {SCHEMA} file")
    problem = _config_problem(data)
    if problem:
        raise UserError(f"{path}: damaged sweep file ({problem})")
    return data


_CONFIG_KEYS = {"schema", "created_utc", "task", "base_overrides", "grid", "seeds", "trials",
                "spec_text", "cells"}


def _config_problem(data: dict[str, Any]) -> str | None:
    """What is wrong with the fields of sweep.yaml that a resume relies on."""
    unknown = sorted(set(data) - _CONFIG_KEYS)
    if unknown:
        return f"unknown key {unknown[0]!r}"
    task = data.get("task")
    if not isinstance(task, dict) or not isinstance(task.get("path"), str):
        return "task.path: expected a string"
    if not isinstance(data.get("spec_text"), str):
        return "spec_text: expected the task's text"
    base = data.get("base_overrides")
    if not isinstance(base, list) or not all(isinstance(o, str) for o in base):
        return "base_overrides: expected a list of strings"
    if not isinstance(data.get("grid"), dict):
        return "grid: expected a mapping"
    cells = data.get("cells")
    if not isinstance(cells, list) or not cells:
        return "cells: expected a list of cells"
    for i, cell in enumerate(cells):
        ok = (isinstance(cell, dict) and isinstance(cell.get("index"), int)
              and isinstance(cell.get("label"), str) and isinstance(cell.get("key"), str)
              and isinstance(cell.get("overrides"), list)
              and all(isinstance(o, str) and "=" in o for o in cell["overrides"]))
        if not ok:
            return f"cells[{i}]: expected index, label, key and overrides KEY=VALUE"
    return None


@dataclass(frozen=True)
class Attempt:
    """A run directory inside ``runs/`` and what it says about its cell."""

    path: Path
    status: str
    cell: dict[str, Any] | None  # the sweep_cell.json marker, if written


def attempts(sweep_dir: Path) -> list[Attempt]:
    """Every run directory under ``runs/`` with its effective status and marker."""
    runs = Path(sweep_dir) / RUNS
    out = []
    for path in sorted(p for p in runs.iterdir() if p.is_dir()) if runs.is_dir() else []:
        try:
            status = M.effective_status(M.read_manifest(path))
        except UserError:
            status = "broken"
        marker = read_marker(path)
        out.append(Attempt(path, status, marker))
    return out


def read_marker(run_dir: Path) -> dict[str, Any] | None:
    try:
        data = json.loads((Path(run_dir) / CELL_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("schema") == CELL_SCHEMA else None


def write_marker(run_dir: Path, marker: dict[str, Any]) -> None:
    write_json_atomic(Path(run_dir) / CELL_FILE, {"schema": CELL_SCHEMA, **marker})


def done_cells(sweep_dir: Path, keys: set[str]) -> dict[str, Attempt]:
    """Completed attempts by cell key (the latest one wins if a cell ran twice)."""
    done: dict[str, Attempt] = {}
    for a in attempts(sweep_dir):
        if a.status == M.COMPLETED and a.cell is not None and a.cell.get("key") in keys:
            done[a.cell["key"]] = a
    return done


def still_running(a: Attempt) -> bool:
    """Whether a process still drives this attempt. Its ``run.lock`` decides when it has
    one: the kernel frees the lock exactly when the process is gone, whereas a killed
    process's pid looks alive for a moment (threads still exiting) and can be reused."""
    if a.status != M.RUNNING:
        return False
    if (a.path / lock.FILENAME).is_file():
        return lock.is_locked(a.path)
    return True  # no lock file (a run made before locks): trust pid and heartbeat


def set_aside(sweep_dir: Path, keep: set[Path]) -> list[Path]:
    """Move every run directory not in ``keep`` to ``stale/``; refuse live ones."""
    moved = []
    for a in attempts(sweep_dir):
        if a.path in keep:
            continue
        if still_running(a):
            raise UserError(f"{a.path}: a cell of this sweep is still running",
                            hint="wait for the other sweep process, or stop it first")
        target = Path(sweep_dir) / STALE / a.path.name
        target.parent.mkdir(exist_ok=True)
        shutil.move(str(a.path), str(target))
        moved.append(target)
    return moved


CSV_FILE = "results.csv"
CSV_METRICS = ("trials", "discovery_rate", "discovery_rate_ci", "discovery_transition_median",
               "convergence_rate", "convergence_rate_ci", "convergence_transition_median",
               "final_policy_correctness_mean", "final_policy_correctness_ci",
               "final_policy_perfect_rate")


def write_results(sweep_dir: Path, results: list[dict[str, Any]]) -> None:
    """``results.json`` (everything) and ``results.csv`` (one row per cell, for notebooks)."""
    cells = sorted(results, key=lambda r: r["index"])
    write_json_atomic(Path(sweep_dir) / RESULTS_FILE, {"schema": SCHEMA, "cells": cells})
    write_text_atomic(Path(sweep_dir) / CSV_FILE, results_csv(cells))


def results_csv(cells: list[dict[str, Any]]) -> str:
    """CSV text: index, label, the grid values, status, run_dir, then the summary."""
    keys = list(dict.fromkeys(k for c in cells for k in c.get("values", {})))
    columns = ["index", "label", *keys, "status", "run_dir"]
    for m in CSV_METRICS:
        columns += [f"{m}_lo", f"{m}_hi"] if m.endswith("_ci") else [m]
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for c in cells:
        s = c.get("summary") or {}
        row = [c["index"], c.get("label"), *[c.get("values", {}).get(k) for k in keys],
               c.get("status"), c.get("run_dir")]
        for m in CSV_METRICS:
            row += list(s.get(m) or [None, None]) if m.endswith("_ci") else [s.get(m)]
        writer.writerow(["" if v is None else v for v in row])
    return buf.getvalue()


def read_results(sweep_dir: Path) -> list[dict[str, Any]]:
    """The per-cell summaries of ``results.json`` (empty if none finished yet)."""
    path = Path(sweep_dir) / RESULTS_FILE
    if not path.is_file():
        return []
    return list(json.loads(path.read_text(encoding="utf-8")).get("cells", []))


class SweepLock:
    """``sweep.lock`` (host and pid), taken with an exclusive create; stale locks are taken over."""

    def __init__(self, sweep_dir: Path):
        self.path = Path(sweep_dir) / LOCK_FILE

    def __enter__(self) -> SweepLock:
        me = {"hostname": socket.gethostname(), "pid": os.getpid(), "utc": M.utc_now()}
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                if self._held_elsewhere():
                    raise UserError(f"{self.path.parent}: another sweep process is driving it "
                                    f"({self.path.read_text(encoding='utf-8').strip()})",
                                    hint="wait for it to finish, or stop it") from None
                self.path.unlink(missing_ok=True)
                continue
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(json.dumps(me) + "\n")
            return self
        raise UserError(f"{self.path}: cannot take the sweep lock")

    def _held_elsewhere(self) -> bool:
        try:
            owner = json.loads(self.path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return False
        if owner.get("hostname") != socket.gethostname():
            return True  # another host: cannot check, assume alive
        pid = owner.get("pid")
        if not isinstance(pid, int) or pid <= 0:
            return False
        try:
            os.kill(pid, 0)  # signal 0: only checks that the process exists
        except ProcessLookupError:
            return False
        except PermissionError:
            return True
        return True

    def __exit__(self, *exc: object) -> None:
        self.path.unlink(missing_ok=True)
