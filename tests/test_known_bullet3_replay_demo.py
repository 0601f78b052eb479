"""Known answers for the demo's orchestration (``dftseq.bullet.replay.demo`` and ``gui``) with
every step stubbed (what is called with what, which files go where, the world always closed),
the timeline figure's size and the demo log's place in data.h5."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import h5py
import numpy as np
import pytest
from PIL import Image

from dftseq.bullet import replay as rp
from dftseq.bullet.replay import Recording
from dftseq.errors import UserError
from dftseq.spec.model import TaskSpec

SEQ = ["visual_search", "approach_target", "orient_arm"]


def _spec(**bullet) -> TaskSpec:
    return TaskSpec(name="t", world="bullet", behaviours=SEQ, sequence=SEQ, bullet=bullet)


class World:
    made: list[World] = []

    def __init__(self, spec, ws, ns, gui=False):
        self.spec, self.seeds, self.gui = spec, (ws, ns), gui
        self.task = SimpleNamespace(name="task")
        self.tick_dt = 0.25
        self.behaviours = tuple(spec.behaviours)
        self.observers = []
        self.closed = False
        World.made.append(self)

    def close(self):
        self.closed = True


@pytest.fixture
def stubs(monkeypatch, tmp_path):
    World.made = []
    calls: dict[str, list] = {}

    def log(name, result=None):
        def f(*args, **kw):
            calls.setdefault(name, []).append((args, kw))
            return result(*args, **kw) if callable(result) else result
        return f

    values = np.zeros((4, 4))
    spec = _spec()
    monkeypatch.setattr(rp, "load_demo", log("load_demo", (spec, values)))
    monkeypatch.setattr(rp, "BulletWorld", World)
    monkeypatch.setattr(rp.pt, "attach", log("attach"))
    rec_out = Recording()
    rec_out.frames = [SimpleNamespace(active="approach_deposit"), SimpleNamespace(active=None)]
    monkeypatch.setattr(rp, "run_greedy", log("run_greedy", rec_out))
    frames = ["f0", "f1"]
    monkeypatch.setattr(rp, "render_frames", log("render_frames", frames))
    monkeypatch.setattr(rp, "write_gif", log("write_gif"))
    monkeypatch.setattr(rp, "write_mp4", log("write_mp4", True))
    monkeypatch.setattr(rp, "_save_png", log("_save_png"))
    monkeypatch.setattr(rp, "timeline_png", log("timeline_png"))
    monkeypatch.setattr(rp, "field_log", log("field_log", "LOG"))
    monkeypatch.setattr(rp, "write_field_log", log("write_field_log"))
    return SimpleNamespace(calls=calls, values=values, spec=spec, rec=rec_out, run=tmp_path)


def test_demo_writes_gif_mp4_poster_and_timeline(stubs):
    run = stubs.run
    gif = rp.demo(run, seed=4)
    c = stubs.calls
    assert gif == run / "demo.gif"
    assert c["load_demo"] == [((run, 0), {})]
    w, = World.made
    assert w.closed and w.gui is False
    ws, ns = w.seeds
    assert (ws.entropy, ws.spawn_key, ns.spawn_key) == (4, (0, 1), (0, 2))
    (args, kw), = c["attach"]
    assert args[0] is w and args[1] == () and kw == {}
    assert args[2].random() == np.random.default_rng(np.random.SeedSequence(
        4, spawn_key=(0, 3))).random()
    assert set(args[4]) == set(SEQ)
    (args, kw), = c["run_greedy"]
    assert args[0] is w and args[1] is stubs.values and args[2] is w.task
    assert isinstance(kw["rec"], Recording) and kw["rec"].reset == "scene"
    assert c["render_frames"] == [((w, stubs.rec), {})]
    assert c["write_gif"] == [((["f0", "f1"], run / "demo.gif", 0.25), {})]
    assert c["write_mp4"] == [((["f0", "f1"], run / "demo.mp4", 0.25), {})]
    assert c["_save_png"] == [(("f0", run / "demo_frame.png"), {})]  # approach deposit
    assert c["timeline_png"] == [((w, stubs.rec, run / "demo_timeline.png"), {})]
    assert "write_field_log" not in c  # no data.h5


def test_demo_perturbations_share_the_recordings_list(stubs):
    rp.demo(stubs.run, perturb="push")
    (args, _), = stubs.calls["attach"]
    assert args[1] == ("push",)
    (_, kw), = stubs.calls["run_greedy"]
    assert kw["rec"].perturbed is args[3]


def test_demo_options(stubs):
    run = stubs.run
    (run / "data.h5").write_bytes(b"")
    out = run / "movies" / "x.gif"
    assert rp.demo(run, out=out, video=False, reset="none", trial=2) == out
    c = stubs.calls
    assert c["load_demo"] == [((run, 2), {})]
    w, = World.made
    assert w.spec.bullet.reset == "none"
    assert c["run_greedy"][0][1]["rec"].reset == "none"
    assert "write_mp4" not in c
    assert c["_save_png"][0][0][1] == run / "movies" / "x_frame.png"
    assert c["timeline_png"][0][0][2] == run / "movies" / "x_timeline.png"
    assert c["field_log"] == [((w, stubs.rec), {})]
    assert c["write_field_log"] == [((run, "LOG"), {})]


def test_demo_refuses_bad_options_before_building_a_world(stubs):
    with pytest.raises(UserError, match="--perturb 'wind'"):
        rp.demo(stubs.run, perturb="wind")
    with pytest.raises(UserError, match="--reset 'all'"):
        rp.demo(stubs.run, reset="all")
    assert World.made == [] and "load_demo" not in stubs.calls


def test_demo_closes_the_world_on_an_error(stubs, monkeypatch):
    def boom(*a, **k):
        raise RuntimeError("boom")

    monkeypatch.setattr(rp, "render_frames", boom)
    with pytest.raises(RuntimeError, match="boom"):
        rp.demo(stubs.run)
    assert World.made[0].closed


def test_gui_paces_the_greedy_policy_in_a_window(stubs, monkeypatch):
    monkeypatch.setenv("DISPLAY", ":1")
    stubs.rec.deposited = True
    assert rp.gui(stubs.run, seed=6, trial=1) is True
    w, = World.made
    assert w.gui is True and w.closed
    assert w.seeds[0].entropy == 6 and w.seeds[1].spawn_key == (0, 2)
    assert stubs.calls["load_demo"] == [((stubs.run, 1), {})]
    pace, = w.observers
    assert isinstance(pace, rp.RealTime) and pace.tick_dt == 0.25
    (args, kw), = stubs.calls["run_greedy"]
    assert args == (w, stubs.values, w.task) and kw == {}
    stubs.rec.deposited = False
    assert rp.gui(stubs.run) is False
    assert stubs.calls["load_demo"][1] == ((stubs.run, 0), {})


def test_gui_needs_a_display(stubs, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    with pytest.raises(UserError, match="--gui"):
        rp.gui(stubs.run)
    assert World.made == []


# ----------------------------------------------------------------------------- figures
def _timeline_world():
    arch = SimpleNamespace(node_names=["visual_search.intention", "reach.intention"])
    return SimpleNamespace(behaviours=("visual_search", "reach"), tick_dt=0.5, arch=arch,
                           task=None)


def test_timeline_png_is_a_10_by_7_inch_figure(tmp_path):
    rec = Recording()
    rec.time = [1, 2, 3, 4]
    rec.nodes = [np.array([0.0, 1.0]), np.array([1.0, 0.0]), np.array([2.0, -1.0]),
                 np.array([0.5, 0.5])]
    rec.profile = [np.zeros(8), np.ones(8), np.zeros(8), np.ones(8)]
    rec.timeline = [(0, 1, 2, 0, 0, 2, 0), (0, 2, 0, 1, 2, 4, 1)]
    rec.deposited = True
    path = tmp_path / "t.png"
    rp.timeline_png(_timeline_world(), rec, path)
    with Image.open(path) as im:
        assert im.size == (1000, 700)


def _run_file(path):
    from dftseq import build
    from dftseq.record.writer import RunWriter

    spec = TaskSpec(name="t", world="abstract", behaviours=SEQ, sequence=SEQ)
    with RunWriter.create(path, trial_ids=np.array([0]), names=build.names(spec),
                          value_shape=None, events=False, attrs={}):
        pass


def test_write_field_log_replaces_the_old_demo_groups(tmp_path):
    from dftseq.behavior.fieldlog import FieldLog

    path = tmp_path / "data.h5"
    _run_file(path)
    with h5py.File(path, "r+") as f:
        f.create_group("fields/demo").create_dataset("x", data=[1])
        f.require_group("fields").create_group("other")
        f.create_group("demo").create_dataset("old", data=[1])
    log = FieldLog(time=np.array([0, 2], dtype=np.int64), trial=np.zeros(2, dtype=np.int64),
                   nodes={"a.intention": np.array([0.5, 1.5])}, behaviours=("a",),
                   states=("a", "failure"), decimation=2)
    rp.write_field_log(tmp_path, log)
    with h5py.File(path, "r") as f:
        assert "demo" not in f["fields"] and "other" in f["fields"]
        assert "old" not in f["demo"]
        names = set(f["demo"])
        assert "nodes" in names
        assert f["demo/nodes/a.intention"][()].tolist() == [0.5, 1.5]


def test_write_field_log_into_a_file_without_a_demo(tmp_path):
    from dftseq.behavior.fieldlog import FieldLog

    path = tmp_path / "data.h5"
    _run_file(path)
    log = FieldLog(time=np.array([1], dtype=np.int64), trial=np.zeros(1, dtype=np.int64),
                   nodes={"n": np.array([3.0])})
    rp.write_field_log(Path(tmp_path), log)
    with h5py.File(path, "r") as f:
        assert "demo" in f and "demo" not in f["fields"]
        assert f["demo/nodes/n"][()].tolist() == [3.0]
