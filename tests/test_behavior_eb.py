"""Elementary behaviours: activation -> CoS -> self-termination, CoD timer, preconditions."""

import numpy as np
import pytest

from dftseq.behavior.eb import BehaviourSystem, EBParams, FieldSpec, add_precondition, build_eb
from dftseq.dft import Gauss, Kernel, Simulator, gauss_pattern


def _run(system: BehaviourSystem, n: int, watch=None) -> int | None:
    """Step until ``watch()`` is true (return the step count) or n steps (return None)."""
    for k in range(n):
        system.step()
        if watch is not None and watch():
            return k + 1
    return None


def test_eb_activates_reaches_cos_and_switches_itself_off():
    system = BehaviourSystem.build(["a", "b"])
    sim, a = system.sim, system.eb("a")
    system.select(0)
    _run(system, 60)
    assert a.active(sim) and not a.satisfied(sim)
    assert not system.eb("b").active(sim)  # only the selected EB is intended
    a.set_cos_signal(sim, 1.0)
    t = _run(system, 60, lambda: a.satisfied(sim))
    assert t is not None and t < 15
    _run(system, 20)
    assert not a.active(sim)  # the CoS inhibited the intention
    assert a.timer == 0.0
    a.set_cos_signal(sim, 0.0)
    _run(system, 100)
    assert a.satisfied(sim)  # the CoS is a memory while the go signal lasts
    assert system.stable_state(0) == "cos"
    system.select(None)
    t_off = _run(system, 100, lambda: system.settled(0))
    assert t_off is not None and t_off < 40


def test_cos_needs_the_intention():
    system = BehaviourSystem.build(["a"])
    sim, a = system.sim, system.ebs[0]
    a.set_cos_signal(sim, 1.0)  # the sensory condition holds, but nothing is intended
    _run(system, 300)
    assert not a.satisfied(sim) and not a.active(sim)


@pytest.mark.parametrize("timeout", [200, 60])
def test_cod_fires_at_the_timeout(timeout):
    system = BehaviourSystem.build(["a"], EBParams(timeout=timeout))
    sim, a = system.sim, system.ebs[0]
    system.select(0)
    t_on = _run(system, 100, lambda: a.active(sim))
    assert t_on is not None
    t_cod = _run(system, timeout + 100, lambda: a.dissatisfied(sim))
    assert t_cod is not None
    assert timeout - 5 <= t_cod <= timeout + 15  # timer counts intention-on steps
    _run(system, 20)
    assert not a.active(sim) and not a.satisfied(sim)
    _run(system, 20)
    assert sim.activation(system.failure) > 0  # the failure state
    assert system.stable_state(0) == "cod"


def test_unmet_precondition_signal_blocks_and_fails_at_once():
    system = BehaviourSystem.build(["a"])
    sim, a = system.sim, system.ebs[0]
    a.set_precondition_unmet(sim, True)
    system.select(0)
    t = _run(system, 100, lambda: a.dissatisfied(sim))
    assert t is not None and t < 30
    assert sim.activation(a.intention) < -3  # never intended


def test_precondition_blocks_behaviour_until_prerequisite_cos():
    system = BehaviourSystem.build(["search", "approach"])
    sim = system.sim
    search, approach = system.ebs
    add_precondition(sim, approach, search, failure=system.failure)
    _run(system, 50)  # the precondition node settles on
    # approach before search: blocked, then the CoD -> failure
    system.select(1)
    assert _run(system, 100, lambda: approach.active(sim)) is None
    assert approach.dissatisfied(sim)
    system.select(None)
    _run(system, 100)
    # search first, reaching its CoS ...
    system.select(0)
    _run(system, 40)
    search.set_cos_signal(sim, 1.0)
    assert _run(system, 40, lambda: search.satisfied(sim)) is not None
    _run(system, 5)  # the organiser's hold after the event
    search.set_cos_signal(sim, 0.0)
    system.select(None)
    _run(system, 60)
    assert sim.activation(search.memory) > 0 and not search.satisfied(sim)
    # ... then approach is free to run and succeeds
    system.select(1)
    assert _run(system, 60, lambda: approach.active(sim)) is not None
    assert not approach.dissatisfied(sim)
    approach.set_cos_signal(sim, 1.0)
    assert _run(system, 40, lambda: approach.satisfied(sim)) is not None


def test_failure_resets_the_prerequisite_memory():
    system = BehaviourSystem.build(["search", "approach", "other"], EBParams(timeout=40))
    sim = system.sim
    search, approach, other = system.ebs
    add_precondition(sim, approach, search, failure=system.failure)
    system.select(0)
    _run(system, 40)
    search.set_cos_signal(sim, 1.0)
    _run(system, 30)
    search.set_cos_signal(sim, 0.0)
    system.select(None)
    _run(system, 60)
    assert sim.activation(search.memory) > 0
    system.select(2)  # 'other' times out -> failure node -> memory reset
    assert _run(system, 150, lambda: other.dissatisfied(sim)) is not None
    system.select(None)
    _run(system, 80)
    assert sim.activation(search.memory) < 0


def test_cos_field_preshaped_over_central_columns():
    cols = 40
    pre = gauss_pattern((cols,), (cols / 2,), 3.0)
    spec = FieldSpec((cols,), kernel=Kernel((Gauss(6.0, 2.0),), -0.2), boost=3.0, preshape=pre)

    def cos_reached(target_col: int) -> bool:
        sim = Simulator(dt=1.0, seed=0)
        eb = build_eb(sim, "search", cos_field=spec)
        eb.set_go(sim, True)
        eb.set_cos_signal(sim, gauss_pattern((cols,), (target_col,), 2.0, 3.0))
        for _ in range(200):
            eb.update_timer(sim)
            sim.step()
        return eb.satisfied(sim)

    assert cos_reached(cols // 2)  # target centred in the image
    assert not cos_reached(4)  # seen, but not centred


def test_intention_field_peak_only_when_intended():
    spec = FieldSpec((30,), kernel=Kernel((Gauss(8.0, 2.0),), -0.3), boost=3.0)
    sim = Simulator(dt=1.0, seed=0)
    eb = build_eb(sim, "reach", intention_field=spec)
    sim.set_input(eb.intention_field, gauss_pattern((30,), (10,), 2.0, 3.0))
    sim.run(200)
    assert np.max(sim.activation(eb.intention_field)) < 0
    eb.set_go(sim, True)
    sim.run(200)
    u = sim.activation(eb.intention_field)
    assert u.max() > 0 and int(np.argmax(u)) == 10


def test_world_callbacks_close_the_sensorimotor_loop():
    # a 1D "heading" world: the motor turns while the EB is active; the CoS holds when aligned
    system = BehaviourSystem.build(["turn"])
    eb, sim = system.ebs[0], system.sim
    world = {"heading": 0.0}

    def motor(e, s):
        if e.active(s):
            world["heading"] += 0.5

    eb.motor = motor
    eb.cos_source = lambda s: float(world["heading"] >= 30.0)
    system.select(0)
    t = _run(system, 300, lambda: eb.satisfied(sim))
    assert t is not None and 30.0 <= world["heading"] < 40.0
    _run(system, 50)
    h = world["heading"]
    _run(system, 50)
    assert world["heading"] == h  # switched itself off: the motor stopped
