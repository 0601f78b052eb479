"""The node-only behaviour system as flat arrays, run by compiled code until the next event.

:func:`compile_system` extracts the node vector of a :class:`~dftseq.behavior.eb.BehaviourSystem`
(W in :func:`~dftseq.dft.fastnodes.diagonal_layout`, h, dt/tau, sigmoid, noise) and the node indices
of every EB. :func:`attempt` then runs one behaviour attempt entirely in numba: a release phase
(every go signal off until the previous EB's CoS and CoD are below threshold again), then the
go signal for EB ``b``, with the world's sensory CoS signal switched on ``cos_at`` steps after
the start (never if < 0) or the precondition signal on at once, the CoD timers, and two-phase
Euler steps (outputs, then updates: eq. (2)) until EB ``b``'s CoS or CoD node crosses
threshold. It is step-for-step the dynamics of :meth:`BehaviourSystem.step`, with the
SIMD-friendly arithmetic of :mod:`dftseq.dft.fastmath` (sigmoid) and :mod:`dftseq.dft.noise`
(normals): without noise equal to it up to rounding (tested), with noise drawing its own
stream. :func:`attempt` is the one kernel of both the per-trial reference
(:class:`~dftseq.behavior.neural_agent.NeuralRunner`, through :func:`run_attempt`) and the
batched runner, so the two give the same bits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from dftseq.behavior.eb import THRESHOLD, BehaviourSystem
from dftseq.dft.fastnodes import diagonal_layout, kernel_order, node_update_rows, outputs_of_kind
from dftseq.dft.noise import PER_ROUND, fill_normals, rounds_for

EV_COS = 0
EV_COD = 1
EV_STUCK = 2

# columns of the EB index table
I_TASK, I_INT, I_COS, I_COD, I_PRE = range(5)


@dataclass
class CompiledSystem:
    """Arrays of one behaviour system (shared by every trial; the state lives elsewhere).

    Nodes are in :func:`~dftseq.dft.fastnodes.kernel_order` (``names`` says which is which;
    the noisy nodes are the first ``n_noisy``).
    """

    names: tuple[str, ...]
    W: np.ndarray
    h: np.ndarray
    rate: np.ndarray  # dt / tau
    beta: np.ndarray
    theta: np.ndarray
    kind: int  # one sigmoid kind for every node (dftseq.dft.sigmoid codes)
    noise_scale: np.ndarray  # sqrt(dt) / tau * q
    idx: np.ndarray  # (B, 5) node indices: task, intention, cos, cod, precondition
    signals: np.ndarray  # go, cos signal, precondition signal, timer -> cod, timeout, dt

    def __post_init__(self) -> None:
        self.layout = diagonal_layout(self.W)
        self.n_noisy = int((self.noise_scale > 0.0).sum())
        if np.any(self.noise_scale[self.n_noisy:] > 0.0):
            raise ValueError("nodes must be in kernel order (noisy nodes first)")
        self.n_normals = PER_ROUND * max(1, rounds_for(self.n_noisy))

    def arrays(self) -> tuple:
        """The kernel's system tuple (see :func:`attempt`)."""
        return (self.layout, self.h, self.rate, self.beta, self.theta, self.noise_scale,
                self.n_noisy)

    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        u = self.h.copy()
        out = np.zeros_like(u)
        outputs_of_kind(u, self.beta, self.theta, self.kind, out)
        return u, out

    def buffers(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Fresh scratch (stim, z, acc) for :func:`attempt`."""
        n = self.h.shape[0]
        return np.zeros(n), np.zeros(self.n_normals), np.zeros(n)


def compile_system(system: BehaviourSystem) -> CompiledSystem:
    """Flatten the node vector and EB wiring of ``system`` (it must have no fields)."""
    sim = system.sim
    if sim.fields:
        raise ValueError("the compiled path is node-only; this system has fields")
    if np.any(sim.nodes.stimulus != 0.0):  # e.g. CoS-memory biases of add_precondition
        raise ValueError("the compiled path starts every attempt from zero stimuli; this "
                         "system has persistent node inputs (precondition memories?)")
    g = sim.nodes
    if np.any(g.kind != g.kind[0]):
        raise ValueError("the compiled path needs one sigmoid kind for all nodes")
    noise_scale = np.sqrt(sim.dt) / g.tau * g.noise
    order = kernel_order(g.names, noise_scale)
    names = [g.names[i] for i in order]
    index = {n: i for i, n in enumerate(names)}
    idx = np.array([[index[e.task], index[e.intention], index[e.cos], index[e.cod],
                     index[e.precondition]] for e in system.ebs], dtype=np.int64)
    p = system.ebs[0].params
    if any(e.params != p for e in system.ebs):
        raise ValueError("the compiled path needs one EBParams for all behaviours")
    signals = np.array([p.go, p.cos_signal, p.precondition_signal, p.timer_to_cod,
                        float(p.timeout), sim.dt])
    return CompiledSystem(
        names=tuple(names), W=np.ascontiguousarray(g.W[np.ix_(order, order)]), h=g.h[order],
        rate=(sim.dt / g.tau)[order], beta=g.beta[order], theta=g.theta[order],
        kind=int(g.kind[0]), noise_scale=noise_scale[order], idx=idx, signals=signals,
    )


@numba.njit(cache=True, inline="always")
def _tick(u, out, sysa, kind, buf, lanes, noisy, idx, timers, signals, t, log_every, log_t,
          log_u, log_n):
    """Timers from the current outputs, one node step, optional log sample; returns t + 1."""
    layout, h, rate, beta, theta, noise_scale, n_noisy = sysa
    stim, z, acc = buf
    timer_w, timeout, dt = signals[3], signals[4], signals[5]
    for e in range(idx.shape[0]):
        if out[idx[e, I_INT]] >= 0.5:
            timers[e] += dt
        else:
            timers[e] = 0.0
        stim[idx[e, I_COD]] = timer_w if timers[e] >= timeout else 0.0
    if noisy:
        fill_normals(lanes, z)
    outputs_of_kind(u, beta, theta, kind, out)
    node_update_rows(u, out, layout, h, rate, stim, noise_scale, z, n_noisy, acc)
    t += 1
    if log_every > 0 and t % log_every == 0 and log_n[0] < log_t.shape[0]:
        k = log_n[0]
        log_t[k] = t
        for i in range(u.shape[0]):  # a loop, not log_u[k, :] = u: no shape-check branch
            log_u[k, i] = u[i]
        log_n[0] = k + 1
    return t


@numba.njit(cache=True, inline="always")
def _held(u, idx, e):
    """Whether EB ``e``'s CoS or CoD node is still above threshold."""
    return u[idx[e, I_COS]] > THRESHOLD or u[idx[e, I_COD]] > THRESHOLD


@numba.njit(cache=True, inline="always")
def _go(stim, idx, b, go, unmet, pre_w):
    """EB ``b``'s go signal on (and its precondition input when unmet)."""
    stim[idx[b, I_TASK]] = go
    if unmet:
        stim[idx[b, I_PRE]] = pre_w


@numba.njit(cache=True, error_model="numpy")  # no ZeroDivisionError branches: vectorisable
def attempt(u, out, sysa, kind, idx, signals, timers, lanes, buf, prev, b, cos_at, unmet,
            max_steps, t, log_every, log_t, log_u, log_n):
    """Release the previous EB, then run EB ``b`` until its CoS or CoD (module docstring).

    ``sysa`` is :meth:`CompiledSystem.arrays`, ``lanes`` the trial's noise lanes
    (:mod:`dftseq.dft.noise`), ``buf`` scratch from :meth:`CompiledSystem.buffers`; ``t`` is
    the trial's time-step counter before the call. Returns ``(event, start, end)``:
    EV_COS / EV_COD / EV_STUCK, the time step the go signal went on and the time step of the
    event.
    """
    stim = buf[0]
    noisy = sysa[6] > 0
    for i in range(u.shape[0]):
        stim[i] = 0.0
    go, cos_w, pre_w = signals[0], signals[1], signals[2]
    # one loop with one _tick call site (it is inlined: one site compiles in half the time):
    # first the release (no go signal until the last EB's CoS and CoD are off again), then
    # EB b from its go signal until its CoS or CoD
    releasing = prev >= 0 and _held(u, idx, prev)
    start = t
    if not releasing:
        _go(stim, idx, b, go, unmet, pre_w)
    steps = 0
    k = 0
    while True:
        if not releasing:
            if k >= max_steps:
                return EV_STUCK, start, t
            if cos_at >= 0 and k >= cos_at:
                stim[idx[b, I_COS]] = cos_w
        t = _tick(u, out, sysa, kind, buf, lanes, noisy, idx, timers, signals, t, log_every,
                  log_t, log_u, log_n)
        if releasing:
            steps += 1
            if steps >= max_steps:
                return EV_STUCK, t, t
            if not _held(u, idx, prev):
                releasing = False
                start = t
                _go(stim, idx, b, go, unmet, pre_w)
        else:
            k += 1
            if u[idx[b, I_COS]] > THRESHOLD:
                return EV_COS, start, t
            if u[idx[b, I_COD]] > THRESHOLD:
                return EV_COD, start, t


def run_attempt(system: CompiledSystem, u, out, timers, lanes, prev, b, cos_at, unmet,
                max_steps, t, log_every, log_t, log_u, log_n) -> tuple[int, int, int]:
    """:func:`attempt` of one trial with fresh scratch (the per-trial reference's call)."""
    return attempt(u, out, system.arrays(), system.kind, system.idx, system.signals, timers,
                   lanes, system.buffers(), prev, b, cos_at, unmet, max_steps, t, log_every,
                   log_t, log_u, log_n)
