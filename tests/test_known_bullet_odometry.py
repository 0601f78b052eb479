"""Known answers for the robot's odometry (``dftseq.bullet.odometry``): the slip model
integrated here by hand from the same draws (a twin stream), and the frame maps against
their definition p_est = R(dyaw) (p - t_true) + t_est."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dftseq.bullet.odometry import Odometry, _wrap
from dftseq.spec.bullet_section import OdometryNoise

NOISE = OdometryNoise(translation=0.05, rotation=0.08)
PATH = [np.array(p) for p in ([0.1, 0.0, 0.1], [0.25, 0.05, 0.5], [0.3, 0.2, 1.4],
                              [0.2, 0.4, 3.0], [0.0, 0.5, -2.9], [-0.2, 0.4, -2.0])]


def test_wrap_by_hand():
    assert _wrap(0.5) == 0.5 and _wrap(math.pi + 0.25) == pytest.approx(-math.pi + 0.25)
    assert _wrap(-math.pi - 0.25) == pytest.approx(math.pi - 0.25)
    assert _wrap(3 * math.pi) == pytest.approx(-math.pi)
    assert _wrap(2 * math.pi + 0.1) == pytest.approx(0.1)


def test_a_new_odometry_is_at_the_origin_exact_and_draws_nothing():
    rng, twin = np.random.default_rng(1), np.random.default_rng(1)
    odo = Odometry(rng)
    assert odo.exact and odo.noise == OdometryNoise()
    for v in (odo.estimate, odo.truth):
        assert v.shape == (3,) and not v.any()
    odo.home(np.array([1.0, 2.0, 0.5]))
    assert rng.random() == twin.random()  # exact: no bias drawn


def test_exact_odometry_is_the_truth():
    odo = Odometry(np.random.default_rng(0))
    odo.home(np.zeros(3))
    for p in PATH:
        assert odo.update(p) is p and odo.estimate is p and odo.truth is p
    q = np.array([0.3, -0.1, 0.2])
    assert odo.to_estimate(q) is q and odo.rotate(q) is q
    view = np.eye(4)
    assert odo.view_matrix(view) is view


def test_slip_integration_by_hand_with_a_twin_stream():
    rng, twin = np.random.default_rng(7), np.random.default_rng(7)
    odo = Odometry(rng, NOISE)
    start = np.array([0.0, 0.0, 0.0])
    odo.home(start)
    assert odo.truth.dtype == np.float64 and odo.truth is not start
    scale = np.array([0.05, 0.05, 0.08])
    bias = twin.normal(0.0, scale)  # drawn once per homing
    est, prev = start.copy(), start.copy()
    for p in PATH:
        c, s = math.cos(prev[2]), math.sin(prev[2])
        dx, dy = p[0] - prev[0], p[1] - prev[1]
        body = np.array([c * dx + s * dy, -s * dx + c * dy, _wrap(p[2] - prev[2])])
        slipped = body * (1.0 + bias + twin.normal(0.0, scale))
        ce, se = math.cos(est[2]), math.sin(est[2])
        est = np.array([est[0] + ce * slipped[0] - se * slipped[1],
                        est[1] + se * slipped[0] + ce * slipped[1], est[2] + slipped[2]])
        got = odo.update(p)
        np.testing.assert_allclose(got, est, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(odo.truth, p)
        assert odo.truth is not p
        prev = p
    assert not np.allclose(est, PATH[-1], atol=1e-3)  # the estimate did drift


def test_noise_setter_draws_a_new_bias_and_the_mean_slip_is_zero():
    rng, twin = np.random.default_rng(3), np.random.default_rng(3)
    odo = Odometry(rng)
    odo.noise = NOISE
    assert odo.noise is NOISE and not odo.exact
    assert twin.normal(0.0, [0.05, 0.05, 0.08]).tolist() == odo._bias.tolist()
    # many homings: a straight metre driven in 50 ticks; the error averages to zero
    errs = []
    for _ in range(300):
        odo.home(np.zeros(3))
        for k in range(1, 51):
            odo.update(np.array([k / 50, 0.0, 0.0]))
        errs.append(odo.estimate[0] - 1.0)
    errs = np.array(errs)
    # per homing: bias b (sd 0.05) plus the mean of 50 draws (sd 0.05 / sqrt(50))
    sd = math.sqrt(0.05**2 + 0.05**2 / 50)
    assert abs(errs.mean()) < 4 * sd / math.sqrt(300)
    assert errs.std() == pytest.approx(sd, rel=0.2)


def test_frame_maps_by_their_definition():
    rng = np.random.default_rng(11)
    odo = Odometry(rng, NOISE)
    odo.home(np.array([0.5, -0.3, 0.2]))
    for p in PATH:
        odo.update(p + np.array([0.5, -0.3, 0.2]))
    truth, est = odo.truth, odo.estimate
    dyaw = est[2] - truth[2]
    R = np.array([[math.cos(dyaw), -math.sin(dyaw), 0], [math.sin(dyaw), math.cos(dyaw), 0],
                  [0, 0, 1]])
    t_true = np.array([truth[0], truth[1], 0.0])
    t_est = np.array([est[0], est[1], 0.0])
    q = np.array([1.2, 0.7, 0.33])
    np.testing.assert_allclose(odo.to_estimate(q), R @ (q - t_true) + t_est, atol=1e-12)
    u = np.array([0.0, 1.0, 0.5])
    np.testing.assert_allclose(odo.rotate(u), R @ u, atol=1e-12)
    # the robot's true pose maps onto its estimate
    np.testing.assert_allclose(odo.to_estimate(np.array([*truth[:2], 0.0]))[:2], est[:2],
                               atol=1e-12)
    # the believed view matrix takes estimate-frame points where the true one takes true ones
    view = np.eye(4)
    view[:3, 3] = [0.1, 0.2, -0.3]
    got = odo.view_matrix(view)
    np.testing.assert_allclose(got @ np.append(odo.to_estimate(q), 1.0),
                               view @ np.append(q, 1.0), atol=1e-12)
