"""The youBot world at the time-step level: sense, act, integrate the EBs, step the physics.

One behaviour tick = ``substeps`` physics steps (240 Hz / 8 = 30 Hz by default): the camera is
rendered, the perceptual field gets its input, the active EB's controller sets the motors, the
architecture makes one Euler step, then the physics advances. :meth:`BulletWorld.attempt` runs one
EB until its CoS or CoD node is above threshold - the stable state the learner sees. After a
failure (and after a deposit) :meth:`reset` re-poses the robot and the scene.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from dftseq.errors import UserError
from dftseq.spec.model import TaskSpec
from dftseq.worlds.bullet import sensors
from dftseq.worlds.bullet.architecture import MAX_RELAX_TICKS, Architecture
from dftseq.worlds.bullet.behaviours import NEEDS_TARGET, controllers
from dftseq.worlds.bullet.perception import colour_input, horizontal_fov, hue_histogram
from dftseq.worlds.bullet.robot import YouBot
from dftseq.worlds.bullet.scene import Scene, hue_of
from dftseq.worlds.bullet.sim import Sim

KNOWN = tuple(controllers())  # the behaviours this world has controllers for, in sequence order
SETTLE_STEPS = 24  # physics steps after a reset before the first tick
VISION = {"visual_search", "approach_target"}  # EBs driven by the perceptual field


@dataclass
class Attempt:
    """How one attempt of an EB ended."""

    behaviour: int
    success: bool
    precondition: bool  # failed at once on an unmet precondition
    ticks: int  # behaviour ticks (= world time steps) it took
    deposited: bool = False  # open gripper left the target inside the container


TickObserver = Callable[["BulletWorld"], None]


class BulletWorld:
    """Physics, scene, robot, sensors and the EB architecture of one trial."""

    def __init__(self, spec: TaskSpec, world_seed: np.random.SeedSequence,
                 noise_seed: np.random.SeedSequence) -> None:
        unknown = [b for b in spec.behaviours if b not in KNOWN]
        if unknown:
            raise UserError(f"world bullet has no behaviour {unknown[0]!r}",
                            hint=f"the youBot's behaviours are: {', '.join(KNOWN)}")
        cfg = self.cfg = spec.bullet
        self.behaviours = tuple(spec.behaviours)
        self.timeout = int(spec.failure.timeout)
        self.rng = np.random.default_rng(world_seed)
        # sensor noise has its own stream, so switching noise on leaves the layouts unchanged
        self.noise_rng = np.random.default_rng(np.random.SeedSequence(
            world_seed.entropy, spawn_key=(*world_seed.spawn_key, 7)))
        self.sensor_noise = sensors.SensorNoise()
        self.sim = Sim(cfg.physics_hz, cfg.solver_iterations)
        self.scene = Scene(self.sim, cfg)
        self.bot = YouBot(self.sim, cfg.robot_urdf, cfg.motion.finger_force,
                          cfg.motion.finger_speed)
        cam = cfg.camera
        self.hfov = horizontal_fov(cam.fov, cam.width, cam.height)
        self.arch = Architecture(self.behaviours, NEEDS_TARGET & set(self.behaviours), cam.width,
                                 hue_of(cfg.target_colour), cfg.perception, self.timeout,
                                 noise_seed)
        self.controllers = controllers()
        self.tick_dt = cfg.substeps / cfg.physics_hz
        self.ticks = 0  # world time steps since creation
        self.observers: list[TickObserver] = []
        self.rgb: np.ndarray | None = None
        self.reset()

    # ----- episode ------------------------------------------------------------------------
    def reset(self) -> None:
        """Robot pose, arm, gripper and every scene body back to a (jittered) start layout."""
        self.arch.forget()
        lay = self.scene.reset(self.rng)
        self.bot.reset(tuple(lay.robot), np.array(self.cfg.motion.rest_arm))
        self.sim.step(SETTLE_STEPS)
        self.target_estimate: np.ndarray | None = None
        self.sense(frame=True)

    def close(self) -> None:
        self.sim.close()

    @property
    def active(self) -> str | None:
        """The EB with the go signal (or being released after its event), else None."""
        b = self.arch.active
        return None if b is None else self.behaviours[b]

    def attempt(self, behaviour: int) -> Attempt:
        """Run EB ``behaviour`` until its CoS (success) or CoD (failure) is stable."""
        name = self.behaviours[behaviour]
        ctrl = self.controllers[name]
        self.bot.drive(0.0, 0.0, 0.0)
        self.arch.start(name)
        ctrl.start(self)
        n = 0
        while True:
            if n > 3 * self.timeout + 100:  # the CoD timer guarantees an end; guard anyway
                raise RuntimeError(f"{name}: neither CoS nor CoD after {n} ticks")
            self.sense()
            signal = ctrl.tick(self)
            self.bot.apply()
            event = self.arch.step(signal)
            self._physics()
            n += 1
            if event is not None:
                break
        n += self._relax()
        self.bot.drive(0.0, 0.0, 0.0)
        result = Attempt(behaviour, event.success, event.precondition, n)
        if event.success and name == "open_gripper":
            for _ in range(self.cfg.settle_ticks):
                self.idle_tick()
            result.ticks += self.cfg.settle_ticks
            result.deposited = self.scene.target_in_container()
        return result

    def _relax(self) -> int:
        """Go off; idle ticks until the EB's CoS/CoD is below threshold again (its memory
        latches meanwhile). Returns the ticks spent."""
        self.arch.release()
        n = 0
        while not self.arch.settled() and n < MAX_RELAX_TICKS:
            self.idle_tick()
            n += 1
        self.arch.finish()
        return n

    def idle_tick(self) -> None:
        """A tick without motor commands from an EB (the motors hold, the fields evolve)."""
        self.sense()
        self.bot.apply()
        self.arch.step(0.0)
        self._physics()

    def _physics(self) -> None:
        self.sim.step(self.cfg.substeps)
        self.ticks += 1
        for obs in self.observers:
            obs(self)

    # ----- sensing ------------------------------------------------------------------------
    def sense(self, frame: bool = False) -> None:
        """Odometry, joints, grip force, camera -> perceptual-field input, target localisation.

        The camera renders every tick while a vision EB is active (or if ``frame``), else every
        ``camera.idle_every`` ticks."""
        cfg = self.cfg
        self.pose, self.arm_q, self.finger_q = self.bot.joint_positions()
        self.grip_forces = self.bot.grip_forces()
        cam = cfg.camera
        if frame or self.active in VISION or self.ticks % cam.idle_every == 0:
            rgb, _ = sensors.camera_image(self.sim, self.bot, cam)
            rgb = self.sensor_noise.rgb(rgb, self.noise_rng)
            self.rgb = rgb
            counts = hue_histogram(rgb, cfg.perception.hue_bins, cam.min_saturation,
                                   cam.min_value)
            self.arch.set_percept(colour_input(counts, cfg.perception.input_gain,
                                               cfg.perception.saturation_count))
        self.profile = self.arch.column_profile()
        if self.profile.max() > 0.5:
            # the RGB-D camera localises the object its perceptual peak stands for (idealised)
            self.target_estimate = self.scene.target_position()

    def ir_scan(self, deposit: bool) -> tuple[np.ndarray, np.ndarray]:
        """IR ranges and angles; the current goal (target + pedestal, or container) is free."""
        s = self.sim
        if deposit:
            ignore = {s.uid("container")}
        else:
            ignore = {s.uid(self.scene.target), s.uid(self.scene.target_support)}
        ranges, angles = sensors.ir_scan(self.sim, self.bot, self.cfg.motion.ir_range, ignore)
        return self.sensor_noise.ir(ranges, self.cfg.motion.ir_range, self.noise_rng), angles

    @property
    def holding(self) -> bool:
        """Finger force feedback says an object is held: both fingers press on something."""
        return bool(self.grip_forces.min() >= self.cfg.motion.grip_threshold)
