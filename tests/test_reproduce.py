"""`dftseq reproduce`: the claim checks on hand-made outcomes, and the quick report end
to end through the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from dftseq.analysis import report_claims as RC
from dftseq.analysis.report_experiments import Condition, Outcome
from dftseq.learn.engine import Results


def _outcome(name: str, final_pc: np.ndarray, discovery: np.ndarray | None = None,
             transitions: int = 5000) -> Outcome:
    """An outcome whose curve is 0 and then ``final_pc`` at the last checkpoint."""
    t = final_pc.size
    x = np.array([transitions // 2, transitions])
    pc = np.stack([np.zeros(t), final_pc], axis=1)
    disc = np.where(final_pc > 0, 100, -1) if discovery is None else discovery
    res = Results(trial_ids=np.arange(t), transitions=x, policy_correctness=pc,
                  margins=np.zeros((t, 2, 4)), cumulative_reward=np.zeros((t, 2)),
                  epsilon=np.zeros((t, 2)), episodes=np.zeros((t, 2), dtype=np.int64),
                  time_steps=np.zeros((t, 2), dtype=np.int64), values=np.zeros((t, 2, 5, 5)),
                  discovery_transition=disc, discovery_time_step=disc)
    cond = Condition(name, "four_behaviors.yaml", (), t, transitions, transitions // 2, name)
    return Outcome(cond, res, {}, 0.0)


@pytest.mark.parametrize(("n_failed", "verdict"), [(20, RC.HELD), (12, RC.PARTLY),
                                                   (5, RC.NOT_HELD)])
def test_fails_half_verdict_follows_the_data(n_failed, verdict):
    final = np.ones(20)
    final[:n_failed] = 0.5
    out = {"fig3_nosh_0.996_random": _outcome("fig3_nosh_0.996_random", final)}
    claim = RC.fig3_noshaping_fast_fails_half(out, "random")
    assert claim.verdict == verdict
    assert claim.numbers["failure_rate"] == n_failed / 20
    assert f"({n_failed}/20)" in claim.measured


def test_exposure_mean_is_events_over_exposure():
    # events at 10 and 30, two trials censored at horizon 100: (10 + 30 + 200) / 2
    assert RC.exposure_mean(np.array([10, -1, 30, -1]), 100) == 120.0
    assert RC.exposure_mean(np.array([-1, -1]), 100) == float("inf")


def test_high_failure_verdicts():
    t_ok, s_bad = np.ones(30), np.zeros(30)
    out = {"hf_tlearn": _outcome("hf_tlearn", t_ok, transitions=150_000),
           "hf_sarsa": _outcome("hf_sarsa", s_bad, transitions=150_000)}
    assert RC.high_failure(out).verdict == RC.HELD
    s_half = np.r_[np.ones(15), np.zeros(15)]
    out["hf_sarsa"] = _outcome("hf_sarsa", s_half, transitions=150_000)
    assert RC.high_failure(out).verdict == RC.PARTLY
    out["hf_tlearn"] = _outcome("hf_tlearn", s_half, transitions=150_000)
    assert RC.high_failure(out).verdict == RC.NOT_HELD


@pytest.mark.slow
def test_reproduce_quick_writes_an_honest_report(tmp_path):
    from dftseq.cli.main import app

    out = tmp_path / "report"
    res = CliRunner().invoke(app, ["reproduce", "--quick", "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert res.output.strip().splitlines()[-1] == str(out)
    report = (out / "report.md").read_text()
    data = json.loads((out / "results.json").read_text())
    assert data["mode"] == "quick" and len(data["claims"]) == 19
    keys = {c["key"] for c in data["claims"]}
    assert {"fig3_noshaping_fast_fails_half", "pp_solved_12000", "pp_seventy_times",
            "pp_notrace", "high_failure", "fig4_shaping_only", "fig3_learning_rates",
            "pp_mostly_timeouts"} <= keys
    for c in data["claims"]:
        assert c["verdict"] in (RC.HELD, RC.PARTLY, RC.NOT_HELD)
        assert c["paper"] in report and c["measured"] in report
    assert {c["ties"] for c in data["claims"] if c["key"] == "pp_seventy_times"} == {
        "random", "first"}
    assert "Does the conclusion depend on tie-breaking?" in report
    # the report's numbers are the runs' numbers: rerun one condition alone
    from dftseq.analysis.report_experiments import all_conditions, run_condition

    cond = next(c for c in all_conditions(True) if c.name == "hf_sarsa")
    again = run_condition(cond, 0)
    assert data["conditions"]["hf_sarsa"]["learned_rate"] == float(again.learned.mean())
    for link in ("figures/fig3_ties_random.png", "figures/fig4.png",
                 "figures/discovery_no_shaping.png", "figures/high_failure.png"):
        assert f"]({link})" in report
        assert (out / link).stat().st_size > 5000


@pytest.mark.parametrize("make", ["file", "run_dir"])
def test_reproduce_out_refuses_a_place_it_would_mix_into(tmp_path, make):
    from dftseq.cli.main import app

    out = tmp_path / "out"
    if make == "file":
        out.write_text("keep me")
    else:
        out.mkdir()
        (out / "manifest.json").write_text("{}")
    before = sorted(p.name for p in tmp_path.rglob("*"))
    res = CliRunner().invoke(app, ["reproduce", "--quick", "--out", str(out)])
    assert res.exit_code == 2
    assert res.stderr.startswith(f"error: --out {out}") and "Traceback" not in res.stderr
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


def test_reproduce_out_may_replace_an_earlier_report(tmp_path):
    from dftseq.analysis.report import _report_dir

    (tmp_path / "report.md").write_text("old")
    (tmp_path / "figures").mkdir()
    assert _report_dir(tmp_path) == tmp_path
    assert _report_dir(tmp_path / "new").is_dir()
