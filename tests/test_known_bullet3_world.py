"""Known answers for the youBot world's bookkeeping (``dftseq.bullet.world``): the wiring of
bound EBs, the noise streams, what a reset leaves, when the camera renders, the motor
command arithmetic, the estimates, and the attempt loop with a scripted architecture and
controller (one world built per module; physics only where the answer needs it)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from dftseq.bullet import world as bw
from dftseq.bullet.architecture import DEPOSIT_PERCEPT, MAX_RELAX_TICKS, PERCEPT, EBWiring
from dftseq.bullet.behaviours import Command
from dftseq.bullet.physics_log import record, stop_recording
from dftseq.bullet.runner import trial_seeds
from dftseq.bullet.scene import hue_of
from dftseq.bullet.sensors import IR_ORIGINS, SensorNoise
from dftseq.bullet.world import KNOWN, BulletWorld
from dftseq.errors import UserError
from dftseq.spec.bullet_section import OdometryNoise
from dftseq.spec.model import TaskSpec

SEQ = list(KNOWN)
REST = (1.3, 0.0, -0.77, -1.21)  # motion.rest_arm


def _spec(bullet=None) -> TaskSpec:
    return TaskSpec(name="t", world="bullet", behaviours=SEQ, sequence=SEQ, bullet=bullet or {})


@pytest.fixture(scope="module")
def world():
    _, ws, ns = trial_seeds(3, 0)
    w = BulletWorld(_spec(), ws, ns)
    yield w
    w.close()


class Arch:
    """A scripted architecture: ``events`` maps a tick count to the event it ends on."""

    def __init__(self, active=None, gate=1.0, event_at=3, success=True, precondition=False,
                 loss=False, relax=2):
        self.active, self.gate = active, gate
        self.event_at, self.success, self.precondition = event_at, success, precondition
        self.loss, self.relax = loss, relax
        self.log: list = []
        self.n = 0

    def start(self, name):
        self.log.append(("start", name))

    def motor_gate(self):
        return self.gate

    def step(self, cos, failure=0.0):
        self.log.append(("step", cos, failure))
        self.n += 1
        if self.n == self.event_at:
            return SimpleNamespace(success=self.success, precondition=self.precondition)
        return None

    def loss_active(self):
        return self.loss

    def release(self):
        self.log.append(("release",))

    def settled(self):
        self.relax -= 1
        return self.relax < 0

    def finish(self):
        self.log.append(("finish",))

    def memory(self, name):
        return {"approach_target": 0.75}.get(name, 0.0)

    def percept_peak(self, which):
        return {PERCEPT: 0.25, DEPOSIT_PERCEPT: 0.5}[which]

    def heading_output(self):
        return np.array([1.0, 2.0])


class Ctrl:
    def __init__(self, cmd):
        self.cmd = cmd
        self.log = []

    def start(self, w):
        self.log.append("start")

    def tick(self, w):
        self.log.append("tick")
        return self.cmd


# ----------------------------------------------------------------------------- module
def test_constants():
    assert KNOWN == ("visual_search", "approach_target", "orient_arm", "reach",
                     "close_gripper", "approach_deposit", "open_gripper")
    assert bw.SETTLE_STEPS == 24 and sorted(bw.VISION) == ["approach_target", "visual_search"]
    assert bw.DEPOSIT == "approach_deposit" and bw.CONTAINER_NEAR == 0.85


def test_noise_stream_is_key_7_of_the_world_seed_and_8_for_odometry():
    ws = np.random.SeedSequence(11, spawn_key=(2, 1))
    a = bw.noise_stream(ws).random(3)
    b = np.random.default_rng(np.random.SeedSequence(11, spawn_key=(2, 1, 7))).random(3)
    assert a.tolist() == b.tolist()
    c = bw.noise_stream(ws, 8).random(3)
    d = np.random.default_rng(np.random.SeedSequence(11, spawn_key=(2, 1, 8))).random(3)
    assert c.tolist() == d.tolist() and a.tolist() != c.tolist()


def test_wiring_of_the_plain_sequence(world):
    yellow = hue_of("yellow")
    got = bw.wiring(world.bindings, world.scene, {})
    assert got == [EBWiring("visual_search", "visual_search", yellow, ()),
                   EBWiring("approach_target", "approach_target", yellow, ("visual_search",)),
                   EBWiring("orient_arm", "orient_arm", yellow, ("visual_search",)),
                   EBWiring("reach", "reach", yellow, ("visual_search",)),
                   EBWiring("close_gripper", "close_gripper", yellow, ()),
                   EBWiring("approach_deposit", "approach_deposit", yellow, ()),
                   EBWiring("open_gripper", "open_gripper", yellow, ())]


def test_wiring_takes_the_tasks_preconditions_first(world):
    got = bw.wiring(world.bindings, world.scene, {"reach": ["orient_arm", "approach_target"],
                                                  "close_gripper": ["reach"]})
    assert got[3].needs == ("orient_arm", "approach_target") and got[4].needs == ("reach",)
    assert got[1].needs == ("visual_search",)
    got = bw.wiring(world.bindings, world.scene, {"approach_target": []})
    assert got[1].needs == ()  # given empty: nothing, not the search
    no_search = [b for b in world.bindings if b.kind != "visual_search"]
    assert all(w.needs == () for w in bw.wiring(no_search, world.scene, {}))


def test_an_unknown_behaviour_is_refused_before_any_physics():
    spec = TaskSpec(name="t", world="bullet", behaviours=["visual_search", "dance"],
                    sequence=["visual_search", "dance"], bullet={})
    _, ws, ns = trial_seeds(0, 0)
    with pytest.raises(UserError) as e:
        BulletWorld(spec, ws, ns)
    assert str(e.value).startswith("world bullet has no behaviour 'dance'")
    assert e.value.hint == "the youBot's behaviours are: " + ", ".join(KNOWN)


# ----------------------------------------------------------------------------- construction
def test_construction(world):
    assert world.behaviours == tuple(SEQ) and world.timeout == 200
    assert world.tick_dt == 8 / 240 and world.sim.hz == 240 and world.sim.solver_iterations == 50
    hfov = 2 * math.atan(math.tan(math.radians(30)) * 80 / 60)
    assert world.hfov == pytest.approx(hfov, abs=1e-12)
    f = 40 / math.tan(hfov / 2)
    assert world.bearings.shape == (80,)
    assert world.bearings[0] == pytest.approx(math.atan2(39.5, f), abs=1e-12)
    assert world.bearings[79] == pytest.approx(-math.atan2(39.5, f), abs=1e-12)
    assert set(world.controllers) == set(SEQ)
    assert world.bot.finger_force == 10.0 and world.bot.finger_speed == 0.05
    assert world.odometry_noise == OdometryNoise() and world.sensor_noise == SensorNoise()
    assert world.task.settle_ticks == 5 and world.task.on_failure == "scene"


def test_the_robot_noise_streams_are_the_worlds_keys_7_and_8():
    _, ws, ns = trial_seeds(3, 0)
    w = BulletWorld(_spec(bullet={"randomise": False}), ws, ns)
    try:
        assert w.bot.noise_rng.random() == bw.noise_stream(ws).random()
        assert w.bot.odometry.rng.random() == bw.noise_stream(ws, 8).random()
        # randomise off: the nominal layout, the robot at the start pose
        np.testing.assert_array_equal(w.scene.layout.robot, (0.0, 0.0, 0.0))
        np.testing.assert_allclose(w.bot.pose(), (0.0, 0.0, 0.0), atol=1e-5)
        assert w.ticks == 0 and w.binding is w.bindings[0]
        assert w.observers == [] and w.estimates == {} and w.gate == 0.0
        assert w.arch.behaviours == tuple(SEQ) and w.arch.kinds == tuple(SEQ)
        assert w.arch.cfg is w.cfg.perception
        assert w.arch.sim.fields["percept"].u.shape == (24, 80)
        assert w.profile.shape == (80,) and w.rgb.shape == (60, 80, 3)
    finally:
        w.close()


def test_blocks_have_a_friction_anchor():
    from dftseq.bullet import sim as sim_module

    calls = []
    orig = sim_module.Sim.friction_anchor

    def spy(self, uid, links):
        calls.append((uid, list(links)))
        return orig(self, uid, links)

    sim_module.Sim.friction_anchor = spy
    try:
        _, ws, ns = trial_seeds(0, 0)
        w = BulletWorld(_spec(), ws, ns)
        uids = [w.sim.uid(f"block_{i}") for i in range(3)]
        w.close()
    finally:
        sim_module.Sim.friction_anchor = orig
    assert calls == [(u, [-1]) for u in uids]


def test_physics_rate_and_solver_come_from_the_section():
    _, ws, ns = trial_seeds(0, 0)
    w = BulletWorld(_spec(bullet={"physics_hz": 120, "substeps": 4,
                                  "solver_iterations": 60}), ws, ns)
    try:
        assert (w.sim.hz, w.sim.solver_iterations) == (120, 60)
        assert w.tick_dt == 4 / 120
    finally:
        w.close()


def test_the_configured_odometry_noise_reaches_the_robot():
    _, ws, ns = trial_seeds(0, 0)
    noise = {"translation": 0.05, "rotation": 0.02}
    w = BulletWorld(_spec(bullet={"odometry_noise": noise}), ws, ns)
    try:
        assert w.bot.odometry.noise == OdometryNoise(**noise)
    finally:
        w.close()


# ----------------------------------------------------------------------------- reset
def test_reset_puts_robot_and_scene_at_a_new_layout(world):
    world.estimates["block_0"] = np.ones(3)
    world.gate = 0.7
    world.command = Command(base=(1.0, 0.0, 0.0))
    log = record(world.sim)
    world.reset()
    stop_recording(world.sim)
    lay = world.scene.layout
    np.testing.assert_allclose(world.bot.pose(), lay.robot, atol=1e-3)
    np.testing.assert_allclose(world.bot.q_cmd, REST, atol=1e-12)
    np.testing.assert_allclose(world.bot.odometry.estimate, world.bot.pose(), atol=1e-12)
    assert world.estimates == {} and world.gate == 0.0
    assert world.command.base == (0.0, 0.0, 0.0) and world.command.magnitude() == 0.0
    assert log.steps == 24
    assert world.rgb is not None and world.rgb.shape == (60, 80, 3)
    assert world.base_speed == 0.0 and world._settled is False
    np.testing.assert_allclose(world.pose, world.bot.pose(), atol=1e-12)
    np.testing.assert_allclose(world.arm_q, REST, atol=2e-2)


# ----------------------------------------------------------------------------- properties
def test_noise_properties_route_to_the_robot(world, monkeypatch):
    monkeypatch.setattr(world.bot, "noise", world.bot.noise)
    world.sensor_noise = SensorNoise(ir_std=0.1)
    assert world.bot.noise == SensorNoise(ir_std=0.1) and world.sensor_noise is world.bot.noise
    monkeypatch.setattr(world.bot.odometry, "noise", world.bot.odometry.noise)
    world.odometry_noise = OdometryNoise(translation=0.1)
    assert world.bot.odometry.noise == OdometryNoise(translation=0.1)
    assert world.odometry_noise is world.bot.odometry.noise


def test_active_eb_and_its_kind(world, monkeypatch):
    monkeypatch.setattr(world, "arch", Arch(active=None))
    assert world.active is None and world.active_kind is None and world.memory() == 0.0
    monkeypatch.setattr(world, "arch", Arch(active=1))
    assert world.active == "approach_target" and world.active_kind == "approach_target"
    assert world.memory() == 0.75
    monkeypatch.setattr(world, "arch", Arch(active=0))
    assert world.active == "visual_search" and world.memory() == 0.0


def test_goal_peak_is_the_container_fields_for_approach_deposit(world, monkeypatch):
    monkeypatch.setattr(world, "arch", Arch(active=5))
    assert world.goal_peak() == 0.5
    monkeypatch.setattr(world, "arch", Arch(active=1))
    assert world.goal_peak() == 0.25
    monkeypatch.setattr(world, "arch", Arch(active=None))
    assert world.goal_peak() == 0.25
    assert world.heading_output().tolist() == [1.0, 2.0]


def test_hues_and_estimates_of_the_current_binding(world, monkeypatch):
    monkeypatch.setattr(world, "estimates", {})
    monkeypatch.setattr(world, "binding", world.bindings[5])
    assert world.target_hue == hue_of("yellow") and world.container_hue == hue_of("green")
    assert world.target_estimate is None and world.container_estimate is None
    world.target_estimate = np.array([1.0, 2.0, 0.0])
    world.container_estimate = np.array([3.0, 4.0, 0.0])
    assert set(world.estimates) == {"block_0", "container"}
    assert world.target_estimate.tolist() == [1.0, 2.0, 0.0]
    assert world.container_estimate.tolist() == [3.0, 4.0, 0.0]
    world.target_estimate = None
    assert world.estimates.keys() == {"container"}
    world.target_estimate = None  # nothing to forget
    world.container_estimate = None
    assert world.estimates == {}


def test_holding_needs_both_fingers_at_the_threshold(world, monkeypatch):
    monkeypatch.setattr(world, "grip_forces", np.array([3.0, 5.0]))
    assert world.holding is True
    monkeypatch.setattr(world, "grip_forces", np.array([5.0, 2.999]))
    assert world.holding is False


def test_tcp_shoulder_and_ir_in_the_odometrys_frame(world):
    world.reset()
    np.testing.assert_allclose(world.tcp_position(), world.bot.tcp_position(), atol=1e-9)
    pos, u = world.shoulder_frame()
    p2, u2 = world.bot.shoulder_frame()
    np.testing.assert_allclose(pos, p2, atol=1e-9)
    np.testing.assert_allclose(u, u2, atol=1e-9)
    ranges, angles, origins = world.ir_scan()
    assert ranges.shape == (8,) and (ranges <= 0.5).all() and origins is IR_ORIGINS
    assert angles.tolist() == world.bot.ir_scan(0.5)[1].tolist()


# ----------------------------------------------------------------------------- motors
def test_actuate_scales_by_the_gate_and_integrates_one_tick(world, monkeypatch):
    world.reset()
    monkeypatch.setattr(world, "arch", Arch(gate=0.5))
    cmd = Command(base=(0.2, -0.1, 0.4), arm=np.array([0.3, 0.6, -0.9, 1.2]), fingers=-0.3,
                  cos=0.5)
    q0 = world.bot.q_cmd.copy()
    log = record(world.sim)
    world.actuate(cmd)
    stop_recording(world.sim)
    dt = 1 / 30
    assert world.command.base == (0.1, -0.05, 0.2) and world.command.cos == 0.5
    np.testing.assert_allclose(world.bot.q_cmd, q0 + np.array([0.15, 0.3, -0.45, 0.6]) * dt,
                               atol=1e-12)
    assert world.bot.finger_cmd == pytest.approx(0.025 - 0.15 * dt, abs=1e-15)
    (_, args, kw), = [c for c in log.calls if c[0] == "setJointMotorControlArray"]
    yaw = world.bot.pose()[2]
    np.testing.assert_allclose(kw["targetVelocities"], (
        math.cos(yaw) * 0.1 + math.sin(yaw) * 0.05, math.sin(yaw) * 0.1 - math.cos(yaw) * 0.05,
        0.2), atol=1e-6)
    assert sum(1 for c in log.calls if c[0] == "setJointMotorControl2") == 6  # sent


def test_actuate_keeps_the_fingers_between_shut_and_open(world, monkeypatch):
    world.reset()
    monkeypatch.setattr(world, "arch", Arch(gate=1.0))
    world.actuate(Command(fingers=1.0))
    assert world.bot.finger_cmd == 0.025
    world.actuate(Command(fingers=-10.0))
    assert world.bot.finger_cmd == 0.0
    assert isinstance(world.bot.finger_cmd, float)


def test_physics_steps_substeps_and_calls_the_observers(world):
    seen = []
    world.observers.append(seen.append)
    t0 = world.ticks
    log = record(world.sim)
    try:
        world._physics()
    finally:
        stop_recording(world.sim)
        world.observers.remove(seen.append)
    assert log.steps == 8 and world.ticks == t0 + 1 and seen == [world]


# ----------------------------------------------------------------------------- sensing
def test_the_camera_renders_on_demand_in_vision_and_every_idle_every_ticks(world,
                                                                          monkeypatch):
    looks = []
    monkeypatch.setattr(world, "_look", looks.append)
    monkeypatch.setattr(world, "ticks", 5)
    arch = Arch(active=None)
    arch.column_profile = lambda: np.zeros(80)
    monkeypatch.setattr(world, "arch", arch)
    world.sense()
    assert looks == []
    world.sense(frame=True)
    assert looks == [None]
    world.ticks = 8  # 8 % idle_every 4 == 0
    world.sense()
    assert looks == [None, None]
    world.ticks = 9
    arch.active = 1  # approach target: a vision EB
    world.sense()
    assert looks[-1] == "approach_target"
    arch.active = 3  # reach: not a vision EB
    world.sense()
    assert len(looks) == 3
    arch.active = 5  # approach deposit with no container estimate: seeking it
    monkeypatch.setattr(world, "estimates", {})
    world.sense()
    assert looks[-1] == "approach_deposit" and len(looks) == 4


def test_approach_deposit_seeks_the_container_until_it_is_near(world, monkeypatch):
    arch = Arch(active=5)
    monkeypatch.setattr(world, "arch", arch)
    monkeypatch.setattr(world, "estimates", {})
    monkeypatch.setattr(world, "binding", world.bindings[5])
    monkeypatch.setattr(world, "pose", np.array([1.0, 1.0, 0.0]))
    assert bool(world._seeking_container()) is True  # not localised yet
    world.container_estimate = np.array([1.0 + 0.6, 1.0 + 0.6, 0.0])  # 0.849 m away
    assert bool(world._seeking_container()) is False
    world.container_estimate = np.array([1.0 + 0.6, 1.0 + 0.61, 0.0])  # 0.856 m
    assert bool(world._seeking_container()) is True
    arch.active = 1
    assert world._seeking_container() is False


def test_base_speed_from_two_odometry_readings(world, monkeypatch):
    world.reset()
    arch = Arch(active=None)
    arch.column_profile = lambda: np.zeros(80)
    monkeypatch.setattr(world, "_look", lambda active: None)
    real_arch = world.arch
    monkeypatch.setattr(world, "arch", arch)
    x, y, yaw = world.bot.pose()
    c = world.sim.client
    c.resetJointState(world.bot.uid, 0, x + 0.03, 0.0)
    c.resetJointState(world.bot.uid, 1, y + 0.04, 0.0)
    world.sense()
    assert world.base_speed == pytest.approx(0.05 * 30, abs=1e-6)
    world.sense()
    assert world.base_speed == 0.0
    np.testing.assert_allclose(world.pose, (x + 0.03, y + 0.04, yaw), atol=1e-12)
    assert world.grip_forces.shape == (2,) and isinstance(world.bumper, float)
    monkeypatch.setattr(world, "arch", real_arch)
    world.reset()


# ----------------------------------------------------------------------------- attempts
@pytest.fixture
def scripted(world, monkeypatch):
    """The world with sensing and physics replaced by counters."""
    counts = {"sense": 0, "physics": 0, "idle": 0}

    def sense(frame=False):
        counts["sense"] += 1

    def physics():
        counts["physics"] += 1
        world.ticks += 1

    def idle():
        counts["idle"] += 1

    monkeypatch.setattr(world, "sense", sense)
    monkeypatch.setattr(world, "_physics", physics)
    monkeypatch.setattr(world, "idle_tick", idle)
    monkeypatch.setattr(world, "actuate", lambda cmd: counts.setdefault("cmds", []).append(cmd))
    return world, counts


def test_an_attempt_runs_until_the_event_then_relaxes(scripted, monkeypatch):
    world, counts = scripted
    arch = Arch(event_at=3, relax=2)
    ctrl = Ctrl(Command(cos=0.75, failure=0.25))
    monkeypatch.setattr(world, "arch", arch)
    monkeypatch.setitem(world.controllers, "reach", ctrl)
    a = world.attempt(3)
    assert world.binding is world.bindings[3]
    assert (a.behaviour, a.success, a.precondition, a.cause) == (3, True, False, "")
    assert a.ticks == 3 + 2 and a.deposited is False and a.misplaced is False
    assert ctrl.log == ["start", "tick", "tick", "tick"]
    assert arch.log[0] == ("start", "reach") and arch.log[1:4] == [("step", 0.75, 0.25)] * 3
    assert arch.log[4:] == [("release",), ("finish",)]
    assert counts["sense"] == 3 and counts["physics"] == 3 and counts["idle"] == 2
    assert world.gate == 1.0


@pytest.mark.parametrize(("precondition", "loss", "cause", "want"), [
    (True, False, "", "precondition"),
    (False, False, "grip lost", "timer"),
    (False, True, "grip lost", "grip lost"),
    (False, True, "", "sensory"),
])
def test_the_cause_of_a_failed_attempt(scripted, monkeypatch, precondition, loss, cause,
                                       want):
    world, _ = scripted
    monkeypatch.setattr(world, "arch", Arch(event_at=1, success=False,
                                            precondition=precondition, loss=loss, relax=0))
    monkeypatch.setitem(world.controllers, "reach", Ctrl(Command(cause=cause)))
    a = world.attempt(3)
    assert (a.success, a.precondition, a.cause, a.ticks) == (False, precondition, want, 1)


def test_relaxing_is_capped(scripted, monkeypatch):
    world, counts = scripted
    monkeypatch.setattr(world, "arch", Arch(event_at=1, relax=10 ** 6))
    monkeypatch.setitem(world.controllers, "reach", Ctrl(Command()))
    assert world.attempt(3).ticks == 1 + MAX_RELAX_TICKS and counts["idle"] == MAX_RELAX_TICKS


def test_the_release_eb_settles_and_checks_the_goal(scripted, monkeypatch):
    world, counts = scripted
    monkeypatch.setattr(world, "arch", Arch(event_at=2, relax=1))
    monkeypatch.setitem(world.controllers, "open_gripper", Ctrl(Command()))
    monkeypatch.setattr(world.task, "deposited", lambda scene: True)
    a = world.attempt(6)
    assert a.ticks == 2 + 1 + 5 and counts["idle"] == 1 + 5
    assert a.deposited is True and a.misplaced is False
    monkeypatch.setattr(world, "arch", Arch(event_at=2, relax=1))
    monkeypatch.setattr(world.task, "deposited", lambda scene: False)
    monkeypatch.setattr(world.task, "misplaced", lambda scene: True)
    a = world.attempt(6)
    assert a.deposited is False and a.misplaced is True
    monkeypatch.setattr(world, "arch", Arch(event_at=2, relax=1, success=False))
    a = world.attempt(6)  # a failed release: no goal check
    assert a.ticks == 3 and a.deposited is False and a.misplaced is False


def test_an_attempt_without_an_event_is_stopped(scripted, monkeypatch):
    world, counts = scripted
    monkeypatch.setattr(world, "arch", Arch(event_at=-1))
    monkeypatch.setitem(world.controllers, "reach", Ctrl(Command()))
    with pytest.raises(RuntimeError, match=r"^reach: neither CoS nor CoD after 701 ticks$"):
        world.attempt(3)
    assert counts["physics"] == 3 * 200 + 100 + 1


def test_idle_tick_senses_holds_steps_and_advances(world, monkeypatch):
    log = []
    arch = Arch()
    monkeypatch.setattr(world, "arch", arch)
    monkeypatch.setattr(world, "sense", lambda frame=False: log.append("sense"))
    monkeypatch.setattr(world, "actuate", lambda cmd: log.append(cmd))
    monkeypatch.setattr(world, "_physics", lambda: log.append("physics"))
    world.idle_tick()
    assert log[0] == "sense" and log[2:] == ["physics"] and len(log) == 3
    assert isinstance(log[1], Command) and log[1].magnitude() == 0.0 and log[1].cos == 0.0
    assert arch.log == [("step", 0.0, 0.0)]
