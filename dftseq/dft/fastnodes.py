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


def csr(W: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(indptr, indices, data) of the non-zero entries of ``W``, row by row, columns ascending.

    :func:`node_update_csr` sums them in the same order as :func:`node_update` sums the
    non-zero entries of the dense row, so both give bit-identical results.
    """
    W = np.ascontiguousarray(W, dtype=np.float64)
    rows, cols = np.nonzero(W)  # row-major order: columns ascending within a row
    indptr = np.zeros(W.shape[0] + 1, dtype=np.int64)
    np.add.at(indptr, rows + 1, 1)
    return np.cumsum(indptr), cols.astype(np.int64), W[rows, cols].copy()


@njit(cache=True, inline="always")
def node_update_csr(u: np.ndarray, out: np.ndarray, indptr: np.ndarray, indices: np.ndarray,
                    data: np.ndarray, h: np.ndarray, rate: np.ndarray, stim: np.ndarray,
                    noise_scale: np.ndarray, xi: np.ndarray) -> None:
    """:func:`node_update` with W in compressed rows (:func:`csr`): same sums, same order."""
    for i in range(u.shape[0]):
        acc = h[i] + stim[i] - u[i]
        for k in range(indptr[i], indptr[i + 1]):
            acc += data[k] * out[indices[k]]
        u[i] += rate[i] * acc + noise_scale[i] * xi[i]
