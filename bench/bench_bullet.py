"""Speed of the pybullet youBot world; prints ONE JSON line.

* ``rtf_*``: real-time factor (simulated s / wall s) of the full loop - physics (240 Hz by
  default, the task's ``bullet.physics_hz``) with
  every collision shape, the behaviour/DFT tick at 30 Hz (perceptual, container and heading
  fields + all EB nodes), RGB-D localisation, IR, joints, grip force, bumper - while the seven
  EBs execute the correct sequence. ``camera_every_tick`` renders the 80x60 camera and its hue
  histogram at every tick; ``default`` renders every tick only while a vision EB (visual
  search, approach target) is active or approach deposit has not localised the container.
  ``cpu`` variants divide by process CPU time (the machine is shared, so wall time includes
  other people's load). Target: >= 10x.
* ``episode_wall_s``: wall time of one scripted pick-and-place episode (the correct sequence
  executed once by the EBs, default settings). Target: < 10 s.
* ``rtf_physics_only``: the physics engine alone on the same scene for the same number of
  physics steps (``stepSimulation`` only: no camera, no DFT, no control), measured in the same
  run; ``loop_over_physics_default`` / ``loop_over_physics_camera`` = the full loop's RTF
  divided by it (CPU time). Absolute RTFs do not travel between machines, these ratios do.
  Targets (issue 19): >= 0.60 and >= 0.45. The robot stands there, so this physics is
  cheaper than an episode's (no driving, no grasp contacts).
* ``rtf_physics_replay``: the physics engine alone on exactly the episodes' physics: every
  state-changing pybullet call of each episode (motor commands, resets, ``stepSimulation``)
  recorded in a separate run of the same seed and replayed into a fresh world with nothing
  in between (``dftseq.bullet.physics_log``); ``replay_identical`` says the replay ended in
  the recorded joint state bit for bit. ``loop_over_physics_replay_*`` = the full loop's
  RTF divided by its own episodes' replay RTF (CPU time): the share of the loop's time that
  is physics.

``--hz``, ``--substeps`` and ``--solver-iterations`` measure other physics settings (issue 19
item 4: the rate chosen against the real-time factor), e.g. ``--hz 240 --substeps 8``.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from dftseq.bullet.physics_log import joint_state, record, replay, stop_recording
from dftseq.bullet.runner import trial_seeds
from dftseq.bullet.world import KNOWN, BulletWorld
from dftseq.spec.model import TaskSpec

SEQ = list(KNOWN)


def episode(idle_every: int, seed: int, physics: dict[str, int]) -> dict[str, float]:
    spec = TaskSpec(name="bench", world="bullet", behaviours=SEQ, sequence=SEQ,
                    bullet={"camera": {"idle_every": idle_every}, **physics})
    _, ws, ns = trial_seeds(seed, 0)
    world = BulletWorld(spec, ws, ns)
    t0, c0, k0 = time.perf_counter(), time.process_time(), world.ticks
    ok = True
    for b in range(len(SEQ)):
        a = world.attempt(b)
        ok = ok and a.success
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sim_s = (world.ticks - k0) * world.tick_dt
    world.close()
    return {"wall": wall, "cpu": cpu, "sim": sim_s, "deposited": bool(ok and a.deposited)}


def replayed(idle_every: int, seed: int, physics: dict[str, int]) -> dict[str, float]:
    """The physics of :func:`episode`'s run of ``seed`` alone: recorded, then replayed."""
    spec = TaskSpec(name="bench", world="bullet", behaviours=SEQ, sequence=SEQ,
                    bullet={"camera": {"idle_every": idle_every}, **physics})
    _, ws, ns = trial_seeds(seed, 0)
    world = BulletWorld(spec, ws, ns)
    log = record(world.sim)
    for b in range(len(SEQ)):
        world.attempt(b)
    stop_recording(world.sim)
    end = joint_state(world.sim, world.bot.uid)
    world.close()
    fresh = BulletWorld(spec, ws, ns)
    t0, c0 = time.perf_counter(), time.process_time()
    replay(fresh.sim, log)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    same = bool(np.array_equal(joint_state(fresh.sim, fresh.bot.uid), end))
    fresh.close()
    return {"wall": wall, "cpu": cpu, "sim": log.steps / fresh.cfg.physics_hz, "same": same}


def physics_only(seed: int, steps: int, physics: dict[str, int]) -> dict[str, float]:
    """``steps`` bare physics steps of the same scene (the robot standing, motors holding)."""
    spec = TaskSpec(name="bench", world="bullet", behaviours=SEQ, sequence=SEQ, bullet=physics)
    _, ws, ns = trial_seeds(seed, 0)
    world = BulletWorld(spec, ws, ns)
    t0, c0 = time.perf_counter(), time.process_time()
    world.sim.step(steps)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    sim_s = steps / world.cfg.physics_hz
    world.close()
    return {"wall": wall, "cpu": cpu, "sim": sim_s}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hz", type=int, default=None, help="physics steps per second")
    ap.add_argument("--substeps", type=int, default=None, help="physics steps per tick")
    ap.add_argument("--solver-iterations", type=int, default=None)
    args = ap.parse_args()
    physics = {k: v for k, v in (("physics_hz", args.hz), ("substeps", args.substeps),
                                 ("solver_iterations", args.solver_iterations))
               if v is not None}
    seeds = range(3)
    full = [episode(1, s, physics) for s in seeds]
    default = [episode(4, s, physics) for s in seeds]
    cfg = TaskSpec(name="bench", world="bullet", behaviours=SEQ, sequence=SEQ,
                   bullet=physics).bullet
    hz = cfg.physics_hz
    bare = [physics_only(s, int(round(r["sim"] * hz)), physics)
            for s, r in zip(seeds, default, strict=True)]

    full_replay = [replayed(1, s, physics) for s in seeds]
    default_replay = [replayed(4, s, physics) for s in seeds]

    def rtf(runs: list[dict], key: str) -> float:
        return round(sum(r["sim"] for r in runs) / sum(r[key] for r in runs), 2)

    out = {
        "bench": "bullet",
        "physics_hz": hz, "tick_hz": round(hz / cfg.substeps, 3),
        "solver_iterations": cfg.solver_iterations, "camera": "80x60 tiny renderer",
        "rtf_camera_every_tick_wall": rtf(full, "wall"),
        "rtf_camera_every_tick_cpu": rtf(full, "cpu"),
        "rtf_default_wall": rtf(default, "wall"),
        "rtf_default_cpu": rtf(default, "cpu"),
        "rtf_target": 10.0,
        "rtf_physics_only_wall": rtf(bare, "wall"),
        "rtf_physics_only_cpu": rtf(bare, "cpu"),
        "loop_over_physics_default": round(rtf(default, "cpu") / rtf(bare, "cpu"), 3),
        "loop_over_physics_camera": round(rtf(full, "cpu") / rtf(bare, "cpu"), 3),
        "loop_over_physics_targets": [0.60, 0.45],
        "rtf_physics_replay_default_cpu": rtf(default_replay, "cpu"),
        "rtf_physics_replay_camera_cpu": rtf(full_replay, "cpu"),
        "loop_over_physics_replay_default": round(rtf(default, "cpu")
                                                  / rtf(default_replay, "cpu"), 3),
        "loop_over_physics_replay_camera": round(rtf(full, "cpu")
                                                 / rtf(full_replay, "cpu"), 3),
        "replay_identical": all(r["same"] for r in full_replay + default_replay),
        "episode_wall_s": round(float(np.median([r["wall"] for r in default])), 3),
        "episode_cpu_s": round(float(np.median([r["cpu"] for r in default])), 3),
        "episode_sim_s": round(float(np.median([r["sim"] for r in default])), 2),
        "episode_target_s": 10.0,
        "episodes_deposited": sum(r["deposited"] for r in full + default),
        "episodes": len(full) + len(default),
        "load_average_1min": round(os.getloadavg()[0], 2),
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
