"""xoshiro256** per trial: matches an independent implementation, seeding per contract."""

from __future__ import annotations

import numpy as np

from dftseq.learn import rng


def test_compiled_matches_pure_python() -> None:
    s = rng.seed_state(123, 4)
    py = [int(x) for x in s]
    for _ in range(1000):
        assert int(rng.next_u64(s)) == rng.py_next_u64(py)


def test_known_xoshiro_output() -> None:
    # state (1, 2, 3, 4): first outputs of the reference C implementation
    s = np.array([1, 2, 3, 4], dtype=np.uint64)
    assert [int(rng.next_u64(s)) for _ in range(3)] == [11520, 0, 1509978240]


def test_seeding_follows_architecture_contract() -> None:
    want = np.random.SeedSequence(9).spawn(3)[2].generate_state(4, np.uint64)
    np.testing.assert_array_equal(rng.seed_state(9, 2), want)
    stacked = rng.seed_states(9, np.array([2, 0]))
    np.testing.assert_array_equal(stacked[0], want)
    assert stacked.dtype == np.uint64 and stacked.shape == (2, 4)


def test_uniform_and_below_distribution() -> None:
    s = rng.seed_state(0, 0)
    u = np.array([rng.uniform(s) for _ in range(20000)])
    assert u.min() >= 0.0 and u.max() < 1.0 and abs(u.mean() - 0.5) < 0.01
    k = np.bincount([rng.below(s, 5) for _ in range(20000)], minlength=5)
    assert k.shape == (5,) and k.min() > 3700
