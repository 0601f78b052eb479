"""Motor dynamics and sensory CoS evidence of the seven elementary behaviours.

Each controller is started when its EB is tasked and ticked once per behaviour tick: it reads
the world's sensors, sets motor commands (through dynamics, never a script of poses) and returns
the sensory evidence (0..1) that drives its CoS node. Visual search's CoS comes from the
``search_cos`` field instead (the preshape over the central image columns).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np

from dftseq.worlds.bullet import dynamics as dyn
from dftseq.worlds.bullet.perception import column_bearing
from dftseq.worlds.bullet.robot import ARM_VELOCITY, FINGER_OPEN

if TYPE_CHECKING:
    from dftseq.worlds.bullet.world import BulletWorld

PLATFORM_X = 0.156  # joint-1 axis ahead of the base centre


class Controller(Protocol):
    """``start`` when the EB is tasked; ``tick`` sets the motors and returns the CoS evidence."""

    def start(self, w: BulletWorld) -> None: ...

    def tick(self, w: BulletWorld) -> float: ...


class VisualSearch:
    """Heading dynamics towards the perceived target; a default turning while nothing is seen."""

    def start(self, w: BulletWorld) -> None:
        self.direction = 1.0 if w.rng.random() < 0.5 else -1.0

    def tick(self, w: BulletWorld) -> float:
        m = w.cfg.motion
        prof = w.profile
        if prof.max() > 0.5:
            cols = np.arange(prof.size)
            col = float(np.sum(cols * prof) / np.sum(prof))
            bearing = column_bearing(col, prof.size, w.hfov)
            omega = float(np.clip(m.heading_gain * bearing, -m.omega_max, m.omega_max))
        else:
            omega = self.direction * m.search_omega
        w.bot.drive(0.0, 0.0, omega)
        return 0.0


class Approach:
    """Bring a body-fixed point onto a goal: heading attractor + speed dynamics + IR forcelets."""

    def __init__(self, deposit: bool) -> None:
        self.deposit = deposit

    def start(self, w: BulletWorld) -> None:
        if self.deposit:
            self.point = dyn.world_to_body(w.pose, w.bot.tcp_position())
        else:
            self.point = np.array([w.cfg.motion.grasp_distance, 0.0])

    def goal(self, w: BulletWorld) -> np.ndarray | None:
        if self.deposit:
            return w.scene.layout.container
        return None if w.target_estimate is None else w.target_estimate[:2]

    def tick(self, w: BulletWorld) -> float:
        m = w.cfg.motion
        goal = self.goal(w)
        if goal is None:
            w.bot.drive(0.0, 0.0, 0.0)
            return 0.0
        vx, vy, omega = dyn.approach_command(w.pose, self.point, goal, m.v_max, m.heading_gain,
                                             m.speed_distance)
        ranges, angles = w.ir_scan(deposit=self.deposit)
        omega += dyn.ir_forcelets(ranges, angles, m.ir_range, m.ir_strength, m.ir_decay,
                                  m.ir_sigma)
        w.bot.drive(vx, vy, float(np.clip(omega, -m.omega_max, m.omega_max)))
        err = np.linalg.norm(dyn.body_point_world(w.pose, self.point) - goal)
        return 1.0 if err < m.approach_tolerance else 0.0


class TargetArm:
    """Base of the arm EBs that act on the localised target: the base holds still, and there is
    no CoS evidence (nor motion) while the target is unknown."""

    def start(self, w: BulletWorld) -> None:
        pass

    def tick(self, w: BulletWorld) -> float:
        w.bot.drive(0.0, 0.0, 0.0)
        if w.target_estimate is None:
            return 0.0
        return self.act(w, w.target_estimate)

    def act(self, w: BulletWorld, target: np.ndarray) -> float:
        """Set the arm commands towards world point ``target``; return the CoS evidence."""
        raise NotImplementedError


class OrientArm(TargetArm):
    """Arm-platform attractor: joint 1 turns until base-gripper and base-target align."""

    def act(self, w: BulletWorld, target: np.ndarray) -> float:
        m = w.cfg.motion
        p = dyn.world_to_body(w.pose, target)
        err = float(dyn.wrap(np.arctan2(p[1], p[0] - PLATFORM_X) - w.arm_q[0]))
        w.bot.q_cmd[0] += dyn.platform_rate(err, m.arm_gain, ARM_VELOCITY) * w.tick_dt
        return 1.0 if abs(err) < m.orient_tolerance else 0.0


class Reach(TargetArm):
    """Resolved-rate reaching of joints 2-4: the TCP to just above the target, pointing down."""

    def act(self, w: BulletWorld, target: np.ndarray) -> float:
        m = w.cfg.motion
        goal = target + np.array([0.0, 0.0, m.reach_above])
        shoulder, rot = w.bot.link_pose(w.bot.link["arm_link_2"])
        u = rot[:, 0].copy()  # the arm plane's horizontal direction
        u[2] = 0.0
        u /= np.linalg.norm(u)
        tcp = w.bot.tcp_position()
        q = w.arm_q[1:]
        pitch = dyn.planar_fk(q)[2]
        err = np.array([(goal - shoulder) @ u - (tcp - shoulder) @ u,
                        (goal[2] - shoulder[2]) - (tcp[2] - shoulder[2]), np.pi - pitch])
        rates = dyn.dls_rates(q, err, m.reach_gain, m.reach_damping)
        w.bot.q_cmd[1:] += np.clip(rates, -ARM_VELOCITY, ARM_VELOCITY) * w.tick_dt
        return 1.0 if np.linalg.norm(goal - tcp) < m.reach_tolerance else 0.0


class Gripper:
    """Fingers driven to ``closed`` (0) or open (the joint limit) at limited speed and force.

    CoS evidence: closing, once the weaker finger's contact force passes the threshold;
    opening, once both fingers are at the limit.
    """

    def __init__(self, close: bool) -> None:
        self.close = close
        self.command = 0.0 if close else FINGER_OPEN

    def start(self, w: BulletWorld) -> None:
        w.bot.finger_cmd = self.command

    def tick(self, w: BulletWorld) -> float:
        w.bot.drive(0.0, 0.0, 0.0)
        w.bot.finger_cmd = self.command
        if self.close:
            return 1.0 if w.grip_forces.min() > w.cfg.motion.grip_threshold else 0.0
        return 1.0 if w.finger_q.min() >= FINGER_OPEN - 0.0005 else 0.0


def controllers() -> dict[str, Controller]:
    """A fresh controller for each known behaviour name."""
    return {
        "visual_search": VisualSearch(),
        "approach_target": Approach(deposit=False),
        "orient_arm": OrientArm(),
        "reach": Reach(),
        "close_gripper": Gripper(close=True),
        "approach_deposit": Approach(deposit=True),
        "open_gripper": Gripper(close=False),
    }


NEEDS_TARGET = {"approach_target", "orient_arm", "reach"}
