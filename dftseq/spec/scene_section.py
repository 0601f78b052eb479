"""``bullet.scene`` and ``bullet.deliver``: the physics scene's named objects and the goal.

A scene names its blocks and containers (``blocks: {red_block: {colour: red, ...}}``), so
behaviours can be bound to them (:mod:`dftseq.spec.binding`) and the goal can say which block
goes into which container, in which order (``bullet.deliver``). Absent or empty, every part
falls back to today's scene: the ``bullet.blocks`` list (named ``block_<i>``, on
``pedestal_<i>``), the one ``bullet.container`` (named ``container``) and ``bullet.obstacles``;
the goal falls back to the block of ``bullet.target_colour`` into the only container.

``BulletSection.resolved_scene`` gives the one normalised view of both spellings
(:class:`ResolvedScene`) that the physics scene (``dftseq.bullet.scene``) builds from.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal

from pydantic import Field, StrictBool, model_validator

from dftseq.spec.base import AsTuple, Positive, StrictModel

Colour = Literal["yellow", "red", "blue", "green", "orange", "cyan", "magenta"]
XY = Annotated[tuple[float, float], AsTuple]
Interval = Annotated[tuple[float, float], AsTuple]
ObjectName = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$")]
DEFAULT_CONTAINER = "container"  # the name of today's one container


class Region(StrictModel):
    """A rectangle on the floor; the block's site is drawn uniformly in it at every reset."""

    x: Interval = Field(description="[min, max] of x.")
    y: Interval = Field(description="[min, max] of y.")

    @property
    def centre(self) -> tuple[float, float]:
        return ((self.x[0] + self.x[1]) / 2, (self.y[0] + self.y[1]) / 2)

    @model_validator(mode="after")
    def _ordered(self) -> Region:
        for axis, (lo, hi) in (("x", self.x), ("y", self.y)):
            if lo > hi:
                raise ValueError(f"region {axis}: minimum {lo} is larger than maximum {hi}")
        return self


class SceneBlock(StrictModel):
    """A named coloured cube, on a pedestal or on the floor, at a pose or in a region."""

    colour: Colour = Field(description="Colour name; its hue is what the camera sees.")
    position: XY | None = Field(None, description="Site (x, y); give this or `region`.")
    region: Region | None = Field(None, description="`{x: [min, max], y: [min, max]}`: a "
                                  "uniform site at each reset (trial seed); give this or "
                                  "`position`.")
    size: Positive | None = Field(None, description="Edge of the cube (default bullet.block_size).")
    on: Literal["pedestal", "floor"] = Field("pedestal", description="What the block rests on.")
    pedestal_height: float = Field(
        0.10, gt=0.0, le=0.12, description="Height of the pedestal top (<= 0.12 m so the arm "
        "reaches); ignored on the floor.")

    @model_validator(mode="after")
    def _one_site(self) -> SceneBlock:
        if (self.position is None) == (self.region is None):
            raise ValueError("give exactly one of `position` and `region`")
        return self


class SceneContainer(StrictModel):
    """A named open box the blocks are deposited in."""

    position: XY = Field(description="Centre (x, y).")
    colour: Colour = Field("green", description="Colour by which the camera finds it.")
    inner: Positive = Field(0.22, description="Inner side length of the square opening.")
    wall_height: Positive = Field(0.13, description="Wall height: above every pedestal top.")
    wall: Positive = Field(0.015, description="Wall thickness.")


class SceneObstacle(StrictModel):
    """A cylinder the robot must avoid (seen by the IR sensors)."""

    position: XY = Field(description="Centre (x, y).")
    radius: Positive = Field(0.08, description="Radius.")
    height: Positive = Field(0.30, description="Height.")


class SceneSection(StrictModel):
    """Named blocks, named containers and obstacles; an empty part keeps today's."""

    blocks: dict[ObjectName, SceneBlock] = Field(
        default_factory=dict, description="Blocks by name (empty: bullet.blocks).")
    containers: dict[ObjectName, SceneContainer] = Field(
        default_factory=dict, description="Containers by name (empty: bullet.container, "
        "named 'container').")
    obstacles: list[SceneObstacle] | None = Field(
        None, description="Obstacles (absent: bullet.obstacles; [] for none).")
    shuffle: StrictBool = Field(
        True, description="With bullet.randomise: the blocks given a `position` swap their "
        "sites at every reset (which colour on which pedestal), as today's scene does.")


class Delivery(StrictModel):
    """One step of the goal: ``block`` rests inside ``into``."""

    block: ObjectName = Field(description="A block of the scene.")
    into: ObjectName = Field(DEFAULT_CONTAINER, description="A container of the scene.")


@dataclass(frozen=True)
class BlockSite:
    """A resolved block: where it starts and what it rests on (pedestal_height 0: floor)."""

    name: str
    colour: str
    position: tuple[float, float]  # the nominal site (a region's centre)
    region: tuple[tuple[float, float], tuple[float, float]] | None
    size: float
    pedestal_height: float  # 0.0 when it rests on the floor
    support: str  # the pedestal's body name, or "floor"


@dataclass(frozen=True)
class ContainerSite:
    name: str
    colour: str
    position: tuple[float, float]
    inner: float
    wall_height: float
    wall: float


@dataclass(frozen=True)
class ObstacleSite:
    position: tuple[float, float]
    radius: float
    height: float


@dataclass(frozen=True)
class ResolvedScene:
    """Every body of the scene, by name, in creation order."""

    blocks: tuple[BlockSite, ...]
    containers: tuple[ContainerSite, ...]
    obstacles: tuple[ObstacleSite, ...]
    shuffle: bool = True

    @property
    def block_names(self) -> list[str]:
        return [b.name for b in self.blocks]

    @property
    def container_names(self) -> list[str]:
        return [k.name for k in self.containers]

    def block(self, name: str) -> BlockSite:
        return next(b for b in self.blocks if b.name == name)

    def container(self, name: str) -> ContainerSite:
        return next(k for k in self.containers if k.name == name)

    def block_of_colour(self, colour: str) -> str | None:
        return next((b.name for b in self.blocks if b.colour == colour), None)


def scene_problems(scene: ResolvedScene) -> list[str]:
    """What makes a scene unusable for colour perception and lifting (empty if nothing)."""
    out = []
    colours = [b.colour for b in scene.blocks] + [k.colour for k in scene.containers]
    twice = sorted({c for c in colours if colours.count(c) > 1})
    if twice:
        out.append(f"colour {twice[0]!r} is used by more than one block or container; the "
                   "camera tells objects apart by colour")
    top = max((b.pedestal_height for b in scene.blocks), default=0.0)
    for k in scene.containers:
        if k.wall_height <= top:
            out.append(f"container {k.name!r}: wall_height {k.wall_height} must exceed the "
                       f"highest pedestal top ({top}): the block must be lifted")
    return out
