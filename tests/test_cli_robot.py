"""The youBot commands' argument handling (physics itself is tested in test_bullet_*)."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from dftseq.cli.main import app

ROOT = Path(__file__).resolve().parents[1]


def test_demo_on_a_non_run_directory_is_bad_input(tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["demo", str(tmp_path)])
    assert result.exit_code == 2
    assert "not a run directory" in result.output


def test_calibrate_never_overwrites_without_force(tmp_path: Path) -> None:
    target = tmp_path / "mine.yaml"
    target.write_text("keep me\n")
    result = CliRunner().invoke(
        app, ["calibrate", str(ROOT / "tasks/pick_place_bullet.yaml"), "--out", str(target)]
    )
    assert result.exit_code == 2
    assert "exists" in result.output and "--force" in result.output
    assert target.read_text() == "keep me\n"


def test_robot_commands_have_help_with_examples() -> None:
    for command in ("demo", "calibrate"):
        result = CliRunner().invoke(app, [command, "--help"])
        assert result.exit_code == 0 and "Examples" in result.output


def test_init_from_is_only_for_the_youbot_world(tmp_path: Path) -> None:
    result = CliRunner().invoke(
        app,
        ["train", str(ROOT / "tasks/pick_place.yaml"), "--init-from", str(tmp_path),
         "--runs-dir", str(tmp_path / "runs")],
    )
    assert result.exit_code == 2 and "world: bullet" in result.output
    assert not (tmp_path / "runs").exists()


def test_reset_is_for_the_youbot_world_and_a_bad_one_is_named_as_typed(tmp_path: Path) -> None:
    runs = tmp_path / "runs"
    result = CliRunner().invoke(app, ["train", str(ROOT / "tasks/pick_place.yaml"), "--reset",
                                      "none", "--runs-dir", str(runs)])
    assert result.exit_code == 2 and "--reset applies to tasks with world: bullet" in result.output
    result = CliRunner().invoke(app, ["train", str(ROOT / "tasks/pick_place_bullet.yaml"),
                                      "--reset", "nne", "--runs-dir", str(runs)])
    assert result.exit_code == 2 and "--reset nne" in result.output
    assert "did you mean 'none'?" in result.output and not runs.exists()
    result = CliRunner().invoke(app, ["evaluate", str(ROOT / "tasks/pick_place_bullet.yaml"),
                                      "--scripted", "--reset", "half", "--out", str(runs)])
    assert result.exit_code == 2 and "--reset 'half'" in result.output and not runs.exists()
