"""Motor dynamics and graded sensory evidence of the seven elementary behaviours.

Each controller is started when its EB is tasked and ticked once per behaviour tick. It reads
the robot's senses through the small :class:`Senses` protocol (never the simulator or the
scene's ground truth) and returns a :class:`Command`: base velocity, arm and finger *rates*
from its behavioural dynamics, plus graded evidence (0..1) for its CoS node and for its loss
node (sensory failure: object lost, target lost, collision). The world multiplies every rate
by the active EB's intention gate before it reaches a motor, so nothing moves below threshold;
the CoS and CoD nodes decide by their own dynamics (no threshold here decides success).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from dftseq.bullet import dynamics as dyn
from dftseq.bullet.architecture import heading_angles
from dftseq.bullet.robot import ARM_VELOCITY, FINGER_OPEN
from dftseq.spec.bullet_section import BulletSection

PLATFORM_X = 0.156  # joint-1 axis ahead of the base centre
PEDESTAL_RADIUS = 0.085  # half-diagonal of a pedestal: the target goal's extent for the IR fade
CARRY_SEARCH_OMEGA = 1.5  # rad/s: turning to find the container (the block is held)
# m: the reach goal this far off the arm's plane (or beyond the stretched arm) is out of
# reach; the correct sequence leaves it within 5 mm of the plane and 22 cm inside reach
REACH_MARGIN = 0.03
OUT_OF_RANGE = 0.02  # rad past arm joint 1's limit before orient arm reports it
COLLISION_FORCE = 2.0  # N of bumper force that make the collision evidence ~0.76
# m/s: the finger position command's rate; the motor moves the fingers at finger_speed and
# presses with finger_force once the command is past the contact
FINGER_COMMAND_RATE = 0.5
FULL_TURN = 2.2 * np.pi  # rad: visual search has seen everything (a full turn and a margin)
SPEED_TAU = 0.25  # s: time constant of the base's speed dynamics while speeding up
# s: ... while slowing down: critically damped with the approach's gain (4 tau v_max = 0.15 m)
BRAKE_TAU = 0.0625
TURN_TAU = 0.25  # s: time constant of the turning rate's dynamics (a held block swings)
ACCELERATION = 2.0  # m/s^2: the speed dynamics' translational rate limit (x the gate)
# m/s: the approaches' CoS waits until the base's speed (odometry) has relaxed below this, so
# the base is at rest when the go signal is withdrawn (no stop within one tick)
STOPPED_SPEED = 0.05
# x the approach tolerance: approach deposit's speed dead zone, so the base rests inside the
# tolerance before it meets the container's wall (approach target: none, it stops at the goal)
STOP_WITHIN = 0.8
# m: approach deposit holds the block this much short of the container's centre (on the line
# from the base): the base front then clears the near wall by 5.5 cm instead of 1.5 cm (an
# oblique approach hit the wall with a base corner), and the block still drops >= 5 cm inside
DEPOSIT_SHORT = 0.04
WALL_CLEARANCE = 0.03  # m between the carried block's underside and the highest wall top
OPEN_GAP = 0.0008  # m short of the finger limit that counts as open
DEPOSIT_BACK_OFF = 0.30  # m the base backs off after release before looking (sensed deposit)
DEPOSIT_BACK_SPEED = 0.25  # m/s
DEPOSIT_LOOK_TICKS = 9  # ticks of looking (>= 2 camera frames at camera.idle_every 4)
NOT_DEPOSITED = "block not seen in container"  # open gripper's sensed-deposit cause


class Senses(Protocol):
    """What a controller may read: proprioception, exteroception, percepts, estimates."""

    cfg: BulletSection
    rng: np.random.Generator
    tick_dt: float
    gate: float  # the active EB's motor gate this tick (its intention's output, not a sense)
    pose: np.ndarray  # odometry (x, y, yaw): the robot's estimate (drifts with wheel slip)
    base_speed: float  # odometry: the base's translational speed over the last tick, m/s
    arm_q: np.ndarray  # joints 1-4
    finger_q: np.ndarray  # finger openings
    grip_forces: np.ndarray  # contact force on each finger pad
    bumper: float  # contact force on base and arm links (not the finger pads)
    profile: np.ndarray  # perceptual field output over the image columns
    target_estimate: np.ndarray | None  # localised target (RGB-D), odometry's frame
    container_estimate: np.ndarray | None  # localised container (RGB-D), odometry's frame

    def heading_output(self) -> np.ndarray: ...

    def memory(self) -> float: ...  # the active approach's working memory output (0..1)

    def goal_peak(self) -> float: ...  # its percept's peak output (target or container field)

    def tcp_position(self) -> np.ndarray: ...  # odometry's frame (kinematics on ``pose``)

    def shoulder_frame(self) -> tuple[np.ndarray, np.ndarray]: ...  # odometry's frame

    def ir_scan(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...


@dataclass
class Command:
    """One tick's motor rates (before the intention gate) and sensory evidence."""

    base: tuple[float, float, float] = (0.0, 0.0, 0.0)  # vx, vy (body frame), omega
    arm: np.ndarray = field(default_factory=lambda: np.zeros(4))  # joint rates, rad/s
    fingers: float = 0.0  # opening rate, m/s
    cos: float = 0.0  # CoS evidence
    failure: float = 0.0  # sensory failure evidence
    cause: str = ""  # which evidence ``failure`` is (the strongest one; "" if none)

    def scaled(self, g: float) -> Command:
        return Command(tuple(g * v for v in self.base), g * self.arm, g * self.fingers,
                       self.cos, self.failure, self.cause)

    def magnitude(self) -> float:
        return float(np.abs(self.base).sum() + np.abs(self.arm).sum() + abs(self.fingers))


class Controller(Protocol):
    """``start`` when the EB is tasked; ``tick`` returns the motor rates and evidence."""

    def start(self, w: Senses) -> None: ...

    def tick(self, w: Senses) -> Command: ...


def below(x: float, tol: float, width: float) -> float:
    """Graded evidence that ``x`` is below ``tol``: 1 / (1 + exp((x - tol) / width))."""
    return float(1.0 / (1.0 + np.exp(np.clip((x - tol) / width, -50.0, 50.0))))


def gripping(w: Senses) -> float:
    """Graded evidence that both fingers press (weaker finger's force above the threshold)."""
    return below(w.cfg.motion.grip_threshold, float(w.grip_forces.min()), 0.5)


def collision(w: Senses) -> float:
    """Graded evidence of a collision of base or arm with anything (bumper force)."""
    return float(np.tanh(w.bumper / COLLISION_FORCE))


def strongest(**evidence: float) -> tuple[float, str]:
    """The strongest failure evidence and its name (names use ``_`` for spaces)."""
    name = max(evidence, key=lambda k: evidence[k])
    return evidence[name], name.replace("_", " ")


def target_lost(w: Senses) -> float:
    """Graded evidence that the perceptual peak is gone."""
    return float(1.0 - min(1.0, w.profile.max()))


def forgotten(w: Senses) -> float:
    """Graded evidence that neither the percept (the target field for approach target, the
    container field for approach deposit) nor the working memory holds the goal:
    1 - max(percept peak, memory output). A short loss of the percept is bridged by the
    memory; once the memory has expired the evidence is 1."""
    return float(1.0 - max(w.goal_peak(), w.memory()))


class VisualSearch:
    """Turning set by the heading intention field's output (an attractor at the perceived
    target's bearing); while the field has no peak, turning in a pseudo-random direction.

    Failure evidence (issue 19 item 2): the base has turned a full circle (odometry yaw,
    :data:`FULL_TURN`) without a target peak in the perceptual field: "no target in a full
    turn". The turned angle restarts whenever the peak is there."""

    def start(self, w: Senses) -> None:
        self.direction = 1.0 if w.rng.random() < 0.5 else -1.0
        self.yaw = float(w.pose[2])
        self.turned = 0.0  # rad turned since the target peak was last seen

    def tick(self, w: Senses) -> Command:
        m = w.cfg.motion
        out = w.heading_output()
        ang = heading_angles(out.size)
        total = float(out.sum())
        seen = min(total, 1.0)
        omega = (m.heading_gain * float(np.sum(out * np.sin(ang))) / max(total, 1.0)
                 + (1.0 - seen) * self.direction * m.search_omega)
        yaw = float(w.pose[2])
        step = abs(float(dyn.wrap(yaw - self.yaw)))
        self.yaw = yaw
        self.turned = 0.0 if float(w.profile.max()) > 0.5 else self.turned + step
        failure = 1.0 - below(self.turned, FULL_TURN, 0.05)
        return Command(base=(0.0, 0.0, float(np.clip(omega, -m.omega_max, m.omega_max))),
                       failure=failure, cause="no target in a full turn")


def arm_plane(w: Senses) -> tuple[float, float]:
    """The TCP's radial distance and height relative to the shoulder, in the arm's plane."""
    shoulder, u = w.shoulder_frame()
    d = w.tcp_position() - shoulder
    return float(d @ u), float(d[2])


def carry_lift(w: Senses, z0: float) -> float:
    """How far approach deposit lifts the TCP above the grasp height ``z0`` (shoulder frame):
    ``motion.lift``, or more if that would leave the block's underside less than
    :data:`WALL_CLEARANCE` above the highest container wall (a block grasped from the floor;
    from the default pedestals ``motion.lift`` clears the walls by 2 cm more than that)."""
    shoulder_z = float(w.shoulder_frame()[0][2])
    scene = w.cfg.resolved_scene()
    wall = max(c.wall_height for c in scene.containers)
    half = 0.5 * max(b.size for b in scene.blocks)
    needed = wall + WALL_CLEARANCE + half - shoulder_z - z0
    return max(float(w.cfg.motion.lift), needed)


def plane_rates(w: Senses, dr: float, dz: float) -> np.ndarray:
    """Resolved rates of joints 2-4 for a TCP error (dr, dz) in the arm plane, pointing down."""
    m = w.cfg.motion
    q = w.arm_q[1:]
    err = np.array([dr, dz, np.pi - dyn.planar_fk(q)[2]])
    rates = dyn.dls_rates(q, err, m.reach_gain, m.reach_damping)
    return np.clip(rates, -ARM_VELOCITY, ARM_VELOCITY)


def reach_rates(w: Senses, goal: np.ndarray) -> tuple[np.ndarray, float]:
    """Resolved rates moving the TCP to world point ``goal``; and the TCP's distance to it."""
    shoulder, u = w.shoulder_frame()
    tcp = w.tcp_position()
    rates = plane_rates(w, float((goal - tcp) @ u), float(goal[2] - tcp[2]))
    return rates, float(np.linalg.norm(goal - tcp))


def braking_distance(v_max: float, speed_distance: float) -> float:
    """The distance scale of the approach's speed, v_max tanh(err / d): at least 4 tau v_max
    (tau = :data:`BRAKE_TAU`), so the slowing speed dynamics follow it critically damped -
    gain v_max / d <= 1 / (4 tau) - and the base comes to rest at the goal without overshoot
    (issue 19 item 4)."""
    return max(speed_distance, 4.0 * BRAKE_TAU * v_max)


class Approach:
    """Bring a body-fixed point onto a goal: heading attractor + speed dynamics + IR forcelets
    that fade where the IR sees the goal itself. Approach deposit first lifts the held block
    into the carry posture (the base's speed is gated by the lift) and turns to find the
    container while it has not been localised."""

    def __init__(self, deposit: bool) -> None:
        self.deposit = deposit

    def start(self, w: Senses) -> None:
        self.direction = 1.0 if w.rng.random() < 0.5 else -1.0
        self.velocity = np.zeros(3)  # speed dynamics state: body (vx, vy, omega)
        self.remembered = False  # the working memory has held the goal in this attempt
        if self.deposit:  # the carry posture: the grasp's reach, lifted
            self.point = dyn.world_to_body(w.pose, w.tcp_position())
            self.r0, self.z0 = arm_plane(w)
            self.lift = carry_lift(w, self.z0)
        else:
            self.point = np.array([w.cfg.motion.grasp_distance, 0.0])

    def goal(self, w: Senses) -> tuple[np.ndarray | None, float]:
        if self.deposit:
            k = w.cfg.container
            est = w.container_estimate
            radius = 1.2 * (k.inner / 2 + k.wall)
            if est is None:
                return None, radius
            d = est[:2] - w.pose[:2]
            return est[:2] - DEPOSIT_SHORT * d / max(float(np.hypot(*d)), 1e-9), radius
        est = w.target_estimate
        return (None if est is None else est[:2]), PEDESTAL_RADIUS

    def tick(self, w: Senses) -> Command:
        m = w.cfg.motion
        arm = np.zeros(4)
        lifted = 1.0
        if self.deposit:
            r, z = arm_plane(w)
            arm[1:] = plane_rates(w, self.r0 - r, self.z0 + self.lift - z)
            lifted = float(np.clip((z - self.z0 - m.lift_clearance) / 0.01, 0.0, 1.0))
        goal, radius = self.goal(w)
        failure, cause = self.failure(w)
        if goal is None:  # not localised (the container): turn to find it
            omega = lifted * self.direction * CARRY_SEARCH_OMEGA
            return Command(base=self.relax(w, (0.0, 0.0, omega)), arm=arm, failure=failure,
                           cause=cause)
        vx, vy, omega = dyn.approach_command(w.pose, self.point, goal, m.v_max, m.heading_gain,
                                             braking_distance(m.v_max, m.speed_distance),
                                             self.dead_zone(m.approach_tolerance))
        ranges, angles, origins = w.ir_scan()
        fade = dyn.goal_fade(ranges, angles, origins, dyn.world_to_body(w.pose, goal), radius)
        omega += dyn.ir_forcelets(ranges, angles, m.ir_range, m.ir_strength, m.ir_decay,
                                  m.ir_sigma, fade)
        omega = float(np.clip(omega, -m.omega_max, m.omega_max))
        err = float(np.linalg.norm(dyn.body_point_world(w.pose, self.point) - goal))
        base = self.relax(w, (lifted * vx, lifted * vy, omega))
        cos = lifted * below(err, m.approach_tolerance, 0.2 * m.approach_tolerance) \
            * below(w.base_speed, STOPPED_SPEED, 0.2 * STOPPED_SPEED)
        return Command(base=base, arm=arm, cos=cos, failure=failure, cause=cause)

    def dead_zone(self, tolerance: float) -> float:
        """Approach deposit's speed dead zone (0 for approach target)."""
        return STOP_WITHIN * tolerance if self.deposit else 0.0

    def relax(self, w: Senses, desired: tuple[float, float, float]) -> tuple[float, ...]:
        """Gated speed dynamics: tau dv/dt = g (v_desired - v), g the motor gate (tau
        :data:`SPEED_TAU` speeding up and :data:`BRAKE_TAU` slowing down for the translation,
        whose rate is also limited to g :data:`ACCELERATION`; :data:`TURN_TAU` for turning).

        The gate acts on the integration itself, so while the intention is below threshold
        (g = 0) the internal speed stays where it is - at rest from :meth:`start` - and the
        base does not jerk to a speed built up behind a closed gate."""
        g = float(np.clip(w.gate, 0.0, 1.0))
        want = np.asarray(desired, dtype=float)
        brake = np.hypot(want[0], want[1]) < np.hypot(self.velocity[0], self.velocity[1])
        tau = np.array([BRAKE_TAU if brake else SPEED_TAU] * 2 + [TURN_TAU])
        dv = (want - self.velocity) * (g * w.tick_dt / tau)
        limit = g * ACCELERATION * w.tick_dt
        norm = float(np.hypot(dv[0], dv[1]))
        if norm > limit:
            dv[:2] *= limit / norm
        self.velocity += dv
        return tuple(float(v) for v in self.velocity)

    def speed(self) -> float:
        """The internal translational speed (the speed dynamics' state), m/s."""
        return float(np.hypot(self.velocity[0], self.velocity[1]))

    def failure(self, w: Senses) -> tuple[float, str]:
        """Approach deposit: the block slipped out of the fingers, or the container, once
        its working memory held it, is neither seen nor remembered ("container memory
        lost"); approach target: the target is not in the perceptual field ("target lost")
        or, once the working memory held it, neither seen nor remembered any more ("target
        memory lost"); both: a collision."""
        self.remembered = self.remembered or w.memory() > 0.5
        if self.deposit:
            lost = forgotten(w) if self.remembered else 0.0
            return strongest(grip_lost=1.0 - gripping(w), container_memory_lost=lost,
                             collision=collision(w))
        if self.remembered:
            return strongest(target_memory_lost=forgotten(w), collision=collision(w))
        return strongest(target_lost=target_lost(w), collision=collision(w))


class TargetArm:
    """Base of the arm EBs that act on the localised target: no motion and no CoS evidence
    while the target is unknown; a collision of the arm is failure evidence, and so is a
    target the EB cannot bring the arm to (:meth:`unreachable`, from the target estimate and
    the joint angles)."""

    cause = ""  # the name of :meth:`unreachable`'s evidence

    def start(self, w: Senses) -> None:
        pass

    def tick(self, w: Senses) -> Command:
        if w.target_estimate is None:
            return Command(failure=collision(w), cause="collision")
        cmd = self.act(w, w.target_estimate)
        cmd.failure, cmd.cause = strongest(collision=collision(w),
                                           **{self.cause: self.unreachable(w, w.target_estimate)})
        return cmd

    def act(self, w: Senses, target: np.ndarray) -> Command:
        raise NotImplementedError

    def unreachable(self, w: Senses, target: np.ndarray) -> float:
        raise NotImplementedError


def platform_angle(w: Senses, target: np.ndarray) -> float:
    """The arm joint 1 angle that points the arm at ``target`` (rad, in (-pi, pi])."""
    p = dyn.world_to_body(w.pose, target)
    return float(np.arctan2(p[1], p[0] - PLATFORM_X))


class OrientArm(TargetArm):
    """Arm-platform attractor: joint 1 turns until base-gripper and base-target align."""

    cause = "target_outside_joint_range"

    def act(self, w: Senses, target: np.ndarray) -> Command:
        m = w.cfg.motion
        err = float(dyn.wrap(platform_angle(w, target) - w.arm_q[0]))
        arm = np.zeros(4)
        arm[0] = dyn.platform_rate(err, m.arm_gain, ARM_VELOCITY)
        tol = m.orient_tolerance
        return Command(arm=arm, cos=below(abs(err), tol, 0.2 * tol))

    def unreachable(self, w: Senses, target: np.ndarray) -> float:
        """Evidence that the angle joint 1 needs lies beyond its limit (the target almost
        straight behind the platform)."""
        beyond = abs(platform_angle(w, target)) - dyn.PLATFORM_LIMIT
        return 1.0 - below(beyond, OUT_OF_RANGE, 0.2 * OUT_OF_RANGE)


def reach_excess(w: Senses, goal: np.ndarray) -> float:
    """How far (m) the reach ``goal`` lies outside what joints 2-4 can reach: the larger of
    its distance from the arm's vertical plane (joint 1 not turned to it) and its distance
    from the shoulder beyond the stretched arm (upper arm, forearm and wrist-to-TCP); 0 for a
    goal in the plane and within reach."""
    shoulder, u = w.shoulder_frame()
    d = goal - shoulder
    off_plane = float(abs(u[0] * d[1] - u[1] * d[0]))
    beyond = float(np.hypot(d[:2] @ u[:2], d[2])) - float(dyn.L_ARM.sum())
    return max(off_plane, beyond)


class Reach(TargetArm):
    """Resolved-rate reaching of joints 2-4: the TCP to just above the target, pointing down."""

    cause = "target_out_of_reach"

    def act(self, w: Senses, target: np.ndarray) -> Command:
        m = w.cfg.motion
        arm = np.zeros(4)
        arm[1:], err = reach_rates(w, self.goal(w, target))
        return Command(arm=arm, cos=below(err, m.reach_tolerance, 0.2 * m.reach_tolerance))

    @staticmethod
    def goal(w: Senses, target: np.ndarray) -> np.ndarray:
        return target + np.array([0.0, 0.0, w.cfg.motion.reach_above])

    def unreachable(self, w: Senses, target: np.ndarray) -> float:
        """Evidence that the goal is out of the arm's reach (:func:`reach_excess` above
        :data:`REACH_MARGIN`): the base not close enough, or joint 1 not turned to it."""
        excess = reach_excess(w, self.goal(w, target))
        return 1.0 - below(excess, REACH_MARGIN, 0.05 * REACH_MARGIN)


class Gripper:
    """Fingers driven closed or open: the position command moves (gated) towards the end,
    the motor follows at limited speed and force.

    CoS evidence: closing, the weaker finger's contact force above the threshold; opening,
    both fingers at the limit. Failure evidence when closing: fingers shut on nothing.

    Without scene resets (``bullet.reset`` robot or none) closing starts by opening fingers
    that are shut on nothing (a failed grasp left them so). With ``bullet.sensed_deposit``
    opening is followed by the deposit check (:meth:`check_deposit`): the base backs off until
    the floor in front of the container is in view, then the CoS needs the target's colour
    absent from the perceptual field, and its presence is failure evidence ("block not seen in
    container": it lies outside). The camera (15 cm up) cannot see over the 13 cm walls, so
    the block inside is sensed as released there and not seen outside.
    """

    def __init__(self, close: bool) -> None:
        self.close = close
        self.reopen = False  # closing: open shut fingers first (set by start)
        self.sensed = False  # opening: check the deposit (set by start)
        self.origin: np.ndarray | None = None  # odometry where the deposit check began
        self.looked = 0  # ticks spent looking after backing off

    def start(self, w: Senses) -> None:
        shut = float(w.finger_q.min()) < FINGER_OPEN - OPEN_GAP
        self.reopen = self.close and w.cfg.reset != "scene" and shut and gripping(w) < 0.5
        self.sensed = not self.close and w.cfg.deposit_sensed
        self.origin = None
        self.looked = 0

    def tick(self, w: Senses) -> Command:
        if self.close and self.reopen:
            if FINGER_OPEN - float(w.finger_q.min()) > OPEN_GAP:
                return Command(fingers=FINGER_COMMAND_RATE)
            self.reopen = False
        if self.close:
            grip = gripping(w)
            empty = below(float(w.finger_q.max()), 0.002, 0.0005) * (1.0 - grip)
            failure, cause = strongest(empty_grasp=empty, collision=collision(w))
            return Command(fingers=-FINGER_COMMAND_RATE, cos=grip, failure=failure, cause=cause)
        gap = FINGER_OPEN - float(w.finger_q.min())
        opened = below(gap, 0.0008, 0.0002)
        if not self.sensed:
            return Command(fingers=FINGER_COMMAND_RATE, cos=opened)
        return self.check_deposit(w, opened)

    def check_deposit(self, w: Senses, opened: float) -> Command:
        """Back off ``DEPOSIT_BACK_OFF`` (odometry) once the fingers are open, look for
        ``DEPOSIT_LOOK_TICKS``, then: target colour not seen -> CoS, seen -> failure."""
        if opened < 0.5:
            return Command(fingers=FINGER_COMMAND_RATE)
        if self.origin is None:
            self.origin = w.pose[:2].copy()
        backed = float(np.hypot(*(w.pose[:2] - self.origin)))
        if backed < DEPOSIT_BACK_OFF:
            return Command(base=(-DEPOSIT_BACK_SPEED, 0.0, 0.0), fingers=FINGER_COMMAND_RATE)
        self.looked += 1
        if self.looked < DEPOSIT_LOOK_TICKS:
            return Command(fingers=FINGER_COMMAND_RATE)
        seen = block_seen(w)
        return Command(fingers=FINGER_COMMAND_RATE, cos=opened * (1.0 - seen),
                       failure=seen, cause=NOT_DEPOSITED)


def block_seen(w: Senses) -> float:
    """Graded evidence that the target's colour is in view (the perceptual field's peak)."""
    return float(min(1.0, max(0.0, float(w.profile.max()))))


def controllers() -> dict[str, Controller]:
    """A fresh controller for each known behaviour name."""
    return {
        "visual_search": VisualSearch(),
        "approach_target": Approach(deposit=False),
        "orient_arm": OrientArm(),
        "reach": Reach(),
        "close_gripper": Gripper(close=True),
        "approach_deposit": Approach(deposit=True),
        "open_gripper": Gripper(close=False),
    }


def controller(kind: str) -> Controller:
    """A fresh controller for an EB of ``kind``."""
    return controllers()[kind]


NEEDS_TARGET = {"approach_target", "orient_arm", "reach"}
