"""A block on the floor (issue 19 item 1): located from whole views only, and grasped there."""

from __future__ import annotations

import numpy as np
import pytest

from dftseq.bullet.localise import cut_by_bottom_edge


def test_a_mask_touching_the_bottom_row_is_a_truncated_view():
    mask = np.zeros((60, 80), dtype=bool)
    assert not cut_by_bottom_edge(mask)
    mask[40:59, 30:35] = True  # whole, one row above the edge
    assert not cut_by_bottom_edge(mask)
    mask[59, 33] = True
    assert cut_by_bottom_edge(mask)
    mask[:] = False
    mask[0, :] = True  # the top edge is not the one the approach runs into
    assert not cut_by_bottom_edge(mask)


@pytest.mark.slow
def test_a_block_on_the_floor_is_located_from_whole_views_and_grasped():
    pytest.importorskip("pybullet")
    from dftseq.bullet.runner import trial_seeds
    from dftseq.bullet.world import KNOWN, BulletWorld
    from dftseq.spec.model import TaskSpec

    seq = list(KNOWN)
    spec = TaskSpec(name="floor", world="bullet", behaviours=seq, sequence=seq,
                    bullet={"randomise": False, "scene": {"blocks": {"yellow_block": {
                        "colour": "yellow", "position": [1.2, 0.3], "on": "floor"}}}})
    world = BulletWorld(spec, *trial_seeds(0, 0)[1:])
    try:
        block = next(n for n in world.sim.bodies if "block" in n)
        estimates = []
        world.observers.append(lambda w: estimates.append(w.target_estimate.copy()) if (
            w.active == "approach_target" and w.target_estimate is not None) else None)
        for b in range(5):  # search, approach, orient, reach, close
            a = world.attempt(b)
            assert a.success, (seq[b], a.cause)
        truth = world.sim.base_position(block)  # ground truth: for the test only
        est = world.target_estimate
        assert np.hypot(*(est[:2] - truth[:2])) < 0.005  # the fingers' 5 mm of play
        seen = np.array(estimates)  # while the approach brings the block to the image's edge:
        # 1.4 cm of spread as it turns to the block; the truncated views moved it 4.4 cm
        assert len(seen) > 30 and np.ptp(seen[:, :2], axis=0).max() < 0.02
        assert np.all(world.grip_forces > world.cfg.motion.grip_threshold)
    finally:
        world.close()
