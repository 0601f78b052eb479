"""Known answers for the physics task's rules (``dftseq.bullet.task.Task``) on hand-made
scenes and attempts: the goal's order, the rewards and the episode ends, branch by branch."""

from __future__ import annotations

from pathlib import Path

import pytest

from dftseq.bullet.attempt import Attempt
from dftseq.bullet.task import Task
from dftseq.bullet.world import KNOWN
from dftseq.spec import load_task
from dftseq.spec.model import TaskSpec

ROOT = Path(__file__).resolve().parents[1]
SEQ = list(KNOWN)


class Scene:
    """Blocks in containers, as listed."""

    def __init__(self, *inside: tuple[str, str], target: bool = False) -> None:
        self.pairs = set(inside)
        self.target = target

    def inside(self, block: str, container: str) -> bool:
        return (block, container) in self.pairs

    def target_in_container(self) -> bool:
        return self.target


@pytest.fixture(scope="module")
def sort_task() -> Task:
    return Task(load_task(ROOT / "tasks/sort_two_bullet.yaml").spec)


def test_sort_two_names_its_deliveries_blocks_and_container(sort_task):
    assert sort_task.deliveries == (("yellow_block", "container"), ("red_block", "container"))
    assert set(sort_task.blocks) >= {"yellow_block", "red_block"}
    assert sort_task.containers == ("container",) or list(sort_task.containers) == ["container"]


@pytest.mark.parametrize(("inside", "misplaced", "deposited"), [
    ((), False, False),
    ((("yellow_block", "container"),), False, False),  # the first delivery: in order
    ((("red_block", "container"),), True, False),  # red before yellow: out of order
    ((("yellow_block", "container"), ("red_block", "container")), False, True),
])
def test_misplaced_and_deposited_follow_the_goals_order(sort_task, inside, misplaced,
                                                        deposited):
    scene = Scene(*inside)
    assert sort_task.misplaced(scene) is misplaced
    assert sort_task.deposited(scene) is deposited


def test_a_block_outside_the_goal_is_misplaced(sort_task):
    others = [b for b in sort_task.blocks if b not in ("yellow_block", "red_block")]
    if not others:
        pytest.fail("sort_two_bullet should have a block that is not in the goal")
    assert sort_task.misplaced(Scene((others[0], "container")))
    assert sort_task.misplaced(Scene(("yellow_block", "container"), (others[0], "container")))


def test_without_deliveries_the_goal_is_the_target_and_nothing_is_misplaced():
    task = Task(TaskSpec(name="t", world="bullet", behaviours=SEQ, sequence=SEQ))
    assert task.deliveries == ()
    assert not task.misplaced(Scene(("block_0", "container"), target=True))
    assert task.deposited(Scene(target=True)) and not task.deposited(Scene(("a", "b")))


def _task(**kw) -> Task:
    return Task(TaskSpec(name="t", world="bullet", behaviours=SEQ, sequence=SEQ,
                         reward={"final": 40.0, "shaping": {"enabled": True, "step": 3.0}},
                         **kw))


def test_outcome_branch_by_branch():
    task = _task()
    n = len(SEQ)
    ok = Attempt(0, True, False, 5)
    # a failure: the failure state, progress 0, no reward
    assert task.outcome(2, Attempt(2, False, False, 200, cause="timer"), 2) == (n, 0, 0.0,
                                                                              False)
    # the sequence's next EB: shaping for the step reached
    assert task.outcome(0, ok, 0) == (0, 1, 0.0, False)  # the first step pays no shaping
    assert task.outcome(1, Attempt(1, True, False, 5), 1) == (1, 2, 3.0, False)
    # an EB out of order: progress back to 0, no reward, not terminal
    assert task.outcome(4, Attempt(4, True, False, 5), 1) == (4, 0, 0.0, False)
    # the whole sequence but the goal not reached: no reward, not terminal, progress 0
    last = n - 1
    assert task.outcome(last, Attempt(last, True, False, 5), last) == (last, 0, 0.0, False)
    # the deposit completing the sequence: the final reward, terminal
    dep = Attempt(last, True, False, 5, deposited=True)
    assert task.outcome(last, dep, last) == (last, 0, 40.0, True)
    # a deposit after a detour (sequence not complete): terminal, unrewarded
    assert task.outcome(last, dep, 2) == (last, 0, 0.0, True)
    # a misplaced block: terminal, unrewarded
    mis = Attempt(last, True, False, 5, misplaced=True)
    assert task.outcome(last, mis, last - 0) == (last, 0, 0.0, True)
    mis_mid = Attempt(3, True, False, 5, misplaced=True)
    assert task.outcome(3, mis_mid, 3) == (3, 0, 0.0, True)


def test_every_deposit_is_rewarded_when_the_sequence_is_not_required():
    task = _task(bullet={"reward_requires_sequence": False})
    last = len(SEQ) - 1
    dep = Attempt(last, True, False, 5, deposited=True)
    assert task.outcome(last, dep, 2) == (last, 0, 40.0, True)


def test_truncated_and_resets_after_each_case():
    ends = _task(failure={"ends_episode": True})
    keeps = _task()
    ok, failed = Attempt(0, True, False, 5), Attempt(0, False, False, 5, cause="timer")
    assert ends.truncated(failed) and not ends.truncated(ok)
    assert not keeps.truncated(failed) and not keeps.truncated(ok)
    for reset in ("scene", "robot", "none"):
        t = _task(bullet={"reset": reset})
        assert t.reset_after(failed, terminal=False) == reset
        assert t.reset_after(ok, terminal=False) == "none"
        assert t.reset_after(ok, terminal=True) == "scene"
        assert t.reset_after(failed, terminal=True) == "scene"
        assert t.resets_after(failed, terminal=False) is (reset != "none")
        assert t.resets_after(ok, terminal=True) is True
        assert t.resets_after(ok, terminal=False) is False


def test_a_later_delivery_done_before_an_earlier_one_is_misplaced():
    from types import SimpleNamespace

    task = SimpleNamespace(deliveries=(("a", "c"), ("b", "c"), ("d", "c")),
                           blocks=("a", "b", "d"), containers=("c",))
    assert Task.misplaced(task, Scene(("a", "c"), ("d", "c")))  # d before b
    assert not Task.misplaced(task, Scene(("a", "c"), ("b", "c"), ("d", "c")))
    assert not Task.misplaced(task, Scene(("a", "c"), ("b", "c")))
