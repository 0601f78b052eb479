"""Known answers for the helpers of ``dftseq.cli.main``: usage hints, the overrides the
shorthand options stand for, the recorded wall time and kind of a run, how a run's end is
reported (lines and exit code), the registered commands, and the entry point's exit code."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest
import typer
from conftest import TASKS
from typer.testing import CliRunner

import dftseq
from dftseq.cli import main as M
from dftseq.cli.console import State


@pytest.fixture(autouse=True)
def _state(monkeypatch):
    monkeypatch.setattr(State, "debug", False)
    monkeypatch.setattr(State, "quiet", False)


def test_usage_hints():
    no_such = M.click_exceptions.NoSuchOption
    assert M._usage_hint(no_such("--debug"), "dftseq train") == (
        "--debug is an option of dftseq itself: put it before the command, "
        "`dftseq --debug train ...`")
    assert M._usage_hint(no_such("-q"), "dftseq sweep") == (
        "-q is an option of dftseq itself: put it before the command, `dftseq -q sweep ...`")
    assert M._usage_hint(no_such("--trails"), "dftseq train") == "see `dftseq train --help`"
    assert M._usage_hint(no_such("--quiet"), "dftseq") == "see `dftseq --help`"
    bad = M.click_exceptions.BadOptionUsage("--quiet", "wrong")
    assert M._usage_hint(bad, "dftseq train") == "see `dftseq train --help`"
    usage = M.click_exceptions.UsageError("x")
    assert M._usage_hint(usage, "dftseq ls") == "see `dftseq ls --help`"
    assert M.GLOBAL_OPTIONS == ("-q", "--quiet", "--debug", "--version")


def test_usage_errors_on_the_command_line():
    res = CliRunner().invoke(M.app, ["ls", "--quiet"])
    assert res.exit_code == 2
    assert res.stderr.splitlines() == [
        "error: No such option: --quiet (Possible options: --wide)",
        "hint: --quiet is an option of dftseq itself: put it before the command, "
        "`dftseq --quiet ls ...`"]
    res = CliRunner().invoke(M.app, ["--nope"])
    assert res.exit_code == 2
    assert res.stderr.splitlines() == ["error: No such option: --nope",
                                       "hint: see `dftseq --help`"]


def test_version(capsys):
    assert M._version(False) is None
    with pytest.raises(typer.Exit) as info:
        M._version(True)
    assert info.value.exit_code == 0
    assert capsys.readouterr().out == f"dftseq {dftseq.__version__}\n"


def test_argv_names_the_command_dftseq(monkeypatch):
    monkeypatch.setattr(sys, "argv", ["/usr/bin/somewhere/dftseq", "train", "x"])
    assert M._argv() == ["dftseq", "train", "x"]
    monkeypatch.setattr(sys, "argv", ["-c"])
    assert M._argv() == ["dftseq"]


def test_shorthands_and_overrides():
    assert M._shorthands(None, None, None) == {}
    assert M._shorthands(3, 0, 500) == {"run.trials=3": "--trials 3", "run.seed=0": "--seed 0",
                                        "run.transitions=500": "--transitions 500"}
    assert list(M._shorthands(None, 7, 9)) == ["run.seed=7", "run.transitions=9"]
    assert M._overrides(["a.b=1"], 3, 0, 5) == ["a.b=1", "run.trials=3", "run.seed=0",
                                                 "run.transitions=5"]
    assert M._overrides([], None, None, None) == []


def test_compile_notice():
    bar = SimpleNamespace(compiling=object())
    assert M._compile_notice(bar) is bar.compiling and M._compile_notice(None) is None


@pytest.mark.parametrize(("text", "expected"), [
    ('{"duration_s": 12.5}', 12.5), ('{"duration_s": "3"}', 3.0), ("{}", 99.0),
    ('{"duration_s": null}', 99.0), ("[1]", 99.0), ('{"duration_s": "x"}', 99.0),
    ("not json", 99.0), (None, 99.0)])
def test_wall_time_is_the_manifests(tmp_path, text, expected):
    if text is not None:
        (tmp_path / "manifest.json").write_text(text, encoding="utf-8")
    assert M._wall_time(tmp_path, 99.0) == expected


@pytest.mark.parametrize(("text", "expected"), [
    ('{"agent": "neural", "world": "bullet"}', ("neural", "bullet")),
    ('{"agent": "transition"}', ("transition", "None")),
    ("[1, 2]", (None, None)), ("{", (None, None)), (None, (None, None)),
    ("[" * 5000 + "]" * 5000, (None, None))])
def test_recorded_kind(tmp_path, text, expected):
    if text is not None:
        (tmp_path / "manifest.json").write_text(text, encoding="utf-8")
    assert M._recorded_kind(tmp_path) == expected


def test_recorded_kind_reads_utf8(tmp_path, monkeypatch):
    (tmp_path / "manifest.json").write_bytes('{"agent": "ä", "world": "ö"}'.encode())
    monkeypatch.setenv("PYTHONIOENCODING", "latin-1")
    assert M._recorded_kind(tmp_path) == ("ä", "ö")
    (tmp_path / "manifest.json").write_bytes('{"duration_s": 1.5, "x": "ä"}'.encode())
    assert M._wall_time(tmp_path, 0.0) == 1.5


def test_load_applies_the_overrides():
    loaded = M._load(TASKS / "pick_place.yaml", ["run.trials=3", "run.seed=4"])
    assert (loaded.spec.run.trials, loaded.spec.run.seed) == (3, 4)


def _outcome(tmp_path, status, error=None):
    return SimpleNamespace(path=tmp_path / "run", status=status, error=error)


def test_finish_of_a_completed_run_prints_its_directory(tmp_path, capsys):
    assert M._finish(_outcome(tmp_path, "completed")) is None
    captured = capsys.readouterr()
    assert captured.out == f"{tmp_path / 'run'}\n" and captured.err == ""


def test_finish_of_an_interrupted_run(tmp_path, capsys):
    with pytest.raises(typer.Exit) as info:
        M._finish(_outcome(tmp_path, "interrupted"))
    assert info.value.exit_code == 130
    captured = capsys.readouterr()
    assert captured.out == f"{tmp_path / 'run'}\n"
    assert captured.err == ("interrupted: continue with "
                            f"`dftseq train --resume {tmp_path / 'run'}`\n")


def test_finish_of_a_run_the_disk_stopped(tmp_path, capsys):
    with pytest.raises(typer.Exit) as info:
        M._finish(_outcome(tmp_path, "failed", {"storage": "/r/data.h5: No space left"}))
    assert info.value.exit_code == 2
    assert capsys.readouterr().err.splitlines() == [
        "error: /r/data.h5: No space left",
        f"hint: the run is marked failed; what it flushed is kept in {tmp_path / 'run'}"]


@pytest.mark.parametrize("debug", [False, True])
def test_finish_of_a_failed_run(tmp_path, capsys, monkeypatch, debug):
    monkeypatch.setattr(State, "debug", debug)
    error = {"type": "RuntimeError", "message": "boom", "traceback": "Traceback [x]\n  line"}
    with pytest.raises(typer.Exit) as info:
        M._finish(_outcome(tmp_path, "failed", error))
    assert info.value.exit_code == 1
    lines = capsys.readouterr().err.splitlines()
    assert lines[:2] == ["error: run failed: RuntimeError: boom",
                         f"hint: details in {tmp_path / 'run' / 'manifest.json'}"]
    assert lines[2:] == (["Traceback [x]", "  line"] if debug else [])


def test_finish_of_a_failed_run_without_an_error_record(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(State, "debug", True)
    with pytest.raises(typer.Exit) as info:
        M._finish(_outcome(tmp_path, "failed", None))
    assert info.value.exit_code == 1
    assert capsys.readouterr().err.splitlines() == [
        "error: run failed: None: None", f"hint: details in {tmp_path / 'run' / 'manifest.json'}"]


def test_register_extensions_adds_the_other_layers_commands(monkeypatch):
    fresh = typer.Typer()
    monkeypatch.setattr(M, "app", fresh)
    M._register_extensions()
    assert [c.name for c in fresh.registered_commands] == [
        "sweep", "reproduce", "demo", "evaluate", "calibrate", "study", "tasks"]
    assert [c.name or c.callback.__name__ for c in M.app.registered_commands][:1] == ["sweep"]


def test_reflow_help_flows_docstrings_and_helps():
    app = typer.Typer()

    @app.command()
    def first() -> None:
        """One
        two.

        Examples

          x y
        """

    @app.command(help="Given\nhelp.")
    def second() -> None:
        pass

    @app.command()
    def third() -> None:
        pass

    M._reflow_help(app)
    assert [c.help for c in app.registered_commands] == [
        "One two.\n\nExamples\n\n  x y", "Given help.", None]


def _no_hard_exit(code):
    raise AssertionError(f"os._exit({code}) although DFTSEQ_SLOW_EXIT is set")


def _main(monkeypatch, argv: list[str], slow: bool = True) -> int:
    monkeypatch.setattr(sys, "argv", ["dftseq", *argv])
    monkeypatch.setattr(M.os, "_exit", _no_hard_exit)
    if slow:
        monkeypatch.setenv("DFTSEQ_SLOW_EXIT", "1")
    else:
        monkeypatch.delenv("DFTSEQ_SLOW_EXIT", raising=False)
    with pytest.raises(SystemExit) as info:
        M.main()
    return info.value.code


def test_main_exit_codes(monkeypatch, capsys):
    assert _main(monkeypatch, ["--version"]) == 0
    assert capsys.readouterr().out == f"dftseq {dftseq.__version__}\n"
    assert _main(monkeypatch, ["nosuchcommand"]) == 2
    assert capsys.readouterr().err.startswith("error: No such command")


@pytest.mark.parametrize(("raised", "code", "err"), [
    (KeyboardInterrupt(), 130, "error: interrupted\n"), (SystemExit("a message"), 1,
                                                         "a message\n"),
    (SystemExit(None), 0, ""), (SystemExit(3), 3, ""), (SystemExit(0), 0, "")])
def test_main_turns_what_the_app_raised_into_an_exit_code(monkeypatch, capsys, raised, code,
                                                          err):
    def app():
        raise raised

    monkeypatch.setattr(M, "app", app)
    assert _main(monkeypatch, []) == code
    assert capsys.readouterr().err == err


def test_main_returns_nothing_when_the_app_does(monkeypatch):
    monkeypatch.setattr(M, "app", lambda: None)
    assert _main(monkeypatch, []) == 0


def test_main_ends_the_process_at_once_unless_asked(monkeypatch):
    ended = []

    class Ended(Exception):
        pass

    def fake_exit(code):
        ended.append(code)
        raise Ended

    monkeypatch.setattr(M.os, "_exit", fake_exit)
    monkeypatch.setattr(M, "app", lambda: None)
    monkeypatch.setattr(sys, "argv", ["dftseq"])
    monkeypatch.delenv("DFTSEQ_SLOW_EXIT", raising=False)
    with pytest.raises(Ended):
        M.main()
    monkeypatch.setenv("DFTSEQ_SLOW_EXIT", "")
    with pytest.raises(Ended):
        M.main()

    def interrupted():
        raise KeyboardInterrupt

    monkeypatch.setattr(M, "app", interrupted)
    with pytest.raises(Ended):
        M.main()
    assert ended == [0, 0, 130]
    assert os._exit is fake_exit


def test_every_command_is_registered_once():
    names = [c.name or c.callback.__name__ for c in M.app.registered_commands]
    assert names == ["train", "plot", "compare", "validate", "ls", "show", "schema", "sweep",
                     "reproduce", "demo", "evaluate", "calibrate", "study", "tasks"]
    assert Path(M.__file__).name == "main.py" and json.dumps(M.__all__) == (
        '["EXIT_BAD_INPUT", "app", "main"]')
