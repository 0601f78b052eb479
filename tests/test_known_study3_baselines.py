"""Known answers for the deep-RL baselines harness (``study.baselines``) and its SB3 agents
(``study.baselines_sb3``, with stand-in torch / stable-baselines3 modules: the extra need
not be installed): probes, censoring, the engine trials, the tabular Q-learner step by
step, the Kaplan–Meier summary and the figure's artists."""

from __future__ import annotations

import sys
from dataclasses import asdict
from pathlib import Path
from types import ModuleType, SimpleNamespace

import numpy as np
import pytest
from matplotlib.colors import to_rgba

from dftseq.analysis import style
from dftseq.errors import UserError
from dftseq.study import baselines as bl
from dftseq.study import baselines_sb3 as sb3


class Clock:
    """perf_counter / process_time returning the given values in turn."""

    def __init__(self, walls, cpus) -> None:
        self.walls, self.cpus = iter(walls), iter(cpus)
        self.perf_counter = lambda: next(self.walls)
        self.process_time = lambda: next(self.cpus)


def test_constants():
    assert bl.TASKS == ("pick_place", "pick_place_high_failure", "chain_n10")
    assert bl.LABEL_KIND == {"T(λ)": "tlearn", "SARSA(λ)": "sarsa", "DQN": "dqn",
                             "PPO": "ppo"}
    t = bl.Trial("a", "b", 1, 2, 3, 4, 5.0, 6.0)
    assert np.isnan(t.final_fraction)


class _World:
    def __init__(self, correct) -> None:
        self.correct_choice = np.array(correct)
        self.decision_states = np.arange(10, 10 + len(correct))


def test_greedy_fraction_casts_and_compares():
    w = _World([1, 2, 0])
    assert bl.greedy_fraction(w, lambda s: [1.9, 2.0, 1.0]) == pytest.approx(2 / 3)  # 1.9 -> 1
    assert bl.greedy_fraction(w, lambda s: s - 10 + 5) == 0.0
    seen = []
    bl.greedy_fraction(w, lambda s: seen.append(s.tolist()) or np.zeros(3))
    assert seen == [[10, 11, 12]]
    assert bl.greedy_correct(w, lambda s: np.array([1, 2, 0])) is True
    assert bl.greedy_correct(w, lambda s: np.array([1, 2, 1])) is False


# ---------------------------------------------------------------- env and env trials


def test_make_env_is_seeded_with_the_discount_and_the_time_limit():
    import gymnasium as gym

    from dftseq.worlds.abstract import gym_env
    from dftseq.worlds.abstract.examples import pick_place

    world = pick_place()
    env = bl.make_env(world, 0.7, 5)
    assert env.unwrapped.world is world and env.unwrapped.gamma == 0.7
    assert env.spec.id == gym_env.ENV_ID and env.spec.max_episode_steps == 200
    ref = gym.make(gym_env.ENV_ID, world=world, gamma=0.7)
    ref.reset(seed=5)
    ref.action_space.seed(5)
    assert [env.action_space.sample() for _ in range(20)] == \
        [ref.action_space.sample() for _ in range(20)]
    assert _walk(env, world) == _walk(ref, world)
    other = bl.make_env(world, 0.7, 6)
    assert [other.action_space.sample() for _ in range(20)] != \
        [bl.make_env(world, 0.7, 5).action_space.sample() for _ in range(20)]


def _walk(env, world):
    out = []
    for b in range(40):
        s2, r, term, trunc, _ = env.step(b % world.n_behaviours)
        out.append((s2, r))
        if term or trunc:
            env.reset()
    return out


class Probing:
    """Calls ``check`` at steps ``every, 2 every, …`` and stops when it returns True; its
    greedy policy is the next entry of ``policies`` at each probe."""

    def __init__(self, policies) -> None:
        self.policies, self.k, self.calls = list(policies), -1, []

    def train(self, env, budget, every, check):
        self.calls.append((env, budget, every))
        for step in range(every, budget + 1, every):
            self.k += 1
            if check():
                return step
        return budget + 7  # what the agent says it ran is what the trial records

    def greedy(self, obs):
        return np.asarray(self.policies[self.k])


def test_env_trial_records_the_probe_the_fraction_and_the_times(monkeypatch):
    w = _World([1, 2, 0, 1])
    made, agents = [], []
    monkeypatch.setattr(bl, "make_env", lambda world, gamma, seed:
                        made.append((world, gamma, seed)) or "ENV")
    monkeypatch.setattr(bl, "time", Clock([10.0, 12.5], [1.0, 1.75]))

    def factory(world, seed):
        agents.append((world, seed))
        return Probing([[0, 0, 0, 0], [1, 2, 0, 0], [1, 2, 0, 1], [0, 0, 0, 0]])

    t = bl.run_env_trial("task", "L", w, factory, 0.9, 3, 4, 1000, 50)
    seed = int(np.random.SeedSequence([3, 4]).generate_state(1)[0])
    assert agents == [(w, seed)] and made == [(w, 0.9, seed)]
    assert t == bl.Trial("task", "L", 4, 150, 150, 1000, 2.5, 0.75, 1.0)  # third probe
    monkeypatch.setattr(bl, "time", Clock([0.0, 1.0], [0.0, 0.5]))
    never = bl.run_env_trial("task", "L", w, lambda world, seed: Probing(
        [[1, 2, 0, 0], [1, 0, 0, 0]]), 0.9, 3, 4, 100, 50)
    assert never == bl.Trial("task", "L", 4, -1, 107, 100, 1.0, 0.5, 0.5)  # last probe


def test_env_trial_without_any_probe_has_fraction_zero(monkeypatch):
    monkeypatch.setattr(bl, "make_env", lambda world, gamma, seed: None)
    t = bl.run_env_trial("t", "L", _World([0]), lambda w, s: Probing([]), 0.5, 0, 0, 10, 50)
    assert (t.first_correct, t.steps, t.final_fraction) == (-1, 17, 0.0)
    assert 0.0 <= t.wall_s < 5.0 and 0.0 <= t.cpu_s < 5.0


def test_engine_trials_first_fully_correct_checkpoint(monkeypatch):
    from dftseq.learn import engine

    calls = []
    pc = np.array([[0.5, 1.0 - 1e-12, 0.2],        # at the tolerance: correct at 200
                   [0.2, 1.0 - 2e-12, 0.6],        # just below: censored, last 0.6
                   [1.0, 1.0, 1.0]])               # correct at the first checkpoint
    res = SimpleNamespace(trial_ids=np.array([3, 4, 5]), policy_correctness=pc,
                          transitions=np.array([100, 200, 300]))
    monkeypatch.setattr(engine, "run_trials", lambda *a: calls.append(a) or res)
    monkeypatch.setattr(bl, "time", Clock([10.0, 16.0], [1.0, 4.0]))
    out = bl.run_engine_trials("task", "T(λ)", "W", "P", 9, range(3, 6), 1000, 100)
    assert calls == [("W", "P", 9, [3, 4, 5], 1000, 100)]
    assert out == [bl.Trial("task", "T(λ)", 3, 200, 200, 1000, 2.0, 1.0, 1.0),
                   bl.Trial("task", "T(λ)", 4, -1, 1000, 1000, 2.0, 1.0, 0.6),
                   bl.Trial("task", "T(λ)", 5, 100, 100, 1000, 2.0, 1.0, 1.0)]
    assert all(isinstance(t.trial, int) and isinstance(t.first_correct, int) for t in out)


# ---------------------------------------------------------------- Q-learning


class ScriptedEnv:
    """An env whose steps return the scripted (s2, r, term, trunc) and record actions."""

    def __init__(self, start, script, reset_to=0) -> None:
        self.unwrapped = SimpleNamespace(_state=start)
        self.script, self.actions, self.resets, self.reset_to = list(script), [], 0, reset_to

    def step(self, a):
        self.actions.append(a)
        s2, r, term, trunc = self.script.pop(0)
        return s2, r, term, trunc, {}

    def reset(self):
        self.resets += 1
        return self.reset_to, {}


WORLD = SimpleNamespace(n_states=3, n_behaviours=2)


def test_q_learning_defaults():
    q = bl.QLearning(WORLD, 0)
    assert (q.alpha, q.gamma, q.eps, q.decay) == (0.1, 0.9, 1.0, 0.999)
    assert q.q.shape == (3, 2) and not q.q.any()


def test_q_learning_updates_by_hand():
    q = bl.QLearning(WORLD, 0, epsilon0=0.0)
    q.q[0] = [0.0, 1.0]
    q.q[1] = [0.5, 0.0]
    q.q[2] = [3.0, 0.0]
    env = ScriptedEnv(0, [(1, 2.0, False, False), (2, 1.0, True, False), (2, 0.0, False, True)])
    probes = []
    assert q.train(env, 3, 2, lambda: probes.append(1) or False) == 3
    assert env.actions == [1, 0, 1] and env.resets == 2 and probes == [1]
    # step 1: target 2 + 0.9·0.5 = 2.45 -> 1 + 0.1·1.45; step 2 terminal: target 1
    # -> 0.5 + 0.1·0.5; step 3 truncated (bootstraps): 0 + 0.9·3 -> 1.145 + 0.1·(2.7 − 1.145)
    assert q.q[1, 0] == pytest.approx(0.55)
    assert q.q[0, 1] == pytest.approx(1.145 + 0.1 * (2.7 - 1.145))
    assert q.q[2].tolist() == [3.0, 0.0] and q.q[0, 0] == 0.0 and q.q[1, 1] == 0.0


def test_q_learning_stops_at_a_successful_probe_and_starts_from_the_env_state():
    q = bl.QLearning(WORLD, 0, alpha=0.5, gamma=0.5, epsilon0=0.0)
    q.q[2] = [0.0, 4.0]
    q.q[1] = [2.0, 0.0]
    env = ScriptedEnv(2, [(1, 0.0, False, False), (2, 0.0, False, False)] * 3)
    answers = iter([False, True])
    assert q.train(env, 10, 2, lambda: next(answers)) == 4
    assert env.actions == [1, 0, 1, 0]
    # step 1: q[2,1] = 4 + 0.5·(0 + 0.5·2 − 4) = 2.5; step 2: q[1,0] = 2 + 0.5·(1.25 − 2)
    assert q.q[2, 1] == pytest.approx(2.5 + 0.5 * (0.5 * 1.625 - 2.5))
    assert q.q[1, 0] == pytest.approx(1.625 + 0.5 * (0.5 * q.q[2, 1] - 1.625))


def test_q_learning_exploration_draws_and_decay():
    q = bl.QLearning(WORLD, 11, epsilon0=1.0, decay=0.5)
    env = ScriptedEnv(0, [(0, 0.0, False, False)] * 6)
    q.train(env, 6, 100, lambda: True)
    rng = np.random.default_rng(11)
    expected, explored = [], 0
    eps = 1.0
    for _ in range(6):  # rewards 0: the table stays 0, so a greedy step is a tie of both
        if rng.random() < eps:
            expected.append(int(rng.integers(2)))
            explored += 1
        else:
            expected.append(int(rng.choice(np.array([0, 1]))))
        eps *= 0.5
    assert env.actions == expected and 1 <= explored < 6
    assert q.eps == pytest.approx(0.5 ** 6)


def test_q_learning_breaks_ties_at_random_among_the_maxima():
    q = bl.QLearning(SimpleNamespace(n_states=1, n_behaviours=3), 4, epsilon0=0.0)
    q.q[0] = [1.0, 0.0, 1.0]
    got = [q._choose(0) for _ in range(12)]
    rng = np.random.default_rng(4)
    want = []
    for _ in range(12):
        rng.random()
        want.append(int(rng.choice(np.array([0, 2]))))
    assert got == want and set(got) == {0, 2}
    q.eps = 1.0
    assert all(isinstance(q._choose(0), int) for _ in range(3))


def test_q_learning_greedy_unique_maximum_or_minus_one():
    q = bl.QLearning(WORLD, 0)
    q.q[:] = [[0.0, 1.0], [2.0, 2.0], [-1.0, -3.0]]
    assert q.greedy(np.array([0, 1, 2, 0.0])).tolist() == [1, -1, 0, 1]


# ---------------------------------------------------------------- statistics


def _trial(first, budget=1000, learner="L", task="t", wall=1.0, cpu=0.5):
    return bl.Trial(task, learner, 0, first, first if first > 0 else budget, budget, wall, cpu,
                    0.5)


def test_summarise_censors_at_the_largest_budget():
    trials = [_trial(100, 500, task="a", learner="x", wall=2.0, cpu=0.25), _trial(-1, 800),
              _trial(300, 300), _trial(200, 800)]
    s = bl.summarise(trials)
    assert (s.task, s.learner, s.n, s.learned, s.budget) == ("a", "x", 4, 3, 800)
    assert s.median == 200.0  # S: 3/4 after 100, 2/4 after 200
    assert (s.wall_s, s.cpu_s) == (5.0, 1.75)
    from dftseq.analysis.survival import kaplan_meier

    km = kaplan_meier(np.array([100.0, 800.0, 300.0, 200.0]),
                      np.array([False, True, False, False]))
    assert s.median_ci == km.median_ci
    none = bl.summarise([_trial(-1), _trial(-1)])
    assert none.learned == 0 and none.median == np.inf


def test_as_rows_and_load_average(monkeypatch):
    t = bl.Trial("a", "b", 1, 2, 3, 4, 5.0, 6.0, 0.25)
    assert bl.as_rows([t]) == [{"task": "a", "learner": "b", "trial": 1, "first_correct": 2,
                                "steps": 3, "budget": 4, "wall_s": 5.0, "cpu_s": 6.0,
                                "final_fraction": 0.25}] == [asdict(t)]
    assert bl.as_rows([]) == []
    monkeypatch.setattr(bl.os, "getloadavg", lambda: (1.234, 2.346, 0.0))
    assert bl.load_average() == (1.23, 2.35, 0.0)


# ---------------------------------------------------------------- the figure


@pytest.fixture
def captured(monkeypatch):
    figs = {}

    def save(fig, out_dir, stem, output=None):
        figs[stem] = (fig, out_dir)
        return [Path(out_dir) / f"{stem}.png", Path(out_dir) / f"{stem}.svg"]

    monkeypatch.setattr(style, "save", save)
    return figs


def _figure_trials():
    t = []
    for first in (100, -1):
        t.append(_trial(first, learner="T(λ)", task="a"))
    t += [_trial(-1, learner="DQN", task="a"), _trial(-1, learner="DQN", task="a")]
    t += [_trial(100, 20_000, learner="T(λ), 20k", task="a"),
          _trial(5000, 20_000, learner="T(λ), 20k", task="a")]
    t += [_trial(50, learner="Other", task="a")]  # not among the learners: not drawn
    t += [_trial(-1, 2000, learner=lr, task="b") for lr in ("T(λ)", "DQN")]
    t += [_trial(-1, 20_000, learner="T(λ), 20k", task="b")]  # not of the common budget
    return t


def test_kaplan_meier_figure(tmp_path, captured):
    paths = bl.kaplan_meier_figure(_figure_trials(), ["T(λ)", "DQN"], ["a", "b"], tmp_path,
                                   "km")
    assert paths == [tmp_path / "km.png", tmp_path / "km.svg"]
    fig, out_dir = captured["km"]
    assert out_dir == tmp_path
    assert tuple(fig.get_size_inches()) == pytest.approx((2.9 * 2 + 1.6, 2.6))
    a, b = fig.axes
    assert (a.get_title(), b.get_title()) == ("a", "b")
    assert a.get_shared_y_axes().joined(a, b)
    for ax in (a, b):
        assert ax.get_xscale() == "log" and ax.get_xlabel() == "transitions (log scale)"
        assert ax.get_ylim() == pytest.approx((-0.02, 1.02))
    assert a.get_ylabel() == "fraction of trials fully correct"
    assert b.get_ylabel() == ""
    lines = {ln.get_label(): ln for ln in a.get_lines() if not ln.get_label().startswith("_")}
    assert list(lines) == ["T(λ)", "DQN", "T(λ), longer budget", "budget of every learner"]
    start = 1000 / 100  # the smallest budget of all trials / 100
    t = lines["T(λ)"]
    assert t.get_xdata().tolist() == [start, 100, 1000, 1000]
    assert t.get_ydata().tolist() == [0.0, 0.5, 0.5, 0.5]
    assert t.get_drawstyle() == "steps-post" and t.get_linestyle() == "-"
    assert to_rgba(t.get_color()) == to_rgba(style.learner_colour("tlearn"))
    d = lines["DQN"]
    assert d.get_xdata().tolist() == [start, 1000] and d.get_ydata().tolist() == [0.0, 0.0]
    assert to_rgba(d.get_color()) == to_rgba(style.learner_colour("dqn"))
    lg = lines["T(λ), longer budget"]
    assert lg.get_linestyle() == "--"
    assert lg.get_xdata().tolist() == [start, 100, 5000, 20_000]
    assert lg.get_ydata().tolist() == [0.0, 0.5, 1.0, 1.0]
    assert to_rgba(lg.get_color()) == to_rgba(style.learner_colour("tlearn"))
    v = lines["budget of every learner"]
    assert list(v.get_xdata()) == [1000, 1000]
    assert v.get_linestyle() == ":" and v.get_linewidth() == 1.0
    assert to_rgba(v.get_color()) == to_rgba(style.OTHER_COLOUR)
    ticks = [ln for ln in a.get_lines() if ln.get_label().startswith("_")]
    assert [(ln.get_xdata().tolist(), ln.get_ydata().tolist()) for ln in ticks] == [
        ([1000], [0.5]), ([1000], [0.0]), ([20_000], [1.0])]
    for ln in ticks:
        assert ln.get_marker() == "|" and ln.get_markersize() == 9
        assert ln.get_markeredgewidth() == 1.6 and ln.get_linestyle() == "None"
    assert to_rgba(ticks[1].get_color()) == to_rgba(style.learner_colour("dqn"))
    assert len(a.texts) == 0  # only one learner of the common budget has no trial correct
    (txt,) = b.texts
    assert txt.get_text() == "T(λ) and DQN: no trial\ncorrect by 2,000"
    assert txt.get_position() == pytest.approx((start * 1.5, 0.06))
    assert (txt.get_ha(), txt.get_va(), txt.get_color()) == ("left", "bottom", "0.3")
    assert txt.get_fontsize() == pytest.approx(
        __import__("matplotlib").font_manager.FontProperties(size="small").get_size_in_points())
    (legend,) = fig.legends
    assert [x.get_text() for x in legend.get_texts()] == [
        "T(λ)", "DQN", "T(λ), longer budget", "budget of every learner"]
    assert legend.get_frame_on() is False


def test_kaplan_meier_figure_all_four_without_a_trial_correct(tmp_path, captured):
    four = ("T(λ)", "SARSA(λ)", "DQN", "PPO")
    trials = [_trial(-1, 500, learner=lr, task="a") for lr in four]
    bl.kaplan_meier_figure(trials, list(four), ["a"], tmp_path, "k4")
    fig, _ = captured["k4"]
    assert tuple(fig.get_size_inches()) == pytest.approx((2.9 + 1.6, 2.6))
    (ax,) = fig.axes
    (txt,) = ax.texts
    assert txt.get_text() == "all four: no trial\ncorrect by 500"
    colours = [to_rgba(ln.get_color()) for ln in ax.get_lines()[:8:2]]
    assert colours == [to_rgba(style.learner_colour(k)) for k in ("tlearn", "sarsa", "dqn",
                                                                   "ppo")]
    three = [t for t in trials if t.learner != "PPO"]
    bl.kaplan_meier_figure(three, list(four), ["a"], tmp_path, "k3")
    (txt,) = captured["k3"][0].axes[0].texts
    assert txt.get_text() == "T(λ) and SARSA(λ) and DQN: no trial\ncorrect by 500"


def test_kaplan_meier_figure_unknown_learner_is_grey(tmp_path, captured):
    bl.kaplan_meier_figure([_trial(10, 100, learner="Q-learning", task="a")], ["Q-learning"],
                           ["a"], tmp_path, "q")
    (ax,) = captured["q"][0].axes
    line = ax.get_lines()[0]
    assert to_rgba(line.get_color()) == to_rgba(style.OTHER_COLOUR)
    assert line.get_xdata().tolist() == [1.0, 10, 100] and line.get_ydata().tolist() == [
        0.0, 1.0, 1.0]
    assert len(ax.texts) == 0


# ---------------------------------------------------------------- the SB3 agents


def test_sb3_constants_and_availability(monkeypatch):
    assert sb3.ALGORITHMS == ("dqn", "ppo")
    assert sb3.INSTALL_HINT == (
        "pip install 'dftseq[baselines]' (stable-baselines3 and PyTorch; for a CPU build "
        "first: pip install torch --index-url https://download.pytorch.org/whl/cpu)")
    import importlib.util

    asked = []
    monkeypatch.setattr(importlib.util, "find_spec", lambda m: asked.append(m) or "spec")
    assert sb3.available() is True and asked == ["stable_baselines3", "torch"]
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda m: None if m == "torch" else "spec")
    assert sb3.available() is False
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda m: None if m == "stable_baselines3" else "spec")
    assert sb3.available() is False


def test_sb3_require(monkeypatch):
    monkeypatch.setattr(sb3, "available", lambda: False)
    with pytest.raises(UserError) as e:
        sb3.require()
    assert e.value.message == "dftseq study baselines needs stable-baselines3 and PyTorch"
    assert e.value.hint == sb3.INSTALL_HINT
    monkeypatch.setattr(sb3, "available", lambda: True)
    assert sb3.require() is None


def test_sb3_agent_arguments():
    with pytest.raises(ValueError) as e:
        sb3.SB3Agent("a2c", None, 1, 0.9, {})
    assert str(e.value) == "algo 'a2c': expected one of ('dqn', 'ppo')"
    hyper = {"learning_rate": 0.1}
    a = sb3.SB3Agent("ppo", None, np.int64(7), np.float32(0.5), hyper)
    assert (a.algo, a.seed, a.gamma, a.hyper, a.model) == ("ppo", 7, 0.5, hyper, None)
    assert type(a.seed) is int and type(a.gamma) is float


@pytest.fixture
def fake_sb3(monkeypatch):
    """Stand-ins for torch and stable_baselines3: the models record their arguments and
    ``learn`` steps a callback as SB3 does (``num_timesteps`` before ``_on_step``)."""
    log = {"threads": [], "models": []}
    torch = ModuleType("torch")
    torch.set_num_threads = lambda n: log["threads"].append(n)

    class BaseCallback:
        def __init__(self) -> None:
            self.num_timesteps = 0

    class Model:
        def __init__(self, policy, env, **kw) -> None:
            self.args, self.num_timesteps = (type(self).__name__, policy, env, kw), 0
            log["models"].append(self)

        def learn(self, total_timesteps, callback, progress_bar):
            self.learn_args = (total_timesteps, progress_bar)
            for _ in range(total_timesteps + 3):  # SB3 may overshoot (whole rollouts)
                self.num_timesteps += 1
                callback.num_timesteps = self.num_timesteps
                if not callback._on_step():
                    break
            return self

        def predict(self, obs, deterministic):
            self.predicted = (obs.tolist(), deterministic)
            return np.asarray(obs) * 2.0, None

    sb = ModuleType("stable_baselines3")
    sb.DQN = type("DQN", (Model,), {})
    sb.PPO = type("PPO", (Model,), {})
    common = ModuleType("stable_baselines3.common")
    callbacks = ModuleType("stable_baselines3.common.callbacks")
    callbacks.BaseCallback = BaseCallback
    for name, mod in (("torch", torch), ("stable_baselines3", sb),
                      ("stable_baselines3.common", common),
                      ("stable_baselines3.common.callbacks", callbacks)):
        monkeypatch.setitem(sys.modules, name, mod)
    return log


def test_sb3_agent_trains_and_probes_every_steps(fake_sb3):
    a = sb3.SB3Agent("dqn", None, 3, 0.99, {"learning_rate": 1e-3})
    probes = []
    steps = a.train("ENV", 100, 10, lambda: probes.append(1) or len(probes) == 3)
    assert steps == 30 and len(probes) == 3
    (m,) = fake_sb3["models"]
    assert m.args == ("DQN", "MlpPolicy", "ENV", {"gamma": 0.99, "seed": 3, "device": "cpu",
                                                  "verbose": 0, "learning_rate": 1e-3})
    assert m.learn_args == (100, False) and fake_sb3["threads"] == [1]
    assert a.model is m
    out = a.greedy([1, 2])
    assert out.tolist() == [2, 4] and out.dtype == np.int64
    assert m.predicted == ([1, 2], True)


def test_sb3_agent_ppo_never_correct_is_capped_at_the_budget(fake_sb3):
    a = sb3.SB3Agent("ppo", None, 0, 0.5, {})
    probes = []
    assert a.train("E", 20, 5, lambda: probes.append(1) or False) == 20
    assert len(probes) == 4  # at 5, 10, 15, 20 (not at the overshoot 21..23)
    (m,) = fake_sb3["models"]
    assert m.args[0] == "PPO" and m.num_timesteps == 23
