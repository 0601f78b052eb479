"""The worker seam of :mod:`dftseq.run.block`: blocks of trials equal the whole batch."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
from conftest import TASKS

from dftseq.build import make_runner
from dftseq.learn.metrics import Checkpoint
from dftseq.run.block import checkpoint_step, concat_steps, run_block
from dftseq.spec import load_task


def test_two_blocks_joined_equal_one_batch_and_resume_from_their_state():
    spec = load_task(TASKS / "pick_place.yaml", ["run.trials=4"]).spec
    whole = make_runner(spec, np.arange(4))
    whole.advance(700)
    expected = checkpoint_step(whole)
    halves = [run_block(spec, ids, 300) for ids in (np.arange(2), np.arange(2, 4))]
    halves = [run_block(spec, h.trial_ids, 400, h.state) for h in halves]  # continue
    assert [h.transitions_done for h in halves] == [700, 700]
    joined = concat_steps([h.step for h in halves])
    for f in fields(Checkpoint):
        np.testing.assert_array_equal(getattr(joined.checkpoint, f.name),
                                      getattr(expected.checkpoint, f.name), err_msg=f.name)
    np.testing.assert_array_equal(joined.summary.discovery_transition,
                                  expected.summary.discovery_transition)
