"""The node-only behaviour system as flat arrays, run by compiled code until the next event.

:func:`compile_system` extracts the node vector of a :class:`~dftseq.behavior.eb.BehaviourSystem`
(W, h, dt/tau, sigmoid, noise) and the node indices of every EB. :func:`run_attempt` then runs
one behaviour attempt entirely in numba: a release phase (every go signal off until the
previous EB's CoS and CoD are below threshold again), then the go signal for EB ``b``, with the
world's sensory CoS signal switched on ``cos_at`` steps after the start (never if < 0) or the
precondition signal on at once, the CoD timers, and two-phase Euler steps
(:func:`dftseq.dft.fastnodes.node_step`) until EB ``b``'s CoS or CoD node crosses threshold.
It is step-for-step the same dynamics as :meth:`BehaviourSystem.step` (tested).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from dftseq.behavior.eb import THRESHOLD, BehaviourSystem
from dftseq.dft.fastnodes import node_outputs, node_step
from dftseq.learn.rng import uniform

EV_COS = 0
EV_COD = 1
EV_STUCK = 2

# columns of the EB index table
I_TASK, I_INT, I_COS, I_COD, I_PRE = range(5)


@dataclass
class CompiledSystem:
    """Arrays of one behaviour system (shared by every trial; the state lives elsewhere)."""

    names: tuple[str, ...]
    W: np.ndarray
    h: np.ndarray
    rate: np.ndarray  # dt / tau
    beta: np.ndarray
    theta: np.ndarray
    kind: np.ndarray
    noise_scale: np.ndarray  # sqrt(dt) / tau * q
    idx: np.ndarray  # (B, 5) node indices: task, intention, cos, cod, precondition
    signals: np.ndarray  # go, cos signal, precondition signal, timer -> cod, timeout, dt

    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        u = self.h.copy()
        out = np.zeros_like(u)
        node_outputs(u, self.beta, self.theta, self.kind, out)
        return u, out


def compile_system(system: BehaviourSystem) -> CompiledSystem:
    """Flatten the node vector and EB wiring of ``system`` (it must have no fields)."""
    sim = system.sim
    if sim.fields:
        raise ValueError("the compiled path is node-only; this system has fields")
    if np.any(sim.nodes.stimulus != 0.0):  # e.g. CoS-memory biases of add_precondition
        raise ValueError("the compiled path starts every attempt from zero stimuli; this "
                         "system has persistent node inputs (precondition memories?)")
    g = sim.nodes
    index = {n: i for i, n in enumerate(g.names)}
    idx = np.array([[index[e.task], index[e.intention], index[e.cos], index[e.cod],
                     index[e.precondition]] for e in system.ebs], dtype=np.int64)
    p = system.ebs[0].params
    if any(e.params != p for e in system.ebs):
        raise ValueError("the compiled path needs one EBParams for all behaviours")
    signals = np.array([p.go, p.cos_signal, p.precondition_signal, p.timer_to_cod,
                        float(p.timeout), sim.dt])
    return CompiledSystem(
        names=tuple(g.names), W=np.ascontiguousarray(g.W), h=g.h.copy(), rate=sim.dt / g.tau,
        beta=g.beta.copy(), theta=g.theta.copy(), kind=g.kind.copy(),
        noise_scale=np.sqrt(sim.dt) / g.tau * g.noise, idx=idx, signals=signals,
    )


@numba.njit(cache=True)
def _normals(rng: np.ndarray, xi: np.ndarray) -> None:
    """Standard normals by the Box-Muller transform on xoshiro256** uniforms."""
    n = xi.shape[0]
    for i in range(0, n, 2):
        u1 = 1.0 - uniform(rng)  # (0, 1]
        u2 = uniform(rng)
        r = np.sqrt(-2.0 * np.log(u1))
        xi[i] = r * np.cos(2.0 * np.pi * u2)
        if i + 1 < n:
            xi[i + 1] = r * np.sin(2.0 * np.pi * u2)


@numba.njit(cache=True)
def _tick(u, out, W, h, rate, beta, theta, kind, stim, noise_scale, xi, rng, noisy, idx,
          timers, signals, t, log_every, log_t, log_u, log_n):
    """Timers from the current outputs, one node step, optional log sample; returns t + 1."""
    timer_w, timeout, dt = signals[3], signals[4], signals[5]
    for e in range(idx.shape[0]):
        if out[idx[e, I_INT]] >= 0.5:
            timers[e] += dt
        else:
            timers[e] = 0.0
        stim[idx[e, I_COD]] = timer_w if timers[e] >= timeout else 0.0
    if noisy:
        _normals(rng, xi)
    node_step(u, out, W, h, rate, beta, theta, kind, stim, noise_scale, xi)
    t += 1
    if log_every > 0 and t % log_every == 0 and log_n[0] < log_t.shape[0]:
        k = log_n[0]
        log_t[k] = t
        log_u[k, :] = u
        log_n[0] = k + 1
    return t


@numba.njit(cache=True)
def run_attempt(u, out, W, h, rate, beta, theta, kind, noise_scale, idx, signals, timers, rng,
                prev, b, cos_at, unmet, max_steps, t, log_every, log_t, log_u, log_n):
    """Release the previous EB, then run EB ``b`` until its CoS or CoD (see module docstring).

    ``t`` is the trial's time-step counter before the call. Returns
    ``(event, start, end)``: EV_COS / EV_COD / EV_STUCK, the time step the go signal went on
    and the time step of the event.
    """
    n = u.shape[0]
    stim = np.zeros(n)
    xi = np.zeros(n)
    noisy = False
    for i in range(n):
        if noise_scale[i] > 0.0:
            noisy = True
    go, cos_w, pre_w = signals[0], signals[1], signals[2]
    steps = 0
    if prev >= 0:  # release: no go signal until the last EB's CoS and CoD are off again
        while u[idx[prev, I_COS]] > THRESHOLD or u[idx[prev, I_COD]] > THRESHOLD:
            t = _tick(u, out, W, h, rate, beta, theta, kind, stim, noise_scale, xi, rng, noisy,
                      idx, timers, signals, t, log_every, log_t, log_u, log_n)
            steps += 1
            if steps >= max_steps:
                return EV_STUCK, t, t
    start = t
    stim[idx[b, I_TASK]] = go
    if unmet:
        stim[idx[b, I_PRE]] = pre_w
    k = 0
    while k < max_steps:
        if cos_at >= 0 and k >= cos_at:
            stim[idx[b, I_COS]] = cos_w
        t = _tick(u, out, W, h, rate, beta, theta, kind, stim, noise_scale, xi, rng, noisy,
                  idx, timers, signals, t, log_every, log_t, log_u, log_n)
        k += 1
        if u[idx[b, I_COS]] > THRESHOLD:
            return EV_COS, start, t
        if u[idx[b, I_COD]] > THRESHOLD:
            return EV_COD, start, t
    return EV_STUCK, start, t
