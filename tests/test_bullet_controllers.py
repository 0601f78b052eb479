"""The youBot controllers without physics (issue 21, item 3): each controller's motor
command, CoS evidence and failure evidence on hand-made senses (a ``Senses`` stand-in),
including one-sided finger contacts, dark and shadowed pixels, and what reaches the motors
while the intention is below threshold."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pytest

from dftseq.bullet import behaviours as bh
from dftseq.bullet import dynamics as dyn
from dftseq.bullet import perception as pc
from dftseq.bullet.architecture import heading_angles
from dftseq.bullet.robot import ARM_VELOCITY, FINGER_OPEN
from dftseq.spec.bullet_section import BulletSection

CFG = BulletSection()
M = CFG.motion


class Coin:
    """An rng stand-in whose ``random()`` returns a given value."""

    def __init__(self, value: float) -> None:
        self.value = value

    def random(self) -> float:
        return self.value


@dataclass
class FakeSenses:
    """Everything a controller may read, set by hand."""

    cfg: BulletSection = field(default_factory=lambda: CFG)
    rng: Coin = field(default_factory=lambda: Coin(0.2))
    tick_dt: float = 8 / 240
    gate: float = 1.0
    pose: np.ndarray = field(default_factory=lambda: np.zeros(3))
    base_speed: float = 0.0
    arm_q: np.ndarray = field(default_factory=lambda: np.zeros(4))
    finger_q: np.ndarray = field(default_factory=lambda: np.full(2, FINGER_OPEN))
    grip_forces: np.ndarray = field(default_factory=lambda: np.zeros(2))
    bumper: float = 0.0
    profile: np.ndarray = field(default_factory=lambda: np.zeros(8))
    target_estimate: np.ndarray | None = None
    container_estimate: np.ndarray | None = None
    heading: np.ndarray = field(default_factory=lambda: np.zeros(36))
    tcp: np.ndarray = field(default_factory=lambda: np.array([0.4, 0.0, 0.1]))
    shoulder: np.ndarray = field(default_factory=lambda: np.array([0.2, 0.0, 0.3]))
    radial: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    ir_ranges: np.ndarray = field(default_factory=lambda: np.full(5, 10.0))
    ir_angles: np.ndarray = field(default_factory=lambda: np.linspace(-1.0, 1.0, 5))

    memory_output: float = 0.0

    def heading_output(self) -> np.ndarray:
        return self.heading

    def memory(self) -> float:
        return self.memory_output

    def goal_peak(self) -> float:
        return min(1.0, float(self.profile.max()))

    def tcp_position(self) -> np.ndarray:
        return self.tcp.copy()

    def shoulder_frame(self) -> tuple[np.ndarray, np.ndarray]:
        return self.shoulder, self.radial

    def ir_scan(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self.ir_ranges, self.ir_angles, np.zeros((self.ir_ranges.size, 2))


def sigmoid_below(x: float, tol: float, width: float) -> float:
    return 1.0 / (1.0 + math.exp((x - tol) / width))


# ------------------------------------------------------------------------ evidence helpers
def test_below_is_a_logistic_with_half_at_the_tolerance():
    assert bh.below(0.5, 0.5, 0.1) == 0.5
    assert bh.below(0.4, 0.5, 0.1) == pytest.approx(1 / (1 + math.exp(-1)))
    assert bh.below(0.6, 0.5, 0.1) == pytest.approx(1 / (1 + math.exp(1)))
    assert bh.below(1e9, 0.0, 1e-9) == 1 / (1 + math.exp(50))  # clipped, exactly
    assert bh.below(-1e9, 0.0, 1e-9) == 1.0


def test_gripping_needs_both_fingers_one_sided_contact_is_not_a_grip():
    w = FakeSenses(grip_forces=np.array([M.grip_threshold + 5, M.grip_threshold + 5]))
    assert bh.gripping(w) == pytest.approx(sigmoid_below(M.grip_threshold,
                                                         M.grip_threshold + 5, 0.5))
    assert bh.gripping(w) > 0.99
    w.grip_forces = np.array([M.grip_threshold + 5, 0.0])  # one finger presses
    assert bh.gripping(w) == pytest.approx(sigmoid_below(M.grip_threshold, 0.0, 0.5))
    assert bh.gripping(w) < 0.01
    w.grip_forces = np.array([0.0, M.grip_threshold + 5])
    assert bh.gripping(w) < 0.01


def test_collision_and_target_lost_evidence():
    assert bh.collision(FakeSenses(bumper=0.0)) == 0.0
    assert bh.collision(FakeSenses(bumper=bh.COLLISION_FORCE)) == pytest.approx(math.tanh(1))
    assert bh.target_lost(FakeSenses(profile=np.array([0.0, 0.3, 0.1]))) == pytest.approx(0.7)
    assert bh.target_lost(FakeSenses(profile=np.array([0.0, 1.7]))) == 0.0
    assert bh.strongest(grip_lost=0.2, collision=0.9) == (0.9, "collision")
    assert bh.strongest(target_lost=0.6, collision=0.1) == (0.6, "target lost")


# ------------------------------------------------------------------------ visual search
@pytest.mark.parametrize("coin,direction", [(0.2, 1.0), (0.7, -1.0), (0.5, -1.0)])
def test_visual_search_turns_in_its_drawn_direction_while_nothing_is_seen(coin, direction):
    c = bh.VisualSearch()
    w = FakeSenses(rng=Coin(coin))
    c.start(w)
    cmd = c.tick(w)
    assert cmd.base == (0.0, 0.0, direction * min(M.search_omega, M.omega_max))
    assert cmd.cos == 0.0 and cmd.failure == 0.0
    assert not cmd.arm.any() and cmd.fingers == 0.0


def test_visual_search_follows_the_heading_peak():
    ang = heading_angles(36)
    out = np.zeros(36)
    out[20] = 2.0  # a peak left of straight ahead, total output 2 (fully seen)
    w = FakeSenses(heading=out)
    c = bh.VisualSearch()
    c.start(w)
    omega = c.tick(w).base[2]
    expect = M.heading_gain * 2.0 * math.sin(ang[20]) / 2.0
    assert omega == pytest.approx(float(np.clip(expect, -M.omega_max, M.omega_max)))
    assert omega > 0  # towards the peak (positive = left)
    out[20], out[15] = 0.0, 2.0  # a peak on the right
    assert c.tick(w).base[2] < 0


def test_visual_search_blends_search_and_attractor_while_half_seen():
    ang = heading_angles(36)
    out = np.zeros(36)
    out[19] = 0.5
    w = FakeSenses(heading=out, rng=Coin(0.9))
    c = bh.VisualSearch()
    c.start(w)
    expect = M.heading_gain * 0.5 * math.sin(ang[19]) / 1.0 + 0.5 * -1.0 * M.search_omega
    assert c.tick(w).base[2] == pytest.approx(expect)


# ------------------------------------------------------------------------ approach
def test_approach_target_turns_to_find_it_while_unlocalised():
    c = bh.Approach(deposit=False)
    w = FakeSenses(rng=Coin(0.1), profile=np.array([0.0, 0.25]))
    c.start(w)
    np.testing.assert_array_equal(c.point, [M.grasp_distance, 0.0])
    cmd = c.tick(w)
    a = w.tick_dt / bh.SPEED_TAU
    assert cmd.base == pytest.approx((0.0, 0.0, a * bh.CARRY_SEARCH_OMEGA))
    assert cmd.cos == 0.0
    assert (cmd.failure, cmd.cause) == (pytest.approx(0.75), "target lost")
    # the speed dynamics relax towards the command: v1 = v0 + (v* − v0)·dt/τ
    cmd2 = c.tick(w)
    assert cmd2.base[2] == pytest.approx(a * bh.CARRY_SEARCH_OMEGA * (2 - a))


def test_approach_target_at_the_goal_has_cos_evidence_and_no_drive():
    c = bh.Approach(deposit=False)
    w = FakeSenses(target_estimate=np.array([M.grasp_distance, 0.0, 0.05]),
                   profile=np.array([0.0, 1.0]))
    c.start(w)
    cmd = c.tick(w)
    # issue 19 item 4: the CoS evidence also needs the internal speed at rest (it is 0 here)
    assert cmd.cos == pytest.approx(sigmoid_below(0.0, M.approach_tolerance,
                                                  0.2 * M.approach_tolerance)
                                    * sigmoid_below(0.0, bh.STOPPED_SPEED,
                                                    0.2 * bh.STOPPED_SPEED))
    assert cmd.base == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    assert cmd.failure == 0.0


def test_approach_target_far_goal_drives_forward_without_cos():
    c = bh.Approach(deposit=False)
    w = FakeSenses(target_estimate=np.array([M.grasp_distance + 1.0, 0.0, 0.05]),
                   profile=np.array([1.0]))
    c.start(w)
    cmd = c.tick(w)
    vx, vy, om = dyn.approach_command(w.pose, c.point, w.target_estimate[:2], M.v_max,
                                      M.heading_gain, bh.braking_distance(M.v_max,
                                                                          M.speed_distance),
                                      0.0)  # approach target: no dead zone
    a = w.tick_dt / bh.SPEED_TAU
    # from rest the speed rises at the acceleration limit, along the wanted direction
    step = bh.ACCELERATION * w.tick_dt
    assert a * math.hypot(vx, vy) > step
    k = step / math.hypot(vx, vy)
    assert cmd.base == pytest.approx((k * vx, k * vy, a * om))
    assert cmd.base[0] > 0
    assert cmd.cos == pytest.approx(sigmoid_below(1.0, M.approach_tolerance,
                                                  0.2 * M.approach_tolerance)
                                    * sigmoid_below(0.0, bh.STOPPED_SPEED,
                                                    0.2 * bh.STOPPED_SPEED))


@pytest.mark.parametrize("deposit", [False, True])
def test_a_clamped_intention_keeps_the_internal_speed_at_rest(deposit):
    """Issue 19 item 4: the gate acts on the speed dynamics' integration, so ticks with the
    intention below threshold (gate 0) build up no speed behind the closed gate."""
    c = bh.Approach(deposit=deposit)
    goal = np.array([M.grasp_distance + 1.0, 0.3, 0.05])
    w = FakeSenses(target_estimate=goal, container_estimate=goal, profile=np.array([1.0]),
                   grip_forces=np.full(2, 10.0), gate=0.0)
    c.start(w)
    if deposit:
        c.z0 -= 1.0  # as if already lifted: the base would be free to move
    for _ in range(60):
        cmd = c.tick(w)
        assert cmd.base == (0.0, 0.0, 0.0)
    np.testing.assert_array_equal(c.velocity, 0.0)
    w.gate = 0.5  # half open: half the relaxation rate and half the acceleration limit
    vx, vy, om = dyn.approach_command(w.pose, c.point, goal[:2], M.v_max, M.heading_gain,
                                      bh.braking_distance(M.v_max, M.speed_distance),
                                      c.dead_zone(M.approach_tolerance))
    a = 0.5 * w.tick_dt / bh.SPEED_TAU
    k = min(a, 0.5 * bh.ACCELERATION * w.tick_dt / math.hypot(vx, vy))
    assert c.tick(w).base == pytest.approx((k * vx, k * vy, a * om))


def test_the_speed_changes_at_most_gate_times_its_relaxation_rate_per_tick():
    """Deceleration bounded: |dv| <= g dt/tau |v_desired - v| per tick and <= the
    acceleration limit, so from 0.5 m/s at the goal the speed needs several ticks to stop,
    and the CoS waits for the odometry to show the base at rest."""
    c = bh.Approach(deposit=False)
    w = FakeSenses(target_estimate=np.array([M.grasp_distance, 0.0, 0.05]),
                   profile=np.array([1.0]))
    c.start(w)
    c.velocity[:] = (0.5, 0.0, 0.0)
    a = w.tick_dt / bh.BRAKE_TAU
    speeds, coses = [0.5], []
    for _ in range(80):
        w.base_speed = speeds[-1]  # odometry: the base follows its command
        cmd = c.tick(w)
        speeds.append(cmd.base[0])
        coses.append(cmd.cos)
    dv = -np.diff(speeds)
    assert np.all(dv <= a * np.array(speeds[:-1]) + 1e-12)
    assert dv.max() / w.tick_dt <= bh.ACCELERATION + 1e-9  # <= 2 m/s^2
    assert np.all(dv >= 0.0)  # critically damped: no overshoot
    assert coses[0] < 0.01  # at the goal but moving: no CoS evidence
    assert coses[-1] > 0.9  # at rest: full evidence
    first = int(np.argmax(np.array(coses) > 0.6))
    assert speeds[first] < bh.STOPPED_SPEED


def test_approach_turns_away_from_an_obstacle_on_the_left():
    c = bh.Approach(deposit=False)
    goal = np.array([M.grasp_distance + 1.0, 0.0, 0.05])
    free = FakeSenses(target_estimate=goal, profile=np.array([1.0]))
    blocked = FakeSenses(target_estimate=goal, profile=np.array([1.0]),
                         ir_ranges=np.array([10.0, 10.0, 10.0, 0.1, 10.0]))
    c.start(free)
    om_free = c.tick(free).base[2]
    c.start(blocked)
    assert c.tick(blocked).base[2] < om_free  # an obstacle at +0.5 rad pushes right


def test_approach_collision_is_failure_evidence():
    c = bh.Approach(deposit=False)
    w = FakeSenses(profile=np.array([1.0]), bumper=3 * bh.COLLISION_FORCE)
    c.start(w)
    cmd = c.tick(w)
    assert cmd.cause == "collision" and cmd.failure == pytest.approx(math.tanh(3))


def test_approach_deposit_lifts_first_and_gates_the_base_by_the_lift():
    grip = np.full(2, M.grip_threshold + 10)
    w = FakeSenses(grip_forces=grip, container_estimate=np.array([2.0, 0.0, 0.0]),
                   rng=Coin(0.9))
    c = bh.Approach(deposit=True)
    c.start(w)
    np.testing.assert_allclose(c.point, [0.4, 0.0])  # the TCP in the body frame
    cmd = c.tick(w)
    # not lifted yet: the arm raises the TCP, the base gets nothing and there is no CoS
    assert cmd.base == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    assert cmd.cos == 0.0
    assert np.any(cmd.arm[1:] != 0.0) and cmd.arm[0] == 0.0
    assert cmd.failure < 0.01 and cmd.cause in ("grip lost", "collision")
    # lifted by lift + clearance: the base drives
    w.tcp = w.tcp + np.array([0.0, 0.0, M.lift + M.lift_clearance + 0.02])
    assert c.tick(w).base[0] > 0


def test_approach_deposit_searches_for_the_container_and_loses_a_one_sided_grip():
    w = FakeSenses(grip_forces=np.array([M.grip_threshold + 10, 0.0]), rng=Coin(0.9))
    c = bh.Approach(deposit=True)
    c.start(w)
    w.tcp = w.tcp + np.array([0.0, 0.0, M.lift + M.lift_clearance + 0.02])
    cmd = c.tick(w)
    a = w.tick_dt / bh.SPEED_TAU
    assert cmd.base == pytest.approx((0.0, 0.0, -a * bh.CARRY_SEARCH_OMEGA))
    assert cmd.cause == "grip lost" and cmd.failure > 0.99


def test_approach_deposit_goal_radius_is_the_container_with_margin():
    """The goal is DEPOSIT_SHORT short of the container's centre on the line from the base."""
    w = FakeSenses(container_estimate=np.array([1.0, 2.0, 0.5]))
    c = bh.Approach(deposit=True)
    goal, radius = c.goal(w)
    np.testing.assert_allclose(goal, np.array([1.0, 2.0]) * (1 - bh.DEPOSIT_SHORT / 5 ** 0.5))
    assert radius == pytest.approx(1.2 * (CFG.container.inner / 2 + CFG.container.wall))
    goal, radius = bh.Approach(deposit=False).goal(FakeSenses())
    assert goal is None and radius == bh.PEDESTAL_RADIUS


# ------------------------------------------------------------------------ arm EBs
def test_orient_arm_without_a_target_does_nothing_but_reports_collisions():
    cmd = bh.OrientArm().tick(FakeSenses(bumper=bh.COLLISION_FORCE))
    assert cmd.magnitude() == 0.0 and cmd.cos == 0.0
    assert cmd.failure == pytest.approx(math.tanh(1)) and cmd.cause == "collision"


def test_orient_arm_turns_the_platform_towards_the_target():
    target = np.array([bh.PLATFORM_X + 0.3, 0.3, 0.05])  # 45° left of the platform axis
    w = FakeSenses(target_estimate=target)
    cmd = bh.OrientArm().tick(w)
    err = math.pi / 4
    assert cmd.arm[0] == pytest.approx(min(M.arm_gain * math.sin(err), ARM_VELOCITY))
    assert not cmd.arm[1:].any()
    assert cmd.cos == pytest.approx(sigmoid_below(err, M.orient_tolerance,
                                                  0.2 * M.orient_tolerance))
    w.arm_q = np.array([math.pi / 4, 0, 0, 0])  # aligned
    cmd = bh.OrientArm().tick(w)
    assert cmd.arm[0] == pytest.approx(0.0, abs=1e-12)
    assert cmd.cos == pytest.approx(sigmoid_below(0.0, M.orient_tolerance,
                                                  0.2 * M.orient_tolerance))
    w.pose = np.array([0.0, 0.0, math.pi / 2])  # the base turned left: target now right
    assert bh.OrientArm().tick(w).arm[0] < 0


def _arm_senses(q: np.ndarray, target: np.ndarray) -> FakeSenses:
    """Senses whose TCP follows the planar forward kinematics of joints 2-4."""
    r, z, _ = dyn.planar_fk(q[1:])
    shoulder = np.array([0.2, 0.0, 0.3])
    return FakeSenses(arm_q=q, shoulder=shoulder, tcp=shoulder + np.array([r, 0.0, z]),
                      target_estimate=target)


def test_reach_rates_move_the_tcp_towards_just_above_the_target():
    q = np.array([0.0, -0.77, -1.21, -1.0])
    w = _arm_senses(q, np.array([0.55, 0.0, 0.1]))
    goal = w.target_estimate + np.array([0.0, 0.0, M.reach_above])
    d0 = float(np.linalg.norm(goal - w.tcp))
    cmd = bh.Reach().tick(w)
    assert cmd.arm[0] == 0.0 and np.all(np.abs(cmd.arm[1:]) <= ARM_VELOCITY)
    assert cmd.cos == pytest.approx(sigmoid_below(d0, M.reach_tolerance,
                                                  0.2 * M.reach_tolerance))
    q2 = q + 0.01 * cmd.arm
    d1 = float(np.linalg.norm(goal - _arm_senses(q2, w.target_estimate).tcp))
    assert d1 < d0


def test_reach_at_the_goal_is_satisfied():
    q = np.array([0.0, -0.5, -1.0, -1.2])
    w = _arm_senses(q, np.zeros(3))
    w.target_estimate = w.tcp - np.array([0.0, 0.0, M.reach_above])
    cmd = bh.Reach().tick(w)
    assert cmd.cos == pytest.approx(sigmoid_below(0.0, M.reach_tolerance,
                                                  0.2 * M.reach_tolerance))
    assert cmd.failure < 1e-8  # no collision, the goal in the arm's plane and within reach


def test_reach_excess_is_the_distance_off_the_arm_plane_or_beyond_the_stretched_arm():
    w = FakeSenses(shoulder=np.array([0.2, 0.0, 0.3]), radial=np.array([1.0, 0.0, 0.0]))
    arm = float(dyn.L_ARM.sum())
    assert math.hypot(0.3, 0.2) < arm
    assert bh.reach_excess(w, np.array([0.2 + 0.3, 0.0, 0.3 - 0.2])) == 0.0  # in the plane
    assert bh.reach_excess(w, np.array([0.2 + 0.3, 0.07, 0.1])) == pytest.approx(0.07)
    assert bh.reach_excess(w, np.array([0.2 - 0.3, -0.07, 0.1])) == pytest.approx(0.07)
    assert bh.reach_excess(w, np.array([0.2 + arm + 0.1, 0.0, 0.3])) == pytest.approx(0.1)
    w.radial = np.array([0.0, 1.0, 0.0])  # the arm turned left: x is now off its plane
    assert bh.reach_excess(w, np.array([0.5, 0.0, 0.3])) == pytest.approx(0.3)


@pytest.mark.parametrize(("target", "out"), [
    (np.array([0.55, 0.0, 0.1]), False),  # in front, in the plane: reachable
    (np.array([0.55, 0.06, 0.1]), True),  # 6 cm off the arm's plane (joint 1 not turned)
    (np.array([1.5, 0.0, 0.1]), True),  # beyond the stretched arm (the base too far)
])
def test_reach_reports_a_target_out_of_reach(target, out):
    q = np.array([0.0, -0.77, -1.21, -1.0])
    w = _arm_senses(q, target)
    cmd = bh.Reach().tick(w)
    if out:
        assert cmd.failure > 0.99 and cmd.cause == "target out of reach"
        assert cmd.arm[1:].any()  # it still tries (the CoD ends it, not the controller)
    else:
        assert cmd.failure < 1e-6
    w.bumper = 5 * bh.COLLISION_FORCE  # a collision beside a reachable target wins
    if not out:
        assert bh.Reach().tick(w).cause == "collision"


@pytest.mark.parametrize(("angle", "out"), [(math.pi / 4, False), (2.8, False),
                                            (2.9496 + 0.05, True), (math.pi, True),
                                            (-(2.9496 + 0.05), True)])
def test_orient_arm_reports_a_target_beyond_joint_1s_range(angle, out):
    target = np.array([bh.PLATFORM_X + 0.4 * math.cos(angle), 0.4 * math.sin(angle), 0.05])
    cmd = bh.OrientArm().tick(FakeSenses(target_estimate=target))
    if out:
        assert cmd.failure > 0.99 and cmd.cause == "target outside joint range"
    else:
        assert cmd.failure < 1e-6


# ------------------------------------------------------------------------ gripper
def test_close_gripper_grips_only_with_both_fingers_pressing():
    g = bh.Gripper(close=True)
    both = FakeSenses(finger_q=np.full(2, 0.01), grip_forces=np.full(2, M.grip_threshold + 4))
    cmd = g.tick(both)
    assert cmd.fingers == -bh.FINGER_COMMAND_RATE
    assert cmd.cos == pytest.approx(bh.gripping(both)) and cmd.cos > 0.99
    one = FakeSenses(finger_q=np.full(2, 0.01),
                     grip_forces=np.array([M.grip_threshold + 4, 0.0]))
    assert g.tick(one).cos < 0.01


def test_close_gripper_on_nothing_is_an_empty_grasp():
    g = bh.Gripper(close=True)
    shut = FakeSenses(finger_q=np.array([0.0005, 0.001]))
    cmd = g.tick(shut)
    assert cmd.cause == "empty grasp"
    no_grip = 1.0 - sigmoid_below(M.grip_threshold, 0.0, 0.5)
    assert cmd.failure == pytest.approx(sigmoid_below(0.001, 0.002, 0.0005) * no_grip)
    # still open: no empty-grasp evidence; a bump is the stronger evidence then
    cmd = g.tick(FakeSenses(finger_q=np.full(2, 0.02), bumper=0.5))
    assert cmd.cause == "collision" and cmd.failure == pytest.approx(math.tanh(0.25))


def test_open_gripper_is_satisfied_only_with_both_fingers_at_the_limit():
    g = bh.Gripper(close=False)
    cmd = g.tick(FakeSenses(finger_q=np.full(2, FINGER_OPEN)))
    assert cmd.fingers == bh.FINGER_COMMAND_RATE
    assert cmd.cos == pytest.approx(sigmoid_below(0.0, 0.0008, 0.0002))
    assert cmd.failure == 0.0
    half = g.tick(FakeSenses(finger_q=np.array([FINGER_OPEN, FINGER_OPEN - 0.005])))
    assert half.cos == pytest.approx(sigmoid_below(0.005, 0.0008, 0.0002))
    assert half.cos < 1e-6


def test_every_behaviour_has_a_fresh_controller():
    a, b = bh.controllers(), bh.controllers()
    assert list(a) == ["visual_search", "approach_target", "orient_arm", "reach",
                       "close_gripper", "approach_deposit", "open_gripper"]
    assert all(a[k] is not b[k] for k in a)
    assert a["approach_deposit"].deposit and not a["approach_target"].deposit
    assert a["close_gripper"].close and not a["open_gripper"].close
    assert {"approach_target", "orient_arm", "reach"} == bh.NEEDS_TARGET


# ------------------------------------------------------------------------ the motor gate
def test_command_scaled_gates_the_motors_but_not_the_evidence():
    cmd = bh.Command(base=(0.2, -0.1, 0.5), arm=np.array([1.0, 0, -2.0, 0]), fingers=0.3,
                     cos=0.7, failure=0.4, cause="collision")
    half = cmd.scaled(0.5)
    assert half.base == (0.1, -0.05, 0.25) and half.fingers == 0.15
    np.testing.assert_array_equal(half.arm, [0.5, 0, -1.0, 0])
    assert (half.cos, half.failure, half.cause) == (0.7, 0.4, "collision")
    zero = cmd.scaled(0.0)
    assert zero.magnitude() == 0.0
    assert cmd.magnitude() == pytest.approx(0.8 + 3.0 + 0.3)


class FakeBot:
    def __init__(self) -> None:
        self.q_cmd = np.array([0.1, 0.2, 0.3, 0.4])
        self.finger_cmd = 0.01
        self.drives: list[tuple[float, float, float]] = []
        self.applied = 0

    def drive(self, vx: float, vy: float, omega: float) -> None:
        self.drives.append((vx, vy, omega))

    def apply(self) -> None:
        self.applied += 1


class FakeArch:
    def __init__(self, gate: float) -> None:
        self.gate = gate

    def motor_gate(self) -> float:
        return self.gate


def _world(gate: float):
    from dftseq.bullet.world import BulletWorld

    w = object.__new__(BulletWorld)  # no physics: only actuate's collaborators
    w.arch, w.bot, w.tick_dt = FakeArch(gate), FakeBot(), 0.1
    return w


def test_below_threshold_nothing_reaches_the_motors():
    w = _world(0.0)
    cmd = bh.Command(base=(0.5, 0.1, 1.0), arm=np.ones(4), fingers=-0.5, cos=0.9)
    w.actuate(cmd)
    assert w.bot.drives == [(0.0, 0.0, 0.0)]
    np.testing.assert_array_equal(w.bot.q_cmd, [0.1, 0.2, 0.3, 0.4])
    assert w.bot.finger_cmd == 0.01 and w.bot.applied == 1
    assert w.command.magnitude() == 0.0 and w.command.cos == 0.9


def test_above_threshold_the_gated_rates_are_integrated_into_the_motor_commands():
    w = _world(0.5)
    w.actuate(bh.Command(base=(0.4, 0.0, -1.0), arm=np.array([1.0, -1.0, 0, 2.0]),
                         fingers=-0.05))
    assert w.bot.drives == [(0.2, 0.0, -0.5)]
    np.testing.assert_allclose(w.bot.q_cmd, [0.15, 0.15, 0.3, 0.5])
    assert w.bot.finger_cmd == pytest.approx(0.01 - 0.0025)
    w.actuate(bh.Command(fingers=1.0))  # the finger command stays within [0, open]
    assert w.bot.finger_cmd == FINGER_OPEN
    w.actuate(bh.Command(fingers=-10.0))
    assert w.bot.finger_cmd == 0.0


# ------------------------------------------------------------------------ dark pixels
def test_dark_and_grey_pixels_are_not_colour_evidence():
    img = np.zeros((4, 3, 3), dtype=np.uint8)
    img[:, 0] = (250, 230, 0)  # bright yellow
    img[:, 1] = (25, 23, 0)  # the same hue in deep shadow
    img[:, 2] = (128, 128, 128)  # grey: no saturation
    counts = pc.hue_histogram(img, 12, 0.5, 0.2)
    assert counts[:, 0].sum() == 4 and counts[:, 1].sum() == 0 and counts[:, 2].sum() == 0
    mask = pc.colour_mask(img, pc.rgb_to_hsv(img[:1, :1])[0][0, 0], 12, 0.5, 0.2)
    assert mask[:, 0].all() and not mask[:, 1:].any()
    lit = pc.hue_histogram(img, 12, 0.5, 0.05)  # a lower value threshold admits the shadow
    assert lit[:, 1].sum() == 4
    black = np.zeros((2, 2, 3), dtype=np.uint8)
    assert pc.hue_histogram(black, 12, 0.0, 0.0).sum() == 0
    h, s, v = pc.rgb_to_hsv(black)
    assert not h.any() and not s.any() and not v.any()


def test_rgb_to_hsv_known_colours():
    img = np.array([[[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 0], [0, 128, 128]]],
                   dtype=np.uint8)
    h, s, v = pc.rgb_to_hsv(img)
    np.testing.assert_allclose(h[0], [0.0, 1 / 3, 2 / 3, 1 / 6, 0.5])
    np.testing.assert_allclose(s[0], 1.0)
    np.testing.assert_allclose(v[0], [1, 1, 1, 1, 128 / 255])


def test_hue_band_and_colour_input():
    counts = np.arange(24, dtype=float).reshape(12, 2)
    np.testing.assert_array_equal(pc.hue_band(counts, 0.0), counts[[11, 0, 1]].sum(axis=0))
    np.testing.assert_array_equal(pc.hue_band(counts, 0.5, 0), counts[6])
    np.testing.assert_allclose(pc.colour_input(np.array([0.0, 5.0]), 2.0, 5.0),
                               [0.0, 2 * math.tanh(1)])


# ------------------------------------------------------------------------ exact formulas
def test_turn_rates_are_clipped_at_the_limit_both_ways():
    ang = heading_angles(36)
    for i, sign in ((int(np.argmin(np.abs(ang - math.pi / 2))), 1.0),
                    (int(np.argmin(np.abs(ang + math.pi / 2))), -1.0)):
        out = np.zeros(36)
        out[i] = 1.0
        c = bh.VisualSearch()
        w = FakeSenses(heading=out)
        c.start(w)
        assert M.heading_gain > M.omega_max
        assert c.tick(w).base[2] == sign * M.omega_max
    for goal_y, sign in ((3.0, 1.0), (-3.0, -1.0)):  # far to one side: a hard turn
        c = bh.Approach(deposit=False)
        w = FakeSenses(target_estimate=np.array([0.0, goal_y, 0.05]), profile=np.array([1.0]),
                       tick_dt=bh.SPEED_TAU)  # dt = tau: the speed reaches the command at once
        c.start(w)
        assert c.tick(w).base[2] == sign * M.omega_max


def test_approach_start_direction_at_one_half_is_negative():
    c = bh.Approach(deposit=False)
    c.start(FakeSenses(rng=Coin(0.5)))
    assert c.direction == -1.0


def test_approach_obstacle_term_is_the_faded_forcelet_sum():
    goal = np.array([0.45, 0.05, 0.05])
    ranges = np.array([10.0, 0.40, 0.2, 10.0, 10.0])
    angles = np.array([-1.0, 0.11, 0.6, 0.5, 1.0])
    w = FakeSenses(target_estimate=goal, profile=np.array([1.0]), ir_ranges=ranges,
                   ir_angles=angles, tick_dt=bh.SPEED_TAU)
    c = bh.Approach(deposit=False)
    c.start(w)
    _, _, om = dyn.approach_command(w.pose, c.point, goal[:2], M.v_max, M.heading_gain,
                                    M.speed_distance)
    fade = dyn.goal_fade(ranges, angles, np.zeros((5, 2)), goal[:2], bh.PEDESTAL_RADIUS)
    assert fade[1] < 0.5 < fade[2]  # ray 1 sees the goal itself, ray 2 an obstacle
    force = dyn.ir_forcelets(ranges, angles, M.ir_range, M.ir_strength, M.ir_decay,
                             M.ir_sigma, fade)
    assert c.tick(w).base[2] == pytest.approx(float(np.clip(om + force, -M.omega_max,
                                                            M.omega_max)))


def _plane_rates_by_hand(w: FakeSenses, dr: float, dz: float) -> np.ndarray:
    q = w.arm_q[1:]
    err = np.array([dr, dz, math.pi - dyn.planar_fk(q)[2]])
    return np.clip(dyn.dls_rates(q, err, M.reach_gain, M.reach_damping), -ARM_VELOCITY,
                   ARM_VELOCITY)


def test_reach_rates_are_the_clipped_resolved_rates_of_the_tcp_error():
    for q, target in ((np.array([0.0, -0.77, -1.21, -1.0]), np.array([0.55, 0.0, 0.1])),
                      (np.array([0.0, 0.3, 0.4, 0.2]), np.array([0.0, 0.0, -1.0]))):
        w = _arm_senses(q, target)
        goal = target + np.array([0.0, 0.0, M.reach_above])
        want = _plane_rates_by_hand(w, float((goal - w.tcp) @ w.radial),
                                    float(goal[2] - w.tcp[2]))
        got = bh.Reach().tick(w).arm
        np.testing.assert_allclose(got[1:], want)
        assert got.shape == (4,)
    assert np.any(np.abs(want) == ARM_VELOCITY)  # the far goal saturates a joint
    assert bh.OrientArm().tick(w).arm.shape == (4,)


def test_approach_deposit_arm_holds_the_carry_posture_by_hand():
    q = np.array([0.0, -0.5, -1.0, -1.2])
    w = _arm_senses(q, None)
    w.grip_forces = np.full(2, M.grip_threshold + 10)
    w.container_estimate = np.array([2.0, 0.0, 0.0])
    c = bh.Approach(deposit=True)
    c.start(w)
    r, z = float((w.tcp - w.shoulder) @ w.radial), float(w.tcp[2] - w.shoulder[2])
    assert (c.r0, c.z0) == pytest.approx((r, z))
    w.arm_q = np.array([0.0, -0.4, -1.1, -1.0])  # the arm moved a little
    r1, z1, _ = dyn.planar_fk(w.arm_q[1:])
    w.tcp = w.shoulder + np.array([r1, 0.0, z1])
    want = _plane_rates_by_hand(w, c.r0 - r1, c.z0 + M.lift - z1)
    np.testing.assert_allclose(c.tick(w).arm[1:], want)
    w.container_estimate = None  # searching for the container: the arm still lifts
    cmd = c.tick(w)
    np.testing.assert_allclose(cmd.arm[1:], want)


def test_approach_deposit_reports_collision_and_a_slipping_grip_while_driving():
    w = FakeSenses(grip_forces=np.full(2, M.grip_threshold + 10), bumper=4.0,
                   container_estimate=np.array([2.0, 0.0, 0.0]))
    c = bh.Approach(deposit=True)
    c.start(w)
    cmd = c.tick(w)
    assert cmd.cause == "collision" and cmd.failure == pytest.approx(math.tanh(2.0))
    w.bumper, w.grip_forces = 0.0, np.array([M.grip_threshold + 10, 0.0])
    cmd = c.tick(w)
    assert cmd.cause == "grip lost" and cmd.failure > 0.99


# ------------------------------------------------------------------------ colour perception
def _pixels(seed: int, shape=(6, 9)) -> np.ndarray:
    rng = np.random.default_rng(seed)
    img = rng.integers(0, 256, (*shape, 3)).astype(np.uint8)
    img[0, 0] = (0, 0, 0)
    img[0, 1] = (77, 77, 77)  # grey
    img[1, 0] = (100, 50, 200)  # blue maximum with r != g
    img[1, 1] = (30, 220, 90)  # green maximum
    return img


def test_rgb_to_hsv_matches_colorsys_pixel_by_pixel():
    import colorsys

    img = _pixels(1)
    h, s, v = pc.rgb_to_hsv(img)
    for (i, j), _ in np.ndenumerate(img[..., 0]):
        eh, es, ev = colorsys.rgb_to_hsv(*(img[i, j] / 255.0))
        assert (h[i, j], s[i, j], v[i, j]) == pytest.approx((eh % 1.0, es, ev), abs=1e-12)
        assert h.dtype == np.float64


def _bin(hue: float, bins: int) -> int:
    return min(int(hue * bins + 0.5) % bins, bins - 1)


def test_hue_histogram_and_colour_mask_match_a_per_pixel_count():
    import colorsys

    img = _pixels(2)
    bins, min_s, min_v = 12, 0.4, 0.3
    want = np.zeros((bins, img.shape[1]))
    hue_of = {}
    for (i, j), _ in np.ndenumerate(img[..., 0]):
        hh, ss, vv = colorsys.rgb_to_hsv(*(img[i, j] / 255.0))
        if ss >= min_s and vv >= min_v and ss > 0:
            want[_bin(hh, bins), j] += 1
            hue_of[(i, j)] = _bin(hh, bins)
    got = pc.hue_histogram(img, bins, min_s, min_v)
    assert got.dtype == np.float64
    np.testing.assert_array_equal(got, want)
    target = 0.25  # bin 3
    for half in (0, 1, 2):
        mask = pc.colour_mask(img, target, bins, min_s, min_v, half_width=half)
        for (i, j), m in np.ndenumerate(mask):
            b = hue_of.get((i, j))
            d = None if b is None else min((b - 3) % bins, (3 - b) % bins)
            assert m == (d is not None and d <= half)
    cols = np.array([1, 4, 7])
    part = pc.colour_mask(img, target, bins, min_s, min_v, half_width=2, columns=cols)
    full = pc.colour_mask(img, target, bins, min_s, min_v, half_width=2)
    assert part.shape == img.shape[:2] and part.dtype == bool
    np.testing.assert_array_equal(part[:, cols], full[:, cols])
    assert not np.delete(part, cols, axis=1).any()
    np.testing.assert_array_equal(pc.colour_mask(img, target, bins, min_s, min_v, columns=cols),
                                  pc.colour_mask(img, target, bins, min_s, min_v, 1, cols))


def test_hue_ridge_is_a_periodic_gaussian():
    g = pc.hue_ridge(0.9, 10, 3, 2.0, 1.5)
    x = np.arange(10) - 9.0
    d = np.minimum(np.abs(x), 10 - np.abs(x))
    np.testing.assert_allclose(g[:, 0], 2.0 * np.exp(-0.5 * (d / 1.5) ** 2))
    assert g.shape == (10, 3) and g.dtype == np.float64 and (g[:, 0] == g[:, 2]).all()


def test_horizontal_fov_by_hand():
    assert pc.horizontal_fov(90.0, 100, 100) == pytest.approx(math.pi / 2)
    assert pc.horizontal_fov(60.0, 200, 100) == pytest.approx(
        2 * math.atan(2 * math.tan(math.pi / 6)))


def test_visual_search_fails_after_a_full_turn_without_a_target_peak():
    """Issue 19 item 2: the odometry's turned angle without a perceptual peak is failure
    evidence; it passes the loss node's 0.75 only past a full turn, and a peak restarts it."""
    c = bh.VisualSearch()
    w = FakeSenses(rng=Coin(0.2))
    c.start(w)
    evidence = []
    for k in range(1, 400):
        w.pose = np.array([0.0, 0.0, float(dyn.wrap(0.04 * k))])  # turning 0.04 rad per tick
        w.profile = np.array([0.9 if k == 100 else 0.1])  # the target glimpsed once
        cmd = c.tick(w)
        evidence.append(cmd.failure)
        assert cmd.cause == "no target in a full turn"
    evidence = np.array(evidence)
    turned = 0.04 * (np.arange(1, 400) - 100)  # since the glimpse at tick 100
    assert evidence[:99].max() < 0.75  # 99 ticks = 3.96 rad: less than a turn
    assert evidence[99] < 1e-6  # seen: restarted
    assert np.all(evidence[100:][turned[100:] < bh.FULL_TURN] < 0.5)
    assert np.all(evidence[100:][turned[100:] > bh.FULL_TURN + 0.1] > 0.75)


# ----- the carry from the floor (issue 19 item 1) -----------------------------------------
def test_the_carry_lift_clears_the_walls_from_the_floor_and_keeps_motion_lift_otherwise():
    w = FakeSenses()  # shoulder 0.3 m above the floor
    m, k = CFG.motion, CFG.container
    half = 0.5 * CFG.block_size
    # grasped on a default pedestal (TCP at the block centre, 0.12 m): motion.lift, exactly
    z0 = 0.10 + half - 0.3
    assert bh.carry_lift(w, z0) == m.lift
    assert z0 + m.lift + 0.3 - half > k.wall_height + bh.WALL_CLEARANCE
    # grasped from the floor: lifted until the underside clears the walls by the margin
    z0 = half - 0.3
    lift = bh.carry_lift(w, z0)
    assert lift > m.lift
    assert z0 + lift + 0.3 - half == pytest.approx(k.wall_height + bh.WALL_CLEARANCE)


def test_approach_deposit_lifts_a_floor_block_by_the_carry_lift():
    w = FakeSenses()
    w.tcp = np.array([0.62, 0.0, 0.3 - 0.28])  # far below the shoulder: a floor grasp
    ctrl = bh.Approach(deposit=True)
    ctrl.start(w)
    assert ctrl.lift == bh.carry_lift(w, ctrl.z0) > CFG.motion.lift
