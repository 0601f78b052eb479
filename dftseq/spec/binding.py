"""Behaviours bound to objects: what a bound EB is, how it is written and how it is named.

An entry of ``behaviours:`` is either a plain name or a one-key mapping from an EB *kind* to
its arguments::

    behaviours:
      - visual_search                         # plain: a kind, acting on bullet.target_colour
      - approach_target: {target: red_block}  # bound: named approach_target_red_block
      - approach_deposit: {target: red_block, container: bin, name: carry_red}

**Naming.** A bound EB is called ``<kind>_<target>`` (``approach_target_red_block``) unless
its ``name:`` says otherwise; the name is an ordinary behaviour name, so ``sequence``,
``preconditions``, ``--set`` key paths, the learner's tables, the HDF5 logs, the plots and
``dftseq show`` use it unchanged. A plain name in the physics world is one of the seven kinds
and acts on the block of ``bullet.target_colour`` and the only container: today's task.

In the abstract world a name is just a name (bound entries are named the same way, their
arguments are checked but mean nothing there).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

from pydantic import Field

from dftseq.spec.base import StrictModel
from dftseq.spec.bullet_section import BulletSection

Name = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$")]

#: the physics world's EB kinds, in sequence order, and the arguments each accepts
KINDS: dict[str, tuple[str, ...]] = {
    "visual_search": ("target",),
    "approach_target": ("target",),
    "orient_arm": ("target",),
    "reach": ("target",),
    "close_gripper": ("target",),
    "approach_deposit": ("target", "container"),
    "open_gripper": ("target", "container"),
}
SEARCH = "visual_search"
NEEDS_SEARCH = ("approach_target", "orient_arm", "reach")  # need their target found first
RELEASE = "open_gripper"  # its CoS is followed by the goal check


class BindArgs(StrictModel):
    """Arguments of a bound behaviour."""

    target: Name | None = Field(None, description="The block it acts on (a name in "
                                "bullet.scene.blocks; default: the block of target_colour).")
    container: Name | None = Field(None, description="approach_deposit, open_gripper: the "
                                   "container (default: the scene's only container).")
    name: Name | None = Field(None, description="Its behaviour name (default <kind>_<target>).")


BoundEntry = Annotated[dict[Name, BindArgs], Field(min_length=1, max_length=1)]


def entry_name(entry: str | dict[str, BindArgs]) -> str:
    """The behaviour name of one ``behaviours:`` entry (see the module's naming rule)."""
    if isinstance(entry, str):
        return entry
    (kind, args), = entry.items()
    if args.name:
        return args.name
    return f"{kind}_{args.target}" if args.target else kind


def entry_kind(entry: str | dict[str, BindArgs]) -> tuple[str, BindArgs]:
    """The kind and the arguments of an entry (a plain name is its own kind, no arguments)."""
    if isinstance(entry, str):
        return entry, BindArgs()
    (kind, args), = entry.items()
    return kind, args


@dataclass(frozen=True)
class Binding:
    """A behaviour of the physics world: its name, kind and the objects it acts on."""

    name: str
    kind: str
    target: str  # a block of the scene
    container: str  # a container of the scene (the deposit kinds; else the default one)

    @property
    def label(self) -> str:
        """For display: ``kind[target]`` or ``kind[target -> container]``."""
        if self.kind in ("approach_deposit", "open_gripper"):
            return f"{self.kind}[{self.target} -> {self.container}]"
        return f"{self.kind}[{self.target}]"


def resolve_bindings(entries: list[str | dict[str, BindArgs]],
                     cfg: BulletSection) -> tuple[Binding, ...]:
    """The :class:`Binding` of every entry, defaults filled in from the scene: the target is the
    block of ``target_colour``, the container the scene's first (for a valid task: only) one.

    Call it on a validated spec (unknown kinds and objects are the spec's semantic errors)."""
    scene = cfg.resolved_scene()
    default_target = scene.block_of_colour(cfg.target_colour) or ""
    default_container = scene.containers[0].name
    out = []
    for entry in entries:
        kind, args = entry_kind(entry)
        out.append(Binding(entry_name(entry), kind, args.target or default_target,
                           args.container or default_container))
    return tuple(out)
