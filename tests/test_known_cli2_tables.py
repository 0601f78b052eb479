"""Known answers for ``dftseq.cli.tables``: every cell and line a user reads in ``train``'s
summary, ``compare``'s tables, ``ls`` and ``show``, written out by hand (rich output at a
fixed width, no colour), and the layout arithmetic of ``ls`` on widths counted by hand."""

from __future__ import annotations

import io
import math
from types import SimpleNamespace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from rich.console import Console
from rich.table import Table

from dftseq.analysis.compare import Comparison, PairStats, RunStats
from dftseq.cli import tables


def render(table, width: int = 120) -> list[str]:
    """What a terminal of ``width`` columns shows, without colour, trailing spaces cut."""
    f = io.StringIO()
    Console(file=f, width=width, color_system=None, highlight=False).print(table)
    return [line.rstrip() for line in f.getvalue().splitlines()]


def cells(table: Table) -> list[list[str]]:
    """The table's rows as the markup strings given to rich."""
    columns = [list(c._cells) for c in table.columns]
    return [list(row) for row in zip(*columns, strict=True)]


# ------------------------------------------------------------------ number formats

def test_number_formats():
    assert tables._num(None) == "-" and tables._num(None, ".3f") == "-"
    assert tables._num(1234567.4) == "1,234,567"
    assert tables._num(0.8245, ".3f") == "0.825" and tables._num(2.0, ".1f") == "2.0"
    assert tables._pct(None) == "-" and tables._pct(0.25) == "25 %"
    assert tables._pct(0.0) == "0 %" and tables._pct(1.0) == "100 %"
    assert tables._iqr(None) == "" and tables._iqr([]) == ""
    assert tables._iqr([1000.0, 2500.4]) == " [1,000, 2,500]"


def test_rates_carry_their_count_and_wilson_interval():
    assert tables._rate(None, 10) == "-"
    assert tables._rate(0.5, 0) == "50 %" and tables._rate(0.5, -3) == "50 %"
    # Wilson 95 % of 1/4 by hand: (p + z²/2n ± z·sqrt(p(1-p)/n + z²/4n²)) / (1 + z²/n)
    z, n, p = 1.959963984540054, 4, 0.25
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    lo, hi = round(100 * (centre - half)), round(100 * (centre + half))
    assert (lo, hi) == (5, 70)
    assert tables._rate(0.25, 4) == f"25 % [{lo}, {hi}] (1/4)"
    assert tables._rate(0.29, 100).endswith("(29/100)")   # 0.29 * 100 = 28.999...: rounded


def test_medians_say_how_many_trials_they_cover():
    assert tables._over(None, 5) == "" and tables._over(0.5, 0) == ""
    assert tables._over(0.5, -2) == ""
    assert tables._over(0.0, 4) == "" and tables._over(1.0, 4) == ""
    assert tables._over(0.5, 4) == " (2 trials)" and tables._over(0.25, 4) == " (1 trials)"
    assert tables._count(0.29, 100) == 29 and tables._count(0.7, 10) == 7
    assert tables._count(0.375, 8) == 3


def test_status_markup():
    assert tables.status_text("completed") == "[green]completed[/]"
    assert tables.status_text("dead") == "[red]dead?[/]"
    assert tables.status_text("skipped") == "[dim]skipped[/]"
    assert tables.status_text("something") == "[white]something[/]"
    assert tables.STATUS_STYLE == {"completed": "green", "running": "yellow",
                                   "interrupted": "magenta", "failed": "red", "dead": "red",
                                   "damaged": "red", "unreadable": "red", "skipped": "dim"}


# ------------------------------------------------------------------ the run summary

RESULT = {"trials": 8, "transitions_done": 9000, "final_policy_correctness_mean": 0.9,
          "final_policy_correctness_perfect_rate": 3 / 8, "discovery_rate": 1.0,
          "discovery_transition_median": 700.0, "discovery_transition_iqr": [600, 800],
          "convergence_rate": 3 / 8, "convergence_transition_median": 8000.0,
          "convergence_transition_iqr": [7500, 8500]}


def test_run_summary_exactly():
    table = tables.run_summary("r1", "dead", RESULT, 1234.56)
    assert table.title == "run r1" and table.show_header is False
    assert table.title_justify == "left"
    assert [c.style for c in table.columns] == ["bold", ""]
    assert [c.header for c in table.columns] == ["", ""]
    assert cells(table) == [
        ["status", "[red]dead?[/]"],
        ["trials × transitions", "8 × 9,000"],
        ["final policy correctness (mean)", "0.900"],
        ["trials with a fully correct policy (Wilson 95 %)", "38 % [14, 69] (3/8)"],
        ["discovery rate (Wilson 95 %)", "100 % [68, 100] (8/8)"],
        ["transitions to discovery (median [IQR])", "700 [600, 800]"],
        ["convergence rate (Wilson 95 %)", "38 % [14, 69] (3/8)"],
        ["transitions to convergence (median [IQR])", "8,000 [7,500, 8,500] (3 trials)"],
        ["wall time", "1,234.6 s"]]
    assert render(table, 100) == [
        "run r1",
        "┌──────────────────────────────────────────────────┬─────────────────────────────────┐",
        "│ status                                           │ dead?                           │",
        "│ trials × transitions                             │ 8 × 9,000                       │",
        "│ final policy correctness (mean)                  │ 0.900                           │",
        "│ trials with a fully correct policy (Wilson 95 %) │ 38 % [14, 69] (3/8)             │",
        "│ discovery rate (Wilson 95 %)                     │ 100 % [68, 100] (8/8)           │",
        "│ transitions to discovery (median [IQR])          │ 700 [600, 800]                  │",
        "│ convergence rate (Wilson 95 %)                   │ 38 % [14, 69] (3/8)             │",
        "│ transitions to convergence (median [IQR])        │ 8,000 [7,500, 8,500] (3 trials) │",
        "│ wall time                                        │ 1,234.6 s                       │",
        "└──────────────────────────────────────────────────┴─────────────────────────────────┘"]


def test_run_summary_of_an_old_result_without_the_optional_fields():
    old = {k: v for k, v in RESULT.items()
           if k not in ("final_policy_correctness_perfect_rate", "discovery_transition_iqr",
                        "convergence_transition_iqr")}
    rows = cells(tables.run_summary(None, "completed", old, None))
    assert rows[3] == ["trials with a fully correct policy (Wilson 95 %)", "-"]
    assert rows[5] == ["transitions to discovery (median [IQR])", "700"]
    assert rows[7] == ["transitions to convergence (median [IQR])", "8,000 (3 trials)"]
    assert len(rows) == 8   # no wall time


def test_run_summary_without_a_result_and_with_the_wall_time_to_the_ms():
    table = tables.run_summary(None, "completed", None, 1.23456, digits=3)
    assert table.title is None
    assert cells(table) == [["status", "[green]completed[/]"], ["wall time", "1.235 s"]]
    assert render(table) == ["┌───────────┬───────────┐", "│ status    │ completed │",
                             "│ wall time │ 1.235 s   │", "└───────────┴───────────┘"]
    assert cells(tables.run_summary("x", "failed", {}, None)) == [["status", "[red]failed[/]"]]
    assert cells(tables.run_summary("x", "failed", None, 2.0))[1] == ["wall time", "2.0 s"]


# ------------------------------------------------------------------ compare's tables

def _comparison(pairs: bool = True) -> Comparison:
    runs = [SimpleNamespace(learner="tlearn", task="pick_place"),
            SimpleNamespace(learner="sarsa", task="pick_place")]
    rows = [RunStats("tlearn", "a", 20, 3000, 0.95, 1234.0, 1000.0, 2500.4, 0.5, 0.8125,
                     0.75, 0.875),
            RunStats("sarsa", "b", 20, 3000, 0.1, None, None, None, 0.0, 0.25, 0.125, 0.375)]
    between = [PairStats("tlearn", "sarsa", "discovery", 0.8734, 312.5, 0.00123),
               PairStats("tlearn", "sarsa", "final pc", 0.5, float("nan"), float("nan"))]
    return Comparison(runs, rows, between if pairs else [])


def test_comparison_tables_exactly():
    learners, pairs = tables.comparison_tables(_comparison())
    assert (learners.title, pairs.title) == ("per learner", "between learners")
    assert learners.title_justify == "left" and pairs.title_justify == "left"
    assert [(c.header, c.justify) for c in learners.columns] == [
        ("learner", "left"), ("trials", "right"), ("discovery rate", "right"),
        ("transitions to discovery\nmedian [IQR]", "right"), ("convergence rate", "right"),
        ("final policy correctness\nmean [95 % CI]", "right")]
    assert [(c.header, c.justify) for c in pairs.columns] == [
        ("A vs B", "left"), ("metric", "left"), ("P(A better than B)", "right"),
        ("Mann-Whitney U", "right"), ("p", "right")]
    assert cells(learners) == [
        ["T(λ)", "20", "95 %", "1,234 [1,000, 2,500]", "50 %", "0.812 [0.750, 0.875]"],
        ["SARSA(λ)", "20", "10 %", "-", "0 %", "0.250 [0.125, 0.375]"]]
    assert cells(pairs) == [["T(λ) vs SARSA(λ)", "discovery", "0.87", "312.5", "0.0012"],
                            ["T(λ) vs SARSA(λ)", "final pc", "0.50", "-", "-"]]
    assert render(pairs) == [
        "between learners",
        "┏━━━━━━━━━━━━━━━━━━┳━━━━━━━━━━━┳━━━━━━━━━━━━━━━━━━━━┳━━━━━━━━━━━━━━━━┳━━━━━━━━┓",
        "┃ A vs B           ┃ metric    ┃ P(A better than B) ┃ Mann-Whitney U ┃      p ┃",
        "┡━━━━━━━━━━━━━━━━━━╇━━━━━━━━━━━╇━━━━━━━━━━━━━━━━━━━━╇━━━━━━━━━━━━━━━━╇━━━━━━━━┩",
        "│ T(λ) vs SARSA(λ) │ discovery │               0.87 │          312.5 │ 0.0012 │",
        "│ T(λ) vs SARSA(λ) │ final pc  │               0.50 │              - │      - │",
        "└──────────────────┴───────────┴────────────────────┴────────────────┴────────┘"]


def test_one_learner_table_without_pairs():
    [learners] = tables.comparison_tables(_comparison(pairs=False))
    assert learners.title == "per learner"


# ------------------------------------------------------------------ ls rows

MANIFEST = {"started_utc": "2026-12-14T10:10:10Z", "task": "pick_place", "learner": "sarsa",
            "n_trials": 100, "transitions": 150000, "progress": {"transitions_done": 1000},
            "result": {"final_policy_correctness_mean": 0.5, "discovery_rate": 0.74}}


def test_listing_row_exactly():
    row = tables.listing_row({"name": "n_abcdef", "id": "cdef", "path": "/r/n_abcdef",
                              "status": "failed", "problem": "why", "manifest": MANIFEST})
    assert row == {"id": "cdef", "run": "n_abcdef", "path": "/r/n_abcdef", "status": "failed",
                   "problem": "why", "started_utc": "2026-12-14T10:10:10Z",
                   "task": "pick_place", "learner": "sarsa", "trials": 100,
                   "transitions_done": 1000, "transitions": 150000,
                   "final_policy_correctness_mean": 0.5, "discovery_rate": 0.74}
    bare = tables.listing_row({"name": "n_1", "status": "dead",
                               "manifest": {"result": None, "progress": None}})
    assert bare == {"id": "n_1", "run": "n_1", "path": "n_1", "status": "dead",
                    "problem": None, "started_utc": None, "task": None, "learner": None,
                    "trials": None, "transitions_done": None, "transitions": None,
                    "final_policy_correctness_mean": None, "discovery_rate": None}


def test_short_ids_and_rows_with_them():
    assert tables.short_ids([]) == []
    assert tables.short_ids(["x_abcdef", "y_123456"]) == ["abcdef", "123456"]
    assert tables.short_ids(["a_1abcdef", "b_2abcdef"]) == ["1abcdef", "2abcdef"]
    assert tables.short_ids(["ab", "cd"]) == ["ab", "cd"]
    assert tables.short_ids(["abcdef", "xabcdef"]) == ["abcdef", "xabcdef"]
    assert tables.short_ids(["a_abcdef", "a_abcdef"]) == ["abcdef", "abcdef"]
    rows = [{"run": "p_1abcdef", "x": 1}, {"run": "q_2abcdef", "x": 2}]
    assert tables.with_short_ids(rows) == [{"run": "p_1abcdef", "x": 1, "id": "1abcdef"},
                                           {"run": "q_2abcdef", "x": 2, "id": "2abcdef"}]
    assert tables.with_short_ids([]) == []


@settings(max_examples=25, deadline=None, derandomize=True, database=None)
@given(st.lists(st.text("ab_", min_size=1, max_size=9), min_size=1, max_size=6))
def test_short_ids_are_the_shortest_unique_endings(names):
    ids = tables.short_ids(names)
    k = max(len(i) for i in ids)
    assert all(n.endswith(i) for n, i in zip(names, ids, strict=True))
    assert len(set(ids)) == len(set(names))                   # told apart
    assert all(len(i) == min(k, len(n)) for n, i in zip(names, ids, strict=True))
    if k > tables.SHORT_ID:                                   # and no shorter length does
        assert len({n[-(k - 1):] for n in names}) < len(set(names))


# ------------------------------------------------------------------ ls layout

W = {"run": 10, "started (UTC)": 13, "status": 6, "task": 20, "learner": 7, "trials": 6,
     "transitions": 11, "final pc": 8, "discovered": 10}
ALL = list(W)


def test_table_width_counts_columns_and_separators():
    # 10+13+6+20+7+6+11+8+10 = 91 characters of cells, 8 gaps of 3
    assert tables._total(W, ALL, 20) == 115
    assert tables._total(W, ALL, 12) == 107
    assert tables._total(W, ["run"], 99) == 10
    assert tables._total(W, ["run", "task"], 5) == 18


def test_fit_shortens_the_task_then_drops_columns():
    assert tables._fit(W, 115) == (ALL, 20)                    # fits exactly
    assert tables._fit(W, 500) == (ALL, 20)
    assert tables._fit(W, 110) == (ALL, 15)                    # the task gives 5
    no_transitions = [c for c in ALL if c != "transitions"]
    assert tables._fit(W, 104) == (no_transitions, 20)         # 105 at the shortest task
    assert tables._fit(W, 100) == (no_transitions, 19)
    assert tables._fit(W, 45) == (["run", "status", "task", "final pc"], 12)
    assert tables._fit(W, 35) == (["run", "status", "task"], 13)
    assert tables._fit(W, 5) == (["run", "status", "task"], 10)   # nothing fits: the least
    assert W["task"] == 20                                     # the widths are not changed


def test_layout_keeps_the_full_names_only_beside_status_task_and_final_pc():
    widths = {"id": 6, **W}
    assert tables._layout(widths, None) == (ALL, 20)
    assert tables._layout(widths, 115) == (ALL, 20)
    assert tables._layout(widths, 45) == (["run", "status", "task", "final pc"], 12)
    assert tables._layout(widths, 35) == (["id", "status", "task"], 17)
    assert tables._layout({**widths, "task": 40}, None) == (ALL, 40)
    assert widths == {"id": 6, **W}


def test_clip():
    assert tables._clip("abc", 3) == "abc" and tables._clip("abcd", 3) == "ab…"
    assert tables._clip("", 0) == ""


def _row(run: str, status: str, task: str | None = "pick_place", **kw) -> dict:
    return {"id": None, "run": run, "status": status, "started_utc": "2026-12-14T10:10:10Z",
            "task": task, "learner": "tlearn", "trials": 100, "transitions_done": 5,
            "transitions": 1500, "final_policy_correctness_mean": 0.8245,
            "discovery_rate": 0.5, **kw}


ROWS = [_row("20261214-101010_x_abcdef", "completed"),
        _row("20261215-090000_y_123456", "dead", task="four", trials=7,
             final_policy_correctness_mean=None, discovery_rate=None)]

FULL = [
    "run                        started (UTC)      status      task         learner   trials"
    "   transitions   final pc   discovered",
    "─" * 125,
    "20261214-101010_x_abcdef   2026-12-14 10:10   completed   pick_place   tlearn       100"
    "       5/1,500      0.825         50 %",
    "20261215-090000_y_123456   2026-12-14 10:10   dead?       four         tlearn         7"
    "       5/1,500          -            -"]


def test_runs_lines_exactly():
    assert tables.runs_lines(ROWS) == FULL
    assert tables.runs_lines(ROWS, 125) == FULL
    ids = tables.with_short_ids(ROWS)
    assert [r["id"] for r in ids] == ["abcdef", "123456"]
    narrow = tables.runs_lines(ids, 55)   # the full names would fit only without final pc
    assert narrow == [
        "id       status      task         learner   final pc",
        "─" * 52,
        "abcdef   completed   pick_place   tlearn       0.825",
        "123456   dead?       four         tlearn           -"]
    assert tables.runs_lines(ROWS, 55) == [   # a row without an id: its name stands in
        "id                         status      task",
        "─" * 49,
        "20261214-101010_x_abcdef   completed   pick_place",
        "20261215-090000_y_123456   dead?       four"]


def test_runs_table_is_the_lines_with_a_bold_header_and_styled_statuses():
    text = tables.runs_table(ROWS)
    assert text.plain.split("\n") == FULL
    assert text.no_wrap is True and text.end == "\n"
    header = len(FULL[0])
    start = [sum(len(line) + 1 for line in FULL[:i]) for i in range(4)]
    col = FULL[0].index("status")
    assert [(s.start, s.end, s.style) for s in text.spans] == [
        (0, header, "bold"),
        (start[2] + col, start[2] + col + len("completed"), "green"),   # the padded cell
        (start[3] + col, start[3] + col + len("completed"), "red")]
    narrow = tables.runs_table(ROWS, 60)
    assert narrow.plain.split("\n") == tables.runs_lines(ROWS, 60)
    assert str(narrow).split("\n") == tables.runs_lines(ROWS, 60)


def test_runs_table_leaves_an_unknown_status_unstyled():
    text = tables.runs_table([_row("r_abcdef", "odd")])
    assert [s.style for s in text.spans] == ["bold"]
    lines = text.plain.split("\n")
    assert lines[2].endswith("50 %") and lines[0].endswith("discovered")


def test_runs_lines_right_justify_numbers_and_left_justify_text():
    lines = tables.runs_lines([_row("r_abcdef", "completed", task="t", trials=5),
                               _row("r_123456", "completed", task="tttt", trials=12345)])
    assert lines[0] == ("run        started (UTC)      status      task   learner   trials"
                        "   transitions   final pc   discovered")
    assert lines[2] == ("r_abcdef   2026-12-14 10:10   completed   t      tlearn         5"
                        "       5/1,500      0.825         50 %")
    assert lines[3] == ("r_123456   2026-12-14 10:10   completed   tttt   tlearn    12,345"
                        "       5/1,500      0.825         50 %")


# ------------------------------------------------------------------ ls order

def _s(run: str, status: str, started: str | None, task: str | None = None) -> dict:
    return {"run": run, "status": status, "started_utc": started, "task": task}


def test_sort_listing_by_time_status_and_task():
    a = _s("a", "completed", "2026-12-02", "t2")
    b = _s("b", "running", "2026-12-03", "t1")
    c = _s("c", "weird", "2026-12-01", None)
    d = _s("d", "dead", None, "t1")
    e = _s("e", "completed", "2026-12-02", "t2")
    rows = [e, a, b, c, d]
    assert [r["run"] for r in tables.sort_listing(rows, "time")] == ["d", "c", "a", "e", "b"]
    assert [r["run"] for r in tables.sort_listing(rows, "status")] == ["b", "d", "e", "a", "c"]
    assert [r["run"] for r in tables.sort_listing(rows, "task")] == ["c", "d", "b", "a", "e"]
    assert [r["run"] for r in rows] == ["e", "a", "b", "c", "d"]   # not sorted in place
    order = [_s(s, s, "x") for s in reversed(tables.STATUS_ORDER)]
    assert [r["run"] for r in tables.sort_listing(order, "status")] == list(tables.STATUS_ORDER)
    assert tables.SORT_KEYS == ("time", "status", "task")


# ------------------------------------------------------------------ show's details

FULL_MANIFEST = {
    "task": "pick_place", "agent": "transition", "world": "abstract", "learner": "tlearn",
    "command": ["dftseq", "train", "pick_place"], "spec": {"path": "/t/p.yaml",
                                                          "sha256": "0123456789abcdef"},
    "overrides": ["run.trials=6", "run.seed=2"], "seed": {"root": 7},
    "started_utc": "2026-12-14T10:10:10Z", "stopped_utc": "2026-12-14T10:11:00Z",
    "host": {"hostname": "box"}, "git": {"commit": "fedcba9876543210", "dirty": True},
    "versions": {"python": "3.11", "numba": None, "numpy": "2.0"},
    "error": {"type": "ValueError", "message": "bad"}}


def test_run_details_exactly():
    table = tables.run_details(FULL_MANIFEST)
    assert table.show_header is False and table.box is None
    assert [c.style for c in table.columns] == ["bold", ""]
    assert [c.overflow for c in table.columns] == ["ellipsis", "fold"]
    assert cells(table) == [
        ["task", "pick_place (transition agent, abstract world)"],
        ["learner", "tlearn"],
        ["command", "dftseq train pick_place"],
        ["spec", "/t/p.yaml sha256 0123456789ab"],
        ["overrides", "run.trials=6 run.seed=2"],
        ["seed", "7"],
        ["started / stopped", "2026-12-14T10:10:10Z / 2026-12-14T10:11:00Z"],
        ["host", "box"],
        ["git", "fedcba987654 (dirty)"],
        ["versions", "python 3.11, numpy 2.0"],
        ["error", "ValueError: bad"]]
    long = dict(FULL_MANIFEST, command=["x" * 50])
    assert render(tables.run_details(long), 40)[4:7] == [   # folded, not cut
        " command            xxxxxxxxxxxxxxxxxxx", "                    xxxxxxxxxxxxxxxxxxx",
        "                    xxxxxxxxxxxx"]


def test_run_details_of_a_bare_manifest():
    assert cells(tables.run_details({})) == [
        ["task", "None (None agent, None world)"], ["learner", "None"], ["command", ""],
        ["spec", "None sha256 "], ["overrides", "-"], ["seed", "None"],
        ["started / stopped", "None / -"], ["host", "None"], ["git", "-"], ["versions", ""]]
    clean = tables.run_details({"git": {"dirty": False, "commit": "abc"}, "error": None})
    assert cells(clean)[8] == ["git", "abc"] and len(cells(clean)) == 10
    assert cells(tables.run_details({"git": {"dirty": False}}))[8] == ["git", "-"]


@pytest.mark.parametrize("status", sorted(tables.STATUS_STYLE))
def test_every_status_label_in_the_listing(status):
    assert tables._listing_cells(_row("r", status))[3] == ("dead?" if status == "dead"
                                                           else status)
