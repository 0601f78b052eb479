"""THE update rules: ε-greedy choice, T(λ), T-max, SARSA(λ) and Watkins's Q(λ), compiled.

Everything here works on ONE trial's arrays (the batched kernel, the neural agent's
:class:`~dftseq.learn.agent.Learner` and the tests all call these functions; there is
no second implementation besides the readable oracle in ``reference.py``).

One trial's learner memory (see :func:`new_memory`):

* ``values``  float64 ``(S*K,)``: the table, row-major. ``tlearn``: T[s, s'] with K = S
  (columns = target stable states, the last one is the failure state F);
  ``sarsa``/``qlambda``: Q[s, b] with K = B. State ``b < B`` is the CoS of behaviour ``b``.
* ``traces``  float64 ``(S*K,)``: eligibility traces E, same layout.
* ``active``  uint64 ``(S*K,)``: flat indices of the non-zero traces (the first
  ``ivars[IV_NACTIVE]``), so an update touches only those entries.
* ``ivars``   int64 ``(N_IVARS,)``: active count and the pending transition.
* ``fvars``   float64 ``(N_FVARS,)``: ε, the pending reward and the value drift (the
  cumulative bound Σ |αδ|·max E of the updates' change of any one entry, which
  :mod:`dftseq.learn.tracking` uses to skip rows whose greedy choice cannot have changed).

Parameters are passed as the float vector from :func:`params_vector` (codes as floats).

Choices the paper leaves open (learning.md §5), as implemented here:

* **Choice set.** The learner chooses among the B behaviours; for T(λ) that is the
  columns T[s, 0..B-1] (the CoS targets). F is never a target.
* **ε-greedy draw order.** One uniform u; if u < ε, one ``below(B)`` draw (uniform over all
  behaviours, the greedy one included); else the greedy choice, and with ``ties=random``
  and several exact maxima one more ``below(count)`` draw (uniform among the maxima);
  ``ties=first`` takes the lowest index. ε is multiplied by ``decay`` once per behavioural
  transition, after the update (so transition t uses ε0·decay^t), floored at ε_min.
* **T(λ), eq. (2) of the paper.** T(s,s') ← T(s,s') + α[r + γT(s',s'') − T(s,s')] with
  s, s', s'' three successive stable states: the update of the transition s→s' lands one
  transition late, on the realised successor s'' (the *pending* transition). A failed
  attempt credits T(s, F), never T(s, CoS(b)).
* **SARSA(λ) and Q(λ)** are written in the same delayed form: the pending (s, b, r) is
  updated when the next behaviour b' has been chosen, which is exactly the textbook
  order (b' is chosen from the table before the update of (s, b)).
* **Traces.** The credited entry is set to 1 (``replacing``, default), incremented
  (``accumulating``), or set to 1 with the rest of its row zeroed (``replacing_clear``,
  Singh & Sutton 1996). After each update E ← γλE; entries below ``trace_cutoff`` become 0.
  Traces are never cut on exploratory choices, except by Watkins's Q(λ), which zeroes
  them when the next choice is not greedy.
* **Terminal** (the sequence completed): the last transition is updated at once without
  bootstrap (δ = r − V), then all traces are zeroed and nothing is pending: the next
  episode starts in F and nothing bootstraps across this reset.
* **Failure** leads to F and does not end the episode by default: F is an ordinary state
  (also the start state) whose outgoing values are learned, and the update of the
  transition into F bootstraps on the value of the transition taken out of F.
* **Truncation** (failure with ``failure_ends_episode``): the transition into F still
  bootstraps (on the next transition out of F) but the traces are zeroed right after
  that update, so no credit crosses the episode boundary.
* **Per-state ε** (``per_state_epsilon``, not the paper): each state s has its own ε(s),
  starting at ε0 and multiplied by ``decay`` after each choice made in s (so it decays
  with the state's visits, not with the transitions); stored after the global ε in
  ``fvars`` (``FV_STATE_EPS + s``). The global ε at ``FV_EPS`` then holds ε of the state
  of the latest choice (what the ε curve records).
* **Potential-based shaping** (``potential``, Ng, Harada & Russell 1999, not the paper):
  the learner's reward is r + γΦ(s') − Φ(s) (:func:`shaped`; the world's reward, which
  the cumulative reward counts, is unchanged), Φ from :func:`potential_of`.
* **T-max** (``bootstrap=max``, unconfirmed variant): the transition s→s' is updated at
  once with δ = r + γ·max_g T(s', g) − T(s, s') (no bootstrap at the goal); no trace cutting.
"""

from __future__ import annotations

import numba
import numpy as np

from dftseq.learn.index import ix
from dftseq.learn.params import (
    ACCUMULATING,
    BOOTSTRAP_MAX,
    BOOTSTRAP_REALISED,
    QLAMBDA,
    REPLACING,
    REPLACING_CLEAR,
    SARSA,
    TIES_FIRST,
    TIES_RANDOM,
    TLEARN,
    LearnerParams,
)
from dftseq.learn.rng import below, uniform

# ---- layout of the parameter vector ----------------------------------------------------
P_KIND = 0
P_ALPHA = 1
P_GAMMA = 2
P_LAMBDA = 3
P_TRACE = 4
P_TIES = 5
P_BOOTSTRAP = 6
P_DECAY = 7
P_EPS_MIN = 8
P_CUTOFF = 9
P_STATE_EPS = 10  # 1: ε per state (see the module docstring)
N_PARAMS = 11

# ---- layout of the per-trial scalar memory ---------------------------------------------
IV_NACTIVE = 0  # number of valid entries in ``active``
IV_HAS_PEND = 1  # 1 if a transition awaits its (delayed) update
IV_PEND_S = 2  # pending transition: row (state it started from)
IV_PEND_K = 3  # pending transition: column (target state for T, behaviour for Q)
IV_PEND_END = 4  # 1 if the pending transition was truncated (zero traces after its update)
N_IVARS = 5

FV_EPS = 0  # current ε
FV_PEND_R = 1  # reward of the pending transition
FV_DRIFT = 2  # Σ over updates of |αδ|·max E: no entry moved more since the start
N_FVARS = 3
FV_STATE_EPS = 3  # per-state ε: fvars[FV_STATE_EPS + s] (only with per_state_epsilon)


_SMALLEST_POSITIVE = 5e-324  # the smallest positive double (math.ulp(0.0))


def check_params(params: LearnerParams) -> None:
    """Raise ValueError for codes or values the compiled rules do not handle."""
    if params.kind not in (TLEARN, SARSA, QLAMBDA):
        raise ValueError(f"unknown learner kind code {params.kind}")
    if params.trace not in (REPLACING, ACCUMULATING, REPLACING_CLEAR):
        raise ValueError(f"unknown trace code {params.trace}")
    if params.ties not in (TIES_RANDOM, TIES_FIRST):
        raise ValueError(f"unknown ties code {params.ties}")
    if params.bootstrap not in (BOOTSTRAP_REALISED, BOOTSTRAP_MAX):
        raise ValueError(f"unknown bootstrap code {params.bootstrap}")
    for name in ("alpha", "gamma", "lam", "epsilon0", "decay", "epsilon_min"):
        value = getattr(params, name)
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"{name} = {value} outside [0, 1]")
    if params.potential < 0.0:
        raise ValueError(f"potential = {params.potential} must be >= 0")
    if params.trace_cutoff < 0.0:
        raise ValueError(f"trace_cutoff = {params.trace_cutoff} must be >= 0")


def params_vector(params: LearnerParams) -> np.ndarray:
    """The float64 parameter vector the compiled rules read (codes stored as floats)."""
    check_params(params)
    p = np.zeros(N_PARAMS, dtype=np.float64)
    p[P_KIND] = params.kind
    p[P_ALPHA] = params.alpha
    p[P_GAMMA] = params.gamma
    p[P_LAMBDA] = params.lam
    p[P_TRACE] = params.trace
    p[P_TIES] = params.ties
    p[P_BOOTSTRAP] = params.bootstrap
    p[P_DECAY] = params.decay
    p[P_EPS_MIN] = params.epsilon_min
    p[P_CUTOFF] = params.trace_cutoff
    p[P_STATE_EPS] = 1.0 if params.per_state_epsilon else 0.0
    return p


def potential_of(params: LearnerParams, sequence: np.ndarray, n_behaviours: int) -> np.ndarray:
    """Φ over the stable states for potential-based shaping, or an empty array when off.

    Φ(s) = potential × (the sequence progress the stable state s reveals): the CoS of the
    sequence's k-th behaviour (1-based) reveals k; the failure state and behaviours outside
    the sequence reveal 0. The terminal transition uses Φ = 0 (Ng et al.'s condition on
    terminal states, :func:`shaped`).
    """
    if params.potential == 0.0:
        return np.zeros(0, dtype=np.float64)
    seq = [int(b) for b in np.asarray(sequence)]
    phi = np.zeros(n_behaviours + 1, dtype=np.float64)
    for k in range(len(seq) - 1, -1, -1):  # the first occurrence of a behaviour wins
        phi[seq[k]] = params.potential * (k + 1)
    return phi


def value_columns(kind: int, n_behaviours: int) -> int:
    """K, the number of value columns: S = B + 1 targets for T(λ), B behaviours otherwise."""
    return n_behaviours + 1 if kind == TLEARN else n_behaviours


def new_memory(params: LearnerParams, n_behaviours: int) -> dict[str, np.ndarray]:
    """Fresh memory of one trial: values at ``initial_value``, no traces, ε = ε0."""
    size = (n_behaviours + 1) * value_columns(params.kind, n_behaviours)
    fvars = np.zeros(N_FVARS + (n_behaviours + 1 if params.per_state_epsilon else 0))
    fvars[FV_EPS] = params.epsilon0
    fvars[N_FVARS:] = params.epsilon0
    return {
        "values": np.full(size, params.initial_value, dtype=np.float64),
        "traces": np.zeros(size, dtype=np.float64),
        "active": np.zeros(size, dtype=np.uint64),
        "ivars": np.zeros(N_IVARS, dtype=np.int64),
        "fvars": fvars,
    }


# ---- choice ----------------------------------------------------------------------------
@numba.njit(cache=True, inline="always")
def greedy(values: np.ndarray, base: int, n: int, ties: int, rng: np.ndarray) -> int:
    """Index of the largest of ``values[base:base+n]``; exact ties by ``ties`` (may draw)."""
    best = values[ix(base)]
    first = 0
    count = 1
    for k in range(1, n):
        v = values[ix(base + k)]
        if v > best:
            best = v
            first = k
            count = 1
        elif v == best:
            count += 1
    if count == 1 or ties == TIES_FIRST:
        return first
    j = below(rng, count)
    for k in range(first, n):
        if values[ix(base + k)] == best:
            if j == 0:
                return k
            j -= 1
    return first  # unreachable


@numba.njit(cache=True, inline="always")
def epsilon_of(p: np.ndarray, fvars: np.ndarray, s: int) -> float:
    """ε of a choice in state ``s``: the global one, or the state's own."""
    return fvars[ix(FV_STATE_EPS + s)] if p[P_STATE_EPS] == 1.0 else fvars[FV_EPS]


@numba.njit(cache=True, inline="always")
def shaped(p: np.ndarray, phi: np.ndarray, s: int, s_next: int, r: float,
           terminal: bool) -> float:
    """The learner's reward r + γΦ(s') − Φ(s), Φ(s') = 0 if ``terminal`` (``phi`` empty:
    r itself)."""
    if phi.shape[0] == 0:
        return r
    nxt = 0.0 if terminal else phi[ix(s_next)]
    return r + p[P_GAMMA] * nxt - phi[ix(s)]


@numba.njit(cache=True, inline="always")
def select(
    p: np.ndarray, values: np.ndarray, fvars: np.ndarray, K: int, n_choices: int, s: int,
    rng: np.ndarray,
) -> int:
    """ε-greedy behaviour in state ``s`` over columns ``0..n_choices-1`` of row ``s``."""
    if uniform(rng) < epsilon_of(p, fvars, s):
        return below(rng, n_choices)
    return greedy(values, s * K, n_choices, int(p[P_TIES]), rng)


@numba.njit(cache=True, inline="always")
def row_max(values: np.ndarray, base: int, n: int) -> float:
    """max(values[base:base+n])."""
    m = values[ix(base)]
    for k in range(1, n):
        v = values[ix(base + k)]
        if v > m:
            m = v
    return m


# ---- traces ----------------------------------------------------------------------------
@numba.njit(cache=True, inline="always")
def _credit(
    p: np.ndarray, traces: np.ndarray, active: np.ndarray, ivars: np.ndarray, K: int, i: int
) -> None:
    """Make entry ``i`` eligible: replacing (=1), accumulating (+=1) or replacing_clear."""
    kind = int(p[P_TRACE])
    if kind == REPLACING_CLEAR:  # zero the rest of the row; zeros leave ``active`` at decay
        base = (i // K) * K
        for k in range(base, base + K):
            if k != i:
                traces[ix(k)] = 0.0
    if traces[ix(i)] == 0.0:
        active[ix(ivars[IV_NACTIVE])] = i
        ivars[IV_NACTIVE] += 1
    if kind == ACCUMULATING:
        traces[ix(i)] += 1.0
    else:
        traces[ix(i)] = 1.0


@numba.njit(cache=True, inline="always")
def _max_trace(traces: np.ndarray, active: np.ndarray, n: int) -> float:
    """The largest of the first ``n`` active traces."""
    top = 0.0
    for j in range(n):
        top = max(top, traces[active[ix(j)]])
    return top


@numba.njit(cache=True, inline="always")
def _apply(
    p: np.ndarray, values: np.ndarray, traces: np.ndarray, active: np.ndarray,
    ivars: np.ndarray, fvars: np.ndarray, delta: float, clear: bool,
) -> None:
    """V += αδE over the active entries, then E ← γλE (cutoff to 0), or E ← 0 if ``clear``;
    adds |αδ|·max E to the drift ``fvars[FV_DRIFT]``."""
    ad = p[P_ALPHA] * delta
    n = ivars[IV_NACTIVE]
    # the largest trace: the credited entry's 1 unless traces accumulate
    top = _max_trace(traces, active, n) if int(p[P_TRACE]) == ACCUMULATING else 1.0
    if clear:
        for j in range(n):
            i = active[ix(j)]
            values[i] += ad * traces[i]
            traces[i] = 0.0
        ivars[IV_NACTIVE] = 0
        fvars[FV_DRIFT] += abs(ad) * top
        return
    gl = p[P_GAMMA] * p[P_LAMBDA]
    # a trace is kept iff it is >= the cutoff and not 0 (traces are >= 0): one comparison
    keep = p[P_CUTOFF] if p[P_CUTOFF] > 0.0 else _SMALLEST_POSITIVE
    m = 0
    for j in range(n):
        i = active[ix(j)]
        e = traces[i]
        values[i] += ad * e
        e *= gl
        if e >= keep:
            traces[i] = e
            active[ix(m)] = i
            m += 1
        else:
            traces[i] = 0.0
    ivars[IV_NACTIVE] = m
    fvars[FV_DRIFT] += abs(ad) * top


# ---- the learners ----------------------------------------------------------------------
@numba.njit(cache=True, inline="always")
def _update_pending(
    p: np.ndarray, values: np.ndarray, traces: np.ndarray, active: np.ndarray,
    ivars: np.ndarray, fvars: np.ndarray, K: int, bootstrap_value: float, cut: bool,
) -> None:
    """Delayed update of the pending transition with δ = r + γ·bootstrap − V(pending)."""
    i = ivars[IV_PEND_S] * K + ivars[IV_PEND_K]
    delta = fvars[FV_PEND_R] + p[P_GAMMA] * bootstrap_value - values[ix(i)]
    _credit(p, traces, active, ivars, K, i)
    _apply(p, values, traces, active, ivars, fvars, delta, cut or ivars[IV_PEND_END] == 1)
    ivars[IV_HAS_PEND] = 0


@numba.njit(cache=True, inline="always")
def _finish(
    p: np.ndarray, values: np.ndarray, traces: np.ndarray, active: np.ndarray,
    ivars: np.ndarray, fvars: np.ndarray, K: int, s: int, k: int, r: float,
    terminal: bool, truncated: bool,
) -> None:
    """Terminal: update (s, k) at once without bootstrap, zero E. Else make it pending."""
    if terminal:
        i = s * K + k
        _credit(p, traces, active, ivars, K, i)
        _apply(p, values, traces, active, ivars, fvars, r - values[ix(i)], True)
        return
    ivars[IV_HAS_PEND] = 1
    ivars[IV_PEND_S] = s
    ivars[IV_PEND_K] = k
    ivars[IV_PEND_END] = 1 if truncated else 0
    fvars[FV_PEND_R] = r


@numba.njit(cache=True, inline="always")
def _tmax(
    p: np.ndarray, values: np.ndarray, traces: np.ndarray, active: np.ndarray,
    ivars: np.ndarray, fvars: np.ndarray, K: int, n_choices: int, s: int, s_next: int, r: float,
    terminal: bool, truncated: bool,
) -> None:
    """T-max: immediate δ = r + γ·max_g T(s', g)·[not terminal] − T(s, s')."""
    i = s * K + s_next
    boot = 0.0 if terminal else row_max(values, s_next * K, n_choices)
    delta = r + p[P_GAMMA] * boot - values[ix(i)]
    _credit(p, traces, active, ivars, K, i)
    _apply(p, values, traces, active, ivars, fvars, delta, terminal or truncated)


@numba.njit(cache=True, inline="always")
def update(
    p: np.ndarray, values: np.ndarray, traces: np.ndarray, active: np.ndarray,
    ivars: np.ndarray, fvars: np.ndarray, K: int, n_choices: int,
    s: int, b: int, s_next: int, r: float, terminal: bool, truncated: bool,
) -> None:
    """Learn from one behavioural transition: behaviour ``b`` tried in ``s`` led to ``s_next``.

    ``r`` is the reward received on arriving in ``s_next``; ``terminal`` = the sequence was
    completed; ``truncated`` = the episode ended otherwise (failure with
    ``failure_ends_episode``). Does not touch ε (see :func:`observe`).
    """
    kind = int(p[P_KIND])
    if kind == TLEARN and int(p[P_BOOTSTRAP]) == BOOTSTRAP_MAX:
        _tmax(p, values, traces, active, ivars, fvars, K, n_choices, s, s_next, r, terminal,
              truncated)
        return
    if ivars[IV_HAS_PEND] == 1:
        cut = False
        if kind == TLEARN:  # eq. (2) for (s-, s) with s'' = s_next: r + γ T(s, s'')
            boot = values[ix(s * K + s_next)]
        elif kind == SARSA:  # r + γ Q(s, b)
            boot = values[ix(s * K + b)]
        else:  # Watkins: r + γ max Q(s, ·); cut the traces if b is not greedy
            boot = row_max(values, s * K, n_choices)
            cut = values[ix(s * K + b)] != boot
        _update_pending(p, values, traces, active, ivars, fvars, K, boot, cut)
    column = s_next if kind == TLEARN else b
    _finish(p, values, traces, active, ivars, fvars, K, s, column, r, terminal, truncated)


@numba.njit(cache=True, inline="always")
def decay_epsilon(p: np.ndarray, fvars: np.ndarray, s: int) -> None:
    """ε ← max(ε·decay, ε_min), once per behavioural transition (per state: the ε of the
    state ``s`` the choice was made in)."""
    i = FV_STATE_EPS + s if p[P_STATE_EPS] == 1.0 else FV_EPS
    e = fvars[ix(i)] * p[P_DECAY]
    e = e if e > p[P_EPS_MIN] else p[P_EPS_MIN]
    fvars[ix(i)] = e
    fvars[FV_EPS] = e


@numba.njit(cache=True, inline="always")
def observe(
    p: np.ndarray, values: np.ndarray, traces: np.ndarray, active: np.ndarray,
    ivars: np.ndarray, fvars: np.ndarray, K: int, n_choices: int,
    s: int, b: int, s_next: int, r: float, terminal: bool, truncated: bool,
) -> None:
    """:func:`update` followed by the per-transition ε decay (what an agent calls)."""
    update(p, values, traces, active, ivars, fvars, K, n_choices, s, b, s_next, r, terminal,
           truncated)
    decay_epsilon(p, fvars, s)
