"""Known answers for the robust-statistics section of ``dftseq reproduce``
(``dftseq.analysis.report_robust``) on scores that vary: the speed score of a trial solved at
the first checkpoint, the bootstrap settings the table and the profiles use (500 resamples),
and every profiled condition's colour, line style and band in the figure."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.colors import to_hex
from test_known_analysis3_plots import capture
from test_known_analysis3_report import outcome

from dftseq.analysis import report_robust as RR
from dftseq.analysis import robust
from dftseq.analysis.report_experiments import Outcome
from dftseq.analysis.style import learner_colour

TAUS = np.linspace(0.0, 1.0, 41)
X = [0, 100, 200, 400]


def _varied(name: str, seed: int) -> Outcome:
    """Twelve trials: first fully correct at a checkpoint drawn per trial (0 = the first,
    4 = never), correctness drawn in [0.5, 0.99) before it."""
    rng = np.random.default_rng(seed)
    solved = rng.integers(0, 5, size=12)
    pc = rng.uniform(0.5, 0.99, size=(12, len(X)))
    for i, k in enumerate(solved):
        pc[i, k:] = 1.0
    return outcome(name, pc, X, total=400)


def test_speed_of_a_trial_solved_at_the_first_checkpoint():
    o = outcome("x", [[1.0, 1.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 0.0]], [0, 100, 200])
    s = RR.speed(o)
    assert s.dtype == np.float64
    np.testing.assert_array_equal(s, [1.0, 0.0, 0.0])


def test_table_uses_500_bootstrap_resamples_for_the_probability_of_improvement(tmp_path,
                                                                             monkeypatch):
    capture(monkeypatch, RR)
    out = {"pp_tlearn_trace": _varied("pp_tlearn_trace", 1),
           "pp_sarsa_trace": _varied("pp_sarsa_trace", 7)}
    (row,) = [ln for ln in RR.section(out, tmp_path, tmp_path) if ln.startswith("| pick")]
    cells = [c.strip() for c in row.strip("|").split("|")][1:]
    fa, fb = out["pp_tlearn_trace"].final_pc, out["pp_sarsa_trace"].final_pc
    sa, sb = RR.speed(out["pp_tlearn_trace"]), RR.speed(out["pp_sarsa_trace"])
    expected = [RR._est(robust.probability_of_improvement(fa, fb, reps=500)),
                RR._est(robust.probability_of_improvement(sa, sb, reps=500))]
    assert [cells[2], cells[5]] == expected
    # the setting matters here: the default resample count gives other intervals
    other = [RR._est(robust.probability_of_improvement(a, b)) for a, b in ((fa, fb), (sa, sb))]
    assert not set(other) & set(expected)


def test_profiles_of_every_condition_colour_line_band_and_legend(tmp_path, monkeypatch):
    saved = capture(monkeypatch, RR)
    out = {n: _varied(n, i + 10) for i, n in enumerate(RR.PROFILED)}
    RR.section(out, tmp_path, tmp_path)
    (fig, _, stem, _), = saved
    assert stem == "robust_profiles"
    assert tuple(fig.get_size_inches()) == pytest.approx((6.8, 4.8))
    (ax,) = fig.get_axes()
    lines, bands = ax.get_lines(), ax.collections
    assert len(lines) == len(bands) == 5
    for name, line, band in zip(RR.PROFILED, lines, bands, strict=True):
        kind, style = RR.PROFILE_STYLE[name]
        colour = learner_colour(kind)
        pts, lo, hi = robust.profile_band(RR.speed(out[name]), TAUS, reps=500)
        assert line.get_color() == colour and line.get_linestyle() == style
        np.testing.assert_array_equal(line.get_xdata(), TAUS)
        np.testing.assert_array_equal(line.get_ydata(), pts)
        assert to_hex(band.get_facecolor()[0]) == to_hex(colour)
        assert list(band.get_linewidths()) == [0.0]
        v = band.get_paths()[0].vertices
        for i, tau in enumerate(TAUS):
            ys = v[np.isclose(v[:, 0], tau), 1]
            assert np.isclose(ys, lo[i]).any() and np.isclose(ys, hi[i]).any(), tau
        assert not np.array_equal(lo, hi)
    (legend,) = fig.legends
    assert (legend._loc, legend._outside_loc) == (8, "lower")
    assert legend.get_frame_on() is False
    assert {t.get_fontsize() for t in legend.get_texts()} == {7.0}
    assert legend.get_title().get_fontsize() == 7.0
