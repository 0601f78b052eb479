"""RGB-D localisation error of the youBot against ground truth; prints ONE JSON line.

For ``--scenes`` randomised scenes (trial seeds 0..N-1 of root seed 0) the robot runs
visual search and approach target by its EBs, from its own sensors; at grasp distance (the
end of approach target) the target estimate is compared with the block's true centre, and
the container estimate (made from afar during approach deposit's search, see
docs/bullet.md) with the container's true centre. Optionally with the evaluation's sensor
noise (``--noise``: 12 grey levels of pixel noise, 1 cm depth, 2 cm IR). Target (issue 9):
median target error <= 1.5 cm at grasp distance. Ground truth is read here only, never by
the robot.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from dftseq.bullet import sensors
from dftseq.bullet.runner import trial_seeds
from dftseq.bullet.world import KNOWN, BulletWorld
from dftseq.spec.model import TaskSpec

SEQ = list(KNOWN)
TARGET_M = 0.015


def errors_in_scene(seed: int, noise: bool) -> tuple[float | None, float | None]:
    """(target error at grasp distance, container error) in metres; None if not estimated."""
    spec = TaskSpec(name="bench", world="bullet", behaviours=SEQ, sequence=SEQ)
    _, ws, ns = trial_seeds(0, seed)
    w = BulletWorld(spec, ws, ns)
    try:
        if noise:
            w.sensor_noise = sensors.SensorNoise(pixel_std=12, depth_std=0.01, ir_std=0.02)
        for name in ("visual_search", "approach_target"):
            if not w.attempt(SEQ.index(name)).success:
                return None, None
        target = (None if w.target_estimate is None else
                  float(np.linalg.norm(w.target_estimate - w.scene.target_position())))
        for name in ("orient_arm", "reach", "close_gripper", "approach_deposit"):
            if not w.attempt(SEQ.index(name)).success:
                break
        truth = np.asarray(w.scene.layout.container, dtype=float)
        est = w.container_estimate
        container = None if est is None else float(np.linalg.norm(est[:2] - truth[:2]))
        return target, container
    finally:
        w.close()


def stats(values: list[float | None]) -> dict[str, float | int | None]:
    v = np.array([x for x in values if x is not None])
    if v.size == 0:
        return {"n": 0, "median_cm": None, "p90_cm": None, "max_cm": None}
    return {"n": int(v.size), "median_cm": round(100 * float(np.median(v)), 3),
            "p90_cm": round(100 * float(np.quantile(v, 0.9)), 3),
            "max_cm": round(100 * float(v.max()), 3)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenes", type=int, default=20)
    ap.add_argument("--noise", action="store_true")
    a = ap.parse_args()
    pairs = [errors_in_scene(s, a.noise) for s in range(a.scenes)]
    target = stats([p[0] for p in pairs])
    out = {"bench": "localise", "scenes": a.scenes, "noise": a.noise,
           "target_at_grasp_distance": target,
           "container_horizontal": stats([p[1] for p in pairs]),
           "target_median_cm_max": 100 * TARGET_M,
           "met": target["median_cm"] is not None and target["median_cm"] <= 100 * TARGET_M}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
