"""`dftseq reproduce --level neural / bullet`: the reports, their statistics, bad input."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dftseq.analysis import report_levels as RL

ROOT = Path(__file__).resolve().parents[1]


def test_neural_quick_report_compares_every_claim_with_the_transition_level(tmp_path):
    path = RL.reproduce_neural(tmp_path / "rep", True, tmp_path, 0, None, None)
    results = json.loads((path / "results.json").read_text())
    rows = {r["condition"]: r for r in results["comparisons"]}
    assert set(rows) == set(RL.NEURAL_CLAIMS)
    for name, r in rows.items():
        assert r["measure"] == RL.NEURAL_CLAIMS[name][1]
        assert r["neural_learned"][1] == r["transition_learned"][1] == RL.QUICK_TRIALS
        lo, d, hi = r["difference"][1], r["difference"][0], r["difference"][2]
        assert lo <= d <= hi
    # shaping finds the four-behaviour sequence at the neural level too
    assert rows["fig3_sh_0.999_random"]["neural_learned"][0] >= 3
    # the neural runs took simulated time: every attempt at least 20 steps or the 200 timer
    steps = results["conditions"]["pp_tlearn_trace"]["neural_time_steps_mean"]
    assert steps > 20 * 1000
    report = (path / "report.md").read_text()
    assert report.count("| IV-") == len(RL.NEURAL_CLAIMS)
    assert (path / "figures" / "levels.png").stat().st_size > 10_000


def test_difference_of_medians_and_censoring():
    x = np.arange(40.0)
    d, lo, hi = RL.median_difference_ci(x + 10.0, x)
    assert d == 10.0 and lo < 10.0 < hi
    assert RL.median_difference_ci(np.ones(5), np.ones(5)) == (0.0, 0.0, 0.0)


@pytest.mark.slow
def test_bullet_quick_report(tmp_path):
    path = RL.reproduce_bullet(tmp_path / "rep", True, tmp_path / "runs", 0, 2, 2, None, None)
    s = json.loads((path / "results.json").read_text())
    assert s["trials"] == 2 and s["transitions"] == 6
    assert 0.0 <= s["learned"]["wilson95"][0] <= s["learned"]["fraction"]
    report = (path / "report.md").read_text()
    assert "first deposit" in report and "figures/curves.png" in report
    assert (path / "figures" / "curves.png").stat().st_size > 0
    assert [r["trial"] for r in s["per_trial"]] == [0, 1]
    run = json.loads((Path(s["run"]) / "manifest.json").read_text())
    assert s["git"] == (run["git"] or {}).get("commit", s["git"])  # the run's commit


@pytest.mark.parametrize("args", [["--level", "quantum"], ["--level", "transition", "--trials",
                                                            "3"]])
def test_bad_level_options(tmp_path, args):
    r = subprocess.run([sys.executable, "-m", "dftseq.cli.main", "reproduce", "--quick",
                        "--runs-dir", str(tmp_path / "runs"), *args], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert len([ln for ln in r.stderr.splitlines() if ln.startswith("error:")]) == 1
    assert not (tmp_path / "runs").exists()
