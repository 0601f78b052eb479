"""Policy correctness (unique maximum), margins, convergence and first-solve transitions."""

from __future__ import annotations

import numpy as np

from dftseq.learn.metrics import (
    convergence_transition,
    first_correct_transition,
    policy_metrics,
    robustness,
)


def test_unique_maximum_required() -> None:
    # 2 behaviours + F; decision states F (correct 0) and 0 (correct 1)
    dec, cor = np.array([2, 0]), np.array([0, 1])
    v = np.zeros((3, 3, 2))
    v[1, 2, 0], v[1, 0, 1] = 1.0, 2.0  # both correct
    v[2, 2, 0] = 1.0  # F correct, state 0 tied
    correctness, margins = policy_metrics(v, 2, dec, cor)
    np.testing.assert_array_equal(correctness, [0.0, 1.0, 0.5])  # all-zero ties score 0
    np.testing.assert_array_equal(margins, [[0.0, 0.0], [1.0, 2.0], [1.0, 0.0]])
    np.testing.assert_array_equal(robustness(margins), [0.0, 1.0, 0.0])


def test_tlearn_rows_ignore_failure_column() -> None:
    dec, cor = np.array([2]), np.array([1])
    v = np.zeros((1, 3, 3))
    v[0, 2, :] = [0.5, 1.0, 9.0]  # column 2 is T(F, F): not a choice
    correctness, margins = policy_metrics(v, 2, dec, cor)
    assert correctness[0] == 1.0 and margins[0, 0] == 0.5


def test_convergence_transition() -> None:
    t = np.array([100, 200, 300, 400, 500])
    curves = np.array([
        [0.0, 1.0, 0.5, 1.0, 1.0],  # converges at 400
        [1.0, 1.0, 1.0, 1.0, 1.0],  # from the first checkpoint
        [1.0, 1.0, 1.0, 1.0, 0.75],  # lost at the end: never
        [0.0, 0.0, 0.0, 0.0, 1.0],  # only at the last checkpoint
    ])
    np.testing.assert_array_equal(convergence_transition(curves, t), [400, 100, -1, 500])
    assert convergence_transition(curves[0], t) == 400
    np.testing.assert_array_equal(first_correct_transition(curves, t), [200, 100, 100, 500])
    assert first_correct_transition(np.zeros(5), t) == -1


def test_no_checkpoints_means_never() -> None:
    none = np.zeros((3, 0))
    t = np.zeros(0, dtype=np.int64)
    np.testing.assert_array_equal(convergence_transition(none, t), [-1, -1, -1])
    np.testing.assert_array_equal(first_correct_transition(none, t), [-1, -1, -1])
    assert convergence_transition(np.zeros(0), t) == -1
