"""Known answers for ``dftseq.cli.listing``: the errors, notes, JSON and lines of ``ls`` and
the card of ``show``, on hand-made run directories (test_cli_listing's fakes)."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest
from rich.console import Console
from test_cli_listing import fake_run

from dftseq.cli import listing, tables
from dftseq.errors import UserError

A = "20261214-101010_pick_place_tlearn_abcdef"
B = "20261215-090000_four_behaviors_sarsa_123456"


@pytest.fixture
def two(tmp_path) -> Path:
    fake_run(tmp_path, B, "failed", "2026-12-15T09:00:00Z", "four_behaviors")
    fake_run(tmp_path, A, "completed", "2026-12-14T10:10:10Z", "pick_place")
    return tmp_path


@pytest.mark.parametrize(("status", "sort", "message", "hint"), [
    ("faild", "time", "--status faild: unknown status", "did you mean 'failed'?"),
    ("zzz", "time", "--status zzz: unknown status",
     "one of completed, running, interrupted, failed, dead, damaged, unreadable, skipped"),
    (None, "tsk", "--sort tsk: unknown order", "did you mean 'task'?"),
    ("failed", "zzz", "--sort zzz: unknown order", "one of time, status, task")])
def test_ls_option_errors(two, status, sort, message, hint):
    with pytest.raises(UserError) as info:
        listing.list_runs(two, status, sort, False, False)
    assert (info.value.message, info.value.hint) == (message, hint)


def test_ls_accepts_every_known_status_and_order(two, capsys):
    for status in ("completed", "running", "interrupted", "failed", "dead", "damaged",
                   "unreadable", "skipped"):
        listing.list_runs(two, status, "status", False, True)
    for sort in ("time", "status", "task"):
        listing.list_runs(two, None, sort, False, True)
    outs = capsys.readouterr().out
    assert outs.count("[]") == 6


def test_ls_json_is_every_row_sorted(two, capsys):
    listing.list_runs(two, None, "time", False, True)
    rows = json.loads(capsys.readouterr().out)
    assert [(r["id"], r["run"], r["path"], r["status"], r["problem"]) for r in rows] == [
        ("abcdef", A, str(two / A), "completed", None),
        ("123456", B, str(two / B), "failed", None)]
    listing.list_runs(two, "failed", "time", False, True)
    out = capsys.readouterr().out
    assert [r["run"] for r in json.loads(out)] == [B]
    assert out.startswith('[\n  {\n    "id": "123456",\n')          # indent 2


def test_ls_of_nothing_says_so(tmp_path, two, capsys):
    (tmp_path / "none").mkdir()
    listing.list_runs(tmp_path / "none", None, "time", False, False)
    listing.list_runs(two, "running", "time", False, False)
    listing.list_runs(tmp_path / "none", None, "time", False, True)
    captured = capsys.readouterr()
    assert captured.err.splitlines() == [f"no runs under {tmp_path / 'none'}",
                                         f"no runs under {two} with status running"]
    assert captured.out == "[]\n"


def test_ls_piped_prints_the_plain_lines(two, capsys):
    listing.list_runs(two, None, "task", False, False)
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("run ") and lines[1] == "─" * len(lines[2])
    assert [line.split()[0] for line in lines[2:]] == [B, A]
    assert len(lines) == 4


def _terminal(monkeypatch, width: int) -> io.StringIO:
    buf = io.StringIO()
    seen = []

    def fake_out(wide: bool = False) -> Console:
        seen.append(wide)
        return Console(file=buf, force_terminal=True, color_system=None,
                       width=100_000 if wide else width)

    monkeypatch.setattr(listing, "out", fake_out)
    buf.seen = seen
    return buf


def test_ls_on_a_terminal_fits_its_width_unless_wide(two, monkeypatch):
    buf = _terminal(monkeypatch, 60)
    listing.list_runs(two, None, "time", False, False)
    rows = tables.with_short_ids([tables.listing_row(
        {"name": n, "path": two / n, "status": s, "manifest": json.loads(
            (two / n / "manifest.json").read_text())}) for n, s in ((A, "completed"),
                                                                      (B, "failed"))])
    assert buf.getvalue().splitlines() == tables.runs_lines(rows, 60)
    assert buf.getvalue().splitlines()[2].startswith("abcdef   ")
    buf = _terminal(monkeypatch, 60)
    listing.list_runs(two, None, "time", True, False)
    assert buf.seen == [True]
    assert buf.getvalue().splitlines()[2].startswith(A)           # full names


def test_show_prints_the_id_summary_and_details(two, capsys):
    manifest = json.loads((two / A / "manifest.json").read_text())
    manifest["duration_s"] = 12.3456
    (two / A / "manifest.json").write_text(json.dumps(manifest))
    listing.show_run(two / A, False)
    lines = [line.rstrip() for line in capsys.readouterr().out.splitlines()]
    assert lines[0] == f"run {A}"
    assert lines[2].split()[:4] == ["│", "status", "│", "completed"]
    assert "│ wall time" in lines[-12] and "12.346 s" in lines[-12]
    assert lines[-10:] == [
        " task               pick_place (None agent, None world)",
        " learner            sarsa", " command", " spec               None sha256",
        " overrides          -", " seed               None",
        " started / stopped  2026-12-14T10:10:10Z / -", " host               None",
        " git                -", " versions"]
    assert not any(line.startswith("damaged") for line in lines)


def test_show_of_a_damaged_run_names_the_damage_and_no_result(two, capsys):
    (two / A / "data.h5").write_bytes(b"not hdf5")
    listing.show_run(two / A, False)
    lines = [line.rstrip() for line in capsys.readouterr().out.splitlines()]
    assert lines[0] == f"run {A}"
    assert "damaged" in lines[2] and "trials" not in "\n".join(lines[:6])
    [damage] = [line for line in lines if line.startswith("damaged: ")]
    assert "not a readable HDF5 file" in damage
    listing.show_run(two / A, True)
    shown = json.loads(capsys.readouterr().out)
    assert shown["effective_status"] == "damaged" and damage == f"damaged: {shown['damage']}"
    assert shown["run_id"] == A


def test_show_json_is_the_manifest_plus_status_and_damage(two, capsys):
    listing.show_run(two / A, True)
    out = capsys.readouterr().out
    shown = json.loads(out)
    manifest = json.loads((two / A / "manifest.json").read_text())
    assert shown == {**manifest, "effective_status": "completed", "damage": None}
    assert out.startswith('{\n  "schema": ')


def test_show_checks_the_whole_file_of_a_run_that_is_not_running(two, monkeypatch, capsys):
    import dftseq.record.reader as reader

    checked = []

    def verify(run_dir):
        checked.append(run_dir)
        raise UserError(f"{run_dir / 'data.h5'}: dataset values: checksum mismatch")

    monkeypatch.setattr(reader, "verify_run", verify)
    assert listing._full_check(two / A) == "dataset values: checksum mismatch"
    listing.show_run(two / B, True)
    assert json.loads(capsys.readouterr().out)["damage"] == "dataset values: checksum mismatch"
    assert checked == [two / A, two / B]
    monkeypatch.setattr(reader, "verify_run", lambda run_dir: None)
    assert listing._full_check(two / A) is None


def test_show_of_a_running_run_skips_the_whole_file_check(two, monkeypatch, capsys):
    import os
    import socket

    import dftseq.record.reader as reader

    manifest = json.loads((two / A / "manifest.json").read_text())
    from dftseq.record.manifest import utc_now

    manifest.update(status="running", heartbeat_utc=utc_now(),
                    host={"hostname": socket.gethostname(), "pid": os.getpid()})
    (two / A / "manifest.json").write_text(json.dumps(manifest))
    monkeypatch.setattr(reader, "verify_run", lambda run_dir: (_ for _ in ()).throw(
        AssertionError("checked")))
    listing.show_run(two / A, True)
    assert json.loads(capsys.readouterr().out)["effective_status"] == "running"
