"""The youBot's sensors: front RGB-D camera, IR range rays, grip force, odometry.

Thin wrappers over :class:`Sim` and :class:`YouBot` that return plain numpy arrays; the colour
processing itself lives in :mod:`perception` (no pybullet there).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dftseq.bullet.localise import RGBD
from dftseq.bullet.robot import YouBot
from dftseq.bullet.sim import Sim
from dftseq.spec.bullet_section import Camera

# body-frame directions and origins of the IR rays ir_0..ir_7 (robots/youbot.urdf)
IR_ANGLES = np.array([0.0, 0.7854, 1.5708, 2.3562, 3.1416, -2.3562, -1.5708, -0.7854])
IR_ORIGINS = np.array([[0.28, 0.0], [0.28, 0.17], [0.0, 0.17], [-0.28, 0.17], [-0.28, 0.0],
                       [-0.28, -0.17], [0.0, -0.17], [0.28, -0.17]])


@dataclass
class SensorNoise:
    """Gaussian noise on the robot's sensors (all zero = noiseless, the default).

    ``pixel_std`` in 0-255 units on each RGB channel, ``depth_std`` in metres on the metric
    depth, ``ir_std`` in metres on each IR range. Drawn from the world's own seeded stream.
    """

    pixel_std: float = 0.0
    depth_std: float = 0.0
    ir_std: float = 0.0

    def rgb(self, img: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        if self.pixel_std <= 0:
            return img
        noisy = img.astype(np.float64) + rng.normal(0.0, self.pixel_std, img.shape)
        return np.clip(np.rint(noisy), 0, 255).astype(np.uint8)

    def depth(self, z: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        if self.depth_std <= 0:
            return z
        return np.maximum(z + rng.normal(0.0, self.depth_std, z.shape), 0.0)

    def ir(self, ranges: np.ndarray, max_range: float, rng: np.random.Generator) -> np.ndarray:
        if self.ir_std <= 0:
            return ranges
        return np.clip(ranges + rng.normal(0.0, self.ir_std, ranges.shape), 0.0, max_range)


def camera_frame(bot: YouBot, pitch: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eye, forward and up vectors of the front camera (pitched about its y axis)."""
    pos, rot = bot.link_pose(bot.camera)
    fwd = np.cos(pitch) * rot[:, 0] - np.sin(pitch) * rot[:, 2]
    up = np.sin(pitch) * rot[:, 0] + np.cos(pitch) * rot[:, 2]
    return pos, fwd, up


def camera_image(sim: Sim, bot: YouBot, cam: Camera) -> tuple[RGBD, np.ndarray]:
    """One RGB-D frame of the front camera and the camera's eye position."""
    eye, fwd, up = camera_frame(bot, cam.pitch)
    return sim.rgbd(eye, eye + fwd, up, cam.width, cam.height, cam.fov), eye


def ir_scan(sim: Sim, bot: YouBot, max_range: float) -> tuple[np.ndarray, np.ndarray]:
    """Ranges (m, ``max_range`` = nothing) and body-frame angles of the IR sensors: every
    body a ray hits counts, the goal included."""
    outset = 0.005  # rays start just outside the hull (inside it they hit the base itself)
    starts, ends = bot.ir_rays(max_range, -outset)
    hits = sim.ray_batch(starts, ends)
    span = max_range - outset
    ranges = np.array([max_range if uid < 0 else frac * span + outset for uid, frac in hits])
    return ranges, IR_ANGLES.copy()

