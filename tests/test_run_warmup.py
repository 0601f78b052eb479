"""Kernels are compiled once per machine, in the driver: after one warm-up the cache reads
as warm (no second notice), and a run's data do not depend on whether it warmed up."""

from __future__ import annotations

import importlib
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dftseq.record.reader import read_run
from dftseq.run import train
from dftseq.run import warmup as W
from dftseq.spec import load_task

SMALL = ["run.trials=3", "run.transitions=400", "run.checkpoint_every=100"]


def test_second_warm_up_finds_the_kernels_compiled() -> None:
    spec = load_task("pick_place", SMALL).spec
    W.warm_up(spec)  # compiles, or loads what an earlier test compiled
    assert not W.is_cold("transition")
    heard: list[float | None] = []
    assert W.warm_up(spec, heard.append) is None and heard == []


# in a fresh process: warm up (argv[1] == "warm"), or run a short physics episode the way a
# worker does and print which dftseq kernels it compiled and which it loaded from the cache
_PHYSICS = """
import json, sys
import numpy as np
from numba.core.dispatcher import Dispatcher
from dftseq.spec import load_task
spec = load_task("pick_place_bullet", ["run.trials=3", "run.transitions=3"]).spec
if sys.argv[1] == "warm":
    from dftseq.run import warmup
    heard = []
    warmup.warm_up(spec, heard.append)
    print(json.dumps({"heard": [h is None for h in heard], "cold": warmup.is_cold("bullet")}))
    raise SystemExit
from dftseq.build import make_runner
from dftseq.run.block import checkpoint_step
runner = make_runner(spec, np.arange(1, 3, dtype=np.int64))  # a worker's share of trials
runner.advance(3)
checkpoint_step(runner)
runner.close()
out = {"compiled": [], "loaded": []}
for name, mod in list(sys.modules.items()):
    for key, obj in list(vars(mod).items()) if name.startswith("dftseq") else []:
        if isinstance(obj, Dispatcher) and obj.__module__ == name:
            out["compiled"] += [key] * sum(obj.stats.cache_misses.values())
            out["loaded"] += [key] * sum(obj.stats.cache_hits.values())
print(json.dumps(out))
"""


def _physics(mode: str, cache: Path) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    done = subprocess.run([sys.executable, "-c", _PHYSICS, mode], env=env, check=True,
                          capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_a_physics_warm_up_leaves_a_worker_nothing_to_compile(tmp_path: Path) -> None:
    pytest.importorskip("pybullet")
    cache = tmp_path / "numba"  # empty: a machine that never compiled
    cache.mkdir()
    assert _physics("warm", cache) == {"heard": [True, False], "cold": False}
    worker = _physics("run", cache)
    assert worker["compiled"] == []
    assert {"select", "observe", "trial_margins", "euler_into"} <= set(worker["loaded"])


def test_a_cold_stamp_makes_the_driver_compile_first_and_the_data_stay_the_same(
        tmp_path: Path) -> None:
    loaded = load_task("pick_place", SMALL)
    warm = train(loaded, tmp_path / "warm", handle_signals=False)
    stamps = W._stamps(importlib.import_module(W.ENTRY["transition"]), "transition")
    assert stamps is not None and stamps[1].is_file()
    stamps[1].unlink()  # as on a machine that never compiled: notice, compile, stamp
    heard: list[float | None] = []
    cold = train(loaded, tmp_path / "cold", handle_signals=False, compile_notice=heard.append)
    assert heard[0] is None and isinstance(heard[1], float) and len(heard) == 2
    assert stamps[1].is_file() and not W.is_cold("transition")
    a, b = read_run(warm.path), read_run(cold.path)
    np.testing.assert_array_equal(a.policy_correctness, b.policy_correctness)
    np.testing.assert_array_equal(a.final_values(), b.final_values())


def test_without_pybullet_a_physics_warm_up_leaves_the_error_to_the_run(
        monkeypatch: pytest.MonkeyPatch) -> None:
    spec = load_task("pick_place_bullet", ["run.trials=1"]).spec
    real = importlib.util.find_spec
    monkeypatch.setattr(W.importlib.util, "find_spec",
                        lambda name, *a: None if name == "pybullet" else real(name, *a))
    monkeypatch.setattr(W, "is_cold", lambda kind: True)  # would compile, were it there
    heard: list[float | None] = []
    assert W.kind_of(spec) == "bullet" and W.warm_up(spec, heard.append) is None
    assert heard == []


@pytest.mark.parametrize(("workers", "scheduler", "warmed"),
                         [(2, None, True), (1, None, False), (None, "tcp://h:1", False)])
def test_a_study_compiles_in_its_driver_before_the_local_workers_start(
        monkeypatch: pytest.MonkeyPatch, workers: int | None, scheduler: str | None,
        warmed: bool) -> None:
    from dftseq.study import execute

    calls: list[tuple[str, object]] = []

    class PoolOpened(Exception):
        pass

    def opened(n: int | None, sched: object) -> None:
        calls.append(("pool", n))
        raise PoolOpened

    monkeypatch.setattr(execute, "warm_kernels", lambda jobs: calls.append(("warm", len(jobs))))
    monkeypatch.setattr(execute, "open_executor", opened)
    monkeypatch.setattr(execute, "default_workers", lambda: 2)
    todo = [(None, "cell a"), (None, "cell b")]
    with pytest.raises(PoolOpened):
        execute._drive(todo, {}, workers, scheduler)  # type: ignore[arg-type]
    assert calls == ([("warm", 2)] if warmed else []) + [("pool", None if scheduler else
                                                         min(2, workers or 2))]
