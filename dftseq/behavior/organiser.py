"""Behaviour organisation: stable CoS/CoD states become learner transitions; choose the next EB.

The learner's values are the adaptive weights from the CoS nodes (and the failure node) to the
intention nodes: T(s, s') for ``tlearn``, Q(s, b) for ``sarsa`` (``dftseq.learn.agent.Learner``;
the update rules live only in ``dftseq.learn.rules``). When the active EB's CoS or CoD crosses
threshold the organiser hands the transition to the learner, releases the EB (go off until its
CoS and CoD are below threshold again) and gives the go signal to the next EB, chosen
epsilon-greedily (:meth:`Learner.select`) or, with ``selection="competitive"``, by
:func:`compete`: a neural competition among selection nodes driven by the weights plus noise
whose amplitude follows the learner's epsilon.

:class:`Organiser` works tick by tick on a :class:`BehaviourSystem` (worlds with sensors and
motors, e.g. the youBot); the abstract world's neural agent runs the same protocol compiled
(:mod:`dftseq.behavior.compiled`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from dftseq.behavior.eb import BehaviourSystem
from dftseq.learn.agent import Learner
from dftseq.learn.rng import uniform

SELECTIONS = ("egreedy", "competitive")


@dataclass(frozen=True)
class Competition:
    """Selection nodes: tau du = -u + h + bias + gain z_b + self f(u_b) - inh sum_{j!=b} f(u_j).

    ``z_b`` in [-1, 0] is the row of weights scaled so the best is 0 and the worst -1; the
    noise amplitude is ``noise * epsilon + noise_floor``.
    """

    tau: float = 5.0
    h: float = -5.0
    bias: float = 5.5
    gain: float = 2.0
    self_excitation: float = 2.0
    inhibition: float = 6.0
    noise: float = 8.0
    noise_floor: float = 0.5
    beta: float = 4.0
    max_steps: int = 500

    def vector(self) -> np.ndarray:
        return np.array([self.tau, self.h, self.bias, self.gain, self.self_excitation,
                         self.inhibition, self.noise, self.noise_floor, self.beta,
                         float(self.max_steps)])


@numba.njit(cache=True)
def _normal(rng: np.ndarray) -> float:
    u1 = 1.0 - uniform(rng)
    u2 = uniform(rng)
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(2.0 * np.pi * u2)


@numba.njit(cache=True)
def compete(row: np.ndarray, cp: np.ndarray, epsilon: float, dt: float,
            rng: np.ndarray) -> tuple[int, int]:
    """Run the selection nodes over weights ``row`` (B,) until one crosses 0.

    ``cp`` is :meth:`Competition.vector`. Returns (winner, steps); the winner is the argmax
    of activation if no node crossed within ``max_steps``.
    """
    tau, h, bias, gain, se, inh, q0, qf, beta, max_steps = cp
    n = row.shape[0]
    lo, hi = row.min(), row.max()
    span = hi - lo
    z = np.zeros(n)
    if span > 0.0:
        for b in range(n):
            z[b] = (row[b] - hi) / span
    q = q0 * epsilon + qf
    u = np.full(n, h)
    f = np.zeros(n)
    sq = np.sqrt(dt)
    for step in range(int(max_steps)):
        total = 0.0
        for b in range(n):
            f[b] = 1.0 / (1.0 + np.exp(-beta * u[b]))
            total += f[b]
        for b in range(n):
            drive = -u[b] + h + bias + gain * z[b] + se * f[b] - inh * (total - f[b])
            u[b] += dt / tau * drive + sq / tau * q * _normal(rng)
        best = 0
        for b in range(1, n):
            if u[b] > u[best]:
                best = b
        if u[best] > 0.0:
            return best, step + 1
    return int(np.argmax(u)), int(max_steps)


@dataclass(frozen=True)
class Event:
    """The active EB reached a stable state: its CoS (success) or its CoD (failure)."""

    state: int  # stable state the attempt started from
    behaviour: int
    success: bool
    start: int  # time step the go signal went on
    end: int  # time step the CoS/CoD crossed threshold


class Organiser:
    """Tick-level organisation of a :class:`BehaviourSystem` by a :class:`Learner`.

    Protocol: ``begin()`` (choose and start the next EB), then ``step()`` every tick (after the
    world has set the sensory signals) until it returns an :class:`Event`; the world judges it
    (next stable state, reward, terminal) and calls ``conclude(...)``; then ``begin()`` again.
    """

    def __init__(self, system: BehaviourSystem, learner: Learner, selection: str = "egreedy",
                 competition: Competition | None = None,
                 rng: np.ndarray | None = None) -> None:
        if selection not in SELECTIONS:
            raise ValueError(f"selection must be one of {SELECTIONS}, not {selection!r}")
        if selection == "competitive" and rng is None:
            raise ValueError("competitive selection needs an rng state (uint64[4])")
        self.system = system
        self.learner = learner
        self.selection = selection
        self.competition = competition or Competition()
        self.rng = rng
        self.failure_state = len(system.ebs)
        self.state = self.failure_state
        self.behaviour: int | None = None
        self.prev: int | None = None
        self.releasing = False
        self.t = 0
        self.start = 0

    def choose(self) -> int:
        """The next behaviour from the current stable state."""
        if self.selection == "egreedy":
            return self.learner.select(self.state)
        row = np.ascontiguousarray(self.learner.values[self.state, : self.failure_state])
        winner, steps = compete(row, self.competition.vector(), self.learner.epsilon,
                                self.system.sim.dt, self.rng)
        self.t += steps  # the competition takes neural time too
        return int(winner)

    def begin(self, behaviour: int | None = None) -> int:
        """Choose (unless given) the next EB; its go signal starts once the last one settled."""
        b = self.choose() if behaviour is None else int(behaviour)
        self.behaviour = b
        self.system.select(None)
        for e in self.system.ebs:  # the world's signals belong to the attempt that ended
            e.set_cos_signal(self.system.sim, 0.0)
            e.set_precondition_unmet(self.system.sim, False)
        self.releasing = self.prev is not None and not self.system.settled(self.prev)
        if not self.releasing:
            self._go()
        return b

    def _go(self) -> None:
        self.system.select(self.behaviour)
        self.start = self.t

    @property
    def attempt_steps(self) -> int:
        """Ticks since the active EB's go signal (for world-side processes)."""
        return self.t - self.start

    def step(self) -> Event | None:
        """One tick of the neural dynamics; an :class:`Event` when the active EB ends."""
        if self.behaviour is None:
            raise RuntimeError("call begin() before step()")
        self.system.step()
        self.t += 1
        if self.releasing:
            if self.system.settled(self.prev):
                self.releasing = False
                self._go()
            return None
        end = self.system.stable_state(self.behaviour)
        if end is None:
            return None
        return Event(self.state, self.behaviour, end == "cos", self.start, self.t)

    def conclude(self, event: Event, next_state: int, reward: float, terminal: bool,
                 truncated: bool = False) -> None:
        """Hand the transition to the learner; the next episode starts in F after the goal."""
        self.learner.observe(event.state, event.behaviour, next_state, reward, terminal,
                             truncated)
        self.state = self.failure_state if terminal else next_state
        self.prev = event.behaviour
        self.behaviour = None
