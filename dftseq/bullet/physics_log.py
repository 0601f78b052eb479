"""Record the calls that change a pybullet world, and replay them as physics alone.

The speed benchmark divides the full loop's real-time factor by the physics engine's on the
same work (issue 19 item 8). A standing robot is cheaper to simulate than one that drives,
reaches and holds a block, so :class:`PhysicsLog` records every state-changing call of an
episode (motor commands, resets, dynamics changes, ``stepSimulation``) and
:func:`replay` issues exactly those calls to a freshly built world: the same contacts and
the same trajectory (pybullet is deterministic; :func:`joint_state` checks it), with no
camera, DFT or control code in between.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dftseq.bullet.sim import Sim

#: pybullet functions that change the world's state (all others only read it)
MUTATING_PREFIXES = ("set", "reset", "apply", "change", "create", "remove", "step",
                     "load")

Call = tuple[str, tuple, dict]


@dataclass
class PhysicsLog:
    """The state-changing calls made through one :class:`Sim`'s client, in order."""

    calls: list[Call] = field(default_factory=list)

    @property
    def steps(self) -> int:
        return sum(1 for name, _, _ in self.calls if name == "stepSimulation")


class _RecordingClient:
    """Passes every call on to ``client``; logs the state-changing ones in ``log``."""

    def __init__(self, client: object, log: PhysicsLog) -> None:
        self._client = client
        self._log = log

    def __getattr__(self, name: str) -> object:
        attribute = getattr(self._client, name)
        if not (callable(attribute) and name.startswith(MUTATING_PREFIXES)):
            return attribute
        calls = self._log.calls

        def recorded(*args: object, **kwargs: object) -> object:
            calls.append((name, args, kwargs))
            return attribute(*args, **kwargs)

        return recorded


def record(sim: Sim) -> PhysicsLog:
    """Log, from now on, every state-changing call made through ``sim.client``."""
    log = PhysicsLog()
    sim.client = _RecordingClient(sim.client, log)
    return log


def stop_recording(sim: Sim) -> None:
    if isinstance(sim.client, _RecordingClient):
        sim.client = sim.client._client


def replay(sim: Sim, log: PhysicsLog) -> None:
    """Issue ``log``'s calls, in order, to ``sim`` (a world built as the recorded one was)."""
    c = sim.client
    for name, args, kwargs in log.calls:
        getattr(c, name)(*args, **kwargs)


def joint_state(sim: Sim, uid: int) -> np.ndarray:
    """Positions and velocities of every joint of body ``uid`` (the replay check)."""
    c = sim.client
    states = c.getJointStates(uid, list(range(c.getNumJoints(uid))))
    return np.array([(s[0], s[1]) for s in states], dtype=np.float64)
