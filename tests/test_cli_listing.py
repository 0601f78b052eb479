"""`dftseq ls` / `show` for people and scripts, and errors in the words the user typed."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import TASKS
from rich.console import Console
from typer.testing import CliRunner

from dftseq.cli import tables
from dftseq.cli.main import app

LONG = "20261215-004256_pick_place_high_failure_sarsa_75ddab"


def cli(*args: str):
    return CliRunner().invoke(app, [str(a) for a in args], catch_exceptions=False)


NESTED = ("compare-20261215-010203_pick_place_high_failure-9f8e7d6c/runs/"
          "20261215-010203_pick_place_high_failure_tlearn_0a1b2c")  # a compare's run


def fake_data(run: Path, trials: int, transitions: int, pc: float, discovered: int) -> None:
    """A data.h5 with one checkpoint at ``transitions`` (what `ls` and `show` read)."""
    import h5py
    import numpy as np

    with h5py.File(run / "data.h5", "w") as f:
        f.attrs["dftseq_schema"] = "dftseq.h5/1"
        f.attrs["n_checkpoints"] = 1
        f["checkpoints/transition"] = np.array([transitions], dtype=np.int64)
        f["curves/policy_correctness"] = np.full((trials, 1), pc, dtype=np.float32)
        found = np.where(np.arange(trials) < discovered, 1000, -1).astype(np.int64)
        f["trials/discovery_transition"] = found


def fake_run(root: Path, name: str, status: str, started: str, task: str) -> Path:
    """A run directory with a manifest and the part of data.h5 that `ls` reads."""
    run = root / name
    run.mkdir(parents=True)
    manifest = {"schema": "dftseq.run/1", "run_id": name.rsplit("/", 1)[-1], "status": status,
                "started_utc": started, "task": task, "learner": "sarsa", "n_trials": 100,
                "transitions": 150000, "progress": {"transitions_done": 150000},
                "result": {"final_policy_correctness_mean": 0.824, "discovery_rate": 0.74}}
    (run / "manifest.json").write_text(json.dumps(manifest))
    fake_data(run, 100, 150000, 0.824, 74)
    return run


@pytest.fixture
def runs(tmp_path) -> Path:
    fake_run(tmp_path, LONG, "completed", "2026-12-15T00:42:56Z", "pick_place_high_failure")
    fake_run(tmp_path, "20261214-101010_pick_place_tlearn_abcdef", "failed",
             "2026-12-14T10:10:10Z", "pick_place")
    fake_run(tmp_path, "20261216-090000_four_behaviors_tlearn_123456", "interrupted",
             "2026-12-16T09:00:00Z", "four_behaviors")
    return tmp_path


def rows(root: Path) -> list[dict]:
    return json.loads(cli("ls", root, "--json").stdout)


@pytest.mark.parametrize("width", [60, 80, 100, 140, 200, 300])
def test_ls_fits_every_width_and_never_cuts_an_id(runs, width):
    """Issue 22: at any width >= 60 the table fits and every run keeps a whole id (the
    full name when it fits, else a short unique id), nested compare runs included."""
    fake_run(runs, NESTED, "completed", "2026-12-15T01:02:03Z", "pick_place_high_failure")
    listed = rows(runs)
    console = Console(width=width, record=True, color_system=None)
    console.print(tables.runs_table(listed, width))
    lines = console.export_text().splitlines()
    assert all(len(line) <= width for line in lines)
    body = lines[2:]
    assert len(body) == len(listed) == 4
    full = lines[0].startswith("run ")
    for r in listed:
        ident = r["run"] if full else r["id"]
        assert sum(line.split()[0] == ident for line in body) == 1, (ident, lines)
        assert r["path"].endswith(r["run"]) and r["run"].endswith(r["id"])
    assert len({r["id"] for r in listed}) == 4
    words = {w for line in body for w in line.split()}
    assert {"completed", "failed", "interrupted"} <= words  # statuses whole
    assert "task" in lines[0] and "final pc" in lines[0] and "0.824" in lines[2]
    if width >= 100:
        assert "learner" in lines[0] and "started (UTC)" in lines[0]
    if width >= 300:
        assert full and any(NESTED in line for line in body)


def test_short_ids_grow_until_unique():
    assert tables.short_ids(["a/run_abcdef", "b/run_abcdef", "run_123456"]) == [
        "a/run_abcdef", "b/run_abcdef", "run_123456"]
    assert tables.short_ids(["x_111111", "y_222222"]) == ["111111", "222222"]


def test_ls_wide_shows_the_full_names(runs):
    fake_run(runs, NESTED, "completed", "2026-12-15T01:02:03Z", "pick_place_high_failure")
    res = cli("ls", runs, "--wide")
    assert NESTED in res.stdout and LONG in res.stdout


def test_show_fits_a_narrow_terminal_without_cutting_the_id(runs):
    """`show` prints the run id on a line of its own (a terminal wraps it, never cuts)."""
    run = fake_run(runs, NESTED, "completed", "2026-12-15T01:02:03Z", "pick_place_high_failure")
    res = CliRunner().invoke(app, ["show", str(run)], env={"COLUMNS": "60"})
    assert res.exit_code == 0, res.output
    assert res.stdout.splitlines()[0] == f"run {NESTED.rsplit('/', 1)[-1]}"


def test_ls_shortens_the_task_before_leaving_columns_out():
    rs = [{"run": "r1", "status": "completed", "started_utc": "2026-12-15T00:42:56Z",
           "task": "a_very_long_task_name_" * 3, "learner": "tlearn", "trials": 10,
           "transitions_done": 5, "transitions": 5, "final_policy_correctness_mean": 1.0,
           "discovery_rate": 1.0}]
    console = Console(width=100, record=True, color_system=None)
    console.print(tables.runs_table(rs, 100))
    text = console.export_text()
    assert "…" in text and "started (UTC)" in text and "discovered" in text


def test_ls_piped_is_plain_full_and_unpadded(runs):
    res = cli("ls", runs)
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    assert all(line == line.rstrip() for line in lines)
    assert "started (UTC)" in lines[0] and "transitions" in lines[0]
    assert "pick_place_high_failure" in res.stdout and "\x1b[" not in res.stdout


@pytest.mark.parametrize(("order", "first"), [
    ("time", "20261214-101010_pick_place_tlearn_abcdef"),
    ("task", "20261216-090000_four_behaviors_tlearn_123456"),
    ("status", "20261216-090000_four_behaviors_tlearn_123456"),  # interrupted before failed
])
def test_ls_sort(runs, order, first):
    listed = json.loads(cli("ls", runs, "--json", "--sort", order).stdout)
    assert listed[0]["run"] == first and len(listed) == 3
    assert {"run", "path", "status", "started_utc", "task", "learner"} <= set(listed[0])


def test_ls_json_of_nothing_is_an_empty_list(tmp_path):
    assert json.loads(cli("ls", tmp_path, "--json").stdout) == []


def test_ls_wrong_sort_names_the_option(runs):
    res = cli("ls", runs, "--sort", "tiem")
    assert res.exit_code == 2
    assert "--sort tiem" in res.stderr and "did you mean 'time'?" in res.stderr


def test_show_json_carries_the_effective_status(runs):
    data = json.loads(cli("show", runs / LONG, "--json").stdout)
    assert data["run_id"] == LONG and data["effective_status"] == "completed"


# ----------------------------------------------------------- errors in the user's words
def test_unknown_learner_is_named_as_typed(tmp_path):
    res = cli("compare", "sarsa", "tlern", "--runs-dir", tmp_path)
    assert res.exit_code == 2
    assert "unknown learner 'tlern'" in res.stderr and "did you mean 'tlearn'?" in res.stderr
    assert "--set" not in res.stderr and "learner.kind" not in res.stderr
    assert not any(tmp_path.iterdir())  # nothing written


def test_sweep_trials_is_checked_like_train(tmp_path):
    res = cli("sweep", TASKS / "pick_place.yaml", "--grid", "learner.alpha=0.1,0.2",
              "--trials", "0", "--sweeps-dir", tmp_path)
    assert res.exit_code == 2
    assert "--trials" in res.stderr and "--set" not in res.stderr
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("option", ["-q", "--debug"])
def test_global_option_after_the_command_gets_a_hint(option):
    res = cli("train", option, TASKS / "pick_place.yaml")
    assert res.exit_code == 2
    assert f"No such option: {option}" in res.stderr
    assert f"`dftseq {option} train ...`" in res.stderr


def test_misspelt_command_gets_did_you_mean():
    res = cli("trian")
    assert res.exit_code == 2 and "Did you mean 'train'?" in res.stderr


def test_shorthand_errors_name_the_shorthand():
    from dftseq.cli.console import in_user_words
    from dftseq.errors import SpecError
    from dftseq.spec import load_task

    with pytest.raises(SpecError) as info, in_user_words({"run.trials=0": "--trials 0"}):
        load_task(TASKS / "pick_place.yaml", ["run.trials=0"])
    assert str(info.value).startswith("--trials 0: ") and "run.trials" not in str(info.value)
    with pytest.raises(SpecError) as info, in_user_words({"run.trials=0": "--trials 0"}):
        load_task(TASKS / "pick_place.yaml", ["learner.alpha=7"])  # typed as --set: kept
    assert str(info.value).startswith("--set learner.alpha=7: learner.alpha: ")


@pytest.mark.parametrize(("args", "words"), [
    (["--format", "png,tiff"], "--format png,tiff: unknown format 'tiff'"),
    (["--dpi", "3"], "--dpi 3: expected a resolution"),
])
def test_plot_output_options_are_checked(tmp_path, args, words):
    res = cli("plot", tmp_path, *args)
    assert res.exit_code == 2 and words in res.stderr


def _summary_text(result: dict) -> str:
    console = Console(width=200, record=True)
    console.print(tables.run_summary("r", "completed", result, 1.0))
    return console.export_text()


def test_run_summary_rates_carry_their_wilson_interval_and_medians_say_whom_they_cover():
    # 3 of 8 trials converged: Wilson 95 % of 3/8 is [13.7 %, 69.4 %] (by hand:
    # (p + z²/2n ± z·sqrt(p(1-p)/n + z²/4n²)) / (1 + z²/n), z = 1.96)
    result = {"trials": 8, "transitions_done": 9000, "final_policy_correctness_mean": 0.9,
              "final_policy_correctness_perfect_rate": 3 / 8, "discovery_rate": 1.0,
              "discovery_transition_median": 700.0, "discovery_transition_iqr": [600, 800],
              "convergence_rate": 3 / 8, "convergence_transition_median": 8000.0,
              "convergence_transition_iqr": [7500, 8500]}
    text = _summary_text(result)
    assert "38 % [14, 69] (3/8)" in text
    assert "8,000 [7,500, 8,500] (3 trials)" in text
    assert "100 % [68, 100] (8/8)" in text            # Wilson of 8/8: [67.6 %, 100 %]
    assert "700 [600, 800] │" in text or "700 [600, 800] " in text
    assert "(8 trials)" not in text                    # a median over all trials says nothing


def test_run_summary_with_no_trial_converged_prints_a_dash_not_a_median():
    result = {"trials": 4, "transitions_done": 100, "final_policy_correctness_mean": 0.2,
              "final_policy_correctness_perfect_rate": 0.0, "discovery_rate": 0.0,
              "discovery_transition_median": None, "discovery_transition_iqr": None,
              "convergence_rate": 0.0, "convergence_transition_median": None,
              "convergence_transition_iqr": None}
    text = _summary_text(result)
    assert "0 % [0, 49] (0/4)" in text                 # Wilson of 0/4: [0, 48.99 %]
    assert "trials)" not in text


def test_ls_json_row_and_line_are_exactly_the_runs_fields(tmp_path):
    """Every field of one listed run, and its printed line, known from the fake run."""
    name = "20261214-101010_pick_place_tlearn_abcdef"
    fake_run(tmp_path, name, "failed", "2026-12-14T10:10:10Z", "pick_place")
    [row] = rows(tmp_path)
    assert row == {"id": "abcdef", "run": name, "path": str(tmp_path / name),
                   "status": "failed", "problem": None, "started_utc": "2026-12-14T10:10:10Z",
                   "task": "pick_place", "learner": "sarsa", "trials": 100,
                   "transitions_done": 150000, "transitions": 150000,
                   "final_policy_correctness_mean": float(np.float32(0.824)),  # data.h5's
                   "discovery_rate": 0.74}
    lines = tables.runs_lines([row])
    assert re.split(r" {2,}", lines[0]) == ["run", "started (UTC)", "status", "task", "learner",
                                    "trials", "transitions", "final pc", "discovered"]
    assert lines[2].split() == [name, "2026-12-14", "10:10", "failed", "pick_place", "sarsa",
                                "100", "150,000/150,000", "0.824", "74", "%"]
    assert set(lines[1]) == {"─"} and len(lines[1]) == len(lines[2])


def test_ls_cells_of_a_run_with_missing_fields():
    row = {"run": "r_000001", "status": "dead", "started_utc": None, "task": None,
           "learner": None, "trials": None, "transitions_done": None, "transitions": None,
           "final_policy_correctness_mean": None, "discovery_rate": None}
    assert tables._listing_cells(row) == ["r_000001", "r_000001", "-", "dead?", "?", "?", "-",
                                          "-/-", "-", "-"]
    assert tables.started_text("2026-12-15T00:42:18Z") == "2026-12-15 00:42"
    assert tables.started_text("") == "-" and tables.started_text(None) == "-"


def test_ls_styles_the_status_cell_only(tmp_path):
    fake_run(tmp_path, "20261214-101010_pick_place_tlearn_abcdef", "failed",
             "2026-12-14T10:10:10Z", "pick_place")
    text = tables.runs_table(rows(tmp_path))
    plain = text.plain.splitlines()
    header, rule, line = plain
    assert text.spans[0].style == "bold" and text.spans[0].end == len(header)
    [status] = [s for s in text.spans[1:]]
    start = len(header) + len(rule) + 2 + line.index("failed")  # the cell, not its gap
    assert (status.start, status.end, status.style) == (start, start + len("failed"), "red")


def test_clip_keeps_what_fits_and_marks_the_cut():
    assert tables._clip("abcdef", 6) == "abcdef"
    assert tables._clip("abcdef", 4) == "abc…"
    assert tables._clip("abcdef", 1) == "…" and tables._clip("abcdef", 0) == "…"


def _listed(task: str = "pick_place", trials: int = 100, run: str = "20261214-101010_x_abcdef",
            status: str = "completed") -> dict:
    return {"run": run, "status": status, "started_utc": "2026-12-14T10:10:10Z",
            "task": task, "learner": "tlearn", "trials": trials, "transitions_done": 5,
            "transitions": 5, "final_policy_correctness_mean": 1.0, "discovery_rate": 1.0}


def test_numbers_are_right_aligned_and_text_left_aligned():
    lines = tables.runs_lines([_listed(trials=5, task="a"),
                               _listed(trials=100, task="long_task", run="r2_123456")])
    head, _, one, two = lines
    col = head.index("trials") + len("trials")          # right edge of the column
    assert one[col - 1] == "5" and two[col - 3:col] == "100"
    task = head.index("task")
    assert one[task] == "a" and two[task:task + 9] == "long_task"


def test_the_full_names_stay_while_the_table_fits_exactly():
    rows = [_listed()]
    full = tables.runs_lines(rows)
    width = max(len(line) for line in full)
    assert tables.runs_lines(rows, width) == full           # fits exactly: unchanged
    narrower = tables.runs_lines(rows, width - 1)           # the task is at its minimum:
    assert "transitions" not in narrower[0]                 # the first column to go
    assert narrower[2].split()[0] == rows[0]["run"]


def test_a_long_task_is_shortened_to_exactly_the_width():
    rows = [_listed(task="t" * 60)]
    full = tables.runs_lines(rows)
    width = max(len(line) for line in full)
    for cut in (5, 20):
        lines = tables.runs_lines(rows, width - cut)
        assert max(len(line) for line in lines) == width - cut
        assert "t" * (60 - cut - 1) + "…" in lines[2]      # the task lost just enough
        assert lines[0].startswith("run ")                 # full names, nothing dropped


def test_ls_json_names_what_is_wrong_with_a_damaged_run(tmp_path):
    run = fake_run(tmp_path, "20261214-101010_pick_place_tlearn_abcdef", "completed",
                   "2026-12-14T10:10:10Z", "pick_place")
    (run / "data.h5").write_bytes(b"not an hdf5 file")
    [row] = rows(tmp_path)
    assert row["status"] == "damaged" and row["problem"]          # the reason, not None
    assert "not a readable HDF5 file" in row["problem"]

