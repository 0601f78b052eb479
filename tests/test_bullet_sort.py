"""Bound behaviours in physics (issue 20, items 3 and 4): the 14 correct EBs of
sort_two_bullet deliver both blocks in order and pay the final reward; a block in the
container out of order ends the episode; the task file of docs/bullet.md's walkthrough trains."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from dftseq.bullet.runner import trial_seeds
from dftseq.bullet.world import BulletWorld
from dftseq.spec import load_task

ROOT = Path(__file__).resolve().parents[1]
SORT = ROOT / "tasks/sort_two_bullet.yaml"
EXAMPLE = ROOT / "docs/examples/sort_two_bins_bullet.yaml"


@pytest.mark.slow
def test_the_fourteen_correct_behaviours_deliver_yellow_then_red_with_the_final_reward():
    spec = load_task(SORT).spec
    _, ws, ns = trial_seeds(0, 0)
    w = BulletWorld(spec, ws, ns)
    try:
        progress, rewards, inside = 0, [], []
        for name in spec.sequence:
            b = spec.behaviours.index(name)
            a = w.attempt(b)
            assert a.success, f"{name} failed ({a.cause})"
            _, progress, r, terminal = w.task.outcome(b, a, progress)
            rewards.append(r)
            inside.append((w.scene.inside("yellow_block", "container"),
                           w.scene.inside("red_block", "container")))
            assert terminal == (name == spec.sequence[-1])
        assert inside[6] == (True, False)  # after the yellow block's open gripper: yellow only
        assert all(y and not r for y, r in inside[6:12])  # red is still on its way
        assert inside[-1] == (True, True)
        assert rewards == [0.0] + [1.0] * 12 + [spec.reward.final]  # shaping, then the final
    finally:
        w.close()


def test_a_block_in_the_container_out_of_order_ends_the_episode_unrewarded():
    spec = load_task(SORT).spec
    _, ws, ns = trial_seeds(0, 0)
    w = BulletWorld(spec, ws, ns)
    try:
        k = w.scene.layout.containers[0]
        w.sim.set_base_pose("red_block", (k[0], k[1], 0.03))  # red in before yellow
        b = spec.behaviours.index("open_gripper_red_block")
        a = w.attempt(b)
        assert a.success and not a.deposited and a.misplaced
        assert w.task.outcome(b, a, 0) == (b, 0, 0.0, True)
        assert w.task.resets_after(a, True)
    finally:
        w.close()


@pytest.mark.slow
def test_the_walkthrough_task_of_docs_bullet_md_trains_a_few_transitions(tmp_path):
    r = subprocess.run([sys.executable, "-m", "dftseq", "train", str(EXAMPLE), "--trials", "1",
                        "--transitions", "6", "--workers", "1", "--runs-dir", str(tmp_path),
                        "--progress-every", "0"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    run = Path(r.stdout.strip().splitlines()[-1])
    with h5py.File(run / "data.h5", "r") as f:
        names = [n.decode() if isinstance(n, bytes) else str(n)
                 for n in f.attrs["behaviour_names"]]
        assert names == load_task(EXAMPLE).spec.behaviours
        assert int(np.asarray(f["checkpoint"])[-1]) == 6  # the last checkpoint: transition 6


def test_the_walkthrough_shows_the_committed_file():
    """Every YAML block of the walkthrough section is a piece of the committed example."""
    doc = (ROOT / "docs/bullet.md").read_text(encoding="utf-8")
    section = doc.split("## Writing your own task", 1)[1].split("\n## ", 1)[0]
    blocks = [b.split("```", 1)[0] for b in section.split("```yaml\n")[1:]]
    text = EXAMPLE.read_text(encoding="utf-8")
    assert len(blocks) >= 4 and all(b in text for b in blocks)
    assert "docs/examples/sort_two_bins_bullet.yaml" in section


def test_evaluate_counts_an_out_of_order_end_as_no_deposit(monkeypatch):
    from dftseq.bullet import world as bw
    from dftseq.bullet.attempt import Attempt
    from dftseq.bullet.evaluate import Scripted, run_episode

    spec = load_task(SORT).spec
    seq = [spec.behaviours.index(b) for b in spec.sequence]

    class Stub:  # every attempt succeeds; open gripper (yellow) leaves a block out of order
        def __init__(self, *_: object) -> None:
            self.observers: list = []
            self.ticks = 0

        def attempt(self, b: int) -> Attempt:
            self.ticks += 10
            return Attempt(b, True, False, 10, misplaced=b == seq[6])

        def reset(self) -> None:
            pass

        def close(self) -> None:
            pass

    monkeypatch.setattr(bw, "BulletWorld", Stub)
    ep = run_episode(spec, Scripted(seq), 0, np.random.SeedSequence(1), ())
    assert ep.transitions == 7 and not ep.deposited and ep.failures == 0


def test_a_named_scene_builds_floor_and_region_blocks_and_draws_regions_from_the_seed():
    from dftseq.bullet.scene import Scene
    from dftseq.bullet.sim import Sim
    from dftseq.spec.bullet_section import BulletSection

    cfg = BulletSection.model_validate({"scene": {
        "blocks": {"r": {"colour": "red", "region": {"x": [0.5, 0.9], "y": [1.0, 1.2]}},
                   "y": {"colour": "yellow", "position": [1.0, -0.5], "on": "floor",
                         "size": 0.03}},
        "containers": {"a": {"colour": "green", "position": [0, -1]},
                       "b": {"colour": "cyan", "position": [1, -1]}}, "obstacles": []}})
    sim = Sim()
    try:
        sc = Scene(sim, cfg)
        assert sc.blocks["y"].support == "floor" and "r_pedestal" in sim.bodies
        assert "y_pedestal" not in sim.bodies and list(sc.containers) == ["a", "b"]
        sites = []
        for seed in range(3):
            lay = sc.reset(np.random.default_rng(seed))
            sim.step(10)
            x, y = lay.blocks[0]
            assert 0.5 <= x <= 0.9 and 1.0 <= y <= 1.2
            sites.append((x, y))
            assert sc.position("y")[2] == pytest.approx(0.015, abs=2e-3)  # on the floor
            k = lay.containers[1]
            sim.set_base_pose("y", (k[0], k[1], 0.03))
            sim.step(10)
            assert sc.inside("y", "b") and not sc.inside("y", "a")
        assert len(set(sites)) == 3  # a fresh site from each seed
    finally:
        sim.close()
