"""`tools/bullet_run_report.py` on a hand-made physics run: the numbers and the provenance."""

import json
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import yaml

TOOL = Path(__file__).resolve().parents[1] / "tools" / "bullet_run_report.py"


def _run(path: Path, world: str = "bullet") -> Path:
    """3 trials, checkpoints at 100, 200, 300: trial 0 correct from 200 on, trial 1 from
    300, trial 2 never (censored at 300); first deposits at 50, 150 and never."""
    path.mkdir()
    pc = np.array([[0.5, 1.0, 1.0], [0.2, 0.9, 1.0], [0.1, 0.2, 0.6]], np.float32)
    with h5py.File(path / "data.h5", "w") as f:
        f["curves/policy_correctness"] = pc
        f["checkpoints/transition"] = np.array([100, 200, 300])
        f["trials/discovery_transition"] = np.array([50, 150, -1])
        f["curves/episodes"] = np.array([[1, 3, 9], [0, 1, 4], [0, 0, 0]])
        f["curves/time_steps"] = np.array([[0, 0, 1800], [0, 0, 3600], [0, 0, 900]])
    (path / "spec.resolved.yaml").write_text(yaml.safe_dump(
        {"bullet": {"substeps": 8, "physics_hz": 240, "reset": "scene"}}))
    (path / "manifest.json").write_text(json.dumps({
        "world": world, "task": "sort_two_bullet", "seed": {"root": 7},
        "duration_s": 1234.5, "started_utc": "2026-12-21T14:22:37Z",
        "command": ["dftseq", "train", "tasks/sort_two_bullet.yaml", "--set", "a=b c"],
        "overrides": ["a=b c"], "host": {"cpu_count": 2},
        "git": {"commit": "abcdef0123456789", "dirty": False}}))
    return path


def test_report_of_a_train_run(tmp_path):
    run = _run(tmp_path / "run")
    out = tmp_path / "rep"
    subprocess.run([sys.executable, str(TOOL), str(run), str(out)], check=True,
                   capture_output=True)
    s = json.loads((out / "results.json").read_text())
    assert s["learned"]["count"] == 2 and s["trials"] == 3 and s["seed"] == 7
    assert s["first_solve"]["median_iqr"][0] == 250.0          # 200 and 300
    assert s["first_solve_km"]["median"] == 300.0               # S: 2/3 after 200, 1/3 after 300
    assert s["first_solve_km"]["censored"] == 1
    assert s["first_deposit"]["reached"] == 2
    assert [r["simulated_s"] for r in s["per_trial"]] == [60.0, 120.0, 30.0]
    assert s["git"] == "abcdef0123456789" and s["wall_s"] == 1234.5
    report = (out / "report.md").read_text()
    assert report.startswith("# `sort_two_bullet` learned in physics")
    assert "`dftseq train tasks/sort_two_bullet.yaml --set 'a=b c'`" in report
    assert "root seed 7, 1234 s on 2 cores" in report and "git abcdef0123" in report
    assert "2/3 = 67 % (Wilson 95 %: 21–94 %)" in report
    assert (out / "figures" / "curves.png").stat().st_size > 0


def test_a_run_of_another_world_is_refused(tmp_path):
    run = _run(tmp_path / "run", world="abstract")
    r = subprocess.run([sys.executable, str(TOOL), str(run), str(tmp_path / "rep")],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "not a world: bullet run" in r.stderr
    assert not (tmp_path / "rep").exists()
