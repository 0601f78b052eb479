"""Known answers for the top-level modules (``dftseq.errors``, ``dftseq.build``, ``dftseq.api``,
``dftseq``; issue 21): error lines as the CLI prints them, errno recognition, the abstract
world's arrays of a small task by hand, the runner chosen for each way of running, the
``--set`` strings of API overrides and the API's own errors. The API's jobs are replaced by
recorders here (no run is started); test_api.py runs the real ones."""

from __future__ import annotations

import errno
import os
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import dftseq
from dftseq import api, build
from dftseq.errors import (
    FILESYSTEM_ERRNOS,
    DftseqError,
    RunInterrupted,
    SpecError,
    StorageError,
    UserError,
    is_filesystem_error,
    os_errno,
)
from dftseq.spec import spec_from_text
from dftseq.worlds.abstract.model import FAIL_PRECONDITION, FAIL_TIMER

# ------------------------------------------------------------------ errors


def test_a_user_error_is_its_message_with_an_optional_hint():
    e = UserError("bad thing")
    assert (str(e), e.hint, e.args) == ("bad thing", None, ("bad thing",))
    e = UserError("bad", hint="do this")
    assert (str(e), e.hint) == ("bad", "do this") and isinstance(e, DftseqError)


@pytest.mark.parametrize("kw, shown", [
    ({}, "msg"),
    ({"key": "learner.alpha"}, "learner.alpha: msg"),
    ({"file": "t.yaml"}, "t.yaml: msg"),
    ({"file": "t.yaml", "line": 3}, "t.yaml:3: msg"),
    ({"file": "t.yaml", "line": 3, "col": 7, "key": "a.b"}, "t.yaml:3:7: a.b: msg"),
    ({"file": "t.yaml", "col": 7}, "t.yaml: msg"),  # a column without a line is not shown
    ({"line": 3, "col": 7, "key": "k"}, "k: msg"),  # no file: no position
    ({"file": "", "line": 3}, "msg"),
    ({"file": "t.yaml", "line": 0, "col": 0}, "t.yaml:0:0: msg"),
    ({"file": "t.yaml", "key": ""}, "t.yaml: msg"),
])
def test_a_spec_error_line(kw, shown):
    e = SpecError("msg", **kw)
    assert str(e) == shown and e.args == ("msg",) and e.hint is None


@pytest.mark.parametrize("exc, code", [
    (OSError(errno.ENOSPC, "No space left on device"), errno.ENOSPC),
    (PermissionError(errno.EACCES, "Permission denied"), errno.EACCES),
    (OSError("Can't write data (file write failed: ..., errno = 28, error message = ...)"), 28),
    (RuntimeError("Can't synchronously write data (errno = 122, ...)"), 122),
    (RuntimeError("no number here"), None),
    (OSError("no number here"), None),
    (ValueError("errno = 28"), None),
    (KeyError("x"), None),
])
def test_os_errno_from_the_error_or_its_text(exc, code):
    assert os_errno(exc) == code


def test_which_errnos_are_the_users_to_fix():
    expected = {errno.EACCES, errno.EPERM, errno.EROFS, errno.ENOSPC, errno.EDQUOT, errno.EFBIG}
    assert set(FILESYSTEM_ERRNOS) == expected
    for code in FILESYSTEM_ERRNOS:
        assert is_filesystem_error(OSError(code, os.strerror(code)))
    assert is_filesystem_error(RuntimeError(f"write failed (errno = {errno.EROFS})"))
    assert not is_filesystem_error(OSError(errno.ENOENT, "No such file or directory"))
    assert not is_filesystem_error(RuntimeError("write failed"))
    assert not is_filesystem_error(ValueError(f"errno = {errno.ENOSPC}"))


HINT = "check the free space and permissions there, or write elsewhere"


def test_a_storage_error_names_the_place_and_the_reason():
    e = StorageError.from_os_error(OSError(errno.ENOSPC, "No space left on device"), "/d/x.h5")
    assert isinstance(e, StorageError) and isinstance(e, UserError)
    assert (str(e), e.hint) == ("/d/x.h5: No space left on device", HINT)
    # the path of the error itself when none is given
    e = StorageError.from_os_error(PermissionError(errno.EACCES, "Permission denied", "/r/f"))
    assert str(e) == "/r/f: Permission denied"
    # h5py's wording: the errno is in the text only
    e = StorageError.from_os_error(RuntimeError("write failed (errno = 28)"), Path("/d/y"))
    assert str(e) == f"/d/y: {os.strerror(28)}"
    # neither a reason nor an errno: the error's own text, no place
    e = StorageError.from_os_error(RuntimeError("it broke"))
    assert (str(e), e.hint) == ("it broke", HINT)
    e = StorageError.from_os_error(OSError(errno.EROFS, "Read-only file system"))
    assert str(e) == "Read-only file system"
    # the error's own words win over the errno's standard text
    e = StorageError.from_os_error(OSError(errno.ENOSPC, "quota of /d used up"), "/d/z")
    assert str(e) == "/d/z: quota of /d used up"


def test_run_interrupted_keeps_its_hint():
    e = RunInterrupted("stopped", hint="dftseq train --resume r")
    assert (str(e), e.hint, e.args) == ("stopped", "dftseq train --resume r", ("stopped",))
    assert RunInterrupted("stopped").hint is None and isinstance(e, DftseqError)


# ------------------------------------------------------------------ build
TASK = """name: t
behaviours: [a, b, c]
sequence: [a, b, c]
failure:
  default: 0.3
  anywhere: {b: 0.2}
  from: {a: {b: 0.6}, b: {c: 0.7}}
  timeout: 50
  ends_episode: true
preconditions: {c: [b, c]}
durations: {a: [2, 4], default: [5, 9]}
reward: {final: 10, shaping: {step: 2}}
"""


def test_failure_tables_by_hand():
    prob, kind = build.failure_tables(spec_from_text(TASK, "t.yaml"))
    # rows: states a, b, c, failure; columns: behaviours a, b, c
    np.testing.assert_array_equal(prob, [[0.3, 0.6, 1.0],
                                         [0.3, 0.2, 0.7],
                                         [0.3, 0.2, 0.3],
                                         [0.3, 0.2, 1.0]])
    t, p = FAIL_TIMER, FAIL_PRECONDITION
    np.testing.assert_array_equal(kind, [[t, t, p], [t, t, t], [t, t, t], [t, t, p]])
    assert prob.dtype == np.float64 and kind.dtype == np.int8


def test_world_model_by_hand():
    w = build.world_model(spec_from_text(TASK, "t.yaml"))
    assert w.behaviours == ("a", "b", "c")
    np.testing.assert_array_equal(w.sequence, [0, 1, 2])
    np.testing.assert_array_equal(w.duration_lo, [2, 5, 5])
    np.testing.assert_array_equal(w.duration_hi, [4, 9, 9])
    assert w.sequence.dtype == w.duration_lo.dtype == w.duration_hi.dtype == np.int64
    assert w.timeout == 50 and w.failure_ends_episode is True
    np.testing.assert_array_equal(w.step_reward, [0.0, 2.0, 10.0])
    assert w.fail_prob[0, 2] == 1.0 and w.fail_kind[0, 2] == FAIL_PRECONDITION
    w = build.world_model(spec_from_text("name: t\nbehaviours: [x, y]\nsequence: [y, x, y]\n",
                                         "t.yaml"))
    np.testing.assert_array_equal(w.sequence, [1, 0, 1])
    assert w.failure_ends_episode is False


def test_learner_params_are_the_specs():
    from dftseq.learn import params as lp

    spec = spec_from_text(TASK + "learner: {kind: sarsa, alpha: 0.25}\n", "t.yaml")
    assert build.learner_params(spec) == lp.params_of(spec)
    assert build.learner_params(spec).alpha == 0.25


def test_make_runner_for_the_transition_agent():
    from dftseq.learn.engine import TrialBatch

    spec = spec_from_text(TASK + "run: {seed: 7}\nlog: {events: true}\n", "t.yaml")
    r = build.make_runner(spec, [3, 5])
    assert isinstance(r, TrialBatch) and r.root_seed == 7 and r.log_events is True
    np.testing.assert_array_equal(r.trial_ids, [3, 5])
    assert r.world.timeout == 50 and r.params == build.learner_params(spec)
    quiet = build.make_runner(spec_from_text(TASK, "t.yaml"), np.array([0]))
    assert quiet.log_events is False and quiet.root_seed == spec_from_text(
        TASK, "t.yaml").run.seed


def test_make_runner_for_the_neural_agent():
    from dftseq.behavior.batched import BatchedNeuralRunner

    spec = spec_from_text(TASK.replace("name: t", "name: t\nagent: neural") +
                          "run: {seed: 9}\n", "t.yaml")
    r = build.make_runner(spec, [2, 4])
    assert isinstance(r, BatchedNeuralRunner) and r.root_seed == 9
    np.testing.assert_array_equal(r.trial_ids, [2, 4])
    assert r.world.timeout == 50


def test_make_runner_for_the_physics_world_needs_pybullet(monkeypatch):
    import dftseq.bullet as bullet

    made = []
    monkeypatch.setattr(bullet, "require_pybullet", lambda: made.append("checked"))
    monkeypatch.setattr(bullet, "make_bullet_runner",
                        lambda spec, ids: made.append((spec.world, ids.dtype, list(ids))) or "r")
    spec = spec_from_text("name: t\nworld: bullet\nagent: neural\n"
                          "behaviours: [visual_search]\nsequence: [visual_search]\n", "t.yaml")
    made.clear()  # importing the physics modules checks for pybullet too
    assert build.make_runner(spec, [1, 2]) == "r"
    assert made == ["checked", ("bullet", np.dtype(np.int64), [1, 2])]


# ------------------------------------------------------------------ api
def test_override_strings_of_every_kind_of_value():
    assert api.override_strings({}) == []
    assert api.override_strings({
        "seed": 3, "transitions": 100, "run__trials": 2, "name": "x y",
        "learner": {"trace": "accumulating", "nested": {"deep": None}},
        "sequence": ["a", "b"], "durations__a": (1, 2), "reward__final": 1.5,
        "failure__ends_episode": False}) == [
        "run.seed=3", "run.transitions=100", "run.trials=2", "name=x y",
        "learner.trace=accumulating", "learner.nested.deep=null", 'sequence=["a", "b"]',
        "durations.a=[1, 2]", "reward.final=1.5", "failure.ends_episode=false"]
    # a shorthand only at the top; a double underscore only in the top key
    assert api.override_strings({"learner": {"seed": 1, "a__b": 2}}) == [
        "learner.seed=1", "learner.a__b=2"]


def test_workers_below_one_are_refused():
    spec = SimpleNamespace(agent="transition", world="abstract")
    for n in (0, -1):
        with pytest.raises(UserError) as info, api._runners(spec, n):
            pass
        assert str(info.value) == f"workers must be at least 1, got {n}"


def test_trials_run_in_this_process_unless_workers_or_a_neural_or_physics_run():
    from dftseq.run.parallel import BlockRunners

    with api._runners(SimpleNamespace(agent="transition", world="abstract"), None) as f:
        assert f is None
    with api._runners(object(), None) as f:  # no agent, no world: an abstract one
        assert f is None
    for agent, world, workers in (("transition", "abstract", 1), ("neural", "abstract", None),
                                  ("transition", "bullet", None), ("neural", "bullet", 2)):
        with api._runners(SimpleNamespace(agent=agent, world=world), workers) as f:
            assert isinstance(f, BlockRunners)


class Recorder:
    def __init__(self, outcome):
        self.outcome, self.calls = outcome, []

    def __call__(self, loaded, runs_dir, **kw):
        self.calls.append((loaded, runs_dir, kw))
        return self.outcome


@pytest.fixture
def fake_train(monkeypatch, tmp_path):
    import dftseq.record.reader as reader
    import dftseq.run as orchestration

    def install(status, error=None):
        rec = Recorder(SimpleNamespace(status=status, error=error, path=tmp_path / "r1"))
        monkeypatch.setattr(orchestration, "train", rec)
        monkeypatch.setattr(reader, "read_run", lambda p: ("read", p))
        return rec
    return install


def test_train_loads_the_task_with_the_overrides_and_returns_the_run(fake_train, tmp_path):
    rec = fake_train("completed")
    got = dftseq.train("pick_place", runs_dir=tmp_path / "runs", name="n1", trials=2,
                       learner={"alpha": 0.2})
    assert got == ("read", tmp_path / "r1")
    (loaded, runs_dir, kw), = rec.calls
    assert loaded.spec.run.trials == 2 and loaded.spec.learner.alpha == 0.2
    assert loaded.overrides == ["run.trials=2", "learner.alpha=0.2"]
    assert loaded.path.name == "pick_place.yaml" and runs_dir == tmp_path / "runs"
    assert kw == {"name": "n1", "argv": ["dftseq.train", "pick_place", "--set run.trials=2",
                                         "--set learner.alpha=0.2"], "runner_factory": None}


def test_train_takes_a_path_and_workers(fake_train, tmp_path):
    from dftseq.run.parallel import BlockRunners

    task = tmp_path / "t.yaml"
    task.write_text(TASK)
    rec = fake_train("interrupted")
    assert dftseq.train(task, workers=1) == ("read", tmp_path / "r1")
    (loaded, runs_dir, kw), = rec.calls
    assert loaded.path == task and runs_dir == Path("runs") and kw["name"] is None
    assert kw["argv"] == ["dftseq.train", str(task)]
    assert isinstance(kw["runner_factory"], BlockRunners)


def test_a_neural_task_runs_its_trials_on_workers(fake_train):
    from dftseq.run.parallel import BlockRunners

    rec = fake_train("completed")
    dftseq.train("pick_place_neural")
    (loaded, runs_dir, kw), = rec.calls
    assert loaded.spec.agent == "neural" and isinstance(kw["runner_factory"], BlockRunners)


def test_a_failed_run_names_its_error_and_manifest(fake_train, tmp_path):
    fake_train("failed", {"type": "ValueError", "message": "boom"})
    with pytest.raises(DftseqError) as info:
        dftseq.train("pick_place", runs_dir=tmp_path)
    assert str(info.value) == (f"run failed: ValueError: boom (details in "
                               f"{tmp_path / 'r1' / 'manifest.json'})")
    assert not isinstance(info.value, UserError)
    fake_train("failed", None)
    with pytest.raises(DftseqError) as info:
        dftseq.train("pick_place", runs_dir=tmp_path)
    assert str(info.value).startswith("run failed: None: None (details in ")


@pytest.fixture
def fake_compare(monkeypatch, tmp_path):
    import dftseq.analysis.compare as analysis
    import dftseq.cli.comparing as comparing

    calls = []

    def install(exit_code):
        def compare_learners(*args):
            calls.append(args)
            return SimpleNamespace(exit_code=exit_code, path=tmp_path / "cmp")
        monkeypatch.setattr(comparing, "compare_learners", compare_learners)
        monkeypatch.setattr(analysis, "read_comparison_dir", lambda p: ("manifest", ["r"]))
        monkeypatch.setattr(analysis, "compare_runs", lambda runs: analysis.Comparison(
            runs=runs, rows=[], pairs=[]))
        return calls
    return install


def test_compare_runs_the_learners_and_returns_the_statistics(fake_compare, tmp_path):
    calls = fake_compare(0)
    got = dftseq.compare("sarsa", "tlearn", runs_dir=tmp_path, trials=2)
    assert got.runs == ["r"] and got.path == tmp_path / "cmp"
    assert calls == [(["sarsa", "tlearn"], Path("pick_place_high_failure"), ["run.trials=2"],
                      tmp_path, ["dftseq.compare", "sarsa", "tlearn", "--task",
                                 "pick_place_high_failure", "--set run.trials=2"], False)]
    fake_compare(0)
    dftseq.compare("qlambda", task=tmp_path / "t.yaml")
    assert calls[-1][1] == tmp_path / "t.yaml" and calls[-1][3] == Path("runs")


def test_compare_errors(fake_compare, tmp_path):
    with pytest.raises(UserError) as info:
        dftseq.compare()
    assert str(info.value) == ("compare: name at least one learner, e.g. compare('sarsa', "
                               "'tlearn')")
    fake_compare(130)
    with pytest.raises(DftseqError) as info:
        dftseq.compare("sarsa")
    assert str(info.value) == (f"compare stopped (exit code 130); the runs so far are in "
                               f"{tmp_path / 'cmp'}")


# ------------------------------------------------------------------ the package
def test_the_package_loads_train_and_compare_on_first_use():
    assert dftseq.train is api.train and dftseq.compare is api.compare
    with pytest.raises(AttributeError) as info:
        dftseq.nothing_here  # noqa: B018
    assert str(info.value) == "module 'dftseq' has no attribute 'nothing_here'"


def test_open_run_reads_a_run_directory(monkeypatch, tmp_path):
    import dftseq.record.reader as reader

    monkeypatch.setattr(reader, "read_run", lambda p: ("read", p))
    assert dftseq.open_run(tmp_path) == ("read", tmp_path)
