"""Known answers for the perturbations of ``dftseq evaluate`` that place or move bodies
(``dftseq.bullet.perturb``): where the distractor and its pedestal go, with which size,
colour, mass and friction; where a knocked-down block lands; which observers ``attach``
adds with which delays. Positions are recomputed from the same seeded draws by hand (angle,
then distance), on a stub world that records every call."""

from __future__ import annotations

import numpy as np
import pytest
from test_bullet_reset import nworld

from dftseq.bullet import perturb as pt
from dftseq.bullet.scene import PEDESTAL, RGB


class BoxSim:
    """Records ``create_box`` with every argument."""

    def __init__(self, sim) -> None:
        self.inner, self.made = sim, []

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def create_box(self, name, half, position, colour, mass=0.0, friction=1.0) -> int:
        self.made.append((name, tuple(half), tuple(float(v) for v in position), tuple(colour),
                          mass, friction))
        return 9


def _draw(rng: np.random.Generator, lo: float, hi: float) -> np.ndarray:
    angle = rng.uniform(-np.pi, np.pi)
    return rng.uniform(lo, hi) * np.array([np.cos(angle), np.sin(angle)])


def _world(active: str, robot=(0.0, 0.0)):
    w = nworld(active, robot=robot)
    w.scene.sim = BoxSim(w.scene.sim)
    return w


def test_the_distractor_stands_on_its_own_pedestal_where_the_first_free_draw_falls():
    w = _world("visual_search", robot=(0.5, -0.5))
    log: list[pt.Perturbed] = []
    pt.place_distractor(w, np.random.default_rng(4), log)
    others = np.vstack([pt.obstacles_xy(w), w.scene.layout.blocks[0][None]])
    check = np.random.default_rng(4)
    while True:
        p = np.array([0.5, -0.5]) + _draw(check, *pt.DISTRACTOR_RANGE)
        if np.min(np.linalg.norm(others - p, axis=1)) > 2 * pt.PUSH_CLEARANCE:
            break
    half = w.scene.half
    assert w.scene.sim.made == [
        ("distractor_pedestal", (0.06, 0.06, 0.05), (p[0], p[1], 0.05), PEDESTAL, 0.0, 1.0),
        ("distractor", (half, half, half), (p[0], p[1], 0.10 + half), (*RGB["yellow"], 1.0),
         w.scene.cfg.block_mass, 1.0)]
    (entry,) = log
    assert (entry.kind, entry.tick) == ("distractor", 100)
    assert (entry.dx, entry.dy) == pytest.approx(tuple(p - np.array([0.5, -0.5])))


def test_no_distractor_where_every_place_is_taken():
    w = _world("visual_search")
    ring = [[r * np.cos(a), r * np.sin(a)] for r in np.arange(0.5, 2.4, 0.1)
            for a in np.linspace(-np.pi, np.pi, 90)]
    w.scene.layout.obstacles = np.array(ring)
    log: list[pt.Perturbed] = []
    pt.place_distractor(w, np.random.default_rng(0), log)
    assert w.scene.sim.made == [] and log == []


def test_a_knocked_block_lands_on_the_floor_at_the_first_free_draw():
    w = _world("approach_target")
    log: list[pt.Perturbed] = []
    knock = pt.KnockDown(np.random.default_rng(5), (1, 1), log)
    knock(w)
    check = np.random.default_rng(5)
    check.integers(1, 2)  # the delay's draw (Once)
    others = pt.obstacles_xy(w, 0)
    while True:
        d = _draw(check, *pt.FLOOR_RANGE)
        place = np.array([1.0, 0.0]) + d
        if np.min(np.linalg.norm(others - place, axis=1)) > pt.PUSH_CLEARANCE:
            break
    name, xyz = w.scene.sim.moves[-1]
    assert name == "target"
    assert xyz == pytest.approx((place[0], place[1], w.scene.half + 0.002))
    assert (log[0].dx, log[0].dy) == pytest.approx(tuple(d))


def test_a_block_already_on_the_floor_is_not_knocked_again():
    w = _world("approach_target")
    w.scene.target_support = pt.FLOOR
    log: list[pt.Perturbed] = []
    pt.KnockDown(np.random.default_rng(5), (1, 1), log)(w)
    assert w.scene.sim.moves == [] and log == []


def test_attach_adds_each_kinds_observer_with_its_delay_in_order():
    w = _world("visual_search")
    log: list[pt.Perturbed] = []
    objects = {"reach_x": pt.ActedOn("reach", "target", "pedestal", 0)}
    added = pt.attach(w, ("floor", "container", "push", "slip", "drop", "blackout",
                          "distractor"), np.random.default_rng(0), log, objects)
    assert [type(o) for o in added] == [pt.Push, pt.Drop, pt.MoveContainer, pt.Slip,
                                        pt.Blackout, pt.KnockDown]
    delays = [pt.PUSH_DELAY, pt.DROP_DELAY, pt.CONTAINER_DELAY, pt.SLIP_DELAY,
              pt.BLACKOUT_DELAY, pt.FLOOR_DELAY]
    for o, (lo, hi) in zip(added, delays, strict=True):
        assert lo <= o.delay <= hi and o.objects is objects and o.log is log
    assert w.observers == added
    assert [m[0] for m in w.scene.sim.made] == ["distractor_pedestal", "distractor"]
    assert [e.kind for e in log] == ["distractor"]
    assert pt.attach(_world("reach"), (), np.random.default_rng(0), []) == []
