"""How fast hostile task files are refused; prints ONE JSON line.

``dftseq validate`` on a YAML alias bomb (anchors 10 deep, 9 copies each: 9^10 values
once expanded) and on a 10,000-deep flow nesting, each as a whole CLI process (wall
seconds, including Python start-up and imports) and in-process (CPU seconds of the
rejection alone), next to the same command on the good task. The issue's target: < 1 s
each, with exit code 2. Measured on a shared machine: compare the CPU figures.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from dftseq.errors import SpecError
from dftseq.spec.load import spec_from_text

TASK = (Path(__file__).resolve().parents[1] / "tasks" / "pick_place.yaml").read_text()
BOMB = TASK + "a0: &a0 [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]\n" for i in range(1, 10))
DEEP = TASK + "x: " + "[" * 10_000 + "]" * 10_000 + "\n"


def in_process(text: str) -> float:
    t0 = time.process_time()
    try:
        spec_from_text(text, "bench.yaml")
    except SpecError:
        return time.process_time() - t0
    raise AssertionError("accepted")


def cli(text: str) -> tuple[float, int]:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bad.yaml"
        path.write_text(text)
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "dftseq.cli.main", "validate", str(path)],
                              capture_output=True)
        return time.perf_counter() - t0, proc.returncode


def main() -> None:
    out = {}
    wall, code = cli(TASK)  # a good task: start-up, imports, validation, printing
    out["good_task_cli_wall_s"], out["good_task_exit_code"] = round(wall, 3), code
    for name, text in (("alias_bomb", BOMB), ("nesting_10000", DEEP)):
        wall, code = cli(text)
        out[f"{name}_cli_wall_s"] = round(wall, 3)
        out[f"{name}_exit_code"] = code
        out[f"{name}_reject_cpu_s"] = round(min(in_process(text) for _ in range(3)), 4)
    out["bytes"] = {"alias_bomb": len(BOMB) - len(TASK), "nesting_10000": len(DEEP) - len(TASK)}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
