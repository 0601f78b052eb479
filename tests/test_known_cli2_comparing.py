"""Known answers for ``dftseq.cli.comparing``: which learners are accepted and the errors in
the user's words; what a comparison of learners loads, trains (with stand-in runs), writes
into its manifest and returns; how a stopped member run is reported; and what a comparison
of existing runs reads, checks and names."""

from __future__ import annotations

import json
import re
from pathlib import Path
from types import SimpleNamespace

import pytest
from conftest import TASKS

import dftseq.run
from dftseq.cli import comparing
from dftseq.cli.progress import RunProgress
from dftseq.errors import UserError

STAMP = r"\d{8}-\d{6}"


def test_learners_are_the_specs():
    assert comparing.LEARNERS == ("tlearn", "sarsa", "qlambda")
    comparing.check_learners(["sarsa", "tlearn"])
    comparing.check_learners([])


@pytest.mark.parametrize(("names", "message", "hint"), [
    (["tlern"], "unknown learner 'tlern'",
     "did you mean 'tlearn'? (learners: tlearn, sarsa, qlambda)"),
    (["sarsa", "q"], "unknown learner 'q'", "learners: tlearn, sarsa, qlambda")])
def test_unknown_learner_is_named_as_typed(names, message, hint):
    with pytest.raises(UserError) as info:
        comparing.check_learners(names)
    assert (info.value.message, info.value.hint) == (message, hint)


def test_each_learner_once(tmp_path):
    with pytest.raises(UserError) as info:
        comparing.compare_learners(["tlearn", "tlearn"], TASKS / "pick_place.yaml", [],
                                   tmp_path, ["dftseq"], False)
    assert info.value.message == "each learner may be named only once"
    with pytest.raises(UserError) as info:
        comparing.compare_learners(["tlearn", "sars"], TASKS / "pick_place.yaml", [],
                                   tmp_path, ["dftseq"], False)
    assert info.value.message == "unknown learner 'sars'"
    assert not any(tmp_path.iterdir())                        # nothing written


class FakeTrain:
    """``dftseq.run.train`` that makes an empty member directory and ends as told."""

    def __init__(self, statuses):
        self.statuses, self.calls = list(statuses), []

    def __call__(self, loaded, out_dir, **kwargs):
        self.calls.append((loaded, out_dir, kwargs))
        path = out_dir / f"member_{loaded.spec.learner.kind}"
        path.mkdir()
        return SimpleNamespace(path=path, status=self.statuses.pop(0),
                               error={"type": "E", "message": "m"})


@pytest.fixture
def finished(monkeypatch):
    calls = []

    def fake_finish(out_dir, manifest, members):
        calls.append((out_dir, json.loads(json.dumps(manifest)), list(members)))
        return "finished"

    monkeypatch.setattr(comparing, "_finish", fake_finish)
    return calls


def test_compare_learners_trains_each_with_the_same_spec(tmp_path, monkeypatch, finished):
    fake = FakeTrain(["completed", "completed"])
    monkeypatch.setattr(dftseq.run, "train", fake)
    argv = ["dftseq", "compare", "sarsa", "tlearn"]
    result = comparing.compare_learners(["sarsa", "tlearn"], TASKS / "pick_place.yaml",
                                        ["run.trials=3"], tmp_path, argv, False)
    assert result == "finished"
    [out_dir] = tmp_path.iterdir()
    assert re.fullmatch(STAMP + r"_compare_pick_place_sarsa-vs-tlearn_[0-9a-f]{6}", out_dir.name)
    assert [(lt.spec.learner.kind, lt.spec.run.trials, d) for lt, d, _ in fake.calls] == [
        ("sarsa", 3, out_dir), ("tlearn", 3, out_dir)]
    for _, _, kwargs in fake.calls:
        bar = kwargs["progress"]
        assert isinstance(bar, RunProgress) and bar.enabled is False
        assert kwargs["argv"] == argv and kwargs["compile_notice"] == bar.compiling
    assert [kw["progress"].label for _, _, kw in fake.calls] == ["sarsa", "tlearn"]
    [(d, manifest, members)] = finished
    assert d == out_dir and members == [out_dir / "member_sarsa", out_dir / "member_tlearn"]
    assert manifest["runs"] == ["member_sarsa", "member_tlearn"]
    assert (manifest["command"], manifest["task"], manifest["learners"]) == (
        argv, str(TASKS / "pick_place.yaml"), ["sarsa", "tlearn"])
    saved = json.loads((out_dir / "compare.json").read_text())
    assert saved["runs"] == ["member_sarsa", "member_tlearn"] and saved["stats"] is None


def test_compare_learners_shows_progress_when_asked(tmp_path, monkeypatch, finished):
    fake = FakeTrain(["completed"])
    monkeypatch.setattr(dftseq.run, "train", fake)
    comparing.compare_learners(["tlearn"], TASKS / "pick_place.yaml", [], tmp_path, ["d"], True)
    assert fake.calls[0][2]["progress"].enabled is True


@pytest.mark.parametrize(("statuses", "code"), [(["interrupted"], 130), (["failed"], 1),
                                                (["completed", "dead"], 1)])
def test_compare_learners_stops_at_a_run_that_did_not_complete(tmp_path, monkeypatch, finished,
                                                               capsys, statuses, code):
    fake = FakeTrain(statuses)
    monkeypatch.setattr(dftseq.run, "train", fake)
    result = comparing.compare_learners(["tlearn", "sarsa"], TASKS / "pick_place.yaml", [],
                                        tmp_path, ["d"], False)
    [out_dir] = tmp_path.iterdir()
    assert (result.path, result.exit_code, result.tables, result.figures) == (out_dir, code,
                                                                              [], [])
    assert finished == [] and len(fake.calls) == len(statuses)
    saved = json.loads((out_dir / "compare.json").read_text())
    assert saved["runs"] == [f"member_{k}" for k in ("tlearn", "sarsa")][:len(statuses)]
    last = out_dir / f"member_{('tlearn', 'sarsa')[len(statuses) - 1]}"
    err = capsys.readouterr().err.splitlines()
    if code == 130:
        assert err == [f"interrupted: {last} can continue with `dftseq train --resume {last}`"]
    else:
        assert err == ["error: run failed: E: m", f"hint: details in {last / 'manifest.json'}"]


def test_stopped_without_an_error_record(tmp_path, capsys):
    result = comparing._stopped(tmp_path, SimpleNamespace(path=tmp_path / "r", status="failed",
                                                          error=None))
    assert result.exit_code == 1 and result.path == tmp_path
    assert capsys.readouterr().err.splitlines() == [
        "error: run failed: None: None", f"hint: details in {tmp_path / 'r' / 'manifest.json'}"]


def _run(path: Path, task: str, learner: str):
    return SimpleNamespace(path=path, task=task, learner=learner)


def test_compare_existing_reads_checks_and_names(tmp_path, monkeypatch, finished):
    runs = {tmp_path / "a": _run(tmp_path / "a", "pick_place", "tlearn"),
            tmp_path / "b": _run(tmp_path / "b", "chain", "sarsa"),
            tmp_path / "c": _run(tmp_path / "c", "pick_place", "sarsa")}
    for p in runs:
        p.mkdir()
    read, verified, compared = [], [], []

    def fake_read(path, values=True):
        read.append((path, values))
        return runs[path]

    monkeypatch.setattr(comparing, "read_run", fake_read)
    monkeypatch.setattr(comparing, "verify_run", verified.append)
    monkeypatch.setattr(comparing.C, "compare_runs", compared.append)
    out = tmp_path / "out"
    argv = ["dftseq", "compare", "a", "b", "c"]
    assert comparing.compare_existing(list(runs), out, argv) == "finished"
    assert read == [(p, False) for p in runs] and verified == list(runs)
    assert compared == [list(runs.values())]
    [out_dir] = out.iterdir()
    assert re.fullmatch(STAMP + r"_compare_chain\+pick_place_tlearn-vs-sarsa-vs-sarsa_[0-9a-f]{6}",
                        out_dir.name)
    [(d, manifest, members)] = finished
    assert d == out_dir and members == list(runs)
    assert (manifest["command"], manifest["task"], manifest["learners"]) == (
        argv, None, ["tlearn", "sarsa", "sarsa"])
    assert manifest["runs"] == ["../../a", "../../b", "../../c"]
    assert json.loads((out_dir / "compare.json").read_text())["learners"] == [
        "tlearn", "sarsa", "sarsa"]


def test_compare_existing_writes_nothing_for_a_damaged_run(tmp_path, monkeypatch):
    monkeypatch.setattr(comparing, "read_run", lambda p, values=True: _run(p, "t", "x"))

    def damaged(path):
        raise UserError(f"{path}: damaged")

    monkeypatch.setattr(comparing, "verify_run", damaged)
    with pytest.raises(UserError):
        comparing.compare_existing([tmp_path / "a"], tmp_path / "out", ["d"])
    assert not (tmp_path / "out").exists()


def test_finish_writes_the_stats_and_returns_the_tables(tmp_path, monkeypatch):
    members = [tmp_path / "m1", tmp_path / "m2"]
    runs = {p: object() for p in members}
    comparison = SimpleNamespace(to_json=lambda: {"rows": ["r"], "pairs": []})
    seen = {}

    def compare_runs(rs):
        seen["runs"] = rs
        return comparison

    def write_comparison(c, out_dir):
        seen["written"] = (c, out_dir)
        return [out_dir / "fig.png"]

    monkeypatch.setattr(comparing, "read_run", lambda p: runs[p])
    monkeypatch.setattr(comparing.C, "compare_runs", compare_runs)
    monkeypatch.setattr(comparing.C, "write_comparison", write_comparison)
    monkeypatch.setattr(comparing.tables, "comparison_tables", lambda c: [("tables of", c)])
    manifest = {"schema": "dftseq.compare/1", "stats": None}
    result = comparing._finish(tmp_path, manifest, members)
    assert seen == {"runs": [runs[p] for p in members], "written": (comparison, tmp_path)}
    assert (result.path, result.tables, result.figures, result.exit_code) == (
        tmp_path, [("tables of", comparison)], [tmp_path / "fig.png"], 0)
    assert manifest["stats"] == {"rows": ["r"], "pairs": []}
    assert json.loads((tmp_path / "compare.json").read_text()) == manifest


def test_compare_result_defaults(tmp_path):
    r = comparing.CompareResult(tmp_path)
    assert (r.tables, r.figures, r.exit_code) == ([], [], 0)
    assert comparing.CompareResult(tmp_path).tables is not r.tables
