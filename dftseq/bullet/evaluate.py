"""``dftseq evaluate``: the robustness of a policy in physics, on fresh randomised scenes.

A policy - the greedy policy of a trained physics run (trial 0 of its final values, ties to the
lowest index) or, with ``scripted``, the task's sequence - runs ``episodes`` episodes, each in a
new youBot world whose layout, search direction, node noise and perturbations come from
``SeedSequence(seed).spawn(episodes)[i]``, so episode i is the same however many are run. An
episode ends at a deposit, at its ``max_restarts + 1``-th failure, or after
``max_transitions`` transitions. A failure (a CoD: timer, precondition or sensory) sends the
robot to the failure state and the policy starts again; ``reset`` (``bullet.reset``, the task's
unless given) says what is put back first: the scene (a restart, the paper's), only the robot,
or nothing (a recovery without reset).

The summary gives Wilson 95 % intervals (``scipy.stats.binomtest``) of the deposit rate within
``max_restarts`` failures, split into deposits with no failure, after failures recovered from
without any reset, and after resets; the deposits by number of failures (so the rate within
fewer failures is read off the same run), the mean episode time, the failures by cause, the
episodes that recovered, and the silent ones (neither deposited nor ended by a named CoD).
Results go to ``<out>/<time>_seed<N>_<perturb>/``
(``summary.json``, ``events.h5``), assembled in a hidden directory and renamed into place, so
an evaluation is complete or absent and never replaces an older one.
"""

from __future__ import annotations

import os
import secrets
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dftseq.bullet import perturb as pt
from dftseq.bullet.attempt import CAUSES, outcome_of
from dftseq.bullet.task import Task
from dftseq.errors import UserError
from dftseq.spec.model import TaskSpec
from dftseq.worlds.abstract.dynamics import SUCCESS

MAX_RESTARTS = 3
MAX_TRANSITIONS = 60
ATTEMPT_COLUMNS = ("episode", "transition", "restart", "state", "behaviour", "next_state",
                   "outcome", "start", "end")


class Policy:
    """Chooses the next EB from the stable state (and the hidden sequence progress)."""

    label = ""

    def choose(self, state: int, progress: int) -> int:
        raise NotImplementedError


class Greedy(Policy):
    """argmax over the behaviours' values in ``state`` (ties: the lowest index)."""

    label = "greedy"

    def __init__(self, values: np.ndarray, n_behaviours: int) -> None:
        self.values = np.asarray(values)[..., :n_behaviours]

    def choose(self, state: int, progress: int) -> int:
        return int(np.argmax(self.values[state]))


class Scripted(Policy):
    """The task's sequence: its next item after the progress made (from the start after a
    failure), as the paper's hand-coded behavioural organisation would."""

    label = "scripted"

    def __init__(self, sequence: Sequence[int]) -> None:
        self.sequence = list(sequence)

    def choose(self, state: int, progress: int) -> int:
        return self.sequence[min(progress, len(self.sequence) - 1)]


@dataclass
class Subject:
    """What is evaluated: the physics task, its policy and where results go by default."""

    spec: TaskSpec
    policy: Policy
    source: Path
    out: Path


@dataclass
class Episode:
    """How one evaluation episode went."""

    index: int
    deposited: bool = False
    failures: int = 0  # CoDs (each one a restart unless it was the last allowed)
    restarts: int = 0  # failures after which something was put back (bullet.reset)
    transitions: int = 0
    ticks: int = 0
    wall_s: float = 0.0
    attempts: list[tuple[int, ...]] = field(default_factory=list)
    causes: list[str] = field(default_factory=list)  # per attempt (Attempt.cause)
    perturbed: list[pt.Perturbed] = field(default_factory=list)


# ----- input ------------------------------------------------------------------------------
def load_subject(path: str | Path, scripted: bool, trial: int = 0) -> Subject:
    """A physics run directory (the greedy policy of its ``trial``, or ``scripted``) or, with
    ``scripted``, a task file. Every problem is a UserError raised before anything is
    written."""
    from dftseq.spec import load_task

    path = Path(path)
    if not path.exists() and scripted:  # a bundled task's name (`dftseq tasks`)
        from dftseq.spec.bundled import resolve_task

        path = resolve_task(path)
    if not path.exists():
        raise UserError(f"{path}: no such run directory or task file")
    if path.is_dir():
        spec_path = path / "spec.resolved.yaml"
        if not spec_path.is_file() or not (path / "manifest.json").is_file():
            raise UserError(f"{path}: not a run directory (no manifest.json and "
                            "spec.resolved.yaml)")
        spec = load_task(spec_path).spec
        out = path / "evaluate"
    elif scripted:
        spec = load_task(path).spec
        out = Path("evaluate")
    else:
        raise UserError(f"{path}: a task file has no learned policy",
                        hint="evaluate a run directory, or pass --scripted for the task's "
                        "sequence")
    if spec.world != "bullet":
        raise UserError(f"{path}: not a physics run (world: {spec.world})",
                        hint="dftseq evaluate runs the youBot world: a run or task with "
                        "world: bullet")
    if scripted:
        policy: Policy = Scripted([spec.behaviours.index(b) for b in spec.sequence])
    else:
        from dftseq.bullet.runner import load_values, trial_values

        policy = Greedy(trial_values(load_values(path), trial, path), len(spec.behaviours))
    return Subject(spec, policy, path, out)


def check_request(episodes: int, perturb: str) -> tuple[str, ...]:
    """Validate ``episodes`` and ``perturb``; return the perturbation kinds."""
    if episodes < 1:
        raise UserError(f"--episodes {episodes}: need at least 1 episode")
    kinds = pt.kinds_of(perturb)
    if "noise" in kinds and not pt.noise_available():
        raise UserError(f"--perturb {perturb}: this youBot world has no sensor noise "
                        "(sensors.SensorNoise)", hint="use --perturb push or drop")
    return kinds


# ----- running ----------------------------------------------------------------------------
def episode_seeds(seed: int, episodes: int) -> list[np.random.SeedSequence]:
    """World, node-noise and perturbation streams of each episode."""
    return np.random.SeedSequence(seed).spawn(episodes)


def check_reset(reset: str | None) -> None:
    """UserError unless ``reset`` is None or one of :data:`~dftseq.bullet.resets.MODES`."""
    from dftseq.bullet.resets import MODES

    if reset is not None and reset not in MODES:
        raise UserError(f"--reset {reset!r}: unknown reset", hint=f"choose one of: "
                        f"{', '.join(MODES)}")


def with_reset(spec: TaskSpec, reset: str | None) -> TaskSpec:
    """``spec`` with ``bullet.reset`` set to ``reset`` (None: unchanged)."""
    if reset is None or reset == spec.bullet.reset:
        return spec
    check_reset(reset)
    return spec.model_copy(update={"bullet": spec.bullet.model_copy(update={"reset": reset})})


def run_episode(spec: TaskSpec, policy: Policy, index: int, seeds: np.random.SeedSequence,
                kinds: Sequence[str], max_restarts: int = MAX_RESTARTS,
                max_transitions: int = MAX_TRANSITIONS,
                observers: Sequence[Callable] = ()) -> Episode:
    """One episode in a new world (``observers`` are attached for its whole length)."""
    from dftseq.bullet import resets
    from dftseq.bullet import world as bw

    ws, ns, ps = seeds.spawn(3)
    t0 = time.perf_counter()
    world = bw.BulletWorld(spec, ws, ns)
    ep = Episode(index)
    try:
        world.observers.extend(observers)
        pt.attach(world, kinds, np.random.default_rng(ps), ep.perturbed, pt.acted_on(spec))
        task = Task(spec)
        start_tick = world.ticks
        state, progress = len(spec.behaviours), 0
        for k in range(max_transitions):
            b = policy.choose(state, progress)
            start = world.ticks
            a = world.attempt(b)
            s2, progress, _, terminal = task.outcome(b, a, progress)
            ep.attempts.append((index, k + 1, ep.restarts, state, b, s2, outcome_of(a), start,
                                world.ticks))
            ep.causes.append(a.cause)
            ep.transitions = k + 1
            if terminal:  # the goal done, or (bullet.deliver) a block out of order
                ep.deposited = a.deposited
                break
            if not a.success:
                ep.failures += 1
                if ep.failures > max_restarts:
                    break
            what = task.reset_after(a, terminal)
            resets.put_back(world, what)
            ep.restarts += what != "none"
            state = s2
        ep.ticks = world.ticks - start_tick
        return ep
    finally:
        world.close()
        ep.wall_s = time.perf_counter() - t0


# ----- summary ----------------------------------------------------------------------------
def rate(k: int, n: int) -> dict[str, Any]:
    """Count, rate and Wilson 95 % interval of k successes in n."""
    from scipy.stats import binomtest

    if n == 0:
        return {"count": k, "of": 0, "rate": None, "ci95": None}
    ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    return {"count": int(k), "of": int(n), "rate": k / n,
            "ci95": [float(ci.low), float(ci.high)]}


def summarise(episodes: Sequence[Episode], tick_dt: float) -> dict[str, Any]:
    """The figures of an evaluation (see the module docstring)."""
    n = len(episodes)
    times = np.array([e.ticks * tick_dt for e in episodes])
    dep = [e for e in episodes if e.deposited]
    failed = [e for e in episodes if e.failures]
    kinds = {k: sum(p.kind == k for e in episodes for p in e.perturbed) for k in pt.KINDS}
    silent = [e for e in episodes if not e.deposited and not ended_by_cod(e)]
    return {
        "deposit": rate(len(dep), n),
        "deposit_without_restart": rate(sum(e.restarts == 0 for e in dep), n),
        "deposit_first_try": rate(sum(e.failures == 0 for e in dep), n),
        "deposit_recovered_without_reset": rate(
            sum(e.failures > 0 and e.restarts == 0 for e in dep), n),
        "deposit_after_reset": rate(sum(e.restarts > 0 for e in dep), n),
        "deposit_by_failures": {str(k): sum(e.failures == k for e in dep)
                                for k in range(max((e.failures for e in dep), default=0) + 1)},
        "silent": {"count": len(silent), "episodes": [e.index for e in silent]},
        "episode_time_s": {"mean": float(times.mean()), "sd": float(times.std(ddof=0)),
                           "mean_deposited": float(np.mean([e.ticks * tick_dt for e in dep]))
                           if dep else None},
        "failures": {"occurred": int(sum(e.failures for e in episodes)),
                     "by_cause": failure_causes(episodes),
                     "episodes_with_failure": len(failed),
                     "recovered": rate(sum(e.deposited for e in failed), len(failed))},
        "restarts": {"total": int(sum(e.restarts for e in episodes)),
                     "mean": float(np.mean([e.restarts for e in episodes])),
                     "max": int(max(e.restarts for e in episodes))},
        "perturbations_applied": kinds,
        "transitions_mean": float(np.mean([e.transitions for e in episodes])),
        "wall_s": float(sum(e.wall_s for e in episodes)),
    }


def ended_by_cod(e: Episode) -> bool:
    """Whether episode ``e`` ended on a named CoD (its last attempt failed with a cause)."""
    return bool(e.causes) and e.causes[-1] != "" and e.attempts[-1][6] != SUCCESS


def failure_causes(episodes: Sequence[Episode]) -> dict[str, int]:
    """How many failed attempts each cause ended (timer, precondition or sensory evidence)."""
    causes = [c for e in episodes for c in e.causes if c]
    return {c: causes.count(c) for c in sorted(set(causes))}


# ----- writing ----------------------------------------------------------------------------
def write_events(path: Path, episodes: Sequence[Episode], spec: TaskSpec,
                 tick_dt: float) -> None:
    """Per-episode figures, every attempt and every perturbation as HDF5 datasets."""
    import h5py

    from dftseq.behavior.fieldlog import OUTCOMES

    att = np.array([a for e in episodes for a in e.attempts], dtype=np.int64)
    att = att.reshape(-1, len(ATTEMPT_COLUMNS))
    per = [(e.index, pt.KINDS.index(p.kind), p.tick, p.dx, p.dy)
           for e in episodes for p in e.perturbed]
    with h5py.File(path, "w") as f:
        f.attrs["behaviours"] = list(spec.behaviours)
        f.attrs["states"] = [*spec.behaviours, "failure"]
        f.attrs["outcomes"] = list(OUTCOMES)
        f.attrs["causes"] = list(CAUSES)
        f.attrs["perturbation_kinds"] = list(pt.KINDS)
        f.attrs["tick_s"] = tick_dt
        g = f.create_group("episodes")
        g["index"] = np.array([e.index for e in episodes], dtype=np.int64)
        g["deposited"] = np.array([e.deposited for e in episodes], dtype=bool)
        for key in ("failures", "restarts", "transitions", "ticks"):
            g[key] = np.array([getattr(e, key) for e in episodes], dtype=np.int64)
        g["wall_s"] = np.array([e.wall_s for e in episodes])
        g = f.create_group("attempts")
        for i, col in enumerate(ATTEMPT_COLUMNS):
            g[col] = att[:, i]
        g["cause"] = np.array([CAUSES.index(c) for e in episodes for c in e.causes],
                              dtype=np.int64)
        g = f.create_group("perturbations")
        arr = np.array(per, dtype=np.float64).reshape(-1, 5)
        for i, col in enumerate(("episode", "kind", "tick")):
            g[col] = arr[:, i].astype(np.int64)
        g["dx"], g["dy"] = arr[:, 3], arr[:, 4]


def result_dir(out: Path, seed: int, perturb: str, policy: str) -> Path:
    """A new directory name under ``out`` (never an existing one)."""
    stamp = time.strftime("%Y%m%d-%H%M%S", time.gmtime())
    base = f"{stamp}_seed{seed}_{perturb}" + ("_scripted" if policy == "scripted" else "")
    path, k = out / base, 2
    while path.exists():
        path, k = out / f"{base}-{k}", k + 1
    return path


def write_results(out: Path, summary: dict[str, Any], episodes: Sequence[Episode],
                  spec: TaskSpec, tick_dt: float) -> Path:
    """Assemble summary.json and events.h5 in a hidden directory, then rename it into place."""
    from dftseq.record.atomic import write_json_atomic

    out.mkdir(parents=True, exist_ok=True)
    tmp = out / f".tmp-{secrets.token_hex(4)}"
    tmp.mkdir()
    write_events(tmp / "events.h5", episodes, spec, tick_dt)
    write_json_atomic(tmp / "summary.json", summary)
    while True:
        final = result_dir(out, summary["seed"], summary["perturb"], summary["policy"])
        try:
            os.rename(tmp, final)  # fails if another evaluation just took the name
            return final
        except OSError:
            if not final.exists():
                raise


def evaluate(path: str | Path, episodes: int = 50, perturb: str = "none", seed: int = 0,
             scripted: bool = False, out: str | Path | None = None,
             max_restarts: int = MAX_RESTARTS,
             progress: Callable[[Episode], None] | None = None,
             reset: str | None = None, trial: int = 0) -> tuple[Path, dict[str, Any]]:
    """Evaluate a run (or a task's script); returns the result directory and the summary.
    ``reset``: what a failure puts back (``bullet.reset``; None: the task's); ``trial``: whose
    learned values the greedy policy uses."""
    kinds = check_request(episodes, perturb)
    subject = load_subject(path, scripted, trial)
    spec = with_reset(subject.spec, reset)
    done: list[Episode] = []
    c0 = time.process_time()
    for i, seeds in enumerate(episode_seeds(seed, episodes)):
        done.append(run_episode(spec, subject.policy, i, seeds, kinds, max_restarts))
        if progress is not None:
            progress(done[-1])
    tick_dt = spec.bullet.substeps / spec.bullet.physics_hz
    summary = {"source": str(subject.source), "policy": subject.policy.label,
               **({} if scripted else {"trial": int(trial)}),
               "perturb": perturb, "reset": spec.bullet.reset,
               "sensed_deposit": spec.bullet.deposit_sensed,
               "seed": int(seed), "episodes": int(episodes),
               "max_restarts": int(max_restarts), "max_transitions": MAX_TRANSITIONS,
               **summarise(done, tick_dt), "cpu_s": time.process_time() - c0}
    final = write_results(Path(out) if out is not None else subject.out, summary, done, spec,
                          tick_dt)
    return final, summary
