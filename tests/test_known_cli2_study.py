"""Known answers for ``dftseq study``, ``dftseq tasks``, the cluster options and the start-up
Ctrl-C handler (``dftseq.cli.study``, ``tasks``, ``cluster``, ``__init__``): what they pass
on, print and refuse, with the studies and the cluster replaced by stand-ins."""

from __future__ import annotations

import signal
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

import dftseq.cli
import dftseq.run.cluster as run_cluster
import dftseq.study.baselines_study as baselines_study
import dftseq.study.run as study_run
from dftseq.cli import cluster
from dftseq.cli import study as S
from dftseq.cli import tasks as T
from dftseq.cli.console import State, reflow
from dftseq.cli.main import app
from dftseq.spec.bundled import bundled_tasks


@pytest.fixture(autouse=True)
def _state(monkeypatch):
    monkeypatch.setattr(State, "debug", False)
    monkeypatch.setattr(State, "quiet", False)


DEFAULTS = {"name": None, "quick": False, "out": None, "sweeps_dir": Path("sweeps"),
            "workers": None, "scheduler": None, "tls_ca": None, "tls_cert": None,
            "tls_key": None, "connect_timeout": 10.0, "seed": 0, "list_": False,
            "tasks": None}


def study(**kw):
    S.study(**{**DEFAULTS, **kw})


@pytest.fixture
def ran(monkeypatch, tmp_path):
    calls = []

    def fake(name, ctx, log):
        calls.append((name, ctx, log, signal.getsignal(signal.SIGINT)))
        return tmp_path / name / "beyond.md"

    monkeypatch.setattr(study_run, "run_study", fake)
    return calls


def test_the_commands_defaults_as_typer_reads_them():
    from typer.main import get_command

    command = get_command(app).commands["study"]
    params = {p.name: p.default for p in command.params}
    assert params == {"name": None, "quick": False, "out": None, "sweeps_dir": Path("sweeps"),
                      "workers": None, "scheduler": None, "tls_ca": None, "tls_cert": None,
                      "tls_key": None, "connect_timeout": 10.0, "seed": 0, "list_": False,
                      "tasks": None}
    assert command.help == reflow(S.STUDY_HELP)                # main reflows it


def test_study_list(capsys):
    study(list_=True)
    lines = capsys.readouterr().out.splitlines()
    assert lines[:4] == [f"{s.name:<10} {s.title}: {s.summary}"
                         for s in study_run.studies().values()]
    assert lines[0].startswith("scaling    ") and lines[1].startswith("failure    ")
    assert lines[4:] == ["baselines  Deep-RL baselines: DQN, PPO vs T(λ), SARSA(λ) on "
                         "pick_place, high failure, n = 10 (extra dftseq[baselines])"]


@pytest.mark.parametrize(("kw", "lines"), [
    ({}, ["error: missing study NAME", "hint: dftseq study --list"]),
    ({"name": "scaling", "workers": 0}, ["error: --workers must be at least 1, got 0"]),
    ({"name": "scaling", "tasks": "pick_place"},
     ["error: --tasks applies to the baselines study only"]),
    ({"name": "nope"}, ["error: unknown study 'nope'", "hint: choose one of: scaling, failure, "
                        "landscape, remedies (dftseq study --list)"])])
def test_study_refusals(capsys, ran, kw, lines):
    with pytest.raises(typer.Exit) as info:
        study(**kw)
    assert info.value.exit_code == 2 and ran == []
    assert capsys.readouterr().err.splitlines() == lines


def test_study_runs_one_study_with_its_context(capsys, ran, monkeypatch, tmp_path):
    checked = []

    def scheduler_from(*args, **kwargs):
        checked.append((args, kwargs))
        return "the cluster"

    monkeypatch.setattr(S, "scheduler_from", scheduler_from)
    study(name="failure", workers=1, scheduler="tcp://h:1", tls_ca=Path("ca"),
          tls_cert=Path("c"), tls_key=Path("k"), connect_timeout=2.5, seed=3,
          sweeps_dir=tmp_path / "sw")
    assert checked == [(("tcp://h:1", Path("ca"), Path("c"), Path("k"), 2.5), {"verify": True})]
    [(name, ctx, log, handler)] = ran
    assert name == "failure" and handler is signal.default_int_handler
    assert (ctx.quick, ctx.out, ctx.sweeps_dir, ctx.workers, ctx.scheduler, ctx.seed) == (
        False, Path("studies"), tmp_path / "sw", 1, "the cluster", 3)
    assert log.__name__ == "print"
    assert capsys.readouterr().out == f"{tmp_path / 'failure' / 'beyond.md'}\n"
    assert signal.getsignal(signal.SIGINT) is not signal.default_int_handler or \
        handler is signal.default_int_handler


def test_study_quick_out_and_quiet(ran, monkeypatch, tmp_path):
    study(name="scaling", quick=True)
    assert ran[-1][1].out == Path("studies/quick") and ran[-1][1].quick is True
    study(name="scaling", quick=True, out=tmp_path)
    assert ran[-1][1].out == tmp_path
    monkeypatch.setattr(State, "quiet", True)
    study(name="scaling")
    assert ran[-1][2] is None and ran[-1][1].scheduler is None


def test_study_all_runs_every_study_in_order(ran, capsys, tmp_path):
    study(name="all")
    assert [c[0] for c in ran] == ["scaling", "failure", "landscape", "remedies"]
    assert capsys.readouterr().out == f"{tmp_path / 'remedies' / 'beyond.md'}\n"


@pytest.mark.parametrize(("tasks", "chosen"), [
    (None, ("pick_place", "pick_place_high_failure", "chain_n10")),
    (" chain_n10, ,pick_place ", ("chain_n10", "pick_place")), ("", ())])
def test_study_baselines_on_the_chosen_tasks(monkeypatch, capsys, ran, tmp_path, tasks, chosen):
    calls = []

    def fake(ctx, log, deep_tasks):
        calls.append((ctx, log, deep_tasks, signal.getsignal(signal.SIGINT)))
        return tmp_path / "b.md"

    monkeypatch.setattr(baselines_study, "run", fake)
    study(name="baselines", tasks=tasks, seed=2)
    [(ctx, log, deep, handler)] = calls
    assert deep == chosen and ctx.seed == 2 and handler is signal.default_int_handler
    assert ran == [] and capsys.readouterr().out == f"{tmp_path / 'b.md'}\n"


def test_register_study():
    fresh = typer.Typer()
    S.register(fresh)
    [info] = fresh.registered_commands
    assert (info.name, info.help, info.callback) == ("study", S.STUDY_HELP, S.study)


# ------------------------------------------------------------------------ tasks

def test_tasks_lists_names_aligned_with_their_descriptions(capsys):
    T.tasks(paths=False)
    lines = capsys.readouterr().out.splitlines()
    found = bundled_tasks()
    width = max(len(t.name) for t in found)
    assert len(lines) == len(found) > 3
    for line, t in zip(lines, found, strict=True):
        assert line[:width + 2].rstrip() == t.name and line[width:width + 2] == "  "
        assert line[width + 2:] == t.description
    assert any(line.startswith(f"{t.name}  ") for line, t in zip(lines, found, strict=True))


def test_tasks_paths(capsys):
    T.tasks(paths=True)
    assert capsys.readouterr().out.splitlines() == [str(t.path) for t in bundled_tasks()]
    T.tasks()
    assert capsys.readouterr().out.splitlines()[0].split()[0] == bundled_tasks()[0].name


def test_register_tasks():
    fresh = typer.Typer()
    T.register(fresh)
    [info] = fresh.registered_commands
    assert (info.name, info.epilog, info.callback) == ("tasks", T.TASKS_EPILOG, T.tasks)
    res = CliRunner().invoke(app, ["tasks", "--help"], env={"COLUMNS": "200"})
    assert "dftseq tasks --paths" in res.output


# ---------------------------------------------------------------------- cluster

def test_scheduler_from_checks_and_verifies_only_when_asked(monkeypatch):
    parsed, verified = [], []

    def parse(*args):
        parsed.append(args)
        return None if args[0] is None else f"checked {args[0]}"

    monkeypatch.setattr(run_cluster, "parse_scheduler", parse)
    monkeypatch.setattr(run_cluster, "verify", verified.append)
    assert cluster.scheduler_from(None, None, None, None, 10.0) is None
    assert cluster.scheduler_from(None, None, None, None, 10.0, verify=True) is None
    assert cluster.scheduler_from("tls://h", Path("a"), Path("b"), Path("c"), 3.0) == \
        "checked tls://h"
    assert verified == []
    assert cluster.scheduler_from("tcp://h", None, None, None, 4.0, verify=True) == \
        "checked tcp://h"
    assert verified == ["checked tcp://h"]
    assert parsed == [(None, None, None, None, 10.0), (None, None, None, None, 10.0),
                      ("tls://h", Path("a"), Path("b"), Path("c"), 3.0),
                      ("tcp://h", None, None, None, 4.0)]
    assert cluster.DEFAULT_TIMEOUT_S == 10.0


# ------------------------------------------------------------- start-up Ctrl-C

def test_ctrl_c_at_start_up_is_a_quiet_exit_130(monkeypatch):
    written, ended = [], []

    class Ended(Exception):
        pass

    def fake_exit(code):
        ended.append(code)
        raise Ended

    monkeypatch.setattr(dftseq.cli.os, "write", lambda fd, data: written.append((fd, data)))
    monkeypatch.setattr(dftseq.cli.os, "_exit", fake_exit)
    with pytest.raises(Ended):
        dftseq.cli._interrupted_at_start(signal.SIGINT, None)
    assert written == [(2, b"error: interrupted\n")] and ended == [130]
