"""The node-noise generator (8 xoshiro256** lanes, Box-Muller) and the fast node step."""

import numpy as np
from scipy import stats

from dftseq.dft.fastnodes import (
    diagonal_layout,
    kernel_order,
    node_step,
    node_update,
    node_update_rows,
    outputs_of_kind,
)
from dftseq.dft.noise import LANES, PER_ROUND, normals, py_lane_normals, rounds_for, seed_lanes
from dftseq.learn.rng import py_next_u64


def test_lanes_are_the_trials_own_seed_sequence_words():
    s = seed_lanes(7, 3)
    words = np.random.SeedSequence(7, spawn_key=(3, 3)).generate_state(4 * LANES, np.uint64)
    assert s.shape == (4, LANES) and s.dtype == np.uint64
    np.testing.assert_array_equal(s, words.reshape(LANES, 4).T)
    assert not np.array_equal(seed_lanes(7, 4), s) and not np.array_equal(seed_lanes(8, 3), s)


def test_normals_match_the_pure_python_oracle():
    s = seed_lanes(0, 0)
    z = normals(s.copy(), 6)
    ref = py_lane_normals(s, 6)  # python xoshiro, libm log / cos / sin
    np.testing.assert_allclose(z, ref, rtol=0, atol=4e-15)
    after = s.copy()
    normals(after, 6)
    lane0 = [int(w) for w in s[:, 0]]
    for _ in range(12):
        py_next_u64(lane0)
    assert [int(w) for w in after[:, 0]] == lane0  # two outputs per lane and round


def test_moments_and_ks_on_a_fixed_seed():
    z = normals(seed_lanes(1, 0), 1 << 14)  # 262,144 normals
    n = z.size
    assert abs(z.mean()) < 4 / np.sqrt(n)
    assert abs(z.var() - 1.0) < 4 * np.sqrt(2 / n)
    assert abs(stats.skew(z)) < 4 * np.sqrt(6 / n)
    assert abs(stats.kurtosis(z)) < 4 * np.sqrt(24 / n)
    assert stats.kstest(z, "norm").pvalue > 0.01
    assert np.max(np.abs(z)) <= np.sqrt(-2 * np.log(2.0**-52))  # the uniforms' grid


def test_lanes_and_halves_are_uncorrelated():
    m = (1 << 12) * LANES
    z = normals(seed_lanes(2, 5), 1 << 12)
    cos_half, sin_half = z[:m].reshape(-1, LANES), z[m:].reshape(-1, LANES)
    c = np.corrcoef(np.hstack([cos_half, sin_half]).T)
    off = c[~np.eye(2 * LANES, dtype=bool)]
    assert np.max(np.abs(off)) < 4 / np.sqrt(cos_half.shape[0])
    assert stats.kstest(cos_half[:, 3], sin_half[:, 6]).pvalue > 0.01


def test_a_trials_noise_does_not_depend_on_its_block():
    from dftseq import build
    from dftseq.behavior.neural_agent import NeuralRunner
    from dftseq.spec import load_task

    spec = load_task("tasks/pick_place_neural.yaml").spec
    world, params = build.world_model(spec), build.learner_params(spec)
    a = NeuralRunner(world, params, 9, [4], spec.neural)
    b = NeuralRunner(world, params, 9, [1, 4, 6], spec.neural)
    np.testing.assert_array_equal(a.noise_lanes[0], b.noise_lanes[1])
    np.testing.assert_array_equal(a.noise_lanes[0], seed_lanes(9, 4))
    assert rounds_for(29) == 2 and rounds_for(32) == 2 and rounds_for(33) == 3
    assert PER_ROUND == 16


def test_fast_node_step_is_the_dense_step_in_kernel_order():
    """Same dynamics as the dense compiled step (libm sigmoid) up to the sigmoid's rounding,
    with the noise of node i in z[i]."""
    rng = np.random.default_rng(6)
    n = 11
    W = np.where(rng.random((n, n)) < 0.35, rng.normal(0.0, 2.0, (n, n)), 0.0)
    names = [f"e{i % 3}.{('int', 'cos', 'cod', 'task')[i % 4]}" for i in range(n)]
    noise = np.where(np.arange(n) % 4 == 3, 0.0, 0.05)
    order = kernel_order(names, noise)
    P = np.ix_(order, order)
    h, rate, beta, theta = (np.full(n, -5.0), np.full(n, 0.1), np.full(n, 4.0),
                            np.zeros(n))
    stim = rng.normal(0.0, 3.0, n)
    layout = diagonal_layout(W[P])
    k = int((noise > 0).sum())
    u_ref = rng.normal(0.0, 3.0, n)
    u_fast = u_ref[order].copy()
    out_ref, out_fast, acc = np.zeros(n), np.zeros(n), np.zeros(n)
    for _ in range(200):
        z = rng.normal(size=PER_ROUND)
        xi = np.zeros(n)
        xi[order[:k]] = z[:k]
        node_step(u_ref, out_ref, W, h, rate, beta, theta, np.zeros(n, np.int64), stim,
                  noise, xi)
        outputs_of_kind(u_fast, beta, theta, 0, out_fast)
        node_update_rows(u_fast, out_fast, layout, h, rate, stim[order], noise[order], z, k,
                         acc)
    np.testing.assert_allclose(u_fast, u_ref[order], rtol=0, atol=1e-11)
    # and exactly the dense update given the same outputs
    u1, u2 = u_ref.copy(), u_ref[order].copy()
    out = rng.random(n)
    node_update(u1, out, W, h, rate, stim, noise, xi)
    node_update_rows(u2, out[order], layout, h, rate, stim[order], noise[order], z, k, acc)
    assert u2.tolist() == u1[order].tolist()


def test_fast_coupling_sums_visit_each_rows_columns_in_ascending_order():
    """The rows' sums themselves (not only u after rounding), bit for bit, as the dense loop
    adds them: h + stim - u, then W[i, j] out[j] for j ascending."""
    rng = np.random.default_rng(8)
    for _ in range(20):
        n = int(rng.integers(8, 40))
        W = np.where(rng.random((n, n)) < 0.3, rng.normal(0.0, 3.0, (n, n)), 0.0)
        h, stim, u = rng.normal(size=n), rng.normal(size=n), rng.normal(size=n)
        out, acc = rng.random(n), np.zeros(n)
        node_update_rows(u.copy(), out, diagonal_layout(W), h, np.full(n, 0.1), stim,
                         np.zeros(n), np.zeros(PER_ROUND * 4), 0, acc)
        for i in range(n):
            expect = h[i] + stim[i] - u[i]
            for j in range(n):
                if W[i, j] != 0.0:
                    expect += W[i, j] * out[j]
            assert acc[i] == expect, (n, i)
