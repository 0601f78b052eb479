"""Calibration: how often each behaviour succeeds from each stable state, measured in physics.

For every stable state s (the failure state = a freshly reset scene; the CoS of a sequence item =
the situation after executing the correct sequence up to it by the EBs; the goal's CoS = open
gripper run in a fresh scene) and every behaviour b, the world is staged in s and b attempted
``attempts`` times. The measured failure rates (and whether failures were unmet preconditions),
plus the ticks successful attempts took, are written as an abstract-world task, so the fast
transition-level experiments run on probabilities measured in physics.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from dftseq.bullet.runner import trial_seeds
from dftseq.bullet.world import BulletWorld
from dftseq.errors import UserError
from dftseq.spec.bundled import SCHEMA_MODELINE
from dftseq.spec.model import TaskSpec
from dftseq.spec.schema import SCHEMA_FILE

if TYPE_CHECKING:
    from pydantic import BaseModel

MAX_STAGING_TRIES = 3
Progress = Callable[[str, str, "Tally"], None]  # (state, behaviour, its tally) after each pair


@dataclass
class Tally:
    """Counts of one (state, behaviour) pair."""

    attempts: int = 0
    successes: int = 0
    preconditions: int = 0
    ticks: list[int] = field(default_factory=list)


def stage(world: BulletWorld, spec: TaskSpec, state: str) -> bool:
    """Put ``world`` into stable state ``state``; False if the staging sequence failed."""
    world.reset()
    if state == "failure":
        return True
    seq = spec.sequence
    prefix = seq[: seq.index(state) + 1] if state != seq[-1] else [state]
    return all(world.attempt(spec.behaviours.index(name)).success for name in prefix)


def measure(spec: TaskSpec, attempts: int, seed: int = 0,
            progress: Progress | None = None) -> dict[tuple[str, str], Tally]:
    """Tallies for every (state, behaviour) pair over ``attempts`` staged attempts."""
    _, ws, ns = trial_seeds(seed, 0)
    world = BulletWorld(spec, ws, ns)
    tallies: dict[tuple[str, str], Tally] = {}
    try:
        for state in spec.states:
            for b, name in enumerate(spec.behaviours):
                t = tallies[(state, name)] = Tally()
                for _ in range(attempts):
                    if not any(stage(world, spec, state) for _ in range(MAX_STAGING_TRIES)):
                        continue
                    a = world.attempt(b)
                    t.attempts += 1
                    t.successes += int(a.success)
                    t.preconditions += int(a.precondition)
                    if a.success:
                        t.ticks.append(a.ticks)
                if progress is not None:
                    progress(state, name, t)
    finally:
        world.close()
    return tallies


def abstract_task_yaml(spec: TaskSpec, tallies: dict[tuple[str, str], Tally],
                       attempts: int, seed: int = 0,
                       schema: str = "./dftseq-task.schema.json", task: str = "") -> str:
    """The failure model as an abstract-world task (YAML text; its first line points editors
    to the JSON Schema at ``schema``, relative to the file)."""
    lines = [
        f"{SCHEMA_MODELINE}{schema}",
        f"# {spec.name}_calibrated: failure model measured in the pybullet youBot world",
        f"# (dftseq calibrate: {attempts} staged attempts per (state, behaviour) pair, seed "
        f"{seed}).",
        "# Failure probabilities and success durations (behaviour ticks) come from physics.",
        "# Its values warm-start the physics learner:",
        f"#   dftseq train {task or spec.name} --init-from runs/<run of this task>",
        f"name: {spec.name}_calibrated",
        "description: Abstract pick-and-place with failure rates measured in pybullet.",
        "world: abstract", "agent: transition", "", "behaviours:",
        *[f"  - {b}" for b in spec.behaviours], "",
        f"sequence: [{', '.join(spec.sequence)}]", "",
        *_failure_lines(spec, tallies), *_precondition_lines(spec, tallies),
        *_duration_lines(spec, tallies), *_learning_lines(spec),
    ]
    return "\n".join(lines)


def _failure_lines(spec: TaskSpec, tallies: dict[tuple[str, str], Tally]) -> list[str]:
    """``failure:``: 1 - success rate of every pair that succeeded at least once."""
    lines = ["failure:", "  default: 1.0", f"  timeout: {spec.failure.timeout}", "  from:"]
    for state in spec.states:
        row = []
        for b in spec.behaviours:
            t = tallies[(state, b)]
            if t.attempts and t.successes:
                row.append(f"{b}: {1.0 - t.successes / t.attempts:.3f}")
        if row:
            lines.append(f"    {state}: {{{', '.join(row)}}}")
    return lines


def _precondition_lines(spec: TaskSpec, tallies: dict[tuple[str, str], Tally]) -> list[str]:
    """``preconditions:``: a behaviour that failed on an unmet precondition from some states
    needs one of the others."""
    pre = {}
    for b in spec.behaviours:
        blocked = [s for s in spec.states if tallies[(s, b)].preconditions]
        if blocked:
            pre[b] = [s for s in spec.states if s not in blocked]
    if not pre:
        return []
    return ["", "preconditions:", *[f"  {b}: [{', '.join(states)}]" for b, states in pre.items()]]


def _duration_lines(spec: TaskSpec, tallies: dict[tuple[str, str], Tally]) -> list[str]:
    """``durations:``: the range of ticks successful attempts took, below the timeout."""
    lines = ["", "durations:"]
    top = spec.failure.timeout - 1  # the abstract world needs successes before the CoD
    for b in spec.behaviours:
        ticks = [x for s in spec.states for x in tallies[(s, b)].ticks]
        lo, hi = (int(min(ticks)), int(max(ticks))) if ticks else (1, top)
        lo = min(max(lo, 1), top)
        lines.append(f"  {b}: [{lo}, {min(max(hi, lo), top)}]")
    return lines


def _learning_lines(spec: TaskSpec) -> list[str]:
    """Reward, learner and exploration copied from the bullet task; a short abstract run."""
    r, lr, ex = spec.reward, spec.learner, spec.exploration
    return [
        "", "reward:", f"  final: {r.final}",
        f"  shaping: {{enabled: {str(r.shaping.enabled).lower()}, step: {r.shaping.step}}}", "",
        "learner:", f"  kind: {lr.kind}", f"  alpha: {lr.alpha}", f"  gamma: {lr.gamma}",
        f"  lambda: {lr.lambda_}", *_other_options(lr, ("kind", "alpha", "gamma", "lambda_")),
        "", "exploration:", f"  epsilon0: {ex.epsilon0}", f"  decay: {ex.decay}",
        *_other_options(ex, ("epsilon0", "decay")),
        "", "run:", "  trials: 20", "  transitions: 5000",
        "  seed: 0", "  checkpoint_every: 100", "",
    ]


def _other_options(section: BaseModel, written: tuple[str, ...]) -> list[str]:
    """``  key: value`` for every other field of ``section`` that differs from its default
    (e.g. ``per_state: true``), so the abstract task learns as the bullet task does."""
    out = []
    for name, info in type(section).model_fields.items():
        value = getattr(section, name)
        if name not in written and value != info.default:
            text = str(value).lower() if isinstance(value, bool) else value
            out.append(f"  {info.alias or name}: {text}")
    return out


def calibrate(task_path: str | Path, attempts: int, out_path: str | Path,
              seed: int = 0, progress: Progress | None = None) -> Path:
    """Measure the bullet task's failure model and write it as an abstract task YAML."""
    from dftseq.spec import load_task

    if attempts < 1:
        raise UserError("attempts must be >= 1")
    spec = load_task(task_path).spec
    if spec.world != "bullet":
        raise UserError(f"{task_path}: calibrate needs a task with world: bullet")
    tallies = measure(spec, attempts, seed, progress)
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    text = abstract_task_yaml(spec, tallies, attempts, seed, schema_reference(out),
                              str(task_path))
    out.write_text(text, encoding="utf-8")
    return out


def schema_reference(out: Path) -> str:
    """The shipped JSON Schema's path relative to the directory of ``out``."""
    from dftseq import data

    schema = (data.tasks_dir() / SCHEMA_FILE).resolve()
    rel = os.path.relpath(schema, out.parent.resolve())
    return rel if rel.startswith("..") else f"./{rel}"
