"""Issue 19 items 1, 2 and 6 without physics: ``bullet.reset`` (what a CoD puts back), the
sensed deposit and the gripper without resets on hand-made senses, and the new
perturbations' triggers against stub worlds."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from test_bullet_controllers import FakeSenses
from test_bullet_stubworld import StubSim, fail, ok, pworld

from dftseq.bullet import behaviours as bh
from dftseq.bullet import perturb as pt
from dftseq.bullet import resets
from dftseq.bullet import world as bw
from dftseq.bullet.attempt import CAUSES, Attempt
from dftseq.bullet.evaluate import Episode, Scripted, run_episode, summarise, with_reset
from dftseq.bullet.robot import FINGER_OPEN
from dftseq.bullet.task import Task
from dftseq.errors import SpecError, UserError
from dftseq.spec import load_task
from dftseq.spec.bullet_section import BulletSection

ROOT = Path(__file__).resolve().parents[1]
TASK = ROOT / "tasks/pick_place_bullet.yaml"
SPEC = load_task(TASK).spec
N = len(SPEC.behaviours)
SEQ = [SPEC.behaviours.index(b) for b in SPEC.sequence]


# ------------------------------------------------------------------------ the spec key
def test_reset_defaults_to_the_papers_scene_and_the_sensed_deposit_follows_it():
    assert SPEC.bullet.reset == "scene" and not SPEC.bullet.deposit_sensed
    none = load_task(TASK, overrides=["bullet.reset=none"]).spec.bullet
    assert none.reset == "none" and none.deposit_sensed
    off = load_task(TASK, overrides=["bullet.reset=none", "bullet.sensed_deposit=false"])
    assert not off.spec.bullet.deposit_sensed
    on = load_task(TASK, overrides=["bullet.sensed_deposit=true"]).spec.bullet
    assert on.reset == "scene" and on.deposit_sensed


def test_a_bad_reset_is_one_located_error_with_a_suggestion(tmp_path):
    text = TASK.read_text().replace("\nbullet:\n", "\nbullet:\n  reset: robt\n", 1)
    path = tmp_path / "t.yaml"
    path.write_text(text)
    with pytest.raises(SpecError) as err:
        load_task(path)
    e = err.value
    assert e.key == "bullet.reset" and e.file == str(path)
    assert e.line == text.splitlines().index("  reset: robt") + 1
    assert "'scene', 'robot' or 'none'" in e.message and e.hint == "did you mean 'robot'?"
    with pytest.raises(UserError, match="unknown reset"):
        with_reset(SPEC, "all")
    assert with_reset(SPEC, "none").bullet.reset == "none" and SPEC.bullet.reset == "scene"


# ------------------------------------------------------------------------ what is put back
def test_task_says_what_is_put_back_after_each_outcome():
    for mode in resets.MODES:
        task = Task(with_reset(SPEC, mode))
        assert task.reset_after(ok(), terminal=True) == "scene"  # a deposit: new episode
        assert task.reset_after(ok(), terminal=False) == "none"
        assert task.reset_after(fail(), terminal=False) == mode
        assert task.resets_after(fail(), terminal=False) == (mode != "none")


class Recorder(SimpleNamespace):
    """A world whose parts record what a reset does to them."""

    def __init__(self) -> None:
        calls: list = []
        super().__init__(calls=calls, estimates={"block_0": np.ones(3)}, command=None,
                         cfg=BulletSection())
        self.arch = SimpleNamespace(forget=lambda: calls.append("forget"))
        self.bot = SimpleNamespace(reset=lambda pose, arm: calls.append(("bot", pose,
                                                                         tuple(arm))))
        self.sim = SimpleNamespace(step=lambda n: calls.append(("step", n)))
        self.scene = SimpleNamespace(layout=SimpleNamespace(robot=np.array([1.0, 2.0, 0.5])))

    def reset(self) -> None:
        self.calls.append("scene")

    def sense(self, frame: bool = False) -> None:
        self.calls.append(("sense", frame))


def test_none_puts_nothing_back_robot_only_the_robot_scene_everything():
    w = Recorder()
    resets.put_back(w, "none")
    assert w.calls == [] and "block_0" in w.estimates
    resets.put_back(w, "scene")
    assert w.calls == ["scene"]
    w = Recorder()
    resets.put_back(w, "robot")
    assert w.calls[0] == "forget" and "scene" not in w.calls
    assert w.calls[1] == ("bot", (1.0, 2.0, 0.5), tuple(BulletSection().motion.rest_arm))
    assert w.calls[-1] == ("sense", True) and w.estimates == {}
    assert w.calls[2] == ("step", resets.SETTLE_STEPS) and resets.SETTLE_STEPS == 24
    assert isinstance(w.command, bh.Command) and w.command.base == (0.0, 0.0, 0.0)
    assert not w.command.arm.any() and w.command.fingers == 0.0 and w.command.cos == 0.0
    with pytest.raises(ValueError) as e:
        resets.put_back(w, "half")
    assert str(e.value) == "unknown reset 'half': one of ('scene', 'robot', 'none')"


class StubWorld:
    """Plays a script of attempts; counts scene resets (robot resets would fail: no arch)."""

    script: list[Attempt] = []
    made: list[StubWorld] = []

    def __init__(self, spec, ws, ns) -> None:
        self.observers: list = []
        self.ticks = 0
        self.resets = 0
        self.queue = list(StubWorld.script)
        StubWorld.made.append(self)

    def attempt(self, b: int) -> Attempt:
        a = self.queue.pop(0)
        self.ticks += 10
        return Attempt(b, a.success, a.precondition, 10, a.deposited, a.cause)

    def reset(self) -> None:
        self.resets += 1

    def close(self) -> None:
        pass


@pytest.fixture
def stub(monkeypatch):
    StubWorld.made = []
    monkeypatch.setattr(bw, "BulletWorld", StubWorld)
    return StubWorld


def test_reset_none_leaves_the_world_as_it_was_after_a_failure(stub):
    stub.script = [ok(), fail("block not seen in container"), *[ok() for _ in SEQ[:-1]],
                   ok(deposited=True)]
    spec = with_reset(SPEC, "none")
    ep = run_episode(spec, Scripted(SEQ), 0, np.random.SeedSequence(1), ())
    w = stub.made[-1]
    assert ep.deposited and ep.failures == 1 and ep.restarts == 0 and w.resets == 0
    ep2 = run_episode(SPEC, Scripted(SEQ), 0, np.random.SeedSequence(1), ())
    assert ep2.failures == 1 and ep2.restarts == 1 and stub.made[-1].resets == 1
    s = summarise([ep, ep2], 1 / 30)
    assert s["deposit"]["count"] == 2
    assert s["deposit_recovered_without_reset"]["count"] == 1
    assert s["deposit_after_reset"]["count"] == 1 and s["deposit_first_try"]["count"] == 0
    assert s["deposit_by_failures"] == {"0": 0, "1": 2}
    assert s["failures"]["by_cause"] == {"block not seen in container": 2}


def test_an_episode_without_deposit_or_cod_is_counted_silent(stub):
    stub.script = [ok()] * 5
    quiet = run_episode(SPEC, Scripted([SEQ[0]]), 3, np.random.SeedSequence(2), (),
                        max_transitions=5)
    stub.script = [fail("timer")] * 5
    loud = run_episode(SPEC, Scripted(SEQ), 4, np.random.SeedSequence(2), (), max_restarts=1)
    s = summarise([quiet, loud], 1 / 30)
    assert s["silent"] == {"count": 1, "episodes": [3]}
    assert not loud.deposited and loud.causes[-1] == "timer"


def test_the_runner_puts_back_what_the_task_says(monkeypatch):
    from dftseq.bullet import runner as br

    class RunnerWorld(StubWorld):
        def __init__(self, spec, ws, ns) -> None:
            super().__init__(spec, ws, ns)
            self.task = Task(spec)
            self.queue = [fail("collision")] * 3

    monkeypatch.setattr(br, "BulletWorld", RunnerWorld)
    for mode, expected in (("scene", 3), ("none", 0)):
        spec = with_reset(SPEC, mode)
        spec = spec.model_copy(update={"run": spec.run.model_copy(update={"trials": 1})})
        r = br.BulletRunner(spec, np.array([0]))
        r.advance(3)
        assert r.worlds[0].resets == expected
        assert r.counters[0, br.C_TRANSITIONS] == 3


# ------------------------------------------------------------------------ the gripper
def senses(reset: str = "none", **kw) -> FakeSenses:
    cfg = BulletSection(reset=reset)
    return FakeSenses(cfg=cfg, **kw)


def test_open_gripper_backs_off_looks_and_succeeds_when_the_block_is_not_seen():
    w = senses(pose=np.array([1.0, 0.0, 0.0]))
    g = bh.Gripper(close=False)
    g.start(w)
    cmd = g.tick(w)
    assert cmd.base == (-bh.DEPOSIT_BACK_SPEED, 0.0, 0.0) and cmd.cos == 0.0
    w.pose = np.array([1.0 - bh.DEPOSIT_BACK_OFF - 0.01, 0.0, 0.0])
    for _ in range(bh.DEPOSIT_LOOK_TICKS - 1):
        cmd = g.tick(w)
        assert cmd.base == (0.0, 0.0, 0.0) and cmd.cos == 0.0 and cmd.failure == 0.0
    cmd = g.tick(w)
    assert cmd.cos > 0.95 and cmd.failure == 0.0


def test_open_gripper_fails_with_its_own_cause_when_the_block_is_seen_outside():
    w = senses(pose=np.zeros(3))
    g = bh.Gripper(close=False)
    g.start(w)
    g.tick(w)
    w.pose = np.array([-0.4, 0.0, 0.0])
    w.profile = np.r_[np.zeros(4), 0.9, np.zeros(3)]  # the target's colour in the field
    for _ in range(bh.DEPOSIT_LOOK_TICKS):
        cmd = g.tick(w)
    assert cmd.failure == pytest.approx(0.9) and cmd.cos == pytest.approx(0.1, abs=0.01)
    assert cmd.cause == bh.NOT_DEPOSITED and cmd.cause in CAUSES


def test_open_gripper_waits_for_the_fingers_and_the_papers_setting_is_unchanged():
    w = senses(finger_q=np.full(2, FINGER_OPEN - 0.005))
    g = bh.Gripper(close=False)
    g.start(w)
    cmd = g.tick(w)
    assert cmd.base == (0.0, 0.0, 0.0) and cmd.fingers > 0 and cmd.cos < 0.01
    plain = senses(reset="scene")
    g = bh.Gripper(close=False)
    g.start(plain)
    cmd = g.tick(plain)
    assert cmd.cos > 0.95 and cmd.base == (0.0, 0.0, 0.0) and cmd.cause == ""


def test_close_gripper_without_resets_first_opens_fingers_shut_on_nothing():
    w = senses(finger_q=np.full(2, 0.001))
    g = bh.Gripper(close=True)
    g.start(w)
    assert g.tick(w).fingers > 0  # opening first
    w.finger_q = np.full(2, FINGER_OPEN)
    cmd = g.tick(w)
    assert cmd.fingers < 0 and not g.reopen
    scene = senses(reset="scene", finger_q=np.full(2, 0.001))
    g = bh.Gripper(close=True)
    g.start(scene)
    cmd = g.tick(scene)  # the paper's setting: shut fingers are an empty grasp at once
    assert cmd.fingers < 0 and cmd.cause == "empty grasp" and cmd.failure > 0.8
    held = senses(finger_q=np.full(2, 0.01), grip_forces=np.full(2, 8.0))
    g = bh.Gripper(close=True)
    g.start(held)
    assert not g.reopen and g.tick(held).cos > 0.99


# ------------------------------------------------------------------------ perturbations
def test_kinds_of_all_holds_every_perturbation():
    assert pt.kinds_of("all") == pt.KINDS
    for kind in ("container", "slip", "blackout", "distractor", "floor"):
        assert pt.kinds_of(kind) == (kind,)


class FrictionSim(StubSim):
    def __init__(self, pos) -> None:
        super().__init__(pos)
        self.friction: list[float] = []
        self.boxes: list[str] = []
        self.client = SimpleNamespace(changeDynamics=lambda uid, link, lateralFriction:
                                      self.friction.append(lateralFriction))

    def uid(self, name: str) -> int:
        return 7

    def create_box(self, name, half, position, colour, mass=0.0, friction=1.0) -> int:
        self.boxes.append(name)
        self.pos[name] = np.array(position, float)
        return 8


def nworld(active: str, **kw):
    w = pworld(active=active, **kw)
    w.scene.sim = FrictionSim(w.scene.sim.pos)
    w.scene.sim.pos["container"] = np.array([0.5, 0.0, 0.0])
    w.scene.containers = {"container": None}
    w.scene.layout.containers = np.array([[0.5, 0.0]])
    w.scene.layout.obstacles = np.zeros((0, 2))
    w.scene.layout.blocks = np.array(w.scene.layout.blocks, float)
    w.scene.blocks = {"target": SimpleNamespace(colour="yellow")}
    w.scene.cfg = BulletSection()
    w.binding = SimpleNamespace(container="container")
    return w


def test_container_moves_once_late_in_the_deposit_and_the_goal_check_follows():
    log: list[pt.Perturbed] = []
    far = nworld("approach_deposit", robot=(-2.0, 0.0))
    move = pt.MoveContainer(np.random.default_rng(0), (1, 1), log)
    for _ in range(5):
        move(far)  # not near yet
    assert not log
    w = nworld("approach_deposit", robot=(0.0, 0.0))
    move(w)
    (p,) = log
    d = np.hypot(p.dx, p.dy)
    assert p.kind == "container" and pt.CONTAINER_RANGE[0] <= d <= pt.CONTAINER_RANGE[1]
    np.testing.assert_allclose(w.scene.layout.containers[0], [0.5 + p.dx, p.dy])
    move(w)
    assert len(log) == 1


def test_slip_drops_the_friction_of_a_carried_block_then_restores_it():
    log: list[pt.Perturbed] = []
    w = nworld("approach_deposit", block=(0.3, 0.0, 0.3), tcp=(0.3, 0.0, 0.3))
    slip = pt.Slip(np.random.default_rng(0), (2, 2), log)
    slip(w)
    assert not log
    slip(w)
    assert [p.kind for p in log] == ["slip"] and w.scene.sim.friction == [pt.SLIP_FRICTION]
    for _ in range(pt.SLIP_TICKS):
        slip(w)
    assert w.scene.sim.friction == [pt.SLIP_FRICTION, 1.0] and len(log) == 1


def test_blackout_darkens_the_camera_for_two_seconds():
    log: list[pt.Perturbed] = []

    class Bot:
        def camera_image(self, cam):
            return SimpleNamespace(rgb=np.full((2, 2, 3), 200, np.uint8)), np.zeros(3)

    w = nworld("approach_target")
    w.bot = Bot()
    black = pt.Blackout(np.random.default_rng(0), (1, 1), log)
    black(w)
    assert log[0].kind == "blackout" and w.bot.camera_image(None)[0].rgb.max() == 0
    for _ in range(pt.BLACKOUT_TICKS - 1):
        black(w)
    assert w.bot.camera_image(None)[0].rgb.max() == 0
    black(w)
    assert w.bot.camera_image(None)[0].rgb.max() == 200 and len(log) == 1
    assert pytest.approx(2.0) == pt.BLACKOUT_TICKS * 8 / 240


def test_floor_knocks_the_block_off_its_pedestal_once():
    log: list[pt.Perturbed] = []
    w = nworld("approach_target")
    knock = pt.KnockDown(np.random.default_rng(3), (2, 2), log)
    knock(w)
    knock(w)
    (p,) = log
    assert p.kind == "floor" and pt.FLOOR_RANGE[0] <= np.hypot(p.dx, p.dy) <= pt.FLOOR_RANGE[1]
    assert w.scene.sim.pos["target"][2] == pytest.approx(0.022)
    assert w.scene.sim.pos["pedestal"][2] == pytest.approx(0.05)  # the pedestal stays


def test_distractor_is_placed_at_the_start_with_the_targets_colour():
    log: list[pt.Perturbed] = []
    w = nworld("visual_search")
    added = pt.attach(w, ("distractor",), np.random.default_rng(0), log)
    assert added == [] and w.scene.sim.boxes == ["distractor_pedestal", "distractor"]
    (p,) = log
    assert p.kind == "distractor"
    assert pt.DISTRACTOR_RANGE[0] <= np.hypot(p.dx, p.dy) <= pt.DISTRACTOR_RANGE[1]


def test_every_kind_is_counted_by_the_summary():
    eps = [Episode(0, perturbed=[pt.Perturbed(k, 1, 0.0, 0.0) for k in pt.KINDS]),
           Episode(1, perturbed=[pt.Perturbed("slip", 2, 0.0, 0.0)])]
    eps = [replace(e, causes=["timer"], attempts=[(0,) * 9]) for e in eps]
    counts = summarise(eps, 1 / 30)["perturbations_applied"]
    assert counts == {k: 1 + (k == "slip") for k in pt.KINDS}


# ------------------------------------------------------------------------ in physics
def test_the_deposit_is_sensed_from_the_camera_image():
    """Open gripper in front of the container: a block on the floor beside it is seen after
    backing off (CoD 'block not seen in container'); inside, behind the walls, it is not."""
    spec = with_reset(SPEC, "none")
    world = bw.BulletWorld(spec, np.random.SeedSequence(5), np.random.SeedSequence(6))
    try:
        scene, sim = world.scene, world.scene.sim
        k = scene.layout.container
        base = k - np.array([0.42, 0.0])
        opening = SPEC.behaviours.index("open_gripper")
        for place, cause in (((0.0, 0.22), bh.NOT_DEPOSITED), ((0.0, 0.0), "")):
            world.bot.reset((*base, 0.0), np.array(spec.bullet.motion.rest_arm))
            sim.set_base_pose(scene.target, (k[0] + place[0], k[1] + place[1], scene.half))
            sim.step(24)
            world.sense(frame=True)
            a = world.attempt(opening)
            assert a.success == (cause == "") and a.cause == cause
            assert world.pose[0] < base[0] - bh.DEPOSIT_BACK_OFF + 0.02  # it backed off
        assert a.deposited  # ground truth agrees with the sensed deposit
    finally:
        world.close()


def test_the_arm_plane_is_defined_with_link_2_upright():
    """Joint 2 at its pi/2 limit (a posture a failure without reset can leave): the arm
    plane's direction is the platform's, not 0/0 (a NaN that froze reach's CoS and CoD)."""
    world = bw.BulletWorld(SPEC, np.random.SeedSequence(5), np.random.SeedSequence(6))
    try:
        world.bot.reset((0.0, 0.0, 0.3), np.array([0.4, np.pi / 2, 0.0, 0.0]))
        _, u = world.bot.shoulder_frame()
        assert np.all(np.isfinite(u)) and u[2] == 0.0
        assert np.linalg.norm(u) == pytest.approx(1.0)
        platform = world.bot.link_pose(world.bot.link["arm_link_1"])[1][:, 0]
        assert float(u[:2] @ platform[:2]) == pytest.approx(np.linalg.norm(platform[:2]))
    finally:
        world.close()
