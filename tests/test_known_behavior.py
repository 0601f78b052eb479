"""Known answers for ``dftseq.behavior``'s Python layer: the EB wiring read back from the
simulator against the docstring of ``behavior/eb.py``, the signals and the CoD timer, the
field log, and the neural runner's bookkeeping.

Every EB constant below is distinct, so a weight wired to the wrong pair of nodes, or a
parameter passed in the wrong place, shows as a wrong entry.
"""

from __future__ import annotations

import numpy as np
import pytest

from dftseq.behavior.eb import (
    BehaviourSystem,
    EBParams,
    FieldSpec,
    add_precondition,
    build_eb,
)
from dftseq.behavior.fieldlog import OUTCOMES, TIMELINE_COLUMNS, FieldLog, empty_timeline
from dftseq.dft import Simulator
from dftseq.dft.projection import Boost, Contract, Pattern, Smooth

P = EBParams(
    tau=7.0,
    h=-3.0,
    beta=2.0,
    noise=0.125,
    go=9.0,
    task_to_intention=6.1,
    intention_self=2.1,
    cos_to_intention=-6.2,
    cod_to_intention=-6.3,
    precondition_to_intention=-6.4,
    task_to_cos=1.1,
    intention_to_cos=2.6,
    cos_self=5.1,
    cos_signal=2.7,
    task_to_cod=2.2,
    cod_self=5.2,
    timer_to_cod=4.1,
    precondition_to_cod=4.2,
    timeout=3,
    precondition_tau=4.5,
    precondition_self=2.4,
    precondition_signal=6.5,
    task_to_precondition=6.6,
    memory_to_precondition=-6.7,
    memory_tau=1.5,
    memory_bias=2.3,
    memory_self=4.4,
    cos_to_memory=6.8,
    failure_to_memory=-6.9,
    cod_to_failure=6.05,
    failure_self=3.9,
)
PARTS = ("task", "intention", "cos", "cod", "precondition")


def _index(sim: Simulator) -> dict[str, int]:
    return {n: i for i, n in enumerate(sim.node_names)}


def _expected_eb(W, ix, name, failure="failure"):
    """The couplings of one EB (W[target, source]) as the module docstring lists them."""
    e = {k: ix[f"{name}.{k}"] for k in PARTS}
    W[e["intention"], e["intention"]] = P.intention_self
    W[e["cos"], e["cos"]] = P.cos_self
    W[e["cod"], e["cod"]] = P.cod_self
    W[e["precondition"], e["precondition"]] = P.precondition_self
    W[e["intention"], e["task"]] = P.task_to_intention
    W[e["intention"], e["cos"]] = P.cos_to_intention
    W[e["intention"], e["cod"]] = P.cod_to_intention
    W[e["intention"], e["precondition"]] = P.precondition_to_intention
    W[e["cos"], e["task"]] = P.task_to_cos
    W[e["cos"], e["intention"]] = P.intention_to_cos
    W[e["cod"], e["task"]] = P.task_to_cod
    W[e["cod"], e["precondition"]] = P.precondition_to_cod
    W[ix[failure], e["cod"]] = P.cod_to_failure


def test_system_wiring_and_node_constants_by_hand():
    system = BehaviourSystem.build(["a", "b"], P, dt=0.5, seed=3)
    sim = system.sim
    assert sim.dt == 0.5 and system.failure == "failure"
    assert [e.name for e in system.ebs] == ["a", "b"]
    assert sim.node_names == ["failure", *(f"{n}.{k}" for n in "ab" for k in PARTS)]
    ix = _index(sim)
    W = np.zeros((11, 11))
    W[0, 0] = P.failure_self
    for n in "ab":
        _expected_eb(W, ix, n)
    np.testing.assert_array_equal(sim.nodes.W, W)
    tau = {
        "failure": 7.0,
        "task": 0.5,
        "intention": 7.0,
        "cos": 7.0,
        "cod": 7.0,
        "precondition": 4.5,
    }
    noise = {"task": 0.0}
    for name in sim.node_names:
        part = name.split(".")[-1]
        i = ix[name]
        assert sim.nodes.tau[i] == tau[part], name
        assert sim.nodes.h[i] == -3.0 and sim.nodes.u[i] == -3.0, name
        assert sim.nodes.beta[i] == 2.0, name
        assert sim.nodes.noise[i] == noise.get(part, 0.125), name
    a = system.eb("a")
    assert (a.task, a.intention, a.cos, a.cod, a.precondition) == tuple(f"a.{k}" for k in PARTS)
    assert a.params == P and a.memory is None and a.prerequisites == []
    assert a.intention_field is None and a.cos_field is None and a.timer == 0.0
    with pytest.raises(KeyError, match="no behaviour named 'z'"):
        system.eb("z")


def test_build_eb_without_failure_node_couples_nothing_outward():
    sim = Simulator()
    eb = build_eb(sim, "x", P)
    ix = _index(sim)
    W = np.zeros((5, 5))
    W_full = np.zeros((6, 6))
    ix_full = {**ix, "failure": 5}
    _expected_eb(W_full, ix_full, "x")
    W[:, :] = W_full[:5, :5]
    np.testing.assert_array_equal(sim.nodes.W, W)
    assert eb.name == "x" and eb.params is P


def test_precondition_nodes_and_the_shared_memory():
    system = BehaviourSystem.build(["a", "b", "c"], P)
    sim = system.sim
    a, b, c = system.ebs
    node = add_precondition(sim, b, a, system.failure)
    assert node == "b.needs.a" and a.memory == "a.memory" and b.prerequisites == ["a"]
    assert add_precondition(sim, c, a) == "c.needs.a"  # a's memory is made once
    assert sim.node_names[-3:] == ["a.memory", "b.needs.a", "c.needs.a"]
    ix = _index(sim)
    m, nb, nc = ix["a.memory"], ix["b.needs.a"], ix["c.needs.a"]
    W = sim.nodes.W
    assert W[m, m] == P.memory_self and W[m, ix["a.cos"]] == P.cos_to_memory
    assert W[m, ix["failure"]] == P.failure_to_memory
    assert sim.nodes.tau[m] == P.memory_tau and sim.nodes.noise[m] == P.noise
    assert sim.nodes.stimulus[m] == P.memory_bias
    for n, e in ((nb, b), (nc, c)):
        assert W[n, n] == P.precondition_self
        assert W[n, ix[e.task]] == P.task_to_precondition
        assert W[n, m] == P.memory_to_precondition
        assert W[ix[e.intention], n] == P.precondition_to_intention
        assert W[ix[e.cod], n] == P.precondition_to_cod
        assert sim.nodes.tau[n] == P.precondition_tau and sim.nodes.noise[n] == P.noise
        assert np.count_nonzero(W[n]) == 3 and np.count_nonzero(W[:, n]) == 3
    assert np.count_nonzero(W[m]) == 3  # self, CoS, failure
    assert np.count_nonzero(W[:, m]) == 3  # self and the two precondition nodes


def test_memory_without_a_failure_node_is_not_reset_by_it():
    system = BehaviourSystem.build(["a", "b"], P)
    add_precondition(system.sim, system.ebs[1], system.ebs[0])
    m = _index(system.sim)["a.memory"]
    assert np.count_nonzero(system.sim.nodes.W[m]) == 2  # self and CoS only


def _stimulus(sim, name):
    return sim.nodes.stimulus[_index(sim)[name]]


def test_signals_set_the_stimuli():
    system = BehaviourSystem.build(["a", "b"], P)
    sim, a = system.sim, system.ebs[0]
    system.select(1)
    assert (_stimulus(sim, "a.task"), _stimulus(sim, "b.task")) == (0.0, 9.0)
    system.select(0)
    assert (_stimulus(sim, "a.task"), _stimulus(sim, "b.task")) == (9.0, 0.0)
    system.select(None)
    assert (_stimulus(sim, "a.task"), _stimulus(sim, "b.task")) == (0.0, 0.0)
    a.set_cos_signal(sim, 0.5)
    assert _stimulus(sim, "a.cos") == 2.7 * 0.5
    a.set_precondition_unmet(sim, True)
    assert _stimulus(sim, "a.precondition") == 6.5
    a.set_precondition_unmet(sim, False)
    assert _stimulus(sim, "a.precondition") == 0.0


def test_the_cod_timer_counts_time_while_the_intention_output_is_half_or_more():
    """dt = 0.5, timeout 3: the timer adds 0.5 per step at output >= 0.5, resets below;
    the CoD gets timer_to_cod once the timer reaches 3 (the 6th step on)."""
    system = BehaviourSystem.build(["a"], P, dt=0.5)
    sim, a = system.sim, system.ebs[0]
    i = _index(sim)["a.intention"]
    seen = []
    for out in (0.5, 0.7, 0.49, 0.5, 0.5, 0.5, 0.5, 0.5, 0.9):
        sim.nodes.output[i] = out
        a.update_timer(sim)
        seen.append((a.timer, _stimulus(sim, "a.cod")))
    assert seen == [
        (0.5, 0.0),
        (1.0, 0.0),
        (0.0, 0.0),
        (0.5, 0.0),
        (1.0, 0.0),
        (1.5, 0.0),
        (2.0, 0.0),
        (2.5, 0.0),
        (3.0, 4.1),
    ]


def test_readings_are_strictly_above_threshold_and_cos_comes_first():
    system = BehaviourSystem.build(["a"], P)
    sim, a = system.sim, system.ebs[0]
    ix = _index(sim)
    for name, read in (
        ("a.intention", a.active),
        ("a.cos", a.satisfied),
        ("a.cod", a.dissatisfied),
    ):
        sim.nodes.u[ix[name]] = 0.0
        assert read(sim) is False
        sim.nodes.u[ix[name]] = 1e-9
        assert read(sim) is True
        sim.nodes.u[ix[name]] = -3.0
    assert system.stable_state(0) is None and system.settled(0)
    sim.nodes.u[ix["a.cod"]] = 1.0
    assert system.stable_state(0) == "cod" and not system.settled(0)
    sim.nodes.u[ix["a.cos"]] = 1.0
    assert system.stable_state(0) == "cos"


def test_step_calls_the_world_before_and_the_motor_after_the_euler_step():
    system = BehaviourSystem.build(["a", "b"], P)
    sim, a, b = system.sim, system.ebs[0], system.ebs[1]
    calls = []
    a.cos_source = lambda s: calls.append(("cos", s.steps)) or 0.25
    b.motor = lambda eb, s: calls.append(("motor", eb.name, s.steps))
    system.step()
    system.step()
    assert calls == [("cos", 0), ("motor", "b", 1), ("cos", 1), ("motor", "b", 2)]
    assert _stimulus(sim, "a.cos") == 2.7 * 0.25
    assert sim.steps == 2


def test_build_uses_the_simulator_it_is_given():
    sim = Simulator(dt=0.25)
    system = BehaviourSystem.build(["a"], P, dt=1.0, sim=sim)
    assert system.sim is sim and sim.dt == 0.25


def test_fields_of_an_eb_and_their_couplings():
    sim = Simulator()
    intention = FieldSpec(shape=(12,), tau=3.0, h=-2.0, noise=0.0, boost=3.3)
    cos = FieldSpec(shape=(12,), tau=4.0, h=-1.5, boost=1.7, preshape_sigma=1.25, to_node=2.2)
    eb = build_eb(sim, "a", P, intention_field=intention, cos_field=cos)
    assert eb.intention_field == "a.intention_field" and eb.cos_field == "a.cos_field"
    f = sim.fields["a.intention_field"]
    assert (f.shape, f.tau, f.h) == ((12,), 3.0, -2.0)
    g = sim.fields["a.cos_field"]
    assert (g.shape, g.tau, g.h) == ((12,), 4.0, -1.5)
    got = [(c.source, c.target, c.weight, type(c.op)) for c in sim._couplings]
    assert got == [
        ("a.intention", "a.intention_field", 3.3, Boost),
        ("a.intention_field", "a.cos_field", 1.7, Smooth),
        ("a.cos_field", "a.cos", 2.2, Contract),
    ]
    assert sim._couplings[2].op.mode == "max"
    assert sim._couplings[1].op.shape == (12,)
    signal = np.linspace(0.0, 1.0, 12)
    eb.set_cos_signal(sim, signal)
    np.testing.assert_array_equal(g.stimulus, signal)
    assert _stimulus(sim, "a.cos") == 0.0


def test_a_preshaped_cos_field_takes_the_pattern_from_the_intention_node():
    sim = Simulator()
    shape = np.zeros(8)
    shape[2:5] = 1.0
    build_eb(sim, "a", P, cos_field=FieldSpec(shape=(8,), boost=1.7, preshape=shape, to_node=2.2))
    got = [(c.source, c.target, c.weight, type(c.op)) for c in sim._couplings]
    assert got == [
        ("a.intention", "a.cos_field", 1.7, Pattern),
        ("a.cos_field", "a.cos", 2.2, Contract),
    ]
    np.testing.assert_array_equal(sim._couplings[0].op.pattern, shape)


def test_a_cos_field_alone_has_no_preshape():
    sim = Simulator()
    build_eb(sim, "a", P, cos_field=FieldSpec(shape=(8,), to_node=2.2))
    assert [(c.source, c.target) for c in sim._couplings] == [("a.cos_field", "a.cos")]


# ---- the field log ---------------------------------------------------------------------
def _log(t0, n=2, fields=True, timeline=True):
    return FieldLog(
        time=np.arange(t0, t0 + n),
        trial=np.full(n, 4),
        nodes={"x": np.arange(n) + 0.5},
        fields={"f": np.ones((n, 3)) * t0} if fields else {},
        timeline={k: np.array([t0]) for k in TIMELINE_COLUMNS} if timeline else {},
        behaviours=("a", "b"),
        states=("a", "b", "failure"),
        decimation=3,
    )


def test_field_log_as_a_mapping():
    d = _log(10).to_dict()
    assert list(d) == [
        "time",
        "trial",
        "nodes",
        "fields",
        "timeline",
        "behaviours",
        "states",
        "outcomes",
        "decimation",
    ]
    assert d["behaviours"] == ["a", "b"] and d["states"] == ["a", "b", "failure"]
    assert d["outcomes"] == ["success", "timer", "precondition"] == list(OUTCOMES)
    assert d["decimation"] == 3 and type(d["decimation"]) is int
    np.testing.assert_array_equal(d["nodes"]["x"], [0.5, 1.5])
    bare = _log(10, fields=False, timeline=False).to_dict()
    assert "fields" not in bare and "timeline" not in bare
    assert FieldLog(np.zeros(0), np.zeros(0), {}).to_dict()["decimation"] == 1


def test_field_logs_concatenate_in_order():
    assert FieldLog.concat([]) is None
    log = FieldLog.concat([_log(10), _log(20, n=3)])
    np.testing.assert_array_equal(log.time, [10, 11, 20, 21, 22])
    np.testing.assert_array_equal(log.trial, [4] * 5)
    np.testing.assert_array_equal(log.nodes["x"], [0.5, 1.5, 0.5, 1.5, 2.5])
    np.testing.assert_array_equal(log.fields["f"][:, 0], [10, 10, 20, 20, 20])
    for k in TIMELINE_COLUMNS:
        np.testing.assert_array_equal(log.timeline[k], [10, 20])
    assert log.behaviours == ("a", "b") and log.states == ("a", "b", "failure")
    assert log.decimation == 3


def test_empty_timeline_columns():
    t = empty_timeline()
    assert (
        tuple(t)
        == TIMELINE_COLUMNS
        == ("trial", "transition", "state", "behaviour", "start", "end", "outcome")
    )
    for v in t.values():
        assert v.shape == (0,) and v.dtype == np.int64


# ---- the neural runner's Python bookkeeping --------------------------------------------
def _section(**kw):
    from dftseq.spec.neural_section import NeuralSection

    return NeuralSection.model_validate(kw)


def _neural(trials=(0,), section=None, total=None, seed=3):
    from dftseq import build
    from dftseq.behavior.neural_agent import NeuralRunner
    from dftseq.spec import load_task

    spec = load_task("tasks/pick_place.yaml").spec
    world, params = build.world_model(spec), build.learner_params(spec)
    return NeuralRunner(world, params, seed, list(trials), section or _section(), total)


def test_eb_params_and_competition_from_the_section():
    from dftseq.behavior.neural_agent import competition, eb_params
    from dftseq.behavior.organiser import Competition

    s = _section(
        tau=7.0,
        resting_level=-3.0,
        beta=2.0,
        sigmoid="abs",
        noise=0.25,
        nodes={"go": 9.0, "cod_to_failure": 6.05, "precondition_tau": 4.5},
        competition={
            "tau": 4.0,
            "bias": 5.25,
            "gain": 2.5,
            "self_excitation": 1.5,
            "inhibition": 6.5,
            "noise": 7.0,
            "noise_floor": 0.25,
            "max_steps": 123,
        },
    )
    p = eb_params(s, 77)
    assert (p.tau, p.h, p.beta, p.sigmoid, p.noise, p.timeout) == (7.0, -3.0, 2.0, "abs", 0.25, 77)
    assert (p.go, p.cod_to_failure, p.precondition_tau, p.cos_self) == (9.0, 6.05, 4.5, 5.0)
    assert eb_params(_section(timer=50), 77).timeout == 50
    assert competition(s) == Competition(
        tau=4.0,
        h=-3.0,
        bias=5.25,
        gain=2.5,
        self_excitation=1.5,
        inhibition=6.5,
        noise=7.0,
        noise_floor=0.25,
        beta=2.0,
        max_steps=123,
    )


def test_neural_runner_refuses_bad_trials_and_counts():
    with pytest.raises(ValueError, match=r"^trial_ids must be a non-empty 1-D sequence$"):
        _neural(trials=())
    r = _neural(trials=(4, 9))
    with pytest.raises(ValueError, match=r"^n must be >= 0$"):
        r.advance(-1)
    from dftseq.behavior import neural_agent as na

    F = r.world.failure_state
    np.testing.assert_array_equal(r.counters[:, na.C_STATE], [F, F])
    for c in (na.C_PREV, na.C_DISC_TR, na.C_DISC_T, na.C_LEARN_TR, na.C_LEARN_T):
        np.testing.assert_array_equal(r.counters[:, c], [-1, -1])
    for c in (na.C_PROGRESS, na.C_TRANSITIONS, na.C_TICKS, na.C_EPISODES):
        np.testing.assert_array_equal(r.counters[:, c], [0, 0])
    assert r.transitions_done == 0 and r.n_trials == 2
    s = r.summary()
    for v in (
        s.discovery_transition,
        s.discovery_time_step,
        s.learned_transition,
        s.learned_time_step,
    ):
        np.testing.assert_array_equal(v, [-1, -1])
    r.advance(0)
    assert r.drain_field_log() is None  # nothing ran, nothing logged


def test_node_logging_windows_by_transition():
    """window 3 of a 10-transition run: the first three and the last three; without the
    run's length only the first three; a trial not in the log never."""
    r = _neural(trials=(0, 5), section=_section(log={"trials": [0], "window": 3}), total=10)
    assert [r._logging_nodes(0, k) for k in range(1, 11)] == [True] * 3 + [False] * 4 + [True] * 3
    assert not any(r._logging_nodes(1, k) for k in range(1, 11))
    r = _neural(section=_section(log={"trials": [0], "window": 3}))
    assert [r._logging_nodes(0, k) for k in range(1, 11)] == [True] * 3 + [False] * 7


def test_times_are_rounded_ticks_times_dt():
    r = _neural(section=_section(dt=0.5))
    assert [r._time(k) for k in (0, 1, 3, 4, 7)] == [0, 0, 2, 2, 4]  # round half to even
    assert type(r._time(3)) is int


def test_a_stuck_attempt_is_an_error_with_the_trial_and_behaviour():
    """Attempts need >= 20 steps to succeed or the 200-step timer: 10 steps are too few."""
    r = _neural(trials=(7,), section=_section(max_attempt_steps=10))
    with pytest.raises(
        RuntimeError,
        match=r"^trial 7: behaviour \d reached neither CoS nor "
        r"CoD in 10 steps$",
    ):
        r.advance(1)


def test_timeline_only_log_and_its_columns():
    """window 0: no node samples, but the timeline of every attempt of logged trial 2."""
    r = _neural(trials=(1, 2), section=_section(log={"trials": [2], "window": 0}))
    r.advance(5)
    log = r.drain_field_log()
    assert log.time.shape == (0,) and log.trial.shape == (0,)
    assert log.time.dtype == np.int64 and log.trial.dtype == np.int64
    assert set(log.nodes) == set(r.node_names)
    assert all(v.shape == (0,) for v in log.nodes.values())
    np.testing.assert_array_equal(log.timeline["trial"], [2] * 5)
    np.testing.assert_array_equal(log.timeline["transition"], [1, 2, 3, 4, 5])
    assert log.timeline["start"][0] >= 0
    assert (log.timeline["end"] > log.timeline["start"]).all()
    assert (log.timeline["start"][1:] >= log.timeline["end"][:-1]).all()
    assert log.behaviours == tuple(r.world.behaviours)
    assert log.states == tuple(r.world.state_names)
    assert log.decimation == 1
    from dftseq.behavior import neural_agent as na

    assert log.timeline["end"][-1] == r.counters[1, na.C_TICKS]
    assert r.drain_field_log() is None
    quiet = _neural(
        trials=(1,), section=_section(log={"trials": [1], "window": 0, "timeline": False})
    )
    quiet.advance(3)
    assert quiet.drain_field_log() is None


def test_node_samples_are_tagged_with_their_trial_and_decimated():
    """decimation 4 over both transitions of a 2-transition run (window 2): every 4th time
    step of logged trial 3 from its start to its last tick, nothing of trial 0."""
    from dftseq.behavior import neural_agent as na

    r = _neural(
        trials=(0, 3),
        section=_section(log={"trials": [3], "window": 2, "decimation": 4}),
        total=2,
    )
    r.advance(2)
    log = r.drain_field_log()
    ticks = int(r.counters[1, na.C_TICKS])
    np.testing.assert_array_equal(log.time, np.arange(4, ticks + 1, 4))
    np.testing.assert_array_equal(log.trial, np.full(log.time.size, 3))
    assert log.decimation == 4
    for name in r.node_names:
        assert log.nodes[name].shape == log.time.shape


def test_a_neural_state_of_another_shape_is_refused():
    r = _neural(trials=(0, 1))
    d = r.state_dict()
    d["timers"] = d["timers"][:, :-1]
    B = r.n_behaviours
    with pytest.raises(
        ValueError,
        match=rf"^state_dict\['timers'\] has shape \(2, {B - 1}\), "
        rf"expected \(2, {B}\)$",
    ):
        _neural(trials=(0, 1)).load_state_dict(d)
    with pytest.raises(ValueError, match="another root seed"):
        _neural(trials=(0, 1), seed=4).load_state_dict(r.state_dict())


def test_snapshot_times_are_the_ticks_in_time_steps():
    r = _neural(trials=(0, 1), section=_section(dt=0.5))
    r.advance(3)
    snap = r.snapshot()
    from dftseq.behavior import neural_agent as na

    np.testing.assert_array_equal(
        snap.time_steps, [int(round(k * 0.5)) for k in r.counters[:, na.C_TICKS]]
    )
    assert snap.time_steps.dtype == np.int64
    assert snap.transition == 3
    np.testing.assert_array_equal(snap.episodes, r.counters[:, na.C_EPISODES])


def test_field_kernel_and_noise_and_the_precondition_nodes_sigmoid():
    from dftseq.dft import Gauss, Kernel

    sim = Simulator()
    kern = Kernel((Gauss(6.0, 2.0),), -0.2)
    build_eb(sim, "a", P, intention_field=FieldSpec(shape=(9,), kernel=kern, noise=0.25))
    f = sim.fields["a.intention_field"]
    assert f.kernel is kern and f.noise == 0.25 and f.h == -5.0
    system = BehaviourSystem.build(["a", "b"], P)
    add_precondition(system.sim, system.ebs[1], system.ebs[0], system.failure)
    ix = _index(system.sim)
    for name in ("a.memory", "b.needs.a"):
        assert system.sim.nodes.beta[ix[name]] == 2.0, name  # P's beta, not the default 4


def test_make_neural_runner_takes_the_section_and_the_length_of_the_run():
    from dftseq import build
    from dftseq.behavior.neural_agent import make_neural_runner
    from dftseq.spec import load_task

    spec = load_task("tasks/pick_place_neural.yaml").spec
    r = make_neural_runner(spec, build.world_model(spec), build.learner_params(spec), np.array([0]))
    assert r.section is spec.neural
    assert r.total_transitions == spec.run.transitions
    assert r.root_seed == spec.run.seed


def test_a_neural_state_without_noise_lanes_is_refused_with_the_reason():
    r = _neural(trials=(0,))
    d = r.state_dict()
    del d["noise_lanes"]
    with pytest.raises(ValueError) as err:
        _neural(trials=(0,)).load_state_dict(d)
    assert str(err.value) == (
        "this neural state has no 'noise_lanes': it was saved before the SIMD node kernel "
        "(another node noise and node order), so it cannot be resumed exactly; start a new run"
    )


def test_field_log_mapping_keeps_the_fields_and_one_log_concatenates_to_itself():
    d = _log(10).to_dict()
    np.testing.assert_array_equal(d["fields"]["f"], np.full((2, 3), 10.0))
    np.testing.assert_array_equal(d["timeline"]["trial"], [10])
    one = FieldLog.concat([_log(7)])
    np.testing.assert_array_equal(one.time, [7, 8])
    assert one.decimation == 3 and one.behaviours == ("a", "b")


def test_a_system_is_seeded_with_0_by_default():
    """Noisy nodes: the default seed is 0, so two default systems (and one seeded with 0)
    integrate the same noise; seed 1 another."""
    noisy = EBParams(noise=0.5)

    def trace(**kw):
        system = BehaviourSystem.build(["a"], noisy, **kw)
        system.select(0)
        for _ in range(20):
            system.step()
        return system.sim.nodes.u.copy()

    a, b, zero, one = trace(), trace(), trace(seed=0), trace(seed=1)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, zero)
    assert not np.array_equal(a, one)
