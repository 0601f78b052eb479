"""What every study shares, on known answers: the sweep command a study plans, its cost
line, the generated tasks, ``beyond.md``'s sections and the study driver (with a fake
study and executor: no learning runs)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from dftseq.errors import UserError
from dftseq.study import beyond, core, run, tasks
from dftseq.study.execute import Cost


def ctx(tmp_path: Path, quick: bool = False, **kw) -> core.Context:
    return core.Context(quick=quick, out=tmp_path / "out", sweeps_dir=tmp_path / "sw", **kw)


# ---------------------------------------------------------------- core: Context and plan


def test_context_directories(tmp_path):
    assert ctx(tmp_path).fig_dir == tmp_path / "out" / "beyond"
    assert ctx(tmp_path).study_dir("scaling") == tmp_path / "sw" / "study-scaling"
    assert ctx(tmp_path, True).study_dir("scaling") == tmp_path / "sw" / "study-scaling-quick"
    c = ctx(tmp_path)
    assert (c.workers, c.scheduler, c.seed) == (None, None, 0)


def _record_plan_sweep(monkeypatch) -> list[tuple]:
    calls: list[tuple] = []

    def fake(task, grid, overrides, seed=None, sweeps_dir="sweeps"):
        calls.append((task, grid, overrides, seed, sweeps_dir))
        return SimpleNamespace(jobs=[], path=Path(sweeps_dir))

    monkeypatch.setattr(core, "plan_sweep", fake)
    return calls


def test_plan_passes_grid_sets_and_seed_and_writes_the_command(tmp_path, monkeypatch):
    calls = _record_plan_sweep(monkeypatch)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "t").mkdir()
    c = ctx(tmp_path, seed=7)
    p = core.plan(c, "scaling", tmp_path / "t" / "chain.yaml",
                  {"learner.alpha": [0.05, 0.1], "run.trials": [3]},
                  {"reward.shaping.enabled": True, "log.values": False, "learner.kind": "x y"},
                  {"n": 4})
    sweeps = tmp_path / "sw" / "study-scaling" / "sweeps"
    assert calls == [(Path("t/chain.yaml"), ["learner.alpha=0.05,0.1", "run.trials=3"],
                      ["reward.shaping.enabled=true", "log.values=false", "learner.kind=x y"],
                      7, sweeps)]
    assert p.meta == {"n": 4} and p.cells == []
    assert p.plan.path == sweeps  # the planned sweep itself
    assert p.command == (
        "dftseq sweep t/chain.yaml --grid learner.alpha=0.05,0.1 --grid run.trials=3 "
        "--set reward.shaping.enabled=true --set log.values=false --set 'learner.kind=x y' "
        f"--seed 7 --sweeps-dir {sweeps}")


def test_plan_leaves_the_seed_to_a_grid_that_sweeps_it(tmp_path, monkeypatch):
    calls = _record_plan_sweep(monkeypatch)
    p = core.plan(ctx(tmp_path, seed=7), "failure", Path("/elsewhere/task.yaml"),
                  {"run.seed": [1, 2]}, {}, {})
    assert calls[0][3] is None  # the grid's seeds, not the context's
    assert calls[0][0] == Path("/elsewhere/task.yaml")  # not below cwd: kept as given
    assert "--seed" not in p.command
    assert p.command.endswith(f"--grid run.seed=1,2 --sweeps-dir {calls[0][4]}")


def test_planned_load_reads_its_cells(monkeypatch, tmp_path):
    monkeypatch.setattr(core, "read_cells", lambda plan: ["cell", plan])
    p = core.Planned({}, "the plan", "cmd")
    p.load()
    assert p.cells == ["cell", "the plan"]


def test_text_of_set_values():
    assert core._text(True) == "true" and core._text(False) == "false"
    assert core._text(0) == "0" and core._text(1) == "1"  # ints are not booleans
    assert core._text(0.5) == "0.5" and core._text("a") == "a"


def test_check_out_refuses_a_file(tmp_path):
    core.check_out(tmp_path / "new")  # a new directory is fine
    core.check_out(tmp_path)  # so is an existing one
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(UserError) as e:
        core.check_out(f)
    assert e.value.message == f"--out {f}: not a directory"
    assert e.value.hint == "give a directory; beyond.md and beyond/ are written into it"


# ---------------------------------------------------------------- core: cost


def test_record_cost_appends_runs_and_skips_runs_that_computed_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(core, "utc_now", lambda: "2026-12-21T00:00:00.000Z")
    monkeypatch.setattr(core.os, "getloadavg", lambda: (1.26, 2.0, 3.04))
    c = ctx(tmp_path, workers=2)
    c.study_dir("s").mkdir(parents=True)
    core.record_cost(c, "s", Cost(10.0, 5.0, 0, 3))
    path = c.study_dir("s") / core.COST_FILE
    assert not path.exists()
    core.record_cost(c, "s", Cost(12.34, 56.78, 4, 1))
    core.record_cost(c, "s", Cost(1.06, 2.0, 1, 0))
    runs = json.loads(path.read_text())
    assert runs == [
        {"utc": "2026-12-21T00:00:00.000Z", "wall_s": 12.3, "cpu_s": 56.8, "cells_run": 4,
         "workers": 2, "scheduler": None, "load_average": [1.3, 2.0, 3.0]},
        {"utc": "2026-12-21T00:00:00.000Z", "wall_s": 1.1, "cpu_s": 2.0, "cells_run": 1,
         "workers": 2, "scheduler": None, "load_average": [1.3, 2.0, 3.0]}]
    assert path.read_text() == json.dumps(runs, indent=1) + "\n"  # one space per level


def _manifest(d: Path, duration) -> None:
    d.mkdir(parents=True)
    (d / "manifest.json").write_text(json.dumps({"duration_s": duration}))


def test_cell_seconds_sums_the_manifests(tmp_path):
    c = ctx(tmp_path)
    runs = c.study_dir("s") / "sweeps"
    _manifest(runs / "a" / "runs" / "r1", 1.5)
    _manifest(runs / "a" / "runs" / "r2", None)  # an unfinished cell: 0
    _manifest(runs / "b" / "runs" / "r1", 2.25)
    _manifest(runs / "b" / "other" / "r1", 100.0)  # not a run directory of a sweep
    assert core._cell_seconds(c, "s") == (3.75, 3)


def test_cost_line_from_recorded_runs(tmp_path):
    c = ctx(tmp_path)
    _manifest(c.study_dir("s") / "sweeps" / "a" / "runs" / "r1", 9.0)
    (c.study_dir("s") / core.COST_FILE).write_text(json.dumps([
        {"wall_s": 10.4, "cpu_s": 20.0, "load_average": [1.4, 0, 0]},
        {"wall_s": 5.0, "cpu_s": 2.6, "load_average": [3.6, 0, 0]}]))
    line = core.cost_line(c, Cost(2.6, 0.0, 0, 1), "s")
    assert line == (
        "**Cost.** Computing the 1 cells took 15 s wall and 23 s CPU (this process and its "
        "local workers) in 2 run(s) with load average 1, 4 on the 2 cores at their end (other "
        "jobs shared the machine, so the wall time is inflated; the CPU time is not). This "
        "section was written in 3 s wall (1 cells reused, 0 run). Rerun: `dftseq study s`.")


def test_cost_line_without_recorded_runs_uses_the_manifests(tmp_path):
    c = ctx(tmp_path, quick=True)
    _manifest(c.study_dir("s") / "sweeps" / "a" / "runs" / "r1", 40.4)
    _manifest(c.study_dir("s") / "sweeps" / "a" / "runs" / "r2", 2.0)
    line = core.cost_line(c, Cost(1.0, 0.0, 2, 0), "s")
    assert line == (
        "**Cost.** The 2 cells were computed before the study recorded its cost: their run "
        "durations (manifests) add up to 42 s on the workers, measured while other jobs "
        "loaded the 2 cores (load average ≈ 20), so they overstate the time on idle cores; "
        "CPU time was not recorded for that run. This section was written in 1 s wall "
        "(0 cells reused, 2 run). Rerun: `dftseq study s --quick`.")


# ---------------------------------------------------------------- tasks


def test_chain_names_and_task():
    assert tasks.chain_names(3) == ["s01", "s02", "s03"]
    assert tasks.chain_names(10)[-1] == "s10"
    t = tasks.chain_task(3, distractors=2, p=0.2)
    assert t["name"] == "chain_n3_b5"
    assert t["description"] == ("study scaling: 3-behaviour chain, 2 distractors, correct "
                                "steps fail with 0.2")
    assert t["behaviours"] == ["s01", "s02", "s03", "x1", "x2"]
    assert t["sequence"] == ["s01", "s02", "s03"]
    assert t["failure"] == {"default": 1.0, "timeout": 200, "anywhere": {"s01": 0.2},
                            "from": {"failure": {"s01": 0.2}, "s01": {"s02": 0.2},
                                     "s02": {"s03": 0.2}}}
    assert t["durations"] == {"default": [20, 120]}
    assert t["reward"] == {"final": 100, "shaping": {"enabled": True, "step": 1}}
    assert t["learner"] == {"kind": "tlearn", "alpha": 0.05, "gamma": 0.5, "lambda": 0.95,
                            "trace": "replacing", "ties": "random"}
    assert t["exploration"] == {"epsilon0": 0.999, "decay": 0.9999}
    assert t["run"] == {"trials": 100, "transitions": 20000, "seed": 0, "checkpoint_every": 200}
    assert (t["world"], t["agent"], t["log"]) == ("abstract", "transition", {"values": False})
    assert tasks.chain_task(2)["failure"]["anywhere"] == {"s01": tasks.CHAIN_P} == {"s01": 0.05}
    assert tasks.chain_task(2)["behaviours"] == ["s01", "s02"]


def test_high_failure_task_with_and_without_the_wrong_option():
    t = tasks.high_failure_task(0.7)
    assert t["name"] == "high_failure_p70_wrong"
    assert t["description"] == ("study failure: hard steps fail with 0.7, reliable wrong "
                                "option on")
    f = t["failure"]
    assert f["anywhere"] == {"visual_search": 0.05}
    assert f["from"] == {"failure": {"visual_search": 0.05},
                         "visual_search": {"approach_target": 0.05},
                         "approach_target": {"orient_arm": 0.05}, "orient_arm": {"reach": 0.7},
                         "reach": {"close_gripper": 0.7},
                         "close_gripper": {"approach_deposit": 0.10},
                         "approach_deposit": {"open_gripper": 0.05}}
    assert (f["default"], f["timeout"]) == (1.0, 200)
    assert t["behaviours"] == t["sequence"] == tasks.PICK
    assert t["preconditions"] == {"approach_target": ["visual_search"]}
    assert t["exploration"] == {"epsilon0": 0.999, "decay": 0.99999}
    assert t["run"] == {"trials": 100, "transitions": 150000, "seed": 0,
                        "checkpoint_every": 1000}
    assert t["learner"] == {"kind": "tlearn", "alpha": 0.05, "gamma": 0.5, "lambda": 0.95,
                            "trace": "replacing", "ties": "random"}
    assert t["reward"] == {"final": 100, "shaping": {"enabled": True, "step": 1}}
    assert (t["world"], t["agent"], t["log"]) == ("abstract", "transition", {"values": False})
    assert t["durations"] == {"default": [20, 120]}
    n = tasks.high_failure_task(0.055, wrong_option=False)
    assert n["name"] == "high_failure_p06_nowrong"  # round(5.5) = 6, two digits
    assert n["description"].endswith("reliable wrong option off")
    assert n["failure"]["anywhere"] == {}


def test_task_text_and_write_task(tmp_path):
    data = tasks.chain_task(2)
    text = tasks.task_text(data)
    assert text.startswith("# generated by dftseq.study.tasks: do not edit\n")
    assert "behaviours: [s01, s02]\n" in text  # flow style for the leaves
    path, spec = tasks.write_task(data, tmp_path / "new")
    assert path == tmp_path / "new" / "chain_n2_b2.yaml"
    assert path.read_text(encoding="utf-8") == text
    assert spec.name == "chain_n2_b2" and spec.sequence == ["s01", "s02"]
    stamp = path.stat().st_mtime_ns
    import os
    os.utime(path, ns=(stamp - 10**9, stamp - 10**9))
    tasks.write_task(data, tmp_path / "new")  # the same text: not rewritten
    assert path.stat().st_mtime_ns == stamp - 10**9
    path.write_text("stale", encoding="utf-8")
    tasks.write_task(data, tmp_path / "new")
    assert path.read_text(encoding="utf-8") == text


def test_write_task_validates_before_writing(tmp_path):
    bad = {**tasks.chain_task(2), "sequence": ["s01", "nope"]}
    with pytest.raises(UserError):
        tasks.write_task(bad, tmp_path / "d")
    assert not (tmp_path / "d").exists()


# ---------------------------------------------------------------- beyond.md


def test_write_section_into_a_new_file(tmp_path):
    path = beyond.write_section(tmp_path / "new", "failure", "\n## 2. F\n\n")
    assert path == tmp_path / "new" / "beyond.md"
    names = "`scaling`, `failure`, `landscape`, `remedies`"
    assert path.read_text(encoding="utf-8") == (
        beyond.HEADER.format(names=names) + "\n<!-- study:failure -->\n## 2. F\n"
        "<!-- /study:failure -->\n")
    assert beyond.HEADER.startswith("# Beyond the paper: scaling, where SARSA breaks")


def test_section_and_note_keep_their_spaces_and_letters(tmp_path):
    nested = tmp_path / "a" / "b"
    beyond.write_section(nested, "scaling", "\n    indented X\n")  # parents are created
    path = nested / "beyond.md"
    text = path.read_text(encoding="utf-8")
    assert beyond.sections(text) == {"scaling": "    indented X"}  # only newlines stripped
    text = text.replace("<!-- /study:scaling -->\n", "<!-- /study:scaling -->\n  X marks. \n")
    assert beyond.notes(text) == {"scaling": "  X marks. "}
    path.write_text(text, encoding="utf-8")
    beyond.write_section(nested, "failure", "X first")
    text = path.read_text(encoding="utf-8")
    assert beyond.sections(text)["failure"] == "X first"
    assert beyond.notes(text)["scaling"] == "  X marks. "


def test_sections_follow_the_studies_order_and_unknown_ones_come_last(tmp_path):
    for name in ("zeta", "remedies", "alpha", "scaling"):
        beyond.write_section(tmp_path, name, f"## {name}")
    text = (tmp_path / "beyond.md").read_text(encoding="utf-8")
    starts = [text.index(f"<!-- study:{n} -->") for n in ("scaling", "remedies", "alpha",
                                                            "zeta")]
    assert starts == sorted(starts)
    assert beyond.sections("no markers") == {} == beyond.notes("")


# ---------------------------------------------------------------- the driver


def test_studies_by_name_in_the_order_of_beyond():
    assert list(run.studies()) == list(beyond.ORDER)
    assert run.get("failure").name == "failure"
    with pytest.raises(UserError) as e:
        run.get("nope")
    assert e.value.message == "unknown study 'nope'"
    assert e.value.hint == ("choose one of: scaling, failure, landscape, remedies "
                            "(dftseq study --list)")


def test_finite_and_json():
    x = {1: [1.0, math.inf, (np.float64(-math.inf), np.nan)], "a": np.array([0.5, np.inf]),
         "b": "t", "c": None, "d": 3}
    assert run._finite(x) == {"1": [1.0, None, [None, None]], "a": [0.5, None], "b": "t",
                              "c": None, "d": 3}
    assert run._json(Path("/a/b")) == "/a/b"
    assert run._json(np.arange(2)) == [0, 1]
    assert run._json(object) == str(object)


@dataclass
class FakeStudy:
    name: str = "fake"
    title: str = "Fake"
    summary: str = "a fake study"

    seen: tuple = ()

    def plans(self, c):
        FakeStudy.seen = (c,)
        jobs = [1, 2]
        return [core.Planned({"n": 1}, SimpleNamespace(jobs=jobs, path=Path("p1")), "c1"),
                core.Planned({"n": 2}, SimpleNamespace(jobs=jobs, path=Path("p2")), "c2")]

    def analyse(self, c, planned, cost):
        FakeStudy.seen += (c, cost)
        assert [len(p.cells) for p in planned] == [2, 2]
        c.fig_dir.mkdir(parents=True, exist_ok=True)  # a study saves its figures there
        return core.Section("fake", "## fake\n", [], {"x": math.nan, "p": Path("f")})


def test_run_study_plans_runs_analyses_and_writes(tmp_path, monkeypatch):
    monkeypatch.setattr(run, "studies", lambda: {"fake": FakeStudy()})
    ran: list = []
    cost = Cost(2.04, 3.06, 2, 2)
    monkeypatch.setattr(run, "run_plans", lambda plans, w, s: ran.append((plans, w, s)) or cost)
    monkeypatch.setattr(core, "utc_now", lambda: "T")
    monkeypatch.setattr(core.Planned, "load", lambda self: setattr(self, "cells", [0, 0]))
    logged: list[str] = []
    c = ctx(tmp_path, quick=True, workers=3, scheduler="tcp://h:1")
    c.study_dir("fake").mkdir(parents=True)  # where its sweeps would be
    path = run.run_study("fake", c, logged.append)
    assert FakeStudy.seen == (c, c, cost)
    assert path == c.out / "beyond.md"
    assert "<!-- study:fake -->\n## fake\n<!-- /study:fake -->" in path.read_text()
    assert [p.path for p in ran[0][0]] == [Path("p1"), Path("p2")]
    assert ran[0][1:] == (3, "tcp://h:1")
    assert (c.fig_dir / "fake.json").read_text() == (
        '{\n "study": "fake",\n "quick": true,\n "wall_s": 2.0,\n "cpu_s": 3.1,\n "x": null,\n'
        ' "p": "f"\n}\n')
    assert logged == [f"fake: 2 sweeps, 4 cells under {c.study_dir('fake')}",
                      f"fake: 2 s wall, 3 s CPU -> {path}"]
    (recorded,) = json.loads((c.study_dir("fake") / core.COST_FILE).read_text())
    assert (recorded["cells_run"], recorded["workers"], recorded["scheduler"]) == (
        2, 3, "tcp://h:1")
    run.run_study("fake", c)  # without a log: the same, silently


def test_run_study_with_failed_cells_is_a_user_error(tmp_path, monkeypatch):
    monkeypatch.setattr(run, "studies", lambda: {"fake": FakeStudy()})
    monkeypatch.setattr(run, "run_plans", lambda plans, w, s: Cost(0, 0, 0, 0))
    monkeypatch.setattr(core.Planned, "load", lambda self: setattr(self, "cells", [0]))
    with pytest.raises(UserError) as e:
        run.run_study("fake", ctx(tmp_path))
    assert e.value.message == "2 sweeps of study fake have failed cells (p1, p2...)"
    three = FakeStudy.plans
    monkeypatch.setattr(FakeStudy, "plans", lambda self, c: [
        *three(self, c), core.Planned({}, SimpleNamespace(jobs=[1, 2], path=Path("p3")), "c")])
    with pytest.raises(UserError) as e:
        run.run_study("fake", ctx(tmp_path))
    assert e.value.message == "3 sweeps of study fake have failed cells (p1, p2...)"
    assert e.value.hint == "see their results.json; rerun `dftseq study fake` to retry"
    assert not (tmp_path / "out" / "beyond.md").exists()


def test_run_study_refuses_an_out_that_is_a_file(tmp_path, monkeypatch):
    monkeypatch.setattr(run, "studies", lambda: {"fake": FakeStudy()})
    (tmp_path / "out").write_text("keep")
    with pytest.raises(UserError):
        run.run_study("fake", ctx(tmp_path))
    assert (tmp_path / "out").read_text() == "keep"
