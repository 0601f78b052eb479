"""The node step of :mod:`dftseq.dft.fastnodes` for a block of trials, trial-major inner loops.

A block holds ``m`` trials' node vectors as columns: ``U[i, j]`` is node ``i`` of the block's
trial ``j`` (likewise ``OUT``, ``STIM``, ``ACC``, ``Z``; noise lanes ``L[word, lane, j]``).
Every loop here runs innermost over the trials ``j < m``, so LLVM vectorises the coupling
sum, the sigmoid, the Euler update and the normals over trials, however short the diagonal
segments of W are. Per trial these are exactly the operations of
:func:`~dftseq.dft.fastnodes.outputs_of_kind`, :func:`~dftseq.dft.fastnodes.node_update_rows`
and :func:`~dftseq.dft.noise.fill_normals`, in the same order (no fastmath, no
reassociation), so every trial's column gets the bits that trial would get alone.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from dftseq.dft.fastmath import log, logistic, sincos_2pi, sqrt
from dftseq.dft.fastnodes import DIAGONAL
from dftseq.dft.noise import _U2, _step, _unit
from dftseq.dft.sigmoid import LOGISTIC, sigmoid_scalar


@njit(cache=True, inline="always")
def block_outputs(U: np.ndarray, beta: np.ndarray, theta: np.ndarray, kind: int,
                  OUT: np.ndarray, m: int) -> None:
    """Phase 1, eq. (1): OUT[i, j] = sigma(beta_i (U[i, j] - theta_i)) for trials j < m."""
    for i in range(U.shape[0]):
        u, out, b, th = U[i], OUT[i], beta[i], theta[i]
        if kind == LOGISTIC:
            for j in range(m):
                out[j] = logistic(b * (u[j] - th))
        else:
            for j in range(m):
                out[j] = sigmoid_scalar(u[j], kind, b, th)


@njit(cache=True, inline="always")
def _add_scaled(acc: np.ndarray, w: float, x: np.ndarray, m: int) -> None:
    """acc[j] += w * x[j] for j < m (one coupling of W, all trials)."""
    for j in range(m):
        acc[j] += w * x[j]


@njit(cache=True, inline="always")
def block_update(U: np.ndarray, OUT: np.ndarray, layout: tuple, h: np.ndarray,
                 rate: np.ndarray, STIM: np.ndarray, noise_scale: np.ndarray, Z: np.ndarray,
                 n_noisy: int, ACC: np.ndarray, m: int) -> None:
    """Phase 2, eq. (2): U += dt/tau (-U + h + W OUT + STIM) + sqrt(dt)/tau q Z, per trial
    the operations of :func:`~dftseq.dft.fastnodes.node_update_rows` in its order: each row's
    couplings in the layout's segment order (its columns ascending), a ROW segment summed
    into the row's accumulator term by term as there."""
    seg, data = layout
    for i in range(U.shape[0]):
        acc, u, st, hi = ACC[i], U[i], STIM[i], h[i]
        for j in range(m):
            acc[j] = hi + st[j] - u[j]
    for s in range(seg.shape[0]):
        row, col, length, start = seg[s, 0], seg[s, 1], seg[s, 2], seg[s, 3]
        diagonal = seg[s, 4] == DIAGONAL
        for k in range(length):
            r = row + k if diagonal else row
            _add_scaled(ACC[r], data[start + k], OUT[col + k], m)
    for i in range(U.shape[0]):
        acc, u, ri = ACC[i], U[i], rate[i]
        if i < n_noisy:
            z, q = Z[i], noise_scale[i]
            for j in range(m):
                u[j] += ri * acc[j] + q * z[j]
        else:
            for j in range(m):
                u[j] += ri * acc[j]


@njit(cache=True, inline="always")
def block_normals(L: np.ndarray, Z: np.ndarray, m: int) -> None:
    """:func:`~dftseq.dft.noise.fill_normals` for trials j < m: trial j's lanes
    ``L[:, :, j]`` fill column ``Z[:, j]`` (round k, lane l: two outputs, uniforms v, w at
    rows 8k + l and M + 8k + l, M = half the rows; then Box-Muller
    (z, z') = sqrt(-2 log(1 - v)) (cos 2 pi w, sin 2 pi w))."""
    lanes = np.uint64(L.shape[1])
    half = np.uint64(Z.shape[0]) // _U2
    for k in range(half // lanes):
        for lane in range(lanes):
            s0, s1, s2, s3 = L[0, lane], L[1, lane], L[2, lane], L[3, lane]
            za, zb = Z[lanes * k + lane], Z[half + lanes * k + lane]
            for j in range(m):
                a, w0, w1, w2, w3 = _step(s0[j], s1[j], s2[j], s3[j])
                b, w0, w1, w2, w3 = _step(w0, w1, w2, w3)
                s0[j], s1[j], s2[j], s3[j] = w0, w1, w2, w3
                za[j] = _unit(a)
                zb[j] = _unit(b)
    for r in range(half):
        za, zb = Z[r], Z[half + r]
        for j in range(m):
            v, w = za[j], zb[j]
            rad = sqrt(-2.0 * log(1.0 - v))
            c, sn = sincos_2pi(w)
            za[j] = rad * c
            zb[j] = rad * sn
