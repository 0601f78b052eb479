"""Pure parts of the bullet world: the bullet: section, dynamics, colour perception,
calibration output, and the rule that pybullet is imported only in dftseq/bullet."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError

from dftseq.bullet import dynamics as dyn
from dftseq.bullet import perception as pc
from dftseq.spec.bullet_section import BulletSection

ROOT = Path(__file__).resolve().parent.parent


def test_pybullet_is_imported_only_in_the_bullet_world():
    pattern = re.compile(r"^\s*(import pybullet|from pybullet)", re.MULTILINE)
    offenders = [p for p in (ROOT / "dftseq").rglob("*.py")
                 if pattern.search(p.read_text(encoding="utf-8"))
                 and "dftseq/bullet/" not in p.as_posix()]
    assert offenders == []
    assert pattern.search((ROOT / "dftseq/bullet/sim.py").read_text())


def test_bullet_section_defaults_and_validation():
    cfg = BulletSection()
    assert cfg.target_colour == "yellow" and cfg.physics_hz == 240
    assert cfg.solver_iterations >= 50
    assert all(b.pedestal_height <= 0.12 for b in cfg.blocks)
    with pytest.raises(ValidationError):
        BulletSection(unknown_key=1)
    with pytest.raises(ValidationError, match="target_colour"):
        BulletSection(target_colour="green")
    with pytest.raises(ValidationError):
        BulletSection(blocks=[{"colour": "yellow", "position": (1, 0), "pedestal_height": 0.3}])


def test_planar_jacobian_matches_finite_differences():
    q = np.array([-0.4, -0.9, -1.1])
    J = dyn.planar_jacobian(q)
    eps = 1e-6
    for j in range(3):
        dq = np.zeros(3)
        dq[j] = eps
        num = (np.array(dyn.planar_fk(q + dq)) - np.array(dyn.planar_fk(q - dq))) / (2 * eps)
        assert np.allclose(J[:, j], num, atol=1e-6)


def test_dls_rates_reduce_the_reach_error():
    q = np.array([0.0, -0.77, -1.21])
    goal = np.array([0.23, -0.12, np.pi])
    err0 = np.linalg.norm(goal[:2] - dyn.planar_fk(q)[:2])
    for _ in range(200):
        r, z, p = dyn.planar_fk(q)
        q = q + 0.02 * dyn.dls_rates(q, goal - np.array([r, z, p]), 2.0, 0.05)
    assert np.linalg.norm(goal[:2] - dyn.planar_fk(q)[:2]) < 0.05 * err0


def test_heading_attractor_and_forcelets_have_the_right_sign():
    assert dyn.heading_attractor(0.3, 2.0) > 0 > dyn.heading_attractor(-0.3, 2.0)
    # an obstacle ahead-left (positive angle) turns the robot right (negative rate)
    turn = dyn.ir_forcelets(np.array([0.2, 0.5]), np.array([0.4, -1.0]), 0.5, 2.0, 0.2, 0.6)
    assert turn < 0
    assert dyn.ir_forcelets(np.full(3, 0.5), np.zeros(3), 0.5, 2.0, 0.2, 0.6) == 0.0


def test_approach_command_drives_towards_the_goal():
    pose = np.array([0.0, 0.0, 0.0])
    vx, vy, om = dyn.approach_command(pose, np.array([0.4, 0.0]), np.array([2.0, 0.0]),
                                      0.5, 3.0, 0.15)
    assert vx > 0.4 and abs(vy) < 1e-9 and abs(om) < 1e-9
    vx, _, om = dyn.approach_command(pose, np.array([0.4, 0.0]), np.array([0.0, 2.0]),
                                     0.5, 3.0, 0.15)
    assert om > 0 and vx < 0.05  # turn left first, barely move while misaligned


def test_hue_histogram_counts_coloured_columns_only():
    img = np.full((6, 10, 3), 128, dtype=np.uint8)  # grey: no saturation
    img[2:4, 7] = (240, 220, 10)  # yellow pixels in column 7
    counts = pc.hue_histogram(img, 24, 0.4, 0.3)
    assert counts.sum() == 2 and counts[:, 7].sum() == 2
    assert int(np.argmax(counts[:, 7])) == 4  # hue 1/6 -> bin 4 of 24
    ridge = pc.hue_ridge(1 / 6, 24, 10, 3.0, 1.5)
    assert ridge.shape == (24, 10) and np.argmax(ridge[:, 0]) == 4
    assert np.allclose(ridge[:, 0], ridge[:, 9])


def test_column_bearing_is_zero_at_the_centre_and_positive_left():
    hfov = pc.horizontal_fov(60.0, 80, 60)
    assert abs(pc.column_bearing(39.5, 80, hfov)) < 1e-12
    assert pc.column_bearing(0, 80, hfov) == pytest.approx(hfov / 2, rel=0.02)


def test_calibrated_task_is_a_valid_abstract_task(tmp_path):
    from dftseq.bullet.calibration import Tally, abstract_task_yaml
    from dftseq.bullet.world import KNOWN
    from dftseq.spec import load_task
    from dftseq.spec.model import TaskSpec

    seq = list(KNOWN)
    spec = TaskSpec(name="pp", world="bullet", behaviours=seq, sequence=seq)
    tallies = {(s, b): Tally(4, 0, 4 if (s == "failure" and b == "approach_target") else 0)
               for s in spec.states for b in seq}
    tallies[("failure", "visual_search")] = Tally(4, 3, 0, [50, 60, 70])
    tallies[("visual_search", "approach_target")] = Tally(4, 4, 0, [80, 90, 70, 75])
    path = tmp_path / "cal.yaml"
    path.write_text(abstract_task_yaml(spec, tallies, 4, seed=3, schema="../s.json"))
    assert path.read_text().splitlines()[0] == "# yaml-language-server: $schema=../s.json"
    got = load_task(path).spec
    assert got.world == "abstract"
    assert got.failure.from_["failure"]["visual_search"] == pytest.approx(0.25)
    assert got.failure.from_["visual_search"]["approach_target"] == 0.0
    assert "failure" not in got.preconditions["approach_target"]
    assert tuple(got.durations["approach_target"]) == (70, 90)


def test_calibrated_task_points_to_the_shipped_schema_from_where_it_is_written(tmp_path):
    from dftseq import data
    from dftseq.bullet.calibration import schema_reference

    assert schema_reference(data.tasks_dir() / "x.yaml") == "./dftseq-task.schema.json"
    ref = schema_reference(tmp_path / "deep" / "x.yaml")
    assert (tmp_path / "deep" / ref).resolve() == (data.tasks_dir() /
                                                   "dftseq-task.schema.json").resolve()


def test_demo_gif_path_accepts_a_directory_or_a_gif_file(tmp_path):
    from dftseq.bullet.replay import gif_path
    from dftseq.errors import UserError

    run = tmp_path / "run"
    assert gif_path(run, None) == run / "demo.gif"
    assert gif_path(run, tmp_path / "out") == tmp_path / "out" / "demo.gif"  # created
    assert (tmp_path / "out").is_dir()
    assert gif_path(run, tmp_path / "out") == tmp_path / "out" / "demo.gif"  # existing dir
    assert gif_path(run, tmp_path / "new" / "ep.gif") == tmp_path / "new" / "ep.gif"
    with pytest.raises(UserError, match="GIF"):
        gif_path(run, tmp_path / "ep.mp4")


def test_sim_client_binds_each_function_once_and_to_its_own_client():
    """Sim's client caches the pybullet functions it binds (BulletClient rebinds at every
    call); two clients must still act on their own worlds, and disconnect must still end
    the connection."""
    import pybullet as pb

    from dftseq.bullet.sim import Sim

    a, b = Sim(), Sim()
    ids = a.client._client, b.client._client
    clients = a.client, b.client
    try:
        a.create_box("box", (0.1, 0.1, 0.1), (0.0, 0.0, 1.0), (1, 0, 0, 1), mass=1.0)
        assert "stepSimulation" not in vars(a.client)
        a.step(10)
        bound = vars(a.client)["stepSimulation"]
        a.step(10)
        assert vars(a.client)["stepSimulation"] is bound  # bound once
        assert bound.keywords["physicsClientId"] == a.client._client
        assert a.client.getNumBodies() == 1 and b.client.getNumBodies() == 0
        assert a.base_position("box")[2] < 1.0  # a's box fell; b has no bodies
        b.step(5)
        assert vars(b.client)["stepSimulation"].keywords["physicsClientId"] == b.client._client
    finally:
        a.close()
        b.close()
    assert all("disconnect" not in vars(c) for c in clients)  # not cached: it ends a client
    assert not any(pb.isConnected(physicsClientId=i) for i in ids)
