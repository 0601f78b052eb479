"""What one camera frame costs against one tick of physics; prints ONE JSON line.

Issue 19 item 8 asks the full loop to run at >= 0.45 of physics alone with the camera at
every tick. A frame of pybullet's TinyRenderer costs about as much as the 8 physics steps of
a tick, so that ratio has a ceiling even with no other code in the loop:
``ceiling_camera_every_tick`` = physics / (physics + one frame), per tick. The frame's cost
is measured at the task's camera pose and size (80 x 60) in the task's scene, for an empty
scene, the floor alone and the whole scene, and at half and double the size (the cost
follows the number of pixels the floor covers).
"""

from __future__ import annotations

import json
import os
import time

import numpy as np

from dftseq.bullet.runner import trial_seeds
from dftseq.bullet.world import KNOWN, BulletWorld
from dftseq.spec.model import TaskSpec

SEQ = list(KNOWN)
FRAMES = 300


def _frame_ms(world: BulletWorld, pose: tuple[np.ndarray, np.ndarray, np.ndarray],
              width: int, height: int) -> float:
    eye, fwd, up = pose
    t0 = time.process_time()
    for _ in range(FRAMES):
        world.sim.rgbd(eye, eye + fwd, up, width, height, world.cfg.camera.fov)
    return round((time.process_time() - t0) / FRAMES * 1e3, 4)


def main() -> None:
    spec = TaskSpec(name="bench", world="bullet", behaviours=SEQ, sequence=SEQ, bullet={})
    _, ws, ns = trial_seeds(0, 0)
    world = BulletWorld(spec, ws, ns)
    cam = world.cfg.camera
    w, h = cam.width, cam.height
    pose = world.bot.camera_frame(cam.pitch)
    out: dict[str, object] = {"bench": "render", "renderer": "TinyRenderer",
                              "camera": f"{w}x{h}"}
    out["frame_ms_scene"] = _frame_ms(world, pose, w, h)
    out["frame_ms_scene_half_size"] = _frame_ms(world, pose, w // 2, h // 2)
    out["frame_ms_scene_double_size"] = _frame_ms(world, pose, 2 * w, 2 * h)
    substeps = world.cfg.substeps
    t0 = time.process_time()
    world.sim.step(substeps * FRAMES)
    tick_ms = (time.process_time() - t0) / FRAMES * 1e3
    out["physics_tick_ms"] = round(tick_ms, 4)
    c = world.sim.client
    for name, uid in list(world.sim.bodies.items()):
        if name != "floor":
            c.removeBody(uid)
    out["frame_ms_floor_only"] = _frame_ms(world, pose, w, h)
    c.removeBody(world.sim.bodies["floor"])
    out["frame_ms_empty"] = _frame_ms(world, pose, w, h)
    world.close()
    frame = float(out["frame_ms_scene"])
    out["ceiling_camera_every_tick"] = round(tick_ms / (tick_ms + frame), 3)
    out["target_camera_every_tick"] = 0.45
    out["load_average_1min"] = round(os.getloadavg()[0], 2)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
