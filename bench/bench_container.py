"""Container localisation error by range during real carries; prints ONE JSON line.

Each seed stages the robot at grasp distance in front of the block (``staging.at_target``) and
runs orient arm, reach, close gripper, approach deposit and open gripper as EBs. In every frame
in which the world re-localises the container (``BulletWorld._localise_container``), the
estimate is compared with the container's true centre (ground truth, read only here) and
binned by the true horizontal distance from the camera. ``python bench/bench_container.py
--seeds 4`` (issue 19 item 2: re-localised at every range it is visible at).
"""

from __future__ import annotations

import argparse
import json
import os

import numpy as np

from dftseq.bullet.runner import trial_seeds
from dftseq.bullet.staging import at_target
from dftseq.bullet.world import KNOWN, BulletWorld
from dftseq.spec.model import TaskSpec

SEQ = list(KNOWN)
STAGED = ("orient_arm", "reach", "close_gripper", "approach_deposit", "open_gripper")
BINS = (0.0, 0.3, 0.55, 1.0, 1.6, 4.0)  # m, camera to the container's centre


def errors(seed: int) -> list[tuple[float, float]]:
    """(true range, estimate error) of every container estimate of one staged carry."""
    spec = TaskSpec(name="bench", world="bullet", behaviours=SEQ, sequence=SEQ,
                    failure={"timeout": 200})
    _, ws, ns = trial_seeds(seed, 0)
    world = BulletWorld(spec, ws, ns)
    at_target(world, oriented=False)
    out: list[tuple[float, float]] = []
    localise = world._localise_container

    def measured() -> None:
        before = world.container_estimate
        localise()
        est = world.container_estimate
        if est is not None and est is not before:
            truth = world.scene.position(world.binding.container)
            out.append((float(np.hypot(*(truth[:2] - world.eye[:2]))),
                        float(np.hypot(*(est[:2] - truth[:2])))))

    world._localise_container = measured
    for name in STAGED:
        if not world.attempt(SEQ.index(name)).success:
            break
    world.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=4)
    args = ap.parse_args()
    rows = np.array([e for s in range(args.seeds) for e in errors(s)])
    table = {}
    for lo, hi in zip(BINS[:-1], BINS[1:], strict=True):
        err = rows[(rows[:, 0] >= lo) & (rows[:, 0] < hi), 1] * 100
        if err.size:
            table[f"{lo}-{hi} m"] = {"n": int(err.size),
                                     "median_cm": round(float(np.median(err)), 2),
                                     "p90_cm": round(float(np.percentile(err, 90)), 2),
                                     "max_cm": round(float(err.max()), 2)}
    print(json.dumps({"bench": "container", "seeds": args.seeds, "error_by_range": table,
                      "nearest_m": round(float(rows[:, 0].min()), 3),
                      "load_average_1min": round(os.getloadavg()[0], 2)}))


if __name__ == "__main__":
    main()
