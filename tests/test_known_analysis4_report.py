"""Known answers for ``dftseq reproduce``'s driver (``dftseq.analysis.report.reproduce``) with
fakes that check what they are given: the quick conditions, the outcomes passed on to the
claims, the figures and the robust section, the report directory made under ``runs_dir``,
and the wall time rounded to 0.1 s."""

from __future__ import annotations

import json

import numpy as np
import pytest
from test_known_analysis3_report import _claim, _fig3_all, _figure_paths

from dftseq.analysis import report as R
from dftseq.analysis import report_experiments as RE
from dftseq.record import manifest, provenance


@pytest.fixture
def fakes(tmp_path, monkeypatch):
    """Every stage of ``reproduce`` replaced; each records exactly what it was given."""
    monkeypatch.setattr(provenance, "git_info",
                        lambda root=None: ({"commit": "0123456789abcdef", "dirty": False}, None))
    monkeypatch.setattr(provenance, "host_info", lambda: {"cpu_count": 2, "python": "3.11"})
    monkeypatch.setattr(manifest, "utc_now", lambda: "2030-01-02T03:04:05.000Z")
    out = _fig3_all()
    seen: dict[str, object] = {}
    ticks = iter([100.0, 112.345])
    monkeypatch.setattr(R.time, "perf_counter", lambda: next(ticks))
    monkeypatch.setattr(RE, "tasks_dir", lambda: tmp_path)

    def run_all(conds, seed, log):
        seen["conditions"] = conds
        return out

    def run_events(cond, seed):
        seen["events_condition"] = cond
        return RE.EventShares(cond, np.zeros((1, 3)), np.zeros((1, 3)))

    def all_claims(o, e):
        seen["claims_outcomes"] = o
        return [_claim("fig3_shaping_faster", "held")]

    def figures(o, fig_dir, output):
        seen["figures_outcomes"] = o
        return _figure_paths(fig_dir.parent)

    def robust(o, fig_dir, base):
        seen["robust_outcomes"] = o
        return ["ROBUST", ""]

    for name, fake in (("run_all", run_all), ("run_events", run_events),
                       ("all_claims", all_claims), ("_figures", figures),
                       ("robust_section", robust)):
        monkeypatch.setattr(R, name, fake)
    return out, seen


def test_reproduce_passes_its_outcomes_on_and_rounds_the_wall_time(tmp_path, fakes):
    out, seen = fakes
    path = R.reproduce(tmp_path / "r", quick=True, seed=3)
    assert seen["conditions"] == RE.all_conditions(True)
    assert seen["conditions"] != RE.all_conditions(False)
    assert seen["events_condition"] == RE.events_condition(True)
    assert seen["claims_outcomes"] is out and seen["figures_outcomes"] is out
    assert seen["robust_outcomes"] is out
    data = json.loads((path / "results.json").read_text())
    assert data["wall_s"] == 12.3
    assert "ROBUST" in (path / "report.md").read_text().split("\n")


@pytest.mark.parametrize("quick, mode", [(True, "quick"), (False, "full")])
def test_reproduce_without_out_makes_a_run_directory_under_runs_dir(tmp_path, fakes, quick,
                                                                  mode):
    path = R.reproduce(None, quick=quick, runs_dir=tmp_path / "runs")
    assert path.parent == tmp_path / "runs"
    assert mode in path.name and "reproduce" in path.name
    assert (path / "report.md").is_file() and (path / "results.json").is_file()
