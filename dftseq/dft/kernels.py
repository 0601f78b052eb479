"""Compiled element-wise kernels of the field step (fewer temporaries than numpy).

The logistic loop uses approximate-function fast math (vectorised exp) but keeps IEEE
inf/nan semantics, so exp overflow for very negative activations still gives 0.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from dftseq.dft.sigmoid import LOGISTIC

_FAST = {"contract", "afn", "reassoc", "arcp", "nsz"}


@njit(cache=True, fastmath=_FAST)
def _logistic(u: np.ndarray, beta: float, theta: float, out: np.ndarray) -> None:
    for i in range(u.size):
        out[i] = 1.0 / (1.0 + np.exp(-beta * (u[i] - theta)))


@njit(cache=True, fastmath=_FAST)
def _abs_sigmoid(u: np.ndarray, beta: float, theta: float, out: np.ndarray) -> None:
    for i in range(u.size):
        x = beta * (u[i] - theta)
        out[i] = 0.5 * (1.0 + x / (1.0 + abs(x)))


@njit(cache=True)
def sigmoid_into(u: np.ndarray, kind: int, beta: float, theta: float, out: np.ndarray) -> None:
    """out = sigma(u), element-wise over flat contiguous arrays."""
    if kind == LOGISTIC:
        _logistic(u, beta, theta, out)
    else:
        _abs_sigmoid(u, beta, theta, out)


@njit(cache=True, fastmath=_FAST)
def euler_into(u: np.ndarray, h: float, rate: float, inp: np.ndarray, noise: float,
               xi: np.ndarray) -> None:
    """u += rate (h - u + inp) + noise xi (noise = sqrt(dt)/tau q; xi ignored if 0)."""
    if noise > 0.0:
        for i in range(u.size):
            u[i] += rate * (h - u[i] + inp[i]) + noise * xi[i]
    else:
        for i in range(u.size):
            u[i] += rate * (h - u[i] + inp[i])
