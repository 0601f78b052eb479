"""The expected-value argument for where SARSA(λ) breaks, computed exactly.

SARSA learns Q^π(s, b) = E[r + γ Q^π(s', b')] of the ε-greedy policy it follows. In the
high-failure task the correct behaviour after ``orient_arm`` fails with p:

    Q(orient, reach)  = (1 − p)·(1 + γ·V(reach)) + p·γ·V(F)
    Q(orient, search) = 0.95·γ·V(search) + 0.05·γ·V(F)        (search: reward 0, restart)

so above some p the reliable wrong option (searching again) has the larger value and
the correct policy is no longer SARSA's fixed point. T(λ) compares T(s, CoS(b)), learned
only from transitions that reached CoS(b) (a failure updates T(s, F) instead), so p
does not enter its choice at all.

This module evaluates Q^π exactly on the world's hidden (stable state, sequence
progress) chain for the correct policy made ε-greedy, averages it over progress with the
chain's visit frequencies (the learner sees only the stable state), and finds the p at
which some decision state's correct choice stops being the maximum. At ε = 0 that is
also where the correct policy stops being optimal, i.e. Q(λ)'s (Q*) crossover.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from dftseq.worlds.abstract.model import WorldModel, progress_after


def _greedy(world: WorldModel) -> np.ndarray:
    """The correct choice of every stable state (the first item where none is defined)."""
    g = np.full(world.n_states, world.sequence[0], dtype=np.int64)
    g[world.decision_states] = world.correct_choice
    return g


def _chain(world: WorldModel, eps: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per hidden state x = (s, k) and behaviour b: the successor index, its probability
    of success and the reward; plus π(b | s)."""
    S, B, L = world.n_states, world.n_behaviours, len(world.sequence)
    succ = np.full((S * L, B), -1, dtype=np.int64)  # -1 = terminal
    reward = np.zeros((S * L, B))
    for s in range(S):
        for k in range(L):
            for b in range(B):
                new = progress_after(world.sequence, k, b)
                reward[s * L + k, b] = world.step_reward[new - 1] if new > 0 else 0.0
                succ[s * L + k, b] = -1 if new == L else b * L + new
    pi = np.full((S, B), eps / B)
    pi[np.arange(S), _greedy(world)] += 1.0 - eps
    return succ, reward, pi


def q_values(world: WorldModel, gamma: float, eps: float) -> np.ndarray:
    """Q^π(s, b) of the ε-greedy correct policy as the learner sees it: (S, B), averaged
    over the hidden progress with the visit frequencies."""
    S, B, L = world.n_states, world.n_behaviours, len(world.sequence)
    succ, reward, pi = _chain(world, eps)
    fail = np.repeat(world.fail_prob, L, axis=0)  # (S·L, B)
    f0 = world.failure_state * L  # (F, 0)
    n = S * L
    w_ok = np.repeat(pi, L, axis=0) * (1 - fail)
    w_fail = np.repeat(pi, L, axis=0) * fail
    rows = np.repeat(np.arange(n), B).reshape(n, B)
    live = succ >= 0
    P = np.zeros((n, n))  # discounted transitions (none out of a terminal success)
    np.add.at(P, (rows[live], succ[live]), w_ok[live])
    P[:, f0] += w_fail.sum(axis=1)
    restart = P.copy()  # the same chain with a terminal success restarting in (F, 0)
    restart[:, f0] += np.where(live, 0.0, w_ok).sum(axis=1)
    V = np.linalg.solve(np.eye(n) - gamma * P, np.sum(w_ok * reward, axis=1))
    Vs = np.where(live, V[np.maximum(succ, 0)], 0.0)
    Q = (1 - fail) * (reward + gamma * Vs) + fail * gamma * V[f0]
    d = _visits(restart).reshape(S, L)
    tot = d.sum(axis=1, keepdims=True)
    weights = np.where(tot > 1e-15, d / np.maximum(tot, 1e-300), 1.0 / L)
    return np.einsum("sk,skb->sb", weights, Q.reshape(S, L, B))


def _visits(chain: np.ndarray) -> np.ndarray:
    """Stationary visit frequencies of the restarting chain (states never visited: 0)."""
    n = chain.shape[0]
    a = np.vstack([chain.T - np.eye(n), np.ones((1, n))])
    b = np.zeros(n + 1)
    b[-1] = 1.0
    d = np.linalg.lstsq(a, b, rcond=None)[0]
    return np.clip(d, 0.0, None)


def frontier(world: WorldModel, item: int) -> WorldModel:
    """The world as the learner values it when it first reaches sequence item ``item``:
    nothing after that item is learned yet, so completing it is the end (reward: its
    shaping step)."""
    seq = world.sequence[: item + 1]
    rewards = world.step_reward[: item + 1].copy()
    return replace(world, sequence=seq, step_reward=rewards)


def correct_is_greedy(world: WorldModel, gamma: float, eps: float) -> bool:
    """Whether every decision state's correct choice is the unique maximum of Q^π."""
    Q = q_values(world, gamma, eps)
    for s, c in zip(world.decision_states, world.correct_choice, strict=True):
        row = Q[s]
        if np.any(np.delete(row, c) >= row[c]):
            return False
    return True


def crossover(world_at: Callable[[float], WorldModel], gamma: float, eps: float,
              tol: float = 1e-3) -> float | None:
    """The p in [0, 1] at which the correct policy stops being greedy in Q^π (bisection,
    assuming it is greedy below and not above); ``None`` if it is greedy up to 0.999."""
    lo, hi = 0.0, 0.999
    if correct_is_greedy(world_at(hi), gamma, eps):
        return None
    if not correct_is_greedy(world_at(lo), gamma, eps):
        return 0.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if correct_is_greedy(world_at(mid), gamma, eps):
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)
