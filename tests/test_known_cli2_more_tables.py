"""More known answers for dftseq.cli: ``show`` on a narrow terminal and the listing's edge
layouts (tests added for what the mutmut run of the cli package showed untested)."""

from __future__ import annotations

import io
import json

from rich.console import Console
from test_cli_listing import fake_run

from dftseq.cli import listing, tables
from dftseq.errors import UserError

A = "20261214-101010_pick_place_tlearn_abcdef"


def test_show_on_a_narrow_terminal_keeps_its_lines_whole_and_literal(tmp_path, monkeypatch):
    import dftseq.record.reader as reader

    run = fake_run(tmp_path, A, "completed", "2026-12-14T10:10:10Z", "pick_place")
    manifest = json.loads((run / "manifest.json").read_text())
    manifest["run_id"] = "a[bold]b[/bold]" + "c" * 60
    (run / "manifest.json").write_text(json.dumps(manifest))
    problem = "dataset [red]values[/red]: checksum mismatch " + "z" * 40

    def verify(run_dir):
        raise UserError(f"{run_dir / 'data.h5'}: {problem}")

    monkeypatch.setattr(reader, "verify_run", verify)
    buf = io.StringIO()
    monkeypatch.setattr(listing, "out", lambda wide=False: Console(
        file=buf, force_terminal=True, color_system=None, width=40, soft_wrap=False))
    listing.show_run(run, False)
    lines = buf.getvalue().splitlines()
    assert lines[0] == "run a[bold]b[/bold]" + "c" * 60
    assert f"damaged: {problem}" in lines




def test_rates_of_one_trial_and_of_a_hundred():
    # Wilson 95 % of n/n: [n / (n + z²), 1], z² = 3.8415: 1/1 -> 20.7 %, 100/100 -> 96.3 %
    assert tables._rate(1.0, 1) == "100 % [21, 100] (1/1)"
    assert tables._rate(0.0, 1) == "0 % [0, 79] (0/1)"
    assert tables._rate(1.0, 100) == "100 % [96, 100] (100/100)"


def test_run_summary_says_whom_the_discovery_median_covers():
    result = {"trials": 8, "transitions_done": 100, "final_policy_correctness_mean": 0.5,
              "final_policy_correctness_perfect_rate": 0.5, "discovery_rate": 0.5,
              "discovery_transition_median": 40.0, "discovery_transition_iqr": [30, 50],
              "convergence_rate": 0.25, "convergence_transition_median": 90.0,
              "convergence_transition_iqr": [80, 95]}
    rows = [list(r) for r in zip(*[list(c._cells) for c in
                                   tables.run_summary("r", "completed", result, None).columns],
                                 strict=True)]
    assert rows[5] == ["transitions to discovery (median [IQR])", "40 [30, 50] (4 trials)"]
    assert rows[7] == ["transitions to convergence (median [IQR])", "90 [80, 95] (2 trials)"]


def _row(run: str, task: str) -> dict:
    return {"id": None, "run": run, "status": "completed", "started_utc": None, "task": task,
            "learner": "t", "trials": 1, "transitions_done": 1, "transitions": 1,
            "final_policy_correctness_mean": 1.0, "discovery_rate": 1.0}


def test_runs_table_ending_in_a_left_justified_column_has_no_trailing_spaces():
    rows = [_row("r" * 30 + "_abcdef", "pick_place"), _row("s" * 30 + "_123456", "four")]
    lines = tables.runs_lines(rows, 60)
    assert lines[0] == "id" + " " * 38 + "status      task"       # ids of 37: no short id
    assert lines[3].endswith("completed   four")
    assert tables.runs_table(rows, 60).plain.split("\n") == lines


def test_sort_by_task_puts_runs_without_a_task_first():
    rows = [{"run": "b", "status": "completed", "started_utc": "2", "task": "A"},
            {"run": "a", "status": "completed", "started_utc": "1", "task": None},
            {"run": "c", "status": "completed", "started_utc": "0", "task": "0"}]
    assert [r["run"] for r in tables.sort_listing(rows, "task")] == ["a", "c", "b"]
