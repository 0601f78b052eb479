"""Known answers for the youBot's neural architecture (``dftseq.bullet.architecture``) on
hand-made percepts, without physics: what each field and node must do, stated from the
wiring's design (module docstring) rather than from an earlier run."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dftseq.bullet import architecture as ar
from dftseq.bullet import behaviours as bh
from dftseq.bullet.perception import colour_input
from dftseq.bullet.scene import hue_of
from dftseq.spec.bullet_section import BulletSection

CFG = BulletSection()
P = CFG.perception
WIDTH = CFG.camera.width
BEHAVIOURS = tuple(bh.controllers())
HUE = hue_of(CFG.target_colour)
TIMEOUT = 120


def build(needs: bool = True, hues: dict[str, float] | None = None) -> ar.Architecture:
    hues = hues or {}
    wiring = [ar.EBWiring(b, b, hues.get(b, HUE),
                          ("visual_search",) if needs and b in bh.NEEDS_TARGET else ())
              for b in BEHAVIOURS]
    return ar.Architecture(wiring, WIDTH, P, TIMEOUT, np.random.SeedSequence(0))


def seen(columns: slice, hue: float = HUE, count: float = 12.0) -> np.ndarray:
    counts = np.zeros((P.hue_bins, WIDTH))
    counts[int(round(hue * P.hue_bins)) % P.hue_bins, columns] = count
    return colour_input(counts, P.input_gain, P.saturation_count)


def run(arch: ar.Architecture, behaviour: str, ticks: int, percept: np.ndarray | None = None,
        cos: float = 0.0, failure: float = 0.0) -> tuple[int | None, ar.Event | None]:
    """Start ``behaviour`` and step until a stable state; (tick, event) or (None, None)."""
    arch.start(behaviour)
    for t in range(ticks):
        if percept is not None:
            arch.set_percept(percept)
        event = arch.step(cos, failure)
        if event is not None:
            return t, event
    return None, None


def test_heading_angles_are_bin_centres_over_the_circle():
    a = ar.heading_angles()
    assert a.size == ar.HEADING_SAMPLES == 72
    np.testing.assert_allclose(a[0], -math.pi + math.pi / 72)
    np.testing.assert_allclose(np.diff(a), 2 * math.pi / 72)
    np.testing.assert_allclose(ar.heading_angles(4), [-0.75 * math.pi, -0.25 * math.pi,
                                                      0.25 * math.pi, 0.75 * math.pi])


def test_eb_params_are_fast_nodes_with_the_tasks_timer():
    p = ar.eb_params(77.9)
    assert (p.tau, p.precondition_tau, p.memory_tau, p.timeout) == (2.0, 1.0, 1.0, 77)


def test_the_memory_span_constant_is_tau_ln_7_over_2():
    span = ar.MEMORY_SPAN_TICKS
    assert span == pytest.approx(25.0 * math.log(7.0 / 2.0))
    # the design inequalities of the memory node (h = -5): sustained only while intended
    h = -5.0
    assert h + ar.MEMORY_INTENTION + ar.MEMORY_SELF > 0 > h + ar.MEMORY_SELF
    assert h + ar.MEMORY_INTENTION + ar.MEMORY_INPUT > 0


def test_visual_search_is_satisfied_by_a_centred_target_only():
    t, event = run(build(), "visual_search", 100, seen(slice(37, 43)))
    assert event is not None and event.success and not event.precondition
    # the same target at the image's edge: the CoS field's central preshape keeps it off
    t_edge, event_edge = run(build(), "visual_search", 100, seen(slice(0, 6)))
    assert event_edge is None or not event_edge.success
    # and no target at all: no CoS either (the timer is longer than these ticks)
    assert run(build(), "visual_search", 100)[1] is None


def test_the_ridge_selects_the_target_colour():
    # a block of another hue in the centre is not the target: no CoS
    other = (HUE + 0.5) % 1.0
    assert run(build(), "visual_search", 100, seen(slice(37, 43), hue=other))[1] is None
    # an EB bound to that hue takes its ridge when started, and finds it
    arch = build(hues={"visual_search": other})
    assert arch.ridge is arch.ridges[other]
    t, event = run(arch, "visual_search", 100, seen(slice(37, 43), hue=other))
    assert event is not None and event.success


def test_start_sets_the_ridge_of_the_selected_ebs_block():
    other = (HUE + 0.3) % 1.0
    arch = build(hues={"approach_target": other})
    assert arch.ridge is arch.ridges[HUE]  # the first EB's
    arch.start("approach_target")
    assert arch.ridge is arch.ridges[other] and arch.active == BEHAVIOURS.index(
        "approach_target")
    arch.start("visual_search")
    assert arch.ridge is arch.ridges[HUE]


def test_the_heading_field_peaks_at_the_targets_bearing():
    arch = build()
    bearings = np.linspace(0.6, -0.6, WIDTH)  # left of the image = positive bearing
    arch.start("visual_search")
    for _ in range(40):
        arch.set_percept(seen(slice(10, 14)))
        arch.set_heading_input(bearings)
        arch.step(0.0)
    out = arch.heading_output()
    peak = ar.heading_angles()[int(np.argmax(out))]
    assert out.max() > 0.5
    assert peak == pytest.approx(bearings[12], abs=2 * math.pi / 72)


def test_set_heading_input_projects_the_column_profile_onto_the_bearings():
    arch = build()
    for _ in range(20):
        arch.set_percept(seen(slice(10, 14)))
        arch.step(0.0)
    prof = arch.column_profile()
    bearings = np.linspace(0.6, -0.6, WIDTH)
    arch.set_heading_input(bearings)
    eb = arch.system.eb("visual_search")
    got = arch.sim.fields[eb.intention_field].stimulus
    ang = ar.heading_angles()
    want = np.zeros(ang.size)
    for c in range(WIDTH):  # by hand: each column to the first sample at or above it
        i = min(int(np.searchsorted(ang, bearings[c])), ang.size - 1)
        want[i] = max(want[i], prof[c])
    np.testing.assert_allclose(got, ar.HEADING_INPUT * want)


def test_failure_evidence_ends_the_active_eb_long_before_its_timer():
    arch = build()
    arch.remember_target()
    t, event = run(arch, "approach_target", TIMEOUT + 30, failure=1.0)
    assert event is not None and not event.success and not event.precondition
    assert t < TIMEOUT / 2
    assert arch.loss_active()
    # without evidence the same EB runs until its timer
    arch = build()
    arch.remember_target()
    t, event = run(arch, "approach_target", TIMEOUT + 30)
    assert event is not None and not event.success and t >= TIMEOUT - 5
    assert not arch.loss_active()


def test_the_loss_needs_the_intention_too():
    arch = build()
    arch.remember_target()
    for _ in range(60):  # evidence with no EB selected: every loss input stays 0
        arch.step(0.0, 1.0)
    assert all(arch.sim.activation(n) < 0 for n in arch._loss_nodes)
    assert not arch.loss_active()


def test_cos_evidence_satisfies_an_approach():
    arch = build()
    arch.remember_target()
    t, event = run(arch, "approach_target", 60, cos=1.0)
    assert event is not None and event.success


def test_a_missing_precondition_is_a_cod_with_the_precondition_flag():
    t, event = run(build(), "approach_target", 60, cos=1.0)
    assert event is not None and not event.success and event.precondition
    # without the precondition wiring the same CoS evidence satisfies it
    t, event = run(build(needs=False), "approach_target", 60, cos=1.0)
    assert event is not None and event.success


def test_motor_gate_is_the_rectified_intention_output():
    arch = build()
    assert arch.motor_gate() == 0.0  # nothing selected
    arch.remember_target()
    arch.start("approach_target")
    gates = []
    for _ in range(30):
        arch.step(0.0)
        eb = arch.system.ebs[arch.active]
        f = float(eb.params.node_sigmoid(arch.sim.activation(eb.intention)))
        gates.append(arch.motor_gate())
        assert gates[-1] == pytest.approx(max(0.0, 2 * f - 1))
    assert gates[0] < 0.5 < gates[-1] <= 1.0
    arch.release()
    for _ in range(30):
        arch.step(0.0)
    assert arch.motor_gate() == 0.0  # below threshold it is exactly zero


def test_forget_clears_the_found_target_and_restores_the_memory_biases():
    arch = build()
    assert not arch.found
    arch.remember_target()
    assert arch.found
    arch.set_deposit_percept(np.full(WIDTH, P.input_gain))
    assert arch.container_seen == 1.0
    arch.start("visual_search")
    arch.forget()
    assert not arch.found and arch.container_seen == 0.0 and arch.active is None
    for eb in arch.system.ebs:
        assert eb.timer == 0.0
        if eb.memory is not None:
            i = arch.sim.element(eb.memory).index
            assert arch.sim.nodes.stimulus[i] == eb.params.memory_bias


def test_container_seen_and_percept_peak():
    arch = build()
    arch.set_deposit_percept(np.r_[np.zeros(WIDTH - 1), 0.25 * P.input_gain])
    assert arch.container_seen == pytest.approx(0.25)
    assert arch.percept_peak(ar.DEPOSIT_PERCEPT) == pytest.approx(0.25)
    arch.set_deposit_percept(np.full(WIDTH, 3 * P.input_gain))
    assert arch.container_seen == 1.0  # capped
    stim = arch.sim.fields[ar.DEPOSIT_PERCEPT].stimulus
    np.testing.assert_allclose(stim, 3 * P.input_gain + ar.DEPOSIT_BOOST)
    for _ in range(20):
        arch.set_percept(seen(slice(37, 43)))
        arch.step(0.0)
    prof = arch.column_profile()
    assert arch.percept_peak(ar.PERCEPT) == pytest.approx(min(1.0, prof.max()))
    assert prof.shape == (WIDTH,)
    np.testing.assert_array_equal(prof, arch.sim.fields[ar.PERCEPT].output.max(axis=0))


def test_memories_exist_for_the_approaches_only():
    arch = build()
    assert set(arch.memories) == {"approach_target", "approach_deposit"}
    assert arch.memories["approach_target"] == ar.PERCEPT
    assert arch.memories["approach_deposit"] == ar.DEPOSIT_PERCEPT
    assert arch.memory("reach") == 0.0
    assert 0.0 <= arch.memory("approach_target") < 0.5


def test_approach_deposits_intention_boosts_the_container_field():
    def container_output(intended: bool) -> float:
        arch = build()
        if intended:
            arch.start("approach_deposit")
        weak = np.zeros(WIDTH)
        weak[38:42] = 0.5
        for _ in range(40):
            arch.set_deposit_percept(weak)
            arch.step(0.0)
        return float(arch.deposit_profile().max())

    assert container_output(True) > container_output(False)


def test_with_two_searches_the_heading_output_is_the_active_ones():
    wiring = [ar.EBWiring("search_a", "visual_search", HUE),
              ar.EBWiring("search_b", "visual_search", HUE),
              ar.EBWiring("reach", "reach", HUE)]
    arch = ar.Architecture(wiring, WIDTH, P, TIMEOUT, np.random.SeedSequence(0))
    fields = arch.sim.fields
    b_field = fields[arch.system.eb("search_b").intention_field]
    a_field = fields[arch.system.eb("search_a").intention_field]
    assert a_field is not b_field
    arch.start("search_b")
    assert arch.heading_output() is b_field.output
    arch.start("reach")
    assert arch.heading_output() is a_field.output


def test_heading_output_is_the_active_searchs_or_else_the_firsts():
    arch = build()
    first = arch.system.eb(arch.searches[0]).intention_field
    np.testing.assert_array_equal(arch.heading_output(), arch.sim.fields[first].output)
    arch.start("reach")  # not a search: still the first search's field
    assert arch.heading_output() is arch.sim.fields[first].output


# ----- the wiring, as the design states it --------------------------------------------------
def _couplings(arch: ar.Architecture, target: str) -> dict[str, tuple[float, object]]:
    return {c.source: (c.weight, c.op) for c in arch.sim._couplings if c.target == target}


def _w(arch: ar.Architecture, target: str, source: str) -> float:
    idx = arch.sim._node_index
    return float(arch.sim.nodes.W[idx[target].index, idx[source].index])


def test_the_fields_are_as_designed():
    from dftseq.dft import Gauss, Kernel

    arch = build()
    f = arch.sim.fields
    percept = f[ar.PERCEPT]
    assert (percept.shape, percept.tau, percept.h) == ((P.hue_bins, WIDTH), P.tau, P.h)
    assert percept.kernel == Kernel(
        (Gauss(P.excitation, (P.excitation_sigma, P.excitation_sigma)),),
        global_inhibition=P.global_inhibition)
    deposit = f[ar.DEPOSIT_PERCEPT]
    assert (deposit.shape, deposit.tau, deposit.h) == ((WIDTH,), P.tau, P.h)
    assert deposit.kernel == Kernel((Gauss(4.0, 1.5),), global_inhibition=-0.05)
    eb = arch.system.eb("visual_search")
    heading = f[eb.intention_field]
    assert (heading.shape, heading.tau, heading.h) == ((ar.HEADING_SAMPLES,), P.tau, P.h)
    assert heading.kernel == Kernel((Gauss(4.0, 2.0),), global_inhibition=-0.3)
    cos = f[eb.cos_field]
    assert (cos.shape, cos.tau, cos.h, cos.kernel) == ((WIDTH,), P.tau, P.h, None)


def test_the_couplings_are_as_designed():
    from dftseq.dft import Contract

    arch = build()
    eb = arch.system.eb("visual_search")
    into_cos = _couplings(arch, eb.cos_field)
    weight, op = into_cos[ar.PERCEPT]
    assert weight == ar.PERCEPT_TO_COS_FIELD and op == Contract(axes=(0,), mode="max")
    # the CoS field's preshape: the intention times a Gaussian over the central columns
    pre = [c for c in arch.sim._couplings if c.target == eb.cos_field and c.source != ar.PERCEPT]
    assert pre and all(c.source == eb.intention for c in pre)
    into_heading = _couplings(arch, eb.intention_field)
    assert into_heading[eb.intention][0] == 3.0  # the intention boosts its heading field
    into_deposit = _couplings(arch, ar.DEPOSIT_PERCEPT)
    assert into_deposit[arch.system.eb("approach_deposit").intention][0] == 1.5
    for name in BEHAVIOURS:
        e = arch.system.eb(name)
        assert _w(arch, f"{name}.loss", e.intention) == 2.0
        assert _w(arch, e.cod, f"{name}.loss") == ar.LOSS_TO_COD
    for name in ("approach_target", "approach_deposit"):
        e = arch.system.eb(name)
        mem, gone = f"{name}.memory", f"{name}.absence"
        assert _w(arch, mem, e.intention) == ar.MEMORY_INTENTION
        assert _w(arch, mem, mem) == ar.MEMORY_SELF
        assert _w(arch, gone, mem) == ar.ABSENCE_INPUT
        assert _w(arch, mem, gone) == ar.ABSENCE_TO_MEMORY


def test_the_nodes_are_as_designed():
    arch = build()
    nodes, idx = arch.sim.nodes, arch.sim._node_index
    params = ar.eb_params(TIMEOUT)
    sig = params.node_sigmoid
    for name in BEHAVIOURS:
        i = idx[f"{name}.loss"].index
        assert (nodes.tau[i], nodes.h[i]) == (params.tau, params.h)
        assert (nodes.beta[i], nodes.theta[i], nodes.kind[i]) == (sig.beta, sig.theta,
                                                                   sig.code)
    for name in ("approach_target", "approach_deposit"):
        for node, tau in ((f"{name}.memory", params.tau), (f"{name}.absence", ar.ABSENCE_TAU)):
            i = idx[node].index
            assert (nodes.tau[i], nodes.h[i], nodes.beta[i], nodes.kind[i]) == (
                tau, params.h, sig.beta, sig.code)
    # one failure node, driven by every EB's CoD
    fail = arch.system.failure
    assert fail in arch.sim.node_names
    assert all(_w(arch, fail, e.cod) > 0 for e in arch.system.ebs)
    assert arch.sim.dt == 1.0 and arch.container_seen == 0.0


def test_the_simulators_stream_is_the_seed_given():
    wiring = [ar.EBWiring(b, b, HUE) for b in BEHAVIOURS]
    arch = ar.Architecture(wiring, WIDTH, P, TIMEOUT, np.random.SeedSequence(5))
    want = np.random.Generator(np.random.SFC64(np.random.SeedSequence(5)))
    assert arch.sim.rng.random() == want.random()


def test_loss_active_is_strictly_above_threshold_and_settled():
    arch = build()
    assert arch.settled()  # nothing selected
    arch.remember_target()
    arch.start("approach_target")
    i = arch.sim._node_index["approach_target.loss"].index
    arch.sim.nodes.u[i] = 0.0
    assert not arch.loss_active()  # exactly at threshold: not active
    arch.sim.nodes.u[i] = 1e-9
    assert arch.loss_active()
    assert arch.settled() == arch.system.settled(arch.active)


def test_the_resting_level_comes_from_the_perception_section():
    p = P.model_copy(update={"h": -4.0})
    wiring = [ar.EBWiring(b, b, HUE) for b in BEHAVIOURS]
    arch = ar.Architecture(wiring, WIDTH, p, TIMEOUT, np.random.SeedSequence(0))
    eb = arch.system.eb("visual_search")
    f = arch.sim.fields
    assert f[ar.PERCEPT].h == f[ar.DEPOSIT_PERCEPT].h == -4.0
    assert f[eb.cos_field].h == f[eb.intention_field].h == -4.0
    # the CoS field drives the CoS node with weight 2
    assert _couplings(arch, eb.cos)[eb.cos_field][0] == 2.0


def test_bearings_beyond_the_heading_samples_go_to_the_end_samples():
    arch = build()
    for _ in range(20):
        arch.set_percept(seen(slice(0, 3)) + seen(slice(77, 80)))
        arch.step(0.0)
    prof = arch.column_profile()
    bearings = np.zeros(WIDTH)
    bearings[:3], bearings[77:] = math.pi, -math.pi  # beyond the last, before the first
    arch.set_heading_input(bearings)
    stim = arch.sim.fields[arch.system.eb("visual_search").intention_field].stimulus
    assert stim[-1] == pytest.approx(ar.HEADING_INPUT * prof[:3].max())
    assert stim[0] == pytest.approx(ar.HEADING_INPUT * prof[77:].max())
    assert stim[-1] > 0 and stim[0] > 0


def test_only_the_active_ebs_loss_node_gets_the_failure_evidence():
    arch = build()
    idx = arch.sim._node_index
    arch.remember_target()
    arch.start("approach_target")
    arch.step(0.0, 0.5)
    for name in BEHAVIOURS:
        s = arch.sim.nodes.stimulus[idx[f"{name}.loss"].index]
        assert s == (ar.LOSS_INPUT * 0.5 if name == "approach_target" else 0.0), name
    arch.release()
    arch.active = None
    arch.step(0.0, 1.0)
    assert all(arch.sim.nodes.stimulus[idx[f"{n}.loss"].index] == 0.0 for n in BEHAVIOURS)
