"""`tools/bullet_search_outcomes.py` on a hand-made timeline: counts and the last success."""

import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np

TOOL = Path(__file__).resolve().parents[1] / "tools" / "bullet_search_outcomes.py"


def test_search_outcomes_per_trial(tmp_path):
    # trial 0: searches found at transitions 5 and 900, failed at 10 and 950;
    # trial 1: never found; the other behaviour (index 1) never counts
    rows = [(0, 0, 5, 0), (0, 0, 10, 1), (0, 0, 900, 0), (0, 0, 950, 2), (0, 1, 960, 0),
            (1, 0, 3, 1), (1, 1, 4, 0), (1, 0, 999, 1)]
    trial, behaviour, transition, outcome = (np.array(c) for c in zip(*rows, strict=True))
    path = tmp_path / "data.h5"
    with h5py.File(path, "w") as f:
        f["state"] = np.array([b"visual_search", b"approach_target", b"failure"])
        g = f.create_group("fields/timeline")
        g["attempt_trial"], g["behaviour"] = trial, behaviour
        g["transition"], g["outcome"] = transition, outcome
        f["curves/policy_correctness"] = np.zeros((2, 3), np.float32)
    out = subprocess.run([sys.executable, str(TOOL), str(path)], capture_output=True,
                         text=True, check=True).stdout.splitlines()
    # trial 0's last 500 transitions: from 960 - 499 = 461: the searches at 900 and 950
    assert out[2] == "| 0 | 1 / 2 | 1 / 2 | 900 |"
    assert out[3] == "| 1 | 0 / 1 | 0 / 1 | never |"
