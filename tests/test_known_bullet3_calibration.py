"""Known answers for ``dftseq.bullet.calibration``: the staging sequence of every stable
state and the tallies of a measurement against a scripted stub world, and the abstract task
written from given tallies, line for line."""

from __future__ import annotations

from pathlib import Path

import pytest

from dftseq.bullet import calibration as cal
from dftseq.bullet.attempt import Attempt
from dftseq.bullet.calibration import Tally
from dftseq.errors import UserError
from dftseq.spec.model import TaskSpec

ROOT = Path(__file__).resolve().parents[1]
VS, AT, OA = "visual_search", "approach_target", "orient_arm"
SEQ = [VS, AT, OA]


def _spec(**kw) -> TaskSpec:
    return TaskSpec(name="t", world="bullet", behaviours=SEQ, sequence=SEQ, bullet={}, **kw)


class Stub:
    """A world whose attempts follow ``outcome(b, n)`` (n: the attempt's number); logs calls."""

    made: list[Stub] = []

    def __init__(self, spec, ws, ns, outcome=None) -> None:
        self.seeds = (ws, ns)
        self.log: list[tuple] = []
        self.n = 0
        self.outcome = outcome or (lambda b, n: Attempt(b, True, False, 10 + n))
        self.closed = False
        Stub.made.append(self)

    def reset(self) -> None:
        self.log.append(("reset",))

    def attempt(self, b: int) -> Attempt:
        self.log.append(("attempt", b))
        self.n += 1
        return self.outcome(b, self.n)

    def close(self) -> None:
        self.closed = True


def test_constants_and_tally_defaults():
    assert cal.MAX_STAGING_TRIES == 3
    t = Tally()
    assert (t.attempts, t.successes, t.preconditions, t.ticks) == (0, 0, 0, [])
    assert Tally().ticks is not t.ticks


# ----------------------------------------------------------------------------- staging
@pytest.mark.parametrize(("state", "attempts"), [
    ("failure", []),
    (VS, [0]),
    (AT, [0, 1]),
    (OA, [2]),  # the last item's CoS: the last behaviour alone in a fresh scene
])
def test_stage_runs_the_correct_sequence_up_to_the_state(state, attempts):
    w = Stub(None, None, None)
    assert cal.stage(w, _spec(), state) is True
    assert w.log == [("reset",)] + [("attempt", b) for b in attempts]


def test_stage_stops_at_the_first_failure():
    w = Stub(None, None, None, lambda b, n: Attempt(b, b != 0, False, 1))
    assert cal.stage(w, _spec(), AT) is False
    assert w.log == [("reset",), ("attempt", 0)]
    w = Stub(None, None, None, lambda b, n: Attempt(b, b != 1, False, 1))
    assert cal.stage(w, _spec(), AT) is False
    assert w.log == [("reset",), ("attempt", 0), ("attempt", 1)]


@pytest.fixture
def stub(monkeypatch):
    Stub.made = []
    outcomes = {}

    def make(spec, ws, ns):
        return Stub(spec, ws, ns, outcomes.get("f"))

    monkeypatch.setattr(cal, "BulletWorld", make)
    return outcomes


def test_measure_tallies_every_pair_and_closes_the_world(stub):
    # attempts succeed on even numbers; the failures of approach target are preconditions
    stub["f"] = lambda b, n: Attempt(b, n % 2 == 0, b == 1 and n % 2 == 1, 100 + n)
    seen = []
    tallies = cal.measure(_spec(), 2, seed=5, progress=lambda s, b, t: seen.append((s, b,
                                                                                   t.attempts)))
    w, = Stub.made
    assert w.closed
    ws, ns = w.seeds
    assert (ws.entropy, ws.spawn_key, ns.spawn_key) == (5, (0, 1), (0, 2))
    states = [VS, AT, OA, "failure"]
    assert list(tallies) == [(s, b) for s in states for b in SEQ]
    assert seen == [(s, b, tallies[(s, b)].attempts) for s in states for b in SEQ]
    assert tallies[("failure", VS)].attempts == 2
    total = sum(t.attempts for t in tallies.values())
    assert total <= 24
    for t in tallies.values():
        assert t.successes == len(t.ticks) and all(x > 100 for x in t.ticks)
        assert all(x % 2 == 0 for x in (x - 100 for x in t.ticks))


def test_measure_counts_staged_attempts_only(stub):
    # visual search always fails: every state but failure and orient arm's CoS (staged by
    # orient arm alone) fails to stage three times and is skipped
    stub["f"] = lambda b, n: Attempt(b, b != 0, b == 0, 7)
    tallies = cal.measure(_spec(), 2)
    w, = Stub.made
    for b in SEQ:
        assert tallies[(VS, b)] == Tally(0, 0, 0, [])
        assert tallies[(AT, b)] == Tally(0, 0, 0, [])
    assert tallies[("failure", VS)] == Tally(2, 0, 2, [])
    assert tallies[("failure", AT)] == Tally(2, 2, 0, [7, 7])
    assert tallies[(OA, OA)] == Tally(2, 2, 0, [7, 7])
    # a state that cannot be staged costs MAX_STAGING_TRIES resets per attempt
    assert w.log[:7] == [("reset",), ("attempt", 0)] * 3 + [("reset",)]
    assert w.log.count(("reset",)) == 2 * 3 * 2 * 3 + 3 * 2 + 3 * 2


def test_measure_retries_staging_and_then_attempts(stub):
    calls = {"n": 0}

    def outcome(b, n):
        calls["n"] += 1
        return Attempt(b, n != 1, False, 3)  # only the very first attempt fails

    stub["f"] = outcome
    tallies = cal.measure(_spec(), 1)
    w, = Stub.made
    assert w.log[:5] == [("reset",), ("attempt", 0), ("reset",), ("attempt", 0), ("attempt", 0)]
    assert tallies[(VS, VS)] == Tally(1, 1, 0, [3])


def test_measure_closes_the_world_on_an_error(stub):
    def outcome(b, n):
        raise RuntimeError("boom")

    stub["f"] = outcome
    with pytest.raises(RuntimeError, match="boom"):
        cal.measure(_spec(), 1)
    assert Stub.made[0].closed


# ----------------------------------------------------------------------------- the YAML
def _tallies() -> dict[tuple[str, str], Tally]:
    t = {(s, b): Tally(4, 0, 0) for s in (VS, AT, OA, "failure") for b in SEQ}
    t[("failure", VS)] = Tally(4, 3, 0, [50, 60, 70])
    t[("failure", AT)] = Tally(4, 0, 4)
    t[("failure", OA)] = Tally(3, 1, 0, [5])
    t[(VS, AT)] = Tally(4, 4, 0, [80, 90, 70, 75])
    t[(AT, OA)] = Tally(2, 1, 0, [300])
    t[(OA, VS)] = Tally(0, 0, 0)
    return t


WANT = """\
# yaml-language-server: $schema=./dftseq-task.schema.json
# t_calibrated: failure model measured in the pybullet youBot world
# (dftseq calibrate: 4 staged attempts per (state, behaviour) pair, seed 3).
# Failure probabilities and success durations (behaviour ticks) come from physics.
# Its values warm-start the physics learner:
#   dftseq train t --init-from runs/<run of this task>
name: t_calibrated
description: Abstract pick-and-place with failure rates measured in pybullet.
world: abstract
agent: transition

behaviours:
  - visual_search
  - approach_target
  - orient_arm

sequence: [visual_search, approach_target, orient_arm]

failure:
  default: 1.0
  timeout: 200
  from:
    visual_search: {approach_target: 0.000}
    approach_target: {orient_arm: 0.500}
    failure: {visual_search: 0.250, orient_arm: 0.667}

preconditions:
  approach_target: [visual_search, approach_target, orient_arm]

durations:
  visual_search: [50, 70]
  approach_target: [70, 90]
  orient_arm: [5, 199]

reward:
  final: 100.0
  shaping: {enabled: true, step: 1.0}

learner:
  kind: tlearn
  alpha: 0.05
  gamma: 0.5
  lambda: 0.95

exploration:
  epsilon0: 0.999
  decay: 0.9999

run:
  trials: 20
  transitions: 5000
  seed: 0
  checkpoint_every: 100
"""


def test_abstract_task_yaml_line_for_line():
    assert cal.abstract_task_yaml(_spec(), _tallies(), 4, seed=3) == WANT


def test_abstract_task_yaml_defaults_and_task_name():
    text = cal.abstract_task_yaml(_spec(), _tallies(), 2, schema="../s.json", task="tasks/x")
    lines = text.split("\n")
    assert lines[0] == "# yaml-language-server: $schema=../s.json"
    assert lines[2] == ("# (dftseq calibrate: 2 staged attempts per (state, behaviour) pair, "
                        "seed 0).")
    assert lines[5] == "#   dftseq train tasks/x --init-from runs/<run of this task>"


def test_failure_lines_without_successes_have_no_rows():
    t = {(s, b): Tally(4, 0, 0) for s in (VS, AT, OA, "failure") for b in SEQ}
    spec = _spec(failure={"timeout": 50})
    assert cal._failure_lines(spec, t) == ["failure:", "  default: 1.0", "  timeout: 50",
                                           "  from:"]
    assert cal._precondition_lines(spec, t) == []
    # no successful attempt: the whole range below the timeout
    assert cal._duration_lines(spec, t) == ["", "durations:", "  visual_search: [1, 49]",
                                            "  approach_target: [1, 49]",
                                            "  orient_arm: [1, 49]"]


def test_duration_lines_clip_to_one_and_below_the_timeout():
    t = {(s, b): Tally() for s in (VS, AT, OA, "failure") for b in SEQ}
    t[(VS, VS)].ticks[:] = [0, 0]
    t[(AT, AT)].ticks[:] = [60, 80]
    t[("failure", AT)].ticks[:] = [20]
    t[(OA, OA)].ticks[:] = [49]
    spec = _spec(failure={"timeout": 50})
    assert cal._duration_lines(spec, t)[2:] == ["  visual_search: [1, 1]",
                                                "  approach_target: [20, 49]",
                                                "  orient_arm: [49, 49]"]


def test_precondition_lines_list_the_other_states():
    t = {(s, b): Tally() for s in (VS, AT, OA, "failure") for b in SEQ}
    t[(VS, OA)].preconditions = 1
    t[("failure", OA)].preconditions = 2
    t[("failure", VS)].preconditions = 1
    assert cal._precondition_lines(_spec(), t) == [
        "", "preconditions:", "  visual_search: [visual_search, approach_target, orient_arm]",
        "  orient_arm: [approach_target, orient_arm]"]


def test_learning_lines_copy_every_changed_option():
    spec = _spec(reward={"final": 50, "shaping": {"enabled": False, "step": 2}},
                 learner={"kind": "sarsa", "alpha": 0.3, "gamma": 0.2, "lambda": 0.5,
                          "trace": "accumulating", "ties": "first", "initial_value": 1.5},
                 exploration={"epsilon0": 0.5, "decay": 0.99, "epsilon_min": 0.1,
                              "per_state": True})
    assert cal._learning_lines(spec) == [
        "", "reward:", "  final: 50.0", "  shaping: {enabled: false, step: 2.0}", "",
        "learner:", "  kind: sarsa", "  alpha: 0.3", "  gamma: 0.2", "  lambda: 0.5",
        "  trace: accumulating", "  ties: first", "  initial_value: 1.5",
        "", "exploration:", "  epsilon0: 0.5", "  decay: 0.99", "  epsilon_min: 0.1",
        "  per_state: true",
        "", "run:", "  trials: 20", "  transitions: 5000", "  seed: 0",
        "  checkpoint_every: 100", ""]


def test_other_options_use_the_alias_and_lower_case_booleans():
    spec = _spec(learner={"lambda": 0.5})
    assert cal._other_options(spec.learner, ("kind",)) == ["  lambda: 0.5"]
    assert cal._other_options(spec.learner, ("lambda_",)) == []
    assert cal._other_options(spec.exploration, ()) == []
    assert cal._other_options(_spec(exploration={"per_state": True}).exploration, ()) == [
        "  per_state: true"]


# ----------------------------------------------------------------------------- calibrate
def test_calibrate_refuses_no_attempts_and_abstract_tasks(tmp_path):
    with pytest.raises(UserError, match=r"^attempts must be >= 1$"):
        cal.calibrate(ROOT / "tasks/pick_place_bullet.yaml", 0, tmp_path / "x.yaml")
    task = ROOT / "tasks/pick_place.yaml"
    with pytest.raises(UserError) as e:
        cal.calibrate(task, 1, tmp_path / "x.yaml")
    assert str(e.value).startswith(f"{task}: calibrate needs a task with world: bullet")
    assert not (tmp_path / "x.yaml").exists()


def test_calibrate_writes_the_measured_task(tmp_path, monkeypatch):
    got = {}

    def measure(spec, attempts, seed, progress):
        got.update(spec=spec, attempts=attempts, seed=seed, progress=progress)
        return {(s, b): Tally(1, 1, 0, [10]) for s in spec.states for b in spec.behaviours}

    monkeypatch.setattr(cal, "measure", measure)
    task = ROOT / "tasks/pick_place_bullet.yaml"
    out = tmp_path / "deep" / "m.yaml"
    progress = print
    assert cal.calibrate(task, 3, out, seed=9, progress=progress) == out
    assert got["attempts"] == 3 and got["seed"] == 9 and got["progress"] is progress
    assert got["spec"].name == "pick_place_bullet"
    text = out.read_text(encoding="utf-8")
    lines = text.split("\n")
    ref = cal.schema_reference(out)
    assert lines[0] == f"# yaml-language-server: $schema={ref}" and ref.startswith("../")
    assert lines[2].endswith("3 staged attempts per (state, behaviour) pair, seed 9).")
    assert lines[5] == f"#   dftseq train {task} --init-from runs/<run of this task>"
    assert "    failure: {visual_search: 0.000, approach_target: 0.000" in text


def test_calibrate_defaults_seed_0(tmp_path, monkeypatch):
    got = {}
    monkeypatch.setattr(cal, "measure", lambda spec, a, seed, progress: got.update(
        seed=seed, progress=progress) or {(s, b): Tally() for s in spec.states
                                          for b in spec.behaviours})
    cal.calibrate(ROOT / "tasks/pick_place_bullet.yaml", 1, tmp_path / "m.yaml")
    assert got == {"seed": 0, "progress": None}


def test_schema_reference_is_relative_to_the_output():
    from dftseq import data

    tasks = data.tasks_dir().resolve()
    assert cal.schema_reference(tasks / "x.yaml") == "./dftseq-task.schema.json"
    assert cal.schema_reference(tasks.parent / "x.yaml") == "./tasks/dftseq-task.schema.json"
    ref = cal.schema_reference(tasks / "a" / "b" / "x.yaml")
    assert ref == "../../dftseq-task.schema.json"
