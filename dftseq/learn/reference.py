"""Plain, readable per-step reference of the world and every learner (the test oracle).

Written from docs/learning.md and reference/learning.md, not from the compiled code: dense
2-D tables, one Python object per learner, a loop over all trace entries. It consumes the
same random numbers in the same order as the fast path (``rng.uniform``/``rng.below`` on a
xoshiro256** state), so tests can demand IDENTICAL value tables. It is ~1000x slower.

Draw order per transition: ε-greedy choice (u, then ``below(B)`` if exploring, or
``below(#maxima)`` for a random tie-break), then the attempt (u for failure, then
``below(hi-lo+1)`` for the duration of a success).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dftseq.learn.params import (
    ACCUMULATING,
    BOOTSTRAP_MAX,
    REPLACING_CLEAR,
    SARSA,
    TIES_FIRST,
    TLEARN,
    LearnerParams,
)
from dftseq.learn.rng import below, uniform
from dftseq.worlds.abstract.dynamics import PRECONDITION, SUCCESS, TIMER
from dftseq.worlds.abstract.model import FAIL_PRECONDITION, WorldModel, progress_after


def epsilon_greedy(row: np.ndarray, eps: float, ties: int, rng: np.ndarray) -> int:
    """Random behaviour with probability ε, else the best one (ties: random or first)."""
    if uniform(rng) < eps:
        return below(rng, len(row))
    best = [k for k in range(len(row)) if row[k] == row.max()]
    if ties == TIES_FIRST or len(best) == 1:
        return best[0]
    return best[below(rng, len(best))]


class Traces:
    """Dense eligibility traces E with the three marking rules."""

    def __init__(self, shape: tuple[int, int], params: LearnerParams) -> None:
        self.E = np.zeros(shape)
        self.p = params

    def mark(self, s: int, k: int) -> None:
        """Make (s, k) eligible: E=1 (replacing), E+=1 (accumulating), or E=1 with the rest
        of row s zeroed (replacing_clear)."""
        if self.p.trace == ACCUMULATING:
            self.E[s, k] += 1.0
        elif self.p.trace == REPLACING_CLEAR:
            self.E[s, :] = 0.0
            self.E[s, k] = 1.0
        else:
            self.E[s, k] = 1.0

    def apply(self, V: np.ndarray, delta: float, then_clear: bool) -> None:
        """V += αδE; then E ← 0, or E ← γλE with entries below the cutoff set to 0."""
        ad = self.p.alpha * delta
        gl = self.p.gamma * self.p.lam
        for idx in np.ndindex(*V.shape):
            V[idx] += ad * self.E[idx]
            e = 0.0 if then_clear else self.E[idx] * gl
            self.E[idx] = 0.0 if e < self.p.trace_cutoff else e


@dataclass
class Pending:
    """A transition whose (delayed) update waits for the next one."""

    s: int  # row of the transition awaiting its update
    k: int  # column: target state (T) or behaviour (Q)
    r: float
    truncated: bool


@dataclass
class RefLearner:
    """T(λ) (eq. 2, delayed on the realised successor), T-max, SARSA(λ) or Watkins Q(λ)."""

    params: LearnerParams
    n_behaviours: int
    V: np.ndarray = field(init=False)
    traces: Traces = field(init=False)
    eps: float = field(init=False)
    pending: Pending | None = None

    def __post_init__(self) -> None:
        S = self.n_behaviours + 1
        K = S if self.params.kind == TLEARN else self.n_behaviours
        self.V = np.full((S, K), self.params.initial_value)
        self.traces = Traces((S, K), self.params)
        self.eps = self.params.epsilon0

    def choose(self, s: int, rng: np.ndarray) -> int:
        """Behaviour b; for T(λ) the row T[s, CoS(b)] (F is never a target)."""
        return epsilon_greedy(self.V[s, : self.n_behaviours], self.eps, self.params.ties, rng)

    def learn(self, s: int, b: int, s2: int, r: float, terminal: bool, truncated: bool) -> None:
        """Learn from b tried in s ending in s2 with reward r, then decay ε once."""
        p = self.params
        if p.kind == TLEARN and p.bootstrap == BOOTSTRAP_MAX:
            self._learn_tmax(s, s2, r, terminal, truncated)
        else:
            if self.pending is not None:
                self._update_pending(s, b, s2)
            column = s2 if p.kind == TLEARN else b
            if terminal:  # no bootstrap; clear traces; next episode starts in F
                self._credit(s, column, r - self.V[s, column], then_clear=True)
            else:
                self.pending = Pending(s, column, r, truncated)
        self.eps = max(self.eps * p.decay, p.epsilon_min)

    def _credit(self, s: int, k: int, delta: float, then_clear: bool) -> None:
        self.traces.mark(s, k)
        self.traces.apply(self.V, delta, then_clear)

    def _learn_tmax(self, s: int, s2: int, r: float, terminal: bool, truncated: bool) -> None:
        """T-max: T(s, s2) at once with r + γ·max_g T(s2, g) (no bootstrap at the goal)."""
        boot = 0.0 if terminal else self.V[s2, : self.n_behaviours].max()
        delta = r + self.params.gamma * boot - self.V[s, s2]
        self._credit(s, s2, delta, then_clear=terminal or truncated)

    def _update_pending(self, s: int, b: int, s2: int) -> None:
        """The delayed update of the pending transition, now that (s, b, s2) is known."""
        p, V, q = self.params, self.V, self.pending
        cut = False
        if p.kind == TLEARN:  # T(s-, s) ← r + γ T(s, s'')
            boot = V[s, s2]
        elif p.kind == SARSA:  # Q(s-, b-) ← r + γ Q(s, b)
            boot = V[s, b]
        else:  # Watkins: r + γ max Q(s, ·); cut traces if b is not greedy
            boot = V[s].max()
            cut = V[s, b] != boot
        self._credit(q.s, q.k, q.r + p.gamma * boot - V[q.s, q.k], then_clear=cut or q.truncated)
        self.pending = None


@dataclass
class RefWorld:
    """The abstract world: failure model, durations, hidden progress, rewards."""

    world: WorldModel
    state: int = field(init=False)
    progress: int = 0

    def __post_init__(self) -> None:
        self.state = self.world.failure_state

    def attempt(self, b: int, rng: np.ndarray) -> tuple[int, float, int, int, bool]:
        """(next stable state, reward, duration, outcome, terminal); updates the world."""
        w, s = self.world, self.state
        if uniform(rng) < w.fail_prob[s, b]:
            self.state, self.progress = w.failure_state, 0
            if w.fail_kind[s, b] == FAIL_PRECONDITION:
                return self.state, 0.0, 1, PRECONDITION, False
            return self.state, 0.0, int(w.timeout), TIMER, False
        lo, hi = int(w.duration_lo[b]), int(w.duration_hi[b])
        duration = lo + below(rng, hi - lo + 1)
        new = progress_after(w.sequence, self.progress, b)
        reward = float(w.step_reward[new - 1]) if new > 0 else 0.0
        if new == len(w.sequence):  # sequence complete: terminal, reset to F
            self.state, self.progress = w.failure_state, 0
            return b, reward, duration, SUCCESS, True
        self.state, self.progress = b, new
        return b, reward, duration, SUCCESS, False


@dataclass
class RefTrial:
    """One trial: learner + world + counters, stepped one transition at a time."""

    world: WorldModel
    params: LearnerParams
    rng: np.ndarray
    transitions: int = 0
    time_steps: int = 0
    episodes: int = 0
    reward: float = 0.0
    discovery_transition: int = -1
    discovery_time_step: int = -1
    events: list[tuple] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.learner = RefLearner(self.params, self.world.n_behaviours)
        self.env = RefWorld(self.world)

    def step(self) -> None:
        """One behavioural transition: choose, attempt, learn, count."""
        s = self.env.state
        b = self.learner.choose(s, self.rng)
        s2, r, duration, outcome, terminal = self.env.attempt(b, self.rng)
        truncated = self.world.failure_ends_episode and outcome != SUCCESS
        self.learner.learn(s, b, s2, r, terminal, truncated)
        self.transitions += 1
        self.time_steps += duration
        self.reward += r
        if terminal:
            self.episodes += 1
            if self.discovery_transition < 0:
                self.discovery_transition = self.transitions
                self.discovery_time_step = self.time_steps
        self.events.append((self.transitions, self.time_steps, s, b, s2, outcome, r))

    def run(self, n: int) -> RefTrial:
        """Run ``n`` transitions; returns self."""
        for _ in range(n):
            self.step()
        return self
