"""The node noise xi of eq. (2) as SIMD lanes: 8 xoshiro256** streams per trial, Box-Muller.

Each trial's node-noise generator is ``LANES`` = 8 independent xoshiro256** states
(:mod:`dftseq.learn.rng`), stored word-major as ``uint64[4, 8]`` (word k of lane l at
``[k, l]``) so that one vector register holds one state word of all lanes. They are seeded
from that trial's own ``SeedSequence(root, spawn_key=(trial, 3)).generate_state(32)``:
lane l takes words ``4l .. 4l+3`` (an all-zero lane, probability 2**-256, becomes ``1, 0, 0,
0``). The stream depends only on the root seed and the global trial index, never on
batching.

:func:`fill_normals` fills a buffer ``z`` of ``2m = 2 * 8 * R`` standard normals: in round
``k < R`` every lane ``l`` draws two outputs a, b (in that order), makes the 52-bit uniforms
``v = bits(a >> 12 | 0x3FF0...) - 1`` in [0, 1) (likewise ``w`` from b), and by the
Box-Muller transform with ``u1 = 1 - v`` in (0, 1], j = 8k + l:
``z[j] = sqrt(-2 log u1) cos(2 pi w)``, ``z[m + j] = sqrt(-2 log u1) sin(2 pi w)``
(branch-free :mod:`dftseq.dft.fastmath` functions; exactly Gaussian up to the 2**-52 grid of
the uniforms: |z| <= sqrt(104 ln 2) = 8.49).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from dftseq.dft.fastmath import log, sincos_2pi, sqrt, u2f

LANES = 8
PER_ROUND = 2 * LANES  # normals per round
SPAWN = 3  # spawn_key (trial, 3): the trial's node-noise lanes

_U2 = np.uint64(2)
_U5 = np.uint64(5)
_U7 = np.uint64(7)
_U9 = np.uint64(9)
_U12 = np.uint64(12)
_U17 = np.uint64(17)
_U45 = np.uint64(45)
_U57 = np.uint64(57)
_U19 = np.uint64(19)
_ONE_BITS = np.uint64(0x3FF0000000000000)


def seed_lanes(root_seed: int, trial: int) -> np.ndarray:
    """The ``uint64[4, LANES]`` noise lanes of global trial ``trial`` (module docstring)."""
    seq = np.random.SeedSequence(int(root_seed), spawn_key=(int(trial), SPAWN))
    words = seq.generate_state(4 * LANES, np.uint64).reshape(LANES, 4)
    for lane in words:
        if not lane.any():
            lane[0] = np.uint64(1)
    return np.ascontiguousarray(words.T)


def rounds_for(n_noisy: int) -> int:
    """Rounds of :func:`fill_normals` that give at least ``n_noisy`` normals."""
    return -(-int(n_noisy) // PER_ROUND)


@njit(cache=True, inline="always")
def _step(s0: np.uint64, s1: np.uint64, s2: np.uint64, s3: np.uint64) -> tuple:
    """One xoshiro256** step on a state held in registers: (output, s0, s1, s2, s3)."""
    x = s1 * _U5
    result = ((x << _U7) | (x >> _U57)) * _U9
    t = s1 << _U17
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = (s3 << _U45) | (s3 >> _U19)
    return result, s0, s1, s2, s3


@njit(cache=True, inline="always")
def _unit(x: np.uint64) -> float:
    """A uniform in [0, 1) from the top 52 bits of ``x`` (exponent-field construction)."""
    return u2f((x >> _U12) | _ONE_BITS) - 1.0


@njit(cache=True, inline="always")
def fill_uniforms(s: np.ndarray, z: np.ndarray) -> None:
    """Round k, lane l: the lane's next two outputs as uniforms v, w into ``z[8k + l]`` and
    ``z[m + 8k + l]`` (``m`` = half the length of ``z``).

    The lane count is read from ``s``'s shape (a loop of unknown trip count is vectorised by
    LLVM; one of constant trip count 8 is unrolled and left scalar), and the indices are
    unsigned (no negative-index checks).
    """
    lanes = np.uint64(s.shape[1])
    m = np.uint64(z.shape[0]) // _U2
    for k in range(m // lanes):
        base = lanes * k
        for lane in range(lanes):
            a, s0, s1, s2, s3 = _step(s[0, lane], s[1, lane], s[2, lane], s[3, lane])
            b, s0, s1, s2, s3 = _step(s0, s1, s2, s3)
            s[0, lane], s[1, lane], s[2, lane], s[3, lane] = s0, s1, s2, s3
            z[base + lane] = _unit(a)
            z[m + base + lane] = _unit(b)


@njit(cache=True, inline="always")
def box_muller(z: np.ndarray) -> None:
    """In place: (z[j], z[m + j]) = sqrt(-2 log(1 - v)) (cos 2 pi w, sin 2 pi w) for the
    uniforms (v, w) = (z[j], z[m + j]), ``m`` = half the length of ``z``."""
    m = np.uint64(z.shape[0]) // _U2
    for j in range(m):
        v, w = z[j], z[m + j]
        r = sqrt(-2.0 * log(1.0 - v))
        c, sn = sincos_2pi(w)
        z[j] = r * c
        z[m + j] = r * sn


@njit(cache=True, inline="always")
def fill_normals(s: np.ndarray, z: np.ndarray) -> None:
    """Fill ``z`` (a multiple of 16 long) with standard normals from lanes ``s``."""
    fill_uniforms(s, z)
    box_muller(z)


@njit(cache=True, error_model="numpy")
def normals(s: np.ndarray, rounds: int) -> np.ndarray:
    """``rounds`` rounds of :func:`fill_normals` as a new array (tests, benchmarks)."""
    z = np.empty(rounds * PER_ROUND)
    fill_normals(s, z)
    return z


def py_lane_normals(s: np.ndarray, rounds: int) -> np.ndarray:
    """Pure Python/numpy oracle of :func:`normals` (libm log/cos/sin; copies ``s``)."""
    from dftseq.learn.rng import py_next_u64

    lanes = [[int(s[k, lane]) for k in range(4)] for lane in range(LANES)]
    m = rounds * LANES
    z = np.empty(2 * m)
    for k in range(rounds):
        for lane in range(LANES):
            a, b = py_next_u64(lanes[lane]), py_next_u64(lanes[lane])
            v, w = (a >> 12) * 2.0**-52, (b >> 12) * 2.0**-52
            r = np.sqrt(-2.0 * np.log(1.0 - v))
            z[k * LANES + lane] = r * np.cos(2.0 * np.pi * w)
            z[m + k * LANES + lane] = r * np.sin(2.0 * np.pi * w)
    return z
