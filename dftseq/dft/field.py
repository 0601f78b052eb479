"""A dynamic neural field of dimension 1 or 2 (eq. (1)); nodes live in :mod:`dftseq.dft.nodes`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dftseq.dft.kernel import Kernel, LateralConvolution
from dftseq.dft.kernels import euler_into, sigmoid_into
from dftseq.dft.sigmoid import Sigmoid, sigmoid

_EMPTY = np.full(1, np.nan)  # the kernel's xi without draws: never read (NaN if it were)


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
        """sigma(u) as a new array (compiled loop for contiguous activations)."""
        s = self.sigmoid
        if not self.u.flags.c_contiguous:
            return sigmoid(self.u, s.code, s.beta, s.theta)
        out = np.empty_like(self.u)
        sigmoid_into(self.u.reshape(-1), s.code, s.beta, s.theta, out.reshape(-1))
        return out

    def integrate(self, inp: np.ndarray, dt: float, xi: np.ndarray | None) -> None:
        """Euler(-Maruyama) update with total input ``inp`` (S + lateral + couplings)."""
        if not (isinstance(inp, np.ndarray) and inp.shape == self.shape
                and inp.dtype == np.float64 and inp.flags.c_contiguous):
            inp = np.ascontiguousarray(np.broadcast_to(inp, self.shape), dtype=np.float64)
        if not self.u.flags.c_contiguous or not self.u.flags.writeable:
            self.u = np.ascontiguousarray(self.u, dtype=np.float64).copy()
        noise = np.sqrt(dt) / self.tau * self.noise if xi is not None else 0.0
        flat_xi = xi.reshape(-1) if xi is not None else _EMPTY
        euler_into(self.u.reshape(-1), float(self.h), dt / self.tau, inp.reshape(-1),
                   float(noise), flat_xi)

    def interaction(self) -> np.ndarray | float:
        """Lateral interaction term from the current ``output``."""
        if self.lateral is None:
            return 0.0
        return self.lateral.apply(self.output)
