"""Known answers for :mod:`dftseq.run.warmup` without touching the machine's numba cache:
the stamps are files in a temporary directory, the runner of the warm-up a recorder."""

from __future__ import annotations

import hashlib
import importlib
import inspect
import types
from pathlib import Path

import numba
import numpy as np
import pytest

import dftseq.build
from dftseq.learn import _jitcache
from dftseq.run import warmup as W


def _spec(world="abstract", agent="tabular", trials=20, transitions=50):
    return types.SimpleNamespace(world=world, agent=agent,
                                 run=types.SimpleNamespace(trials=trials,
                                                           transitions=transitions))


def test_kind_of_and_the_tables():
    assert W.kind_of(_spec("bullet", "neural")) == "bullet"
    assert W.kind_of(_spec("abstract", "neural")) == "neural"
    assert W.kind_of(_spec("abstract", "tabular")) == "transition"
    assert W.ENTRY == {"transition": "dftseq.learn.batch", "neural": "dftseq.behavior.batched",
                       "bullet": "dftseq.learn.batch"}
    assert W.EXTRA_SOURCES == {"bullet": ("dftseq.dft.kernels",)}
    assert (W.WARM_TRIALS, W.WARM_TRANSITIONS, W.WARM_TRIALS_BULLET) == (9, 2, 2)


def test_stamps_sit_beside_numbas_cache():
    mod = importlib.import_module("dftseq.learn.batch")
    stamps = W._stamps(mod, "transition")
    assert stamps is not None
    sources, mine = stamps
    assert sources.name == _jitcache._STAMP and mine.name == "dftseq_compiled_transition"
    assert sources.parent == mine.parent
    assert W._stamps(mod, "bullet")[1].name == "dftseq_compiled_bullet"
    assert W._stamps(types.ModuleType("empty"), "transition") is None


def test_digest_reads_the_stripped_text(tmp_path):
    p = tmp_path / "d"
    p.write_text("  abc \n", encoding="utf-8")
    assert W._digest(p) == "abc"
    assert W._digest(tmp_path / "missing") is None


def test_expected_stamp_by_hand():
    assert W._expected("transition", "SRC") == f"SRC numba {numba.__version__}"
    kernels = Path(inspect.getfile(importlib.import_module("dftseq.dft.kernels"))).read_bytes()
    extra = hashlib.sha256(kernels).hexdigest()
    assert W._expected("bullet", "SRC") == f"SRC {extra} numba {numba.__version__}"


@pytest.fixture
def stamps(tmp_path, monkeypatch):
    pair = (tmp_path / "sources", tmp_path / "mine")
    asked = []

    def fake(module, kind):
        asked.append((module.__name__, kind))
        return pair

    monkeypatch.setattr(W, "_stamps", fake)
    return pair, asked


def test_cold_until_marked_warm(stamps):
    (sources, mine), asked = stamps
    assert W.is_cold("transition")  # no sources digest yet
    sources.write_text("DIGEST\n")
    assert W.is_cold("transition")  # no stamp of its own
    W._mark_warm("transition")
    assert mine.read_text() == W._expected("transition", "DIGEST") + "\n"
    assert not W.is_cold("transition")
    assert W.is_cold("bullet")  # another kind's stamp differs
    sources.write_text("EDITED")
    assert W.is_cold("transition")
    assert asked[0] == ("dftseq.learn.batch", "transition")
    assert ("dftseq.learn.batch", "bullet") in asked


def test_mark_warm_needs_the_sources_digest(stamps, monkeypatch):
    (sources, mine), _ = stamps
    W._mark_warm("neural")
    assert not mine.exists()
    monkeypatch.setattr(W, "_stamps", lambda m, k: None)
    W._mark_warm("neural")  # nothing to write to
    assert W.is_cold("neural")


def test_mark_warm_on_a_read_only_cache_is_quiet(stamps, monkeypatch):
    (sources, mine), _ = stamps
    sources.write_text("D")
    mine.mkdir()  # cannot be written as a file
    W._mark_warm("transition")
    assert mine.is_dir()


class Recorder:
    def __init__(self, spec, ids, log):
        self.ids, self.log = ids, log
        log.append(("make", ids.tolist(), ids.dtype))

    def advance(self, n):
        self.log.append(("advance", n, numba.get_num_threads()))

    def drain_events(self):
        self.log.append("drain")

    def snapshot(self):
        self.log.append("snapshot")

    def summary(self):
        self.log.append("summary")

    def state_dict(self):
        self.log.append("state")
        return {}

    def close(self):
        self.log.append("close")


@pytest.mark.parametrize(("spec", "ids", "n"), [
    (_spec(trials=20, transitions=50), list(range(9)), 2),
    (_spec(trials=3, transitions=1), [0, 1, 2], 1),
    (_spec("bullet", trials=20, transitions=50), [0, 1], 2),
    (_spec("bullet", trials=1, transitions=5), [0], 2),
])
def test_exercise_runs_a_few_trials_through_a_checkpoint(monkeypatch, spec, ids, n):
    log = []
    monkeypatch.setattr(dftseq.build, "make_runner", lambda s, i: Recorder(s, i, log))
    W._exercise(spec)
    assert log == [("make", ids, np.int64), ("advance", n, 1), "drain", "snapshot",
                   "summary", "state", "close"]


def test_exercise_closes_the_runner_on_failure(monkeypatch):
    log = []

    class Fails(Recorder):
        def advance(self, n):
            raise RuntimeError("boom")

    monkeypatch.setattr(dftseq.build, "make_runner", lambda s, i: Fails(s, i, log))
    with pytest.raises(RuntimeError):
        W._exercise(_spec())
    assert log[-1] == "close"

    class NoClose:
        def __init__(self, s, i):
            pass

        def advance(self, n):
            pass

        def snapshot(self):
            pass

        def summary(self):
            pass

        def state_dict(self):
            pass

    monkeypatch.setattr(dftseq.build, "make_runner", NoClose)
    W._exercise(_spec())  # a runner without close() is fine


def test_warm_up_compiles_only_when_cold_and_tells(monkeypatch):
    order = []
    monkeypatch.setattr(W, "is_cold", lambda kind: order.append(("cold?", kind)) or True)
    monkeypatch.setattr(W, "_exercise", lambda spec: order.append(("exercise", spec)))
    monkeypatch.setattr(W, "_mark_warm", lambda kind: order.append(("mark", kind)))
    spec = _spec(agent="neural")
    heard = []
    seconds = W.warm_up(spec, lambda s: heard.append(s) or order.append("notice"))
    assert isinstance(seconds, float) and seconds >= 0
    assert heard == [None, seconds]
    assert order == [("cold?", "neural"), "notice", ("exercise", spec), ("mark", "neural"),
                     "notice"]
    assert isinstance(W.warm_up(spec), float)  # no notice: fine
    monkeypatch.setattr(W, "is_cold", lambda kind: False)
    heard.clear()
    assert W.warm_up(spec, heard.append) is None and heard == []


def test_stamps_of_a_kernel_without_a_disk_cache_are_unknown():
    mod = types.ModuleType("nocache")
    mod.value = 3
    mod.kernel = numba.njit(cache=False)(lambda x: x)  # its cache has no directory
    assert W._stamps(mod, "transition") is None
    cached = types.ModuleType("cached")
    cached.first = 1
    cached.kernel = importlib.import_module("dftseq.learn.batch").__dict__[next(
        k for k, v in vars(importlib.import_module("dftseq.learn.batch")).items()
        if isinstance(v, numba.core.dispatcher.Dispatcher) and v._cache is not None)]
    assert W._stamps(cached, "neural")[1].name == "dftseq_compiled_neural"
