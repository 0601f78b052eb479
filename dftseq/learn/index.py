"""Array indices for the compiled kernels without numba's negative-index wraparound.

numba treats a signed index ``i < 0`` as ``i + n`` (as Python does), which costs three
instructions per access; an unsigned index skips that. Every index the kernels compute
is non-negative by construction, so ``a[ix(i)]`` reads the same element as ``a[i]``.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def ix(i: int) -> np.uint64:
    """``i`` (>= 0) as an unsigned index: the same element, no wraparound check."""
    return np.uint64(i)
