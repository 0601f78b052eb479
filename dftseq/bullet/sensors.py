"""The youBot's sensor model: the IR rays' geometry and the sensors' Gaussian noise.

Pure numpy. The robot (:class:`~dftseq.bullet.robot.YouBot`) reads camera, depth and IR through
pybullet and adds this noise; the colour processing lives in :mod:`perception`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
