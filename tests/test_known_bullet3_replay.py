"""Known answers for the demo's replay (``dftseq.bullet.replay``) without physics: the fixed
cameras' geometry, what a tick records, the status box, the greedy loop against a stub world,
the field log, frame selection, the GIF's timing, the MP4 encoders' arguments (fake
encoders), output paths and the real-time pacer."""

from __future__ import annotations

import math
import sys
import types
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

from dftseq.bullet import panels
from dftseq.bullet import replay as rp
from dftseq.bullet.attempt import Attempt
from dftseq.bullet.perturb import Perturbed
from dftseq.bullet.replay import GripperCamera, Recording, SceneCamera
from dftseq.errors import UserError


def test_constants():
    assert (rp.FRAME_EVERY, rp.FIELD_EVERY, rp.GIF_SIZE) == (4, 2, (320, 240))
    assert (rp.GIF_COLOURS, rp.MAX_GIF_FRAMES, rp.INSET_SIZE) == (192, 160, (304, 186))
    assert (SceneCamera.FOV, SceneCamera.MARGIN) == (45.0, 0.35)
    n = math.sqrt(0.35 ** 2 + 0.6 ** 2 + 0.75 ** 2)
    np.testing.assert_allclose(SceneCamera.DIRECTION, (0.35 / n, -0.6 / n, 0.75 / n),
                               rtol=1e-15)
    assert (GripperCamera.SIDE, GripperCamera.UP, GripperCamera.LOOK_UP, GripperCamera.FOV) == (
        0.3, 0.17, 0.03, 40.0)


def test_recording_defaults():
    r = Recording()
    assert (r.frames, r.time, r.nodes, r.percept_time, r.percept, r.profile) == ([],) * 6
    assert (r.timeline, r.perturbed, r.causes) == ([], [], [])
    assert r.reset == "scene" and r.deposited is False
    assert Recording().frames is not r.frames


# ----------------------------------------------------------------------------- cameras
def _layout_world(robot=(0.0, 0.0, 0.0), blocks=((1.0, 0.0),), obstacles=(),
                  containers=((0.0, -1.0),)):
    lay = SimpleNamespace(robot=np.array(robot), blocks=np.array(blocks).reshape(-1, 2),
                          obstacles=np.array(obstacles, dtype=float).reshape(-1, 2),
                          containers=np.array(containers).reshape(-1, 2))
    return SimpleNamespace(scene=SimpleNamespace(layout=lay))


def test_scene_camera_frames_the_layout_from_above_behind_left():
    cam = SceneCamera(_layout_world())
    # points (0, 0), (1, 0), (0, -1) +- 0.35: x -0.35..1.35, y -1.35..0.35
    np.testing.assert_allclose(cam.look, (0.5, -0.5, 0.1), atol=1e-12)
    radius = 0.5 * math.hypot(1.7, 1.7)
    half_width = math.tan(math.radians(22.5)) * 320 / 240
    n = math.sqrt(0.35 ** 2 + 0.6 ** 2 + 0.75 ** 2)
    d = radius / half_width
    np.testing.assert_allclose(cam.eye, (0.5 + d * 0.35 / n, -0.5 - d * 0.6 / n,
                                         0.1 + d * 0.75 / n), atol=1e-12)
    eye, look = cam(None)
    assert eye is cam.eye and look is cam.look


def test_scene_camera_includes_obstacles_and_the_robot():
    cam = SceneCamera(_layout_world(robot=(-2.0, 1.0, 3.0), obstacles=((3.0, 2.0),)))
    # x -2.35..3.35, y -1.35..2.35
    np.testing.assert_allclose(cam.look, (0.5, 0.5, 0.1), atol=1e-12)
    radius = 0.5 * math.hypot(5.7, 3.7)
    d = radius / (math.tan(math.radians(22.5)) * 4 / 3)
    assert np.linalg.norm(cam.eye - cam.look) == pytest.approx(d, rel=1e-12)


class _Renderer:
    def __init__(self, rgb=None):
        self.calls = []
        self.rgb = np.zeros((2, 2, 3), dtype=np.uint8) if rgb is None else rgb

    def render(self, *args, **kw):
        self.calls.append((args, kw))
        return self.rgb, None


def test_gripper_camera_looks_at_the_fingers_from_the_left():
    sim = _Renderer()
    bot = SimpleNamespace(pose=lambda: np.array([0.0, 0.0, math.pi / 2]),
                          tcp_position=lambda: np.array([1.0, 2.0, 0.3]))
    rgb = GripperCamera()(SimpleNamespace(bot=bot, sim=sim))
    assert rgb is sim.rgb
    (args, kw), = sim.calls
    eye, look, up, w, h = args
    np.testing.assert_allclose(look, (1.0, 2.0, 0.33), atol=1e-12)
    np.testing.assert_allclose(eye, (0.7, 2.0, 0.5), atol=1e-12)  # left of yaw pi/2 is -x
    assert tuple(up) == (0, 0, 1) and (w, h) == (304, 186)
    assert kw == {"fov": 40.0, "near": 0.02, "far": 5.0}


# ----------------------------------------------------------------------------- ticks
class _Arch:
    def __init__(self):
        self.node_names = ["visual_search.cos", "visual_search.intention",
                           "visual_search.cod", "reach.intention", "reach.cos", "reach.cod"]
        self.k = 0
        self.sim = SimpleNamespace(fields={"percept": SimpleNamespace(u=np.zeros((3, 4)))})

    def node_activations(self):
        self.k += 1
        return np.full(6, float(self.k))


def _tick_world(ticks: int):
    w = SimpleNamespace(ticks=ticks, arch=_Arch(), profile=np.arange(4.0), sim=_Renderer(
        np.full((2, 2, 3), 7, dtype=np.uint8)), rgb=np.full((2, 2, 3), 255, dtype=np.uint8),
        frame=SimpleNamespace(depth=np.array([[1.0, 0.5], [1.0, 1.0]])), tick_dt=0.5,
        active="reach", behaviours=("visual_search", "reach"), task=None)
    w.bot = SimpleNamespace(pose=lambda: np.zeros(3), tcp_position=lambda: np.zeros(3))
    return w


class _Cam:
    FOV = 45.0
    calls = 0

    def __call__(self, world):
        _Cam.calls += 1
        return np.array([1.0, 2.0, 3.0]), np.array([0.0, 0.0, 0.1])


def test_record_tick_stores_nodes_percepts_and_frames_at_their_rates():
    _Cam.calls = 0
    close = lambda world: np.full((3, 3, 3), 9, dtype=np.uint8)  # noqa: E731
    rec = Recording()
    for t in (1, 2, 3, 4):
        w = _tick_world(t)
        w.arch.sim.fields["percept"].u = np.full((3, 4), float(t))
        rp.record_tick(w, rec, _Cam(), close)
    assert rec.time == [1, 2, 3, 4] and len(rec.nodes) == 4 and len(rec.profile) == 4
    assert rec.percept_time == [2, 4]
    assert [p[0, 0] for p in rec.percept] == [2.0, 4.0]
    assert _Cam.calls == 1 and len(rec.frames) == 1
    f = rec.frames[0]
    assert f.t == 2.0 and f.active == "reach"
    assert f.scene[0, 0, 0] == 7 and f.camera[0, 0, 0] == 255 and f.percept[0, 0] == 4.0
    assert f.inset[0, 0, 0] == 9 and f.status == rp.status_lines(w, rec)
    assert f.no_return.tolist() == [[True, False], [True, True]]
    (args, kw), = w.sim.calls
    assert args[2:] == ((0, 0, 1), 320, 240) and kw == {"fov": 45.0, "far": 12.0}
    np.testing.assert_array_equal(args[0], (1.0, 2.0, 3.0))
    np.testing.assert_array_equal(args[1], (0.0, 0.0, 0.1))


def test_record_tick_copies_what_the_world_overwrites():
    w = _tick_world(4)
    rec = Recording()
    rp.record_tick(w, rec, _Cam(), lambda world: None)
    w.profile[:] = -1.0
    w.rgb[:] = 0
    w.arch.sim.fields["percept"].u[:] = 5.0
    assert rec.profile[0].tolist() == [0.0, 1.0, 2.0, 3.0]
    assert rec.frames[0].profile.tolist() == [0.0, 1.0, 2.0, 3.0]
    assert rec.frames[0].camera[0, 0, 0] == 255 and rec.percept[0][0, 0] == 0.0
    assert rec.frames[0].percept[0, 0] == 0.0


# ----------------------------------------------------------------------------- status
def _status_world(task=None):
    return SimpleNamespace(behaviours=("visual_search", "approach_target"), tick_dt=0.1,
                           task=task)


def test_status_before_any_transition():
    rec = Recording()
    assert rp.status_lines(_status_world(), rec) == [
        "transition 1 of the greedy policy", "failures 0 (reset: scene)"]


def test_status_names_the_last_cause_and_counts_failures():
    rec = Recording(reset="none")
    rec.timeline = [(0, 1, 2, 0, 0, 5, 1), (0, 2, 2, 1, 5, 9, 2)]
    rec.causes = ["timer", "target lost"]
    assert rp.status_lines(_status_world(), rec) == [
        "transition 3 of the greedy policy", "last: approach target -> CoD target lost",
        "failures 2 (reset: none)"]
    rec.causes = ["timer", ""]  # no cause given: the outcome's name
    assert rp.status_lines(_status_world(), rec)[1] == "last: approach target -> CoD precondition"
    rec.causes = ["timer"]  # the causes lag the rows: the outcome's name
    assert rp.status_lines(_status_world(), rec)[1] == "last: approach target -> CoD precondition"


def test_status_shows_the_last_acting_perturbation():
    rec = Recording()
    rec.timeline = [(0, 1, 2, 0, 0, 5, 0)]
    rec.causes = [""]
    rec.perturbed = [Perturbed("push", 12, 0.1, 0.0), Perturbed("drop", 25, 0.0, 0.0),
                     Perturbed("noise", 40, 0.0, 0.0)]
    assert rp.status_lines(_status_world(), rec) == [
        "transition 2 of the greedy policy", "last: visual search -> CoS",
        "failures 0 (reset: scene), drop at 2.5 s"]
    rec.deposited = True  # the end replaces the perturbation note
    assert rp.status_lines(_status_world(), rec)[2] == "failures 0 (reset: scene), block deposited"
    rec.perturbed = [Perturbed("noise", 40, 0.0, 0.0)]
    rec.deposited = False
    assert rp.status_lines(_status_world(), rec)[2] == "failures 0 (reset: scene)"


def test_goal_reached():
    assert rp.goal_reached(SimpleNamespace()) == "block deposited"
    assert rp.goal_reached(SimpleNamespace(task=None)) == "block deposited"
    one = SimpleNamespace(deliveries=[("a", "c")])
    assert rp.goal_reached(SimpleNamespace(task=one)) == "block deposited"
    three = SimpleNamespace(deliveries=[("a", "c")] * 3)
    assert rp.goal_reached(SimpleNamespace(task=three)) == "3 blocks delivered in order"


# ----------------------------------------------------------------------------- greedy loop
def _theirs(world):
    """A caller's observer: stays attached."""


class _GreedyWorld:
    def __init__(self, script):
        self.behaviours = ("visual_search", "approach_target", "reach")
        self.script = list(script)
        self.ticks = 0
        self.observers = [_theirs]
        self.log = []
        self.scene = _layout_world().scene

    def attempt(self, b):
        self.log.append(("attempt", b))
        self.ticks += 10
        for obs in list(self.observers):
            obs(self)
        return self.script.pop(0)

    def idle_tick(self):
        self.log.append(("idle",))
        self.ticks += 1


class _GreedyTask:
    on_failure = "robot"

    def __init__(self, terminal_at):
        self.terminal_at = terminal_at
        self.k = 0
        self.reset_calls = []

    def outcome(self, b, a, progress):
        self.k += 1
        return b, progress + 1, 0.0, self.k == self.terminal_at

    def reset_after(self, a, terminal):
        self.reset_calls.append((a.behaviour, terminal))
        return "scene" if not a.success else "none"


@pytest.fixture
def quiet_ticks(monkeypatch):
    ticks, puts = [], []
    monkeypatch.setattr(rp, "record_tick", lambda w, rec, cam, close: ticks.append(w.ticks))
    monkeypatch.setattr(rp.resets, "put_back", lambda w, what: puts.append(what))
    return ticks, puts


def test_run_greedy_follows_the_values_until_the_goal(quiet_ticks):
    ticks, puts = quiet_ticks
    values = np.zeros((4, 3))
    values[3] = (0.0, 0.0, 1.0)  # from the failure state (3): reach
    values[2] = (0.0, 2.0, 2.0)  # from reach's CoS: a tie, the lowest index (approach target)
    values[1] = (5.0, 1.0, 1.0)
    script = [Attempt(2, True, False, 10), Attempt(1, False, True, 10, cause="precondition"),
              Attempt(0, True, False, 10, deposited=True)]
    world, task = _GreedyWorld(script), _GreedyTask(terminal_at=3)
    rec = rp.run_greedy(world, values, task)
    assert rec.reset == "robot"
    assert world.log == [("attempt", 2), ("attempt", 1), ("attempt", 0)] + [("idle",)] * 8
    assert rec.timeline == [(0, 1, 3, 2, 0, 10, 0), (0, 2, 2, 1, 10, 20, 2),
                            (0, 3, 1, 0, 20, 30, 0)]
    assert rec.causes == ["", "precondition", ""] and rec.deposited is True
    assert task.reset_calls == [(2, False), (1, False)] and puts == ["none", "scene"]
    assert ticks == [10, 20, 30] and world.observers == [_theirs]


def test_run_greedy_stops_after_max_transitions(quiet_ticks):
    _, puts = quiet_ticks
    values = np.zeros((4, 3))
    script = [Attempt(0, False, False, 10, cause="timer")] * 5
    world = _GreedyWorld(script)
    rec = Recording(reset="none")
    got = rp.run_greedy(world, values, _GreedyTask(terminal_at=99), max_transitions=2, rec=rec)
    assert got is rec and rec.reset == "none" and rec.deposited is False
    assert [r[1] for r in rec.timeline] == [1, 2] and ("idle",) not in world.log
    assert rec.timeline[1][2] == 0  # the state after the first attempt
    assert puts == ["scene", "scene"]


def test_run_greedy_default_is_30_transitions_and_detaches_on_error(quiet_ticks):
    world = _GreedyWorld([Attempt(0, False, False, 1)] * 30)
    rec = rp.run_greedy(world, np.zeros((4, 3)), _GreedyTask(terminal_at=99))
    assert len(rec.timeline) == 30
    world = _GreedyWorld([])  # attempt raises IndexError
    with pytest.raises(IndexError):
        rp.run_greedy(world, np.zeros((4, 3)), _GreedyTask(terminal_at=99))
    assert world.observers == [_theirs]


def test_a_terminal_failure_is_not_deposited(quiet_ticks):
    world = _GreedyWorld([Attempt(0, True, False, 1, deposited=False)])
    rec = rp.run_greedy(world, np.zeros((4, 3)), _GreedyTask(terminal_at=1))
    assert rec.deposited is False and world.log.count(("idle",)) == 8


# ----------------------------------------------------------------------------- logs
def _logged():
    arch = _Arch()
    world = SimpleNamespace(arch=arch, behaviours=("visual_search", "reach"), tick_dt=0.5)
    rec = Recording()
    rec.time = [1, 2, 3]
    rec.nodes = [np.arange(6.0) + 10 * k for k in range(3)]
    rec.percept_time = [2]
    rec.percept = [np.ones((3, 4))]
    rec.timeline = [(0, 1, 2, 0, 0, 5, 1)]
    return world, rec


def test_field_log_of_a_recording():
    world, rec = _logged()
    log = rp.field_log(world, rec)
    assert log.time.tolist() == [1, 2, 3] and log.time.dtype == np.int64
    assert log.trial.tolist() == [0, 0, 0] and log.trial.dtype == np.int64
    assert list(log.nodes) == world.arch.node_names
    assert log.nodes["visual_search.intention"].tolist() == [1.0, 11.0, 21.0]
    assert log.nodes["reach.cod"].tolist() == [5.0, 15.0, 25.0]
    assert log.fields["percept"].shape == (1, 3, 4) and log.fields["percept_time"].tolist() == [2]
    assert {k: v.tolist() for k, v in log.timeline.items()} == {
        "trial": [0], "transition": [1], "state": [2], "behaviour": [0], "start": [0],
        "end": [5], "outcome": [1]}
    assert log.behaviours == ("visual_search", "reach")
    assert log.states == ("visual_search", "reach", "failure") and log.decimation == 2


def test_field_log_without_transitions_has_empty_columns():
    world, rec = _logged()
    rec.timeline = []
    log = rp.field_log(world, rec)
    assert all(v.shape == (0,) and v.dtype == np.int64 for v in log.timeline.values())


def test_node_outputs_are_the_sigmoids_of_intention_cos_and_cod():
    world, rec = _logged()
    out = rp.node_outputs(world, rec)
    assert out.shape == (3, 2, 3)
    u = np.array(rec.nodes)
    np.testing.assert_array_equal(out[:, 0, 0], panels.logistic(u[:, 1]))  # intention
    np.testing.assert_array_equal(out[:, 0, 1], panels.logistic(u[:, 0]))  # cos
    np.testing.assert_array_equal(out[:, 0, 2], panels.logistic(u[:, 2]))
    np.testing.assert_array_equal(out[:, 1], panels.logistic(u[:, 3:6]))
    assert out[0, 0, 1] == 0.5  # u = 0


def test_render_frames_pass_the_history_up_to_each_frame(monkeypatch):
    world, rec = _logged()
    rec.frames = [SimpleNamespace(t=1.0), SimpleNamespace(t=1.2), SimpleNamespace(t=9.0)]
    seen = []
    monkeypatch.setattr(rp.panels, "compose", lambda f, t, o, b: seen.append(
        (f.t, t.tolist(), o.shape, b)) or f.t)
    assert rp.render_frames(world, rec) == [1.0, 1.2, 9.0]
    b = ("visual_search", "reach")
    assert seen == [(1.0, [0.5, 1.0], (2, 2, 3), b), (1.2, [0.5, 1.0], (2, 2, 3), b),
                    (9.0, [0.5, 1.0, 1.5], (3, 2, 3), b)]


def test_poster_is_the_last_frame_of_approach_deposit():
    rec = Recording()
    rec.frames = [SimpleNamespace(active=a) for a in
                  ("reach", "approach_deposit", "approach_deposit", "open_gripper", None)]
    assert rp.poster_index(rec, ()) == 2
    rec.frames = [SimpleNamespace(active=a) for a in ("approach_deposit", "reach")]
    assert rp.poster_index(rec, ()) == 0
    rec.frames = [SimpleNamespace(active=a) for a in ("reach", "open_gripper", None)]
    assert rp.poster_index(rec, ()) == 2


# ----------------------------------------------------------------------------- files
def _frames(n, size=13):
    """Black frames with one white pixel each, at a different place (no two alike)."""
    out = []
    for i in range(n):
        f = np.zeros((size, size, 3), dtype=np.uint8)
        f.reshape(-1, 3)[i % (size * size)] = 255
        out.append(f)
    return out


def test_write_gif_plays_in_real_time_and_loops(tmp_path):
    path = tmp_path / "a.gif"
    rp.write_gif(_frames(5), path, 1.0 / 30)
    with Image.open(path) as im:
        assert im.n_frames == 5 and im.info["loop"] == 0
        assert im.info["duration"] == 130  # 4 ticks of 1/30 s, in whole centiseconds


def test_write_gif_thins_long_episodes(tmp_path):
    path = tmp_path / "a.gif"
    rp.write_gif(_frames(161), path, 1.0 / 30)
    with Image.open(path) as im:
        assert im.n_frames == 81 and im.info["duration"] == 270  # stride 2
    rp.write_gif(_frames(160), path, 0.1)
    with Image.open(path) as im:
        assert im.n_frames == 160 and im.info["duration"] == 400


def test_write_gif_needs_frames(tmp_path):
    with pytest.raises(RuntimeError, match="no frames recorded"):
        rp.write_gif([], tmp_path / "a.gif", 0.1)


class _FakeWriter:
    def __init__(self, path):
        self.path = path
        self.sent = []
        self.closed = False

    def send(self, x):
        self.sent.append(x)

    def close(self):
        Path(self.path).write_bytes(b"mp4")
        self.closed = True


def test_write_mp4_through_imageio_ffmpeg(tmp_path, monkeypatch):
    calls = []

    def write_frames(path, size, **kw):
        calls.append((path, size, kw))
        w = _FakeWriter(path)
        calls.append(w)
        return w

    monkeypatch.setitem(sys.modules, "imageio_ffmpeg",
                        types.SimpleNamespace(write_frames=write_frames))
    frames = [np.zeros((4, 6, 3), dtype=np.uint8), np.ones((4, 6, 3), dtype=np.uint8)]
    path = tmp_path / "d.mp4"
    assert rp.write_mp4(frames, path, 0.05) is True
    (tmp, size, kw), writer = calls
    assert Path(tmp).parent == tmp_path and Path(tmp).name.startswith(".d.mp4.")
    assert tmp.endswith(".tmp.mp4") and size == (6, 4)
    assert kw == {"fps": 5.0, "codec": "libx264", "pix_fmt_out": "yuv420p",
                  "macro_block_size": 2, "ffmpeg_log_level": "error"}
    assert writer.sent[0] is None and len(writer.sent) == 3 and writer.closed
    assert writer.sent[2].tolist() == frames[1].tolist()
    assert path.read_bytes() == b"mp4" and not Path(tmp).exists()


def test_write_mp4_through_an_ffmpeg_executable(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # import fails
    monkeypatch.setattr(rp.shutil, "which", lambda name: "/opt/ffmpeg" if name == "ffmpeg"
                        else None)
    runs = []

    def run(cmd, input, check):
        runs.append((cmd, input, check))
        Path(cmd[-1]).write_bytes(b"x")

    monkeypatch.setattr(rp.subprocess, "run", run)
    frames = [np.zeros((2, 4, 3), dtype=np.uint8), np.full((2, 4, 3), 3, dtype=np.uint8)]
    path = tmp_path / "d.mp4"
    assert rp.write_mp4(frames, path, 1.0 / 30) is True
    (cmd, data, check), = runs
    assert cmd[:-1] == ["/opt/ffmpeg", "-loglevel", "error", "-y", "-f", "rawvideo",
                        "-pix_fmt", "rgb24", "-s", "4x2", "-r", "7.5000", "-i", "-", "-c:v",
                        "libx264", "-pix_fmt", "yuv420p"]
    assert cmd[-1].endswith(".tmp.mp4") and check is True
    assert data == frames[0].tobytes() + frames[1].tobytes()
    assert path.read_bytes() == b"x"


def test_write_mp4_without_an_encoder_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    monkeypatch.setattr(rp.shutil, "which", lambda name: None)
    path = tmp_path / "d.mp4"
    assert rp.write_mp4(_frames(1), path, 0.1) is False
    assert list(tmp_path.iterdir()) == []


def test_save_png(tmp_path):
    frame = np.zeros((3, 5, 3), dtype=np.uint8)
    frame[1, 2] = (10, 20, 30)
    rp._save_png(frame, tmp_path / "f.png")
    with Image.open(tmp_path / "f.png") as im:
        assert np.asarray(im).tolist() == frame.tolist()


def test_gif_path(tmp_path):
    assert rp.gif_path(tmp_path, None) == tmp_path / "demo.gif"
    assert rp.gif_path(tmp_path, tmp_path) == tmp_path / "demo.gif"
    new = tmp_path / "out" / "more"
    assert rp.gif_path(tmp_path, new) == new / "demo.gif" and new.is_dir()
    deep = tmp_path / "a" / "b" / "x.GIF"
    assert rp.gif_path(tmp_path, str(deep)) == deep and deep.parent.is_dir()
    with pytest.raises(UserError) as e:
        rp.gif_path(tmp_path, tmp_path / "c" / "x.png")
    assert str(e.value).startswith(f"--out {tmp_path / 'c' / 'x.png'}: the demo is written "
                                   "as a GIF")
    assert e.value.hint == "give a directory or a file name ending in .gif"
    assert not (tmp_path / "c").exists()


def test_load_demo_needs_a_run_directory(tmp_path):
    with pytest.raises(UserError) as e:
        rp.load_demo(tmp_path)
    assert str(e.value).startswith(f"{tmp_path}: not a run directory (no spec.resolved.yaml)")


def test_load_demo_reads_the_spec_as_a_bullet_task(tmp_path, monkeypatch):
    root = Path(__file__).resolve().parents[1]
    (tmp_path / "spec.resolved.yaml").write_text(
        (root / "tasks" / "pick_place.yaml").read_text(encoding="utf-8"), encoding="utf-8")
    values = np.arange(24.0).reshape(2, 3, 4)
    seen = []
    monkeypatch.setattr(rp, "load_values", lambda d: seen.append(d) or values)
    spec, v = rp.load_demo(str(tmp_path), trial=1)
    assert spec.world == "bullet" and spec.name == "pick_place"
    assert seen == [tmp_path] and v.tolist() == values[1].tolist()
    with pytest.raises(UserError, match="--trial 2"):
        rp.load_demo(tmp_path, trial=2)
    assert rp.load_demo(tmp_path)[1].tolist() == values[0].tolist()


def test_check_display(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    with pytest.raises(UserError) as e:
        rp.check_display()
    assert str(e.value).startswith("--gui: no display to open pybullet's window on "
                                   "(DISPLAY is not set)")
    assert e.value.hint == "run `dftseq demo RUN_DIR` without --gui to write the GIF"
    monkeypatch.setenv("DISPLAY", "")
    with pytest.raises(UserError):
        rp.check_display()
    monkeypatch.setenv("DISPLAY", ":0")
    assert rp.check_display() is None


def test_real_time_sleeps_off_the_lead_and_resyncs_after_a_lag(monkeypatch):
    clock = {"t": 10.0}
    slept = []
    monkeypatch.setattr(rp.time, "perf_counter", lambda: clock["t"])
    monkeypatch.setattr(rp.time, "sleep", slept.append)
    pace = rp.RealTime(0.1)
    assert pace.tick_dt == 0.1 and pace.next == 10.0
    clock["t"] = 10.02
    pace(None)
    assert slept == [pytest.approx(0.08)] and pace.next == pytest.approx(10.1)
    clock["t"] = 10.5  # behind: no sleep, start again from now
    pace(None)
    assert len(slept) == 1 and pace.next == 10.5
    clock["t"] = 10.6  # exactly on time: no sleep either
    pace(None)
    assert len(slept) == 1 and pace.next == 10.6


def test_run_greedy_chooses_among_the_behaviours_only(quiet_ticks):
    values = np.zeros((4, 4))  # T(lambda)'s tables have a column past the behaviours
    values[3] = (0.0, 1.0, 0.0, 9.0)
    world = _GreedyWorld([Attempt(1, True, False, 1, deposited=True)])
    rec = rp.run_greedy(world, values, _GreedyTask(terminal_at=1))
    assert world.log[0] == ("attempt", 1) and rec.timeline[0][3] == 1
