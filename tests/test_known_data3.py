"""Known answers for ``dftseq.data`` on a zipped package (mutmut survivors): a wheel's data
may sit in a zip file, whose resources are not paths; they are extracted to real files
and listed by name."""

from __future__ import annotations

import zipfile

from dftseq import data


def _zipped(tmp_path) -> zipfile.Path:
    archive = tmp_path / "pkg.zip"
    with zipfile.ZipFile(archive, "w") as z:
        z.writestr("tasks/b.yaml", "name: b\n")
        z.writestr("tasks/a.yaml", "name: a\n")
        z.writestr("tasks/notes.txt", "not a task\n")
    return zipfile.Path(archive)


def test_a_zipped_resource_is_extracted_to_a_real_file(tmp_path):
    resource = _zipped(tmp_path) / "tasks" / "a.yaml"
    path = data.as_path(resource)
    assert path.is_file() and path.read_text() == "name: a\n"
    assert data.as_path(tmp_path) is tmp_path                 # a path is its own path


def test_zipped_task_files_are_listed_by_name(tmp_path, monkeypatch):
    monkeypatch.setattr(data, "_root", lambda: _zipped(tmp_path))
    found = data.task_files()
    assert list(found) == ["a", "b"]
    assert [t.read_text() for t in found.values()] == ["name: a\n", "name: b\n"]
