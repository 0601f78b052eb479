"""Gymnasium adapter for the abstract behaviour world (optional extra ``dftseq[gym]``).

The environment's id is ``dftseq/BehaviourSequence-v0``; importing this module registers it,
and so does the ``gymnasium.envs`` entry point ``dftseq`` (``register_envs``)::

    import gymnasium, dftseq.worlds.abstract.gym_env
    env = gymnasium.make("dftseq/BehaviourSequence-v0")          # examples.pick_place()
    env = gymnasium.make("dftseq/BehaviourSequence-v0", task="pick_place_high_failure")
    env = gymnasium.make("dftseq/BehaviourSequence-v0", world=my_world_model)
    envs = gymnasium.make_vec("dftseq/BehaviourSequence-v0", num_envs=8)
    env = gymnasium.make("dftseq.worlds.abstract.gym_env:dftseq/BehaviourSequence-v0")  # one go

(Gymnasium 0.26-0.29 import ``gymnasium.envs`` entry points by themselves; Gymnasium 1.x no
longer loads plugins, so there the import, or the ``module:id`` form, registers it.)

Spaces. Observation: the last stable state, ``Discrete(B + 1)``: the CoS of behaviour b is
b, the failure (start) state is B. Action: the behaviour to attempt, ``Discrete(B)``. The
hidden sequence progress is not observed (the paper's POMDP). For the bundled pick_place
B = 7 (observations 0..7, actions 0..6, in the task's ``behaviours`` order).

Episodes. ``terminated`` = the rewarding sequence was completed (the observation is then the
goal CoS; call ``reset``); ``truncated`` = a failure ended the episode, only if the world sets
``failure_ends_episode`` (by default failures lead to F and the episode goes on), or, through
``gymnasium.make``'s TimeLimit, ``MAX_EPISODE_STEPS`` (200) attempts were made without
completing the sequence (``make(..., max_episode_steps=N)`` changes it).
Reward: the task's shaping and final rewards. ``info``: ``failed`` (bool), ``outcome``
("success" | "timer" | "precondition"), ``duration`` (time steps of this attempt) and
``time_steps`` (cumulative).

The dynamics are the compiled ``dynamics.attempt`` (one implementation), driven by a
xoshiro256** state drawn from ``self.np_random`` at each reset.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from dftseq.errors import UserError
from dftseq.worlds.abstract import dynamics
from dftseq.worlds.abstract.model import WorldModel

ENV_ID = "dftseq/BehaviourSequence-v0"
MAX_EPISODE_STEPS = 200  # attempts before TimeLimit truncates an episode


def from_task(path: str) -> WorldModel:
    """The WorldModel of a task file (needs the spec layer, ``dftseq.spec``)."""
    from dftseq.build import world_model
    from dftseq.spec import load_task

    spec = load_task(path).spec
    if spec.world != "abstract":
        raise UserError(f"{path}: world is {spec.world!r}; the Gymnasium adapter needs "
                        "world: abstract")
    return world_model(spec)


class BehaviourSequenceEnv(gym.Env):
    """One trial of the abstract world as a Gymnasium environment."""

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, world: WorldModel | None = None, task: str | None = None) -> None:
        """The given world, the world of a task (file or bundled name), or pick_place()."""
        if world is not None and task is not None:
            raise UserError("give the Gymnasium environment a world or a task, not both")
        if task is not None:
            world = from_task(task)
        if world is None:
            from dftseq.worlds.abstract.examples import pick_place

            world = pick_place()
        self.world = world
        self.observation_space = spaces.Discrete(world.n_states)
        self.action_space = spaces.Discrete(world.n_behaviours)
        self._arrays = dynamics.world_arrays(world)
        self._rng = np.zeros(4, dtype=np.uint64)
        self._state = world.failure_state
        self._progress = 0
        self._time = 0
        self._needs_reset = True

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[int, dict[str, Any]]:
        """Start in the failure state; a ``seed`` reseeds the attempt outcomes."""
        super().reset(seed=seed)
        self._rng[:] = self.np_random.bit_generator.random_raw(4)
        if not self._rng.any():
            self._rng[0] = 1
        self._state, self._progress, self._time = self.world.failure_state, 0, 0
        self._needs_reset = False
        return int(self._state), {"time_steps": 0}

    def step(self, action: int) -> tuple[int, float, bool, bool, dict[str, Any]]:
        """Attempt behaviour ``action`` from the current stable state (see the module doc)."""
        if self._needs_reset:
            raise RuntimeError("call reset() before step() (and after an episode ends)")
        b = int(action)
        if not self.action_space.contains(b):
            raise ValueError(f"action {action!r} not in {self.action_space}")
        s2, prog, reward, duration, outcome, terminal = dynamics.attempt(
            *self._arrays, self._rng, self._state, self._progress, b
        )
        failed = outcome != dynamics.SUCCESS
        truncated = bool(failed and self.world.failure_ends_episode)
        self._state, self._progress = int(s2), int(prog)
        self._time += int(duration)
        self._needs_reset = bool(terminal or truncated)
        info = {
            "failed": bool(failed),
            "outcome": dynamics.OUTCOME_NAMES[int(outcome)],
            "duration": int(duration),
            "time_steps": self._time,
        }
        return int(s2), float(reward), bool(terminal), truncated, info


def register_envs() -> None:
    """Register ``dftseq/BehaviourSequence-v0`` (once); the ``gymnasium.envs`` entry point."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point=BehaviourSequenceEnv,
                     max_episode_steps=MAX_EPISODE_STEPS)


register_envs()
