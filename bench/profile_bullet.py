"""What each part of the youBot loop costs; prints ONE JSON line.

One scripted pick-and-place episode (the seven EBs once, default camera settings) under
cProfile with CPU time as its clock. Reported per behaviour tick (30 Hz) or per rendered
frame: physics (``Sim.step``: 8 steps of 240 Hz), the camera frame (TinyRenderer RGB-D), the
hue histogram, RGB-D localisation, the DFT step (all nodes and fields), IR rays, and the
rest. Profiler overhead is included, so the parts sum to more than ``bench_bullet.py``'s
unprofiled time.
"""

from __future__ import annotations

import cProfile
import json
import os
import pstats
import time

from dftseq.bullet.runner import trial_seeds
from dftseq.bullet.world import KNOWN, BulletWorld
from dftseq.spec.model import TaskSpec

SEQ = list(KNOWN)
PARTS = {  # part -> (module path suffix, function name)
    "physics": ("bullet/sim.py", "step"),
    "camera_frame": ("bullet/robot.py", "camera_image"),
    "hue_histogram": ("bullet/perception.py", "hue_histogram"),
    "localisation": ("bullet/world.py", "_localise"),
    "dft_step": ("bullet/architecture.py", "step"),
    "ir_scan": ("bullet/robot.py", "ir_scan"),
}


def profile_episode(seed: int = 0) -> tuple[pstats.Stats, int, int, float]:
    """Profile one scripted episode: (stats, ticks, frames, total CPU s)."""
    spec = TaskSpec(name="profile", world="bullet", behaviours=SEQ, sequence=SEQ)
    _, ws, ns = trial_seeds(seed, 0)
    world = BulletWorld(spec, ws, ns)
    prof = cProfile.Profile(time.process_time)
    k0 = world.ticks
    c0 = time.process_time()
    prof.enable()
    for b in range(len(SEQ)):
        world.attempt(b)
    prof.disable()
    total = time.process_time() - c0
    ticks = world.ticks - k0
    world.close()
    stats = pstats.Stats(prof)
    frames = calls(stats, *PARTS["camera_frame"])[0]
    return stats, ticks, frames, total


def calls(stats: pstats.Stats, path: str, name: str) -> tuple[int, float]:
    """(calls, cumulative CPU s) of the function ``name`` in a file ending with ``path``."""
    n, cum = 0, 0.0
    for (file, _, func), (_, nc, _, ct, _) in stats.stats.items():  # type: ignore[attr-defined]
        if func == name and file.endswith(path):
            n, cum = n + nc, cum + ct
    return n, cum


def main() -> None:
    stats, ticks, frames, total = profile_episode()
    out: dict[str, float | int | str] = {"bench": "bullet_parts", "ticks": ticks,
                                         "frames": frames, "cpu_ms_per_tick": 1e3 * total / ticks}
    for part, key in PARTS.items():
        n, cum = calls(stats, *key)
        per = frames if part in ("camera_frame", "hue_histogram", "localisation") else ticks
        out[f"{part}_ms_per_{'frame' if per is frames else 'tick'}"] = 1e3 * cum / max(per, 1)
        out[f"{part}_calls"] = n
    out["load_average_1min"] = os.getloadavg()[0]
    print(json.dumps({k: round(v, 3) if isinstance(v, float) else v for k, v in out.items()}))


if __name__ == "__main__":
    main()
