"""Units of the studies: robust statistics (both backends), growth fits, generated tasks
and the expected-value argument of where SARSA breaks."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from dftseq.analysis import robust
from dftseq.build import world_model
from dftseq.spec import spec_from_text
from dftseq.study import expected
from dftseq.study.fit import growth
from dftseq.study.tasks import chain_task, high_failure_task, task_text


@pytest.fixture(params=["rliable", "scipy"])
def backend(request, monkeypatch):
    monkeypatch.setattr(robust, "backend", lambda: request.param)
    return request.param


def test_iqm_is_the_25_percent_trimmed_mean():
    x = np.arange(100.0).reshape(50, 2)
    assert robust.iqm(x) == pytest.approx(stats.trim_mean(x.ravel(), 0.25))
    assert robust.iqm(np.array([0, 0, 1, 1, 1, 1, 100, 100.0])) == pytest.approx(1.0)


def test_interval_is_deterministic_and_brackets_the_point(backend):
    rng = np.random.default_rng(3)
    x = rng.normal(size=(60, 3))
    a, b = robust.interval(x), robust.interval(x)
    assert a == b
    assert a.lo < a.point < a.hi
    assert a.hi - a.lo < 0.5


def test_bootstrap_is_stratified_by_task(backend):
    # task 0 always scores 0, task 1 always 1: a stratified resample keeps 50 of each,
    # so the IQM is 0.5 in every resample (a pooled bootstrap would vary)
    x = np.column_stack([np.zeros(50), np.ones(50)])
    e = robust.interval(x, reps=300)
    assert (e.point, e.lo, e.hi) == (0.5, 0.5, 0.5)


def test_backends_agree():
    rng = np.random.default_rng(4)
    x = rng.random((80, 4))
    with pytest.MonkeyPatch.context() as m:
        m.setattr(robust, "backend", lambda: "scipy")
        s = robust.interval(x)
    with pytest.MonkeyPatch.context() as m:
        m.setattr(robust, "backend", lambda: "rliable")
        r = robust.interval(x)
    assert s.point == r.point
    assert s.lo == pytest.approx(r.lo, abs=0.015) and s.hi == pytest.approx(r.hi, abs=0.015)


def test_profile_and_probability_of_improvement(backend):
    x = np.array([[0.1], [0.5], [0.9], [1.0]])
    np.testing.assert_allclose(robust.profile(x, [0.0, 0.5, 0.95]), [1.0, 0.5, 0.25])
    pts, lo, hi = robust.profile_band(x, np.array([0.0, 0.5]), reps=200)
    assert np.all(lo <= pts) and np.all(pts <= hi)
    better = robust.probability_of_improvement(x + 2.0, x, reps=200)
    assert (better.point, better.lo, better.hi) == (1.0, 1.0, 1.0)
    same = robust.probability_of_improvement(x, x, reps=200)
    assert same.point == 0.5 and same.lo < 0.5 < same.hi


def test_growth_recovers_an_exponential():
    rng = np.random.default_rng(5)
    per_n = {n: np.round(100 * 3.0 ** n * rng.uniform(0.9, 1.1, 200)).astype(np.int64)
             for n in (3, 4, 5, 7)}
    g = growth(per_n, budget=10 ** 9)
    assert g.factor == pytest.approx(3.0, rel=0.05)
    assert g.factor_ci[0] <= g.factor <= g.factor_ci[1]
    assert g.better == "exponential"
    per_n[7][:150] = -1  # most trials of n = 7 never learn: the median is over the budget
    assert growth(per_n, budget=10 ** 9).ns == [3, 4, 5]
    del per_n[5]
    assert growth(per_n, budget=10 ** 9) is None


def test_chain_task_is_the_generalised_failure_model():
    spec = spec_from_text(task_text(chain_task(4, distractors=2)), "generated")
    w = world_model(spec)
    assert spec.behaviours == ["s01", "s02", "s03", "s04", "x1", "x2"]
    assert spec.sequence == ["s01", "s02", "s03", "s04"]
    f = w.fail_prob
    assert np.all(f[:, 0] == 0.05)  # the search: possible from anywhere
    assert f[0, 1] == f[1, 2] == f[2, 3] == 0.05  # the correct next steps
    assert np.all(f[:, 4:] == 1.0)  # distractors: never possible
    assert f[0, 2] == f[3, 1] == f[w.failure_state, 1] == 1.0


def _world(p: float, wrong: bool = True):
    return world_model(spec_from_text(task_text(high_failure_task(p, wrong)), "generated"))


def test_expected_values_fall_with_p_only_for_the_hard_step():
    q0, q7 = (expected.q_values(_world(p), 0.5, 0.0) for p in (0.0, 0.7))
    orient, reach, search = (_world(0).behaviours.index(b)
                             for b in ("orient_arm", "reach", "visual_search"))
    assert q7[orient, reach] < q0[orient, reach]
    assert expected.correct_is_greedy(_world(0.0), 0.5, 0.0)
    assert not expected.correct_is_greedy(_world(0.95), 0.5, 0.0)
    assert q7[orient, search] > 0


def test_crossover_exists_only_with_the_reliable_wrong_option():
    p = expected.crossover(_world, 0.5, 0.0)
    assert 0.5 < p < 0.95
    assert expected.correct_is_greedy(_world(p - 0.01), 0.5, 0.0)
    assert not expected.correct_is_greedy(_world(p + 0.01), 0.5, 0.0)
    assert expected.crossover(lambda q: _world(q, False), 0.5, 0.0) is None
    front = expected.crossover(lambda q: expected.frontier(_world(q), 3), 0.5, 0.0)
    assert front < p  # before the later values are learned the wrong option wins earlier


def test_reproduce_robust_section_reports_the_runs_iqm(tmp_path):
    from dataclasses import replace

    from dftseq.analysis import report_robust
    from dftseq.analysis.report_experiments import all_conditions, run_condition

    conds = {c.name: c for c in all_conditions(True)}
    out = {n: run_condition(replace(conds[n], trials=8, transitions=3000), 0)
           for n in ("pp_tlearn_trace", "pp_sarsa_trace")}
    lines = report_robust.section(out, tmp_path / "figures", tmp_path)
    row = next(line for line in lines if "`pp_tlearn_trace` vs `pp_sarsa_trace`" in line)
    cells = [c.strip() for c in row.strip("|").split("|")]
    iqm_a = stats.trim_mean(out["pp_tlearn_trace"].final_pc, 0.25)
    assert cells[1].startswith(f"{iqm_a:.3f} [")
    speed_b = report_robust.speed(out["pp_sarsa_trace"])
    assert cells[5].startswith(f"{stats.trim_mean(speed_b, 0.25):.3f} [")
    assert "](figures/robust_profiles.png)" in "\n".join(lines)
    assert (tmp_path / "figures" / "robust_profiles.png").stat().st_size > 5000


def _learned(n: int, sets: dict, trials: int = 20, budget: int = 60_000) -> int:
    """Trials of the n-chain (B = n) whose policy is fully correct to the end of the run."""
    from dftseq.build import learner_params
    from dftseq.learn.engine import run_trials
    from dftseq.spec.overrides import apply_overrides

    texts = [f"{k}={str(v).lower() if isinstance(v, bool) else v}" for k, v in sets.items()]
    data = apply_overrides(chain_task(n), texts)
    spec = spec_from_text(task_text(data), "chain.yaml")
    res = run_trials(world_model(spec), learner_params(spec), 0, trials, budget, 5000)
    return int((res.convergence_transition >= 0).sum())


def test_the_documented_remedy_learns_a_chain_the_paper_settings_do_not():
    """beyond.md §4: with ε per state (decay 0.998) and α 0.2, T(λ) learns the 12-chain in
    every trial, where the paper's T(λ) learns it in few (its exploration has decayed
    before the frontier reaches the end); the remedy is a valid spec override set."""
    from dftseq.study import remedies

    rem, kind = remedies.BEST
    assert kind == "tlearn" and rem in remedies.REMEDIES
    sets = remedies.REMEDIES[rem][1]
    paper = _learned(12, {"learner.kind": "tlearn"})
    remedy = _learned(12, {"learner.kind": "tlearn", **sets})
    assert remedy == 20
    assert paper <= 10


def test_a_study_rewrites_only_its_section_and_keeps_the_notes_between(tmp_path):
    from dftseq.study import beyond

    beyond.write_section(tmp_path, "remedies", "## 4. old")
    beyond.write_section(tmp_path, "scaling", "## 1. old")
    path = tmp_path / beyond.FILENAME
    text = path.read_text(encoding="utf-8").replace(
        "<!-- /study:scaling -->\n", "<!-- /study:scaling -->\n\nA note on scaling.\n", 1)
    path.write_text(text + "\nA note after the last section.\n", encoding="utf-8")
    beyond.write_section(tmp_path, "scaling", "## 1. new")
    beyond.write_section(tmp_path, "failure", "## 2. new")
    text = path.read_text(encoding="utf-8")
    assert beyond.sections(text) == {"scaling": "## 1. new", "failure": "## 2. new",
                                     "remedies": "## 4. old"}
    assert beyond.notes(text) == {"scaling": "A note on scaling.", "failure": "",
                                  "remedies": "A note after the last section."}
    assert text.index("A note on scaling.") < text.index("<!-- study:failure -->")
    beyond.write_section(tmp_path, "failure", "## 2. new")
    assert path.read_text(encoding="utf-8") == text  # rewriting the same is a fixed point
