"""Exact learning time: the transition from which the greedy policy stays fully correct.

Policy correctness (:mod:`dftseq.learn.metrics`) counts the decision states whose correct
behaviour is the unique maximum of its row, i.e. whose margin (correct value minus the best
wrong one) is > 0. The policy is fully correct when every margin is. The tracker knows at
every transition whether it is, while looking at rows only when their sign *can* have
changed:

* **touched**: an update changes only entries with a non-zero eligibility trace, and a
  trace lives at most ``window`` transitions after its entry was credited (the entry's
  row is the state a transition started from, noted by :func:`note_credit`); rows not
  credited within the window have not moved;
* **drift**: every update moves any entry by at most |αδ|·max E, which the rules add up
  in ``fvars[FV_DRIFT]``; a margin moves by at most twice that, so a row whose |margin|
  exceeds twice the drift since its evaluation (plus a rounding slack) keeps its sign;
  the drift at which that stops holding is the row's :func:`threshold`.

Two modes. While the policy is **not fully correct**, one wrong row suffices to know it:
the tracker keeps a *witness* (a decision row whose margin is certainly <= 0) and looks
only at it; when the witness turns correct, :func:`refresh` evaluates every row and
picks the wrong row whose sign lasts longest (outside the window, else the largest
threshold). When none is wrong the policy is **fully correct**, and then every row in
the window is watched through its threshold until one turns wrong (it becomes the
witness). :func:`refresh` returns the lowest threshold that matters, so the engine calls
it again only once the drift has passed that, or a row re-enters the window
(:func:`note_credit` says so); a transition otherwise costs one comparison.

``learned`` is the transition count (1-based, as discovery) after whose update the policy
became fully correct and has stayed so since; ``-1`` while it is not fully correct. At the
end of a run it is the exact version of the checkpoint-based
:func:`~dftseq.learn.metrics.convergence_transition`: equal to it with a checkpoint after
every transition; with coarser checkpoints inside the interval that ends there, or later
when the policy was wrong between two correct checkpoints.

Per trial: ``trk`` int64 (:func:`size`): ``TK_*`` scalars, then the D rows' last-credit
transitions; ``trkf`` float64 (D): the rows' thresholds (the drift up to which each keeps
its sign; only the witness's is current while the policy is not fully correct).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from dftseq.learn import rules
from dftseq.learn.index import ix
from dftseq.learn.params import ACCUMULATING, LearnerParams

TK_WITNESS = 0  # a decision row known to be wrong now (-1: the policy is fully correct)
TK_LEARNED_TR = 1  # transition from which the policy is fully correct (-1 = not now)
TK_LEARNED_T = 2  # cumulative world time step at that transition
TK_WINDOW = 3  # transitions a credited row can keep changing (a trace's lifetime)
TK_LAYOUT = 4  # layout version of the arrays (LAYOUT)
N_HEAD = 5
LAYOUT = 2  # 2: witness + thresholds (earlier states, 4 + 2D long, are rebuilt on load)
SLACK = 1e-9  # rounding of the values' updates (magnitudes < 10^5), plus 1e-15·drift


def size(n_decisions: int) -> int:
    """Length of one trial's ``trk`` array (``trkf`` has one entry per decision row)."""
    return N_HEAD + int(n_decisions)


def window(params: LearnerParams) -> int:
    """Transitions after its credit during which an entry can still be updated: the updates
    until the largest possible trace (1, or 1/(1 − γλ) accumulating) falls below the cutoff,
    plus one (a transition does at least one update within an episode, except the first)."""
    gl = params.gamma * params.lam
    if gl <= 0.0:
        return 2
    top = 1.0 / (1.0 - gl) if params.trace == ACCUMULATING and gl < 1.0 else 1.0
    if gl >= 1.0 or params.trace_cutoff <= 0.0:
        return 2**62
    return int(math.ceil(math.log(params.trace_cutoff / top) / math.log(gl))) + 3


def decision_index(n_states: int, decision_states: np.ndarray) -> np.ndarray:
    """(S,) int64: the decision index of each state, -1 for states that are not decided."""
    dix = np.full(int(n_states), -1, dtype=np.int64)
    dix[np.asarray(decision_states, dtype=np.int64)] = np.arange(len(decision_states))
    return dix


@numba.njit(cache=True, inline="always")
def margin(values: np.ndarray, base: int, n_choices: int, c: int) -> float:
    """Column ``c`` minus the largest other of ``values[base:base+n_choices]`` (the margin
    of :func:`~dftseq.learn.metrics.trial_margins`; > 0 iff c is the unique maximum)."""
    best_wrong = -np.inf
    for b in range(base, base + c):  # two loops without a branch on b != c
        best_wrong = max(best_wrong, values[ix(b)])
    for b in range(base + c + 1, base + n_choices):
        best_wrong = max(best_wrong, values[ix(b)])
    return values[ix(base + c)] - best_wrong


@numba.njit(cache=True, inline="always")
def fully_correct(values: np.ndarray, K: int, n_choices: int, dec: np.ndarray,
                  corr: np.ndarray) -> bool:
    """Every decision row's correct choice is its unique maximum (levels whose transitions
    are slow re-evaluate the whole table after each update)."""
    for d in range(dec.shape[0]):  # noqa: SIM110  (numba: no generator in all())
        if not margin(values, dec[ix(d)] * K, n_choices, corr[ix(d)]) > 0.0:
            return False
    return True


@numba.njit(cache=True, inline="always")
def note_credit(s: int, dix: np.ndarray, trk: np.ndarray, transition: int) -> bool:
    """Before the update of ``transition`` from state ``s``: note row ``s`` as credited at
    ``transition + 1``, the latest its entry can be credited (a terminal or T-max update
    credits it now, any other update one transition late, as the pending transition; so
    the pending transition's row was noted by the transition before). Returns whether it
    comes back into the window (it was outside: no threshold in the lowest covers it)."""
    d = dix[ix(s)]
    if d < 0:
        return False
    j = N_HEAD + d
    entered = trk[ix(j)] < transition - trk[TK_WINDOW]
    trk[ix(j)] = transition + 1
    return entered


@numba.njit(cache=True, inline="always")
def threshold(m: float, drift: float) -> float:
    """The drift below which a row of margin ``m`` evaluated at ``drift`` keeps its sign:
    the skip test 2·(drift′ − drift) + SLACK + 1e-15·drift′ < |m| solved for drift′ (rounded
    down by a relative 1e-12, far inside SLACK)."""
    return (abs(m) + 2.0 * drift - SLACK) / (2.0 + 1e-15) * (1.0 - 1e-12)


@numba.njit(cache=True, inline="always")
def _in_window(trk: np.ndarray, d: int, oldest: int) -> bool:
    """Row ``d`` was credited recently enough to be still changing."""
    return trk[ix(N_HEAD + d)] >= oldest


@numba.njit(cache=True, inline="always")
def _evaluate_all(values: np.ndarray, drift: float, K: int, n_choices: int, dec: np.ndarray,
                  corr: np.ndarray, trk: np.ndarray, trkf: np.ndarray, oldest: int) -> float:
    """Every row's threshold now; the witness is the wrong row whose sign lasts longest
    (-1: none is wrong). Returns the lowest threshold that matters in the new mode."""
    witness = -1
    longest = -np.inf
    low = np.inf  # of the rows in the window, if all are correct
    for d in range(dec.shape[0]):
        m = margin(values, dec[ix(d)] * K, n_choices, corr[ix(d)])
        t = threshold(m, drift)
        trkf[ix(d)] = t
        lasts = t if _in_window(trk, d, oldest) else np.inf
        if not m > 0.0 and lasts > longest:
            witness = d
            longest = lasts
        low = min(low, lasts)
    trk[TK_WITNESS] = witness
    return longest if witness >= 0 else low


@numba.njit(cache=True, inline="always")
def _set_learned(trk: np.ndarray, transition: int, time: int) -> None:
    """The learned time after a refresh: now if the policy just became fully correct."""
    if trk[TK_WITNESS] >= 0:
        trk[TK_LEARNED_TR] = -1
        trk[TK_LEARNED_T] = -1
    elif trk[TK_LEARNED_TR] < 0:
        trk[TK_LEARNED_TR] = transition
        trk[TK_LEARNED_T] = time


@numba.njit(cache=True, inline="always")
def refresh(values: np.ndarray, fvars: np.ndarray, K: int, n_choices: int, dec: np.ndarray,
            corr: np.ndarray, trk: np.ndarray, trkf: np.ndarray, transition: int,
            time: int) -> float:
    """After the update of ``transition``: re-evaluate the rows in doubt, then the learned
    time; returns the drift at which a row must be looked at again (inf: none, until a
    row re-enters the window)."""
    drift = fvars[rules.FV_DRIFT]
    oldest = transition - trk[TK_WINDOW]
    w = trk[TK_WITNESS]
    if w >= 0:  # not fully correct: only the witness matters
        if not _in_window(trk, w, oldest):
            return np.inf
        if drift < trkf[ix(w)]:
            return trkf[ix(w)]
        m = margin(values, dec[ix(w)] * K, n_choices, corr[ix(w)])
        if not m > 0.0:
            trkf[ix(w)] = threshold(m, drift)
            return trkf[ix(w)]
        low = _evaluate_all(values, drift, K, n_choices, dec, corr, trk, trkf, oldest)
        _set_learned(trk, transition, time)
        return low
    low = np.inf  # fully correct: every row in the window is watched
    for d in range(dec.shape[0]):
        if not _in_window(trk, d, oldest):
            continue
        t = trkf[ix(d)]
        if drift >= t:
            m = margin(values, dec[ix(d)] * K, n_choices, corr[ix(d)])
            t = threshold(m, drift)
            trkf[ix(d)] = t
            if not m > 0.0:  # turned wrong: it is the witness
                trk[TK_WITNESS] = d
                _set_learned(trk, transition, time)
                return t
        low = min(low, t)
    return low


def new_trackers(values: np.ndarray, fvars: np.ndarray, K: int, n_choices: int,
                 dec: np.ndarray, corr: np.ndarray, params: LearnerParams,
                 transition: int = 0, time: np.ndarray | None = None
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Trackers ``(trk, trkf)`` of the stacked tables ``values`` (T, S*K) evaluated now (at
    ``transition``; fully correct now counts as learned now)."""
    n, D = values.shape[0], dec.shape[0]
    dec, corr = np.asarray(dec, dtype=np.int64), np.asarray(corr, dtype=np.int64)
    trk = np.zeros((n, size(D)), dtype=np.int64)
    trk[:, TK_WINDOW] = window(params)
    trk[:, TK_LAYOUT] = LAYOUT
    trk[:, N_HEAD:] = transition  # every row evaluated now, as if just credited
    trk[:, TK_LEARNED_TR] = -1
    trkf = np.zeros((n, D))
    for t in range(n):
        _evaluate_all(values[t], float(fvars[t, rules.FV_DRIFT]), K, n_choices, dec, corr,
                      trk[t], trkf[t], transition - int(trk[t, TK_WINDOW]))
        _set_learned(trk[t], transition, 0 if time is None else int(time[t]))
    return trk, trkf
