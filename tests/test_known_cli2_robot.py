"""Known answers for ``dftseq.cli.robot``: what ``demo``, ``evaluate`` and ``calibrate`` pass
on (their defaults included) and print, with the physics replaced by stand-ins that record
their arguments, and every cell of the evaluation table."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest
import typer
from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn

from dftseq.cli import robot
from dftseq.cli.console import State


@pytest.fixture(autouse=True)
def _state(monkeypatch):
    monkeypatch.setattr(State, "debug", False)
    monkeypatch.setattr(State, "quiet", False)


def cells(table) -> list[list[str]]:
    return [list(r) for r in zip(*[list(c._cells) for c in table.columns], strict=True)]


class Recorder:
    def __init__(self, result):
        self.result, self.calls = result, []

    def __call__(self, *args, **kwargs):
        self.calls.append((args, kwargs))
        return self.result(*args, **kwargs) if callable(self.result) else self.result


def _patch(monkeypatch, module: str, name: str, result) -> Recorder:
    rec = Recorder(result)
    monkeypatch.setattr(importlib.import_module(module), name, rec)
    return rec


# ------------------------------------------------------------------------- demo

@pytest.mark.parametrize(("video", "mp4", "notes"), [
    (True, True, ["wrote {gif} and demo.mp4"]),
    (True, False, ["wrote {gif}",
                   "no MP4: install imageio-ffmpeg (pip install 'dftseq[video]') or ffmpeg"]),
    (False, True, ["wrote {gif}"]),
    (False, False, ["wrote {gif}"])])
def test_demo_writes_and_says_what(tmp_path, monkeypatch, capsys, video, mp4, notes):
    gif = tmp_path / "demo.gif"
    if mp4:
        gif.with_suffix(".mp4").write_bytes(b"x")
    rec = _patch(monkeypatch, "dftseq.bullet.replay", "demo", gif)
    robot.demo(tmp_path / "run", out=tmp_path / "o", seed=3, video=video, gui=False,
               perturb="push", reset="robot", trial=2)
    assert rec.calls == [((tmp_path / "run",), {"out": tmp_path / "o", "seed": 3,
                                                 "video": video, "perturb": "push",
                                                 "reset": "robot", "trial": 2})]
    captured = capsys.readouterr()
    assert captured.out == f"{gif}\n"
    assert captured.err.splitlines() == [n.format(gif=gif) for n in notes]


def test_demo_defaults(tmp_path, monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    rec = _patch(monkeypatch, "dftseq.bullet.replay", "demo", tmp_path / "d.gif")
    robot.demo(tmp_path)
    assert rec.calls == [((tmp_path,), {"out": None, "seed": 0, "video": True,
                                        "perturb": "none", "reset": None, "trial": 0})]
    assert capsys.readouterr().out == f"{tmp_path / 'd.gif'}\n"


def test_demo_gui_needs_a_display(tmp_path, monkeypatch, capsys):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.setenv("display", ":0")     # the variable's name is upper case
    rec = _patch(monkeypatch, "dftseq.bullet.replay", "gui", True)
    with pytest.raises(typer.Exit) as info:
        robot.demo(tmp_path, gui=True)
    assert info.value.exit_code == 2 and rec.calls == []
    assert capsys.readouterr().err.splitlines() == [
        "error: --gui: no display to open pybullet's window on (DISPLAY is not set)",
        "hint: run `dftseq demo RUN_DIR` without --gui to write the GIF"]


@pytest.mark.parametrize(("deposited", "note"), [(True, "target deposited"),
                                                 (False, "no deposit")])
def test_demo_gui_replays_in_the_window(tmp_path, monkeypatch, capsys, deposited, note):
    monkeypatch.setenv("DISPLAY", ":0")
    rec = _patch(monkeypatch, "dftseq.bullet.replay", "gui", deposited)
    gif = _patch(monkeypatch, "dftseq.bullet.replay", "demo", tmp_path / "x.gif")
    robot.demo(tmp_path, gui=True, seed=5, trial=1)
    assert rec.calls == [((tmp_path,), {"seed": 5, "trial": 1})] and gif.calls == []
    captured = capsys.readouterr()
    assert captured.err == f"{note}\n" and captured.out == ""


# --------------------------------------------------------------------- evaluate

def summary(**extra) -> dict:
    s = {"policy": "learned", "perturb": "push", "episodes": 10, "seed": 4, "max_restarts": 3,
         "trial": 0,
         "deposit": {"count": 7, "of": 10, "rate": 0.7, "ci95": [0.3968, 0.8922]},
         "deposit_without_restart": {"count": 0, "of": 10, "rate": None, "ci95": None},
         "episode_time_s": {"mean": 41.26, "sd": 3.04},
         "failures": {"occurred": 5, "episodes_with_failure": 4,
                      "by_cause": {"lost": 3, "dropped": 2},
                      "recovered": {"count": 1, "of": 4, "rate": 0.25, "ci95": [0.0456, 0.6994]}},
         "restarts": {"total": 6, "max": 2},
         "perturbations_applied": {"push": 9, "drop": 0, "noise": 1},
         "wall_s": 12.6, "cpu_s": 30.4}
    s.update(extra)
    return s


def test_rate_cells():
    assert robot._rate({"rate": None}) == "-"
    assert robot._rate({"count": 7, "of": 10, "rate": 0.7, "ci95": [0.3968, 0.8922]}) == \
        "7/10 = 70 %  [40, 89]"
    assert robot._rate({"count": 0, "of": 3, "rate": 0.0, "ci95": [0.0, 0.5615]}) == \
        "0/3 = 0 %  [0, 56]"


def test_evaluation_table_exactly():
    table = robot.evaluation_table(summary())
    assert table.title == ("evaluate learned policy, perturb push, reset scene, 10 episodes, "
                           "seed 4")
    assert table.show_header is False and table.title_justify == "left"
    assert [c.style for c in table.columns] == ["bold", ""]
    assert cells(table) == [
        ["deposit within 3 restarts [95 % CI]", "7/10 = 70 %  [40, 89]"],
        ["deposit without restart", "-"],
        ["episode time (simulated, mean ± sd)", "41.3 ± 3.0 s"],
        ["failures occurred (episodes)", "5 (4 episodes)"],
        ["failures by cause", "lost 3, dropped 2"],
        ["episodes recovered after a failure", "1/4 = 25 %  [5, 70]"],
        ["restarts (total, max per episode)", "6, 2"],
        ["perturbations applied", "push 9, noise 1"],
        ["wall / CPU time", "13 s / 30 s"]]


def test_evaluation_table_with_the_recovery_split_a_trial_and_nothing_applied():
    rate = {"count": 2, "of": 10, "rate": 0.2, "ci95": [0.0567, 0.5098]}
    s = summary(trial=2, reset="none", deposit_first_try=rate,
                deposit_recovered_without_reset={"count": 1, "of": 10, "rate": 0.1,
                                                 "ci95": [0.0179, 0.4042]},
                deposit_after_reset={"count": 0, "of": 10, "rate": 0.0, "ci95": [0.0, 0.2775]},
                silent={"count": 3}, perturbations_applied={"push": 0})
    s["failures"] = dict(s["failures"], by_cause={})
    del s["failures"]["by_cause"]
    table = robot.evaluation_table(s)
    assert table.title == ("evaluate learned policy (trial 2), perturb push, reset none, "
                           "10 episodes, seed 4")
    rows = cells(table)
    assert rows[2:6] == [["  with no failure", "2/10 = 20 %  [6, 51]"],
                         ["  after failures, no reset", "1/10 = 10 %  [2, 40]"],
                         ["  after a reset", "0/10 = 0 %  [0, 28]"],
                         ["silent failures (no deposit, no CoD)", "3"]]
    assert rows[8] == ["failures by cause", "-"]
    assert rows[11] == ["perturbations applied", "-"] and len(rows) == 13


def test_evaluate_passes_its_options_and_prints_table_then_path(tmp_path, monkeypatch, capsys):
    out_path = tmp_path / "evaluate"

    def fake(*args, progress, **kwargs):
        progress(SimpleNamespace(deposited=True))
        return out_path, summary()

    rec = _patch(monkeypatch, "dftseq.bullet.evaluate", "evaluate", fake)
    robot.evaluate(tmp_path)
    [(args, kwargs)] = rec.calls
    assert args == (tmp_path, 50, "none", 0, False, None, 3)
    assert isinstance(kwargs.pop("progress"), robot.EpisodeProgress)
    assert kwargs == {"reset": None, "trial": 0}
    robot.evaluate(tmp_path, episodes=7, perturb="all", reset="robot", seed=9, scripted=True,
                   max_restarts=1, out_dir=tmp_path / "o", trial=3)
    args, kwargs = rec.calls[1]
    assert args == (tmp_path, 7, "all", 9, True, tmp_path / "o", 1)
    assert kwargs["progress"].bar.tasks[0].total == 7
    assert (kwargs["reset"], kwargs["trial"]) == ("robot", 3)
    captured = capsys.readouterr()
    lines = captured.out.splitlines()
    assert lines[:2] == ["evaluate learned policy, perturb push, reset scene, 10",  # rich
                         "episodes, seed 4"]                   # wraps a title to the table
    assert lines[-1] == str(out_path) and lines.count(str(out_path)) == 2
    assert captured.err.splitlines() == [f"wrote {out_path}", f"wrote {out_path}"]


def test_episode_progress_counts_deposits(monkeypatch):
    bar = robot.EpisodeProgress(5)
    assert bar.bar.disable is True                           # stderr is no terminal here
    assert [c.text_format for c in bar.bar.columns if isinstance(c, TextColumn)] == [
        "[bold]evaluate", "deposits [bold]{task.fields[dep]}"]
    assert bar.bar.columns[1].bar_width == 24
    assert [type(c) for c in bar.bar.columns] == [TextColumn, BarColumn, MofNCompleteColumn,
                                                  TimeElapsedColumn, TextColumn]
    assert bar.bar.console.file is sys.stderr
    [task] = bar.bar.tasks
    assert (task.description, task.total, task.completed, task.fields) == ("evaluate", 5, 0,
                                                                           {"dep": 0})
    with bar:
        for deposited in (True, False, True):
            bar(SimpleNamespace(deposited=deposited))
    assert bar.deposits == 2
    [task] = bar.bar.tasks
    assert (task.completed, task.fields) == (3, {"dep": 2})


def test_episode_progress_is_drawn_on_a_terminal_unless_quiet(monkeypatch):
    from rich.console import Console

    monkeypatch.setattr(robot, "err", lambda: Console(force_terminal=True))
    assert robot.EpisodeProgress(1).bar.disable is False
    monkeypatch.setattr(State, "quiet", True)
    assert robot.EpisodeProgress(1).bar.disable is True


# -------------------------------------------------------------------- calibrate

def test_calibrate_writes_beside_the_task_by_default(tmp_path, monkeypatch, capsys):
    task = tmp_path / "pick.yaml"
    written = tmp_path / "written.yaml"
    rec = _patch(monkeypatch, "dftseq.bullet.calibration", "calibrate", written)
    robot.calibrate(task)
    assert rec.calls == [((task, 4, tmp_path / "pick_calibrated.yaml"), {"seed": 0})]
    captured = capsys.readouterr()
    assert captured.err == f"wrote {written}\n" and captured.out == f"{written}\n"
    robot.calibrate(task, attempts=2, out=tmp_path / "m.yaml", seed=7)
    assert rec.calls[1] == ((task, 2, tmp_path / "m.yaml"), {"seed": 7})


def test_calibrate_never_overwrites_without_force(tmp_path, monkeypatch, capsys):
    task = tmp_path / "pick.yaml"
    existing = tmp_path / "pick_calibrated.yaml"
    existing.write_text("keep")
    rec = _patch(monkeypatch, "dftseq.bullet.calibration", "calibrate", existing)
    with pytest.raises(typer.Exit) as info:
        robot.calibrate(task)
    assert info.value.exit_code == 2 and rec.calls == []
    assert capsys.readouterr().err.splitlines() == [
        f"error: {existing} exists", "hint: pass --out elsewhere, or --force to replace it"]
    robot.calibrate(task, force=True)
    assert len(rec.calls) == 1


def test_register_adds_the_three_commands():
    app = typer.Typer()
    robot.register(app)
    assert [(c.name, c.epilog, c.callback) for c in app.registered_commands] == [
        ("demo", robot.DEMO_EPILOG, robot.demo), ("evaluate", robot.EVALUATE_EPILOG,
                                                  robot.evaluate),
        ("calibrate", robot.CALIBRATE_EPILOG, robot.calibrate)]
    assert Path(robot.__file__).name == "robot.py"
