"""The find-pick-and-place scene: floor, coloured blocks on pedestals, obstacles, a container.

Built once from the task's ``bullet:`` section (today's scene is its default) as named objects:
:attr:`Scene.blocks` (``block_<i>``, each on ``pedestal_<i>``), obstacles (``obstacle_<i>``) and
:attr:`Scene.containers` (``container``), so a task asks for its objects by name
(:meth:`Scene.inside`). :meth:`Scene.reset` re-poses every body (the paper: "after failure ...
the environment's state" is reset), optionally jittered by the trial's random generator, so no
``resetSimulation`` is needed.

Ground truth (``layout``, positions, body ids) is read only by the reset, by the task's goal
check (:meth:`Scene.target_in_container`), by perturbations, metrics and tests; the robot's
controllers perceive.
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass

import numpy as np

from dftseq.bullet.sim import Sim
from dftseq.spec.bullet_section import BulletSection

RGB = {
    "yellow": (0.95, 0.85, 0.05), "red": (0.85, 0.08, 0.08), "blue": (0.10, 0.20, 0.90),
    "green": (0.10, 0.75, 0.15), "orange": (0.95, 0.50, 0.05), "cyan": (0.05, 0.80, 0.85),
    "magenta": (0.85, 0.10, 0.80),
}
FLOOR = (0.55, 0.55, 0.52, 1.0)
PEDESTAL = (0.85, 0.85, 0.85, 1.0)
OBSTACLE = (0.25, 0.25, 0.27, 1.0)
CONTAINER = "container"  # the name of the scene's one container


def hue_of(colour: str) -> float:
    """Hue in [0, 1) of a named colour."""
    return colorsys.rgb_to_hsv(*RGB[colour])[0]


@dataclass(frozen=True)
class Block:
    """A movable block: its body's name, colour and the pedestal it starts on."""

    name: str
    colour: str
    support: str


@dataclass(frozen=True)
class Container:
    """A static open box: its body's name, colour, inner width and wall height (m)."""

    name: str
    colour: str
    inner: float
    wall_height: float


@dataclass
class Layout:
    """Where things are after a reset (x, y on the floor)."""

    blocks: np.ndarray  # (n_blocks, 2)
    obstacles: np.ndarray  # (n_obstacles, 2)
    container: np.ndarray  # (2,)
    robot: np.ndarray  # (3,) x, y, yaw


class Scene:
    """All static and movable bodies of the task, created in ``sim`` and known by name."""

    def __init__(self, sim: Sim, cfg: BulletSection) -> None:
        self.sim, self.cfg = sim, cfg
        self.half = cfg.block_size / 2
        sim.create_plane("floor", FLOOR)
        self.blocks: dict[str, Block] = {}
        for i, b in enumerate(cfg.blocks):
            self.blocks[f"block_{i}"] = Block(f"block_{i}", b.colour, f"pedestal_{i}")
            ph = b.pedestal_height
            sim.create_box(f"pedestal_{i}", (0.06, 0.06, ph / 2), (*b.position, ph / 2), PEDESTAL)
            sim.create_box(f"block_{i}", (self.half,) * 3, (*b.position, ph + self.half),
                           (*RGB[b.colour], 1.0), mass=cfg.block_mass, friction=1.0)
        for i, o in enumerate(cfg.obstacles):
            sim.create_cylinder(f"obstacle_{i}", o.radius, o.height, (*o.position, o.height / 2),
                                OBSTACLE)
        k = cfg.container
        sim.create_open_box(CONTAINER, (*k.position, 0.0), k.inner, k.wall, k.wall_height,
                            (*RGB[k.colour], 1.0))
        self.containers = {CONTAINER: Container(CONTAINER, k.colour, k.inner, k.wall_height)}
        self.target_index = [b.colour for b in cfg.blocks].index(cfg.target_colour)
        self.layout = self.nominal()

    @property
    def target(self) -> str:
        """The block of ``bullet.target_colour``: the single-target task's object."""
        return f"block_{self.target_index}"

    @property
    def target_support(self) -> str:
        return self.blocks[self.target].support

    def nominal(self) -> Layout:
        cfg = self.cfg
        return Layout(
            blocks=np.array([b.position for b in cfg.blocks], dtype=np.float64).reshape(-1, 2),
            obstacles=np.array([o.position for o in cfg.obstacles],
                               dtype=np.float64).reshape(-1, 2),
            container=np.array(cfg.container.position, dtype=np.float64),
            robot=np.array(cfg.robot_start, dtype=np.float64))

    def draw_layout(self, rng: np.random.Generator | None) -> Layout:
        """The nominal layout, randomised by ``rng`` if the task asks for it: the blocks swap
        their sites at random, then every position is jittered."""
        lay = self.nominal()
        if rng is None or not self.cfg.randomise:
            return lay
        j = self.cfg.jitter
        lay.blocks = lay.blocks[rng.permutation(len(lay.blocks))]  # which colour on which box
        lay.blocks += rng.uniform(-j, j, lay.blocks.shape)
        lay.obstacles += rng.uniform(-j, j, lay.obstacles.shape)
        lay.container += rng.uniform(-j, j, 2)
        lay.robot[:2] += rng.uniform(-j, j, 2)
        lay.robot[2] += rng.uniform(-self.cfg.yaw_jitter, self.cfg.yaw_jitter)
        return lay

    def reset(self, rng: np.random.Generator | None) -> Layout:
        """Re-pose every body to a (possibly jittered) layout; returns it."""
        lay = self.draw_layout(rng)
        sim = self.sim
        for i, b in enumerate(self.cfg.blocks):
            x, y = lay.blocks[i]
            sim.move_base(f"pedestal_{i}", (x, y, b.pedestal_height / 2))
            sim.set_base_pose(f"block_{i}", (x, y, b.pedestal_height + self.half), 0.0)
        for i, o in enumerate(self.cfg.obstacles):
            sim.move_base(f"obstacle_{i}", (*lay.obstacles[i], o.height / 2))
        sim.move_base(CONTAINER, (*lay.container, 0.0))
        self.layout = lay
        return lay

    # ----- ground truth: for reset, the task's goal, perturbations, metrics and tests ----------
    def position(self, name: str) -> np.ndarray:
        """World position of body ``name``'s base."""
        return self.sim.base_position(name)

    def target_position(self) -> np.ndarray:
        return self.position(self.target)

    def inside(self, block: str, container: str) -> bool:
        """Whether ``block`` rests inside ``container``'s opening, below its rim."""
        p = self.position(block)
        k = self.containers[container]
        centre = self.layout.container  # the one container's place after the reset
        inside = np.all(np.abs(p[:2] - centre) < k.inner / 2)
        return bool(inside and p[2] < k.wall_height + self.half)

    def target_in_container(self) -> bool:
        """Whether the target block rests inside the container (the task's goal check)."""
        return self.inside(self.target, CONTAINER)
