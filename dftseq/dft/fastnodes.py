"""Compiled Euler step of the node vector (the fast path of node-only architectures).

:func:`node_step` (dense W, libm sigmoid) is the plain compiled step, checked against the
Python simulator. The neural agent uses the SIMD-friendly pair :func:`outputs_of_kind` and
:func:`node_update_rows` (W in :func:`diagonal_layout`, the branch-free logistic of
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

def kernel_order(names: list[str] | tuple[str, ...], noise_scale: np.ndarray) -> np.ndarray:
    """The node order of the fast kernel: noisy nodes first, then role-major (the part of
    the name after its last dot: all intentions, all CoS, ... in order of first appearance),
    ties by index. Same-role couplings of different EBs then lie on one diagonal of W, so
    :func:`diagonal_layout` finds few, dense segments; the noisy nodes are a prefix."""
    roles: dict[str, int] = {}
    role = [roles.setdefault(str(n).rsplit(".", 1)[-1], len(roles)) for n in names]
    noiseless = ~(np.asarray(noise_scale) > 0.0)
    return np.lexsort((np.arange(len(role)), np.asarray(role), noiseless))


DIAGONAL, ROW = 0, 1  # segment kinds


def diagonal_layout(W: np.ndarray, max_gap: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """``(seg, data)``: the non-zeros of ``W`` as segments of its diagonals (and rows).

    Row ``seg[s] = (row, col, length, start, kind)`` (uint64: indices that need no
    negative-index check, so LLVM vectorises) describes segment s. A DIAGONAL segment holds
    ``W[row + k, col + k]`` at ``data[start + k]`` for ``k < length`` (0.0 where W has none:
    entries of a diagonal closer than ``max_gap`` share a segment, and adding 0.0 changes no
    sum); a ROW segment holds ``W[row, col + k]`` (single entries of consecutive diagonals in
    one row, e.g. a node summing many others, merged: one loop instead of many).
    Segments are sorted by offset ``col - row``, then rows, so summing them in order visits
    every row's weights with columns ascending, the dense loop's order
    (:func:`node_update`), and each segment is a contiguous loop.
    """
    W = np.ascontiguousarray(W, dtype=np.float64)
    rows, cols = np.nonzero(W)
    seg: list[list[int]] = []
    data: list[float] = []
    for off in np.unique(cols - rows):
        r = np.sort(rows[cols - rows == off])
        for part in np.split(r, np.flatnonzero(np.diff(r) > max_gap) + 1):
            lo, hi = int(part[0]), int(part[-1]) + 1
            last = seg[-1] if seg else None
            if (hi - lo == 1 and last is not None and last[0] == lo
                    and last[1] + last[2] == lo + off and (last[4] == ROW or last[2] == 1)):
                last[2], last[4] = last[2] + 1, ROW  # the next column of the same row
            else:
                seg.append([lo, lo + int(off), hi - lo, len(data), DIAGONAL])
            data.extend(W[i, i + off] for i in range(lo, hi))
    return np.array(seg, dtype=np.uint64).reshape(-1, 5), np.array(data, dtype=np.float64)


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
                     z: np.ndarray, n_noisy: int, acc: np.ndarray) -> None:
    """Phase 2 with W in :func:`diagonal_layout`: u += dt/tau (-u + h + W out + stim)
    + sqrt(dt)/tau q xi, with xi_i = z[i] for the noisy nodes ``i < n_noisy`` and no noise
    term for the others (whose noise scale is 0): per node the operations of
    :func:`node_update` in the same order. ``acc`` is scratch of the nodes' size."""
    seg, data = layout
    n = u.shape[0]
    for i in range(n):
        acc[i] = h[i] + stim[i] - u[i]
    for s in range(seg.shape[0]):
        row, col, length, start = seg[s, 0], seg[s, 1], seg[s, 2], seg[s, 3]
        if seg[s, 4] == DIAGONAL:
            for k in range(length):
                acc[row + k] += data[start + k] * out[col + k]
        else:
            a = acc[row]
            for k in range(length):
                a += data[start + k] * out[col + k]
            acc[row] = a
    for i in range(n_noisy):
        u[i] += rate[i] * acc[i] + noise_scale[i] * z[i]
    for i in range(n_noisy, n):
        u[i] += rate[i] * acc[i]
