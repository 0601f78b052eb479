"""``dftseq evaluate``'s episode loop and every perturbation's trigger against a stub world
(issue 21, item 3): restart and failure counting, the transition cap, what each attempt
row holds, and when push, drop and noise act - without physics."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from dftseq.bullet import perturb as pt
from dftseq.bullet import sensors
from dftseq.bullet import world as bw
from dftseq.bullet.evaluate import Greedy, Scripted, run_episode
from dftseq.bullet.world import Attempt
from dftseq.errors import UserError
from dftseq.spec import load_task
from dftseq.worlds.abstract.dynamics import PRECONDITION, SUCCESS, TIMER

ROOT = Path(__file__).resolve().parents[1]
SPEC = load_task(ROOT / "tasks/pick_place_bullet.yaml").spec
N = len(SPEC.behaviours)
SEQ = [SPEC.behaviours.index(b) for b in SPEC.sequence]


# ------------------------------------------------------------------------ episode loop
class StubWorld:
    """Plays a script of attempts; counts resets; 10 ticks per attempt."""

    script: list[Attempt] = []
    made: list[StubWorld] = []

    def __init__(self, spec, ws, ns) -> None:
        self.observers: list = []
        self.ticks = 5
        self.resets = 0
        self.closed = False
        self.tried: list[int] = []
        self.queue = list(StubWorld.script)
        StubWorld.made.append(self)

    def attempt(self, b: int) -> Attempt:
        self.tried.append(b)
        a = self.queue.pop(0)
        self.ticks += 10
        for obs in self.observers:
            obs(self)
        return Attempt(b, a.success, a.precondition, 10, a.deposited, a.cause)

    def reset(self) -> None:
        self.resets += 1

    def close(self) -> None:
        self.closed = True


@pytest.fixture
def stub(monkeypatch):
    StubWorld.made = []
    monkeypatch.setattr(bw, "BulletWorld", StubWorld)
    return StubWorld


def ok(deposited: bool = False) -> Attempt:
    return Attempt(0, True, False, 0, deposited)


def fail(cause: str = "timer", precondition: bool = False) -> Attempt:
    return Attempt(0, False, precondition, 0, cause=cause)


def _run(stub, script, policy=None, **kw):
    stub.script = script
    seeds = np.random.SeedSequence(3)
    return run_episode(SPEC, policy or Scripted(SEQ), 4, seeds, (), **kw), stub.made[-1]


def test_scripted_episode_without_failure_deposits_at_the_last_item(stub):
    ep, w = _run(stub, [ok() for _ in SEQ[:-1]] + [ok(deposited=True)])
    assert ep.deposited and ep.failures == 0 and ep.restarts == 0
    assert ep.transitions == len(SEQ) and w.tried == SEQ
    assert ep.ticks == 10 * len(SEQ) and w.closed and w.resets == 0
    assert ep.causes == [""] * len(SEQ)
    # rows: episode, transition, restart, state, behaviour, next state, outcome, start, end
    assert ep.attempts[0] == (4, 1, 0, N, SEQ[0], SEQ[0], SUCCESS, 5, 15)
    assert ep.attempts[1][3] == SEQ[0] and ep.attempts[-1][1] == len(SEQ)


def test_a_failure_restarts_from_the_failure_state(stub):
    script = [ok(), fail("grip lost"), *[ok() for _ in SEQ[:-1]], ok(deposited=True)]
    ep, w = _run(stub, script)
    assert ep.deposited and ep.failures == 1 and ep.restarts == 1 and w.resets == 1
    assert w.tried[:3] == [SEQ[0], SEQ[1], SEQ[0]]  # progress back to 0 after the failure
    assert ep.attempts[1][5] == N  # the failed attempt leads to the failure state
    assert ep.attempts[2][2] == 1 and ep.attempts[2][3] == N  # restart 1, from F
    assert ep.causes[1] == "grip lost"
    assert ep.transitions == len(script)


def test_the_failure_after_the_last_allowed_restart_ends_the_episode(stub):
    ep, w = _run(stub, [fail()] * 10, max_restarts=2)
    assert not ep.deposited
    assert ep.failures == 3 and ep.restarts == 2 and w.resets == 2
    assert ep.transitions == 3 and len(ep.attempts) == 3
    assert [a[6] for a in ep.attempts] == [TIMER] * 3
    ep, _ = _run(stub, [fail(precondition=True)] * 10, max_restarts=0)
    assert ep.failures == 1 and ep.restarts == 0 and ep.attempts[0][6] == PRECONDITION


def test_the_transition_cap_ends_an_episode_that_never_deposits(stub):
    ep, w = _run(stub, [ok()] * 20, policy=Scripted([SEQ[0]]), max_transitions=7)
    assert ep.transitions == 7 and not ep.deposited and ep.failures == 0
    assert w.tried == [SEQ[0]] * 7 and ep.ticks == 70


def test_the_world_is_closed_when_an_attempt_raises(stub):
    class Boom(Scripted):
        def choose(self, state, progress):
            raise RuntimeError("policy broke")

    stub.script = []
    with pytest.raises(RuntimeError):
        run_episode(SPEC, Boom(SEQ), 0, np.random.SeedSequence(0), ())
    assert stub.made[-1].closed


def test_observers_are_attached_for_the_whole_episode(stub):
    seen = []
    stub.script = [ok(), ok(deposited=True)]
    run_episode(SPEC, Scripted(SEQ), 0, np.random.SeedSequence(0), (),
                observers=[lambda w: seen.append(w.ticks)])
    assert seen == [15, 25]


def test_greedy_policy_takes_the_lowest_maximum_and_ignores_extra_columns():
    v = np.array([[0.0, 2.0, 2.0, 9.0], [1.0, 0.0, 0.0, 0.0]])
    g = Greedy(v, 3)
    assert g.choose(0, 5) == 1 and g.choose(1, 0) == 0


# ------------------------------------------------------------------------ perturbations
@dataclass
class StubSim:
    pos: dict[str, np.ndarray]
    moves: list[tuple[str, tuple]] = field(default_factory=list)

    def base_position(self, name: str) -> np.ndarray:
        return self.pos[name].copy()

    def move_base(self, name: str, xyz) -> None:
        self.moves.append((name, tuple(float(v) for v in xyz)))
        self.pos[name] = np.array(xyz, dtype=float)


def pworld(active: str = "approach_target", robot=(0.0, 0.0), block=(1.0, 0.0, 0.12),
           support=(1.0, 0.0, 0.05), tcp=(0.3, 0.0, 0.3), others=((3.0, 3.0),)):
    sim = StubSim({"target": np.array(block, float), "pedestal": np.array(support, float)})
    layout = SimpleNamespace(blocks=[[1.0, 0.0], *others], obstacles=[], container=[-3.0, 3.0])
    scene = SimpleNamespace(sim=sim, target="target", target_support="pedestal", half=0.02,
                            layout=layout, target_index=0)
    bot = SimpleNamespace(pose=lambda: np.array([*robot, 0.0]),
                          tcp_position=lambda: np.array(tcp, float))
    return SimpleNamespace(active=active, ticks=100, scene=scene, bot=bot, observers=[])


def test_kinds_of_every_choice():
    assert pt.kinds_of("none") == ()
    assert pt.kinds_of("all") == ("push", "drop", "noise", "container", "slip", "blackout",
                                  "distractor", "floor")
    assert pt.kinds_of("drop") == ("drop",)
    with pytest.raises(UserError, match="unknown perturbation"):
        pt.kinds_of("shove")


def test_push_waits_its_delay_of_ticks_of_approach_target_then_acts_once():
    log: list[pt.Perturbed] = []
    push = pt.Push(np.random.default_rng(1), (3, 3), log)
    assert push.delay == 3
    w = pworld(active="reach")
    for _ in range(10):  # another EB: no count
        push(w)
    assert push.ticks == 0 and not log
    w.active = "approach_target"
    push(w)
    push(w)
    assert not log and not w.scene.sim.moves
    push(w)
    assert len(log) == 1 and log[0].kind == "push" and log[0].tick == 100
    for _ in range(5):
        push(w)
    assert len(log) == 1 and len(w.scene.sim.moves) == 2


def test_push_moves_block_and_pedestal_together_away_from_the_robot():
    for seed in range(20):
        log: list[pt.Perturbed] = []
        w = pworld()
        pt.Push(np.random.default_rng(seed), (1, 1), log)(w)
        (kind, tick, dx, dy), = [(p.kind, p.tick, p.dx, p.dy) for p in log]
        d = math.hypot(dx, dy)
        assert pt.PUSH_RANGE[0] <= d <= pt.PUSH_RANGE[1]
        # the robot is at −x of the block: the push is at least 60° away from it
        towards = math.pi
        off = abs((math.atan2(dy, dx) - towards + math.pi) % (2 * math.pi) - math.pi)
        assert off >= math.pi / 3 - 1e-9
        moved = dict(w.scene.sim.moves)
        assert moved["pedestal"] == pytest.approx((1.0 + dx, dy, 0.05))
        assert moved["target"] == pytest.approx((1.0 + dx, dy, 0.12))


def test_push_never_lands_near_another_body_and_gives_up_when_crowded():
    ring = [(1.0 + 0.15 * math.cos(a), 0.15 * math.sin(a))
            for a in np.linspace(0, 2 * math.pi, 24, endpoint=False)]
    log: list[pt.Perturbed] = []
    w = pworld(others=ring)
    push = pt.Push(np.random.default_rng(0), (1, 1), log)
    push(w)
    assert push.done and not log and not w.scene.sim.moves
    near = pworld(others=((1.0, 0.3),))
    for seed in range(10):
        lg: list[pt.Perturbed] = []
        pt.Push(np.random.default_rng(seed), (1, 1), lg)(near)
        if lg:
            assert math.hypot(1.0 + lg[0].dx - 1.0, lg[0].dy - 0.3) > pt.PUSH_CLEARANCE
        near = pworld(others=((1.0, 0.3),))


def test_held_needs_the_block_at_the_tcp_and_off_its_pedestal():
    tcp = (0.5, 0.0, 0.3)
    assert pt.held(pworld(block=(0.5, 0.0, 0.31), support=(1.0, 0.0, 0.05), tcp=tcp))
    # at the TCP but still on its pedestal (neither lifted nor moved)
    assert not pt.held(pworld(block=(1.0, 0.0, 0.1), support=(1.0, 0.0, 0.05),
                              tcp=(1.0, 0.0, 0.1)))
    # lifted straight up off the pedestal
    assert pt.held(pworld(block=(1.0, 0.0, 0.2), support=(1.0, 0.0, 0.05),
                          tcp=(1.0, 0.0, 0.2)))
    # moved away but far from the TCP (lying on the floor)
    assert not pt.held(pworld(block=(0.5, 0.0, 0.02), tcp=(0.5, 0.3, 0.3)))


def test_drop_waits_for_a_carried_block_then_puts_it_beside_the_robot():
    log: list[pt.Perturbed] = []
    drop = pt.Drop(np.random.default_rng(0), (2, 2), log)
    w = pworld(active="approach_deposit", block=(1.0, 0.0, 0.1), support=(1.0, 0.0, 0.05),
               tcp=(0.2, 0.2, 0.3))  # not held
    for _ in range(5):
        drop(w)
    assert not log and not drop.done
    w.scene.sim.pos["target"] = np.array([0.3, 0.4, 0.3])
    w.bot.tcp_position = lambda: np.array([0.3, 0.4, 0.3])
    drop(w)
    assert len(log) == 1 and drop.done
    place = np.array([0.3, 0.4]) / 0.5 * pt.DROP_RADIUS
    assert w.scene.sim.moves == [("target", pytest.approx((*place, 0.022)))]
    assert (log[0].dx, log[0].dy) == pytest.approx(tuple(place - [0.3, 0.4]))


def test_drop_of_a_block_above_the_base_centre_goes_ahead_of_it():
    log: list[pt.Perturbed] = []
    w = pworld(active="approach_deposit", robot=(0.0, 0.0), block=(0.0, 0.0, 0.4),
               tcp=(0.0, 0.0, 0.4))
    pt.Drop(np.random.default_rng(0), (1, 1), log)(w)
    assert w.scene.sim.moves == [("target", pytest.approx((pt.DROP_RADIUS, 0.0, 0.022)))]


def test_obstacles_are_every_body_but_the_target():
    w = pworld(others=((2.0, 1.0),))
    w.scene.layout.obstacles = [[0.5, 0.5]]
    np.testing.assert_array_equal(pt.obstacles_xy(w), [[2.0, 1.0], [0.5, 0.5], [-3.0, 3.0]])


def test_attach_switches_noise_on_and_adds_the_observers():
    w = pworld()
    w.sensor_noise = sensors.SensorNoise()
    log: list[pt.Perturbed] = []
    added = pt.attach(w, ("push", "drop", "noise"), np.random.default_rng(0), log)
    assert [type(o) for o in added] == [pt.Push, pt.Drop] and w.observers == added
    assert w.sensor_noise == sensors.SensorNoise(**pt.NOISE)
    assert log == [pt.Perturbed("noise", 100, 0.0, 0.0)]
    assert pt.PUSH_DELAY[0] <= added[0].delay <= pt.PUSH_DELAY[1]
    assert pt.DROP_DELAY[0] <= added[1].delay <= pt.DROP_DELAY[1]
    pt.detach(w, added)
    assert w.observers == []
    quiet = pworld()
    quiet.sensor_noise = sensors.SensorNoise()
    assert pt.attach(quiet, ("drop",), np.random.default_rng(0), []) != []
    assert quiet.sensor_noise == sensors.SensorNoise()
    pt.set_noise(w, False)
    assert w.sensor_noise == sensors.SensorNoise()


def test_failure_cause_of_an_attempt():
    assert bw.failure_cause(True, False, "collision") == ""
    assert bw.failure_cause(False, True, "collision") == "precondition"
    assert bw.failure_cause(False, False, "grip lost") == "grip lost"
    assert bw.failure_cause(False, False, "") == "timer"


def test_noise_without_sensor_noise_is_one_clear_error(monkeypatch):
    monkeypatch.setattr(pt, "noise_available", lambda: False)
    with pytest.raises(UserError) as err:
        pt.attach(pworld(), ("noise",), np.random.default_rng(0), [])
    assert err.value.message == "this youBot world has no sensor noise (sensors.SensorNoise)"
    assert err.value.hint == "perturb with push or drop"
    with pytest.raises(UserError) as err:
        pt.kinds_of("wind")
    assert err.value.hint == ("choose one of: none, push, drop, noise, container, slip, "
                              "blackout, distractor, floor, all")


def test_observers_log_into_the_episode_log():
    log: list[pt.Perturbed] = []
    push, drop = pt.attach(pworld(), ("push", "drop"), np.random.default_rng(0), log)
    assert push.log is log and drop.log is log and not push.done and push.ticks == 0


def test_delays_cover_their_whole_range():
    delays = {pt.Once(np.random.default_rng(s), pt.PUSH_DELAY, []).delay for s in range(300)}
    assert delays == set(range(pt.PUSH_DELAY[0], pt.PUSH_DELAY[1] + 1))


def test_push_goes_to_both_sides_and_never_within_60_degrees_of_the_robot():
    sides = set()
    for seed in range(200):
        log: list[pt.Perturbed] = []
        pt.Push(np.random.default_rng(seed), (1, 1), log)(pworld())
        (p,) = log
        rel = (math.atan2(p.dy, p.dx) - math.pi + math.pi) % (2 * math.pi) - math.pi
        assert abs(rel) >= math.pi / 3 - 1e-9
        sides.add(rel > 0)
    assert sides == {True, False}


def test_held_by_a_block_slid_off_its_pedestal_and_the_lift_threshold():
    # at the TCP, at pedestal height, but 5 cm beside the pedestal: moved, so held
    assert pt.held(pworld(block=(1.05, 0.0, 0.1), support=(1.0, 0.0, 0.05),
                          tcp=(1.05, 0.0, 0.1)))
    # lifted means above 2·support_z + half + 5 mm = 0.125 here
    assert not pt.held(pworld(block=(1.0, 0.0, 0.12), support=(1.0, 0.0, 0.05),
                              tcp=(1.0, 0.0, 0.12)))
    assert pt.held(pworld(block=(1.0, 0.0, 0.15), support=(1.0, 0.0, 0.05),
                          tcp=(1.0, 0.0, 0.15)))


def test_drop_direction_is_from_the_base_to_the_block():
    log: list[pt.Perturbed] = []
    w = pworld(active="approach_deposit", robot=(1.0, 1.0), block=(1.3, 1.4, 0.4),
               tcp=(1.3, 1.4, 0.4))
    pt.Drop(np.random.default_rng(0), (1, 1), log)(w)
    place = np.array([1.0, 1.0]) + pt.DROP_RADIUS * np.array([0.6, 0.8])
    assert w.scene.sim.moves == [("target", pytest.approx((*place, 0.022)))]


def test_run_episode_hands_its_streams_spec_and_states_on(stub, monkeypatch):
    """The world gets the spec and the first two of the episode's three streams, the
    perturbations the third (as a generator) with the episode's log and the spec's bound
    objects; the policy sees the stable state; the task is asked what to put back with the
    attempt's terminal flag."""
    got = {}
    inits = []

    class Recording(StubWorld):
        def __init__(self, spec, ws, ns) -> None:
            inits.append((spec, ws, ns))
            super().__init__(spec, ws, ns)

    monkeypatch.setattr(bw, "BulletWorld", Recording)

    def attach(world, kinds, rng, log, objects):
        got.update(kinds=kinds, draw=rng.random(), log=log, objects=objects)

    monkeypatch.setattr(pt, "attach", attach)
    states = []

    class Watching(Scripted):
        def choose(self, state, progress):
            states.append(state)
            return super().choose(state, progress)

    from dftseq.bullet.task import Task

    terminals = []
    real = Task.reset_after
    monkeypatch.setattr(Task, "reset_after",
                        lambda self, a, terminal: terminals.append(terminal) or real(
                            self, a, terminal))
    StubWorld.script = [ok(), fail(), ok(), ok(deposited=True)]
    seeds = np.random.SeedSequence(9)
    ws, ns, ps = np.random.SeedSequence(9).spawn(3)
    ep = run_episode(SPEC, Watching(SEQ), 2, seeds, ("push",))
    spec, w_s, n_s = inits[0]
    assert spec is SPEC
    assert w_s.generate_state(2).tolist() == ws.generate_state(2).tolist()
    assert n_s.generate_state(2).tolist() == ns.generate_state(2).tolist()
    assert got["kinds"] == ("push",) and got["log"] is ep.perturbed
    assert got["draw"] == np.random.default_rng(ps).random()
    assert got["objects"] == pt.acted_on(SPEC)
    assert states == [N, SEQ[0], N, SEQ[0]]  # start, after step 1, after the failure, ...
    assert terminals == [False, False, False]  # the deposit ends the loop before asking
    assert 0.0 <= ep.wall_s < 5.0
