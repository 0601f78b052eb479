"""What the youBot is rewarded for and when an episode ends (panda-gym's ``Task``).

The task reads the stable states the world reports (:class:`~dftseq.bullet.attempt.Attempt`)
and the spec's reward section; it never moves a body. Its rules are the abstract world's
(hidden sequence progress, shaping per correct step, the final reward), with one addition of
physics: the episode ends when the goal check after the release EB holds - for
``pick_place_bullet`` the target block rests inside the container, asked of the
:class:`~dftseq.bullet.scene.Scene` (ground truth, read only here and by metrics and tests).
With ``bullet.deliver`` the goal is a list of (block, container) in order: an earlier delivery
is an ordinary correct step (shaping, if it is the sequence's next), the final reward comes
when the last one holds with every earlier one still in place, and a block in a container out
of that order ends the episode unrewarded (:meth:`Task.misplaced`).

A new task with other rules is a subclass that overrides :meth:`Task.deposited` (what counts
as done, asking the scene for its objects by name) and, if needed, :meth:`Task.outcome`.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from dftseq.bullet.attempt import Attempt
from dftseq.spec.arrays import step_rewards
from dftseq.spec.binding import RELEASE  # the kind whose CoS is followed by the goal check
from dftseq.spec.model import TaskSpec
from dftseq.worlds.abstract.dynamics import next_progress


class GoalScene(Protocol):
    """The ground truth a task may ask of the scene."""

    def target_in_container(self) -> bool: ...

    def inside(self, block: str, container: str) -> bool: ...


class Task:
    """Hidden progress, shaping and final reward of a trial; resets and episode ends."""

    release = RELEASE

    def __init__(self, spec: TaskSpec) -> None:
        self.sequence = np.array([spec.behaviours.index(n) for n in spec.sequence],
                                 dtype=np.int64)
        self.step_reward = step_rewards(spec)
        self.failure = len(spec.behaviours)  # the failure state (also the start state)
        self.ends_on_failure = spec.failure.ends_episode
        self.requires_sequence = spec.bullet.reward_requires_sequence
        self.settle_ticks = int(spec.bullet.settle_ticks)  # idle ticks before the goal check
        self.on_failure = spec.bullet.reset  # what a CoD puts back (resets.py)
        # bullet.deliver: (block, container) in the goal's order; empty: today's goal
        self.deliveries = tuple((d.block, d.into) for d in spec.bullet.deliver)
        sites = spec.bullet.resolved_scene()
        self.blocks, self.containers = sites.block_names, sites.container_names

    def deposited(self, scene: GoalScene) -> bool:
        """The goal check after the release EB's CoS: every delivery of ``bullet.deliver``
        holds; without one, the target inside the container (today's goal)."""
        if not self.deliveries:
            return scene.target_in_container()
        return all(scene.inside(b, c) for b, c in self.deliveries)

    def misplaced(self, scene: GoalScene) -> bool:
        """``bullet.deliver`` only: some block lies in a container out of the goal's order -
        in a container not its own, not in the goal at all, or before an earlier delivery is
        done. The physics cannot take it back, so the episode ends unrewarded."""
        if not self.deliveries:
            return False
        done = 0
        while done < len(self.deliveries) and scene.inside(*self.deliveries[done]):
            done += 1
        allowed = set(self.deliveries[:done])
        return any(scene.inside(b, c) and (b, c) not in allowed
                   for b in self.blocks for c in self.containers)

    def outcome(self, b: int, a: Attempt, progress: int) -> tuple[int, int, float, bool]:
        """(next state, next progress, reward, terminal) after attempt ``a`` of ``b``."""
        if not a.success:
            return self.failure, 0, 0.0, False
        new = int(next_progress(self.sequence, progress, b))
        if a.deposited:  # the world's verdict: the target is in the container (episode ends)
            rewarded = new == self.sequence.size or not self.requires_sequence
            return b, 0, float(self.step_reward[-1]) if rewarded else 0.0, True
        if a.misplaced:  # a block where the goal's order does not want it (episode ends)
            return b, 0, 0.0, True
        if new == self.sequence.size:  # sequence done but the object is not in the container
            return b, 0, 0.0, False
        reward = float(self.step_reward[new - 1]) if new > 0 else 0.0
        return b, new, reward, False

    def truncated(self, a: Attempt) -> bool:
        """Whether a failed attempt ends the learner's episode (``failure.ends_episode``)."""
        return self.ends_on_failure and not a.success

    def resets_after(self, a: Attempt, terminal: bool) -> bool:
        """Whether anything is put back after this attempt (:meth:`reset_after`)."""
        return self.reset_after(a, terminal) != "none"

    def reset_after(self, a: Attempt, terminal: bool) -> str:
        """What is put back after this attempt (:mod:`dftseq.bullet.resets`): the scene after
        a deposit (the episode is over); after a failure ``bullet.reset`` - the scene (the
        paper: the CoD resets the world), only the robot, or nothing."""
        if terminal:
            return "scene"
        return self.on_failure if not a.success else "none"
