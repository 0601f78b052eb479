"""Known answers for ``dftseq.analysis.report_experiments``: the paper's conditions as
named task + ``--set`` lists (every name, override, label and size), the per-trial
measures of an Outcome on hand-made curves, and the runners with the engine replaced by
fakes (in-process, no numba compile)."""

from __future__ import annotations

import numpy as np
import pytest

from dftseq.analysis import report_experiments as RE
from dftseq.errors import UserError
from dftseq.learn.engine import Results


def results(pc, x, margins=None, values=None, discovery=None) -> Results:
    pc = np.asarray(pc, dtype=np.float64)
    t, c = pc.shape
    m = np.zeros((t, c, 1)) if margins is None else np.asarray(margins, dtype=np.float64)
    v = np.zeros((t, c, 1, 1)) if values is None else np.asarray(values, dtype=np.float64)
    d = np.full(t, -1) if discovery is None else np.asarray(discovery)
    return Results(trial_ids=np.arange(t), transitions=np.asarray(x), policy_correctness=pc,
                   margins=m, cumulative_reward=np.zeros((t, c)), epsilon=np.zeros((t, c)),
                   episodes=np.zeros((t, c)), time_steps=np.zeros((t, c)), values=v,
                   discovery_transition=d, discovery_time_step=d)


COND = RE.Condition("c", "pick_place.yaml", ("learner.kind=sarsa", "a=b"), 3, 300, 100, "L")


# ----------------------------------------------------------------------------- Condition
def test_condition_command_and_overrides():
    assert COND.all_overrides(7) == ["learner.kind=sarsa", "a=b", "run.trials=3",
                                     "run.transitions=300", "run.checkpoint_every=100",
                                     "run.seed=7"]
    assert COND.command(7) == ("dftseq train tasks/pick_place.yaml --set learner.kind=sarsa "
                               "--set a=b --set run.trials=3 --set run.transitions=300 "
                               "--set run.checkpoint_every=100 --set run.seed=7")
    assert RE.Condition("n", "t.yaml", (), 1, 2, 1).label == ""


# ----------------------------------------------------------------------------- Outcome
X = [100, 200, 300, 400]
PC = [[0.0, 1.0, 0.5, 1.0],  # first solve 200, corrupted once, converged at 400
      [1.0, 1.0, 1.0, 1.0],  # 100, never corrupted, converged 100
      [0.25, 0.5, 0.75, 0.9]]  # never


def test_outcome_measures_by_hand():
    margins = np.array([[[1.0, -2.0]] * 4, [[3.0, 4.0]] * 4, [[0.5, 0.25]] * 4])
    margins[:, 1] += 10.0
    values = np.arange(3 * 4 * 2 * 1, dtype=np.float64).reshape(3, 4, 2, 1)
    o = RE.Outcome(COND, results(PC, X, margins, values, discovery=[150, 0, -1]), {}, 1.0)
    np.testing.assert_array_equal(o.first_solve, [200, 100, -1])
    np.testing.assert_array_equal(o.convergence, [400, 100, -1])
    np.testing.assert_array_equal(o.final_pc, [1.0, 1.0, 0.9])
    np.testing.assert_array_equal(o.learned, [True, True, False])
    np.testing.assert_array_equal(o.discovered, [True, True, False])
    assert [o.at(t) for t in (0, 99, 100, 199, 200, 250, 400, 10_000)] == [0, 0, 0, 0, 1, 1,
                                                                             3, 3]
    assert isinstance(o.at(250), int)
    np.testing.assert_allclose(o.auc(), [0.625, 1.0, 0.6])
    np.testing.assert_array_equal(o.min_margin(), [-2.0, 3.0, 0.25])
    np.testing.assert_array_equal(o.min_margin(200), [8.0, 13.0, 10.25])
    np.testing.assert_array_equal(o.min_margin(100), [-2.0, 3.0, 0.25])
    np.testing.assert_array_equal(o.corruptions(), [1, 0, 0])
    # mean value table over trials at a checkpoint: values[t, c] = 8t + 2c + (0, 1)
    np.testing.assert_array_equal(o.mean_values(), [[14.0], [15.0]])
    np.testing.assert_array_equal(o.mean_values(200), [[10.0], [11.0]])
    np.testing.assert_array_equal(o.mean_values(0), [[8.0], [9.0]])


def test_learned_needs_exactly_full_correctness_and_corruptions_count_each_drop():
    o = RE.Outcome(COND, results([[1.0, 0.0, 1.0, 0.0, 1.0]], [1, 2, 3, 4, 5]), {}, 0.0)
    assert o.corruptions().tolist() == [2]
    o = RE.Outcome(COND, results([[0.999999]], [1]), {}, 0.0)
    assert o.learned.tolist() == [False] and o.first_solve.tolist() == [-1]
    o = RE.Outcome(COND, results([[0.0]], [1], discovery=[0]), {}, 0.0)
    assert o.discovered.tolist() == [True]


# ----------------------------------------------------------------------------- scales
def test_scales():
    assert RE.Scale.of(True) == RE.Scale(trials=20, fig3_trials=40, long_trials=20,
                                         long_transitions=600_000)
    assert RE.Scale.of(False) == RE.Scale(trials=100, fig3_trials=100, long_trials=100,
                                          long_transitions=2_000_000)
    assert (RE.FOUR, RE.PICK, RE.HIGH) == ("four_behaviors.yaml", "pick_place.yaml",
                                           "pick_place_high_failure.yaml")
    assert RE.TIES == ("random", "first") and RE.ALPHAS == (0.05, 0.2, 0.5)
    assert RE.EVENTS_AT == 12_000


SCALE = RE.Scale(trials=3, fig3_trials=5, long_trials=7, long_transitions=99)


def test_fig3_conditions_exactly():
    conds = RE.fig3_conditions(SCALE)
    expected = []
    for ties in ("random", "first"):
        for sh, flag, word in (("sh", "true", "shaping"), ("nosh", "false", "no shaping")):
            for d in (0.999, 0.996):
                expected.append(RE.Condition(
                    f"fig3_{sh}_{d}_{ties}", "four_behaviors.yaml",
                    (f"reward.shaping.enabled={flag}", f"exploration.decay={d}",
                     f"learner.ties={ties}"), 5, 5000, 50, f"{word}, decay {d}"))
    assert conds == expected
    assert conds[0].name == "fig3_sh_0.999_random" and conds[0].label == "shaping, decay 0.999"


def test_alpha_conditions_exactly():
    conds = RE.alpha_conditions(SCALE)
    expected = []
    for ties in ("random", "first"):
        for a in (0.05, 0.2, 0.5):
            for sh, flag, word in (("sh", "true", "shaping"), ("nosh", "false", "no shaping")):
                expected.append(RE.Condition(
                    f"alpha_{a}_{sh}_{ties}", "four_behaviors.yaml",
                    (f"learner.alpha={a}", f"reward.shaping.enabled={flag}",
                     f"learner.ties={ties}"), 5, 5000, 50, f"α {a}, {word}"))
    assert conds == expected


def test_pick_place_conditions_exactly():
    P, H = "pick_place.yaml", "pick_place_high_failure.yaml"
    expected = [
        RE.Condition("pp_tlearn_trace", P, ("learner.kind=tlearn",), 3, 20_000, 200,
                     "T(λ), shaping + trace"),
        RE.Condition("pp_tlearn_notrace", P, ("learner.kind=tlearn", "learner.lambda=0"), 3,
                     20_000, 200, "T(0), shaping, no trace"),
        RE.Condition("pp_sarsa_trace", P, ("learner.kind=sarsa",), 3, 20_000, 200,
                     "SARSA(λ), shaping + trace"),
        RE.Condition("pp_sarsa_notrace", P, ("learner.kind=sarsa", "learner.lambda=0"), 3,
                     20_000, 200, "SARSA(0), shaping, no trace")]
    for ties in ("random", "first"):
        for kind, lam, name, trace, learner in (
                ("tlearn", "0.95", "trace", "trace", "T(λ)"),
                ("sarsa", "0.95", "trace", "trace", "SARSA(λ)"),
                ("tlearn", "0", "notrace", "no trace", "T(0)")):
            expected.append(RE.Condition(
                f"pp_noshaping_{kind}_{name}_{ties}", P,
                (f"learner.kind={kind}", f"learner.lambda={lam}", "reward.shaping.enabled=false",
                 f"learner.ties={ties}"), 3, 150_000, 1000,
                f"{learner}, no shaping, {trace}, ties {ties}"))
    for ties in ("random", "first"):
        expected.append(RE.Condition(
            f"pp_noshaping_long_{ties}", P,
            ("learner.kind=tlearn", "reward.shaping.enabled=false", f"learner.ties={ties}"),
            7, 99, 5000, f"T(λ), no shaping, trace, ties {ties} (long run)"))
    expected += [RE.Condition("hf_tlearn", H, ("learner.kind=tlearn",), 3, 150_000, 1000,
                              "T(λ), high failure"),
                 RE.Condition("hf_sarsa", H, ("learner.kind=sarsa",), 3, 150_000, 1000,
                              "SARSA(λ), high failure")]
    assert RE.pick_place_conditions(SCALE) == expected


def test_all_conditions_in_order_and_size():
    quick, full = RE.all_conditions(True), RE.all_conditions(False)
    assert len(quick) == len(full) == 8 + 12 + 4 + 6 + 2 + 2 == 34
    assert [c.name for c in quick] == [c.name for c in full]
    assert quick[0].name == "fig3_sh_0.999_random" and quick[8].name == "alpha_0.05_sh_random"
    assert quick[20].name == "pp_tlearn_trace" and quick[-1].name == "hf_sarsa"
    by_q, by_f = {c.name: c for c in quick}, {c.name: c for c in full}
    assert by_q["fig3_sh_0.999_first"].trials == 40 and by_f["fig3_sh_0.999_first"].trials == 100
    assert by_q["hf_tlearn"].trials == 20 and by_f["hf_tlearn"].trials == 100
    assert by_q["pp_noshaping_long_first"].transitions == 600_000
    assert by_f["pp_noshaping_long_first"].transitions == 2_000_000


def test_events_condition():
    assert RE.events_condition(True) == RE.Condition(
        "pp_tlearn_trace_events", "pick_place.yaml", ("learner.kind=tlearn", "log.events=true"),
        20, 12_000, 1000, "T(λ), shaping + trace, event log")
    assert RE.events_condition(False).trials == 50


# ----------------------------------------------------------------------------- tasks
def test_tasks_dir_is_the_bundled_one_and_refuses_a_partial_one(tmp_path, monkeypatch):
    folder = RE.tasks_dir()
    for t in ("four_behaviors.yaml", "pick_place.yaml", "pick_place_high_failure.yaml"):
        assert (folder / t).is_file()
    import dftseq.data

    (tmp_path / "four_behaviors.yaml").write_text("x")
    (tmp_path / "pick_place.yaml").write_text("x")
    monkeypatch.setattr(dftseq.data, "tasks_dir", lambda: tmp_path)
    with pytest.raises(UserError) as err:
        RE.tasks_dir()
    assert str(err.value).startswith(
        "dftseq reproduce needs the bundled tasks four_behaviors.yaml, pick_place.yaml, "
        f"pick_place_high_failure.yaml (not in {tmp_path})")
    assert err.value.hint == "reinstall dftseq"
    (tmp_path / "pick_place_high_failure.yaml").write_text("x")
    assert RE.tasks_dir() == tmp_path


# ----------------------------------------------------------------------------- runners
def test_run_condition_passes_the_specs_run_settings(monkeypatch):
    import dftseq.learn.engine as engine

    seen = {}

    def fake(world, params, seed, trials, transitions, every):
        seen.update(seed=seed, trials=trials, transitions=transitions, every=every,
                    world=world, params=params)
        return results([[0.0, 1.0]] * trials, [every, transitions])

    monkeypatch.setattr(engine, "run_trials", fake)
    cond = RE.Condition("x", "four_behaviors.yaml", ("learner.kind=sarsa",), 2, 60, 30)
    o = RE.run_condition(cond, 13)
    assert (seen["seed"], seen["trials"], seen["transitions"], seen["every"]) == (13, 2, 60, 30)
    from dftseq.learn.params import SARSA

    assert seen["params"].kind == SARSA
    assert o.condition is cond and o.wall_s >= 0.0
    assert o.names["sequence"] and o.first_solve.tolist() == [60, 60]


def test_run_all_logs_one_line_per_condition(monkeypatch):
    done = []

    def fake(cond, seed):
        done.append((cond.name, seed))
        return RE.Outcome(cond, results([[1.0]], [cond.transitions]), {}, 2.345)

    monkeypatch.setattr(RE, "run_condition", fake)
    conds = [RE.Condition("a", "t", (), 2, 12_345, 5), RE.Condition("b", "t", (), 1, 10, 5)]
    logs = []
    out = RE.run_all(conds, 4, logs.append)
    assert list(out) == ["a", "b"] and done == [("a", 4), ("b", 4)]
    assert out["b"].condition is conds[1]
    assert logs == ["[1/2] a: 2 trials x 12,345 transitions in 2.3 s",
                    "[2/2] b: 1 trials x 10 transitions in 2.3 s"]
    assert list(RE.run_all(conds, 4)) == ["a", "b"]


class _FakeRunner:
    def __init__(self, spec, ids):
        self.n_trials = len(ids)
        self.trial_ids = np.asarray(ids) + 10  # the events name trials by their global id
        self.advanced = []

    def advance(self, n):
        self.advanced.append(n)

    def events(self):
        rows = [  # (trial, time_step, outcome)
            (10, 5, 1), (10, 15, 0), (10, 20, 1), (10, 40, 2),
            (11, 30, 0), (11, 40, 0)]
        ev = np.zeros(len(rows), dtype=[("trial", "i4"), ("time_step", "i8"),
                                        ("outcome", "i1")])
        for i, r in enumerate(rows):
            ev[i] = r
        return ev


def test_run_events_shares_by_hand(monkeypatch):
    import dftseq.build as build

    runners = []

    def make(spec, ids):
        runners.append(_FakeRunner(spec, ids))
        return runners[-1]

    monkeypatch.setattr(build, "make_runner", make)
    cond = RE.Condition("ev", "pick_place.yaml", ("log.events=true",), 2, 30, 10)
    shares = RE.run_events(cond, 0)
    assert runners[0].advanced == [30]
    assert shares.condition is cond
    # trial 10: outcomes timer, success, timer, precondition; steps 5, 10, 5, 20 (of 40)
    np.testing.assert_allclose(shares.attempts, [[0.25, 0.5, 0.25], [1.0, 0.0, 0.0]])
    np.testing.assert_allclose(shares.time, [[10 / 40, 10 / 40, 20 / 40], [1.0, 0.0, 0.0]])
