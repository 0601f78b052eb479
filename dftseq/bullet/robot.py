"""The robot (panda-gym's ``PyBulletRobot``): the youBot's joints, motors and sensors.

The base is driven through the URDF's virtual planar joints (VELOCITY_CONTROL, finite forces so
obstacles stop it); the arm follows a commanded posture ``q_cmd`` (POSITION_CONTROL with the URDF
efforts); the fingers are coupled by a gear constraint and close with limited speed and force
(reference youbot-pybullet.md sections 4-7 and 13). Its senses: odometry and joint angles,
finger-pad and bumper contact forces, the front RGB-D camera and the IR rays, the last two with
the :class:`~dftseq.bullet.sensors.SensorNoise` of ``noise`` (drawn from the robot's own stream).
``pose()`` is the true pose (ground truth); the robot's own estimate is its ``odometry``
(:class:`~dftseq.bullet.odometry.Odometry`, exact unless wheel-slip noise is on), homed at every
:meth:`YouBot.reset`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dftseq.bullet.localise import RGBD
from dftseq.bullet.odometry import Odometry
from dftseq.bullet.sensors import IR_ANGLES, SensorNoise
from dftseq.bullet.sim import Sim, pb
from dftseq.data import robot_urdf
from dftseq.spec.bullet_section import Camera

ROBOT_URDF = robot_urdf()  # robots/youbot.urdf, read as package data
BASE_JOINTS = ("base_x", "base_y", "base_yaw")
ARM_JOINTS = ("arm_joint_1", "arm_joint_2", "arm_joint_3", "arm_joint_4")
FINGERS = ("finger_left", "finger_right")
ARM_EFFORT = np.array([9.5, 9.5, 6.0, 2.0])
ARM_VELOCITY = np.pi / 2
FINGER_OPEN = 0.025
N_IR = 8


class YouBot:
    """A loaded youBot in a :class:`Sim` (name ``"youbot"``); ``noise_rng`` draws its sensor
    noise (none by default: ``noise`` is all zero), ``odometry_rng`` its wheel slip (none by
    default)."""

    def __init__(self, sim: Sim, noise_rng: np.random.Generator, urdf: str | Path | None = None,
                 finger_force: float = 10.0, finger_speed: float = 0.05,
                 odometry_rng: np.random.Generator | None = None) -> None:
        self.sim = sim
        self.noise = SensorNoise()
        self.noise_rng = noise_rng
        self.odometry = Odometry(noise_rng if odometry_rng is None else odometry_rng)
        self.uid = sim.load_urdf("youbot", str(urdf or ROBOT_URDF), fixed=True)
        c = sim.client
        self.joint = {}
        self.link = {}
        for j in range(c.getNumJoints(self.uid)):
            info = c.getJointInfo(self.uid, j)
            self.joint[info[1].decode()] = j
            self.link[info[12].decode()] = j
        self.base = [self.joint[n] for n in BASE_JOINTS]
        self.arm = [self.joint[n] for n in ARM_JOINTS]
        self.fingers = [self.joint[n] for n in FINGERS]
        self._movable = self.base + self.arm + self.fingers
        lim = [c.getJointInfo(self.uid, j)[8:10] for j in self.arm]
        self.arm_lower = np.array([a for a, _ in lim])
        self.arm_upper = np.array([b for _, b in lim])
        self.tcp = self.link["tcp"]
        self.camera = self.link["camera_link"]
        self.base_link = self.link["base_link"]
        self.ir_links = [self.link[f"ir_{i}"] for i in range(N_IR)]
        self.finger_force = float(finger_force)
        self.finger_speed = float(finger_speed)
        self.q_cmd = np.zeros(4)
        self.finger_cmd = FINGER_OPEN
        self._sent: tuple | None = None  # last motor command sent (skip resending it)
        self._ir: tuple[np.ndarray, np.ndarray] | None = None
        gear = c.createConstraint(self.uid, self.fingers[0], self.uid, self.fingers[1],
                                  pb.JOINT_GEAR, [0, 1, 0], [0, 0, 0], [0, 0, 0])
        c.changeConstraint(gear, gearRatio=-1, erp=0.1, maxForce=50)

    # ----- reset --------------------------------------------------------------------------
    def reset(self, pose: tuple[float, float, float], arm: np.ndarray) -> None:
        """Teleport the base, set the arm posture, open the fingers, zero all velocities; the
        odometry is homed at ``pose``."""
        c = self.sim.client
        for j, v in zip(self.base, pose, strict=True):
            c.resetJointState(self.uid, j, float(v), 0.0)
        self.odometry.home(np.array(pose, dtype=np.float64))
        self.q_cmd = np.clip(np.asarray(arm, dtype=np.float64), self.arm_lower, self.arm_upper)
        for j, v in zip(self.arm, self.q_cmd, strict=True):
            c.resetJointState(self.uid, j, float(v), 0.0)
        for j in self.fingers:
            c.resetJointState(self.uid, j, FINGER_OPEN, 0.0)
        self.finger_cmd = FINGER_OPEN
        self._sent = None
        self.drive(0.0, 0.0, 0.0)
        self.apply()

    # ----- commands -----------------------------------------------------------------------
    def drive(self, vx: float, vy: float, omega: float) -> None:
        """Body-frame velocity (vx forward, vy left, omega counter-clockwise)."""
        yaw = self.pose()[2]
        cy, sy = np.cos(yaw), np.sin(yaw)
        c = self.sim.client
        c.setJointMotorControlArray(
            self.uid, self.base, pb.VELOCITY_CONTROL,
            targetVelocities=[cy * vx - sy * vy, sy * vx + cy * vy, omega],
            forces=[500.0, 500.0, 200.0])

    def apply(self) -> None:
        """Send the commanded arm posture and finger target to the motors (if changed)."""
        c = self.sim.client
        self.q_cmd = np.clip(self.q_cmd, self.arm_lower, self.arm_upper)
        key = (*self.q_cmd.tolist(), self.finger_cmd)
        if key == self._sent:
            return
        self._sent = key
        for j, q, f in zip(self.arm, self.q_cmd, ARM_EFFORT, strict=True):
            c.setJointMotorControl2(self.uid, j, pb.POSITION_CONTROL, targetPosition=float(q),
                                    force=float(f), positionGain=0.3, maxVelocity=ARM_VELOCITY)
        for j in self.fingers:
            c.setJointMotorControl2(self.uid, j, pb.POSITION_CONTROL,
                                    targetPosition=float(self.finger_cmd),
                                    force=self.finger_force, maxVelocity=self.finger_speed)

    # ----- state --------------------------------------------------------------------------
    def joint_positions(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Base pose, arm joints 1-4 and finger openings from one joint-state query."""
        q = np.array([s[0] for s in self.sim.client.getJointStates(self.uid, self._movable)])
        return q[:3], q[3:7], q[7:]

    def pose(self) -> np.ndarray:
        """True base (x, y, yaw) from the virtual joints (ground truth; the robot's estimate is
        ``odometry``)."""
        states = self.sim.client.getJointStates(self.uid, self.base)
        return np.array([s[0] for s in states])

    def arm_q(self) -> np.ndarray:
        return np.array([s[0] for s in self.sim.client.getJointStates(self.uid, self.arm)])

    def finger_q(self) -> np.ndarray:
        return np.array([s[0] for s in self.sim.client.getJointStates(self.uid, self.fingers)])

    def link_pose(self, link: int) -> tuple[np.ndarray, np.ndarray]:
        """World position and 3x3 rotation of a link frame."""
        st = self.sim.client.getLinkState(self.uid, link, computeForwardKinematics=True)
        rot = np.array(self.sim.client.getMatrixFromQuaternion(st[5])).reshape(3, 3)
        return np.array(st[4]), rot

    def tcp_position(self) -> np.ndarray:
        return self.link_pose(self.tcp)[0]

    def bumper(self) -> float:
        """Contact-normal force on base and arm links (not the finger pads) from other bodies:
        the robot's collision sense."""
        return self.sim.contact_normal_sum(self.uid, None, self.uid, skip_links=self.fingers)

    def shoulder_frame(self) -> tuple[np.ndarray, np.ndarray]:
        """Shoulder (joint 2) position and the arm plane's horizontal unit direction."""
        pos, rot = self.link_pose(self.link["arm_link_2"])
        u = rot[:, 0].copy()
        u[2] = 0.0
        if rot[2, 2] < 0.0:  # joint 2 past pi/2 (its limit is 1.5708): the x axis leans back,
            u = -u  # its horizontal part points behind the platform
        norm = np.linalg.norm(u)
        if norm < 1e-6:  # link 2 upright (joint 2 at its pi/2 limit; pybullet's ~1e-8 noise
            # would pick any direction, or 0/0): the platform's direction
            u = self.link_pose(self.link["arm_link_1"])[1][:, 0].copy()
            u[2] = 0.0
            norm = np.linalg.norm(u)
        return pos, u / norm

    def grip_forces(self) -> np.ndarray:
        """Contact-normal force on each finger from anything but the robot itself."""
        return np.array([self.sim.contact_normal_sum(self.uid, f, self.uid) for f in self.fingers])

    def _ir_frames(self) -> tuple[np.ndarray, np.ndarray]:
        """IR origins and directions (n, 3) in the base frame (fixed joints: read once)."""
        if self._ir is None:
            base, rot = self.link_pose(self.base_link)
            frames = [self.link_pose(link) for link in self.ir_links]
            self._ir = (np.array([rot.T @ (pos - base) for pos, _ in frames]),
                        np.array([rot.T @ r[:, 0] for _, r in frames]))
        return self._ir

    def ir_rays(self, max_range: float, inset: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Ray starts (``inset`` inside the hull; negative = outside) and ends of the IR rays."""
        origins, dirs = self._ir_frames()
        base, rot = self.link_pose(self.base_link)
        pos = base + origins @ rot.T
        d = dirs @ rot.T
        return pos - inset * d, pos + max_range * d

    # ----- exteroception: camera and IR (with the sensors' noise) ----------------------------
    def camera_frame(self, pitch: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Eye, forward and up vectors of the front camera (pitched about its y axis)."""
        pos, rot = self.link_pose(self.camera)
        fwd = np.cos(pitch) * rot[:, 0] - np.sin(pitch) * rot[:, 2]
        up = np.sin(pitch) * rot[:, 0] + np.cos(pitch) * rot[:, 2]
        return pos, fwd, up

    def camera_image(self, cam: Camera) -> tuple[RGBD, np.ndarray]:
        """One RGB-D frame of the front camera (pixel noise added) and the camera's eye."""
        eye, fwd, up = self.camera_frame(cam.pitch)
        frame = self.sim.rgbd(eye, eye + fwd, up, cam.width, cam.height, cam.fov)
        frame.rgb = self.noise.rgb(frame.rgb, self.noise_rng)
        return frame, eye

    def metric_depth(self, frame: RGBD) -> np.ndarray:
        """The frame's planar depth in metres, with depth noise."""
        return self.noise.depth(frame.metric_depth(), self.noise_rng)

    def ir_scan(self, max_range: float) -> tuple[np.ndarray, np.ndarray]:
        """Ranges (m, ``max_range`` = nothing) and body-frame angles of the IR sensors: every
        body a ray hits counts, the goal included; with IR noise."""
        outset = 0.005  # rays start just outside the hull (inside it they hit the base itself)
        starts, ends = self.ir_rays(max_range, -outset)
        hits = self.sim.ray_batch(starts, ends)
        span = max_range - outset
        ranges = np.array([max_range if uid < 0 else frac * span + outset for uid, frac in hits])
        return self.noise.ir(ranges, max_range, self.noise_rng), IR_ANGLES.copy()
