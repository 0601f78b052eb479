"""A run's trials split into blocks on worker processes or a Dask cluster.

:class:`BlockRunner` is a Runner (the protocol :class:`~dftseq.run.driver.Driver` drives) whose
trials live elsewhere: the trial ids are cut into contiguous blocks, each block's runner is
built once inside one worker (a one-process pool of :func:`dftseq.run.executors.local_executor`,
or one Dask worker through ``client.get_executor(workers=[address])``; both are
``concurrent.futures`` executors) and kept there between calls, since a physics trial's
simulator state cannot travel. Every ``advance(n)`` advances all blocks by ``n`` transitions
in parallel; at a checkpoint each block also returns its metrics, logs and resume state, which
are joined in trial order. Trial *i* is seeded from ``SeedSequence(root, spawn_key=(i,))``
whatever its block, so ``data.h5`` and the resume point are the same for any number of
workers; logs are put in a canonical order (trial, then time) so that holds for them too.

Failures: a worker that dies (or a Dask worker that leaves the cluster) fails its block with
a message naming the block's trials; the driver then marks the run failed, keeping every
checkpoint written so far. Local workers die with the driver
(:func:`dftseq.run.hygiene.die_with_parent`, run by the sweep's local pools at start-up), so
a killed driver leaves no processes behind.
"""

from __future__ import annotations

import concurrent.futures as cf
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager, suppress
from dataclasses import dataclass
from typing import Any

import numpy as np

from dftseq.errors import UserError
from dftseq.learn.metrics import Checkpoint, TrialSummary
from dftseq.run.block import BlockStep, checkpoint_step, concat_steps, join_events
from dftseq.run.cluster import SchedulerLike

POLL_S = 1.0  # how often a wait for a block checks that its worker is still there

# ------------------------------------------------------------------------- worker side
_RUNNERS: dict[str, Any] = {}  # this worker process's block runners, by block key


@dataclass(frozen=True)
class BlockCall:
    """One request to a block: build it (first call), advance, maybe checkpoint, close."""

    key: str
    trial_ids: np.ndarray
    n: int
    checkpoint: bool
    spec: Any | None = None  # first call only
    state: dict[str, np.ndarray] | None = None  # first call of a resumed run
    close: bool = False


@dataclass(frozen=True)
class BlockReply:
    transitions_done: int
    time_steps: int  # simulated time steps of the block's trials, summed
    step: BlockStep | None  # at a checkpoint
    state: dict[str, np.ndarray] | None  # at a checkpoint
    cpu_s: float = 0.0  # CPU time of the worker process so far (for benchmarks)


def block_call(call: BlockCall) -> BlockReply:
    """What a worker runs for one block (see :class:`BlockCall`); one core per block."""
    from dftseq.run.executors import one_thread

    runner = _RUNNERS.get(call.key)
    if runner is None:
        if call.spec is None:
            raise RuntimeError(f"block {call.key}: its runner is gone from this worker "
                               "(was the worker restarted?)")
        from dftseq.build import make_runner

        runner = make_runner(call.spec, np.asarray(call.trial_ids, dtype=np.int64))
        if call.state is not None:
            runner.load_state_dict(call.state)
        _RUNNERS[call.key] = runner
    try:
        with one_thread():
            if call.n > 0:
                runner.advance(int(call.n))
        step = checkpoint_step(runner) if call.checkpoint else None
        ticks = step.checkpoint.time_steps if step else runner.snapshot().time_steps
        state = runner.state_dict() if call.checkpoint else None
        return BlockReply(int(runner.transitions_done), int(np.sum(ticks)), step, state,
                          time.process_time())
    finally:
        if call.close:
            _RUNNERS.pop(call.key, None)
            close = getattr(runner, "close", None)
            if close is not None:
                close()


# ------------------------------------------------------------------------- driver side
@dataclass
class Block:
    """A block of trials and where it runs."""

    index: int
    trial_ids: np.ndarray
    executor: cf.Executor
    where: str  # for messages: "worker process 2", "Dask worker tcp://..."
    alive: Callable[[], bool]


class BlockRunner:
    """The Runner protocol over blocks of trials on workers (module docstring)."""

    def __init__(self, spec: Any, trial_ids: np.ndarray, blocks: list[Block]) -> None:
        self.spec = spec
        self.trial_ids = np.asarray(trial_ids, dtype=np.int64)
        self.n_trials = int(self.trial_ids.size)
        self.blocks = blocks
        self.every = int(spec.run.checkpoint_every)
        self.total = int(spec.run.transitions)
        self._key = uuid.uuid4().hex
        self._done = 0
        self._started = False
        self._start_states: list[dict[str, np.ndarray] | None] = [None] * len(blocks)
        self._steps: list[BlockStep] | None = None  # at transition self._step_at
        self._step_at = -1
        self._states: list[dict[str, np.ndarray]] | None = None
        self._field_logs: list[Any] = []
        self._events: list[Any] = []
        self.time_steps_done = 0
        self.worker_cpu_s = 0.0  # CPU seconds of the blocks' worker processes so far

    @property
    def transitions_done(self) -> int:
        return self._done

    # ---- running ---------------------------------------------------------------------
    def advance(self, n: int) -> None:
        if n < 0:
            raise ValueError("n must be >= 0")
        end = self._done + n
        self._call(n, checkpoint=end % self.every == 0 or end == self.total)

    def _call(self, n: int, checkpoint: bool, close: bool = False) -> None:
        calls = [BlockCall(f"{self._key}-{b.index}", b.trial_ids, n, checkpoint,
                           None if self._started else self.spec,
                           None if self._started else self._start_states[b.index], close)
                 for b in self.blocks]
        futures = [self._submit(b, c) for b, c in zip(self.blocks, calls, strict=True)]
        replies = [self._result(b, f) for b, f in zip(self.blocks, futures, strict=True)]
        self._started = True
        self._done = replies[0].transitions_done
        self.time_steps_done = sum(r.time_steps for r in replies)
        self.worker_cpu_s = sum(r.cpu_s for r in replies)
        if checkpoint:
            self._steps = [r.step for r in replies]
            self._states = [r.state for r in replies]
            self._step_at = self._done
            for s in self._steps:
                if s.field_log is not None:
                    self._field_logs.append(s.field_log)
                if s.events is not None:
                    self._events.append(s.events)

    @staticmethod
    def _what(block: Block) -> str:
        first, last = int(block.trial_ids[0]), int(block.trial_ids[-1])
        return f"block {block.index} (trials {first}..{last}) on {block.where}"

    def _submit(self, block: Block, call: BlockCall) -> cf.Future:
        """Send one call to the block's worker; a clear error if the worker already died
        (a pool whose process was killed between two calls refuses the submission)."""
        try:
            return block.executor.submit(block_call, call)
        except cf.process.BrokenProcessPool as exc:
            raise RuntimeError(f"{self._what(block)}: the worker process died ({exc})") from None

    def _result(self, block: Block, future: cf.Future) -> BlockReply:
        """The block's reply; a clear error if its worker died or left."""
        what = self._what(block)
        while True:
            done, _ = cf.wait([future], timeout=POLL_S)
            if done:
                break
            if not block.alive():
                future.cancel()
                raise RuntimeError(f"{what}: the worker is gone")
        try:
            return future.result()
        except cf.process.BrokenProcessPool as exc:
            raise RuntimeError(f"{what}: the worker process died ({exc})") from None
        except cf.CancelledError:
            raise RuntimeError(f"{what}: cancelled") from None

    def _ensure_checkpoint(self) -> None:
        if self._step_at != self._done:
            self._call(0, checkpoint=True)

    # ---- metrics and logs ------------------------------------------------------------
    def snapshot(self) -> Checkpoint:
        self._ensure_checkpoint()
        return concat_steps(self._steps).checkpoint

    def summary(self) -> TrialSummary:
        self._ensure_checkpoint()
        return concat_steps(self._steps).summary

    def drain_field_log(self) -> Any | None:
        self._ensure_checkpoint()
        logs, self._field_logs = self._field_logs, []
        return join_field_logs(logs) if logs else None

    def drain_events(self) -> Any | None:
        self._ensure_checkpoint()
        events, self._events = self._events, []
        return join_events(events) if events else None

    # ---- persistence -----------------------------------------------------------------
    def state_dict(self) -> dict[str, np.ndarray]:
        self._ensure_checkpoint()
        return join_states(self._states, self.n_trials)

    def load_state_dict(self, d: dict[str, np.ndarray]) -> None:
        if self._started:
            raise RuntimeError("load_state_dict must come before the first advance")
        ids = np.asarray(d["trial_ids"])
        if not np.array_equal(ids, self.trial_ids):
            raise ValueError("state_dict belongs to other trial ids")
        self._start_states = [split_state(d, self.n_trials, _rows(self.trial_ids, b.trial_ids))
                              for b in self.blocks]
        self._call(0, checkpoint=True)  # builds the blocks from their states

    def close(self) -> None:
        """Free the blocks' runners on their workers (best effort)."""
        if self._started:
            with suppress(Exception):  # a failed run's workers may be gone already
                self._call(0, checkpoint=False, close=True)


def _rows(all_ids: np.ndarray, ids: np.ndarray) -> slice:
    start = int(np.searchsorted(all_ids, ids[0]))
    return slice(start, start + ids.size)


def split_state(d: dict[str, np.ndarray], n_trials: int, rows: slice) -> dict[str, np.ndarray]:
    """A block's rows of a trial-stacked resume state (scalars are shared)."""
    out = {}
    for k, v in d.items():
        v = np.asarray(v)
        if v.ndim == 0:
            out[k] = v
        elif v.shape[0] != n_trials:
            raise ValueError(f"resume state {k!r} has {v.shape[0]} rows for {n_trials} trials")
        else:
            out[k] = v[rows].copy()
    return out


def join_states(states: list[dict[str, np.ndarray]], n_trials: int) -> dict[str, np.ndarray]:
    """Inverse of :func:`split_state` over blocks in trial order."""
    out = {}
    for k, v in states[0].items():
        v = np.asarray(v)
        out[k] = v.copy() if v.ndim == 0 else np.concatenate([s[k] for s in states])
    return out


def join_field_logs(logs: list[Any]) -> Any:
    """Field logs of blocks and calls in one, rows ordered by (trial, time) and timeline rows
    by (trial, transition): the order does not depend on the split or the call sizes."""
    from dftseq.behavior.fieldlog import FieldLog

    first = logs[0]
    time_ = np.concatenate([lg.time for lg in logs])
    trial = np.concatenate([lg.trial for lg in logs])
    order = np.lexsort((time_, trial))
    nodes = {k: np.concatenate([lg.nodes[k] for lg in logs])[order] for k in first.nodes}
    fields = {k: np.concatenate([lg.fields[k] for lg in logs])[order] for k in first.fields}
    tl = {k: np.concatenate([lg.timeline[k] for lg in logs]) for k in first.timeline}
    tl_order = (np.lexsort((tl["transition"], tl["trial"])) if tl and len(tl["trial"])
                else slice(None))
    return FieldLog(time=time_[order], trial=trial[order], nodes=nodes, fields=fields,
                    timeline={k: v[tl_order] for k, v in tl.items()},
                    behaviours=first.behaviours, states=first.states,
                    decimation=first.decimation)


# ------------------------------------------------------------------------- executors
def split_trials(trial_ids: np.ndarray, n_blocks: int) -> list[np.ndarray]:
    """Contiguous, nearly equal blocks (no empty ones)."""
    k = max(1, min(int(n_blocks), int(trial_ids.size)))
    return [b for b in np.array_split(np.asarray(trial_ids, dtype=np.int64), k) if b.size]


class BlockRunners:
    """A runner factory (for ``runner_factory=`` of :func:`dftseq.run.train` and
    :func:`~dftseq.run.resume`) that remembers what it made."""

    def __init__(self, make: Callable[[Any, np.ndarray], BlockRunner]) -> None:
        self._make = make
        self.runners: list[BlockRunner] = []

    def __call__(self, spec: Any, trial_ids: np.ndarray) -> BlockRunner:
        runner = self._make(spec, trial_ids)
        self.runners.append(runner)
        return runner

    @property
    def time_steps_done(self) -> int | None:
        """Simulated time steps of all trials so far (None before a runner exists)."""
        return self.runners[-1].time_steps_done if self.runners else None


@contextmanager
def block_runners(workers: int | None = None, scheduler: SchedulerLike | None = None
                  ) -> Iterator[BlockRunners]:
    """A runner factory whose runners put their trials on ``workers`` local processes
    (default: all cores) or on the Dask cluster at ``scheduler`` (default: one block per
    Dask worker); every worker process ends when the context does."""
    from dftseq.run import executors

    if workers is not None and workers < 1:
        raise UserError(f"--workers must be at least 1, got {workers}")
    with ExitStack() as stack:
        client = (stack.enter_context(executors.dask_client(scheduler))
                  if scheduler is not None else None)

        def make(spec: Any, trial_ids: np.ndarray) -> BlockRunner:
            if client is not None:
                blocks = _dask_blocks(client, trial_ids, workers)
            else:
                n = executors.default_workers() if workers is None else workers
                blocks = [_local_block(stack, i, ids)
                          for i, ids in enumerate(split_trials(trial_ids, n))]
            return BlockRunner(spec, trial_ids, blocks)

        factory = BlockRunners(make)
        try:
            yield factory
        finally:
            for r in factory.runners:
                r.close()


def _local_block(stack: ExitStack, i: int, ids: np.ndarray) -> Block:
    from dftseq.run import executors

    w = stack.enter_context(executors.local_executor(1))
    pool = w.executor

    def alive() -> bool:  # a dead process breaks the pool; result() then says so
        return True

    return Block(i, ids, pool, f"worker process {i}", alive)


def _dask_blocks(client: Any, trial_ids: np.ndarray, workers: int | None) -> list[Block]:
    addresses = sorted(client.scheduler_info()["workers"])
    if not addresses:
        raise UserError("the Dask cluster has no workers", hint="start some with "
                        "`dask worker tcp://HOST:8786`")
    n = len(addresses) if workers is None else min(workers, len(addresses))
    blocks = []
    for i, ids in enumerate(split_trials(trial_ids, n)):
        addr = addresses[i % len(addresses)]
        ex = client.get_executor(workers=[addr], allow_other_workers=False, pure=False)

        def alive(addr: str = addr) -> bool:
            return addr in client.scheduler_info()["workers"]

        blocks.append(Block(i, ids, ex, f"Dask worker {addr}", alive))
    return blocks
