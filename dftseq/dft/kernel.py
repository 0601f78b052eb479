"""Lateral interaction kernels w(x - x') of eq. (1): sums of Gaussians plus global inhibition.

A :class:`Kernel` is a description (amplitudes, widths, global term, border); :meth:`Kernel.bind`
turns it into a :class:`LateralConvolution` for one field shape, which caches the kernel's FFT
spectrum so a step costs one forward and one inverse real FFT (``scipy.fft``'s pocketfft, one
thread: called directly, without ``scipy.fft``'s per-call dispatch, when that binding is there -
the same transforms, bit for bit).
Gaussians are normalised to unit sum before scaling by the amplitude (COSIVINA convention), so
amplitudes are comparable across widths; note that a normalised 2D Gaussian is much weaker at its
centre than a 1D one (reference/dft.md section 3.1).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.fft as sfft

try:  # the compiled transforms scipy.fft.rfftn/irfftn end in (scipy >= 1.4)
    from scipy.fft._pocketfft import pypocketfft as _pocketfft
except ImportError:  # a scipy without it: the public functions (the same numbers)
    _pocketfft = None

PERIODIC = "periodic"
ZERO = "zero"
BORDERS = (PERIODIC, ZERO)


@dataclass(frozen=True)
class Gauss:
    """One Gaussian component: amplitude (negative = inhibition) and width per axis."""

    amplitude: float
    sigma: float | tuple[float, ...]
    normalized: bool = True

    def sigmas(self, ndim: int) -> tuple[float, ...]:
        """The width along each of ``ndim`` axes (a scalar sigma is isotropic)."""
        s = self.sigma if isinstance(self.sigma, tuple) else (float(self.sigma),) * ndim
        if len(s) != ndim:
            raise ValueError(f"Gauss sigma {self.sigma} does not match a {ndim}-D field")
        return tuple(float(v) for v in s)


def gauss_1d(sigma: float, cutoff: float, normalized: bool) -> np.ndarray:
    """Sampled Gaussian on [-ceil(cutoff*sigma), +ceil(cutoff*sigma)] (sigma 0 = delta)."""
    if sigma <= 0.0:
        return np.ones(1)
    r = int(np.ceil(cutoff * sigma))
    x = np.arange(-r, r + 1, dtype=np.float64)
    g = np.exp(-0.5 * (x / sigma) ** 2)
    return g / g.sum() if normalized else g


def gauss_pattern(shape: Sequence[int], center: Sequence[float], sigma: float | Sequence[float],
                  amplitude: float = 1.0, periodic: bool = False) -> np.ndarray:
    """An (unnormalised) Gaussian bump of the given amplitude over a field of ``shape``."""
    sig = np.broadcast_to(np.asarray(sigma, dtype=np.float64), (len(shape),))
    out = np.ones(tuple(shape))
    for axis, (n, c, s) in enumerate(zip(shape, center, sig, strict=True)):
        x = np.arange(n, dtype=np.float64) - c
        if periodic:
            x = (x + n / 2.0) % n - n / 2.0
        g = np.exp(-0.5 * (x / s) ** 2) if s > 0 else (np.abs(x) < 0.5).astype(np.float64)
        shp = [1] * len(shape)
        shp[axis] = n
        out = out * g.reshape(shp)
    return amplitude * out


@dataclass(frozen=True)
class Kernel:
    """w = sum of Gaussians (local excitation, mid-range inhibition) + global inhibition."""

    components: tuple[Gauss, ...] = ()
    global_inhibition: float = 0.0  # added as g * sum(sigma(u)) at every position (g < 0)
    border: str = PERIODIC
    cutoff: float = 5.0  # kernels are cut at cutoff * sigma

    def __post_init__(self) -> None:
        if self.border not in BORDERS:
            raise ValueError(f"unknown border {self.border!r}; use one of {BORDERS}")
        object.__setattr__(self, "components", tuple(self.components))

    def dense(self, ndim: int) -> np.ndarray:
        """The local part of the kernel as a centred array (odd size per axis)."""
        parts = []
        for comp in self.components:
            k = np.ones(())
            for s in comp.sigmas(ndim):
                k = np.multiply.outer(k, gauss_1d(s, self.cutoff, comp.normalized))
            parts.append(comp.amplitude * k)
        if not parts:
            return np.zeros((1,) * ndim)
        size = [max(p.shape[a] for p in parts) for a in range(ndim)]
        out = np.zeros(size)
        for p in parts:
            sl = tuple(slice((S - n) // 2, (S - n) // 2 + n) for S, n in zip(size, p.shape,
                                                                             strict=True))
            out[sl] += p
        return out

    def bind(self, shape: Sequence[int]) -> LateralConvolution:
        """This kernel prepared (FFT spectrum cached) for fields of ``shape``."""
        return LateralConvolution(self, tuple(int(n) for n in shape))


@dataclass
class LateralConvolution:
    """A kernel bound to one field shape: ``apply(f)`` returns (w * f)(x) + g * sum(f)."""

    kernel: Kernel
    shape: tuple[int, ...]
    _spectrum: np.ndarray = field(init=False, repr=False)
    _fft_shape: tuple[int, ...] = field(init=False, repr=False)
    _has_local: bool = field(init=False, repr=False)
    _axes: list[int] = field(init=False, repr=False)
    _padded: np.ndarray | None = field(init=False, repr=False)
    _crop: tuple[slice, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        k = self.kernel.dense(len(self.shape))
        self._has_local = bool(np.any(k != 0.0))
        half = [s // 2 for s in k.shape]
        if self.kernel.border == PERIODIC:  # circular convolution on the field's own grid
            self._fft_shape = self.shape
        else:  # zero border: linear convolution on a padded grid, cropped back
            self._fft_shape = tuple(sfft.next_fast_len(n + 2 * h, real=True)
                                    for n, h in zip(self.shape, half, strict=True))
        # the kernel's centre at index 0, its negative offsets wrapped to the end
        wrapped = np.zeros(self._fft_shape)
        idx = np.indices(k.shape).reshape(len(self.shape), -1)
        pos = tuple((idx[a] - half[a]) % self._fft_shape[a] for a in range(len(self.shape)))
        np.add.at(wrapped, pos, k.ravel())
        self._spectrum = sfft.rfftn(wrapped, workers=1)
        self._axes = list(range(len(self.shape)))
        self._crop = tuple(slice(0, n) for n in self.shape)
        # the zero-padded input buffer (zero outside the field's corner, which each call
        # overwrites whole), as scipy.fft pads it
        self._padded = np.zeros(self._fft_shape) if self._fft_shape != self.shape else None

    def apply(self, f: np.ndarray) -> np.ndarray:
        """(w * f)(x) + g sum(f) for an output array ``f`` of the bound shape."""
        g = self.kernel.global_inhibition
        out = self._convolve(f) if self._has_local else np.zeros(self.shape)
        if g != 0.0:
            out += g * f.sum()
        return out

    def _convolve(self, f: np.ndarray) -> np.ndarray:
        """w * f by pocketfft's r2c/c2r as ``scipy.fft.rfftn``/``irfftn`` call them (no
        normalisation forward, 1/n backward, one thread); through those public functions
        where scipy has no such binding (:meth:`_convolve_public`, the same numbers)."""
        if _pocketfft is None:
            return self._convolve_public(f)
        x = np.asarray(f, dtype=np.float64)
        if self._padded is not None:
            self._padded[self._crop] = x
            x = self._padded
        spec = _pocketfft.r2c(x, self._axes, True, 0, None, 1)
        spec *= self._spectrum
        out = _pocketfft.c2r(spec, self._axes, self._fft_shape[-1], False, 2, None, 1)
        return out[self._crop] if self._padded is not None else out

    def _convolve_public(self, f: np.ndarray) -> np.ndarray:
        padded = self._padded is not None
        spec = sfft.rfftn(f, s=self._fft_shape if padded else None, workers=1)
        spec *= self._spectrum
        out = sfft.irfftn(spec, s=self._fft_shape, workers=1, overwrite_x=True)
        return out[self._crop] if padded else out
