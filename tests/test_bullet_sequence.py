"""The correct sequence executed by the EBs deposits the target; the demo replays a policy."""

from __future__ import annotations

import numpy as np
import pytest

from dftseq.bullet.runner import trial_seeds
from dftseq.bullet.world import KNOWN, BulletWorld
from dftseq.spec.model import TaskSpec

SEQ = list(KNOWN)
ROOT_TASK = "tasks/pick_place_bullet.yaml"


def correct_values(n: int = len(SEQ)) -> np.ndarray:
    """A T table whose greedy choice follows the sequence from the failure state."""
    v = np.zeros((n + 1, n + 1))
    v[n, 0] = 1.0
    for k in range(n - 1):
        v[k, k + 1] = 1.0
    return v


@pytest.mark.slow
def test_correct_sequence_deposits_in_at_least_9_of_10_random_layouts():
    spec = TaskSpec(name="t", world="bullet", behaviours=SEQ, sequence=SEQ,
                    bullet={"randomise": True})
    deposited, layouts = 0, []
    for seed in range(10):
        _, ws, ns = trial_seeds(100 + seed, 0)
        w = BulletWorld(spec, ws, ns)
        layouts.append(w.scene.layout.blocks[w.scene.target_index].copy())
        for b in range(len(SEQ)):
            a = w.attempt(b)
            if not a.success:
                break
        deposited += int(a.success and a.deposited and w.scene.target_in_container())
        w.close()
    assert np.ptp(np.array(layouts), axis=0).min() > 0.05  # the layouts really differ
    assert deposited >= 9


@pytest.mark.slow
def test_demo_replays_the_learned_policy(tmp_path):
    import h5py

    from dftseq import run as orchestration
    from dftseq.bullet import demo
    from dftseq.bullet.runner import BulletRunner
    from dftseq.spec import load_task

    loaded = load_task(ROOT_TASK, ["run.transitions=1", "run.checkpoint_every=1",
                                   "exploration.epsilon0=0.0"])
    outcome = orchestration.train(
        loaded, tmp_path, handle_signals=False,
        runner_factory=lambda spec, ids: BulletRunner(spec, ids, init_values=correct_values()))
    gif = demo(outcome.path)
    assert gif.is_file() and gif.stat().st_size > 10_000
    assert (outcome.path / "demo_timeline.png").is_file()
    assert (outcome.path / "demo_frame.png").is_file()
    with h5py.File(outcome.path / "data.h5", "r") as f:
        g = f["demo"]
        g_time = g["time"].shape[0]
        assert g["fields/percept"].shape[1:] == (24, 80)
        assert g["timeline/behaviour"][()].tolist()[-len(SEQ):] == list(range(len(SEQ)))
        assert g["timeline/outcome"][()][-1] == 0
    xr = pytest.importorskip("xarray")  # in the test extra: never skipped there
    tree = xr.open_datatree(outcome.path / "data.h5", engine="h5netcdf")  # the whole file,
    assert tree["demo"].dataset.sizes["time"] == g_time  # the demo's own time beside the run's
