"""Sweep grids: parsing, Cartesian product, labels, and plan-time validation."""

from __future__ import annotations

from pathlib import Path

import pytest

from dftseq.errors import SpecError, UserError
from dftseq.sweep import layout
from dftseq.sweep.grid import expand, parse_axis, parse_grid, short_names
from dftseq.sweep.runner import plan_sweep

TASK = Path(__file__).resolve().parents[1] / "tasks" / "pick_place.yaml"


def test_axis_values_are_yaml_scalars():
    a = parse_axis("learner.alpha=0.05, 1e-3")
    assert a.key == "learner.alpha"
    assert a.texts == ("0.05", "1e-3")
    assert a.values == (0.05, 0.001)
    assert parse_axis("reward.shaping.enabled=true,false").values == (True, False)


@pytest.mark.parametrize("bad", ["learner.alpha", "learner.alpha=", "=1,2", "learner.alpha=1,1"])
def test_bad_axis_is_a_user_error(bad):
    with pytest.raises(UserError):
        parse_axis(bad)


def test_same_key_twice_is_an_error():
    with pytest.raises(UserError, match="twice"):
        parse_grid(["learner.alpha=0.1", "learner.alpha=0.2"])


def test_product_order_labels_and_overrides():
    axes = parse_grid(["learner.alpha=0.05,0.1", "learner.kind=tlearn,sarsa",
                       "reward.shaping.enabled=true,false"])
    cells = expand(axes)
    assert len(cells) == 8
    assert [c.index for c in cells] == list(range(8))
    assert cells[0].overrides == ["learner.alpha=0.05", "learner.kind=tlearn",
                                  "reward.shaping.enabled=true"]
    assert cells[1].value("reward.shaping.enabled") == "false"  # last axis fastest
    assert cells[7].overrides == ["learner.alpha=0.1", "learner.kind=sarsa",
                                  "reward.shaping.enabled=false"]
    assert cells[5].label == "c005_alpha=0.1_kind=tlearn_enabled=false"
    assert len({c.label for c in cells}) == 8


def test_short_names_disambiguate():
    assert short_names(["learner.alpha", "a.enabled", "b.enabled"]) == {
        "learner.alpha": "alpha", "a.enabled": "a.enabled", "b.enabled": "b.enabled"}


def test_plan_validates_every_cell_before_writing(tmp_path):
    with pytest.raises(SpecError, match="learner.alpha") as info:
        plan_sweep(TASK, ["learner.alpha=0.1,7"], sweeps_dir=tmp_path)
    assert str(info.value).startswith("--grid learner.alpha=7: ")
    assert not any(tmp_path.iterdir())  # nothing written
    with pytest.raises(SpecError, match="unknown key"):
        plan_sweep(TASK, ["learner.alpah=0.1,0.2"], sweeps_dir=tmp_path)


def test_plan_is_deterministic_and_refuses_another_grid(tmp_path):
    p1 = plan_sweep(TASK, ["learner.alpha=0.05,0.1"], trials=3, sweeps_dir=tmp_path)
    p2 = plan_sweep(TASK, ["learner.alpha=0.05,0.1"], trials=3, sweeps_dir=tmp_path)
    assert p1.created and not p2.created and p1.path == p2.path
    assert [j.key for j in p1.jobs] == [j.key for j in p2.jobs]
    cfg = layout.read_config(p1.path)
    assert cfg["grid"] == {"learner.alpha": ["0.05", "0.1"]}
    assert cfg["base_overrides"] == ["run.trials=3"]
    assert cfg["spec_text"] == TASK.read_text()
    p3 = plan_sweep(TASK, ["learner.alpha=0.05,0.2"], trials=3, sweeps_dir=tmp_path)
    assert p3.path != p1.path
    with pytest.raises(UserError, match="different sweep"):
        plan_sweep(TASK, ["learner.alpha=0.05,0.2"], trials=3, sweeps_dir=tmp_path,
                   name=p1.path.name)
    with pytest.raises(UserError, match="both swept"):
        plan_sweep(TASK, ["run.trials=2,3"], trials=3, sweeps_dir=tmp_path)


def test_cell_command_reproduces_the_cell(tmp_path):
    plan = plan_sweep(TASK, ["learner.kind=tlearn,sarsa"], ["learner.lambda=0.5"], trials=2,
                      seed=7, sweeps_dir=tmp_path)
    job = plan.jobs[1]
    assert job.argv == ("dftseq", "train", str(TASK), "--set", "learner.lambda=0.5",
                        "--set", "run.trials=2", "--set", "run.seed=7",
                        "--set", "learner.kind=sarsa")
    assert job.values == (("learner.kind", "sarsa"),)


def test_scheduler_without_dask_is_a_clear_error(monkeypatch):
    import sys

    from dftseq.run.executors import open_executor

    monkeypatch.setitem(sys.modules, "distributed", None)  # import fails as if not installed
    with pytest.raises(UserError, match="not installed") as info, \
            open_executor(scheduler="tcp://127.0.0.1:8786"):
        pass
    assert "dftseq[dask]" in info.value.hint
