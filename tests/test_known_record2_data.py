"""Known answers for ``dftseq.data``: the bundled task files by name in name order, the
task directory and the URDF, and a zipped resource extracted to a real file."""

from __future__ import annotations

import zipfile
from pathlib import Path

from conftest import ROOT, TASKS

from dftseq import data


def test_task_files_are_the_yaml_files_sorted_by_name():
    files = data.task_files()
    want = sorted(p.name.removesuffix(".yaml") for p in TASKS.iterdir()
                  if p.name.endswith(".yaml"))
    assert list(files) == want and len(want) >= 2
    assert all(files[name].name == f"{name}.yaml" for name in want)
    assert not any(name.endswith(".json") for name in files)  # the schema is no task
    assert (TASKS / "dftseq-task.schema.json").exists()


def test_tasks_dir_and_robot_urdf_are_real_paths():
    assert isinstance(data.tasks_dir(), Path) and data.tasks_dir().is_dir()
    assert (data.tasks_dir() / "pick_place.yaml").is_file()
    urdf = data.robot_urdf()
    assert isinstance(urdf, Path) and urdf.name == "youbot.urdf"
    assert urdf.read_bytes() == (ROOT / "robots" / "youbot.urdf").read_bytes()


def test_as_path_keeps_a_path_and_extracts_a_zipped_file(tmp_path):
    assert data.as_path(tmp_path) is tmp_path
    archive = tmp_path / "a.zip"
    with zipfile.ZipFile(archive, "w") as z:
        z.writestr("pkg/t.yaml", "name: zipped\n")
    resource = zipfile.Path(archive, "pkg/t.yaml")
    path = data.as_path(resource)
    assert isinstance(path, Path) and path != archive
    assert path.read_text() == "name: zipped\n"  # still there after the call returned
