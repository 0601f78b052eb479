"""Known answers for ``dftseq study baselines`` (``study.baselines_study``): the plans and
grids, the trial cache, tuning and evaluation with stand-in trials (no learner runs), the
whole driver's data file and log, and the exact text of its section."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dftseq.errors import UserError
from dftseq.study import baselines_sb3
from dftseq.study import baselines_study as bs
from dftseq.study.baselines import TASKS, Summary, Trial
from dftseq.study.core import Context


def ctx(tmp_path: Path, quick: bool = True, seed: int = 0) -> Context:
    return Context(quick=quick, out=tmp_path / "out", sweeps_dir=tmp_path / "sw", seed=seed)


def test_constants_and_grids():
    assert (bs.NAME, bs.GAMMA, bs.TUNE_OFFSET, bs.CACHE_VERSION) == ("baselines", 0.99, 1000, 2)
    assert bs.ENGINE == {"T(λ)": "tlearn", "SARSA(λ)": "sarsa"}
    assert bs.GRIDS == {
        "DQN": [{"learning_rate": 1e-4, "exploration_fraction": 0.1,
                 "target_update_interval": 10000, "train_freq": 4},
                {"learning_rate": 1e-3, "exploration_fraction": 0.1,
                 "target_update_interval": 1000, "train_freq": 4},
                {"learning_rate": 1e-3, "exploration_fraction": 0.3,
                 "target_update_interval": 1000, "train_freq": 4},
                {"learning_rate": 1e-3, "exploration_fraction": 0.1,
                 "target_update_interval": 250, "train_freq": 1}],
        "PPO": [{"learning_rate": 3e-4, "n_steps": 2048, "ent_coef": 0.0},
                {"learning_rate": 3e-4, "n_steps": 256, "ent_coef": 0.0},
                {"learning_rate": 1e-3, "n_steps": 256, "ent_coef": 0.01},
                {"learning_rate": 1e-3, "n_steps": 128, "ent_coef": 0.0}]}


def test_plans():
    q = bs.Plan.of(True)
    assert q == bs.Plan(2, {"pick_place": 2000, "pick_place_high_failure": 2000,
                            "chain_n10": 2000}, {"pick_place": 20_000}, 100, 1, 2000,
                        {"DQN": bs.GRIDS["DQN"][:2], "PPO": bs.GRIDS["PPO"][:2]})
    f = bs.Plan.of(False)
    assert f == bs.Plan(10, {"pick_place": 10_000, "pick_place_high_failure": 50_000,
                             "chain_n10": 50_000},
                        {"pick_place": 20_000, "pick_place_high_failure": 150_000,
                         "chain_n10": 200_000}, 100, 1, 10_000)
    assert f.grids is bs.GRIDS
    assert bs.Plan(1, {}, {}, 1, 1, 1).grids is bs.GRIDS


def test_sb3_factories_make_sb3_agents_with_the_discount():
    fs = bs.sb3_factories()
    assert list(fs) == ["DQN", "PPO"]
    hyper = {"learning_rate": 0.5}
    a = fs["DQN"](hyper)("W", 7)
    assert isinstance(a, baselines_sb3.SB3Agent)
    assert (a.algo, a.seed, a.gamma, a.hyper) == ("dqn", 7, 0.99, hyper)
    assert fs["PPO"]({})("W", 1).algo == "ppo"


def test_task_spec_and_world(tmp_path):
    c = ctx(tmp_path)
    spec = bs.task_spec(c, "pick_place")
    assert spec.name == "pick_place" and spec.learner.kind == "tlearn"
    assert bs.task_spec(c, "pick_place", "sarsa").learner.kind == "sarsa"
    chain = bs.task_spec(c, "chain_n10", "sarsa")
    assert chain.name == "chain_n10_b10" and chain.learner.kind == "sarsa"
    assert (c.study_dir("baselines") / "tasks" / "chain_n10_b10.yaml").is_file()
    w = bs.world_of(c, "chain_n10")
    assert w.n_behaviours == 10 and len(w.sequence) == 10


def _t(first, budget=1000, frac=0.5, learner="L", task="t", trial=0, wall=1.0, cpu=0.5):
    return Trial(task, learner, trial, first, first if first > 0 else budget, budget, wall, cpu,
                 frac)


def test_rmst_and_score():
    assert bs.rmst([_t(100), _t(-1, budget=400)]) == 250.0
    assert isinstance(bs.rmst([_t(3)]), float)
    t = bs.Tuned("L", {}, [_t(100, frac=1.0), _t(-1, frac=0.2), _t(300, frac=1.0)])
    assert t.score == (2, -(100 + 1000 + 300) / 3, pytest.approx(2.2 / 3))
    assert type(t.score[0]) is int and type(t.score[2]) is float


def test_cache_key_get_and_reload(tmp_path):
    assert bs.Cache.key("tune", 2, {"b": 1, "a": 2}, Path("x"), 5) == \
        '["tune", 2, {"a": 2, "b": 1}, "x", 5]'
    path = tmp_path / "d" / "e" / "trials.jsonl"
    cache = bs.Cache(path)
    assert cache.rows == {} and cache.path == path and not path.exists()
    calls = []
    t1 = _t(100, trial=1)
    got = cache.get("k1", lambda: calls.append(1) or t1)
    assert got is t1 and calls == [1]
    assert cache.get("k1", lambda: calls.append(2) or _t(5)) is t1 and calls == [1]
    t2 = _t(-1, trial=2, frac=0.25)
    cache.get("k2", lambda: t2)
    lines = path.read_text(encoding="utf-8").splitlines()
    assert lines == [json.dumps({"key": "k1", "trial": t1.__dict__}),
                     json.dumps({"key": "k2", "trial": t2.__dict__})]
    path.write_text(path.read_text(encoding="utf-8") + "\n  \n", encoding="utf-8")
    again = bs.Cache(path)
    assert again.rows == {"k1": t1, "k2": t2}
    assert again.get("k2", lambda: pytest.fail("recomputed")) == t2
    assert bs.Cache(tmp_path / "d").rows == {}  # a directory is no cache file


@pytest.fixture
def fake_env_trials(monkeypatch):
    """run_env_trial: learned at 100 with a learning rate of 1e-3, else censored; the last
    probe's fraction is n_steps / 4096 (PPO) or 0.5."""
    calls = []

    def run_env_trial(task, learner, world, factory, gamma, root, trial, budget, every):
        calls.append((task, learner, world, factory, gamma, root, trial, budget, every))
        hyper = factory[1]
        first = 100 if hyper.get("learning_rate") == 1e-3 else -1
        frac = hyper.get("n_steps", 2048) / 4096
        return Trial(task, learner, trial, first, first if first > 0 else budget, budget,
                     1.0, 0.5, frac)

    monkeypatch.setattr(bs, "run_env_trial", run_env_trial)
    monkeypatch.setattr(bs, "world_of", lambda c, task: ("world", task))
    return calls


FACTORIES = {"DQN": lambda hyper: ("agent", hyper), "PPO": lambda hyper: ("agent", hyper),
             "Other": lambda hyper: ("agent", hyper)}


def test_tune_every_configuration_on_pick_place_with_the_tuning_ids(tmp_path, fake_env_trials):
    c = ctx(tmp_path, seed=3)
    plan = bs.Plan(2, {}, {}, 50, 2, 700, {"DQN": bs.GRIDS["DQN"][:2], "PPO": []})
    logged = []
    cache = bs.Cache(tmp_path / "c.jsonl")
    out = bs.tune(c, plan, FACTORIES, logged.append, cache)
    assert list(out) == ["DQN", "PPO", "Other"]
    assert [t.hyper for t in out["DQN"]] == bs.GRIDS["DQN"][:2]
    assert out["PPO"] == [] and [t.hyper for t in out["Other"]] == [{}]
    assert [t.learner for v in out.values() for t in v] == ["DQN", "DQN", "Other"]
    g0, g1 = bs.GRIDS["DQN"][:2]
    assert fake_env_trials[:4] == [
        ("pick_place", "DQN", ("world", "pick_place"), ("agent", g0), 0.99, 3, 1000, 700, 50),
        ("pick_place", "DQN", ("world", "pick_place"), ("agent", g0), 0.99, 3, 1001, 700, 50),
        ("pick_place", "DQN", ("world", "pick_place"), ("agent", g1), 0.99, 3, 1000, 700, 50),
        ("pick_place", "DQN", ("world", "pick_place"), ("agent", g1), 0.99, 3, 1001, 700, 50)]
    assert len(fake_env_trials) == 6
    assert [t.trial for t in out["DQN"][1].trials] == [1000, 1001]
    assert logged == [
        "baselines: tune DQN {'learning_rate': 0.0001, 'exploration_fraction': 0.1, "
        "'target_update_interval': 10000, 'train_freq': 4}: learned 0/2, RMST 700",
        "baselines: tune DQN {'learning_rate': 0.001, 'exploration_fraction': 0.1, "
        "'target_update_interval': 1000, 'train_freq': 4}: learned 2/2, RMST 100",
        "baselines: tune Other {}: learned 0/2, RMST 700"]
    keys = list(cache.rows)
    assert keys[0] == bs.Cache.key("tune", 2, "DQN", g0, 1000, 700, 50, 3)
    assert keys[-1] == bs.Cache.key("tune", 2, "Other", {}, 1001, 700, 50, 3)
    bs.tune(c, plan, FACTORIES, logged.append, cache)  # everything from the cache
    assert len(fake_env_trials) == 6


@pytest.fixture
def fake_engine(monkeypatch):
    from dftseq import build

    calls = []

    def run_engine_trials(task, label, world, params, root, trials, budget, every):
        calls.append((task, label, world, params, root, list(trials), budget, every))
        return [Trial(task, label, i, 200, 200, budget, 0.5, 0.25, 1.0) for i in trials]

    monkeypatch.setattr(bs, "run_engine_trials", run_engine_trials)
    monkeypatch.setattr(bs, "task_spec", lambda c, task, kind=None: ("spec", task, kind))
    monkeypatch.setattr(build, "world_model", lambda spec: ("W", spec))
    monkeypatch.setattr(build, "learner_params", lambda spec: ("P", spec))
    return calls


def test_evaluate_runs_every_learner_on_every_task(tmp_path, fake_env_trials, fake_engine):
    c = ctx(tmp_path, seed=5)
    plan = bs.Plan(2, {"pick_place": 300, "pick_place_high_failure": 400, "chain_n10": 500},
                   {"chain_n10": 20_500}, 10, 1, 1)
    best = {"DQN": {"learning_rate": 1e-3}, "PPO": {"n_steps": 1024}}
    logged = []
    trials = bs.evaluate(c, plan, {k: FACTORIES[k] for k in ("DQN", "PPO")}, best,
                         logged.append, bs.Cache(tmp_path / "c.jsonl"), ("pick_place",
                                                                         "chain_n10"))
    spec = ("spec", "pick_place", "tlearn")
    assert fake_engine[0] == ("pick_place", "T(λ)", ("W", spec), ("P", spec), 5, [0, 1], 300,
                              10)
    sarsa = ("spec", "pick_place_high_failure", "sarsa")
    assert fake_engine[3] == ("pick_place_high_failure", "SARSA(λ)", ("W", sarsa),
                              ("P", sarsa), 5, [0, 1], 400, 10)
    assert [(a[0], a[1], a[6]) for a in fake_engine] == [
        ("pick_place", "T(λ)", 300), ("pick_place", "SARSA(λ)", 300),
        ("pick_place_high_failure", "T(λ)", 400), ("pick_place_high_failure", "SARSA(λ)", 400),
        ("chain_n10", "T(λ)", 500), ("chain_n10", "T(λ), 20k", 20_500),
        ("chain_n10", "SARSA(λ)", 500), ("chain_n10", "SARSA(λ), 20k", 20_500)]
    assert fake_env_trials[0] == ("pick_place", "DQN", ("world", "pick_place"),
                                  ("agent", best["DQN"]), 0.99, 5, 0, 300, 10)
    assert fake_env_trials[-1] == ("chain_n10", "PPO", ("world", "chain_n10"),
                                   ("agent", best["PPO"]), 0.99, 5, 1, 500, 10)
    assert len(fake_env_trials) == 8
    order = [(t.task, t.learner, t.trial) for t in trials]
    assert order[:8] == [("pick_place", lr, i) for lr in ("T(λ)", "SARSA(λ)", "DQN", "PPO")
                         for i in (0, 1)]
    assert order[8:12] == [("pick_place_high_failure", lr, i) for lr in ("T(λ)", "SARSA(λ)")
                           for i in (0, 1)]
    assert len(order) == 8 + 4 + 12
    assert logged == ["baselines: pick_place DQN: learned 2/2",
                      "baselines: pick_place PPO: learned 0/2",
                      "baselines: chain_n10 DQN: learned 2/2",
                      "baselines: chain_n10 PPO: learned 0/2"]


def test_long_label():
    assert bs.long_label("T(λ)", 150_000) == "T(λ), 150k"
    assert bs.long_label("SARSA(λ)", 20_999) == "SARSA(λ), 20k"


def test_run_refuses_bad_tasks_and_a_file_out(tmp_path):
    c = ctx(tmp_path)
    with pytest.raises(UserError) as e:
        bs.run(c, factories={}, deep_tasks=("pick_place", "pick", "nope"))
    assert e.value.message == "--tasks: unknown task 'pick'"
    assert e.value.hint == "choose from pick_place, pick_place_high_failure, chain_n10"
    with pytest.raises(UserError) as e:
        bs.run(c, factories={}, deep_tasks=())
    assert e.value.message == "--tasks: no task given"
    assert e.value.hint == "choose from pick_place, pick_place_high_failure, chain_n10"
    (tmp_path / "out").write_text("x")
    with pytest.raises(UserError) as e:
        bs.run(c, factories={}, deep_tasks=("nope",))
    assert e.value.message == f"--out {tmp_path / 'out'}: not a directory"


def test_run_without_factories_needs_the_extra(tmp_path, monkeypatch):
    seen = []

    def require():
        seen.append("require")
        raise UserError("missing")

    monkeypatch.setattr(baselines_sb3, "require", require)
    with pytest.raises(UserError, match="missing"):
        bs.run(ctx(tmp_path))
    assert seen == ["require"]


def _figure(trials, learners, tasks, out_dir, stem):
    out_dir.mkdir(parents=True, exist_ok=True)  # as save() does
    return [Path("f.png")]


def test_run_end_to_end_with_stand_ins(tmp_path, monkeypatch, fake_env_trials, fake_engine):
    monkeypatch.setattr(baselines_sb3, "require", lambda: None)
    monkeypatch.setattr(bs, "sb3_factories", lambda: {k: FACTORIES[k] for k in ("DQN", "PPO")})
    monkeypatch.setattr(bs, "load_average", lambda: (1.0, 2.0, 3.0))
    monkeypatch.setattr(bs, "versions", lambda: {"python": "3"})
    figs, sections = [], []
    monkeypatch.setattr(bs, "kaplan_meier_figure", lambda *a: figs.append(a) or _figure(*a))
    monkeypatch.setattr(bs, "section", lambda *a: sections.append(a) or "## B\n")
    c = ctx(tmp_path, seed=2)
    logged = []
    path = bs.run(c, logged.append)
    assert path == c.out / "beyond.md"
    assert "<!-- study:baselines -->\n## B\n<!-- /study:baselines -->" in path.read_text()
    (fa,) = figs
    trials = fa[0]
    assert fa[1:] == (["T(λ)", "SARSA(λ)", "DQN", "PPO"], TASKS, c.fig_dir, "baselines")
    assert len(trials) == 12 + 8 + 8
    (sa,) = sections
    sc, plan, tuned, best, summaries, figures, cost, deep = sa
    assert sc is c and plan == bs.Plan.of(True) and figures == [Path("f.png")]
    assert deep == TASKS
    assert best == {"DQN": bs.GRIDS["DQN"][1], "PPO": bs.GRIDS["PPO"][0]}
    assert [(s.task, s.learner, s.n) for s in summaries] == [
        ("pick_place", lr, 2) for lr in ("T(λ)", "T(λ), 20k", "SARSA(λ)", "SARSA(λ), 20k",
                                         "DQN", "PPO")] + [
        (task, lr, 2) for task in TASKS[1:] for lr in ("T(λ)", "SARSA(λ)", "DQN", "PPO")]
    # engine trials 16 × (0.5, 0.25), env trials 12 + 4 tuning × (1.0, 0.5)
    assert cost == (24.0, 12.0)
    data = json.loads((c.fig_dir / "baselines.json").read_text(encoding="utf-8"))
    assert (c.fig_dir / "baselines.json").read_text(encoding="utf-8").startswith(
        '{\n "study": "baselines",\n "quick": true,\n "plan": {\n  "seeds": 2,')
    assert (c.fig_dir / "baselines.json").read_text(encoding="utf-8").endswith("}\n")
    assert list(data) == ["study", "quick", "plan", "best", "tuning", "trials", "wall_s",
                          "cpu_s", "load_average", "versions"]
    assert data["plan"]["budgets"] == {"pick_place": 2000, "pick_place_high_failure": 2000,
                                       "chain_n10": 2000}
    assert data["best"] == {"DQN": bs.GRIDS["DQN"][1], "PPO": bs.GRIDS["PPO"][0]}
    assert [(t["learner"], t["hyper"]) for t in data["tuning"]] == [
        ("DQN", g) for g in bs.GRIDS["DQN"][:2]] + [("PPO", g) for g in bs.GRIDS["PPO"][:2]]
    assert data["tuning"][1]["trials"] == [{
        "task": "pick_place", "learner": "DQN", "trial": 1000, "first_correct": 100,
        "steps": 100, "budget": 2000, "wall_s": 1.0, "cpu_s": 0.5, "final_fraction": 0.5}]
    assert len(data["trials"]) == 28 and data["trials"][0]["learner"] == "T(λ)"
    assert (data["wall_s"], data["cpu_s"]) == (24.0, 12.0)
    assert data["load_average"] == [1.0, 2.0, 3.0] and data["versions"] == {"python": "3"}
    assert logged[:4] == [
        "baselines: tune DQN {'learning_rate': 0.0001, 'exploration_fraction': 0.1, "
        "'target_update_interval': 10000, 'train_freq': 4}: learned 0/1, RMST 2000",
        "baselines: tune DQN {'learning_rate': 0.001, 'exploration_fraction': 0.1, "
        "'target_update_interval': 1000, 'train_freq': 4}: learned 1/1, RMST 100",
        "baselines: tune PPO {'learning_rate': 0.0003, 'n_steps': 2048, 'ent_coef': 0.0}: "
        "learned 0/1, RMST 2000",
        "baselines: tune PPO {'learning_rate': 0.0003, 'n_steps': 256, 'ent_coef': 0.0}: "
        "learned 0/1, RMST 2000"]
    assert logged[4] == "baselines: pick_place DQN: learned 2/2" and len(logged) == 11
    assert logged[-1] == f"baselines: 24 s wall, 12 s CPU -> {path}"
    cache = c.study_dir("baselines") / "trials.jsonl"
    assert len(cache.read_text(encoding="utf-8").splitlines()) == 12 + 4
    n = len(fake_env_trials)
    bs.run(c)  # a rerun (no log) reuses every env trial
    assert len(fake_env_trials) == n == 16


def test_run_with_some_deep_tasks(tmp_path, monkeypatch, fake_env_trials, fake_engine):
    monkeypatch.setattr(bs, "kaplan_meier_figure", _figure)
    sections = []
    monkeypatch.setattr(bs, "section", lambda *a: sections.append(a) or "## B\n")
    bs.run(ctx(tmp_path), factories={"DQN": FACTORIES["DQN"]}, deep_tasks=("chain_n10",))
    assert sections[0][-1] == ("chain_n10",)
    assert {(a[0], a[1]) for a in fake_env_trials} == {("pick_place", "DQN"),
                                                        ("chain_n10", "DQN")}


def test_trial_cost_and_versions(monkeypatch):
    from importlib import metadata

    assert bs.trial_cost([_t(1, wall=2.5, cpu=1.0), _t(1, wall=0.5, cpu=0.25)]) == (3.0, 1.25)
    assert bs.trial_cost([]) == (0.0, 0.0)

    def version(dist):
        if dist == "torch":
            raise metadata.PackageNotFoundError(dist)
        return f"v-{dist}"

    monkeypatch.setattr(bs.platform, "python_version", lambda: "3.99.0")
    monkeypatch.setattr(bs.metadata, "version", version)
    v = bs.versions()
    assert list(v.items()) == [("python", "3.99.0"), ("stable-baselines3", "v-stable-baselines3"),
                               ("gymnasium", "v-gymnasium"), ("numpy", "v-numpy")]


def _summary(median, ci, budget=1000, task="pick_place", learner="T(λ)", n=2, learned=1,
             wall=1.25, cpu=0.0555):
    return Summary(task, learner, n, learned, median, ci, budget, wall, cpu)


def test_number_and_median_texts():
    assert bs._t(np.inf) == "–" and bs._t(np.nan) == "–" and bs._t(-np.inf) == "–"
    assert bs._t(12345.6) == "12,346" and bs._t(0.4) == "0"
    assert bs._median(_summary(np.inf, (np.inf, np.inf), 20_000)) == "> 20,000 (not reached)"
    assert bs._median(_summary(1500.0, (1200.0, 3400.0))) == "1,500 [1,200, 3,400]"
    assert bs._median(_summary(1500.0, (1200.0, np.inf), 2000)) == "1,500 [1,200, > 2,000]"
    assert bs._median(_summary(1500.0, (np.inf, np.inf), 2000)) == "1,500 [–, > 2,000]"


def _tuned():
    t = bs.Tuned("DQN", {"learning_rate": 1e-3, "train_freq": 4},
                 [_t(100, frac=1.0), _t(-1, budget=2000, frac=0.25)])
    u = bs.Tuned("DQN", {"learning_rate": 1e-4, "train_freq": 4}, [_t(-1, 1500, frac=0.5)] * 2)
    d = bs.Tuned("Q", {}, [_t(1234, 2000, frac=1.0)])
    return {"DQN": [t, u], "Q": [d]}


def test_section_text(tmp_path, monkeypatch):
    monkeypatch.setattr(bs, "load_average", lambda: (1.24, 0.46, 0.12))
    monkeypatch.setattr(bs, "versions", lambda: {"python": "3.12.1", "numpy": "2.0"})
    c = ctx(tmp_path, quick=True, seed=4)
    plan = bs.Plan(3, {}, {}, 100, 2, 2000)
    tuned = _tuned()
    best = {"DQN": {"learning_rate": 1e-3, "train_freq": 4}, "Q": {}}
    sums = [_summary(1500.0, (1200.0, np.inf), 2000, n=3, learned=2),
            _summary(np.inf, (np.inf, np.inf), 50_000, task="chain_n10", learner="DQN", n=3,
                     learned=0, wall=1234.5, cpu=0.000123)]
    md = bs.section(c, plan, tuned, best, sums, [Path("x/baselines.svg"),
                                                 Path("x/baselines.png")],
                    (12.4, 34.6), ("pick_place",))
    lines = md.split("\n")
    assert lines[:10] == [
        "## Deep-RL baselines: DQN and PPO against T(λ) and SARSA(λ)", "",
        "Rerun: `dftseq study baselines --quick --tasks pick_place` (needs `pip install "
        "'dftseq[baselines]'`, see docs/install.md). Measured: transitions (attempted "
        "behaviours) until the greedy policy is fully correct in every decision state, probed "
        "every 100 transitions for every learner (so each time is known to within 100); a "
        "trial stops at its first fully correct probe. A trial not correct within its budget "
        "is right-censored; medians are Kaplan–Meier with 95 % CIs (Brookmeyer–Crowley; "
        "`dftseq.analysis.survival`), over 3 trials (root seed 4, trial ids 0–2, the same for "
        "every learner).", "",
        "T(λ) and SARSA(λ) are dftseq's engine with each task's settings (the paper's: α 0.05, "
        "γ 0.5, λ 0.95, ε0 0.999, the task's decay, step shaping +1/+100). DQN and PPO "
        "(Stable-Baselines3, `MlpPolicy`, one CPU thread) train on the Gymnasium env "
        "`dftseq/BehaviourSequence-v0` with its default reward, final reward plus "
        "potential-based shaping with γ = 0.99 (the learners' discount), whose optimum is the "
        "task (docs/learning.md); the greedy policy is `predict(obs, deterministic=True)`.",
        "",
        "**Not measured here:** DQN and PPO on pick_place_high_failure, chain_n10 (not run "
        "within this run's compute; `dftseq study baselines` without `--tasks` runs them, "
        "reusing the finished trials).", "",
        "| task | learner | learned | median transitions [95 % CI] | budget | wall s | CPU s |",
        "|---|---|---|---|---|---|---|"]
    assert lines[10:12] == [
        "| pick_place | T(λ) | 2/3 | 1,500 [1,200, > 2,000] | 2,000 | 1.25 | 0.0555 |",
        "| chain_n10 | DQN | 0/3 | > 50,000 (not reached) | 50,000 | 1.23e+03 | 0.000123 |"]
    assert lines[12:18] == [
        "", "Every learner has the same budget per task; the rows \"T(λ), 150k\" etc. are the "
        "engine learners again with the paper's budgets (20k, 150k; 200k for the chain); the "
        "deep learners' budgets are what about an hour of the 2 cores allows (DQN ≈ 4 ms, "
        "PPO ≈ 1.3 ms of CPU per step, most of it gradient steps). Wall and CPU time are "
        "totals over the trials (the engine runs its trials as one batch; its time is shared "
        "equally). The deep learners' time is dominated by gradient steps; measured with load "
        "average 1.2 / 0.5 / 0.1 (1/5/15 min) on 2 shared cores at the end of the run.", "",
        "**Tuning** (on pick_place, 2 trial(s) per configuration, ids from 1000, disjoint from "
        "the evaluation's; budget 2,000; score = trials learned, then the restricted mean "
        "min(T, budget), then the fraction of decision states correct at the budget); SB3 "
        "defaults otherwise (DQN: buffer 10⁶, learning_starts 100, batch 32, gradient_steps 1; "
        "PPO: batch 64, 10 epochs, clip 0.2):", "",
        "| learner | configuration | learned | restricted mean | correct at the end | chosen |"]
    assert lines[18:22] == [
        "|---|---|---|---|---|---|",
        "| DQN | learning_rate 0.001, train_freq 4 | 1/2 | 1,050 | 0.62 | ✓ |",
        "| DQN | learning_rate 0.0001, train_freq 4 | 0/2 | 1,500 | 0.50 |  |",
        "| Q | defaults | 1/1 | 1,234 | 1.00 | ✓ |"]
    assert lines[22:] == [
        "", "![Fraction of trials fully correct (1 − Kaplan–Meier survival) against "
        "transitions, per task and learner](beyond/baselines.png)", "",
        "*Fraction of the 3 trials whose greedy policy is fully correct by a given number of "
        "transitions (1 − Kaplan–Meier survival). Each line ends in a tick at its learner's "
        "budget, where the trials not yet correct are censored; the dotted line is the budget "
        "every learner had, dashed lines the engine learners again with a longer one. T(λ) "
        "and SARSA(λ) share their random streams, so their solid lines often lie on top of "
        "each other.*", "",
        "Cost: 12 s wall, 35 s CPU, summed over the trials (tuning included; a trial reused "
        "from an earlier run counts with the time it took then). Versions: python 3.12.1, "
        "numpy 2.0."]


def test_section_of_a_full_run_has_no_tasks_option_and_no_missing_note(tmp_path, monkeypatch):
    monkeypatch.setattr(bs, "load_average", lambda: (0.0, 0.0, 0.0))
    monkeypatch.setattr(bs, "versions", lambda: {})
    c = ctx(tmp_path, quick=False)
    md = bs.section(c, bs.Plan(1, {}, {}, 10, 1, 10), {}, {}, [], [Path("only.svg")],
                    (0.0, 0.0))
    lines = md.split("\n")
    assert lines[2].startswith("Rerun: `dftseq study baselines` (needs")
    assert "trial ids 0–0," in lines[2]
    assert lines[6] == "| task | learner | learned | median transitions [95 % CI] | budget | " \
                       "wall s | CPU s |"
    assert not any("Not measured" in ln for ln in lines)
    assert "](beyond/only.svg)" in md
    assert lines[-1].endswith("Versions: .")
    md = bs.section(c, bs.Plan(1, {}, {}, 10, 1, 10), {}, {}, [], [Path("a.png")], (0.0, 0.0),
                    ("chain_n10", "pick_place", "pick_place_high_failure"))
    assert "--tasks chain_n10,pick_place,pick_place_high_failure`" in md
    assert "**Not measured here:**" not in md
