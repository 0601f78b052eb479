"""Known answers for the youBot (``dftseq.bullet.robot``): its joint and link indices, limits
and forward kinematics from robots/youbot.urdf, the motor commands it sends (recorded
through :mod:`physics_log`), reset, IR rays and the camera frame - worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dftseq.bullet import robot as rb
from dftseq.bullet.physics_log import record, stop_recording
from dftseq.bullet.robot import YouBot
from dftseq.bullet.sensors import IR_ANGLES, SensorNoise
from dftseq.bullet.sim import Sim, pb
from dftseq.spec.bullet_section import Camera

# robots/youbot.urdf: base_link 0.105 above the floor; arm mount 0.156 ahead; shoulder
# (joint 2) 0.077 + 0.070 above the mount and 0.033 ahead; then 0.155, 0.135, 0.081, 0.115
BASE_Z = 0.105
SHOULDER = (0.156 + 0.033, 0.0, BASE_Z + 0.077 + 0.070)
TCP_UP = (0.156 + 0.033, 0.0, BASE_Z + 0.077 + 0.070 + 0.155 + 0.135 + 0.081 + 0.115)
CAMERA = (0.29, 0.0, BASE_Z + 0.05)
LOWER = (-2.9496, -1.13446, -2.63545, -1.78024)
UPPER = (2.9496, 1.5708, 2.54818, 1.78024)


@pytest.fixture(scope="module")
def bot():
    sim = Sim()
    b = YouBot(sim, np.random.default_rng(0))
    yield b
    sim.close()


@pytest.fixture
def home(bot):
    """The robot at the origin, yaw 0, arm straight up, noiseless."""
    bot.noise = SensorNoise()
    bot.reset((0.0, 0.0, 0.0), np.zeros(4))
    return bot


def _recorded(bot, fn):
    log = record(bot.sim)
    try:
        fn()
    finally:
        stop_recording(bot.sim)
    return log.calls


# ----------------------------------------------------------------------------- model
def test_constants():
    assert rb.BASE_JOINTS == ("base_x", "base_y", "base_yaw")
    assert rb.ARM_JOINTS == ("arm_joint_1", "arm_joint_2", "arm_joint_3", "arm_joint_4")
    assert rb.FINGERS == ("finger_left", "finger_right")
    assert rb.ARM_EFFORT.tolist() == [9.5, 9.5, 6.0, 2.0]  # the URDF's efforts
    assert math.pi == rb.ARM_VELOCITY * 2
    assert rb.FINGER_OPEN == 0.025 and rb.N_IR == 8
    assert str(rb.ROBOT_URDF).endswith("youbot.urdf")


def test_joint_and_link_indices_follow_the_urdf(bot):
    assert bot.uid == bot.sim.uid("youbot")
    assert bot.base == [0, 1, 2] and bot.arm == [4, 5, 6, 7] and bot.fingers == [9, 10]
    assert bot._movable == [0, 1, 2, 4, 5, 6, 7, 9, 10]
    assert bot.joint["arm_mount"] == 3 and bot.joint["tcp_joint"] == 11
    assert bot.joint["ir_7_joint"] == 20 and len(bot.joint) == 21
    assert bot.link["base_link"] == bot.base_link == 2
    assert bot.tcp == 11 and bot.camera == 12 and bot.ir_links == list(range(13, 21))
    assert bot.link["arm_link_2"] == 5 and bot.link["arm_link_1"] == 4


def test_arm_limits_are_the_urdf_limits(bot):
    np.testing.assert_allclose(bot.arm_lower, LOWER, atol=1e-12)
    np.testing.assert_allclose(bot.arm_upper, UPPER, atol=1e-12)


def test_default_finger_motor_and_commands():
    sim = Sim()
    try:
        b = YouBot(sim, np.random.default_rng(0))
        assert b.finger_force == 10.0 and b.finger_speed == 0.05
        assert b.q_cmd.tolist() == [0.0, 0.0, 0.0, 0.0] and b.finger_cmd == 0.025
        assert b._sent is None and b._ir is None
        assert b.noise == SensorNoise()
        c = Sim()
        try:
            b2 = YouBot(c, np.random.default_rng(0), urdf=rb.ROBOT_URDF, finger_force=3,
                        finger_speed=1)
            assert isinstance(b2.finger_force, float) and b2.finger_force == 3.0
            assert isinstance(b2.finger_speed, float) and b2.finger_speed == 1.0
        finally:
            c.close()
    finally:
        sim.close()


def test_the_odometry_draws_from_its_own_stream_when_given():
    sim = Sim()
    try:
        noise, odo = np.random.default_rng(1), np.random.default_rng(2)
        assert YouBot(sim, noise).odometry.rng is noise
        sim2 = Sim()
        try:
            b = YouBot(sim2, noise, odometry_rng=odo)
            assert b.odometry.rng is odo and b.noise_rng is noise
        finally:
            sim2.close()
    finally:
        sim.close()


def test_the_fingers_are_geared_against_each_other(bot):
    c = bot.sim.client
    assert c.getNumConstraints() == 1
    info = c.getConstraintInfo(c.getConstraintUniqueId(0))
    assert info[0] == bot.uid and info[1] == 9 and info[2] == bot.uid and info[3] == 10
    assert info[4] == pb.JOINT_GEAR
    np.testing.assert_allclose(info[5], (0, 1, 0))
    assert info[6] == (0.0, 0.0, 0.0) and info[7] == (0.0, 0.0, 0.0)  # pivots
    assert info[10] == 50 and info[11] == -1 and info[14] == pytest.approx(0.1)


# ----------------------------------------------------------------------------- reset
def test_reset_poses_the_base_clips_the_arm_and_opens_the_fingers(bot):
    c = bot.sim.client
    c.resetJointState(bot.uid, 9, 0.01, 0.3)
    bot.reset((1.0, 2.0, 0.5), np.array([5.0, -5.0, 0.25, 9.0]))
    np.testing.assert_allclose(bot.pose(), (1.0, 2.0, 0.5), atol=1e-12)
    want = [UPPER[0], LOWER[1], 0.25, UPPER[3]]
    np.testing.assert_allclose(bot.q_cmd, want, atol=1e-12)
    np.testing.assert_allclose(bot.arm_q(), want, atol=1e-12)
    np.testing.assert_allclose(bot.finger_q(), (0.025, 0.025), atol=1e-12)
    assert bot.finger_cmd == 0.025
    states = c.getJointStates(bot.uid, bot._movable)
    assert all(s[1] == 0.0 for s in states)  # every velocity zeroed
    np.testing.assert_allclose(bot.odometry.estimate, (1.0, 2.0, 0.5), atol=1e-12)
    assert bot._sent == (*want, 0.025)


def test_reset_sends_a_stop_and_the_arm_and_finger_targets(bot):
    calls = _recorded(bot, lambda: bot.reset((0.0, 0.0, 0.0), np.zeros(4)))
    names = [n for n, _, _ in calls]
    assert names.count("resetJointState") == 9
    assert names[-7:] == ["setJointMotorControlArray"] + ["setJointMotorControl2"] * 6
    resets = [a for n, a, _ in calls if n == "resetJointState"]
    assert [a[1] for a in resets] == [0, 1, 2, 4, 5, 6, 7, 9, 10]
    assert [a[2:] for a in resets[-2:]] == [(0.025, 0.0), (0.025, 0.0)]
    assert all(a[3] == 0.0 for a in resets)


def test_joint_positions_split_base_arm_and_fingers(bot):
    bot.reset((0.5, -0.25, 1.0), np.array([0.1, 0.2, 0.3, 0.4]))
    base, arm, fingers = bot.joint_positions()
    np.testing.assert_allclose(base, (0.5, -0.25, 1.0), atol=1e-12)
    np.testing.assert_allclose(arm, (0.1, 0.2, 0.3, 0.4), atol=1e-12)
    np.testing.assert_allclose(fingers, (0.025, 0.025), atol=1e-12)


# ----------------------------------------------------------------------------- commands
def test_drive_turns_body_velocities_into_the_world_frame(bot):
    bot.reset((0.0, 0.0, math.pi / 6), np.zeros(4))
    calls = _recorded(bot, lambda: bot.drive(1.0, 0.5, -0.25))
    (name, args, kw), = calls
    assert name == "setJointMotorControlArray"
    assert args == (bot.uid, [0, 1, 2], pb.VELOCITY_CONTROL)
    c, s = math.cos(math.pi / 6), math.sin(math.pi / 6)
    np.testing.assert_allclose(kw["targetVelocities"], (c - 0.5 * s, s + 0.5 * c, -0.25),
                               atol=1e-12)
    assert kw["forces"] == [500.0, 500.0, 200.0]


def test_apply_sends_position_targets_with_the_urdf_efforts(bot):
    bot.reset((0.0, 0.0, 0.0), np.zeros(4))
    bot.q_cmd = np.array([0.1, 9.0, -0.3, 0.4])
    bot.finger_cmd = 0.01
    calls = _recorded(bot, bot.apply)
    assert len(calls) == 6
    for (name, args, kw), j, q, f in zip(calls[:4], (4, 5, 6, 7), (0.1, UPPER[1], -0.3, 0.4),
                                         (9.5, 9.5, 6.0, 2.0), strict=True):
        assert name == "setJointMotorControl2" and args == (bot.uid, j, pb.POSITION_CONTROL)
        assert kw == {"targetPosition": pytest.approx(q, abs=1e-12), "force": f,
                      "positionGain": 0.3, "maxVelocity": math.pi / 2}
    for (_, args, kw), j in zip(calls[4:], (9, 10), strict=True):
        assert args == (bot.uid, j, pb.POSITION_CONTROL)
        assert kw == {"targetPosition": 0.01, "force": 10.0, "maxVelocity": 0.05}
    np.testing.assert_allclose(bot.q_cmd, (0.1, UPPER[1], -0.3, 0.4), atol=1e-12)
    assert bot._sent == (0.1, UPPER[1], -0.3, 0.4, 0.01)


def test_apply_does_not_resend_an_unchanged_command(bot):
    bot.reset((0.0, 0.0, 0.0), np.zeros(4))
    assert _recorded(bot, bot.apply) == []
    bot.finger_cmd = 0.02
    assert len(_recorded(bot, bot.apply)) == 6
    assert _recorded(bot, bot.apply) == []
    bot.q_cmd = bot.q_cmd + np.array([0.0, 0.0, 0.0, 0.1])
    assert len(_recorded(bot, bot.apply)) == 6


def test_the_arm_moves_towards_its_command(bot):
    bot.reset((0.0, 0.0, 0.0), np.zeros(4))
    bot.q_cmd = np.array([0.3, 0.0, 0.0, 0.0])
    bot.apply()
    bot.sim.step(24)
    q = bot.arm_q()
    assert 0.05 < q[0] <= 0.3 + 1e-6
    bot.reset((0.0, 0.0, 0.0), np.zeros(4))


# ----------------------------------------------------------------------------- kinematics
def test_forward_kinematics_of_the_upright_arm(home):
    np.testing.assert_allclose(home.tcp_position(), TCP_UP, atol=1e-6)
    pos, rot = home.link_pose(home.camera)
    np.testing.assert_allclose(pos, CAMERA, atol=1e-6)
    np.testing.assert_allclose(rot, np.eye(3), atol=1e-6)


def test_link_pose_rotation_follows_the_base_yaw(bot):
    bot.reset((1.0, 2.0, math.pi / 2), np.zeros(4))
    pos, rot = bot.link_pose(bot.base_link)
    np.testing.assert_allclose(pos, (1.0, 2.0, BASE_Z), atol=1e-6)
    np.testing.assert_allclose(rot, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-6)
    np.testing.assert_allclose(bot.tcp_position(), (1.0, 2.0 + TCP_UP[0], TCP_UP[2]), atol=1e-6)


def test_shoulder_frame_points_along_the_arm_plane(bot):
    bot.reset((0.0, 0.0, 0.0), np.array([math.pi / 2, 0.0, 0.0, 0.0]))
    pos, u = bot.shoulder_frame()
    np.testing.assert_allclose(pos, (0.156, 0.033, SHOULDER[2]), atol=1e-6)  # joint 1 turned
    np.testing.assert_allclose(u, (0.0, 1.0, 0.0), atol=1e-6)
    bot.reset((0.0, 0.0, 0.0), np.array([0.0, 0.7, 0.0, 0.0]))  # leaning forward
    pos, u = bot.shoulder_frame()
    np.testing.assert_allclose(pos, SHOULDER, atol=1e-6)
    np.testing.assert_allclose(u, (1.0, 0.0, 0.0), atol=1e-9)
    assert u[2] == 0.0 and np.linalg.norm(u) == pytest.approx(1.0, abs=1e-15)


def test_shoulder_frame_of_an_upright_link_2_is_the_platforms_direction(bot):
    # joint 2 at pi/2: link 2's x axis is vertical, its horizontal part ~0 (0/0 without
    # the guard)
    bot.reset((0.0, 0.0, 0.0), np.array([-math.pi / 2, math.pi / 2, 0.0, 0.0]))
    assert np.hypot(*bot.link_pose(bot.link["arm_link_2"])[1][:2, 0]) < 1e-6
    pos, u = bot.shoulder_frame()
    np.testing.assert_allclose(pos, (0.156, -0.033, SHOULDER[2]), atol=1e-6)
    np.testing.assert_allclose(u, (0.0, -1.0, 0.0), atol=1e-6)
    assert u[2] == 0.0 and np.linalg.norm(u) == pytest.approx(1.0, abs=1e-12)


def test_shoulder_frame_at_joint_2s_limit_still_points_forward(bot):
    # the URDF's limit 1.5708 is 3.7e-6 past pi/2: link 2's x axis leans back, its
    # horizontal part (above the 1e-6 guard) points behind the platform - the arm plane
    # must not flip (bug: it did, so reach drove the arm the wrong way at the limit)
    bot.reset((0.0, 0.0, 0.3), np.array([-0.4, UPPER[1], 0.0, 0.0]))
    assert 1e-6 < np.hypot(*bot.link_pose(bot.link["arm_link_2"])[1][:2, 0]) < 1e-5
    _, u = bot.shoulder_frame()  # (float32 link frames: 3e-4 off)
    np.testing.assert_allclose(u, (math.cos(-0.1), math.sin(-0.1), 0.0), atol=1e-3)
    bot.reset((0.0, 0.0, 0.3), np.array([-0.4, 1.5, 0.0, 0.0]))  # below pi/2: the same
    _, u = bot.shoulder_frame()
    np.testing.assert_allclose(u, (math.cos(-0.1), math.sin(-0.1), 0.0), atol=1e-6)


# ----------------------------------------------------------------------------- contact
def test_no_contact_no_force(home):
    assert home.bumper() == 0.0
    np.testing.assert_array_equal(home.grip_forces(), (0.0, 0.0))


def test_bumper_feels_a_box_against_the_base_but_not_the_fingers():
    sim = Sim()
    try:
        b = YouBot(sim, np.random.default_rng(0))
        b.reset((0.0, 0.0, 0.0), np.zeros(4))
        # a static box overlapping the front of the base hull (x 0.28)
        sim.create_box("wall", (0.02, 0.1, 0.02), (0.29, 0.0, 0.06), (1, 0, 0, 1))
        sim.step(2)
        assert b.bumper() > 1.0
        np.testing.assert_array_equal(b.grip_forces(), (0.0, 0.0))
    finally:
        sim.close()


def test_grip_forces_feel_a_block_between_the_pads():
    sim = Sim()
    try:
        b = YouBot(sim, np.random.default_rng(0))
        b.reset((0.0, 0.0, 0.0), np.zeros(4))
        # a static block between the open pads (inner faces 0.0105 + 0.025 from the centre)
        x, _, z = TCP_UP
        sim.create_box("blk", (0.01, 0.04, 0.01), (x, 0.0, z - 0.115 + 0.09 + 0.0225),
                       (1, 0, 0, 1))
        sim.step(2)
        f = b.grip_forces()
        assert f.shape == (2,) and (f > 0.1).all()
        assert b.bumper() == 0.0  # the finger pads are not the bumper
    finally:
        sim.close()


# ----------------------------------------------------------------------------- IR
def test_ir_frames_in_the_base_frame(home):
    origins, dirs = home._ir_frames()
    want_o = [[0.28, 0, -0.045], [0.28, 0.17, -0.045], [0, 0.17, -0.045],
              [-0.28, 0.17, -0.045], [-0.28, 0, -0.045], [-0.28, -0.17, -0.045],
              [0, -0.17, -0.045], [0.28, -0.17, -0.045]]
    np.testing.assert_allclose(origins, want_o, atol=1e-6)
    a = np.array([0.0, 0.7854, 1.5708, 2.3562, 3.1416, -2.3562, -1.5708, -0.7854])
    np.testing.assert_allclose(dirs, np.stack([np.cos(a), np.sin(a), 0 * a], axis=1), atol=1e-6)
    assert home._ir_frames() is home._ir  # read once


def test_ir_rays_move_with_the_base(bot):
    bot.reset((1.0, 2.0, math.pi / 2), np.zeros(4))
    starts, ends = bot.ir_rays(1.0, 0.01)
    z = BASE_Z - 0.045
    np.testing.assert_allclose(starts[0], (1.0, 2.0 + 0.28 - 0.01, z), atol=1e-6)
    np.testing.assert_allclose(ends[0], (1.0, 2.0 + 0.28 + 1.0, z), atol=1e-6)
    np.testing.assert_allclose(starts[2], (1.0 - 0.17 + 0.01, 2.0, z), atol=1e-5)
    np.testing.assert_allclose(ends[4], (1.0, 2.0 - 0.28 - 1.0, z), atol=1e-5)
    s0, e0 = bot.ir_rays(0.5)  # no inset by default
    np.testing.assert_allclose(s0[0], (1.0, 2.28, z), atol=1e-6)
    np.testing.assert_allclose(e0[0], (1.0, 2.78, z), atol=1e-6)


def test_ir_scan_reads_the_range_to_an_obstacle():
    sim = Sim()
    try:
        b = YouBot(sim, np.random.default_rng(0))
        b.reset((0.0, 0.0, 0.0), np.zeros(4))
        ranges, angles = b.ir_scan(0.5)
        np.testing.assert_array_equal(ranges, np.full(8, 0.5))  # nothing: max range
        assert np.array_equal(angles, IR_ANGLES) and angles is not IR_ANGLES
        # a box whose near face is 0.2 m ahead of ir_0 (x 0.28) and 0.15 m behind ir_4
        sim.create_box("box", (0.02, 0.05, 0.05), (0.50, 0.0, 0.06), (1, 0, 0, 1))
        sim.create_box("back", (0.02, 0.05, 0.05), (-0.45, 0.0, 0.06), (1, 0, 0, 1))
        ranges, _ = b.ir_scan(0.5)
        assert ranges[0] == pytest.approx(0.2, abs=1e-5)
        assert ranges[4] == pytest.approx(0.15, abs=1e-5)
        np.testing.assert_array_equal(ranges[[1, 2, 3, 5, 6, 7]], 0.5)
        b.noise = SensorNoise(ir_std=0.01)
        twin = np.random.default_rng(123)
        b.noise_rng = np.random.default_rng(123)
        noisy, _ = b.ir_scan(0.5)
        clean = np.full(8, 0.5)
        clean[0], clean[4] = ranges[0], ranges[4]
        np.testing.assert_allclose(noisy, SensorNoise(ir_std=0.01).ir(clean, 0.5, twin))
    finally:
        sim.close()


# ----------------------------------------------------------------------------- camera
def test_camera_frame_pitches_about_the_camera_y_axis(home):
    pos, fwd, up = home.camera_frame(0.0)
    np.testing.assert_allclose(pos, CAMERA, atol=1e-6)
    np.testing.assert_allclose(fwd, (1, 0, 0), atol=1e-6)
    np.testing.assert_allclose(up, (0, 0, 1), atol=1e-6)
    _, fwd, up = home.camera_frame(0.3)  # positive: down
    np.testing.assert_allclose(fwd, (math.cos(0.3), 0, -math.sin(0.3)), atol=1e-6)
    np.testing.assert_allclose(up, (math.sin(0.3), 0, math.cos(0.3)), atol=1e-6)


def test_camera_image_renders_the_spec_camera_from_the_eye(home):
    cam = Camera(width=16, height=12, fov=50.0, pitch=0.2)
    frame, eye = home.camera_image(cam)
    np.testing.assert_allclose(eye, CAMERA, atol=1e-6)
    assert frame.rgb.shape == (12, 16, 3) and frame.depth.shape == (12, 16)
    assert (frame.near, frame.far) == (0.02, 6.0)
    assert frame.proj[1, 1] == pytest.approx(1 / math.tan(math.radians(25.0)), rel=1e-6)
    assert frame.proj[0, 0] == pytest.approx(frame.proj[1, 1] * 12 / 16, rel=1e-6)
    # the view matrix maps the eye to the origin and the pitched forward axis to -z
    v = frame.view
    np.testing.assert_allclose(v[:3, :3] @ eye + v[:3, 3], 0.0, atol=1e-5)
    np.testing.assert_allclose(v[2, :3], (-math.cos(0.2), 0, math.sin(0.2)), atol=1e-5)
    again, _ = home.camera_image(cam)
    assert np.array_equal(again.rgb, frame.rgb)  # noiseless


def test_camera_image_and_depth_carry_the_sensor_noise(home):
    cam = Camera(width=16, height=12)
    clean, _ = home.camera_image(cam)
    home.noise = SensorNoise(pixel_std=5.0, depth_std=0.1)
    home.noise_rng = np.random.default_rng(9)
    twin = np.random.default_rng(9)
    noisy, _ = home.camera_image(cam)
    np.testing.assert_array_equal(noisy.rgb, SensorNoise(pixel_std=5.0).rgb(clean.rgb, twin))
    d = home.metric_depth(noisy)
    np.testing.assert_array_equal(d, SensorNoise(depth_std=0.1).depth(noisy.metric_depth(),
                                                                     twin))
    home.noise = SensorNoise()
    assert np.array_equal(home.metric_depth(noisy), noisy.metric_depth())
    home.noise_rng = np.random.default_rng(0)


def test_the_bumper_ignores_the_robot_touching_itself():
    sim = Sim()
    try:
        b = YouBot(sim, np.random.default_rng(0))
        b.reset((0.0, 0.0, 0.0), np.array([0.0, 0.0, 2.5, 1.78]))  # the wrist folded down
        sim.step(1)
        assert sim.contact_normal_sum(b.uid, None, -99, skip_links=b.fingers) > 100.0
        assert b.bumper() == 0.0
    finally:
        sim.close()
