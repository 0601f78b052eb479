"""All 0D nodes of an architecture in one state vector: a step is one mat-vec.

Node i obeys tau_i du_i/dt = -u_i + h_i + sum_j W_ij sigma_j(u_j) + I_i + noise, where the
diagonal of W holds self-excitation and I collects external and field inputs (eq. (1) with a
discrete kernel, as COSIVINA's LateralInteractionsDiscrete).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dftseq.dft.sigmoid import ABS, LOGISTIC, Sigmoid, sigmoid


@dataclass(frozen=True)
class Node:
    """Handle of one node inside a :class:`NodeGroup`."""

    name: str
    index: int
    shape: tuple[int, ...] = ()


class NodeGroup:
    """Growable arrays of node parameters and state."""

    def __init__(self) -> None:
        self.names: list[str] = []
        self.tau = np.zeros(0)
        self.h = np.zeros(0)
        self.beta = np.zeros(0)
        self.theta = np.zeros(0)
        self.kind = np.zeros(0, dtype=np.int64)
        self.noise = np.zeros(0)
        self.W = np.zeros((0, 0))
        self.u = np.zeros(0)
        self.output = np.zeros(0)
        self.stimulus = np.zeros(0)

    def __len__(self) -> int:
        return len(self.names)

    def add(self, name: str, tau: float, h: float, sig: Sigmoid, self_excitation: float,
            noise: float) -> Node:
        """Append a node resting at ``h`` (its W row/column zero except self-excitation)."""
        if tau <= 0:
            raise ValueError(f"node {name!r}: tau must be > 0")
        i = len(self.names)
        self.names.append(name)
        self.tau = np.append(self.tau, float(tau))
        self.h = np.append(self.h, float(h))
        self.beta = np.append(self.beta, float(sig.beta))
        self.theta = np.append(self.theta, float(sig.theta))
        self.kind = np.append(self.kind, sig.code)
        self.noise = np.append(self.noise, float(noise))
        W = np.zeros((i + 1, i + 1))
        W[:i, :i] = self.W
        W[i, i] = float(self_excitation)
        self.W = W
        self.u = np.append(self.u, float(h))
        self.stimulus = np.append(self.stimulus, 0.0)
        self.output = self.compute_output()
        return Node(name, i)

    def compute_output(self) -> np.ndarray:
        """sigma_i(u_i) of every node, each with its own sigmoid kind, beta and theta."""
        if len(self.names) == 0:
            return np.zeros(0)
        if np.all(self.kind == LOGISTIC):
            return sigmoid(self.u, LOGISTIC, self.beta, self.theta)
        return np.where(self.kind == ABS, sigmoid(self.u, ABS, self.beta, self.theta),
                        sigmoid(self.u, LOGISTIC, self.beta, self.theta))

    def reset(self) -> None:
        """Every node back to its resting level, stimuli cleared."""
        self.u = self.h.copy()
        self.stimulus = np.zeros(len(self.names))
        self.output = self.compute_output()
