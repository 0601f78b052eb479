"""Run directories: exclusive creation, unique under concurrency, safe names; atomic writes."""

from __future__ import annotations

import json
import multiprocessing as mp
import os
from concurrent.futures import ThreadPoolExecutor
from datetime import datetime, timezone
from pathlib import Path

import pytest

from dftseq.errors import UserError
from dftseq.record import rundir
from dftseq.record.atomic import write_json_atomic

NOW = datetime(2026, 12, 13, 21, 40, 5, tzinfo=timezone.utc)


def _create_many(args: tuple[str, int]) -> list[str]:
    root, n = args
    return [rundir.create_run_dir(Path(root), "pick_place", "tlearn", NOW).name for _ in range(n)]


def test_name_layout(tmp_path):
    path = rundir.create_run_dir(tmp_path / "runs", "pick_place", "sarsa", NOW)
    stamp, rest = path.name.split("_", 1)
    assert stamp == "20261213-214005"
    assert rest.startswith("pick_place_sarsa_")
    assert len(rest.rsplit("_", 1)[1]) == 6
    assert path.is_dir() and not any(path.iterdir())


def test_unsafe_characters_are_replaced(tmp_path):
    path = rundir.create_run_dir(tmp_path, "a/b c", "../x", NOW)
    assert path.parent == tmp_path
    assert "/" not in path.name and " " not in path.name


def test_concurrent_threads_never_collide(tmp_path):
    with ThreadPoolExecutor(8) as pool:
        names = [n for batch in pool.map(_create_many, [(str(tmp_path), 25)] * 8) for n in batch]
    assert len(names) == len(set(names)) == 200
    assert len(os.listdir(tmp_path)) == 200


def test_concurrent_processes_never_collide(tmp_path):
    with mp.get_context("spawn").Pool(2) as pool:
        batches = pool.map(_create_many, [(str(tmp_path), 40)] * 4)
    names = [n for b in batches for n in b]
    assert len(set(names)) == 160 == len(os.listdir(tmp_path))


def test_collision_draws_a_new_suffix(tmp_path, monkeypatch):
    tokens = iter(["aaaaaa", "aaaaaa", "bbbbbb"])
    monkeypatch.setattr(rundir.secrets, "token_hex", lambda n: next(tokens))
    first = rundir.create_run_dir(tmp_path, "t", "l", NOW)
    second = rundir.create_run_dir(tmp_path, "t", "l", NOW)
    assert first.name.endswith("_aaaaaa") and second.name.endswith("_bbbbbb")


def test_runs_dir_that_is_a_file_is_a_user_error(tmp_path):
    (tmp_path / "runs").write_text("x")
    with pytest.raises(UserError, match="not a directory"):
        rundir.create_run_dir(tmp_path / "runs", "t", "l", NOW)


def test_atomic_json_replaces_and_leaves_no_temp(tmp_path):
    path = tmp_path / "m.json"
    write_json_atomic(path, {"a": 1})
    write_json_atomic(path, {"a": 2})
    assert json.loads(path.read_text()) == {"a": 2}
    assert os.listdir(tmp_path) == ["m.json"]


def test_atomic_json_failure_keeps_the_old_file(tmp_path):
    path = tmp_path / "m.json"
    write_json_atomic(path, {"a": 1})
    with pytest.raises(ValueError):
        write_json_atomic(path, {"a": float("nan")})
    assert json.loads(path.read_text()) == {"a": 1}
    assert os.listdir(tmp_path) == ["m.json"]


def test_stale_staging_left_by_a_crash_is_removed_by_the_next_run(tmp_path):
    import os
    import time

    from dftseq.record.lock import RunLock
    from dftseq.record.rundir import STALE_STAGING_S, remove_stale_staging, stage_run_dir

    old = time.time() - STALE_STAGING_S - 60
    crashed = tmp_path / ".20260101-000000_x_tlearn_aaaaaa.staging"
    crashed.mkdir()
    (crashed / "manifest.json").write_text("{}")
    os.utime(crashed, (old, old))
    fresh = tmp_path / ".20260101-000001_x_tlearn_bbbbbb.staging"  # being prepared now
    fresh.mkdir()
    held = tmp_path / ".20260101-000002_x_tlearn_cccccc.staging"  # old but its run is alive
    held.mkdir()
    with RunLock(held):
        os.utime(held, (old, old))
        staging, _ = stage_run_dir(tmp_path, "y", "tlearn")
        assert not crashed.exists() and fresh.is_dir() and held.is_dir() and staging.is_dir()
    assert remove_stale_staging(tmp_path, max_age_s=0.0) != []  # now unlocked: removed
    assert not held.exists()
