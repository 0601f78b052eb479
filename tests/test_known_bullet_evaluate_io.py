"""``dftseq evaluate`` without physics: ``evaluate()`` with the episode runner replaced by
hand-made episodes, so the summary, ``events.h5`` (value by value), the result directory and
the subject's policy can be checked against what the episodes say."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from dftseq.bullet import evaluate as ev
from dftseq.bullet import perturb as pt
from dftseq.bullet.attempt import CAUSES
from dftseq.errors import UserError
from dftseq.spec import load_task
from dftseq.worlds.abstract.dynamics import SUCCESS

ROOT = Path(__file__).resolve().parents[1]
TASK = ROOT / "tasks/pick_place_bullet.yaml"
SPEC = load_task(TASK).spec
N = len(SPEC.behaviours)


def _episodes() -> list[ev.Episode]:
    a0 = [(0, 1, 0, N, 0, 0, SUCCESS, 0, 40), (0, 2, 0, 0, 1, 1, SUCCESS, 40, 90)]
    a1 = [(1, 1, 0, N, 0, N, 1, 0, 200), (1, 2, 1, N, 0, 0, SUCCESS, 200, 260)]
    return [
        ev.Episode(0, deposited=True, transitions=2, ticks=90, wall_s=1.25, attempts=a0,
                   causes=["", ""], perturbed=[pt.Perturbed("push", 12, 0.05, -0.02)]),
        ev.Episode(1, failures=1, restarts=1, transitions=2, ticks=260, wall_s=2.5,
                   attempts=a1, causes=["timer", ""],
                   perturbed=[pt.Perturbed("drop", 70, 0.0, 0.3),
                              pt.Perturbed("slip", 99, 0.1, 0.0)]),
    ]


@pytest.fixture
def stubbed(monkeypatch):
    """Replace the physics episode by the hand-made ones; record what it was asked."""
    asked = []
    made = _episodes()

    def run(spec, policy, i, seeds, kinds, max_restarts, *a, **k):
        asked.append((spec.bullet.reset, policy.label, i, kinds, max_restarts,
                      seeds.generate_state(1).tolist()))
        return made[i]

    monkeypatch.setattr(ev, "run_episode", run)
    return asked


def test_evaluate_writes_the_summary_of_its_episodes(tmp_path, stubbed):
    seen = []
    final, s = ev.evaluate(TASK, episodes=2, perturb="push", seed=5, scripted=True,
                           out=tmp_path, max_restarts=4, progress=seen.append,
                           reset="none")
    assert [e.index for e in seen] == [0, 1]
    assert [a[:5] for a in stubbed] == [("none", "scripted", 0, ("push",), 4),
                                       ("none", "scripted", 1, ("push",), 4)]
    streams = [s_.generate_state(1).tolist() for s_ in ev.episode_seeds(5, 2)]
    assert [a[5] for a in stubbed] == streams
    assert final.parent == tmp_path and final.name.endswith("_seed5_push_scripted")
    on_disk = json.loads((final / "summary.json").read_text())
    assert on_disk == json.loads(json.dumps(s))
    tick = SPEC.bullet.substeps / SPEC.bullet.physics_hz
    assert s["source"] == str(TASK) and s["policy"] == "scripted" and "trial" not in s
    assert (s["perturb"], s["reset"], s["sensed_deposit"]) == ("push", "none", True)
    assert (s["seed"], s["episodes"], s["max_restarts"]) == (5, 2, 4)
    assert s["max_transitions"] == ev.MAX_TRANSITIONS
    assert s["deposit"]["count"] == 1 and s["failures"]["occurred"] == 1
    assert s["episode_time_s"]["mean"] == pytest.approx(175 * tick)
    assert 0.0 <= s["cpu_s"] < 60.0
    assert not list(tmp_path.glob(".tmp-*"))  # assembled, then renamed into place


def test_events_file_holds_every_episode_attempt_and_perturbation(tmp_path, stubbed):
    final, _ = ev.evaluate(TASK, episodes=2, perturb="all", seed=1, scripted=True,
                           out=tmp_path)
    eps = _episodes()
    with h5py.File(final / "events.h5") as f:
        assert [str(b) for b in f.attrs["behaviours"]] == list(SPEC.behaviours)
        assert [str(b) for b in f.attrs["states"]] == [*SPEC.behaviours, "failure"]
        assert [str(c) for c in f.attrs["causes"]] == list(CAUSES)
        assert [str(k) for k in f.attrs["perturbation_kinds"]] == list(pt.KINDS)
        assert [str(o) for o in f.attrs["outcomes"]] == ["success", "timer", "precondition"]
        assert f.attrs["tick_s"] == SPEC.bullet.substeps / SPEC.bullet.physics_hz
        g = f["episodes"]
        assert g["index"][:].tolist() == [0, 1] and g["index"].dtype == np.int64
        assert g["deposited"][:].tolist() == [True, False]
        assert g["failures"][:].tolist() == [0, 1] and g["restarts"][:].tolist() == [0, 1]
        assert g["transitions"][:].tolist() == [2, 2] and g["ticks"][:].tolist() == [90, 260]
        assert g["wall_s"][:].tolist() == [1.25, 2.5]
        att = np.array([a for e in eps for a in e.attempts])
        for i, col in enumerate(ev.ATTEMPT_COLUMNS):
            assert f[f"attempts/{col}"][:].tolist() == att[:, i].tolist(), col
        assert f["attempts/cause"][:].tolist() == [0, 0, CAUSES.index("timer"), 0]
        p = f["perturbations"]
        assert p["episode"][:].tolist() == [0, 1, 1]
        assert p["kind"][:].tolist() == [pt.KINDS.index(k) for k in ("push", "drop", "slip")]
        assert p["tick"][:].tolist() == [12, 70, 99]
        assert p["dx"][:].tolist() == [0.05, 0.0, 0.1]
        assert p["dy"][:].tolist() == [-0.02, 0.3, 0.0]
        assert all(p[k].dtype == np.int64 for k in ("episode", "kind", "tick"))


def test_events_of_episodes_without_attempts_or_perturbations(tmp_path):
    path = tmp_path / "e.h5"
    ev.write_events(path, [ev.Episode(0)], SPEC, 0.1)
    with h5py.File(path) as f:
        assert f["attempts/episode"].shape == (0,) and f["attempts/cause"].shape == (0,)
        assert f["perturbations/tick"].shape == (0,) and f["perturbations/dx"].shape == (0,)
        assert f["episodes/deposited"][:].tolist() == [False]


def test_result_dir_counts_up_past_taken_names(tmp_path, monkeypatch):
    monkeypatch.setattr(ev.time, "strftime", lambda fmt, t=None: "20260101-000000")
    first = ev.result_dir(tmp_path, 3, "none", "greedy")
    assert first == tmp_path / "20260101-000000_seed3_none"
    first.mkdir()
    second = ev.result_dir(tmp_path, 3, "none", "greedy")
    assert second.name == "20260101-000000_seed3_none-2"
    second.mkdir()
    assert ev.result_dir(tmp_path, 3, "none", "greedy").name == "20260101-000000_seed3_none-3"
    assert ev.result_dir(tmp_path, 3, "none", "scripted").name == \
        "20260101-000000_seed3_none_scripted"


def test_load_subject_of_a_task_file_and_a_bundled_name():
    s = ev.load_subject(TASK, scripted=True)
    assert s.spec == SPEC and s.source == TASK and s.out == Path("evaluate")
    assert isinstance(s.policy, ev.Scripted)
    assert s.policy.sequence == [SPEC.behaviours.index(b) for b in SPEC.sequence]
    by_name = ev.load_subject("pick_place_bullet", scripted=True)
    assert by_name.spec == SPEC


def _run_dir(tmp_path: Path, values: np.ndarray) -> Path:
    run = tmp_path / "run"
    run.mkdir()
    (run / "spec.resolved.yaml").write_text(TASK.read_text())
    (run / "manifest.json").write_text("{}")
    np.save(run / "values.npy", values)
    return run


def test_load_subject_of_a_run_directory_takes_its_trials_greedy_policy(tmp_path,
                                                                        monkeypatch):
    values = np.zeros((2, N + 1, N))
    values[1, N, 3] = 1.0  # trial 1 starts with behaviour 3
    run = _run_dir(tmp_path, values)
    from dftseq.bullet import runner

    monkeypatch.setattr(runner, "load_values", lambda path: values)
    s = ev.load_subject(run, scripted=False, trial=1)
    assert s.out == run / "evaluate" and s.source == run
    assert isinstance(s.policy, ev.Greedy) and s.policy.choose(N, 0) == 3
    assert ev.load_subject(run, scripted=False, trial=0).policy.choose(N, 0) == 0
    scripted = ev.load_subject(run, scripted=True)
    assert isinstance(scripted.policy, ev.Scripted) and scripted.out == run / "evaluate"


def test_greedy_ignores_columns_past_the_behaviours_and_takes_the_lowest_tie():
    g = ev.Greedy(np.array([[0.0, 2.0, 2.0, 9.0]]), 3)
    assert g.values.shape == (1, 3) and g.choose(0, 5) == 1


@pytest.mark.parametrize(("make", "message"), [
    (lambda p: p / "nothing", "no such run directory or task file"),
    (lambda p: p, "not a run directory (no manifest.json and spec.resolved.yaml)"),
])
def test_load_subject_errors(tmp_path, make, message):
    with pytest.raises(UserError) as e:
        ev.load_subject(make(tmp_path), scripted=False)
    assert message in str(e.value)


def test_load_subject_refuses_a_task_file_without_scripted_and_a_non_physics_task():
    with pytest.raises(UserError) as e:
        ev.load_subject(TASK, scripted=False)
    assert "a task file has no learned policy" in str(e.value)
    assert e.value.hint == ("evaluate a run directory, or pass --scripted for the task's "
                            "sequence")
    with pytest.raises(UserError) as e:
        ev.load_subject(ROOT / "tasks/pick_place.yaml", scripted=True)
    assert "not a physics run (world: abstract)" in str(e.value)
    assert e.value.hint == ("dftseq evaluate runs the youBot world: a run or task with "
                            "world: bullet")


def test_check_request_episodes_and_kinds():
    assert ev.check_request(1, "push") == ("push",)
    assert set(ev.check_request(3, "all")) == set(pt.KINDS)
    with pytest.raises(UserError) as e:
        ev.check_request(0, "none")
    assert str(e.value) == "--episodes 0: need at least 1 episode"


def test_with_reset_and_check_reset():
    assert ev.with_reset(SPEC, None) is SPEC and ev.with_reset(SPEC, "scene") is SPEC
    robot = ev.with_reset(SPEC, "robot")
    assert robot.bullet.reset == "robot" and SPEC.bullet.reset == "scene"
    assert robot.bullet.model_dump(exclude={"reset"}) == SPEC.bullet.model_dump(
        exclude={"reset"})
    with pytest.raises(UserError) as e:
        ev.with_reset(SPEC, "everything")
    assert "--reset 'everything': unknown reset" in str(e.value)
    assert e.value.hint == "choose one of: scene, robot, none"
    ev.check_reset(None)


def test_result_dir_is_stamped_in_utc(tmp_path, monkeypatch):
    import datetime as dt
    import re
    import time

    monkeypatch.setenv("TZ", "Asia/Kolkata")  # UTC + 5:30: local time is not UTC
    time.tzset()
    try:
        name = ev.result_dir(tmp_path, 3, "none", "greedy").name
    finally:
        monkeypatch.delenv("TZ")
        time.tzset()
    m = re.fullmatch(r"(\d{8}-\d{6})_seed3_none", name)
    assert m, name
    stamp = dt.datetime.strptime(m.group(1), "%Y%m%d-%H%M%S").replace(tzinfo=dt.UTC)
    assert abs((dt.datetime.now(dt.UTC) - stamp).total_seconds()) < 60


def test_write_results_makes_missing_parents(tmp_path):
    summary = {"seed": 2, "perturb": "none", "policy": "scripted"}
    final = ev.write_results(tmp_path / "a" / "b", summary, [ev.Episode(0)], SPEC, 0.1)
    assert final.parent == tmp_path / "a" / "b" and (final / "events.h5").is_file()
    assert json.loads((final / "summary.json").read_text()) == summary


def test_a_run_directory_needs_both_its_manifest_and_its_resolved_spec(tmp_path):
    for present in ("spec.resolved.yaml", "manifest.json"):
        run = tmp_path / present.split(".")[0]
        run.mkdir()
        (run / present).write_text("{}")
        with pytest.raises(UserError) as e:
            ev.load_subject(run, scripted=True)
        assert "not a run directory" in str(e.value)
