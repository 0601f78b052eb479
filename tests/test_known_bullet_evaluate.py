"""Known answers for ``dftseq evaluate``'s figures (``dftseq.bullet.evaluate.summarise``)
on hand-made episodes: every field of the summary counted by hand."""

from __future__ import annotations

import math

import pytest
from scipy.stats import binomtest

from dftseq.bullet import perturb as pt
from dftseq.bullet.evaluate import Episode, ended_by_cod, failure_causes, rate, summarise
from dftseq.worlds.abstract.dynamics import SUCCESS

FAIL = SUCCESS + 1  # any other outcome code


def _attempt(outcome: int) -> tuple[int, ...]:
    return (0, 1, 0, 7, 0, 0, outcome, 0, 10)


def _episodes() -> list[Episode]:
    return [
        # first try
        Episode(0, deposited=True, ticks=300, transitions=7, wall_s=1.5,
                attempts=[_attempt(SUCCESS)], causes=[""]),
        # one failure, recovered without any reset
        Episode(1, deposited=True, failures=1, restarts=0, ticks=600, transitions=9,
                wall_s=2.0, attempts=[_attempt(FAIL), _attempt(SUCCESS)],
                causes=["target lost", ""],
                perturbed=[pt.Perturbed("blackout", 50, 0.0, 0.0)]),
        # two failures, both reset
        Episode(2, deposited=True, failures=2, restarts=2, ticks=900, transitions=12,
                wall_s=3.0, attempts=[_attempt(FAIL), _attempt(FAIL), _attempt(SUCCESS)],
                causes=["grip lost", "timer", ""],
                perturbed=[pt.Perturbed("slip", 80, 0.0, 0.0),
                           pt.Perturbed("slip", 90, 0.0, 0.0)]),
        # never deposited, ended on a named CoD
        Episode(3, failures=3, restarts=1, ticks=1200, transitions=10, wall_s=4.0,
                attempts=[_attempt(FAIL)] * 3, causes=["timer", "grip lost", "grip lost"]),
        # never deposited and no CoD at the end: silent
        Episode(4, failures=0, ticks=150, transitions=2, wall_s=0.5,
                attempts=[_attempt(SUCCESS)], causes=[""]),
    ]


def test_every_summary_field_by_hand():
    s = summarise(_episodes(), tick_dt=0.1)
    n = 5
    assert s["deposit"]["count"] == 3 and s["deposit"]["of"] == n
    assert s["deposit_without_restart"]["count"] == 2  # episodes 0 and 1
    assert s["deposit_first_try"]["count"] == 1
    assert s["deposit_recovered_without_reset"]["count"] == 1
    assert s["deposit_after_reset"]["count"] == 1
    assert s["deposit_by_failures"] == {"0": 1, "1": 1, "2": 1}
    assert s["silent"] == {"count": 1, "episodes": [4]}
    times = [30.0, 60.0, 90.0, 120.0, 15.0]
    mean = sum(times) / n
    sd = math.sqrt(sum((t - mean) ** 2 for t in times) / n)  # population sd
    assert s["episode_time_s"]["mean"] == pytest.approx(mean)
    assert s["episode_time_s"]["sd"] == pytest.approx(sd)
    assert s["episode_time_s"]["mean_deposited"] == pytest.approx(60.0)
    assert s["failures"]["occurred"] == 6
    assert s["failures"]["by_cause"] == {"grip lost": 3, "target lost": 1, "timer": 2}
    assert s["failures"]["episodes_with_failure"] == 3
    assert s["failures"]["recovered"]["count"] == 2 and s["failures"]["recovered"]["of"] == 3
    assert s["restarts"] == {"total": 3, "mean": pytest.approx(0.6), "max": 2}
    assert s["perturbations_applied"]["slip"] == 2
    assert s["perturbations_applied"]["blackout"] == 1
    assert sum(s["perturbations_applied"].values()) == 3
    assert s["transitions_mean"] == pytest.approx(40 / 5)
    assert s["wall_s"] == pytest.approx(11.0)


def test_no_deposit_at_all():
    eps = [Episode(0, failures=6, restarts=5, ticks=30, attempts=[_attempt(FAIL)],
                   causes=["timer"])]
    s = summarise(eps, tick_dt=1 / 30)
    assert s["deposit"]["count"] == 0 and s["deposit"]["rate"] == 0.0
    assert s["deposit_by_failures"] == {"0": 0}
    assert s["episode_time_s"]["mean_deposited"] is None
    assert s["episode_time_s"]["mean"] == pytest.approx(1.0)
    assert s["silent"]["count"] == 0


def test_rate_by_the_wilson_formula():
    k, n, z = 7, 20, 1.959963984540054
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    r = rate(k, n)
    assert r["count"] == 7 and r["of"] == 20 and r["rate"] == 0.35
    assert r["ci95"] == pytest.approx([centre - half, centre + half], rel=1e-9)
    ci = binomtest(0, 10).proportion_ci(method="wilson")
    assert rate(0, 10)["ci95"] == pytest.approx([0.0, ci.high]) and ci.high > 0.25
    assert rate(3, 0) == {"count": 3, "of": 0, "rate": None, "ci95": None}


def test_ended_by_cod_needs_a_cause_and_a_failed_last_attempt():
    assert ended_by_cod(Episode(0, attempts=[_attempt(FAIL)], causes=["timer"]))
    assert not ended_by_cod(Episode(0, attempts=[_attempt(FAIL)], causes=[""]))
    assert not ended_by_cod(Episode(0, attempts=[_attempt(SUCCESS)], causes=["timer"]))
    assert not ended_by_cod(Episode(0))  # no attempt at all
    # only the last attempt counts
    assert not ended_by_cod(Episode(0, attempts=[_attempt(FAIL), _attempt(SUCCESS)],
                                    causes=["timer", ""]))


def test_failure_causes_count_and_sort_and_skip_empty():
    eps = [Episode(0, causes=["timer", "", "collision"]), Episode(1, causes=["timer"])]
    assert list(failure_causes(eps).items()) == [("collision", 1), ("timer", 2)]


def test_a_deposit_after_resets_is_not_a_recovery_without_reset():
    eps = [Episode(0, deposited=True, failures=2, restarts=2, ticks=10,
                   attempts=[_attempt(SUCCESS)], causes=[""])]
    s = summarise(eps, 0.1)
    assert s["deposit_recovered_without_reset"]["count"] == 0
    assert s["deposit_after_reset"]["count"] == 1
