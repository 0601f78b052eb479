"""DFT speed: 2D field steps/s (64 x 128, lateral interaction) and neural-agent time steps/s.

Prints ONE JSON line. Targets (issue 4): >= 3,000 field steps/s, >= 50,000 agent time
steps/s for the node-only agent with 7 EBs on the abstract world (pick_place).
Each figure is the best of ``--repeats`` runs. The machine is shared, so each rate is given
per wall-clock second and per CPU second of this process (``time.process_time``); the latter
is what one core delivers without competition.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from dftseq import build
from dftseq.behavior.eb import BehaviourSystem
from dftseq.behavior.neural_agent import NeuralRunner
from dftseq.dft import Gauss, Kernel, Simulator, gauss_pattern
from dftseq.spec import load_task

TASK = Path(__file__).resolve().parents[1] / "tasks" / "pick_place.yaml"


def _timed(fn) -> tuple[float, float]:
    """(wall s, cpu s) of fn()."""
    w, c = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - w, time.process_time() - c


def field_rate(steps: int, noise: float) -> tuple[float, float]:
    """Steps/s of one 64 x 128 field: Mexican hat (sigma 3 / 6) + global inhibition, FFT."""
    sim = Simulator(dt=1.0, seed=0)
    kern = Kernel((Gauss(8.0, 3.0), Gauss(-8.0, 6.0)), global_inhibition=-0.002)
    sim.add_field("percept", (64, 128), tau=10.0, h=-5.0, kernel=kern, noise=noise)
    sim.set_input("percept", gauss_pattern((64, 128), (30, 60), 3.0, 6.0))
    sim.run(20)
    wall, cpu = _timed(lambda: sim.run(steps))
    return steps / wall, steps / cpu


def agent_rate(transitions: int) -> tuple[float, float, float, float]:
    """(time steps/s, per cpu s, transitions/s, time steps per transition), node-only agent."""
    spec = load_task(TASK).spec
    world, params = build.world_model(spec), build.learner_params(spec)
    runner = NeuralRunner(world, params, 0, [0], spec.neural, total_transitions=None)
    runner.advance(20)  # compile
    ticks0 = int(runner.snapshot().time_steps[0])
    wall, cpu = _timed(lambda: runner.advance(transitions))
    ticks = int(runner.snapshot().time_steps[0]) - ticks0
    return ticks / wall, ticks / cpu, transitions / wall, ticks / transitions


def python_system_rate(steps: int) -> float:
    """Steps/s of the same 7-EB node system stepped tick by tick in Python (Organiser path)."""
    spec = load_task(TASK).spec
    system = BehaviourSystem.build(spec.behaviours)
    system.select(0)
    t0 = time.perf_counter()
    for _ in range(steps):
        system.step()
    return steps / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--field-steps", type=int, default=2000)
    ap.add_argument("--transitions", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    best = lambda f: np.max([f() for _ in range(a.repeats)], axis=0)  # noqa: E731
    noisy = best(lambda: field_rate(a.field_steps, 0.1))
    clean = best(lambda: field_rate(a.field_steps, 0.0))
    ticks, ticks_cpu, trans, per = best(lambda: agent_rate(a.transitions))
    out = {
        "benchmark": "dft",
        "field_64x128_steps_per_s": round(noisy[0], 1),
        "field_64x128_steps_per_cpu_s": round(noisy[1], 1),
        "field_64x128_noiseless_steps_per_s": round(clean[0], 1),
        "field_64x128_noiseless_steps_per_cpu_s": round(clean[1], 1),
        "field_target_steps_per_s": 3000,
        "agent_time_steps_per_s": round(ticks, 1),
        "agent_time_steps_per_cpu_s": round(ticks_cpu, 1),
        "agent_transitions_per_s": round(trans, 1),
        "agent_time_steps_per_transition": round(per, 1),
        "agent_target_time_steps_per_s": 50000,
        "python_tick_system_steps_per_s": round(best(lambda: python_system_rate(2000)), 1),
        "meets_targets": bool(noisy[0] >= 3000 and ticks >= 50000),
        "repeats": a.repeats,
        "python": platform.python_version(),
        "numpy": np.__version__,
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
