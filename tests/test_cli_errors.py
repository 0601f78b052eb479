"""Every bad input gets one error line (file:line for specs, a hint where one helps), the
right exit code, no traceback unless --debug, and nothing already written is lost."""

from __future__ import annotations

import errno
import json
import os
from pathlib import Path

import pytest
from conftest import TASKS
from typer.testing import CliRunner

from dftseq.cli.main import app

SMALL = ["--trials", "3", "--transitions", "400", "--set", "run.checkpoint_every=200"]


def cli(*args: str):
    return CliRunner().invoke(app, [str(a) for a in args], catch_exceptions=False)


def error_lines(res) -> list[str]:
    return [line for line in res.stderr.splitlines() if line.strip()]


def snapshot(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*"))
            if p.is_file()}


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory) -> Path:
    runs = tmp_path_factory.mktemp("runs")
    res = cli("train", TASKS / "pick_place.yaml", *SMALL, "--runs-dir", runs)
    assert res.exit_code == 0, res.output
    return Path(res.stdout.strip().splitlines()[-1])


def test_bad_spec_names_file_line_and_key(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: t\nbehaviours: [a, b]\nsequence: [a, b]\nlearner:\n  alpha: 3\n")
    res = cli("train", bad, "--runs-dir", tmp_path / "runs")
    assert res.exit_code == 2
    lines = error_lines(res)
    assert lines[0].startswith(f"error: {bad}:5:")
    assert "learner.alpha" in lines[0]
    assert "Traceback" not in res.stderr
    assert not (tmp_path / "runs").exists()  # nothing was created


def test_bad_set_key_gets_a_suggestion(tmp_path):
    res = cli("train", TASKS / "pick_place.yaml", "--set", "learner.alpah=0.1",
              "--runs-dir", tmp_path)
    assert res.exit_code == 2
    lines = error_lines(res)
    assert lines[0].startswith("error: ") and "learner.alpah" in lines[0]
    assert lines[1].startswith("hint: ") and "learner.alpha" in lines[1]
    assert list(tmp_path.iterdir()) == []


def test_missing_task_file(tmp_path):
    res = cli("train", tmp_path / "nope.yaml")
    assert res.exit_code == 2 and error_lines(res)[0].startswith("error: ")


@pytest.mark.parametrize("command", ["plot", "compare"])
def test_missing_run_dir(tmp_path, command):
    res = cli(command, tmp_path / "missing")
    assert res.exit_code == 2
    assert error_lines(res)[0] == f"error: {tmp_path / 'missing'}: no such directory"


def test_non_run_dir(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    res = cli("plot", tmp_path)
    assert res.exit_code == 2
    lines = error_lines(res)
    assert "not a dftseq run directory" in lines[0] and lines[1].startswith("hint: ")
    assert snapshot(tmp_path) == {"notes.txt": b"mine"}


def test_truncated_data_h5_loses_nothing_else(tmp_path, run_dir):
    import shutil

    copy = tmp_path / run_dir.name
    shutil.copytree(run_dir, copy)
    h5 = copy / "data.h5"
    h5.write_bytes(h5.read_bytes()[: h5.stat().st_size // 3])
    manifest = copy / "manifest.json"
    manifest.write_text(manifest.read_text().replace('"completed"', '"interrupted"'))
    before = snapshot(copy)
    for args in (("plot", copy), ("compare", copy, run_dir), ("train", "--resume", copy)):
        res = cli(*args)
        assert res.exit_code == 2, (args, res.output)
        lines = error_lines(res)
        assert lines[0].startswith("error: ") and "data.h5" in lines[0], lines
        assert "Traceback" not in res.stderr
    assert snapshot(copy) == before


def test_resume_of_a_completed_run_is_refused(run_dir):
    before = snapshot(run_dir)
    res = cli("train", "--resume", run_dir)
    assert res.exit_code == 2 and "already completed" in error_lines(res)[0]
    assert snapshot(run_dir) == before


def test_resume_takes_no_task(run_dir):
    res = cli("train", TASKS / "pick_place.yaml", "--resume", run_dir)
    assert res.exit_code == 2 and "--resume" in error_lines(res)[0]


def test_compare_rejects_mixed_arguments(run_dir):
    res = cli("compare", "sarsa", str(run_dir))
    assert res.exit_code == 2 and "not both" in error_lines(res)[0]


def test_compare_unknown_learner_is_named_as_typed(tmp_path):
    res = cli("compare", "sarsa", "tdlearn", "--task", TASKS / "pick_place.yaml",
              "--runs-dir", tmp_path)
    assert res.exit_code == 2 and "unknown learner 'tdlearn'" in error_lines(res)[0]
    assert "did you mean 'tlearn'?" in res.stderr
    assert list(tmp_path.iterdir()) == []


def test_debug_shows_the_traceback(tmp_path):
    res = cli("--debug", "plot", tmp_path / "missing")
    assert res.exit_code == 2 and "Traceback" in res.stderr


def test_failed_run_exits_1_and_keeps_its_directory(tmp_path, monkeypatch):
    from dftseq.learn import engine

    def boom(self, n):
        if self.transitions_done >= 200:
            raise RuntimeError("engine exploded")
        return original(self, n)

    original = engine.TrialBatch.advance
    monkeypatch.setattr(engine.TrialBatch, "advance", boom)
    res = cli("train", TASKS / "pick_place.yaml", *SMALL, "--runs-dir", tmp_path)
    assert res.exit_code == 1
    assert any(line.startswith("error: run failed: RuntimeError: engine exploded")
               for line in error_lines(res))
    run = Path(res.stdout.strip().splitlines()[-1])
    m = json.loads((run / "manifest.json").read_text())
    assert m["status"] == "failed" and m["error"]["type"] == "RuntimeError"
    assert cli("plot", run).exit_code == 0  # the checkpoints before the failure are kept


def test_ls_of_missing_dir(tmp_path):
    res = cli("ls", tmp_path / "none")
    assert res.exit_code == 2 and "no such directory" in error_lines(res)[0]


@pytest.mark.parametrize(("errno_", "code"), [(errno.EROFS, 2), (errno.EACCES, 2),
                                              (errno.EBADF, 1)])
def test_unwritable_place_is_bad_input_not_internal(tmp_path, monkeypatch, run_dir, errno_,
                                                    code):
    import dftseq.analysis.plots as plots

    def refuse(path, *_):
        raise OSError(errno_, os.strerror(errno_), str(Path(path) / "figures" / "x.png"))

    monkeypatch.setattr(plots, "plot_path", refuse)
    res = cli("plot", run_dir)
    assert res.exit_code == code
    lines = error_lines(res)
    assert lines[0].startswith("error: ") and "Traceback" not in res.stderr
    if code == 2:
        assert "x.png" in lines[0] and lines[1].startswith("hint: ")
    else:
        assert "internal error" in lines[0]


def test_ls_lists_an_unreadable_run_and_rejects_an_unknown_status(tmp_path, run_dir):
    runs = tmp_path / "runs"
    runs.mkdir()
    (runs / "broken").mkdir()
    (runs / "broken" / "manifest.json").write_text("{truncated")
    res = cli("ls", runs)
    assert res.exit_code == 0 and "broken" in res.stdout and "unreadable" in res.stdout
    res = cli("ls", runs, "--status", "complete")
    assert res.exit_code == 2
    lines = error_lines(res)
    assert lines[0].startswith("error: --status complete") and "completed" in lines[1]


@pytest.mark.parametrize(("args", "text"), [
    (["train", "x.yaml", "--trials", "abc"], "Invalid value for '--trials'"),
    (["train", "x.yaml", "--trails", "3"], "No such option: --trails"),
    (["plot"], "Missing argument"),
    (["nosuchcommand"], "No such command"),
])
def test_usage_errors_are_one_error_line_and_a_hint(args, text):
    res = cli(*args)
    assert res.exit_code == 2
    lines = error_lines(res)
    assert len(lines) == 2 and lines[0].startswith("error: ") and text in lines[0]
    assert lines[1].startswith("hint: see `dftseq") and lines[1].endswith("--help`")


def test_ls_of_a_run_directory_lists_that_run(run_dir):
    res = cli("ls", run_dir)
    assert res.exit_code == 0 and run_dir.name in res.stdout and "completed" in res.stdout
