"""Perturbations of ``dftseq evaluate``: the environment acts on the scene while the robot works.

Each perturbation is a per-tick observer ``f(world)`` (``world.observers``) that acts once per
episode at a random tick of the EB it targets; the robot learns of it only through its sensors.
The environment may move ground truth (the scene's bodies), the controllers may not:

* ``push``: while approach target runs, its block and its pedestal slide 10-20 cm
  sideways or away from the robot (never onto another body);
* ``drop``: while approach deposit runs (transport), the block is pulled out of the fingers
  and put on the floor beside the robot;
* ``noise``: camera pixel, depth and IR noise for the whole episode (``world.sensor_noise``).

``all`` applies the three together. Every action is logged as a :class:`Perturbed` record.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dftseq.errors import UserError
from dftseq.spec.model import TaskSpec

KINDS = ("push", "drop", "noise")
CHOICES = ("none", *KINDS, "all")
PUSH_RANGE = (0.10, 0.20)  # m
PUSH_DELAY = (6, 24)  # ticks into approach target (30 Hz) before the push
DROP_DELAY = (4, 16)  # ticks into approach deposit before the block is pulled out
PUSH_CLEARANCE = 0.22  # m between the pushed pedestal and any other body's centre
DROP_RADIUS = 0.55  # m from the base centre where the pulled-out block lands
HELD_DISTANCE = 0.06  # m from the TCP within which the block counts as carried
FLOOR = "floor"  # the support of a block without pedestal (scene.py)
NOISE = {"pixel_std": 12.0, "depth_std": 0.01, "ir_std": 0.02}  # grey levels, m, m


@dataclass(frozen=True)
class ActedOn:
    """What an EB acts on, for the perturbations: its kind, block, the block's support and
    the block's index in the scene (``spec/binding.py``)."""

    kind: str
    block: str
    support: str
    index: int


def acted_on(spec: TaskSpec) -> dict[str, ActedOn]:
    """Every behaviour's :class:`ActedOn`, by name (plain behaviours: the target block)."""
    scene = spec.bullet.resolved_scene()
    names = scene.block_names
    return {b.name: ActedOn(b.kind, b.target, scene.block(b.target).support,
                            names.index(b.target)) for b in spec.bindings()}


@dataclass(frozen=True)
class Perturbed:
    """One action of the environment: kind, world tick and displacement (m)."""

    kind: str
    tick: int
    dx: float
    dy: float


def kinds_of(perturb: str) -> tuple[str, ...]:
    """The perturbation kinds of a ``--perturb`` value (``UserError`` if unknown)."""
    if perturb not in CHOICES:
        raise UserError(f"--perturb {perturb!r}: unknown perturbation",
                        hint=f"choose one of: {', '.join(CHOICES)}")
    if perturb == "none":
        return ()
    return KINDS if perturb == "all" else (perturb,)


def noise_available() -> bool:
    """Whether this youBot world has sensor noise (``sensors.SensorNoise``)."""
    from dftseq.bullet import sensors

    return hasattr(sensors, "SensorNoise")


class Once:
    """Acts once, ``delay`` ticks after an EB of kind ``during`` became active (counted over
    all its attempts in the episode). ``objects`` (:func:`acted_on`) says which behaviours
    are of that kind and which block each acts on; without it the EB named ``during`` and the
    scene's target."""

    kind = ""
    during = ""

    def __init__(self, rng: np.random.Generator, delay: Sequence[int],
                 log: list[Perturbed], objects: dict[str, ActedOn] | None = None) -> None:
        self.rng = rng
        self.delay = int(rng.integers(delay[0], delay[1] + 1))
        self.log = log
        self.ticks = 0
        self.done = False
        self.objects = objects
        self.names = {self.during} if objects is None else {
            n for n, o in objects.items() if o.kind == self.during}

    def target(self, world) -> tuple[str, str, int]:
        """(block, its support, its index in the scene) of the active EB."""
        o = None if self.objects is None else self.objects.get(world.active)
        if o is None:
            return world.scene.target, world.scene.target_support, world.scene.target_index
        return o.block, o.support, o.index

    def __call__(self, world) -> None:
        if self.done or world.active not in self.names:
            return
        self.ticks += 1
        if self.ticks >= self.delay and self.ready(world):
            self.done = True
            dxy = self.act(world)
            if dxy is not None:
                self.log.append(Perturbed(self.kind, int(world.ticks), *map(float, dxy)))

    def ready(self, world) -> bool:
        return True

    def act(self, world) -> np.ndarray | None:
        raise NotImplementedError


class Push(Once):
    """Slide the target and its pedestal 10-20 cm, sideways or away from the robot."""

    kind, during = "push", "approach_target"

    def act(self, world) -> np.ndarray | None:
        sim = world.scene.sim
        block, support, index = self.target(world)
        here = sim.base_position(block if support == FLOOR else support)[:2]
        robot = world.bot.pose()[:2]
        towards_robot = np.arctan2(*(robot - here)[::-1])
        others = obstacles_xy(world, index)
        for _ in range(20):
            side = self.rng.choice((-1.0, 1.0))
            angle = towards_robot + side * self.rng.uniform(np.pi / 3, np.pi)
            dist = self.rng.uniform(*PUSH_RANGE)
            d = dist * np.array([np.cos(angle), np.sin(angle)])
            if not others.size or np.min(np.linalg.norm(others - (here + d), axis=1)) \
                    > PUSH_CLEARANCE:
                if support != FLOOR:  # a block on the floor slides alone
                    shift(sim, support, d)
                shift(sim, block, d)
                return d
        return None  # no free place nearby: no push this episode


class Drop(Once):
    """Pull the block out of the fingers onto the floor beside the robot."""

    kind, during = "drop", "approach_deposit"

    def ready(self, world) -> bool:
        """Only a block that is carried can be pulled out (else wait for the next transport)."""
        block, support, _ = self.target(world)
        return held(world, block, support)

    def act(self, world) -> np.ndarray | None:
        scene = world.scene
        sim = scene.sim
        name = self.target(world)[0]
        block = sim.base_position(name)
        base = world.bot.pose()[:2]
        out = block[:2] - base
        norm = float(np.linalg.norm(out))
        out = out / norm if norm > 1e-6 else np.array([1.0, 0.0])
        place = base + DROP_RADIUS * out
        sim.move_base(name, (place[0], place[1], scene.half + 0.002))
        return place - block[:2]


def held(world, block_name: str | None = None, support_name: str | None = None) -> bool:
    """Whether the block (default: the scene's target) is in the gripper (ground truth: near
    the TCP and off its support, lifted or carried away)."""
    scene, sim = world.scene, world.scene.sim
    block = sim.base_position(block_name or scene.target)
    support = sim.base_position(support_name or scene.target_support)
    near = np.linalg.norm(block - world.bot.tcp_position()) < HELD_DISTANCE
    lifted = block[2] > 2 * support[2] + scene.half + 0.005
    moved = np.linalg.norm(block[:2] - support[:2]) > 0.03
    return bool(near and (lifted or moved))


def obstacles_xy(world, index: int | None = None) -> np.ndarray:
    """Floor positions of every body but block ``index`` (default: the target) and its
    pedestal (ground truth)."""
    lay = world.scene.layout
    skip = world.scene.target_index if index is None else index
    blocks = np.delete(np.asarray(lay.blocks).reshape(-1, 2), skip, axis=0)
    return np.vstack([blocks, np.asarray(lay.obstacles).reshape(-1, 2),
                      np.asarray(lay.container).reshape(1, 2)])


def shift(sim, name: str, d: np.ndarray) -> None:
    """Move body ``name`` by ``d`` on the floor, keeping its height and orientation."""
    p = sim.base_position(name)
    sim.move_base(name, (p[0] + d[0], p[1] + d[1], p[2]))


def set_noise(world, on: bool) -> None:
    """Switch the camera, depth and IR noise of ``world`` on (``NOISE``) or off."""
    from dftseq.bullet import sensors

    world.sensor_noise = sensors.SensorNoise(**NOISE) if on else sensors.SensorNoise()


def attach(world, kinds: Sequence[str], rng: np.random.Generator,
           log: list[Perturbed], objects: dict[str, ActedOn] | None = None) -> list:
    """Switch noise on and add the push/drop observers of ``kinds`` to ``world`` (acting on
    the blocks ``objects`` names, :func:`acted_on`); returns the observers added (remove
    them with :func:`detach`)."""
    if "noise" in kinds:
        if not noise_available():
            raise UserError("this youBot world has no sensor noise (sensors.SensorNoise)",
                            hint="perturb with push or drop")
        set_noise(world, True)
        log.append(Perturbed("noise", int(world.ticks), 0.0, 0.0))
    added: list = []
    if "push" in kinds:
        added.append(Push(rng, PUSH_DELAY, log, objects))
    if "drop" in kinds:
        added.append(Drop(rng, DROP_DELAY, log, objects))
    world.observers.extend(added)
    return added


def detach(world, observers: list) -> None:
    for obs in observers:
        world.observers.remove(obs)
