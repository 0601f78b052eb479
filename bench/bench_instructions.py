"""Instructions per transition of the compiled engine, counted by valgrind; prints ONE JSON line.

    python bench/bench_instructions.py                      # this checkout
    python bench/bench_instructions.py --src /path/to/other # another checkout's dftseq

Wall-clock rates on a shared 2-core VM vary by up to 2x between runs of the same binary
(docs/speed.md); an instruction count does not depend on the load, so it compares two
versions of the engine exactly (it does not see branch mispredictions or memory stalls,
which valgrind's branch simulator estimates: ``mispredicts_per_transition``). Each figure
is the difference between a run of ``--trials`` x ``--transitions`` on pick_place and a
run without them, under ``valgrind --tool=cachegrind --cache-sim=no --branch-sim=yes``,
single-threaded, after a warm-up under valgrind (its CPU model gets its own numba cache),
with a fixed ``PYTHONHASHSEED``, in ``--src`` (whose dftseq is imported). The
interpreter's start-up varies by some 10^7 instructions between runs, so the run must be
long (10^7 transitions by default) for that to be < 5 per transition; or, with
``--compiled-only``, only the code without symbols is counted (the numba-compiled kernels:
cg_annotate's ``???``), which has no such noise, so any length is exact, e.g. the
workload of bench_learn.py: ``--compiled-only --trials 100 --transitions 20000``. The
mispredicts are then the conditional ones only. Needs ``valgrind`` and ``cg_annotate`` on
PATH (about 3 minutes per learner).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = """
import os, sys
os.environ["NUMBA_NUM_THREADS"] = "1"
from pathlib import Path
from dftseq.build import world_model
from dftseq.learn.engine import run_trials
from dftseq.learn.params import KINDS, LearnerParams
from dftseq.spec import load_task
world = world_model(load_task(Path(sys.argv[1]), []).spec)
p = LearnerParams(kind=KINDS[sys.argv[2]])
run_trials(world, p, 0, 2, 400, 200)
trials, n = int(sys.argv[3]), int(sys.argv[4])
if n:
    run_trials(world, p, 1, trials, n, 200)
"""


def _count(src: Path, kind: str, trials: int, n: int, compiled_only: bool) -> tuple[int, int]:
    """(instructions, mispredicted conditional branches) of one child run under cachegrind:
    the whole process, or (``compiled_only``) only the code without symbols, which is the
    numba-compiled code (cg_annotate's ``???``), free of the interpreter's start-up noise."""
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_NUM_THREADS="1", PYTHONHASHSEED="0")
    with tempfile.TemporaryDirectory() as tmp:
        out, child = Path(tmp) / "cg.out", Path(tmp) / "child.py"
        child.write_text(CHILD, encoding="utf-8")  # a script: ``-c`` breaks cg.out's cmd line
        cmd = ["valgrind", "--tool=cachegrind", "--cache-sim=no", "--branch-sim=yes",
               f"--cachegrind-out-file={out}", sys.executable, str(child),
               str(ROOT / "tasks" / "pick_place.yaml"), kind, str(trials), str(n)]
        # the script's directory comes first on sys.path, then PYTHONPATH (src's dftseq)
        err = subprocess.run(cmd, env=env, cwd=src, capture_output=True, text=True,
                             check=True).stderr
        if compiled_only:
            # its exit code is not 0 when it cannot open the sources: the table is printed
            table = subprocess.run(["cg_annotate", str(out)], capture_output=True,
                                   text=True).stdout
            row = next((ln for ln in table.splitlines() if ln.rstrip().endswith("???:???")), None)
            if row is None:
                raise RuntimeError("no unnamed (compiled) code in the cachegrind profile")
            counts = re.findall(r"([\d,]+) \(", row)  # Ir Bc Bcm Bi Bim, each with a share
            return int(counts[0].replace(",", "")), int(counts[2].replace(",", ""))
    refs = re.search(r"I\s+refs:\s+([\d,]+)", err)
    mis = re.search(r"Mispredicts:\s+([\d,]+)", err)
    if refs is None or mis is None:
        raise RuntimeError(f"no cachegrind summary in: {err[-500:]}")
    return int(refs.group(1).replace(",", "")), int(mis.group(1).replace(",", ""))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--src", type=Path, default=ROOT, help="checkout whose dftseq is counted")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--transitions", type=int, default=1_000_000)
    ap.add_argument("--learners", nargs="+", default=["tlearn", "sarsa"])
    ap.add_argument("--compiled-only", action="store_true",
                    help="count only the compiled (numba) code: exact at any run length")
    args = ap.parse_args()
    if shutil.which("valgrind") is None:
        sys.exit("error: valgrind is not on PATH")
    src = args.src.resolve()
    out: dict = {"bench": "instructions", "src": str(src), "trials": args.trials,
                 "transitions": args.transitions, "task": "pick_place",
                 "counted": "compiled code" if args.compiled_only else "whole process"}
    n_total = args.trials * args.transitions
    for kind in args.learners:
        _count(src, kind, args.trials, 10, False)  # warm-up: compile for valgrind's CPU
        base = _count(src, kind, args.trials, 0, args.compiled_only)
        full = _count(src, kind, args.trials, args.transitions, args.compiled_only)
        out[f"{kind}_instructions_per_transition"] = round((full[0] - base[0]) / n_total, 1)
        out[f"{kind}_mispredicts_per_transition"] = round((full[1] - base[1]) / n_total, 3)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
