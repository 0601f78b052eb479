"""The find-pick-and-place scene: floor, coloured blocks on pedestals, obstacles, a container.

Built once from the task's ``bullet:`` section (``bullet.scene``, whose empty default is today's
scene; ``BulletSection.resolved_scene``) as named objects: :attr:`Scene.blocks` (by name, e.g.
``red_block`` on ``red_block_pedestal`` or the floor; today's ``block_<i>`` on ``pedestal_<i>``),
obstacles (``obstacle_<i>``) and :attr:`Scene.containers` (by name; today's one is
``container``), so a task asks for its objects by name (:meth:`Scene.inside`).
:meth:`Scene.reset` re-poses every body (the paper: "after failure ... the environment's state"
is reset), optionally jittered by the trial's random generator, so no ``resetSimulation`` is
needed.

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
    """A movable block: its body's name, colour, edge and what it starts on (``floor`` or
    its pedestal's body name)."""

    name: str
    colour: str
    support: str
    size: float = 0.04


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
    containers: np.ndarray  # (n_containers, 2)
    robot: np.ndarray  # (3,) x, y, yaw

    @property
    def container(self) -> np.ndarray:
        """The first (in today's scene: the only) container's place."""
        return self.containers[0]


class Scene:
    """All static and movable bodies of the task, created in ``sim`` and known by name."""

    def __init__(self, sim: Sim, cfg: BulletSection) -> None:
        self.sim, self.cfg = sim, cfg
        self.sites = sites = cfg.resolved_scene()
        sim.create_plane("floor", FLOOR)
        self.blocks: dict[str, Block] = {}
        for b in sites.blocks:
            support = b.support
            self.blocks[b.name] = Block(b.name, b.colour, support, b.size)
            ph, half = b.pedestal_height, b.size / 2
            if ph > 0:
                sim.create_box(support, (0.06, 0.06, ph / 2), (*b.position, ph / 2), PEDESTAL)
            sim.create_box(b.name, (half,) * 3, (*b.position, ph + half),
                           (*RGB[b.colour], 1.0), mass=cfg.block_mass, friction=1.0)
        for i, o in enumerate(sites.obstacles):
            sim.create_cylinder(f"obstacle_{i}", o.radius, o.height, (*o.position, o.height / 2),
                                OBSTACLE)
        self.containers: dict[str, Container] = {}
        for k in sites.containers:
            sim.create_open_box(k.name, (*k.position, 0.0), k.inner, k.wall, k.wall_height,
                                (*RGB[k.colour], 1.0))
            self.containers[k.name] = Container(k.name, k.colour, k.inner, k.wall_height)
        names = sites.block_names
        self.target_index = names.index(cfg.target_block) if cfg.target_block in names else 0
        self.half = sites.blocks[self.target_index].size / 2  # the target's half edge
        self.layout = self.nominal()

    @property
    def target(self) -> str:
        """The block of ``bullet.target_colour``: the single-target task's object."""
        return self.sites.blocks[self.target_index].name

    @property
    def target_support(self) -> str:
        return self.blocks[self.target].support

    def nominal(self) -> Layout:
        sites = self.sites
        return Layout(
            blocks=np.array([b.position for b in sites.blocks], dtype=np.float64).reshape(-1, 2),
            obstacles=np.array([o.position for o in sites.obstacles],
                               dtype=np.float64).reshape(-1, 2),
            containers=np.array([k.position for k in sites.containers],
                                dtype=np.float64).reshape(-1, 2),
            robot=np.array(self.cfg.robot_start, dtype=np.float64))

    def draw_layout(self, rng: np.random.Generator | None) -> Layout:
        """The nominal layout, randomised by ``rng`` if the task asks for it: the blocks at a
        fixed position swap their sites at random (``scene.shuffle``), then every position is
        jittered; a block with a region gets a uniform site in it (drawn last)."""
        lay = self.nominal()
        if rng is None or not self.cfg.randomise:
            return lay
        j = self.cfg.jitter
        fixed = [i for i, b in enumerate(self.sites.blocks) if b.region is None]
        if self.sites.shuffle:  # which colour on which box
            lay.blocks[fixed] = lay.blocks[fixed][rng.permutation(len(fixed))]
        lay.blocks[fixed] += rng.uniform(-j, j, (len(fixed), 2))
        lay.obstacles += rng.uniform(-j, j, lay.obstacles.shape)
        lay.containers += rng.uniform(-j, j, lay.containers.shape)
        lay.robot[:2] += rng.uniform(-j, j, 2)
        lay.robot[2] += rng.uniform(-self.cfg.yaw_jitter, self.cfg.yaw_jitter)
        for i, b in enumerate(self.sites.blocks):
            if b.region is not None:
                (x0, x1), (y0, y1) = b.region
                lay.blocks[i] = (rng.uniform(x0, x1), rng.uniform(y0, y1))
        return lay

    def reset(self, rng: np.random.Generator | None) -> Layout:
        """Re-pose every body to a (possibly jittered) layout; returns it."""
        lay = self.draw_layout(rng)
        sim = self.sim
        for i, b in enumerate(self.sites.blocks):
            x, y = lay.blocks[i]
            ph = b.pedestal_height
            if ph > 0:
                sim.move_base(self.blocks[b.name].support, (x, y, ph / 2))
            sim.set_base_pose(b.name, (x, y, ph + b.size / 2), 0.0)
        for i, o in enumerate(self.sites.obstacles):
            sim.move_base(f"obstacle_{i}", (*lay.obstacles[i], o.height / 2))
        for i, k in enumerate(self.sites.containers):
            sim.move_base(k.name, (*lay.containers[i], 0.0))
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
        centre = self.layout.containers[list(self.containers).index(container)]
        inside = np.all(np.abs(p[:2] - centre) < k.inner / 2)
        return bool(inside and p[2] < k.wall_height + self.blocks[block].size / 2)

    def target_in_container(self) -> bool:
        """Whether the target block rests inside the container (the task's goal check)."""
        return self.inside(self.target, CONTAINER)
