"""Compiled Euler step of the node vector (the fast path of node-only architectures).

:func:`node_step` (dense W, libm sigmoid) is the plain compiled step, checked against the
Python simulator. The neural agent uses the SIMD-friendly pair :func:`outputs_of_kind` and
:func:`node_update_rows` (W in :func:`row_layout`, the branch-free logistic of
:mod:`dftseq.dft.fastmath`, normals from :mod:`dftseq.dft.noise`), eq. (2) with the same
operations in the same order per node, written so that LLVM vectorises the loops.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from dftseq.dft.fastmath import logistic
from dftseq.dft.sigmoid import LOGISTIC, sigmoid_scalar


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


# ---- the SIMD-friendly step used by the neural agent (compiled.py, batched.py) ----------

def row_layout(W: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                       np.ndarray]:
    """``(perm, inv, cnt, data, col)``: the non-zeros of ``W`` sliced by position in the row.

    Rows are taken in ``perm`` order (most non-zeros first, ties by index; ``inv`` is the
    inverse permutation). ``data[k, r]``, ``col[k, r]`` is the k-th non-zero (columns
    ascending) of row ``perm[r]``, for ``r < cnt[k]`` (the rows with more than k non-zeros
    are the first ``cnt[k]`` ones); the rest is padding (0.0, column 0). Summing over k for
    every row visits its weights in the dense loop's order (:func:`node_update`), and the
    loop over r is contiguous, so it vectorises.
    """
    W = np.ascontiguousarray(W, dtype=np.float64)
    n = W.shape[0]
    nnz = (W != 0.0).sum(axis=1)
    perm = np.argsort(-nnz, kind="stable").astype(np.int64)
    inv = np.empty(n, dtype=np.int64)
    inv[perm] = np.arange(n, dtype=np.int64)
    K = int(nnz.max()) if n else 0
    data, col = np.zeros((K, n)), np.zeros((K, n), dtype=np.int64)
    for r, i in enumerate(perm):
        cols = np.flatnonzero(W[i])
        data[: cols.size, r], col[: cols.size, r] = W[i, cols], cols
    cnt = np.array([(nnz > k).sum() for k in range(K)], dtype=np.int64)
    return perm, inv, cnt, data, col


def noise_slots(noise_scale: np.ndarray) -> tuple[np.ndarray, int]:
    """Per node, its normal's index in the noise buffer (noisy nodes in order; 0 for the
    noiseless, whose normal is multiplied by 0), and the number of noisy nodes."""
    noisy = noise_scale > 0.0
    slot = np.where(noisy, np.cumsum(noisy) - 1, 0).astype(np.int64)
    return slot, int(noisy.sum())


@njit(cache=True, inline="always")
def logistic_outputs(u: np.ndarray, beta: np.ndarray, theta: np.ndarray,
                     out: np.ndarray) -> None:
    """Phase 1 for logistic nodes: out[i] = 1 / (1 + exp(-beta_i (u_i - theta_i)))
    with the branch-free :func:`dftseq.dft.fastmath.logistic` (vectorises)."""
    for i in range(u.shape[0]):
        out[i] = logistic(beta[i] * (u[i] - theta[i]))


@njit(cache=True, inline="always")
def outputs_of_kind(u: np.ndarray, beta: np.ndarray, theta: np.ndarray, kind: int,
                    out: np.ndarray) -> None:
    """Phase 1 when every node has sigmoid ``kind``: logistic (fast) or abs-sigmoid."""
    if kind == LOGISTIC:
        logistic_outputs(u, beta, theta, out)
    else:
        for i in range(u.shape[0]):
            out[i] = sigmoid_scalar(u[i], kind, beta[i], theta[i])


@njit(cache=True, inline="always")
def node_update_rows(u: np.ndarray, out: np.ndarray, layout: tuple, h: np.ndarray,
                     rate: np.ndarray, stim: np.ndarray, noise_scale: np.ndarray,
                     z: np.ndarray, slot: np.ndarray, acc: np.ndarray) -> None:
    """Phase 2 with W in :func:`row_layout`: u += dt/tau (-u + h + W out + stim)
    + sqrt(dt)/tau q xi, xi_i = z[slot_i]; the same operations as :func:`node_update`
    in the same order (``acc`` is scratch of the nodes' size)."""
    perm, inv, cnt, data, col = layout
    for r in range(u.shape[0]):
        i = perm[r]
        acc[r] = h[i] + stim[i] - u[i]
    for k in range(cnt.shape[0]):
        for r in range(cnt[k]):
            acc[r] += data[k, r] * out[col[k, r]]
    for i in range(u.shape[0]):
        u[i] += rate[i] * acc[inv[i]] + noise_scale[i] * z[slot[i]]
