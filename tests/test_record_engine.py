"""The recorder on the real transition-level engine: interrupt + resume with the event log
on gives the same data.h5 as an uninterrupted run; the event log is complete."""

from __future__ import annotations

import h5py
import numpy as np
from conftest import TASKS

from dftseq.record.reader import read_events, read_run
from dftseq.run import resume, train
from dftseq.spec import load_task

OVERRIDES = ["run.trials=4", "run.transitions=9000", "run.checkpoint_every=2000",
             "log.events=true"]


class StopAt:
    """Set once the (captured) runner has done at least ``n`` transitions."""

    def __init__(self, n: int):
        self.n, self.runner = n, None

    def is_set(self) -> bool:
        return self.runner is not None and self.runner.transitions_done >= self.n


def contents(path) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    with h5py.File(path / "data.h5", "r") as f:
        f.visititems(lambda k, o: out.__setitem__(k, o[()]) if isinstance(o, h5py.Dataset)
                     else None)
    return out


def test_interrupted_and_resumed_run_equals_the_uninterrupted_one(tmp_path, monkeypatch):
    from dftseq.build import make_runner
    from dftseq.run import driver

    loaded = load_task(TASKS / "pick_place.yaml", OVERRIDES)
    whole = train(loaded, tmp_path / "a", handle_signals=False)
    stop = StopAt(5000)

    def factory(spec, ids):
        stop.runner = make_runner(spec, ids)
        return stop.runner

    monkeypatch.setattr(driver, "TARGET_CALL_S", 0.0)  # one transition per call: the stop
    cut = train(loaded, tmp_path / "b", stop_event=stop, handle_signals=False,  # lands at 5000
                runner_factory=factory)
    assert cut.status == "interrupted"
    assert read_run(cut.path).manifest["progress"]["transitions_done"] == 4000
    assert read_run(cut.path).n_checkpoints == 3  # 0, 2000, 4000
    monkeypatch.undo()
    done = resume(cut.path, handle_signals=False)
    assert done.status == "completed"
    a, b = contents(whole.path), contents(done.path)
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert done.result == whole.result
    events = read_events(done.path)
    assert len(events) == 4 * 9000
    per_trial = np.sort(events[events["trial"] == 2]["transition"])
    np.testing.assert_array_equal(per_trial, np.arange(1, 9001))


def test_neural_agent_interrupt_and_resume_keep_fields_identical(tmp_path, monkeypatch):
    from dftseq.build import make_runner
    from dftseq.run import driver

    loaded = load_task(TASKS / "pick_place.yaml", ["agent=neural", "run.trials=2",
                                                   "run.transitions=600",
                                                   "run.checkpoint_every=200"])
    whole = train(loaded, tmp_path / "a", handle_signals=False)
    stop = StopAt(300)

    def factory(spec, ids):
        stop.runner = make_runner(spec, ids)
        return stop.runner

    monkeypatch.setattr(driver, "TARGET_CALL_S", 0.0)
    cut = train(loaded, tmp_path / "b", stop_event=stop, handle_signals=False,
                runner_factory=factory)
    monkeypatch.undo()
    assert cut.status == "interrupted"
    done = resume(cut.path, handle_signals=False)
    a, b = contents(whole.path), contents(done.path)
    assert any(k.startswith("fields/nodes/") for k in a) and "fields/timeline/behaviour" in a
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
