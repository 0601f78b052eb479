"""Known answers for the physics-alone log (``dftseq.bullet.physics_log``) against a fake
client, and for the package's lazy entry points (``dftseq.bullet``)."""

from __future__ import annotations

import importlib.util

import numpy as np
import pytest

import dftseq.bullet as pkg
from dftseq.bullet import physics_log as pl
from dftseq.bullet.physics_log import PhysicsLog, joint_state, record, replay, stop_recording
from dftseq.bullet.sim import Sim
from dftseq.errors import UserError


class FakeClient:
    """Answers every call with its name and arguments; ``value`` is a plain attribute."""

    value = 42

    def __init__(self):
        self.calls = []

    def __getattr__(self, name):
        if name.startswith("_"):
            raise AttributeError(name)

        def call(*args, **kw):
            self.calls.append((name, args, kw))
            return name
        return call


def test_mutating_prefixes():
    assert pl.MUTATING_PREFIXES == ("set", "reset", "apply", "change", "create", "remove",
                                    "step", "load")


def test_steps_counts_step_simulation_calls_only():
    log = PhysicsLog([("stepSimulation", (), {}), ("setGravity", (0, 0, -1), {}),
                      ("stepSimulation", (), {}), ("stepSimulationX", (), {})])
    assert log.steps == 2
    assert PhysicsLog().steps == 0 and PhysicsLog().calls == []
    assert PhysicsLog().calls is not PhysicsLog().calls


@pytest.mark.parametrize("name", ["setGravity", "resetJointState", "applyExternalForce",
                                  "changeDynamics", "createMultiBody", "removeBody",
                                  "stepSimulation", "loadURDF"])
def test_state_changing_calls_are_logged_and_passed_on(name):
    fake = FakeClient()
    sim = type("S", (), {})()
    sim.client = fake
    log = record(sim)
    assert getattr(sim.client, name)(1, 2, k=3) == name
    assert log.calls == [(name, (1, 2), {"k": 3})]
    assert fake.calls == [(name, (1, 2), {"k": 3})]


@pytest.mark.parametrize("name", ["getJointStates", "rayTestBatch", "computeViewMatrix",
                                  "isConnected", "disconnect", "Step", "getSetting"])
def test_reads_are_passed_on_but_not_logged(name):
    fake = FakeClient()
    sim = type("S", (), {})()
    sim.client = fake
    log = record(sim)
    assert getattr(sim.client, name)(5) == name
    assert log.calls == [] and fake.calls == [(name, (5,), {})]


def test_attributes_that_are_not_functions_are_passed_through():
    fake = FakeClient()
    sim = type("S", (), {})()
    sim.client = fake
    record(sim)
    assert sim.client.value == 42


def test_stop_recording_only_unwraps_a_recording_client():
    fake = FakeClient()
    sim = type("S", (), {})()
    sim.client = fake
    stop_recording(sim)
    assert sim.client is fake
    record(sim)
    stop_recording(sim)
    assert sim.client is fake
    stop_recording(sim)
    assert sim.client is fake


def test_replay_issues_the_calls_in_order():
    fake = FakeClient()
    sim = type("S", (), {})()
    sim.client = fake
    log = PhysicsLog([("setGravity", (0, 0, -9.81), {}), ("stepSimulation", (), {}),
                      ("changeDynamics", (1, -1), {"mass": 2.0})])
    replay(sim, log)
    assert fake.calls == log.calls


def test_joint_state_of_a_real_body():
    sim = Sim()
    try:
        from dftseq.data import robot_urdf

        uid = sim.load_urdf("r", str(robot_urdf()))
        c = sim.client
        c.resetJointState(uid, 0, 0.5, 0.25)
        c.resetJointState(uid, 4, -0.75, 1.5)
        js = joint_state(sim, uid)
        assert js.shape == (21, 2) and js.dtype == np.float64
        assert js[0].tolist() == [0.5, 0.25] and js[4].tolist() == [-0.75, 1.5]
        assert js[1].tolist() == [0.0, 0.0] and js[20].tolist() == [0.0, 0.0]
    finally:
        sim.close()


def test_a_recorded_world_replays_into_a_fresh_one_exactly():
    def build():
        s = Sim()
        s.create_plane("floor", (1, 1, 1, 1))
        s.create_box("b", (0.05, 0.05, 0.05), (0, 0, 0.3), (1, 0, 0, 1), mass=1.0)
        return s

    a = build()
    log = record(a)
    a.client.applyExternalForce(a.uid("b"), -1, [5.0, 0.0, 0.0], [0, 0, 0.3], 1)  # WORLD_FRAME
    a.step(20)
    stop_recording(a)
    b = build()
    replay(b, log)
    assert log.steps == 20 and [n for n, _, _ in log.calls][0] == "applyExternalForce"
    assert a.base_position("b").tolist() == b.base_position("b").tolist()
    assert a.base_position("b")[0] > 0.0
    a.close()
    b.close()


# ----------------------------------------------------------------------------- the package
def test_exports_and_install_hint():
    assert pkg.INSTALL_HINT == "install the physics extra: pip install 'dftseq[bullet]'"
    assert pkg.__all__ == ["BulletRunner", "BulletWorld", "calibrate", "demo",
                           "make_bullet_runner", "INSTALL_HINT", "require_pybullet"]
    from dftseq.bullet import calibration, runner, world
    from dftseq.bullet import replay as rp

    assert pkg.make_bullet_runner is runner.make_bullet_runner
    assert pkg.BulletRunner is runner.BulletRunner and pkg.BulletWorld is world.BulletWorld
    assert pkg.demo is rp.demo and pkg.calibrate is calibration.calibrate
    with pytest.raises(AttributeError, match="module 'dftseq.bullet' has no attribute 'nope'"):
        pkg.nope  # noqa: B018


def test_require_pybullet_passes_when_installed():
    assert pkg.require_pybullet() is None


@pytest.mark.parametrize("error", [None, ImportError, ValueError])
def test_require_pybullet_without_pybullet(monkeypatch, error):
    def find_spec(name):
        assert name == "pybullet"
        if error is not None:
            raise error("x")
        return None

    monkeypatch.setattr(importlib.util, "find_spec", find_spec)
    with pytest.raises(UserError) as e:
        pkg.require_pybullet()
    assert str(e.value).startswith("a youBot (world: bullet) task needs pybullet, which is "
                                   "not installed")
    assert e.value.hint == pkg.INSTALL_HINT
    with pytest.raises(UserError, match="^the demo needs pybullet"):
        pkg.require_pybullet("the demo")
