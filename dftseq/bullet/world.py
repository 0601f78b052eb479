"""The youBot world at the time-step level: sense, act, integrate the EBs, step the physics.

The world composes the parts panda-gym separates: the simulator (:class:`~dftseq.bullet.sim.Sim`),
the robot (:class:`~dftseq.bullet.robot.YouBot`: joints, motors, sensors), the scene
(:class:`~dftseq.bullet.scene.Scene`: named bodies built from the spec) and the task
(:class:`~dftseq.bullet.task.Task`: the goal check, rewards, resets), plus the EB architecture
and controllers. One behaviour tick = ``substeps`` physics steps (240 Hz / 8 = 30 Hz by
default): the camera is rendered, the perceptual field gets its input, the active EB's
controller sets the motors, the architecture makes one Euler step, then the physics advances.
:meth:`BulletWorld.attempt` runs one EB until its CoS or CoD node is above threshold - the
stable state the learner sees. :meth:`BulletWorld.reset` re-poses the robot and the scene
(when the task says so: :meth:`~dftseq.bullet.task.Task.resets_after`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from dftseq.bullet import sensors
from dftseq.bullet.architecture import (
    DEPOSIT_PERCEPT,
    MAX_RELAX_TICKS,
    PERCEPT,
    Architecture,
    EBWiring,
)
from dftseq.bullet.attempt import Attempt, failure_cause
from dftseq.bullet.behaviours import Command, controller, controllers
from dftseq.bullet.localise import cut_by_bottom_edge, locate, locate_box
from dftseq.bullet.perception import (
    colour_input,
    colour_mask,
    column_bearing,
    horizontal_fov,
    hue_band,
    hue_histogram,
)
from dftseq.bullet.robot import FINGER_OPEN, YouBot
from dftseq.bullet.scene import Scene, hue_of
from dftseq.bullet.sim import Sim
from dftseq.bullet.task import Task
from dftseq.errors import UserError
from dftseq.spec.binding import NEEDS_SEARCH, SEARCH, Binding
from dftseq.spec.bullet_section import OdometryNoise
from dftseq.spec.model import TaskSpec

KNOWN = tuple(controllers())  # the behaviours this world has controllers for, in sequence order
SETTLE_STEPS = 24  # physics steps after a reset before the first tick
VISION = {"visual_search", "approach_target"}  # EBs driven by the perceptual field
DEPOSIT = "approach_deposit"  # driven by the container field
# m: approach deposit renders every tick until the container is localised nearer than this
# (then every ``camera.idle_every`` ticks; it is re-localised in every frame)
CONTAINER_NEAR = 0.85


TickObserver = Callable[["BulletWorld"], None]


def wiring(bindings: tuple[Binding, ...], scene: Scene,
           preconditions: dict[str, list[str]]) -> list[EBWiring]:
    """The architecture's view of the bound EBs: each one's target hue and the EBs whose CoS
    memory it needs - the task's ``preconditions`` entry if it has one, else (approach
    target, orient arm, reach) the visual search bound to the same block."""
    search = {b.target: b.name for b in bindings if b.kind == SEARCH}
    out = []
    for b in bindings:
        needs = tuple(preconditions.get(b.name, ()))
        if b.name not in preconditions and b.kind in NEEDS_SEARCH and b.target in search:
            needs = (search[b.target],)
        out.append(EBWiring(b.name, b.kind, hue_of(scene.blocks[b.target].colour), needs))
    return out


def noise_stream(world_seed: np.random.SeedSequence, key: int = 7) -> np.random.Generator:
    """The sensors' own random stream (``key`` 7; 8: the odometry's wheel slip): switching
    noise on leaves the layouts and the other noise unchanged."""
    return np.random.default_rng(np.random.SeedSequence(
        world_seed.entropy, spawn_key=(*world_seed.spawn_key, key)))


class BulletWorld:
    """Simulator, robot, scene, task and the EB architecture of one trial."""

    def __init__(self, spec: TaskSpec, world_seed: np.random.SeedSequence,
                 noise_seed: np.random.SeedSequence, gui: bool = False) -> None:
        """``gui``: show the physics in pybullet's window (needs a display)."""
        self.bindings = spec.bindings()
        unknown = [b.kind for b in self.bindings if b.kind not in KNOWN]
        if unknown:
            raise UserError(f"world bullet has no behaviour {unknown[0]!r}",
                            hint=f"the youBot's behaviours are: {', '.join(KNOWN)}")
        cfg = self.cfg = spec.bullet
        self.behaviours = tuple(spec.behaviours)
        self.binding: Binding = self.bindings[0]  # the EB started last (its objects are sought)
        self.timeout = int(spec.failure.timeout)
        self.rng = np.random.default_rng(world_seed)
        self.sim = Sim(cfg.physics_hz, cfg.solver_iterations, gui=gui)
        self.scene = Scene(self.sim, cfg)
        self.bot = YouBot(self.sim, noise_stream(world_seed), cfg.robot_urdf,
                          cfg.motion.finger_force, cfg.motion.finger_speed,
                          odometry_rng=noise_stream(world_seed, 8))
        self.bot.odometry.noise = cfg.odometry_noise
        for block in self.scene.blocks:  # the grip holds in a turn (sim.friction_anchor)
            self.sim.friction_anchor(self.sim.uid(block), [-1])
        self.task = Task(spec)
        cam = cfg.camera
        self.hfov = horizontal_fov(cam.fov, cam.width, cam.height)
        self.bearings = np.array([column_bearing(c, cam.width, self.hfov)
                                  for c in range(cam.width)])
        self.arch = Architecture(wiring(self.bindings, self.scene, spec.preconditions),
                                 cam.width, cfg.perception, self.timeout, noise_seed)
        self.controllers = {b.name: controller(b.kind) for b in self.bindings}
        self.tick_dt = cfg.substeps / cfg.physics_hz
        self.ticks = 0  # world time steps since creation
        self.observers: list[TickObserver] = []
        self.rgb: np.ndarray | None = None
        self.pose = np.zeros(3)  # the robot's pose estimate (odometry), read at every sense()
        self._settled = True
        self.reset()

    # ----- episode ------------------------------------------------------------------------
    def reset(self) -> None:
        """Robot pose, arm, gripper and every scene body back to a (jittered) start layout;
        the odometry is homed at the robot's start pose (its drift starts from zero)."""
        self.arch.forget()
        lay = self.scene.reset(self.rng)
        self.bot.reset(tuple(lay.robot), np.array(self.cfg.motion.rest_arm))  # ground truth
        self.sim.step(SETTLE_STEPS)
        self.estimates: dict[str, np.ndarray] = {}  # localised objects (world frame), by name
        self.command = Command()
        self.gate = 0.0
        self._settled = True  # the first odometry reading after a reset gives no speed
        self.sense(frame=True)

    def close(self) -> None:
        self.sim.close()

    @property
    def sensor_noise(self) -> sensors.SensorNoise:
        """The robot's sensor noise (``dftseq evaluate --perturb noise`` switches it on)."""
        return self.bot.noise

    @sensor_noise.setter
    def sensor_noise(self, noise: sensors.SensorNoise) -> None:
        self.bot.noise = noise

    @property
    def odometry_noise(self) -> OdometryNoise:
        """The wheel slip on the robot's pose estimate (``bullet.odometry_noise``; ``dftseq
        evaluate --perturb noise`` switches it on)."""
        return self.bot.odometry.noise

    @odometry_noise.setter
    def odometry_noise(self, noise: OdometryNoise) -> None:
        self.bot.odometry.noise = noise

    @property
    def active(self) -> str | None:
        """The EB with the go signal (or being released after its event), else None."""
        b = self.arch.active
        return None if b is None else self.behaviours[b]

    @property
    def active_kind(self) -> str | None:
        """The kind of the active EB (spec/binding.py), else None."""
        b = self.arch.active
        return None if b is None else self.bindings[b].kind

    # ----- the objects of the EB started last: what the senses localise ---------------------
    @property
    def target_hue(self) -> float:
        return hue_of(self.scene.blocks[self.binding.target].colour)

    @property
    def container_hue(self) -> float:
        return hue_of(self.scene.containers[self.binding.container].colour)

    @property
    def target_estimate(self) -> np.ndarray | None:
        """Where the senses last localised the current EB's block (None: not yet)."""
        return self.estimates.get(self.binding.target)

    @target_estimate.setter
    def target_estimate(self, p: np.ndarray | None) -> None:
        self._estimate(self.binding.target, p)

    @property
    def container_estimate(self) -> np.ndarray | None:
        """Where the senses last localised the current EB's container (None: not yet)."""
        return self.estimates.get(self.binding.container)

    @container_estimate.setter
    def container_estimate(self, p: np.ndarray | None) -> None:
        self._estimate(self.binding.container, p)

    def _estimate(self, name: str, p: np.ndarray | None) -> None:
        if p is None:
            self.estimates.pop(name, None)
        else:
            self.estimates[name] = p

    def attempt(self, behaviour: int) -> Attempt:
        """Run EB ``behaviour`` until its CoS (success) or CoD (failure) is stable."""
        name = self.behaviours[behaviour]
        ctrl = self.controllers[name]
        self.binding = self.bindings[behaviour]
        self.arch.start(name)
        ctrl.start(self)
        n = 0
        while True:
            if n > 3 * self.timeout + 100:  # the CoD timer guarantees an end; guard anyway
                raise RuntimeError(f"{name}: neither CoS nor CoD after {n} ticks")
            self.sense()
            self.gate = self.arch.motor_gate()
            cmd = ctrl.tick(self)
            self.actuate(cmd)
            event = self.arch.step(cmd.cos, cmd.failure)
            sensory = (cmd.cause or "sensory") if self.arch.loss_active() else ""
            self._physics()
            n += 1
            if event is not None:
                break
        n += self._relax()
        result = Attempt(behaviour, event.success, event.precondition, n,
                         cause=failure_cause(event.success, event.precondition, sensory))
        if event.success and self.binding.kind == self.task.release:
            for _ in range(self.task.settle_ticks):
                self.idle_tick()
            result.ticks += self.task.settle_ticks
            result.deposited = self.task.deposited(self.scene)  # the reward: ground truth
            result.misplaced = not result.deposited and self.task.misplaced(self.scene)
        return result

    def actuate(self, cmd: Command) -> None:
        """The EB's motor rates, scaled by its intention gate, into the motors."""
        g = self.arch.motor_gate()
        self.command = cmd.scaled(g)
        c = self.command
        self.bot.drive(*c.base)
        self.bot.q_cmd = self.bot.q_cmd + c.arm * self.tick_dt
        self.bot.finger_cmd = float(np.clip(self.bot.finger_cmd + c.fingers * self.tick_dt,
                                            0.0, FINGER_OPEN))
        self.bot.apply()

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
        self.actuate(Command())
        self.arch.step(0.0)
        self._physics()

    def _physics(self) -> None:
        self.sim.step(self.cfg.substeps)
        self.ticks += 1
        for obs in self.observers:
            obs(self)

    # ----- sensing ------------------------------------------------------------------------
    def sense(self, frame: bool = False) -> None:
        """Odometry, joints, grip force, bumper, camera -> perceptual fields, localisation.

        The camera renders every tick while a vision EB is active (or if ``frame``), else every
        ``camera.idle_every`` ticks; depth is converted only while localising (the vision EBs:
        the target; they and approach deposit: the container, in every frame it is in view).
        Estimates are kept in the odometry's frame (the true world frame unless wheel slip is
        on) until the next reset."""
        cfg = self.cfg
        last = None if self._settled else self.pose
        truth, self.arm_q, self.finger_q = self.bot.joint_positions()
        self.pose = self.bot.odometry.update(truth)
        self.base_speed = 0.0 if last is None else \
            float(np.hypot(*(self.pose[:2] - last[:2]))) / self.tick_dt
        self._settled = False
        self.grip_forces = self.bot.grip_forces()
        self.bumper = self.bot.bumper()
        active = self.active_kind
        if frame or active in VISION or self._seeking_container() \
                or self.ticks % cfg.camera.idle_every == 0:
            self._look(active)
        self.profile = self.arch.column_profile()

    def _look(self, active: str | None) -> None:
        """One camera frame -> the perceptual fields' input; localise while an EB needs it."""
        cam, p = self.cfg.camera, self.cfg.perception
        self.frame, eye = self.bot.camera_image(cam)
        odo = self.bot.odometry
        self.frame.view = odo.view_matrix(self.frame.view)  # the camera where the robot
        self.eye = odo.to_estimate(eye)  # believes it is (its kinematics on its pose estimate)
        self.rgb = self.frame.rgb
        counts = hue_histogram(self.rgb, p.hue_bins, cam.min_saturation, cam.min_value)
        self.arch.set_percept(colour_input(counts, p.input_gain, p.saturation_count))
        self.arch.set_deposit_percept(colour_input(
            hue_band(counts, self.container_hue), p.input_gain, p.saturation_count))
        self.arch.set_heading_input(self.bearings)
        if active in VISION:
            self._localise_target()
        if active in VISION or active == DEPOSIT:
            self._localise_container()

    def _seeking_container(self) -> bool:
        """Approach deposit needs a frame every tick until the container is localised near."""
        if self.active_kind != DEPOSIT:
            return False
        est = self.container_estimate
        return est is None or np.hypot(*(est[:2] - self.pose[:2])) > CONTAINER_NEAR

    def _localise(self, profile: np.ndarray, hue: float, behind: float) -> np.ndarray | None:
        """World point of the object of colour ``hue`` in the columns of ``profile``'s peak
        (None while the object is cut by the image's bottom edge)."""
        cols = np.nonzero(profile > 0.5)[0]
        if cols.size == 0:
            return None
        cam = self.cfg.camera
        mask = colour_mask(self.rgb, hue, self.cfg.perception.hue_bins, cam.min_saturation,
                           cam.min_value, columns=cols)
        if cut_by_bottom_edge(mask):  # a truncated view: keep the last estimate
            return None
        depth = self.bot.metric_depth(self.frame) if self.bot.noise.depth_std > 0 else None
        return locate(self.frame, mask, cols, self.eye, depth, behind)

    def _localise_target(self) -> None:
        size = self.scene.blocks[self.binding.target].size
        p = self._localise(self.arch.column_profile(), self.target_hue, size / 2)
        if p is not None:
            self.target_estimate = p

    def _localise_container(self) -> None:
        """The container's centre from its nearest visible part (the near wall), at every
        range it is visible at (issue 19 item 2: re-localised up to the deposit, so a moved
        container is followed)."""
        cols = np.nonzero(self.arch.deposit_profile() > 0.5)[0]
        if cols.size == 0:
            return
        k = self.scene.sites.container(self.binding.container)
        cam = self.cfg.camera
        mask = colour_mask(self.rgb, self.container_hue, self.cfg.perception.hue_bins,
                           cam.min_saturation, cam.min_value, columns=cols)
        depth = self.bot.metric_depth(self.frame) if self.bot.noise.depth_std > 0 else None
        p = locate_box(self.frame, mask, cols, self.eye, k.inner / 2 + k.wall, k.wall_height,
                       self.container_estimate, depth)
        if p is not None:
            self.container_estimate = p

    def heading_output(self) -> np.ndarray:
        return self.arch.heading_output()

    def memory(self) -> float:
        """The active approach EB's working memory output (0 for the other EBs)."""
        active = self.active
        return 0.0 if active is None else self.arch.memory(active)

    def goal_peak(self) -> float:
        """The active approach's percept peak: the container field's for approach deposit,
        else the target field's (0..1)."""
        return self.arch.percept_peak(DEPOSIT_PERCEPT if self.active_kind == DEPOSIT else PERCEPT)

    def tcp_position(self) -> np.ndarray:
        """The TCP in the odometry's frame (forward kinematics on the pose estimate)."""
        return self.bot.odometry.to_estimate(self.bot.tcp_position())

    def shoulder_frame(self) -> tuple[np.ndarray, np.ndarray]:
        """The shoulder and arm-plane direction in the odometry's frame."""
        pos, u = self.bot.shoulder_frame()
        return self.bot.odometry.to_estimate(pos), self.bot.odometry.rotate(u)

    def ir_scan(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """IR ranges, body-frame angles and body-frame origins of the rays (every body)."""
        ranges, angles = self.bot.ir_scan(self.cfg.motion.ir_range)
        return ranges, angles, sensors.IR_ORIGINS

    @property
    def holding(self) -> bool:
        """Finger force feedback says an object is held: both fingers press on something."""
        return bool(self.grip_forces.min() >= self.cfg.motion.grip_threshold)
