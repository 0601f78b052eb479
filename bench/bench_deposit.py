"""Scripted deposits in the pybullet world: does the carry keep the block? Prints ONE JSON line.

Each seed draws a fresh scene (the runner's seed streams) and runs the correct sequence once as
EBs, from visual search to open gripper (issue 19 item 4); with ``--staged`` the robot is put
at grasp distance in front of the block first (``staging.at_target``) and the sequence starts
at orient arm (a harsher carry: at 240 Hz most of those blocks slide up into the palm). Ground
truth is read only here, to count:

* ``grasped``: close gripper reached its CoS;
* ``lost_in_carry``: of those, the block was no longer between the fingers (more than
  :data:`HELD_RADIUS` from the TCP) when approach deposit ended, or approach deposit ended
  on "grip lost" - the block left the gripper before open gripper began;
* ``carry_failed``: of those, approach deposit ended on a CoD of any cause (at 240 Hz the
  block slides up into the palm, arm link 5, and the bumper calls it a collision);
* ``missed``: released, but not in the container (open gripper's CoS, the task's goal false);
* ``deposited``: in the container; ``lost = lost_in_carry + missed`` (target: 0 of 50);
* ``approach_deposit_ticks_max``: the longest carry (the CoD timer is 200 ticks);
* ``rtf_wall`` / ``rtf_cpu``: simulated s over wall / process CPU s of the staged episodes.

``--hz``, ``--substeps``, ``--solver-iterations`` set the physics (the bench of issue 19
item 4's table in docs/bullet.md), e.g.
``python bench/bench_deposit.py --seeds 50 --hz 240 --substeps 8``.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from dftseq.bullet.runner import trial_seeds
from dftseq.bullet.staging import at_target
from dftseq.bullet.world import KNOWN, BulletWorld
from dftseq.spec.model import TaskSpec

SEQ = list(KNOWN)
STAGED = ("orient_arm", "reach", "close_gripper", "approach_deposit", "open_gripper")
HELD_RADIUS = 0.06  # m: the block's centre this near the TCP is between the fingers


def deposit(seed: int, physics: dict[str, int],
            staged: bool = False) -> dict[str, float | bool | str]:
    """One scripted deposit on the scene of ``seed`` (``staged``: from grasp distance)."""
    spec = TaskSpec(name="bench", world="bullet", behaviours=SEQ, sequence=SEQ,
                    failure={"timeout": 200}, bullet=physics)
    _, ws, ns = trial_seeds(seed, 0)
    world = BulletWorld(spec, ws, ns)
    if staged:
        at_target(world, oriented=False)
    t0, c0, k0 = time.perf_counter(), time.process_time(), world.ticks
    out: dict[str, float | bool | str] = {"seed": seed, "grasped": False,
                                          "lost_in_carry": False, "deposited": False,
                                          "missed": False, "cause": ""}
    for name in STAGED if staged else SEQ:
        a = world.attempt(SEQ.index(name))
        if name == "close_gripper":
            out["grasped"] = a.success
        if name == "approach_deposit":
            out["deposit_ticks"] = a.ticks
            gap = float(np.linalg.norm(world.scene.target_position() - world.bot.tcp_position()))
            out["lost_in_carry"] = gap > HELD_RADIUS or a.cause == "grip lost"
        if name == "open_gripper" and a.success:
            out["deposited"] = a.deposited
            out["missed"] = not a.deposited and not out["lost_in_carry"]
        if not a.success:
            out["cause"] = f"{name}: {a.cause}"
            break
    out["wall"] = time.perf_counter() - t0
    out["cpu"] = time.process_time() - c0
    out["sim"] = (world.ticks - k0) * world.tick_dt
    world.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=50, help="scenes (seeds 0..N-1)")
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--hz", type=int, default=None, help="physics steps per second")
    ap.add_argument("--substeps", type=int, default=None, help="physics steps per tick")
    ap.add_argument("--solver-iterations", type=int, default=None)
    ap.add_argument("--staged", action="store_true", help="start at grasp distance")
    args = ap.parse_args()
    physics = {k: v for k, v in (("physics_hz", args.hz), ("substeps", args.substeps),
                                 ("solver_iterations", args.solver_iterations))
               if v is not None}
    load0 = os.getloadavg()[0]
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    runs = [deposit(s, physics, args.staged) for s in seeds]
    cfg = TaskSpec(name="bench", world="bullet", behaviours=SEQ, sequence=SEQ,
                   bullet=physics).bullet
    sim = sum(r["sim"] for r in runs)
    grasped = [r for r in runs if r["grasped"]]
    carry = sum(bool(r["lost_in_carry"]) for r in grasped)
    missed = sum(bool(r["missed"]) for r in grasped)
    print(json.dumps({
        "bench": "deposit", "start": "staged" if args.staged else "full",
        "physics_hz": cfg.physics_hz, "substeps": cfg.substeps,
        "solver_iterations": cfg.solver_iterations,
        "seeds": len(runs), "grasped": len(grasped),
        "lost_in_carry": carry,
        "carry_failed": sum(str(r["cause"]).startswith("approach_deposit") for r in grasped),
        "missed": missed, "lost": carry + missed,
        "deposited": sum(bool(r["deposited"]) for r in runs),
        "failures": [f"{r['seed']} {r['cause']}" for r in runs if r["cause"]],
        "lost_seeds": [r["seed"] for r in grasped if r["lost_in_carry"] or r["missed"]],
        "approach_deposit_ticks_max": max(r.get("deposit_ticks", 0) for r in runs),
        "rtf_wall": round(sim / sum(r["wall"] for r in runs), 2),
        "rtf_cpu": round(sim / sum(r["cpu"] for r in runs), 2),
        "load_average_1min": [round(load0, 2), round(os.getloadavg()[0], 2)],
    }))


if __name__ == "__main__":
    main()
