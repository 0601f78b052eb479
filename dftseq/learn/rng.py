"""Per-trial random numbers: xoshiro256** (Blackman & Vigna 2018) compiled with numba.

Every trial owns one state, a ``uint64[4]`` array, seeded from
``np.random.SeedSequence(root, spawn_key=(trial,)).generate_state(4, np.uint64)``
(docs/architecture.md, "Seeds"). The generator is tiny and branch-free, so the
compiled learning kernels can draw millions of numbers per second per core, and a
trial's stream depends only on its own seed, never on how trials are batched.

All functions are ``numba.njit`` and can be called from plain Python too (each call
then pays numba's dispatch cost, about a microsecond). ``py_next_u64`` is an
independent pure-Python implementation used as a test oracle.
"""

from __future__ import annotations

import numba
import numpy as np

_MASK64 = (1 << 64) - 1
_U5 = np.uint64(5)
_U7 = np.uint64(7)
_U9 = np.uint64(9)
_U11 = np.uint64(11)
_U17 = np.uint64(17)
_U45 = np.uint64(45)
_U57 = np.uint64(57)
_U19 = np.uint64(19)
_TWO_M53 = 1.0 / 9007199254740992.0  # 2**-53


def seed_state(root_seed: int, trial: int) -> np.ndarray:
    """The xoshiro256** state of global trial ``trial`` under ``root_seed``."""
    seq = np.random.SeedSequence(int(root_seed), spawn_key=(int(trial),))
    return seed_from_sequence(seq)


def seed_from_sequence(seq: np.random.SeedSequence) -> np.ndarray:
    """A fresh ``uint64[4]`` state from a SeedSequence (never all zero)."""
    state = seq.generate_state(4, np.uint64)
    if not state.any():  # the one invalid xoshiro state; probability 2**-256
        state[0] = np.uint64(1)
    return state


def seed_states(root_seed: int, trials: np.ndarray) -> np.ndarray:
    """Stacked states ``(len(trials), 4)`` for the given global trial indices."""
    return np.stack([seed_state(root_seed, int(t)) for t in trials]).astype(np.uint64)


@numba.njit(cache=True, inline="always")
def _rotl(x: np.uint64, k: np.uint64, kk: np.uint64) -> np.uint64:
    """Rotate left by ``k`` bits (``kk`` = 64 - k, passed to keep everything uint64)."""
    return (x << k) | (x >> kk)


@numba.njit(cache=True, inline="always")
def next_u64(s: np.ndarray) -> np.uint64:
    """Advance state ``s`` in place and return the next 64-bit output."""
    s0 = s[0]
    s1 = s[1]
    s2 = s[2]
    s3 = s[3]
    result = _rotl(s1 * _U5, _U7, _U57) * _U9
    t = s1 << _U17
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, _U45, _U19)
    s[0] = s0
    s[1] = s1
    s[2] = s2
    s[3] = s3
    return result


@numba.njit(cache=True, inline="always")
def uniform(s: np.ndarray) -> float:
    """A double uniform in [0, 1) from the top 53 bits of the next output."""
    return float(next_u64(s) >> _U11) * _TWO_M53


@numba.njit(cache=True, inline="always")
def below(s: np.ndarray, n: int) -> int:
    """An integer uniform in ``0 .. n-1``, as ``int(uniform * n)`` (one draw)."""
    return int(uniform(s) * n)


def py_next_u64(s: list[int]) -> int:
    """Pure-Python xoshiro256** on a list of 4 ints (test oracle; mutates ``s``)."""

    def rotl(x: int, k: int) -> int:
        return ((x << k) | (x >> (64 - k))) & _MASK64

    result = (rotl((s[1] * 5) & _MASK64, 7) * 9) & _MASK64
    t = (s[1] << 17) & _MASK64
    s[2] ^= s[0]
    s[3] ^= s[1]
    s[1] ^= s[2]
    s[0] ^= s[3]
    s[2] ^= t
    s[3] = rotl(s[3], 45)
    return result
