"""Output non-linearities sigma(u) of eq. (1): logistic (default) and abs-sigmoid (cedar)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.special import expit

LOGISTIC = 0
ABS = 1
KINDS = {"logistic": LOGISTIC, "abs": ABS}


@dataclass(frozen=True)
class Sigmoid:
    """sigma(u) = 1/(1+exp(-beta(u-theta))) (logistic) or 0.5(1+beta x/(1+beta|x|)) (abs)."""

    kind: str = "logistic"
    beta: float = 4.0
    theta: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"unknown sigmoid kind {self.kind!r}; use one of {sorted(KINDS)}")

    @property
    def code(self) -> int:
        return KINDS[self.kind]

    def __call__(self, u: np.ndarray | float) -> np.ndarray:
        return sigmoid(np.asarray(u, dtype=np.float64), self.code, self.beta, self.theta)


def sigmoid(u: np.ndarray, kind: int, beta: float, theta: float = 0.0) -> np.ndarray:
    """Vectorised sigma(u) for either kind (numpy)."""
    x = beta * (u - theta)
    if kind == LOGISTIC:
        return expit(x)
    return 0.5 * (1.0 + x / (1.0 + np.abs(x)))


@njit(cache=True, inline="always")
def sigmoid_scalar(u: float, kind: int, beta: float, theta: float) -> float:
    """sigma(u) for one value (compiled code)."""
    x = beta * (u - theta)
    if kind == LOGISTIC:
        if x >= 0.0:
            return 1.0 / (1.0 + np.exp(-x))
        e = np.exp(x)
        return e / (1.0 + e)
    return 0.5 * (1.0 + x / (1.0 + abs(x)))
