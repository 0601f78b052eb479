"""Update rules against hand-computed values on tiny hand-made transition chains."""

from __future__ import annotations

import numpy as np
import pytest

from dftseq.learn import rules
from dftseq.learn.agent import Learner
from dftseq.learn.params import (
    ACCUMULATING,
    BOOTSTRAP_MAX,
    QLAMBDA,
    REPLACING_CLEAR,
    SARSA,
    TIES_FIRST,
    TLEARN,
    LearnerParams,
)

B = 2  # behaviours 0, 1; states 0, 1 and F = 2
F = 2


def run(params: LearnerParams, steps: list[tuple[int, int, int, float, bool]]) -> np.ndarray:
    """Feed (s, b, s_next, r, terminal) transitions to the rules; return the table (S, K)."""
    mem = rules.new_memory(params, B)
    p = rules.params_vector(params)
    K = rules.value_columns(params.kind, B)
    for s, b, s_next, r, terminal in steps:
        rules.update(p, mem["values"], mem["traces"], mem["active"], mem["ivars"],
                     mem["fvars"], K, B, s, b, s_next, r, terminal, False)
    return mem["values"].reshape(B + 1, K)


# Episode 1: F -0-> 0 -1-> 1 (goal, r=10). Episode 2: F -0-> 0, then 1 fails, then F -0-> 0.
CHAIN = [
    (F, 0, 0, 0.0, False),
    (0, 1, 1, 10.0, True),
    (F, 0, 0, 0.0, False),
    (0, 1, F, 0.0, False),
    (F, 0, 0, 0.0, False),
]
HALF = dict(alpha=0.5, gamma=0.5, lam=0.5)  # γλ = 0.25


def test_tlearn_hand_computed() -> None:
    T = run(LearnerParams(kind=TLEARN, **HALF), CHAIN)
    # step 2: δ(F→0) = 0 → E(F,0)=.25; goal: T(0,1) = .5*10 = 5, T(F,0) = 5*.25 = 1.25
    # step 4: δ(F→0) = 0 + .5*T(0,F) - 1.25 = -1.25 → T(F,0) = .625
    # step 5: δ(0→F) = 0 + .5*T(F,0) - 0 = .3125 → T(0,F) = .15625, T(F,0) += .5*.3125*.25
    expected = np.zeros((3, 3))
    expected[0, 1] = 5.0
    expected[F, 0] = 0.625 + 0.0390625
    expected[0, F] = 0.15625
    np.testing.assert_array_equal(T, expected)


def test_sarsa_hand_computed() -> None:
    Q = run(LearnerParams(kind=SARSA, **HALF), CHAIN)
    # step 4: δ(F,0) = .5*Q(0,1) - 1.25 = 1.25 → Q(F,0) = 1.875
    # step 5: δ(0,1) = .5*Q(F,0) - 5 = -4.0625 → Q(0,1) = 2.96875, Q(F,0) -= .5078125
    expected = np.zeros((3, 2))
    expected[0, 1] = 2.96875
    expected[F, 0] = 1.875 - 0.5078125
    np.testing.assert_array_equal(Q, expected)


def test_failure_credit_differs_between_tlearn_and_sarsa() -> None:
    """T(λ) credits the failure to T(s, F) and keeps T(s, CoS(b)); SARSA devalues Q(s, b)."""
    before_t = run(LearnerParams(kind=TLEARN, **HALF), CHAIN[:2])
    after_t = run(LearnerParams(kind=TLEARN, **HALF), CHAIN)
    before_q = run(LearnerParams(kind=SARSA, **HALF), CHAIN[:2])
    after_q = run(LearnerParams(kind=SARSA, **HALF), CHAIN)
    assert after_t[0, 1] == before_t[0, 1] == 5.0  # the attempted transition is untouched
    assert after_t[0, F] > before_t[0, F] == 0.0  # the failure transition got the credit
    assert after_q[0, 1] < before_q[0, 1]  # the failed action itself lost value


def test_tlearn_lambda_zero_one_step() -> None:
    """λ = 0: only the pending pair moves; eq. (2) exactly."""
    T = run(LearnerParams(kind=TLEARN, alpha=0.5, gamma=0.5, lam=0.0), CHAIN[:2])
    expected = np.zeros((3, 3))
    expected[0, 1] = 5.0  # T(F,0) stays 0: its only update had δ = 0 and no trace remains
    np.testing.assert_array_equal(T, expected)


def test_accumulating_trace_adds() -> None:
    # F -0-> F (fail) twice, then F -0-> 0 -1-> 1 goal r=8; α=1, γ=1, λ=1 for easy numbers
    steps = [(F, 0, F, 0.0, False), (F, 0, F, 0.0, False), (F, 0, 0, 0.0, False),
             (0, 1, 1, 8.0, True)]
    acc = run(LearnerParams(kind=SARSA, alpha=0.5, gamma=1.0, lam=1.0, trace=ACCUMULATING),
              steps)
    rep = run(LearnerParams(kind=SARSA, alpha=0.5, gamma=1.0, lam=1.0), steps)
    # all δ are 0 until the goal (δ = 8); then Q(0,1) = 4 and Q(F,0) = .5*8*E(F,0)
    assert acc[0, 1] == rep[0, 1] == 4.0
    assert rep[F, 0] == 4.0  # replacing: E(F,0) = 1
    assert acc[F, 0] == 12.0  # accumulating: E(F,0) = 3 (credited three times)


def test_replacing_clear_zeroes_row() -> None:
    # F -1-> F (fail), F -0-> 0 -1-> goal r=8, α=.5 γ=λ=1
    steps = [(F, 1, F, 0.0, False), (F, 0, 0, 0.0, False), (0, 1, 1, 8.0, True)]
    rep = run(LearnerParams(kind=SARSA, alpha=0.5, gamma=1.0, lam=1.0), steps)
    clr = run(LearnerParams(kind=SARSA, alpha=0.5, gamma=1.0, lam=1.0, trace=REPLACING_CLEAR),
              steps)
    assert rep[F, 1] == 4.0 and rep[F, 0] == 4.0
    assert clr[F, 1] == 0.0 and clr[F, 0] == 4.0  # E(F,1) cleared when (F,0) was credited


def test_qlambda_cuts_after_exploratory_choice() -> None:
    # make Q(F,1) > Q(F,0) via a first episode; then in episode 2 choose 0 in F (exploratory)
    p = LearnerParams(kind=QLAMBDA, alpha=0.5, gamma=1.0, lam=1.0)
    ep1 = [(F, 1, 1, 2.0, True)]  # Q(F,1) = 1
    ep2 = [(F, 1, 1, 0.0, False), (1, 0, 0, 0.0, False), (0, 1, 1, 8.0, True)]
    Q = run(p, ep1 + ep2)
    # ep2 step1 pending (F,1). step2: max Q(1,·)=0, δ=0-1=-1 → Q(F,1)=.5; b=0 greedy (tie)
    # step3: δ(1,0) = 0 + max Q(0,·) - 0 = 0; goal δ = 8 → Q(0,1) = 4, Q(1,0) += 4, Q(F,1) += 4
    assert Q[0, 1] == 4.0 and Q[1, 0] == 4.0 and Q[F, 1] == 4.5
    # Episode 3 takes the non-greedy b=0 in state 0 (Q(0,1)=4 is the max), so the traces
    # are cut right after the update of the pending (F,0)
    ep3 = [(F, 0, 0, 0.0, False), (0, 0, 0, 0.0, False), (0, 1, 1, 8.0, True)]
    Q3 = run(p, ep1 + ep2 + ep3)
    # (F,0): δ = 0 + max Q(0,·)=4 - 0 = 4 → Q(F,0) = 2, then cut (b=0 not greedy at 0)
    # (0,0): δ = 0 + 4 - 0 = 4 → Q(0,0) = 2 ; b=1 greedy → decay; goal δ(0,1) = 8-4 = 4
    #   → Q(0,1) = 6, Q(0,0) += .5*4*1 = 4, and Q(F,0) unchanged (its trace was cut)
    assert Q3[F, 0] == 2.0 and Q3[0, 0] == 4.0 and Q3[0, 1] == 6.0


def test_tmax_immediate_update() -> None:
    p = LearnerParams(kind=TLEARN, bootstrap=BOOTSTRAP_MAX, alpha=0.5, gamma=0.5, lam=0.5)
    T = run(p, CHAIN[:2])
    # F→0: δ = 0 + .5*max(T(0,0),T(0,1)) - 0 = 0; goal: δ = 10 → T(0,1) = 5, T(F,0) += 5*.25
    expected = np.zeros((3, 3))
    expected[0, 1] = 5.0
    expected[F, 0] = 1.25
    np.testing.assert_array_equal(T, expected)
    T2 = run(p, CHAIN[:3])  # F→0 again: δ = .5*5 - 1.25 = 1.25 → T(F,0) = 1.875 at once
    assert T2[F, 0] == 1.875


def test_truncation_clears_traces_after_bootstrapped_update() -> None:
    p = LearnerParams(kind=SARSA, alpha=0.5, gamma=1.0, lam=1.0)
    mem = rules.new_memory(p, B)
    pv = rules.params_vector(p)
    steps = [
        (F, 0, 0, 1.0, False, False), (0, 1, F, 0.0, False, True), (F, 0, 0, 0.0, False, False)
    ]
    for s, b, s2, r, term, trunc in steps:
        rules.update(pv, mem["values"], mem["traces"], mem["active"], mem["ivars"], mem["fvars"],
                     2, B, s, b, s2, r, term, trunc)
    Q = mem["values"].reshape(3, 2)
    # (F,0): δ = 1 + Q(0,1) - 0 = 1 → .5; (0,1) truncated: δ = 0 + Q(F,0) - 0 = .5 → Q(0,1)=.25
    #   and Q(F,0) += .25 (still eligible within the episode); then E cleared
    assert Q[F, 0] == 0.75 and Q[0, 1] == 0.25
    assert mem["ivars"][rules.IV_NACTIVE] == 0 and not mem["traces"].any()


def test_trace_cutoff_drops_entries() -> None:
    p = LearnerParams(kind=SARSA, alpha=0.1, gamma=0.5, lam=0.5, trace_cutoff=0.1)
    mem = rules.new_memory(p, B)
    pv = rules.params_vector(p)
    for _ in range(3):  # F -0-> F repeatedly: E(F,0) = 1 → .25 each update, never below .1
        rules.update(pv, mem["values"], mem["traces"], mem["active"], mem["ivars"], mem["fvars"],
                     2, B, F, 0, F, 0.0, False, False)
    assert mem["ivars"][rules.IV_NACTIVE] == 1
    rules.update(pv, mem["values"], mem["traces"], mem["active"], mem["ivars"], mem["fvars"],
                 2, B, F, 1, F, 0.0, False, False)  # credits (F,0) again (pending), E=.25
    rules.update(pv, mem["values"], mem["traces"], mem["active"], mem["ivars"], mem["fvars"],
                 2, B, F, 1, F, 0.0, False, False)  # credits (F,1); E(F,0) = .0625 < .1 → 0
    assert mem["traces"][F * 2 + 0] == 0.0
    assert list(mem["active"][: mem["ivars"][rules.IV_NACTIVE]]) == [F * 2 + 1]


def test_greedy_ties() -> None:
    values = np.array([1.0, 3.0, 3.0, 0.0, 3.0])
    state = np.array([1, 2, 3, 4], dtype=np.uint64)
    assert rules.greedy(values, 0, 5, TIES_FIRST, state) == 1
    picks = {rules.greedy(values, 0, 5, 0, state) for _ in range(200)}
    assert picks == {1, 2, 4}
    assert rules.greedy(values, 0, 2, 0, state) == 1  # unique maximum: no draw needed


def test_epsilon_decays_once_per_observe_and_floors() -> None:
    p = LearnerParams(kind=SARSA, epsilon0=0.5, decay=0.5, epsilon_min=0.1)
    agent = Learner(p, B, np.random.SeedSequence(3))
    agent.observe(F, 0, 0, 0.0, False)
    assert agent.epsilon == 0.25
    agent.observe(0, 1, 1, 1.0, True)
    agent.observe(F, 0, 0, 0.0, False)
    assert agent.epsilon == 0.1


def test_agent_matches_rules_and_restores() -> None:
    p = LearnerParams(kind=TLEARN, **HALF)
    agent = Learner(p, B, np.random.SeedSequence(0))
    for s, b, s2, r, t in CHAIN:
        agent.observe(s, b, s2, r, t)
    np.testing.assert_array_equal(agent.values, run(p, CHAIN))
    saved = agent.state_dict()
    a = [agent.select(F) for _ in range(50)]
    agent.load_state_dict(saved)
    assert [agent.select(F) for _ in range(50)] == a
    with pytest.raises(ValueError):
        agent.select(5)


def test_select_explores_uniformly_and_exploits() -> None:
    greedy_p = LearnerParams(kind=SARSA, epsilon0=0.0)
    agent = Learner(greedy_p, B, np.random.SeedSequence(1))
    agent.observe(F, 1, 1, 10.0, True)  # Q(F,1) = .5 > Q(F,0) = 0
    assert all(agent.select(F) == 1 for _ in range(50))
    explore = Learner(LearnerParams(kind=SARSA, epsilon0=1.0, decay=1.0), 4,
                      np.random.SeedSequence(2))
    counts = np.bincount([explore.select(0) for _ in range(4000)], minlength=4)
    assert counts.min() > 850


def test_bad_parameter_codes_rejected() -> None:
    for bad in (dict(kind=7), dict(trace=9), dict(ties=4), dict(bootstrap=3), dict(alpha=1.5),
                dict(decay=-0.1), dict(trace_cutoff=-1.0)):
        with pytest.raises(ValueError):
            rules.params_vector(LearnerParams(**bad))
