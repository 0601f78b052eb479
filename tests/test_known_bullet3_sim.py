"""Known answers for the pybullet wrapper (``dftseq.bullet.sim``): the engine's parameters,
the bodies it creates (their shapes, colours, masses, frictions and poses read back from
pybullet), rays, contact forces and the camera's matrices - values worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dftseq.bullet import sim as sim_module
from dftseq.bullet.physics_log import record, stop_recording
from dftseq.bullet.sim import Sim, pb
from dftseq.data import robot_urdf

RED = (1.0, 0.0, 0.0, 1.0)
URDF = str(robot_urdf())


@pytest.fixture
def sim():
    s = Sim()
    yield s
    s.close()


def _calls(log, name):
    return [(a, k) for n, a, k in log.calls if n == name]


# ----------------------------------------------------------------------------- engine
def test_defaults_are_240_hz_and_50_solver_iterations(sim):
    p = sim.client.getPhysicsEngineParameters()
    assert sim.hz == 240 and sim.dt == 1.0 / 240 and sim.solver_iterations == 50
    assert p["fixedTimeStep"] == pytest.approx(1.0 / 240, abs=1e-15)
    assert p["numSolverIterations"] == 50
    assert (p["gravityAccelerationX"], p["gravityAccelerationY"],
            p["gravityAccelerationZ"]) == (0.0, 0.0, -9.81)
    assert sim.bodies == {}


def test_rate_and_iterations_are_passed_to_the_engine():
    s = Sim(hz=120.0, solver_iterations=7.0)
    try:
        p = s.client.getPhysicsEngineParameters()
        assert isinstance(s.hz, int) and isinstance(s.solver_iterations, int)
        assert s.hz == 120 and s.dt == 1.0 / 120
        assert p["fixedTimeStep"] == pytest.approx(1.0 / 120, abs=1e-15)
        assert p["numSolverIterations"] == 7
    finally:
        s.close()


def test_configure_asks_for_deterministic_overlapping_pairs():
    s = Sim(hz=60, solver_iterations=9)
    try:
        log = record(s)
        s._configure()
        stop_recording(s)
        (args, kw), = _calls(log, "setPhysicsEngineParameter")
        assert args == () and kw == {"fixedTimeStep": 1.0 / 60, "numSolverIterations": 9,
                                     "deterministicOverlappingPairs": 1}
        assert _calls(log, "setGravity") == [((0.0, 0.0, -9.81), {})]
    finally:
        s.close()


def test_step_steps_n_times_and_once_by_default(sim):
    log = record(sim)
    sim.step()
    assert log.steps == 1
    sim.step(4)
    assert log.steps == 5
    sim.step(0)
    assert log.steps == 5


def test_close_disconnects_once():
    s = Sim()
    c = s.client
    s.close()
    assert s.client is None
    assert not c.isConnected()
    assert "disconnect" not in vars(c)  # looked up, never cached
    s.close()  # a second close does nothing
    assert s.client is None


def test_the_bound_client_caches_functions_but_not_disconnect(sim):
    c = sim.client
    f = c.getNumBodies
    assert "getNumBodies" in vars(c) and c.getNumBodies is f
    assert f() == 0
    assert c.getNumBodies() == 0


# ----------------------------------------------------------------------------- bodies
def test_create_box_shape_colour_mass_friction_and_pose(sim):
    uid = sim.create_box("b", (0.1, 0.2, 0.3), (1.0, 2.0, 3.0), (0.1, 0.2, 0.3, 0.4),
                         mass=2.5, friction=0.7)
    c = sim.client
    assert sim.uid("b") == uid and sim.bodies == {"b": uid}
    col = c.getCollisionShapeData(uid, -1)[0]
    assert col[2] == pb.GEOM_BOX
    np.testing.assert_allclose(col[3], (0.2, 0.4, 0.6), atol=1e-6)
    vis = c.getVisualShapeData(uid)[0]
    assert vis[2] == pb.GEOM_BOX
    np.testing.assert_allclose(vis[3], (0.2, 0.4, 0.6), atol=1e-6)
    np.testing.assert_allclose(vis[7], (0.1, 0.2, 0.3, 0.4), atol=1e-6)
    dyn = c.getDynamicsInfo(uid, -1)
    assert dyn[0] == 2.5 and dyn[1] == pytest.approx(0.7) and dyn[7] == pytest.approx(0.001)
    np.testing.assert_allclose(sim.base_position("b"), (1.0, 2.0, 3.0), atol=1e-9)


def test_create_box_defaults_are_static_with_friction_one(sim):
    uid = sim.create_box("b", (0.05, 0.05, 0.05), (0, 0, 1), RED)
    dyn = sim.client.getDynamicsInfo(uid, -1)
    assert dyn[0] == 0.0 and dyn[1] == 1.0
    sim.step(10)  # static: it does not fall
    np.testing.assert_allclose(sim.base_position("b"), (0, 0, 1), atol=1e-12)


def test_create_cylinder_is_static_with_radius_and_height(sim):
    uid = sim.create_cylinder("c", 0.07, 0.3, (0.5, -0.5, 0.15), (0.0, 1.0, 0.0, 1.0))
    c = sim.client
    assert sim.bodies == {"c": uid}
    col = c.getCollisionShapeData(uid, -1)[0]
    assert col[2] == pb.GEOM_CYLINDER
    np.testing.assert_allclose(col[3][:2], (0.3, 0.07), atol=1e-6)
    vis = c.getVisualShapeData(uid)[0]
    assert vis[2] == pb.GEOM_CYLINDER
    np.testing.assert_allclose(vis[3][:2], (0.3, 0.07), atol=1e-6)
    np.testing.assert_allclose(vis[7], (0.0, 1.0, 0.0, 1.0))
    assert c.getDynamicsInfo(uid, -1)[0] == 0.0
    np.testing.assert_allclose(sim.base_position("c"), (0.5, -0.5, 0.15), atol=1e-9)


def test_open_box_is_a_floor_plate_and_four_walls(sim):
    # inner 0.2, wall 0.01, height 0.1: outer half width 0.11, walls centred at +-0.105
    uid = sim.create_open_box("k", (1.0, 2.0, 9.0), 0.2, 0.01, 0.1, (0.0, 0.0, 1.0, 1.0))
    c = sim.client
    assert sim.bodies == {"k": uid}
    np.testing.assert_allclose(sim.base_position("k"), (1.0, 2.0, 0.0), atol=1e-9)  # z = 0
    assert c.getNumJoints(uid) == 5
    want = [((0.22, 0.22, 0.01), (1.0, 2.0, 0.005)),
            ((0.01, 0.22, 0.1), (1.105, 2.0, 0.05)),
            ((0.01, 0.22, 0.1), (0.895, 2.0, 0.05)),
            ((0.22, 0.01, 0.1), (1.0, 2.105, 0.05)),
            ((0.22, 0.01, 0.1), (1.0, 1.895, 0.05))]
    for link, (size, pos) in enumerate(want):
        col = c.getCollisionShapeData(uid, link)[0]
        assert col[2] == pb.GEOM_BOX
        np.testing.assert_allclose(col[3], size, atol=1e-6)
        np.testing.assert_allclose(c.getLinkState(uid, link)[4], pos, atol=1e-6)
        np.testing.assert_allclose(c.getLinkState(uid, link)[0], pos, atol=1e-6)  # inertia
        np.testing.assert_allclose(c.getLinkState(uid, link)[5], (0, 0, 0, 1), atol=1e-9)
        info = c.getJointInfo(uid, link)
        assert info[2] == pb.JOINT_FIXED and info[16] == -1  # every part on the base
        assert c.getDynamicsInfo(uid, link)[0] == 0.0
    vis = c.getVisualShapeData(uid)
    assert len(vis) == 5
    for v, (size, _) in zip(vis, want, strict=True):
        np.testing.assert_allclose(v[3], size, atol=1e-6)
        np.testing.assert_allclose(v[7], (0.0, 0.0, 1.0, 1.0))


def test_a_block_dropped_into_the_open_box_stays_inside(sim):
    sim.create_open_box("k", (0.0, 0.0), 0.2, 0.01, 0.1, RED)
    sim.create_box("b", (0.02, 0.02, 0.02), (0.0, 0.0, 0.05), RED, mass=0.1)
    sim.step(120)
    x, y, z = sim.base_position("b")
    assert abs(x) < 1e-3 and abs(y) < 1e-3 and z == pytest.approx(0.01 + 0.02, abs=2e-3)


def test_plane_is_a_20_m_box_with_its_top_at_zero(sim):
    uid = sim.create_plane("floor", (0.5, 0.5, 0.5, 1.0))
    c = sim.client
    np.testing.assert_allclose(c.getCollisionShapeData(uid, -1)[0][3], (20.0, 20.0, 0.02),
                               atol=1e-6)
    np.testing.assert_allclose(sim.base_position("floor"), (0.0, 0.0, -0.01), atol=1e-9)
    dyn = c.getDynamicsInfo(uid, -1)
    assert dyn[0] == 0.0 and dyn[1] == 1.0
    np.testing.assert_allclose(c.getVisualShapeData(uid)[0][7], (0.5, 0.5, 0.5, 1.0))


def test_set_base_pose_sets_yaw_and_stops_the_body(sim):
    sim.create_box("b", (0.02, 0.02, 0.02), (0, 0, 1), RED, mass=1.0)
    c = sim.client
    c.resetBaseVelocity(sim.uid("b"), [1, 2, 3], [4, 5, 6])
    sim.set_base_pose("b", (1.0, 2.0, 0.5), math.pi / 2)
    pos, orn = c.getBasePositionAndOrientation(sim.uid("b"))
    np.testing.assert_allclose(pos, (1.0, 2.0, 0.5), atol=1e-12)
    s = math.sqrt(0.5)
    np.testing.assert_allclose(orn, (0.0, 0.0, s, s), atol=1e-9)
    lin, ang = c.getBaseVelocity(sim.uid("b"))
    assert lin == (0.0, 0.0, 0.0) and ang == (0.0, 0.0, 0.0)
    sim.set_base_pose("b", (0.0, 0.0, 0.5))  # yaw 0 by default
    np.testing.assert_allclose(c.getBasePositionAndOrientation(sim.uid("b"))[1], (0, 0, 0, 1),
                               atol=1e-12)


def test_move_base_keeps_the_orientation(sim):
    sim.create_box("b", (0.02, 0.02, 0.02), (0, 0, 0), RED)
    sim.set_base_pose("b", (0, 0, 0), 1.0)
    before = sim.client.getBasePositionAndOrientation(sim.uid("b"))[1]
    sim.move_base("b", (3.0, -1.0, 0.2))
    pos, orn = sim.client.getBasePositionAndOrientation(sim.uid("b"))
    np.testing.assert_allclose(pos, (3.0, -1.0, 0.2), atol=1e-12)
    assert orn == before
    np.testing.assert_allclose(orn, (0, 0, math.sin(0.5), math.cos(0.5)), atol=1e-9)


def test_load_urdf_flags_position_and_fixed_base(sim):
    log = record(sim)
    uid = sim.load_urdf("bot", URDF, position=(0.5, 0.25, 0.0))
    stop_recording(sim)
    (args, kw), = _calls(log, "loadURDF")
    assert args == (URDF,)
    assert kw == {"basePosition": [0.5, 0.25, 0.0], "useFixedBase": True,
                  "flags": pb.URDF_USE_INERTIA_FROM_FILE | pb.URDF_USE_SELF_COLLISION
                  | pb.URDF_USE_SELF_COLLISION_EXCLUDE_PARENT}
    assert sim.bodies == {"bot": uid}
    np.testing.assert_allclose(sim.base_position("bot"), (0.5, 0.25, 0.0), atol=1e-12)
    # the inertia of arm_link_1 is the URDF's (not recomputed from its box)
    np.testing.assert_allclose(sim.client.getDynamicsInfo(uid, 4)[2], (0.0029, 0.0036, 0.0032),
                               atol=1e-7)


def test_load_urdf_defaults_to_the_origin_and_a_fixed_base(sim):
    log = record(sim)
    sim.load_urdf("bot", URDF)
    stop_recording(sim)
    (_, kw), = _calls(log, "loadURDF")
    assert kw["basePosition"] == [0, 0, 0] and kw["useFixedBase"] is True


# ----------------------------------------------------------------------------- sensing
def test_ray_batch_gives_hit_body_and_fraction(sim):
    uid = sim.create_box("b", (0.1, 0.1, 0.1), (1.0, 0.0, 0.0), RED)
    starts = np.array([[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    ends = np.array([[2.0, 0.0, 0.0], [2.0, 1.0, 0.0]])
    (h0, f0), (h1, f1) = sim.ray_batch(starts, ends)
    assert h0 == uid and f0 == pytest.approx(0.45, abs=1e-6)  # face at x = 0.9 of 2 m
    assert (h1, f1) == (-1, 1.0)


def test_friction_anchor_is_set_on_every_given_link(sim):
    uid = sim.create_box("b", (0.1, 0.1, 0.1), (1.0, 0.0, 0.0), RED)
    log = record(sim)
    sim.friction_anchor(uid, [-1, 2.0])
    stop_recording(sim)
    assert _calls(log, "changeDynamics") == [((uid, -1), {"frictionAnchor": 1}),
                                             ((uid, 2), {"frictionAnchor": 1})]
    assert isinstance(log.calls[1][1][1], int)


@pytest.fixture
def resting(sim):
    """A 2 kg box resting on a static floor box (about 200 steps to settle)."""
    floor = sim.create_box("floor", (1.0, 1.0, 0.05), (0, 0, -0.05), RED)
    box = sim.create_box("b", (0.05, 0.05, 0.05), (0, 0, 0.05), RED, mass=2.0)
    sim.step(60)
    return sim, floor, box


def test_contact_normal_sum_is_the_weight_of_a_resting_box(resting):
    sim, floor, box = resting
    assert sim.contact_normal_sum(box, None, -99) == pytest.approx(2.0 * 9.81, rel=0.02)
    assert sim.contact_normal_sum(box, -1, -99) == pytest.approx(2.0 * 9.81, rel=0.02)
    assert sim.contact_normal_sum(floor, None, -99) == pytest.approx(2.0 * 9.81, rel=0.02)


def test_contact_normal_sum_excludes_a_body_and_skipped_links(resting):
    sim, floor, box = resting
    assert sim.contact_normal_sum(box, None, floor) == 0.0
    assert sim.contact_normal_sum(box, None, -99, skip_links=[-1]) == 0.0
    assert sim.contact_normal_sum(box, 0, -99) == 0.0  # a link the box does not have
    assert isinstance(sim.contact_normal_sum(box, None, floor), float)


def test_rgbd_matrices_size_and_near_far(sim):
    sim.create_plane("floor", (0.2, 0.9, 0.2, 1.0))
    f = sim.rgbd((0, 0, 1.0), (0, 0, 0), (0, 1, 0), 8, 6, 90.0)
    assert f.rgb.shape == (6, 8, 3) and f.rgb.dtype == np.uint8
    assert f.depth.shape == (6, 8) and f.depth.dtype == np.float64
    assert (f.near, f.far) == (0.02, 6.0)
    view = np.eye(4)
    view[2, 3] = -1.0  # the eye 1 m above, looking down, y up
    np.testing.assert_allclose(f.view, view, atol=1e-6)
    n, fa, a = 0.02, 6.0, 8 / 6
    proj = np.zeros((4, 4))
    proj[0, 0], proj[1, 1] = 1.0 / a, 1.0  # 1 / tan(45 deg)
    proj[2, 2], proj[2, 3], proj[3, 2] = (fa + n) / (n - fa), 2 * fa * n / (n - fa), -1.0
    np.testing.assert_allclose(f.proj, proj, atol=1e-6)
    np.testing.assert_allclose(f.metric_depth(), 1.0, atol=2e-3)  # the floor, 1 m below
    g = f.rgb.astype(int)
    assert (g[:, :, 1] > g[:, :, 0] + 50).all() and (g[:, :, 1] > g[:, :, 2] + 50).all()


def test_rgbd_near_far_and_render_depth(sim):
    sim.create_plane("floor", (0.2, 0.9, 0.2, 1.0))
    f = sim.rgbd((0, 0, 0.5), (0, 0, 0), (0, 1, 0), 4, 4, 60.0, near=0.1, far=3.0)
    assert (f.near, f.far) == (0.1, 3.0)
    assert f.proj[2, 2] == pytest.approx(3.1 / -2.9, abs=1e-6)
    rgb, depth = sim.render((0, 0, 0.5), (0, 0, 0), (0, 1, 0), 4, 4, 60.0, near=0.1, far=3.0)
    assert np.array_equal(rgb, f.rgb)
    np.testing.assert_allclose(depth, 0.5, atol=1e-3)
    rgb, depth = sim.render((0, 0, 8.0), (0, 0, 0), (0, 1, 0), 4, 2, 60.0)  # beyond 6 m
    assert rgb.shape == (2, 4, 3) and depth.shape == (2, 4)
    np.testing.assert_allclose(depth, 6.0, atol=1e-3)


class _FakeClient:
    """Stands in for pybullet's client: records the connection mode and every call."""

    made: list = []

    def __init__(self, connection_mode):
        self.mode = connection_mode
        self.calls = []
        _FakeClient.made.append(self)

    def __getattr__(self, name):
        def call(*args, **kw):
            self.calls.append((name, args, kw))
        return call


def test_the_gui_window_has_its_side_panels_and_shadows_off(monkeypatch):
    _FakeClient.made = []
    monkeypatch.setattr(sim_module, "_BoundClient", _FakeClient)
    s = Sim(gui=True)
    c, = _FakeClient.made
    assert c.mode == pb.GUI and s.client is c
    assert c.calls[:2] == [("configureDebugVisualizer", (pb.COV_ENABLE_GUI, 0), {}),
                           ("configureDebugVisualizer", (pb.COV_ENABLE_SHADOWS, 0), {})]
    assert [n for n, _, _ in c.calls[2:]] == ["setPhysicsEngineParameter", "setGravity"]
    Sim()
    assert _FakeClient.made[1].mode == pb.DIRECT
    assert [n for n, _, _ in _FakeClient.made[1].calls] == ["setPhysicsEngineParameter",
                                                            "setGravity"]
