"""A dynamic neural field of dimension 1 or 2 (eq. (1)); nodes live in :mod:`dftseq.dft.nodes`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dftseq.dft.kernel import Kernel, LateralConvolution
from dftseq.dft.sigmoid import Sigmoid, sigmoid


@dataclass
class Field:
    """tau du/dt = -u + h + S + (w * sigma(u)) + g sum sigma(u) + noise, over ``shape``.

    ``u`` starts at the resting level ``h``. ``output`` holds sigma(u) as computed in the first
    phase of the last step (what every coupling read). ``stimulus`` is the persistent external
    input S (set with :meth:`Simulator.set_input`).
    """

    name: str
    shape: tuple[int, ...]
    tau: float = 10.0
    h: float = -5.0
    sigmoid: Sigmoid = field(default_factory=Sigmoid)
    kernel: Kernel | None = None
    noise: float = 0.0  # q: adds sqrt(dt)/tau * q * xi per step (Euler-Maruyama)
    u: np.ndarray = field(init=False, repr=False)
    output: np.ndarray = field(init=False, repr=False)
    stimulus: np.ndarray = field(init=False, repr=False)
    lateral: LateralConvolution | None = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.shape = tuple(int(n) for n in self.shape)
        if not 1 <= len(self.shape) <= 3:
            raise ValueError(f"field {self.name!r}: shape {self.shape} must have 1-3 axes "
                             "(use Simulator.add_node for 0D nodes)")
        if self.tau <= 0:
            raise ValueError(f"field {self.name!r}: tau must be > 0")
        self.lateral = self.kernel.bind(self.shape) if self.kernel is not None else None
        self.reset()

    def reset(self) -> None:
        """Activation back to the resting level, stimulus cleared."""
        self.u = np.full(self.shape, float(self.h))
        self.output = self.compute_output()
        self.stimulus = np.zeros(self.shape)

    def compute_output(self) -> np.ndarray:
        s = self.sigmoid
        return sigmoid(self.u, s.code, s.beta, s.theta)

    def interaction(self) -> np.ndarray | float:
        """Lateral interaction term from the current ``output``."""
        if self.lateral is None:
            return 0.0
        return self.lateral.apply(self.output)
