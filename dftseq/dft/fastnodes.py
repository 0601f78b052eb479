"""Compiled Euler step of the node vector (the fast path of node-only architectures)."""

from __future__ import annotations

import numpy as np
from numba import njit

from dftseq.dft.sigmoid import sigmoid_scalar


@njit(cache=True)
def node_outputs(u: np.ndarray, beta: np.ndarray, theta: np.ndarray, kind: np.ndarray,
                 out: np.ndarray) -> None:
    """Phase 1: out[i] = sigma_i(u[i])."""
    for i in range(u.shape[0]):
        out[i] = sigmoid_scalar(u[i], kind[i], beta[i], theta[i])


@njit(cache=True)
def node_update(u: np.ndarray, out: np.ndarray, W: np.ndarray, h: np.ndarray,
                rate: np.ndarray, stim: np.ndarray, noise_scale: np.ndarray,
                xi: np.ndarray) -> None:
    """Phase 2: u += dt/tau (-u + h + W out + stim) + sqrt(dt)/tau q xi.

    ``rate`` is dt/tau and ``noise_scale`` is sqrt(dt)/tau*q per node; ``xi`` standard normals
    (ignored where noise_scale is 0).
    """
    n = u.shape[0]
    for i in range(n):
        acc = h[i] + stim[i] - u[i]
        for j in range(n):
            w = W[i, j]
            if w != 0.0:
                acc += w * out[j]
        u[i] += rate[i] * acc + noise_scale[i] * xi[i]


@njit(cache=True)
def node_step(u: np.ndarray, out: np.ndarray, W: np.ndarray, h: np.ndarray, rate: np.ndarray,
              beta: np.ndarray, theta: np.ndarray, kind: np.ndarray, stim: np.ndarray,
              noise_scale: np.ndarray, xi: np.ndarray) -> None:
    """One two-phase Euler step of all nodes (outputs first, then every update)."""
    node_outputs(u, beta, theta, kind, out)
    node_update(u, out, W, h, rate, stim, noise_scale, xi)
