"""Hand-built WorldModels of the paper's simulator (for tests, benchmarks, measurements).

The canonical task definitions are the YAML files under ``tasks/`` (built by
``dftseq.spec``); these functions build the same worlds directly in Python so that the
learning layer can be tested and benchmarked on its own.
"""

from __future__ import annotations

import numpy as np

from dftseq.worlds.abstract.model import FAIL_PRECONDITION, FAIL_TIMER, WorldModel

PICK_PLACE = (
    "visual_search", "approach_target", "orient_arm", "reach", "close_gripper",
    "approach_deposit", "open_gripper",
)


def chain_world(
    n: int, p_fail: float = 0.05, shaping: float = 1.0, final: float = 100.0,
    duration: tuple[int, int] = (20, 120), timeout: int = 200,
) -> WorldModel:
    """n behaviours, sequence 0..n-1; only the correct transition is possible (p_fail),
    every other attempt fails by the timer. Rewards: 0, shaping..., final."""
    names = tuple(f"b{i}" for i in range(n))
    f = n
    fail = np.ones((n + 1, n))
    prev = [f, *range(n - 1)]
    for k, s in enumerate(prev):
        fail[s, k] = p_fail
    reward = np.full(n, shaping)
    reward[0] = 0.0
    reward[-1] = final
    return WorldModel(
        behaviours=names, sequence=np.arange(n, dtype=np.int64), fail_prob=fail,
        fail_kind=np.full((n + 1, n), FAIL_TIMER, dtype=np.int8),
        duration_lo=np.full(n, duration[0], dtype=np.int64),
        duration_hi=np.full(n, duration[1], dtype=np.int64), timeout=timeout,
        step_reward=reward,
    )


def pick_place(
    high_failure: bool = False, shaping: bool = True, deposit_anywhere: bool = False
) -> WorldModel:
    """The 7-behaviour pick-and-place simulator (paper §IV.B; tasks/pick_place*.yaml).

    Visual search is possible from every state (5 % failure), approach target needs the
    target found first (precondition), the correct transitions fail 5-10 % (70 % at
    orient→reach and reach→grab with ``high_failure``), everything else fails by the timer.
    ``deposit_anywhere`` also makes approach deposit (10 %) and open gripper (5 %) possible
    from every state (``--set failure.anywhere.approach_deposit=0.1
    --set failure.anywhere.open_gripper=0.05`` on the shipped tasks).
    """
    b = {name: i for i, name in enumerate(PICK_PLACE)}
    n = len(PICK_PLACE)
    f = n
    fail = np.ones((n + 1, n))
    kind = np.full((n + 1, n), FAIL_TIMER, dtype=np.int8)
    # possible from any state
    fail[:, b["visual_search"]] = 0.05
    if deposit_anywhere:
        fail[:, b["approach_deposit"]] = 0.10
        fail[:, b["open_gripper"]] = 0.05
    # the correct transitions
    fail[f, b["visual_search"]] = 0.05
    fail[b["visual_search"], b["approach_target"]] = 0.05
    fail[b["approach_target"], b["orient_arm"]] = 0.05
    fail[b["orient_arm"], b["reach"]] = 0.70 if high_failure else 0.10
    fail[b["reach"], b["close_gripper"]] = 0.70 if high_failure else 0.10
    fail[b["close_gripper"], b["approach_deposit"]] = 0.10
    fail[b["approach_deposit"], b["open_gripper"]] = 0.05
    # approach_target needs the target found first: fails at once elsewhere
    for s in range(n + 1):
        if s != b["visual_search"]:
            fail[s, b["approach_target"]] = 1.0
            kind[s, b["approach_target"]] = FAIL_PRECONDITION
    reward = np.array([0.0, 1, 1, 1, 1, 1, 100]) if shaping else np.array([0.0] * 6 + [100])
    return WorldModel(
        behaviours=PICK_PLACE, sequence=np.arange(n, dtype=np.int64), fail_prob=fail,
        fail_kind=kind, duration_lo=np.full(n, 20, dtype=np.int64),
        duration_hi=np.full(n, 120, dtype=np.int64), timeout=200, step_reward=reward,
    )
