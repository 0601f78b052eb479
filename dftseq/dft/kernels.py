"""Compiled element-wise kernels of the field step (fewer temporaries than numpy)."""

from __future__ import annotations

import numpy as np
from numba import njit

from dftseq.dft.sigmoid import sigmoid_scalar


@njit(cache=True)
def sigmoid_into(u: np.ndarray, kind: int, beta: float, theta: float, out: np.ndarray) -> None:
    """out = sigma(u), element-wise over flat contiguous arrays."""
    for i in range(u.size):
        out[i] = sigmoid_scalar(u[i], kind, beta, theta)


@njit(cache=True)
def euler_into(u: np.ndarray, h: float, rate: float, inp: np.ndarray, noise: float,
               xi: np.ndarray) -> None:
    """u += rate (h - u + inp) + noise xi (noise = sqrt(dt)/tau q; xi ignored if 0)."""
    if noise > 0.0:
        for i in range(u.size):
            u[i] += rate * (h - u[i] + inp[i]) + noise * xi[i]
    else:
        for i in range(u.size):
            u[i] += rate * (h - u[i] + inp[i])
