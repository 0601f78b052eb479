"""Known answers for ``dftseq.cli.progress``: the rate and simulated-time texts, the columns
of the progress bar, its compile lines, and every plain progress line of a batch job, on a
clock the test moves by hand."""

from __future__ import annotations

import io
from types import SimpleNamespace

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from test_cli_progress import Clock, clock  # noqa: F401 - the shared fake clock fixture

from dftseq.cli import progress as P
from dftseq.run.events import ProgressEvent


def _console(terminal: bool) -> tuple[Console, io.StringIO]:
    buf = io.StringIO()
    return Console(file=buf, force_terminal=terminal, width=200,
                   color_system="standard" if terminal else None), buf


def _rate(speed: float | None, **fields) -> tuple[str, str]:
    text = P.AgentRateColumn().render(SimpleNamespace(speed=speed, fields=fields))
    return text.plain, text.style


def test_agent_rate_scales_per_trial_speed_by_the_trials():
    assert _rate(None) == ("    -  tr/s", "progress.data.speed")
    assert _rate(2.5e5, trials=4) == ("   1.0 Mtr/s", "progress.data.speed")
    assert _rate(1e6) == ("   1.0 Mtr/s", "progress.data.speed")
    assert _rate(999_999.0)[0] == "1000.0 ktr/s"
    assert _rate(1000.0) == ("   1.0 ktr/s", "progress.data.speed")
    assert _rate(750.0, trials=2)[0] == "   1.5 ktr/s"
    assert _rate(12.34)[0] == "  12.3 tr/s"
    assert _rate(0.25, trials=2) == ("   0.5 tr/s", "progress.data.speed")
    assert _rate(0.0)[0] == "   0.0 tr/s"


def test_sim_text():
    assert P.sim_text(None) == "" and P.sim_text(lambda: None) == ""
    assert P.sim_text(lambda: 0) == "sim 0.0 steps"
    assert P.sim_text(lambda: 999) == "sim 999.0 steps"
    assert P.sim_text(lambda: 1000) == "sim 1.0k steps"
    assert P.sim_text(lambda: 1_500_000) == "sim 1.5M steps"
    assert P.sim_text(lambda: 999_999) == "sim 1000.0k steps"
    assert P.sim_text(lambda: 2_000_000_000) == "sim 2.0G steps"
    assert P.sim_text(lambda: 12_345_678_901_234) == "sim 12345.7G steps"


def test_rate_text():
    assert [P.rate_text(r) for r in (46_210.4, 100.0, 99.94, 3.44, 1.0, 0.999, 0.273, 0.0)] == [
        "46,210", "100", "99.9", "3.4", "1.0", "1", "0.27", "0"]


def test_run_progress_columns():
    console, _ = _console(True)
    bar = P.RunProgress(console, "tlearn")
    cols = bar.bar.columns
    assert [type(c) for c in cols] == [TextColumn, BarColumn, MofNCompleteColumn,
                                       P.AgentRateColumn, TimeElapsedColumn, TextColumn,
                                       TimeRemainingColumn, TextColumn, TextColumn]
    assert [c.text_format for c in cols if type(c) is TextColumn] == [
        "[bold]{task.description}", "eta", "pc [bold]{task.fields[pc]}",
        "{task.fields[sim]}"]
    assert cols[1].bar_width == 24
    assert bar.bar.console is console and bar.bar.disable is False
    assert (bar.label, bar.enabled, bar.time_steps, bar.task_id) == ("tlearn", True, None, None)
    assert P.RunProgress(console, "x", enabled=False).bar.disable is True
    assert P.RunProgress(_console(False)[0], "x").bar.disable is True


def test_run_progress_compile_lines_only_on_an_enabled_terminal():
    console, buf = _console(True)
    bar = P.RunProgress(console, "[b]tlearn")
    bar.compiling(None)
    bar.compiling(12.4)
    bar.compiling(1234.6)
    assert buf.getvalue().splitlines() == ["[b]tlearn: compiling kernels (once)…",
                                           "[b]tlearn: kernels compiled in 12 s",
                                           "[b]tlearn: kernels compiled in 1,235 s"]
    for console, buf in (_console(False), ):
        P.RunProgress(console, "x").compiling(None)
        assert buf.getvalue() == ""
    console, buf = _console(True)
    P.RunProgress(console, "x", enabled=False).compiling(3.0)
    assert buf.getvalue() == ""


def test_run_progress_adds_its_task_once_then_updates_it():
    console, _ = _console(False)
    steps = iter([1000, 2_000_000])
    bar = P.RunProgress(console, "sarsa", time_steps=lambda: next(steps))
    with bar:
        bar(ProgressEvent(10, 300, 4, None, False))
        [task] = bar.bar.tasks
        assert (task.description, task.total, task.completed) == ("sarsa", 300, 10)
        assert task.fields == {"pc": "-", "trials": 4, "sim": "sim 1.0k steps"}
        assert bar.task_id == task.id
        bar(ProgressEvent(200, 300, 4, 0.456, True))
        [task] = bar.bar.tasks
        assert (task.total, task.completed) == (300, 200)
        assert task.fields == {"pc": "0.46", "trials": 4, "sim": "sim 2.0M steps"}


def _plain(every: float = 30.0, steps=None) -> tuple[P.PlainProgress, io.StringIO]:
    console, buf = _console(False)
    return P.PlainProgress(console, "[x]tlearn", every, steps), buf


def test_plain_progress_lines_exactly(clock):  # noqa: F811 - the imported fixture
    steps = iter([None, 1500, 3_000_000])
    bar, buf = _plain(every=10.0, steps=lambda: next(steps))
    assert (bar.label, bar.every, bar.t0, bar.last, bar.first) == ("[x]tlearn", 10.0, 100.0,
                                                                    None, None)
    bar.compiling(None)
    bar.compiling(1234.5)
    clock.t += 5.0
    bar(ProgressEvent(1000, 20000, 100, None, False))    # first event: no rate yet
    clock.t += 4.0
    bar(ProgressEvent(2000, 20000, 100, 0.5, True))      # 4 s < every: no line
    clock.t += 6.0
    bar(ProgressEvent(3000, 20000, 100, 0.314, True))    # 2,000 x 100 in 10 s
    clock.t += 1.0
    bar(ProgressEvent(20000, 20000, 100, 1.0, True))     # the end: always a line
    assert buf.getvalue().splitlines() == [
        "[x]tlearn: compiling kernels (once)…",
        "[x]tlearn: kernels compiled in 1,234 s",
        "[x]tlearn: 1,000/20,000 transitions x 100 trials, - tr/s, pc -, 5 s",
        "[x]tlearn: 3,000/20,000 transitions x 100 trials, 20,000 tr/s, pc 0.31, "
        "sim 1.5k steps, 15 s",
        "[x]tlearn: 20,000/20,000 transitions x 100 trials, 172,727 tr/s, pc 1.00, "
        "sim 3.0M steps, 16 s"]


def test_plain_progress_line_after_exactly_every_seconds(clock):  # noqa: F811
    bar, buf = _plain(every=10.0)
    bar(ProgressEvent(0, 100, 1, None, False))
    clock.t += 10.0
    bar(ProgressEvent(10, 100, 1, None, False))          # exactly 10 s later: a line
    clock.t += 9.5
    bar(ProgressEvent(20, 100, 1, None, False))
    lines = buf.getvalue().splitlines()
    assert lines == ["[x]tlearn: 0/100 transitions x 1 trials, - tr/s, pc -, 0 s",
                     "[x]tlearn: 10/100 transitions x 1 trials, 1.0 tr/s, pc -, 10 s"]


def test_plain_progress_has_no_rate_without_progress_or_time(clock):  # noqa: F811
    bar, buf = _plain(every=0.0)
    bar(ProgressEvent(50, 100, 2, None, False))
    bar(ProgressEvent(60, 100, 2, None, False))          # no time passed
    clock.t += 3.0
    bar(ProgressEvent(50, 100, 2, None, False))          # time, but nothing new done
    clock.t += 1.0
    bar(ProgressEvent(100, 100, 2, 0.0, False))
    lines = buf.getvalue().splitlines()
    assert [line.split(", ")[1] for line in lines] == ["- tr/s", "- tr/s", "- tr/s",
                                                       "25.0 tr/s"]
    assert lines[3] == "[x]tlearn: 100/100 transitions x 2 trials, 25.0 tr/s, pc 0.00, 4 s"


def test_plain_progress_lines_are_not_wrapped_or_marked_up():
    buf = io.StringIO()
    console = Console(file=buf, force_terminal=True, color_system="standard", width=20)
    bar = P.PlainProgress(console, "[bold]label", 1.0)
    bar._print("[red]a long line of more than twenty columns 123[/]")
    assert buf.getvalue() == "[red]a long line of more than twenty columns 123[/]\n"
