"""Tests that close gaps found by tools/mutation.py (each names the mutant it kills)."""

from __future__ import annotations

import numpy as np

from dftseq.learn import rules
from dftseq.learn.params import TIES_FIRST, TIES_RANDOM


def test_ties_first_takes_the_lowest_maximum_and_draws_nothing():
    """Mutant rules-ties-first: ties=first must not draw among the maxima (a lucky draw
    of the lowest index would hide that with one fixed generator state)."""
    values = np.array([1.0, 3.0, 3.0, 0.0, 3.0])
    for seed in range(40):
        state = np.random.SeedSequence(seed).generate_state(4, np.uint64)
        before = state.copy()
        assert rules.greedy(values, 0, 5, TIES_FIRST, state) == 1
        np.testing.assert_array_equal(state, before)  # no random number consumed
    picks = set()
    state = np.random.SeedSequence(99).generate_state(4, np.uint64)
    for _ in range(100):
        picks.add(rules.greedy(values, 0, 5, TIES_RANDOM, state))
    assert picks == {1, 2, 4}


def _table(params, steps, n_behaviours=2):
    """Feed (s, b, s_next, r, terminal) to the rules; the table (S, K)."""
    mem = rules.new_memory(params, n_behaviours)
    p = rules.params_vector(params)
    K = rules.value_columns(params.kind, n_behaviours)
    for s, b, s_next, r, terminal in steps:
        rules.update(p, mem["values"], mem["traces"], mem["active"], mem["ivars"],
                     mem["fvars"], K, n_behaviours, s, b, s_next, r, terminal, False)
    return mem["values"].reshape(n_behaviours + 1, K)


def test_sarsa_bootstraps_on_the_behaviour_taken_not_the_best():
    """Mutant rules-sarsa-bootstrap: SARSA's target is r + γ Q(s, b) for the b actually
    chosen next; here Q(F, 0) = 0 was chosen while Q(F, 1) = 5 is the best."""
    from dftseq.learn.params import SARSA, LearnerParams

    F = 2
    params = LearnerParams(kind=SARSA, alpha=0.5, gamma=0.5, lam=0.0)
    steps = [(F, 1, 1, 10.0, True),   # Q(F, 1) = 0.5 * 10 = 5
             (F, 0, 0, 0.0, False),   # pending (F, 0)
             (0, 1, F, 0.0, False),   # (F, 0) += 0.5 (0 + 0.5 Q(0, 1) - 0) = 0; pending (0, 1)
             (F, 0, 0, 0.0, False)]   # (0, 1) += 0.5 (0 + 0.5 Q(F, 0) - 0) = 0
    np.testing.assert_array_equal(_table(params, steps), [[0, 0], [0, 0], [0, 5]])
    # Q-learning's target would be max Q(F, .) = 5: Q(0, 1) = 0.5 * 0.5 * 5 = 1.25


def test_tmax_does_not_bootstrap_past_the_goal():
    """Mutant rules-tmax-goal: at the goal T-max uses δ = r − T(s, s'), even when the goal
    state's own row already holds values."""
    from dftseq.learn.params import BOOTSTRAP_MAX, TLEARN, LearnerParams

    params = LearnerParams(kind=TLEARN, bootstrap=BOOTSTRAP_MAX, alpha=0.5, gamma=0.5, lam=0.0)
    steps = [(1, 0, 0, 4.0, False),   # T(1, 0) = 0.5 (4 + 0.5 max T(0, .) - 0) = 2
             (0, 1, 1, 10.0, True)]   # goal: T(0, 1) = 0.5 (10 - 0) = 5, not 0.5 (10 + 1)
    np.testing.assert_array_equal(_table(params, steps), [[0, 5, 0], [2, 0, 0], [0, 0, 0]])


def test_the_first_sequence_item_earns_its_shaping_reward():
    """Mutant dyn-first-reward: a world whose first item pays (chain_world's pays 0)."""
    from dataclasses import replace

    from dftseq.learn.rng import seed_state
    from dftseq.worlds.abstract import dynamics as dyn
    from dftseq.worlds.abstract.examples import chain_world

    world = chain_world(3, p_fail=0.0)
    world = replace(world, step_reward=np.array([2.0, 3.0, 50.0]))
    arr, rng = dyn.world_arrays(world), seed_state(0, 0)
    s, prog, rewards = world.failure_state, 0, []
    for b in range(3):
        s, prog, r, _, _, _ = dyn.attempt(*arr, rng, s, prog, b)
        rewards.append(r)
    assert rewards == [2.0, 3.0, 50.0]


def test_sigmoid_threshold_theta_shifts_both_implementations():
    """Mutants sigmoid-theta and kernels-logistic-theta: theta != 0 (the tests used 0)."""
    from dftseq.dft import Simulator
    from dftseq.dft.sigmoid import Sigmoid

    u = np.linspace(-3.0, 5.0, 17)
    expected = 1.0 / (1.0 + np.exp(-4.0 * (u - 1.5)))
    np.testing.assert_allclose(Sigmoid(beta=4.0, theta=1.5)(u), expected, rtol=1e-12)
    sim = Simulator(dt=1.0, seed=0)
    field = sim.add_field("f", 17, sigmoid=Sigmoid(beta=4.0, theta=1.5))
    field.u = u.copy()
    np.testing.assert_allclose(field.compute_output(), expected, rtol=1e-6)  # fast math
    assert abs(field.compute_output()[9] - 0.5) < 1e-9  # u = theta: half way


def test_compiled_node_update_adds_the_noise_term():
    """Mutant fastnodes-noise: u += dt/tau (h - u + W out + S) + sqrt(dt)/tau q xi."""
    from dftseq.dft.fastnodes import node_update

    n = 3
    u, out = np.array([-5.0, -1.0, 2.0]), np.array([0.1, 0.5, 0.9])
    W = np.array([[0.0, 2.0, 0.0], [0.0, 0.0, -1.0], [0.5, 0.0, 0.0]])
    h, rate, stim = np.full(n, -5.0), np.full(n, 0.1), np.array([1.0, 0.0, 3.0])
    noise, xi = np.array([0.2, 0.0, 0.05]), np.array([1.5, -2.0, -0.5])
    expected = u + rate * (h - u + W @ out + stim) + noise * xi
    node_update(u, out, W, h, rate, stim, noise, xi)
    np.testing.assert_allclose(u, expected, rtol=0, atol=1e-12)


def test_events_are_stored_in_the_order_they_happened(tmp_path):
    """Mutant writer-events-order: per trial, transitions 1, 2, 3, ... in file order
    (test_record_engine.py sorts them before comparing)."""
    from conftest import TASKS

    from dftseq.record.reader import read_events
    from dftseq.run import train
    from dftseq.spec import load_task

    loaded = load_task(TASKS / "pick_place.yaml", ["log.events=true", "run.trials=2",
                                                   "run.transitions=300",
                                                   "run.checkpoint_every=100"])
    events = read_events(train(loaded, tmp_path, handle_signals=False).path)
    for trial in (0, 1):
        np.testing.assert_array_equal(events[events["trial"] == trial]["transition"],
                                      np.arange(1, 301))


def test_result_summary_rates_are_over_all_trials():
    """Mutants result-discovery-rate and result-perfect-rate."""
    from dftseq.record.result import result_summary

    r = result_summary(np.array([1.0, 0.75, 1.0, 0.25]), np.array([120, -1, 80, -1]),
                       np.array([200, -1, -1, -1]), transitions_done=500, checkpoints=6)
    assert r["trials"] == 4 and r["transitions_done"] == 500 and r["checkpoints"] == 6
    assert r["discovery_rate"] == 0.5 and r["convergence_rate"] == 0.25
    assert r["final_policy_correctness_perfect_rate"] == 0.5
    assert r["final_policy_correctness_mean"] == 0.75
    assert r["discovery_transition_median"] == 100.0
    assert r["discovery_transition_iqr"] == [90.0, 110.0]
    assert r["convergence_transition_median"] == 200.0
