"""The youBot's sensors: front RGB-D camera, IR range rays, grip force, odometry.

Thin wrappers over :class:`Sim` and :class:`YouBot` that return plain numpy arrays; the colour
processing itself lives in :mod:`perception` (no pybullet there).
"""

from __future__ import annotations

import numpy as np

from dftseq.spec.bullet_section import Camera
from dftseq.worlds.bullet.robot import YouBot
from dftseq.worlds.bullet.sim import Sim

# body-frame directions of the IR rays ir_0..ir_7 (robots/youbot.urdf)
IR_ANGLES = np.array([0.0, 0.7854, 1.5708, 2.3562, 3.1416, -2.3562, -1.5708, -0.7854])


def camera_frame(bot: YouBot, pitch: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eye, forward and up vectors of the front camera (pitched about its y axis)."""
    pos, rot = bot.link_pose(bot.camera)
    fwd = np.cos(pitch) * rot[:, 0] - np.sin(pitch) * rot[:, 2]
    up = np.sin(pitch) * rot[:, 0] + np.cos(pitch) * rot[:, 2]
    return pos, fwd, up


def camera_image(sim: Sim, bot: YouBot, cam: Camera) -> tuple[np.ndarray, np.ndarray]:
    """RGB (h, w, 3) and linear depth (h, w) from the front camera."""
    eye, fwd, up = camera_frame(bot, cam.pitch)
    return sim.render(eye, eye + fwd, up, cam.width, cam.height, cam.fov)


def ir_scan(sim: Sim, bot: YouBot, max_range: float,
            ignore: set[int]) -> tuple[np.ndarray, np.ndarray]:
    """Ranges (m, ``max_range`` = nothing) and body-frame angles of the IR sensors.

    Hits on bodies in ``ignore`` (the goal and its support) count as free space.
    """
    outset = 0.005  # rays start just outside the hull (inside it they hit the base itself)
    starts, ends = bot.ir_rays(max_range, -outset)
    hits = sim.ray_batch(starts, ends)
    span = max_range - outset
    ranges = np.array([max_range if (uid < 0 or uid in ignore) else frac * span + outset
                       for uid, frac in hits])
    return ranges, IR_ANGLES.copy()

