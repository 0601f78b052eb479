"""Known answers for the sweep driver, its terminal display and its two commands, beyond
``test_known_sweep.py`` (mutmut survivors of ``dftseq.sweep.{runner,display,cli}``): the
cell keys by their definition, reopening a sweep, the executor a scheduler gets, a lost
worker inside the driver, a refused sweep whose directory resists removal, the progress
bar's columns, lines printed without highlighting, and the options ``sweep`` and
``reproduce`` hand to the cluster check, the planner and the report functions."""

from __future__ import annotations

import hashlib
import io
from pathlib import Path

import pytest
from rich.console import Console
from test_known_sweep import SHORT, TASK, _cli, _job, inline  # noqa: F401 - fixture

from dftseq.errors import SpecError, UserError
from dftseq.sweep import layout

# ---------------------------------------------------------------------------- runner


def test_cell_key_is_sha256_of_the_resolved_spec():
    from dftseq.spec import dump_resolved, spec_from_text
    from dftseq.sweep.runner import _cell_key

    text = TASK.read_text()
    spec = spec_from_text(text, str(TASK), ["learner.alpha=0.3"])
    want = hashlib.sha256(dump_resolved(spec).encode()).hexdigest()
    assert _cell_key(text, str(TASK), ["learner.alpha=0.3"]) == want
    assert _cell_key(text, str(TASK), ["learner.alpha=0.2"]) != want
    with pytest.raises(SpecError) as info:
        _cell_key("name: [", "bad.yaml", [])
    assert info.value.file == "bad.yaml"


def test_plan_sweep_records_the_spec_and_reopens_the_same_sweep(tmp_path):
    from dftseq.sweep.grid import grid_mapping, parse_grid
    from dftseq.sweep.runner import _cell_key, plan_sweep

    first = plan_sweep(TASK, ["learner.alpha=0.1,0.2"], ["learner.lambda=0.5"],
                       sweeps_dir=tmp_path)
    cfg = first.config
    assert sorted(cfg) == ["base_overrides", "cells", "created_utc", "grid", "schema",
                           "seeds", "spec_text", "task", "trials"]
    assert cfg["spec_text"] == TASK.read_text()
    assert cfg["base_overrides"] == ["learner.lambda=0.5"]
    assert cfg["grid"] == grid_mapping(parse_grid(["learner.alpha=0.1,0.2"]))
    assert cfg["cells"][0] == {
        "index": 0, "label": first.jobs[0].label, "overrides": ["learner.alpha=0.1"],
        "key": _cell_key(TASK.read_text(), str(TASK),
                         ["learner.lambda=0.5", "learner.alpha=0.1"])}
    assert layout.read_config(first.path) == cfg
    again = plan_sweep(TASK, ["learner.alpha=0.1,0.2"], ["learner.lambda=0.5"],
                       sweeps_dir=tmp_path)
    assert again.path == first.path and not again.created
    assert again.config == layout.read_config(first.path)
    assert again.jobs == first.jobs


def test_has_runs(tmp_path):
    from dftseq.sweep.runner import _has_runs

    assert not _has_runs(tmp_path)
    (tmp_path / layout.RUNS).mkdir()
    assert not _has_runs(tmp_path)
    (tmp_path / layout.RUNS / "r").mkdir()
    assert _has_runs(tmp_path)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / layout.RUNS).write_text("")  # a file, not the runs directory
    assert not _has_runs(tmp_path / "other")


def _quick_cells(monkeypatch):
    """Cells that finish at once (the driver's bookkeeping, not the training, is tested)."""
    from dftseq.sweep import runner

    monkeypatch.setattr(runner, "run_cell", lambda job: {
        "index": job.index, "label": job.label, "key": job.key, "values": dict(job.values),
        "status": "completed", "run_dir": None, "error": None})


def test_a_scheduler_gets_the_cluster_executor_and_no_warm_up(tmp_path, inline,  # noqa: F811
                                                              monkeypatch):
    from dftseq.sweep.runner import plan_sweep, run_sweep

    _quick_cells(monkeypatch)
    plan = plan_sweep(TASK, ["learner.alpha=0.1,0.2"], SHORT, trials=1, sweeps_dir=tmp_path)
    cluster = object()
    out = run_sweep(plan, workers=5, scheduler=cluster)
    assert inline.asked == [(None, cluster)] and inline.warmed == []
    assert out.path == plan.path and out.ran == [0, 1]


def test_more_workers_than_cells_start_one_per_cell(tmp_path, inline, monkeypatch):  # noqa: F811
    from dftseq.sweep.runner import plan_sweep, run_sweep

    _quick_cells(monkeypatch)
    plan = plan_sweep(TASK, ["learner.alpha=0.1,0.2"], SHORT, trials=1, sweeps_dir=tmp_path)
    run_sweep(plan, workers=5)
    assert inline.asked == [(2, None)] and inline.warmed == [2]


def test_a_lost_worker_is_a_failed_cell_and_the_others_run(tmp_path, inline, monkeypatch):  # noqa: F811
    from dftseq.sweep import runner

    _quick_cells(monkeypatch)
    real = runner.run_cell

    def run_cell(job):
        if job.index == 0:
            raise OSError("pipe closed")
        return real(job)

    monkeypatch.setattr(runner, "run_cell", run_cell)
    plan = runner.plan_sweep(TASK, ["learner.alpha=0.1,0.2"], SHORT, trials=1,
                             sweeps_dir=tmp_path)
    seen = []
    out = runner.run_sweep(plan, workers=1, on_result=lambda r: seen.append(
        (r["index"], [c["index"] for c in layout.read_results(plan.path)])))
    job = plan.jobs[0]
    assert out.results[0] == {"index": 0, "label": job.label, "key": job.key,
                              "values": dict(job.values), "status": "failed",
                              "run_dir": None, "error": "worker lost: OSError: pipe closed"}
    assert out.results[1]["status"] == "completed"
    assert [r["index"] for r in out.failed] == [0]
    assert sorted(seen) == [(0, [0]), (1, [0, 1])] or sorted(seen) == [(0, [0, 1]), (1, [1])]


def test_a_refused_sweep_is_removed_even_when_removal_complains(tmp_path, inline,  # noqa: F811
                                                                  monkeypatch):
    from dftseq.sweep import runner

    calls = []

    def rmtree(path, ignore_errors=False):
        calls.append((path, ignore_errors))
        if not ignore_errors:
            raise OSError("busy")

    monkeypatch.setattr(runner.shutil, "rmtree", rmtree)
    plan = runner.plan_sweep(TASK, ["learner.alpha=0.1,0.2"], SHORT, sweeps_dir=tmp_path)
    with pytest.raises(UserError) as info:
        runner.run_sweep(plan, workers=0)
    assert info.value.message == "--workers must be at least 1, got 0"
    assert calls == [(plan.path, True)]


def test_warm_kernels_reads_each_cell_under_its_file_name(monkeypatch):
    from dftseq.run import warmup
    from dftseq.sweep import runner

    monkeypatch.setattr(warmup, "warm_up", lambda spec: None)
    with pytest.raises(SpecError) as info:
        runner.warm_kernels([_job(0, task_text="name: [", task_path="cells.yaml")])
    assert info.value.file == "cells.yaml"


# --------------------------------------------------------------------------- display


def test_progress_bar_columns_and_task():
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn

    from dftseq.sweep import display as D

    con = Console(file=io.StringIO())
    d = D.SweepDisplay(con, ["a.x"], enabled=False)
    cols = d.progress.columns
    assert [type(c) for c in cols] == [TextColumn, BarColumn, MofNCompleteColumn,
                                       TimeElapsedColumn, TextColumn]
    assert cols[0].text_format == "cells" and cols[4].text_format == "{task.fields[note]}"
    assert d.progress.console is con and d.grid_keys == ["a.x"] and d.finished == []
    (task,) = d.progress.tasks
    assert task.id == d.task and task.description == "cells" and task.total is None
    assert task.fields == {"note": ""}
    group = d._render()
    assert group.renderables[0] is d.progress
    table = group.renderables[1]
    assert table.title == "finished cells" and table.columns[1].header == "x"


def test_finished_lines_are_plain_on_a_colour_terminal():
    from dftseq.sweep import display as D

    buf = io.StringIO()
    con = Console(file=buf, force_terminal=True, color_system="truecolor", width=80)
    d = D.SweepDisplay(con, ["a.x"], enabled=False)
    d.on_result({"index": 12, "status": "completed"})
    d.on_result({"index": 3})
    assert buf.getvalue() == "cell 12 completed\ncell 3 None\n"
    assert d.progress.tasks[0].fields["note"] == "[red]1 failed[/]"


def test_the_live_table_shows_the_last_rows_in_index_order(monkeypatch):
    from dftseq.sweep import display as D

    class FakeLive:
        def __init__(self, renderable, console, refresh_per_second):
            self.shown = renderable

        def start(self):
            pass

        def update(self, renderable):
            self.shown = renderable

        def stop(self):
            pass

    monkeypatch.setattr(D, "Live", FakeLive)
    v = D.SweepDisplay(Console(file=io.StringIO()), ["a.x"])
    v.on_plan(3, 1)
    assert v.live.shown.renderables[0] is v.progress
    v.on_result({"index": 2, "status": "completed", "values": {"a.x": "7"}})
    v.on_result({"index": 1, "status": "failed", "values": {"a.x": "5"}})
    table = v.live.shown.renderables[1]
    assert list(table.columns[0].cells) == ["1", "2"]
    assert list(table.columns[1].cells) == ["5", "7"]
    task = v.progress.tasks[0]
    assert task.completed == 3 and task.fields["note"] == "[red]1 failed[/]"


# ------------------------------------------------------------------------ commands


def _fake_scheduler_from(calls, cluster):
    def scheduler_from(*args, **kwargs):
        calls.append((args, kwargs))
        return cluster
    return scheduler_from


def test_cli_sweep_checks_the_cluster_options_and_runs_on_the_cluster(tmp_path, inline,  # noqa: F811
                                                                       monkeypatch):
    from dftseq.sweep import cli as C

    calls = []
    cluster = object()
    _quick_cells(monkeypatch)
    monkeypatch.setattr(C, "scheduler_from", _fake_scheduler_from(calls, cluster))
    res = _cli("sweep", TASK, "--grid", "learner.alpha=0.1,0.2", "--trials", "1",
               "--transitions", "100", "--scheduler", "tls://h:1", "--tls-ca", "ca.pem",
               "--tls-cert", "c.pem", "--tls-key", "k.pem", "--connect-timeout", "2.5",
               "--sweeps-dir", tmp_path, "--name", "s")
    assert res.exit_code == 0, res.stderr
    assert calls == [(("tls://h:1", Path("ca.pem"), Path("c.pem"), Path("k.pem"), 2.5),
                      {"verify": True})]
    assert inline.asked == [(None, cluster)]
    assert res.stdout.splitlines()[-1] == str(tmp_path / "s")


def test_cli_sweep_defaults_reach_the_planner(tmp_path, monkeypatch):
    from dftseq.sweep import cli as C
    from dftseq.sweep import runner

    calls, planned, ran = [], [], []
    monkeypatch.setattr(C, "scheduler_from", _fake_scheduler_from(calls, None))
    real_plan = runner.plan_sweep

    def plan_sweep(*args):
        planned.append(args)
        return real_plan(*args)

    def run(plan, workers, scheduler, display):
        ran.append((plan.path, workers, scheduler, display.grid_keys, display.quiet,
                    display.enabled))
        return runner.SweepOutcome(plan.path, [])

    monkeypatch.setattr(runner, "plan_sweep", plan_sweep)
    monkeypatch.setattr(C, "_run", run)
    monkeypatch.chdir(tmp_path)
    res = _cli("sweep", TASK, "-g", "learner.alpha=0.1,0.2", "-s", "learner.lambda=0.5")
    assert res.exit_code == 0, res.stderr
    assert calls == [((None, None, None, None, 10.0), {"verify": True})]
    (args,) = planned
    assert args == (TASK, ["learner.alpha=0.1,0.2"], ["learner.lambda=0.5"], None, None,
                    Path("sweeps"), None)
    path = ran[0][0]
    assert path.parent == Path("sweeps") and path.name.startswith("pick_place-")
    assert ran == [(path, None, None, ["learner.alpha"], False, False)]
    assert res.stdout.splitlines()[-1] == str(path)
    assert "pick_place: 0 cells, 0 run now, 0 reused, 0.0 s" in res.stdout
    ran.clear()
    res = _cli("--quiet", "sweep", "--resume", path, "--workers", "3")
    assert res.exit_code == 0, res.stderr
    assert ran == [(path, 3, None, ["learner.alpha"], True, False)]


def test_cli_sweep_lists_each_failed_cell_with_its_status_and_error(tmp_path, inline,  # noqa: F811
                                                                    monkeypatch):
    from dftseq.sweep import runner

    def run_cell(job):
        return {"index": job.index, "label": job.label, "key": job.key,
                "values": dict(job.values),
                "status": "failed" if job.index else "interrupted", "run_dir": None,
                "error": None if job.index else "stopped"}

    monkeypatch.setattr(runner, "run_cell", run_cell)
    res = _cli("sweep", TASK, "--grid", "learner.alpha=0.1,0.2", "--workers", "1",
               "--sweeps-dir", tmp_path)
    assert res.exit_code == 1
    lines = res.stderr.splitlines()
    assert lines[-2:] == ["cell 0 (c000_alpha=0.1) interrupted: stopped",
                          "cell 1 (c001_alpha=0.2) failed: None"]


def test_cli_reproduce_hands_the_cluster_options_to_the_check(tmp_path, monkeypatch):
    from dftseq.analysis import report_levels as RL
    from dftseq.sweep import cli as C

    calls, runs = [], []
    cluster = object()
    monkeypatch.setattr(C, "scheduler_from", _fake_scheduler_from(calls, cluster))
    monkeypatch.setattr(RL, "reproduce_bullet",
                        lambda *a, **k: runs.append((a, k)) or tmp_path / "b")
    res = _cli("--quiet", "reproduce", "--level", "bullet", "--scheduler", "tcp://h:9",
               "--tls-ca", "a", "--tls-cert", "b", "--tls-key", "c", "--connect-timeout",
               "4", "--trials", "2", "--seed", "5", "--runs-dir", tmp_path)
    assert res.exit_code == 0, res.stderr
    assert calls == [(("tcp://h:9", Path("a"), Path("b"), Path("c"), 4.0), {"verify": True})]
    assert runs == [((None, False, tmp_path, 5, 2, None, cluster, None),
                     {"resume": None, "reset": None})]
    assert res.stdout == f"{tmp_path / 'b'}\n"


def test_cli_reproduce_logs_to_stderr_unless_quiet(tmp_path, monkeypatch):
    from dftseq.analysis import report
    from dftseq.analysis import report_levels as RL
    from dftseq.sweep import cli as C

    logs = []
    monkeypatch.setattr(C, "scheduler_from", _fake_scheduler_from([], None))

    def neural(out, quick, runs_dir, seed, trials, log):
        log("neural says hello")
        logs.append(("neural", trials))
        return tmp_path / "n"

    def transition(**kw):
        kw["log"]("transition says hello")
        logs.append(("transition", kw["output"]))
        return tmp_path / "t"

    monkeypatch.setattr(RL, "reproduce_neural", neural)
    monkeypatch.setattr(report, "reproduce", transition)
    res = _cli("reproduce", "--level", "neural")
    assert res.exit_code == 0 and res.stderr == "neural says hello\n"
    res = _cli("reproduce")
    assert res.exit_code == 0 and res.stderr == "transition says hello\n"
    from dftseq.analysis.style import Output

    assert logs == [("neural", None), ("transition", Output.parse(None, None))]


def test_cli_sweep_refused_by_the_driver_is_no_interruption(tmp_path, monkeypatch):
    from dftseq.sweep import runner

    def run_sweep(*args):
        raise UserError("the sweep is locked", hint="wait")

    monkeypatch.setattr(runner, "run_sweep", run_sweep)
    res = _cli("sweep", TASK, "--grid", "learner.alpha=0.1,0.2", "--sweeps-dir", tmp_path)
    assert res.exit_code == 2
    assert res.stderr.splitlines() == ["error: the sweep is locked", "hint: wait"]



def test_an_interval_without_its_lower_bound_is_not_shown():
    from dftseq.sweep.display import _ci

    assert _ci(0.5, [None, 0.9]) == "0.50"
    assert _ci(0.5, [0.25, 0.75]) == "0.50 [0.25, 0.75]"
