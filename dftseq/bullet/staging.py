"""Staged situations for tests and calibration: put the robot where an EB would start.

Each function teleports the robot (the scene stays) and, where the situation implies it, sets
the visual-search CoS memory ("target found") as if the search had just succeeded.
"""

from __future__ import annotations

import numpy as np

from dftseq.bullet.world import BulletWorld


def remember_target(world: BulletWorld) -> None:
    """The target counts as found: CoS memory of visual search on, position localised."""
    world.arch.remember_target()
    world.target_estimate = world.scene.target_position()


def face_target(world: BulletWorld, offset: float = 0.0) -> None:
    """Turn the base in place towards the target (plus ``offset`` rad); arm at rest."""
    pose = world.bot.pose()
    d = world.scene.target_position()[:2] - pose[:2]
    yaw = float(np.arctan2(d[1], d[0]) + offset)
    world.bot.reset((pose[0], pose[1], yaw), np.array(world.cfg.motion.rest_arm))
    world.sim.step(4)
    world.sense()


def at_target(world: BulletWorld, oriented: bool) -> None:
    """Base at grasp distance in front of the target; arm platform at rest or towards it."""
    p = world.scene.target_position()[:2]
    pose = world.bot.pose()
    d = p - pose[:2]
    yaw = float(np.arctan2(d[1], d[0]))
    r = world.cfg.motion.grasp_distance
    base = p - r * np.array([np.cos(yaw), np.sin(yaw)])
    arm = np.array(world.cfg.motion.rest_arm)
    if oriented:
        arm[0] = 0.0
    world.bot.reset((base[0], base[1], yaw), arm)
    world.sim.step(4)
    world.sense()
    remember_target(world)
