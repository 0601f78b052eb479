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
    km = s["first_solve_km"]  # 6 transitions: every trial is censored or correct
    assert km["events"] + km["censored"] == 2
    assert km["fraction_by_end"] == km["events"] / 2
    assert s["reset"] == "scene" and "--reset" not in report
    run = json.loads((Path(s["run"]) / "manifest.json").read_text())
    assert s["git"] == (run["git"] or {}).get("commit", s["git"])  # the run's commit
    assert "resumed" not in report


@pytest.mark.slow
def test_bullet_report_of_an_interrupted_run_after_resume(tmp_path, monkeypatch):
    """An interrupted `reproduce --level bullet` exits with the command that continues it
    (not an internal error); `--resume` finishes the run and writes the report. Physics is
    not serialised (a resumed trial restarts from a reset scene), so the trials match an
    uninterrupted run up to the checkpoint, and the clock goes on from there."""
    import dftseq.run as run_pkg
    from dftseq.errors import RunInterrupted

    whole = RL.reproduce_bullet(tmp_path / "whole", True, tmp_path / "runs", 0, 2, 2, None,
                                None)
    real_train = run_pkg.train

    class StopAfterCheckpoint:
        seen = 0

        def is_set(self):
            return self.seen >= 1  # stop after the first checkpoint (3 of 6 transitions)

    def stopped_train(loaded, runs_dir, **kw):
        stop = StopAfterCheckpoint()

        def progress(event):
            stop.seen += int(event.checkpoint)
        return real_train(loaded, runs_dir, progress=progress, stop_event=stop, **kw)

    monkeypatch.setattr(run_pkg, "train", stopped_train)
    with pytest.raises(RunInterrupted) as stopped:
        RL.reproduce_bullet(tmp_path / "part", True, tmp_path / "runs", 0, 2, 2, None, None)
    hint = stopped.value.hint
    run_dir = Path(hint.split("--resume ")[1].split(" --out ")[0])
    assert hint == (f"continue with `dftseq reproduce --level bullet --quick --resume "
                    f"{run_dir} --out {tmp_path / 'part'}`")
    assert json.loads((run_dir / "manifest.json").read_text())["status"] == "interrupted"
    assert not (tmp_path / "part" / "report.md").exists()
    monkeypatch.setattr(run_pkg, "train", real_train)
    path = RL.reproduce_bullet(tmp_path / "part", True, tmp_path / "elsewhere", 7, None, 2,
                               None, None, resume=run_dir)
    s = json.loads((path / "results.json").read_text())
    w = json.loads((whole / "results.json").read_text())
    assert s["run"] == str(run_dir) and s["seed"] == w["seed"] == 0  # the run's, not 7
    assert s["trials"] == w["trials"] == 2 and s["transitions"] == w["transitions"] == 6
    import h5py

    def ticks(run):
        with h5py.File(Path(run) / "data.h5", "r") as f:
            g = f["fields/timeline"]
            return f["curves/time_steps"][()], g["start"][()], g["attempt_trial"][()]
    (t_part, starts, trial), (t_whole, _, _) = ticks(run_dir), ticks(w["run"])
    np.testing.assert_array_equal(t_part[:, :2], t_whole[:, :2])  # the same until the stop
    assert np.all(t_part[:, 2] > t_part[:, 1])  # the clock goes on after the resume
    for k in (0, 1):  # every attempt starts after the one before, across the resume
        assert np.all(np.diff(starts[trial == k]) > 0)
    assert all(r["simulated_s"] >= t * 8 / 240 for r, t in zip(s["per_trial"], t_part[:, 1],
                                                                 strict=True))
    assert "the run was resumed there" in (path / "report.md").read_text()
    assert not (tmp_path / "elsewhere").exists()


@pytest.mark.parametrize("args", [["--level", "quantum"], ["--level", "transition", "--trials",
                                                            "3"],
                                  ["--level", "neural", "--reset", "none"],
                                  ["--level", "bullet", "--reset", "none", "--resume", "x"],
                                  ["--level", "bullet", "--reset", "sometimes"]])
def test_bad_level_options(tmp_path, args):
    r = subprocess.run([sys.executable, "-m", "dftseq.cli.main", "reproduce", "--quick",
                        "--runs-dir", str(tmp_path / "runs"), *args], cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert len([ln for ln in r.stderr.splitlines() if ln.startswith("error:")]) == 1
    assert not (tmp_path / "runs").exists()


def test_bullet_report_counts_censored_trials_in_the_kaplan_meier_row():
    """A trial without a correct policy by the end is censored there, not dropped: with 3
    of 4 correct (at 100, 200, 300) the KM median is 200 and 75 % are correct by the end;
    with 1 of 2 correct (at 100) the median is 100 (S falls to 1/2 there) and its upper
    bound is not reached within the run."""
    def summary(first):
        km = RL.kaplan_meier(*RL.censor(np.array(first, float), 400.0))
        return {"transitions": 400, "first_solve_km": {
            "median": km.median, "median_ci95": list(km.median_ci), "events": km.events,
            "censored": km.censored, "fraction_by_end": km.fraction_by(400.0)}}
    [row] = RL._km_line(summary([100, 200, 300, -1]))
    assert "(1 censored at 400) | 200 [" in row and "correct by the end: 75 %" in row
    [row] = RL._km_line(summary([100, -1]))
    assert "| 100 [100, not reached]; correct by the end: 50 %" in row
    assert RL._km_line({"transitions": 1}) == []
    assert RL._reset_flag({"reset": "none"}) == " --reset none"
    assert RL._reset_flag({}) == ""
