"""Projections that map one element's output onto another element's input shape.

A coupling applies ``weight * op(sigma(u_source))``. The ops mirror COSIVINA's SumDimension /
ExpandDimension2D / GaussKernel and cedar's Projection step: contract a dimension (sum or max),
expand a 1D output as a ridge over 2D, map a node by a fixed (Gaussian) pattern, smooth by a
Gaussian, or reorder axes. Ops compose with :class:`Chain`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from dftseq.dft.kernel import PERIODIC, Gauss, Kernel, LateralConvolution


class Projection(Protocol):
    """Maps an output array of ``in_shape`` to an array of ``out_shape(in_shape)``."""

    def out_shape(self, in_shape: tuple[int, ...]) -> tuple[int, ...]: ...

    def __call__(self, x: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class Identity:
    """Same shape, element-wise."""

    def out_shape(self, in_shape: tuple[int, ...]) -> tuple[int, ...]:
        return in_shape

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return x


@dataclass(frozen=True)
class Contract:
    """Reduce ``axes`` (all if None) by ``sum`` or ``max`` (max keeps resting leaks small)."""

    axes: tuple[int, ...] | None = None
    mode: str = "sum"

    def __post_init__(self) -> None:
        if self.mode not in ("sum", "max"):
            raise ValueError(f"Contract mode must be 'sum' or 'max', not {self.mode!r}")

    def _axes(self, ndim: int) -> tuple[int, ...]:
        return tuple(range(ndim)) if self.axes is None else tuple(a % ndim for a in self.axes)

    def out_shape(self, in_shape: tuple[int, ...]) -> tuple[int, ...]:
        ax = self._axes(len(in_shape))
        return tuple(n for i, n in enumerate(in_shape) if i not in ax)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        ax = self._axes(x.ndim)
        return x.sum(axis=ax) if self.mode == "sum" else x.max(axis=ax)


@dataclass(frozen=True)
class Expand:
    """Insert a new axis of length ``size`` at position ``axis``: a 1D output becomes a ridge."""

    axis: int
    size: int

    def out_shape(self, in_shape: tuple[int, ...]) -> tuple[int, ...]:
        s = list(in_shape)
        s.insert(self.axis if self.axis >= 0 else len(s) + 1 + self.axis, self.size)
        return tuple(s)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        shape = self.out_shape(x.shape)
        return np.broadcast_to(np.expand_dims(x, self.axis), shape)


@dataclass(frozen=True)
class Boost:
    """A node (scalar) as a homogeneous input over a whole field of ``shape``."""

    shape: tuple[int, ...]

    def out_shape(self, in_shape: tuple[int, ...]) -> tuple[int, ...]:
        return self.shape

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return np.broadcast_to(x, self.shape)


class Pattern:
    """A node (scalar) times a fixed pattern, e.g. a Gaussian preshape over central columns."""

    def __init__(self, pattern: np.ndarray) -> None:
        self.pattern = np.asarray(pattern, dtype=np.float64)

    def out_shape(self, in_shape: tuple[int, ...]) -> tuple[int, ...]:
        return self.pattern.shape

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return float(x) * self.pattern


class Smooth:
    """Convolution with one Gaussian (peak value ``amplitude`` unless ``normalized``)."""

    def __init__(self, shape: Sequence[int], sigma: float | tuple[float, ...],
                 amplitude: float = 1.0, border: str = PERIODIC, normalized: bool = False) -> None:
        self.shape = tuple(int(n) for n in shape)
        kern = Kernel((Gauss(amplitude, sigma, normalized=normalized),), border=border)
        self._conv: LateralConvolution = kern.bind(self.shape)

    def out_shape(self, in_shape: tuple[int, ...]) -> tuple[int, ...]:
        if tuple(in_shape) != self.shape:
            raise ValueError(f"Smooth built for shape {self.shape}, got {in_shape}")
        return self.shape

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self._conv.apply(x)


@dataclass(frozen=True)
class Reorder:
    """Permute axes (``np.transpose``)."""

    axes: tuple[int, ...]

    def out_shape(self, in_shape: tuple[int, ...]) -> tuple[int, ...]:
        return tuple(in_shape[a] for a in self.axes)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return np.transpose(x, self.axes)


class Chain:
    """Apply ops left to right."""

    def __init__(self, *ops: Projection) -> None:
        self.ops = ops

    def out_shape(self, in_shape: tuple[int, ...]) -> tuple[int, ...]:
        for op in self.ops:
            in_shape = op.out_shape(in_shape)
        return in_shape

    def __call__(self, x: np.ndarray) -> np.ndarray:
        for op in self.ops:
            x = op(x)
        return x
