"""Known answers for the youBot's motor dynamics (``dftseq.bullet.dynamics``), each against
a value worked out by hand or a formula written here, on hand-made inputs: no physics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dftseq.bullet import dynamics as dyn


def test_wrap_maps_into_minus_pi_to_pi():
    got = dyn.wrap(np.array([0.0, 3.0, 3.5, -3.5, 2 * math.pi + 0.25, -math.pi, math.pi]))
    want = [0.0, 3.0, 3.5 - 2 * math.pi, 2 * math.pi - 3.5, 0.25, -math.pi, -math.pi]
    np.testing.assert_allclose(got, want, atol=1e-12)
    assert float(dyn.wrap(-7.0)) == pytest.approx(-7.0 + 2 * math.pi)


def test_heading_attractor_is_gain_times_sine():
    assert dyn.heading_attractor(0.5, 2.0) == pytest.approx(2.0 * math.sin(0.5))
    assert dyn.heading_attractor(-1.2, 0.7) == pytest.approx(0.7 * math.sin(-1.2))


def test_ir_forcelets_sum_by_hand():
    ranges = np.array([0.2, 0.45, 0.6])  # the third is beyond max_range 0.5: not seen
    angles = np.array([0.4, -1.0, 0.1])
    strength, decay, sigma = 2.0, 0.2, 0.6

    def one(r: float, psi: float, w: float = 1.0) -> float:
        lam = strength * math.exp(-r / decay) * w
        return lam * (-psi) * math.exp(-psi * psi / (2 * sigma * sigma))

    want = one(0.2, 0.4) + one(0.45, -1.0)
    got = dyn.ir_forcelets(ranges, angles, 0.5, strength, decay, sigma)
    assert got == pytest.approx(want, rel=1e-12)
    w = np.array([0.5, 0.25, 9.0])
    got_w = dyn.ir_forcelets(ranges, angles, 0.5, strength, decay, sigma, weights=w)
    assert got_w == pytest.approx(one(0.2, 0.4, 0.5) + one(0.45, -1.0, 0.25), rel=1e-12)
    # a ray exactly at max_range is not seen
    assert dyn.ir_forcelets(np.array([0.5]), np.array([0.3]), 0.5, 2.0, 0.2, 0.6) == 0.0


def test_goal_fade_by_hand():
    # one ray from the origin straight at a goal 1 m ahead (radius 0.1), another 90 deg off
    ranges = np.array([0.95, 0.95, 0.5])
    angles = np.array([0.0, math.pi / 2, 0.0])
    origins = np.zeros((3, 2))
    goal = np.array([1.0, 0.0])
    radius, margin, width = 0.1, 0.03, 0.01
    got = dyn.goal_fade(ranges, angles, origins, goal, radius, margin, width)

    def weight(r: float, angle: float) -> float:
        extent = math.atan2(radius, 1.0) + 0.15
        towards = math.exp(-0.5 * (abs(angle) / extent) ** 2)
        beyond = 1.0 / (1.0 + math.exp(-(r - (1.0 - radius - margin)) / width))
        return 1.0 - towards * beyond

    np.testing.assert_allclose(got, [weight(0.95, 0.0), weight(0.95, math.pi / 2),
                                     weight(0.5, 0.0)], rtol=1e-12, atol=1e-15)
    # the ray at the goal that hits beyond its near side fades almost to nothing; the one
    # that hits an obstacle well before the goal keeps its repulsion
    assert got[0] < 0.01 and got[2] > 0.99 and got[1] > 0.99


def test_goal_fade_offset_origin_and_clipped_exponent():
    # ray origin 0.5 m to the left: the goal is seen at -45 deg from there
    origins = np.array([[0.0, 0.5]])
    goal = np.array([0.5, 0.0])
    angle = np.array([-math.pi / 4])
    dist = math.hypot(0.5, 0.5)
    far = dyn.goal_fade(np.array([5.0]), angle, origins, goal, 0.05)
    assert far[0] == pytest.approx(0.0, abs=1e-15)  # exponent clipped at -50: beyond = 1
    near = dyn.goal_fade(np.array([0.0]), angle, origins, goal, 0.05)
    beyond = 1.0 / (1.0 + math.exp(50.0))  # clipped at +50
    assert near[0] == pytest.approx(1.0 - beyond, abs=1e-30)
    mid = dyn.goal_fade(np.array([dist - 0.05 - 0.03]), angle, origins, goal, 0.05)
    assert mid[0] == pytest.approx(0.5, rel=1e-12)  # exactly at the near side: beyond = 1/2
    # the angular offset wraps: a ray at -45 deg + 2 pi is the same ray
    again = dyn.goal_fade(np.array([dist - 0.08]), angle + 2 * math.pi, origins, goal, 0.05)
    assert again[0] == pytest.approx(0.5, rel=1e-12)


def test_goal_fade_extent_grows_as_the_goal_comes_near():
    # a ray 0.3 rad off the goal direction: more faded for a nearer goal (wider extent)
    ranges, angles, origins = np.array([5.0]), np.array([0.3]), np.zeros((1, 2))
    near = dyn.goal_fade(ranges, angles, origins, np.array([0.3, 0.0]), 0.1)
    far = dyn.goal_fade(ranges, angles, origins, np.array([3.0, 0.0]), 0.1)
    ext_near = math.atan2(0.1, 0.3) + 0.15
    assert near[0] == pytest.approx(1 - math.exp(-0.5 * (0.3 / ext_near) ** 2), rel=1e-9)
    assert near[0] < far[0]
    # a goal at the origin itself: the distance is floored at 1e-6 (no division by zero)
    at = dyn.goal_fade(ranges, angles, origins, np.array([0.0, 0.0]), 0.1)
    ext = math.atan2(0.1, 1e-6) + 0.15
    assert at[0] == pytest.approx(1 - math.exp(-0.5 * (0.3 / ext) ** 2), rel=1e-9)


def test_approach_command_by_hand():
    pose = np.array([1.0, 2.0, 0.3])
    point = np.array([0.4, 0.1])
    goal = np.array([3.0, 2.5])
    v_max, gain, sd = 0.5, 1.5, 0.4
    vx, vy, om = dyn.approach_command(pose, point, goal, v_max, gain, sd)
    alpha = math.atan2(0.1, 0.4)
    delta = math.atan2(0.5, 2.0) - 0.3 - alpha
    err = math.hypot(2.0, 0.5) - math.hypot(0.4, 0.1)
    v = v_max * math.tanh(err / sd) * max(math.cos(delta), 0.0) ** 2
    assert om == pytest.approx(gain * math.sin(delta), rel=1e-12)
    assert vx == pytest.approx(v * math.cos(alpha), rel=1e-12)
    assert vy == pytest.approx(v * math.sin(alpha), rel=1e-12)


def test_approach_command_dead_zone_and_too_close_and_facing_away():
    pose = np.zeros(3)
    point = np.array([0.5, 0.0])
    # goal 0.52 m ahead: error 0.02 inside a 0.03 dead zone -> speed 0, turn rate 0
    vx, vy, om = dyn.approach_command(pose, point, np.array([0.52, 0.0]), 1.0, 1.0, 0.2,
                                      dead_zone=0.03)
    assert (vx, vy, om) == (0.0, 0.0, 0.0)
    # outside the dead zone the error is shrunk by it
    vx, _, _ = dyn.approach_command(pose, point, np.array([0.6, 0.0]), 1.0, 1.0, 0.2,
                                    dead_zone=0.03)
    assert vx == pytest.approx(math.tanh((0.1 - 0.03) / 0.2), rel=1e-12)
    # too close: the base backs off, and shrinking works on the magnitude
    vx, _, _ = dyn.approach_command(pose, point, np.array([0.3, 0.0]), 1.0, 1.0, 0.2,
                                    dead_zone=0.05)
    assert vx == pytest.approx(-math.tanh(0.15 / 0.2), rel=1e-12)
    # goal behind: cos(delta) < 0 gives no speed, only a turn
    vx, vy, om = dyn.approach_command(pose, point, np.array([-2.0, -0.1]), 1.0, 1.0, 0.2)
    assert vx == 0.0 and vy == 0.0 and om < 0


def test_body_and_world_frames_by_hand_and_inverse():
    pose = np.array([1.0, -2.0, math.pi / 2])
    np.testing.assert_allclose(dyn.body_point_world(pose, np.array([0.5, 0.2])),
                               [1.0 - 0.2, -2.0 + 0.5], atol=1e-12)
    np.testing.assert_allclose(dyn.world_to_body(pose, np.array([0.8, -1.5, 9.0])),
                               [0.5, 0.2], atol=1e-12)
    rng = np.random.default_rng(5)
    for _ in range(5):
        pose = rng.uniform(-3, 3, 3)
        p = rng.uniform(-2, 2, 2)
        np.testing.assert_allclose(dyn.world_to_body(pose, dyn.body_point_world(pose, p)), p,
                                   atol=1e-12)


def test_planar_fk_by_hand():
    q = np.array([0.3, -0.5, 0.9])
    theta = [-0.3, 0.2, -0.7]
    r = sum(L * math.sin(t) for L, t in zip(dyn.L_ARM, theta, strict=True))
    z = sum(L * math.cos(t) for L, t in zip(dyn.L_ARM, theta, strict=True))
    assert dyn.planar_fk(q) == pytest.approx((r, z, -0.7), rel=1e-12)
    # (the Jacobian against finite differences: test_bullet_units.py)


def test_dls_rates_is_the_damped_pseudo_inverse():
    q = np.array([0.4, 0.6, 0.8])
    err = np.array([0.05, -0.02, 0.3])
    gain, damping, pw = 2.0, 0.05, 0.3
    J = dyn.planar_jacobian(q)
    W = np.diag([1.0, 1.0, pw])
    Jw = W @ J
    want = Jw.T @ np.linalg.inv(Jw @ Jw.T + damping**2 * np.eye(3)) @ (gain * (W @ err))
    np.testing.assert_allclose(dyn.dls_rates(q, err, gain, damping), want, rtol=1e-10)
    # the pitch weight matters
    other = dyn.dls_rates(q, err, gain, damping, pitch_weight=1.0)
    assert not np.allclose(other, want)


def test_platform_rate_is_a_capped_sine():
    assert dyn.platform_rate(0.2, 1.5, 1.0) == pytest.approx(1.5 * math.sin(0.2))
    assert dyn.platform_rate(1.4, 3.0, 1.0) == 1.0
    assert dyn.platform_rate(-1.4, 3.0, 1.0) == -1.0
