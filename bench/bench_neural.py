"""Batched neural agent speed: transitions/s of pick_place_neural (node-only), 100 trials.

Prints ONE JSON line. Targets (issue 10): >= 60,000 transitions/s for 100 trials on the
2 cores; a 100-trial ``dftseq train`` driver under 1 GiB resident. Also: CPU ns per node
update (CPU time of the kernel / (time steps x nodes)) beside the cost of what every node
update must compute: one logistic sigmoid and one Box-Muller normal, both as the kernel
computes them (branch-free, vectorised: ``fast_sigmoid_ns``, ``fast_normal_ns``) and as
libm-based scalar code (``sigmoid_eval_ns``, ``box_muller_normal_ns``: the arithmetic of
the kernel before the SIMD rewrite), and the per-trial reference for comparison. Rates are
given per wall second (the machine is shared: measured under load) and per CPU second of
this process (all threads); NUMBA_NUM_THREADS=1 gives per-core figures.

Two readings of the 60,000/s target are printed. ``batched_transitions_per_s`` is the
in-process runner (numba threads) over ``--transitions`` transitions from the start of
learning, where most attempts end by the 200-step timer (the slowest phase: ~192 time
steps per transition). ``run_transitions_per_s`` is a whole ``dftseq train`` of 100 trials
x 20,000 transitions (trials on all cores, HDF5 checkpoints included), the issue's "100 x
20,000 transitions take <= 35 s"; later transitions are faster (learned sequences end in
their CoS after 20-120 steps). ``meets_targets`` needs the run's rate, the 35 s, and the
driver's memory.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

from dftseq import build
from dftseq.behavior.batched import BatchedNeuralRunner
from dftseq.behavior.neural_agent import C_TICKS, NeuralRunner
from dftseq.dft.fastmath import logistic
from dftseq.dft.noise import PER_ROUND, fill_normals, seed_lanes
from dftseq.dft.sigmoid import sigmoid_scalar
from dftseq.learn.rng import uniform
from dftseq.spec import load_task

ROOT = Path(__file__).resolve().parents[1]
TASK = ROOT / "tasks" / "pick_place_neural.yaml"


def _runner(cls, trials: int):
    spec = load_task(TASK).spec
    world, params = build.world_model(spec), build.learner_params(spec)
    return cls(world, params, 0, np.arange(trials), spec.neural, total_transitions=None)


def agent_rate(cls, trials: int, transitions: int) -> dict[str, float]:
    """Transitions/s (wall, CPU) and CPU ns per time step and per node update."""
    r = _runner(cls, trials)
    r.advance(5)  # compile (cached) and leave the start
    ticks0 = r.counters[:, C_TICKS].sum()
    w, c = time.perf_counter(), time.process_time()
    r.advance(transitions)
    wall, cpu = time.perf_counter() - w, time.process_time() - c
    ticks = float(r.counters[:, C_TICKS].sum() - ticks0)
    n = trials * transitions
    nodes = len(r.node_names)
    return {"transitions_per_s": n / wall, "transitions_per_cpu_s": n / cpu,
            "time_steps_per_transition": ticks / n, "cpu_ns_per_time_step": cpu / ticks * 1e9,
            "cpu_ns_per_node_update": cpu / (ticks * nodes) * 1e9, "nodes": nodes}


@numba.njit(cache=True)
def _sigmoids(u: np.ndarray, reps: int) -> float:
    s = 0.0
    for k in range(reps):
        for i in range(u.shape[0]):
            s += sigmoid_scalar(u[i] + k * 1e-9, 0, 4.0, 0.0)
    return s


@numba.njit(cache=True)
def _box_muller(rng: np.ndarray, pairs: int) -> float:
    s = 0.0
    for _ in range(pairs):
        u1 = 1.0 - uniform(rng)
        u2 = uniform(rng)
        r = np.sqrt(-2.0 * np.log(u1))
        s += r * np.cos(2.0 * np.pi * u2) + r * np.sin(2.0 * np.pi * u2)
    return s


@numba.njit(cache=True, error_model="numpy")
def _fast_sigmoids(u: np.ndarray, out: np.ndarray, reps: int) -> float:
    s = 0.0
    for k in range(reps):
        for i in range(u.shape[0]):
            out[i] = logistic(4.0 * (u[i] + k * 1e-9))
        s += out[k % u.shape[0]]
    return s


@numba.njit(cache=True, error_model="numpy")
def _fast_normals(lanes: np.ndarray, z: np.ndarray, reps: int) -> float:
    s = 0.0
    for k in range(reps):
        fill_normals(lanes, z)  # one time step's buffer: 2 rounds, as the kernel draws
        s += z[k % z.shape[0]]
    return s


def _cpu_ns(f, n: int) -> float:
    c = time.process_time()
    f()
    return (time.process_time() - c) / n * 1e9


def primitive_costs() -> dict[str, float]:
    """CPU ns of one logistic sigmoid and one normal: libm-based scalar code (exp; Box-Muller
    with log, sqrt, cos, sin: half a pair) and the kernel's branch-free vectorised ones."""
    u = np.random.default_rng(0).normal(0.0, 4.0, 64)
    rng = np.array([1, 2, 3, 4], dtype=np.uint64)
    out, lanes, z = np.zeros_like(u), seed_lanes(0, 0), np.zeros(2 * PER_ROUND)
    _sigmoids(u, 2)
    _box_muller(rng, 2)
    _fast_sigmoids(u, out, 2)
    _fast_normals(lanes, z, 2)
    reps, pairs, steps = 100_000, 2_000_000, 200_000
    return {"sigmoid_ns": _cpu_ns(lambda: _sigmoids(u, reps), reps * u.size),
            "normal_ns": _cpu_ns(lambda: _box_muller(rng, pairs), 2 * pairs),
            "fast_sigmoid_ns": _cpu_ns(lambda: _fast_sigmoids(u, out, reps), reps * u.size),
            "fast_normal_ns": _cpu_ns(lambda: _fast_normals(lanes, z, steps), z.size * steps)}


def driver_rss(trials: int, transitions: int) -> tuple[float, float]:
    """(max RSS MiB, wall s) of ``dftseq train`` of pick_place_neural with ``trials``."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "dftseq.cli.main", "train", str(TASK), "--runs-dir", tmp,
               "--set", f"run.trials={trials}", "--set", f"run.transitions={transitions}"]
        t = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, cwd=ROOT,
                       env={**os.environ, "PYTHONWARNINGS": "ignore"})
        wall = time.perf_counter() - t
    return resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024.0, wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--transitions", type=int, default=1000)
    ap.add_argument("--reference-transitions", type=int, default=300)
    ap.add_argument("--run-transitions", type=int, default=20000)
    a = ap.parse_args()
    fast = agent_rate(BatchedNeuralRunner, a.trials, a.transitions)
    ref = agent_rate(NeuralRunner, 1, a.reference_transitions)
    prim = primitive_costs()
    rss, run_wall = driver_rss(a.trials, a.run_transitions)
    run_rate = a.trials * a.run_transitions / run_wall
    noisy = 29  # noisy nodes of pick_place_neural
    floor = fast["nodes"] * prim["fast_sigmoid_ns"] + noisy * prim["fast_normal_ns"]
    old_floor = fast["nodes"] * prim["sigmoid_ns"] + noisy * prim["normal_ns"]
    out = {
        "benchmark": "neural",
        "task": "pick_place_neural",
        "trials": a.trials,
        "threads": numba.get_num_threads(),
        "batched_transitions_per_s": round(fast["transitions_per_s"], 1),
        "batched_transitions_per_cpu_s": round(fast["transitions_per_cpu_s"], 1),
        "target_transitions_per_s": 60000,
        "time_steps_per_transition": round(fast["time_steps_per_transition"], 1),
        "nodes": fast["nodes"],
        "cpu_ns_per_time_step": round(fast["cpu_ns_per_time_step"], 1),
        "cpu_ns_per_node_update": round(fast["cpu_ns_per_node_update"], 2),
        "sigmoid_eval_ns": round(prim["sigmoid_ns"], 2),
        "box_muller_normal_ns": round(prim["normal_ns"], 2),
        "fast_sigmoid_ns": round(prim["fast_sigmoid_ns"], 2),
        "fast_normal_ns": round(prim["fast_normal_ns"], 2),
        "node_update_over_sigmoid": round(
            fast["cpu_ns_per_node_update"] / prim["fast_sigmoid_ns"], 2),
        "transcendental_floor_ns_per_time_step": round(floor, 1),
        "libm_transcendental_floor_ns_per_time_step": round(old_floor, 1),
        "target_cpu_ns_per_time_step": 174,
        "reference_transitions_per_cpu_s": round(ref["transitions_per_cpu_s"], 1),
        "speedup_per_cpu_s": round(fast["transitions_per_cpu_s"] / ref["transitions_per_cpu_s"], 2),
        "run": f"dftseq train, {a.trials} trials x {a.run_transitions} transitions",
        "run_wall_s": round(run_wall, 1),
        "run_wall_target_s": 35.0,
        "run_transitions_per_s": round(run_rate, 1),
        "driver_max_rss_mib": round(rss, 1),
        "driver_rss_target_mib": 1024,
        "meets_targets": bool(run_rate >= 60000 and run_wall <= 35.0 and rss < 1024),
        "python": platform.python_version(),
        "numpy": np.__version__,
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
