"""``dftseq evaluate``: bad input, the summary's figures, crash-safe results, end to end."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
from scipy.stats import binomtest
from typer.testing import CliRunner

from dftseq.bullet import perturb as pt
from dftseq.bullet.evaluate import (
    Episode,
    Scripted,
    episode_seeds,
    rate,
    result_dir,
    run_episode,
    summarise,
    write_results,
)
from dftseq.cli.main import app

ROOT = Path(__file__).resolve().parents[1]
BULLET_TASK = ROOT / "tasks/pick_place_bullet.yaml"


def invoke(*args: str):
    return CliRunner().invoke(app, ["evaluate", *args])


def correct_values(n: int = 7) -> np.ndarray:
    """T(lambda) values whose greedy policy is the sequence 0, 1, ..., n-1."""
    v = np.zeros((n + 1, n + 1))
    v[n, 0] = 1.0
    for i in range(n - 1):
        v[i, i + 1] = 1.0
    return v


@pytest.fixture
def abstract_run(tmp_path: Path) -> Path:
    """The files of a run directory that tell its world (an abstract task)."""
    run = tmp_path / "run"
    run.mkdir()
    (run / "spec.resolved.yaml").write_text((ROOT / "tasks/pick_place.yaml").read_text())
    (run / "manifest.json").write_text("{}\n")
    return run


@pytest.fixture(scope="module")
def physics_run(tmp_path_factory) -> Path:
    """A physics run (2 transitions) whose final values hold the correct greedy policy."""
    tmp = tmp_path_factory.mktemp("physics")
    np.save(tmp / "v.npy", correct_values())
    r = CliRunner().invoke(app, ["-q", "train", str(BULLET_TASK), "--transitions", "2",
                                 "--init-from", str(tmp / "v.npy"), "--set",
                                 "exploration.epsilon0=0", "--runs-dir", str(tmp / "runs")])
    assert r.exit_code == 0, r.output
    return Path(r.output.strip().splitlines()[-1])


# ----- bad input: one error line, exit 2, nothing written ---------------------------------
def assert_bad(result, words: str) -> None:
    assert result.exit_code == 2, result.output
    lines = [x for x in result.output.splitlines() if x.startswith("error:")]
    assert len(lines) == 1 and words in lines[0], result.output


def test_missing_run_is_bad_input(tmp_path: Path) -> None:
    assert_bad(invoke(str(tmp_path / "nope")), "no such run directory")


def test_directory_that_is_not_a_run_is_bad_input(tmp_path: Path) -> None:
    assert_bad(invoke(str(tmp_path)), "not a run directory")
    assert list(tmp_path.iterdir()) == []


def test_non_physics_run_is_bad_input_and_writes_nothing(abstract_run: Path) -> None:
    before = sorted(p.name for p in abstract_run.iterdir())
    assert_bad(invoke(str(abstract_run)), "not a physics run (world: abstract)")
    assert sorted(p.name for p in abstract_run.iterdir()) == before


def test_zero_episodes_and_unknown_perturbation_are_bad_input(tmp_path: Path) -> None:
    out = tmp_path / "out"
    assert_bad(invoke(str(BULLET_TASK), "--scripted", "--episodes", "0", "--out", str(out)),
               "--episodes 0")
    assert_bad(invoke(str(BULLET_TASK), "--scripted", "--perturb", "shove", "--out",
                      str(out)), "unknown perturbation")
    assert not out.exists()


def test_task_file_needs_scripted(tmp_path: Path) -> None:
    assert_bad(invoke(str(BULLET_TASK), "--out", str(tmp_path / "o")), "no learned policy")


# ----- figures ----------------------------------------------------------------------------
def test_rates_are_wilson_intervals() -> None:
    r = rate(45, 50)
    ci = binomtest(45, 50).proportion_ci(method="wilson")
    assert r["rate"] == 0.9 and r["ci95"] == pytest.approx([ci.low, ci.high])
    assert r["ci95"][0] == pytest.approx(0.7864, abs=1e-4)  # the Wilson score bound
    assert rate(0, 0)["rate"] is None


def test_summary_counts_failures_recoveries_and_restarts() -> None:
    eps = [Episode(0, deposited=True, ticks=300),
           Episode(1, deposited=True, failures=2, restarts=2, ticks=900,
                   causes=["", "grip lost", "timer", ""],
                   perturbed=[pt.Perturbed("push", 40, 0.1, 0.0)]),
           Episode(2, deposited=False, failures=4, restarts=3, ticks=1500,
                   perturbed=[pt.Perturbed("drop", 90, 0.3, 0.1)])]
    s = summarise(eps, tick_dt=0.1)
    assert s["deposit"]["count"] == 2 and s["deposit_without_restart"]["count"] == 1
    assert s["failures"]["occurred"] == 6 and s["failures"]["episodes_with_failure"] == 2
    assert s["failures"]["by_cause"] == {"grip lost": 1, "timer": 1}
    assert s["failures"]["recovered"]["count"] == 1 and s["failures"]["recovered"]["of"] == 2
    assert s["restarts"] == {"total": 5, "mean": pytest.approx(5 / 3), "max": 3}
    assert s["episode_time_s"]["mean"] == pytest.approx(90.0)
    assert s["episode_time_s"]["mean_deposited"] == pytest.approx(60.0)
    assert s["perturbations_applied"] == {"push": 1, "drop": 1, "noise": 0, "container": 0,
                                          "slip": 0, "blackout": 0, "distractor": 0,
                                          "floor": 0}


def test_scripted_policy_follows_progress_and_restarts_after_failure() -> None:
    p = Scripted([3, 1, 2])
    assert [p.choose(0, k) for k in range(3)] == [3, 1, 2]
    assert p.choose(9, 0) == 3  # the failure state: progress is 0 again


def test_episode_streams_do_not_depend_on_the_number_of_episodes() -> None:
    a, b = episode_seeds(7, 3), episode_seeds(7, 50)
    assert [s.generate_state(2).tolist() for s in a] == \
        [s.generate_state(2).tolist() for s in b[:3]]


def test_results_never_replace_an_older_evaluation(tmp_path: Path) -> None:
    from dftseq.spec.model import TaskSpec

    spec = TaskSpec(name="t", world="bullet", behaviours=["reach"], sequence=["reach"])
    summary = {"seed": 1, "perturb": "push", "policy": "greedy", **summarise(
        [Episode(0, deposited=True, attempts=[(0, 1, 0, 1, 0, 0, 0, 5)])], 0.1)}
    first = write_results(tmp_path, summary, [Episode(0, deposited=True)], spec, 0.1)
    second = write_results(tmp_path, summary, [Episode(0)], spec, 0.1)
    assert first != second
    assert first.name.endswith("_seed1_push") and "_seed1_push" in second.name
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([first.name, second.name])
    with h5py.File(first / "events.h5") as f:
        assert f["episodes/deposited"][:].tolist() == [True]
    assert result_dir(tmp_path, 1, "push", "greedy") not in (first, second)


# ----- end to end (physics) ---------------------------------------------------------------
def test_trial_values_picks_one_trial_and_names_trial_when_there_is_none() -> None:
    from dftseq.bullet.runner import trial_values
    from dftseq.errors import UserError

    values = np.arange(3 * 2 * 4, dtype=float).reshape(3, 2, 4)
    assert np.array_equal(trial_values(values, 2, "r"), values[2])
    assert np.array_equal(trial_values(values[1], 0, "r"), values[1])  # one (S, B) table
    for bad, n in ((values, 3), (values[0], 1)):
        with pytest.raises(UserError) as e:
            trial_values(bad, n, "runs/x")
        assert str(e.value) == f"--trial {n}: runs/x has {n} trial{'s' if n > 1 else ''}"


@pytest.mark.slow
def test_a_trial_the_run_does_not_have_is_bad_input_for_evaluate_and_demo(
        physics_run: Path) -> None:
    before = sorted(p.name for p in physics_run.iterdir())
    assert_bad(invoke(str(physics_run), "--trial", "1", "--out", str(physics_run / "e1")),
               "--trial 1: ")
    r = CliRunner().invoke(app, ["demo", str(physics_run), "--trial", "1", "--no-video",
                                 "--out", str(physics_run / "d1")])
    assert_bad(r, "--trial 1: ")
    assert sorted(p.name for p in physics_run.iterdir()) == before  # nothing written


@pytest.mark.slow
def test_evaluate_a_physics_run_end_to_end(physics_run: Path) -> None:
    r = invoke(str(physics_run), "--episodes", "2", "--seed", "4")
    assert r.exit_code == 0, r.output
    path = Path(r.output.strip().splitlines()[-1])
    assert path.parent == physics_run / "evaluate"
    assert "deposit within 3 restarts" in r.output
    s = json.loads((path / "summary.json").read_text())
    assert s["policy"] == "greedy" and s["episodes"] == 2 and s["perturb"] == "none"
    with h5py.File(path / "events.h5") as f:
        dep = f["episodes/deposited"][:]
        att = {k: f[f"attempts/{k}"][:]
               for k in ("episode", "behaviour", "outcome", "state", "cause")}
        names = [str(n) for n in f.attrs["behaviours"]]
        causes = [str(c) for c in f.attrs["causes"]]
    assert s["deposit"]["count"] == int(dep.sum())
    assert s["failures"]["occurred"] == int(np.sum(att["outcome"] != 0))
    assert np.array_equal(att["cause"] == 0, att["outcome"] == 0)  # a cause iff it failed
    assert sum(s["failures"]["by_cause"].values()) == s["failures"]["occurred"]
    assert set(s["failures"]["by_cause"]) <= set(causes)
    for e in range(2):  # the greedy policy of the correct values: the sequence, in order
        mine = att["behaviour"][att["episode"] == e]
        if dep[e] and not np.any(att["outcome"][att["episode"] == e]):
            assert [names[b] for b in mine] == names
    # episode 0 again on its own: the same attempts (one seed stream per episode)
    from dftseq.bullet.evaluate import load_subject
    from dftseq.spec import load_task

    subject = load_subject(physics_run, scripted=False)
    again = run_episode(load_task(physics_run / "spec.resolved.yaml").spec, subject.policy, 0,
                        episode_seeds(4, 2)[0], ())
    first = np.array(again.attempts)
    assert np.array_equal(first[:, 4], att["behaviour"][att["episode"] == 0])


@pytest.mark.slow
def test_push_moves_block_and_pedestal_during_approach() -> None:
    from dftseq.bullet.world import BulletWorld
    from dftseq.spec import load_task

    spec = load_task(BULLET_TASK).spec
    ws, ns = np.random.SeedSequence(11).spawn(2)
    world = BulletWorld(spec, ws, ns)
    try:
        log: list[pt.Perturbed] = []
        pt.attach(world, ("push",), np.random.default_rng(0), log)
        sc = world.scene
        before = [world.sim.base_position(n) for n in (sc.target, sc.target_support)]
        world.attempt(spec.behaviours.index("visual_search"))
        assert log == []  # nothing moves outside approach target
        world.attempt(spec.behaviours.index("approach_target"))
        assert len(log) == 1 and log[0].kind == "push"
        after = [world.sim.base_position(n) for n in (sc.target, sc.target_support)]
        d = np.hypot(log[0].dx, log[0].dy)
        assert pt.PUSH_RANGE[0] <= d <= pt.PUSH_RANGE[1]
        for b, a in zip(before, after, strict=True):
            assert np.linalg.norm((a - b)[:2] - [log[0].dx, log[0].dy]) < 0.02
        assert after[0][2] > 2 * after[1][2]  # the block still stands on its pedestal
    finally:
        world.close()


@pytest.mark.slow
def test_drop_pulls_the_carried_block_out_during_transport() -> None:
    from dftseq.bullet.world import BulletWorld
    from dftseq.spec import load_task

    spec = load_task(BULLET_TASK).spec
    ws, ns = np.random.SeedSequence(12).spawn(2)
    world = BulletWorld(spec, ws, ns)
    try:
        log: list[pt.Perturbed] = []
        pt.attach(world, ("drop",), np.random.default_rng(0), log)
        for name in spec.sequence[:5]:
            assert world.attempt(spec.behaviours.index(name)).success, name
        assert log == []
        world.attempt(spec.behaviours.index("approach_deposit"))
        assert [p.kind for p in log] == ["drop"]
        block = world.scene.target_position()
        assert block[2] < 2 * world.scene.half  # on the floor
        assert not pt.held(world)
        assert np.linalg.norm(block[:2] - world.bot.pose()[:2]) > 0.4
    finally:
        world.close()
