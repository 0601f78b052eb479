"""`dftseq study baselines`: the harness (probes, censoring, seeds, the engine learners)
with a tabular Q-learner behind the deep learners' interface; no SB3/torch needed."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("gymnasium")

from dftseq.study import baselines as bl  # noqa: E402
from dftseq.study.core import Context  # noqa: E402
from dftseq.worlds.abstract.examples import chain_world, pick_place  # noqa: E402


class Scripted:
    """An agent that 'learns' the correct policy after ``learn_at`` steps (stepping the env)."""

    def __init__(self, world, learn_at: int) -> None:
        self.world, self.learn_at, self.steps = world, learn_at, 0

    def train(self, env, budget, every, check) -> int:
        for step in range(1, budget + 1):
            _, _, term, trunc, _ = env.step(0)
            if term or trunc:
                env.reset()
            self.steps = step
            if step % every == 0 and check():
                return step
        return budget

    def greedy(self, observations):
        if self.steps < self.learn_at:
            return np.zeros(len(observations), dtype=np.int64)
        pol = {int(s): int(b) for s, b in zip(self.world.decision_states,
                                                self.world.correct_choice, strict=True)}
        return np.array([pol[int(o)] for o in observations])


def test_probe_time_is_the_first_correct_multiple_of_every() -> None:
    world = pick_place()
    tr = bl.run_env_trial("pick_place", "scripted", world, lambda w, s: Scripted(w, 250),
                          0.99, 0, 0, 1000, 100)
    assert (tr.first_correct, tr.steps, tr.budget) == (300, 300, 1000)
    never = bl.run_env_trial("pick_place", "scripted", world, lambda w, s: Scripted(w, 10**9),
                             0.99, 0, 0, 1000, 100)
    assert (never.first_correct, never.steps) == (-1, 1000)  # censored at the budget


def test_greedy_correct_needs_every_decision_state() -> None:
    world = chain_world(4)
    right = world.correct_choice
    assert bl.greedy_correct(world, lambda obs: right)
    wrong = right.copy()
    wrong[-1] = 0
    assert not bl.greedy_correct(world, lambda obs: wrong)


def test_q_learning_learns_a_chain_and_seeds_reproduce() -> None:
    world = chain_world(4, p_fail=0.05)

    def trial(i: int) -> bl.Trial:
        return bl.run_env_trial("chain4", "Q", world, lambda w, s: bl.QLearning(w, s), 0.99,
                                0, i, 20_000, 50)

    a, b, c = trial(0), trial(0), trial(1)
    assert 0 < a.first_correct < 20_000 and a.first_correct % 50 == 0
    assert a.first_correct == b.first_correct and a.steps == a.first_correct
    assert bl.trial_seed(0, 0) != bl.trial_seed(0, 1)
    assert c.first_correct > 0


def test_q_learning_ties_are_no_greedy_choice() -> None:
    q = bl.QLearning(chain_world(3), 0)
    assert (q.greedy(np.array([3, 0, 1])) == -1).all()  # zero table: all ties
    q.q[3, 0] = 1.0
    assert q.greedy(np.array([3]))[0] == 0


def test_engine_trials_match_the_engine_metric() -> None:
    from dftseq.build import learner_params, world_model
    from dftseq.learn.engine import run_trials
    from dftseq.learn.metrics import first_correct_transition
    from dftseq.spec import load_task

    spec = load_task("pick_place").spec
    world, params = world_model(spec), learner_params(spec)
    got = bl.run_engine_trials("pick_place", "T(λ)", world, params, 0, range(4), 12_000, 100)
    res = run_trials(world, params, 0, 4, 12_000, 100)
    expected = first_correct_transition(res.policy_correctness, res.transitions)
    assert [t.first_correct for t in got] == expected.tolist()
    assert all(t.steps == (t.first_correct if t.first_correct > 0 else 12_000) for t in got)


def test_summary_is_censored_kaplan_meier() -> None:
    trials = [bl.Trial("t", "L", i, ft, ft if ft > 0 else 1000, 1000, 1.0, 0.5)
              for i, ft in enumerate([100, 200, 300, -1, -1])]
    s = bl.summarise(trials)
    assert (s.n, s.learned, s.budget) == (5, 3, 1000)
    assert s.median == 300  # S drops 0.2 per event: <= 1/2 first after the third
    assert s.wall_s == 5.0 and s.cpu_s == 2.5
    few = bl.summarise(trials[:1] + trials[3:])
    assert few.learned == 1 and not np.isfinite(few.median)  # more than half censored


def test_whole_study_writes_its_section_last_and_keeps_the_others(tmp_path: Path) -> None:
    from dftseq.study import baselines_study as bs

    out = tmp_path / "out"
    out.mkdir()
    (out / "beyond.md").write_text("# header\n\n<!-- study:scaling -->\nSCALING TEXT\n"
                                   "<!-- /study:scaling -->\n", encoding="utf-8")
    ctx = Context(quick=True, out=out, sweeps_dir=tmp_path / "sweeps")
    factories = {"Q-learning": lambda hyper: (lambda w, s: bl.QLearning(w, s, **hyper))}
    path = bs.run(ctx, factories=factories)
    text = path.read_text(encoding="utf-8")
    assert "SCALING TEXT" in text
    assert text.index("<!-- study:scaling -->") < text.index("<!-- study:baselines -->")
    assert "## Deep-RL baselines" in text and "| chain_n10 | Q-learning |" in text
    for task in bl.TASKS:
        for learner in ("T(λ)", "SARSA(λ)"):
            assert f"| {task} | {learner} |" in text
    data = json.loads((out / "beyond" / "baselines.json").read_text(encoding="utf-8"))
    seeds = bs.Plan.of(True).seeds
    # tasks x learners x seeds, and the engine learners with pick_place's long budget
    assert len(data["trials"]) == (len(bl.TASKS) * 3 + 2) * seeds
    assert "| pick_place | T(λ), 20k |" in text
    assert {t["trial"] for t in data["trials"]} == set(range(seeds))
    assert (out / "beyond" / "baselines.png").is_file()
    # a rerun reuses the finished env trials (the cache) and writes the same table
    cache = ctx.study_dir("baselines") / "trials.jsonl"
    lines = cache.read_text(encoding="utf-8").splitlines()
    assert len(lines) == len(bl.TASKS) * seeds + 1  # evaluation + one tuning trial
    again = bs.run(ctx, factories=factories).read_text(encoding="utf-8")
    assert cache.read_text(encoding="utf-8").splitlines() == lines
    table = [ln for ln in text.splitlines() if ln.startswith("| pick_place |")]
    assert table
    assert [ln.split("|")[:5] for ln in table] == \
        [ln.split("|")[:5] for ln in again.splitlines() if ln.startswith("| pick_place |")]


def test_cli_without_the_extra_exits_2_with_the_hint(monkeypatch, tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from dftseq.cli.main import app
    from dftseq.study import baselines_sb3

    monkeypatch.setattr(baselines_sb3, "available", lambda: False)
    res = CliRunner().invoke(app, ["study", "baselines", "--quick", "--out", str(tmp_path)],
                             catch_exceptions=False)
    assert res.exit_code == 2
    assert "stable-baselines3" in res.stderr and "dftseq[baselines]" in res.stderr
    assert not (tmp_path / "beyond.md").exists()


def test_deep_learners_on_some_tasks_only(tmp_path: Path) -> None:
    from dftseq.errors import UserError
    from dftseq.study import baselines_study as bs

    ctx = Context(quick=True, out=tmp_path / "out", sweeps_dir=tmp_path / "sweeps")
    factories = {"Q-learning": lambda hyper: (lambda w, s: bl.QLearning(w, s, **hyper))}
    text = bs.run(ctx, factories=factories, deep_tasks=("pick_place",)).read_text("utf-8")
    assert "| pick_place | Q-learning |" in text and "| chain_n10 | Q-learning |" not in text
    assert "| chain_n10 | T(λ) |" in text  # the engine learners run every task
    assert "Not measured here:** DQN and PPO on pick_place_high_failure, chain_n10" in text
    assert "--tasks pick_place`" in text
    with pytest.raises(UserError, match="unknown task 'pick'"):
        bs.run(ctx, factories=factories, deep_tasks=("pick",))


def test_cost_sums_every_trial_including_ones_reused_from_the_cache():
    from dftseq.study.baselines_study import trial_cost

    trials = [bl.Trial("t", "DQN", i, -1, 10, 10, wall, cpu)
              for i, (wall, cpu) in enumerate([(2.0, 1.5), (3.0, 0.25), (0.5, 0.5)])]
    assert trial_cost(trials) == (5.5, 2.25)
    assert trial_cost([]) == (0.0, 0.0)
