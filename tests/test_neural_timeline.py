"""Fig. 5 and field plots from data.h5 ``fields/`` written by the record layer."""

from types import SimpleNamespace

import numpy as np
import pytest

from dftseq import build
from dftseq.analysis.timeline import (
    field_snapshot_figure,
    last_sequence,
    plot_fields,
    read_fields,
    space_time_figure,
)
from dftseq.behavior.neural_agent import NeuralRunner
from dftseq.record.fields import write_field_log
from dftseq.record.writer import RunWriter
from dftseq.spec import load_task
from dftseq.spec.neural_section import NeuralSection


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    spec = load_task("tasks/pick_place.yaml").spec
    world, params = build.world_model(spec), build.learner_params(spec)
    section = NeuralSection.model_validate({"log": {"window": 10, "decimation": 2}})
    runner = NeuralRunner(world, params, 0, [0], section, total_transitions=120)
    d = tmp_path_factory.mktemp("run")
    names = build.names(spec)
    writer = RunWriter.create(d / "data.h5", trial_ids=np.array([0]), names=names,
                              value_shape=None, events=False, attrs={})
    for _ in range(3):
        runner.advance(40)
        write_field_log(writer, runner.drain_field_log())
    writer.f.close()
    return d, spec, names


def test_field_log_round_trips_through_data_h5(run_dir):
    d, spec, _ = run_dir
    data = read_fields(d)
    assert data.behaviours == spec.behaviours
    assert data.timeline["transition"].tolist() == list(range(1, 121))
    assert len(data.nodes) == 36 and data.time.size == data.trial.size > 0
    assert np.all(data.time % 2 == 0)
    assert data.outcomes == ["success", "timer", "precondition"]


def test_last_sequence_finds_the_performed_sequence():
    seq = [2, 0, 1]
    tl = {"trial": np.zeros(8, int), "behaviour": np.array([0, 2, 0, 1, 1, 2, 0, 1]),
          "outcome": np.array([0, 0, 0, 0, 1, 0, 0, 1])}
    np.testing.assert_array_equal(last_sequence(tl, 0, seq), [1, 2, 3])
    assert last_sequence(tl, 0, [1, 1, 1]) is None


def test_plot_fields_writes_byte_stable_timeline(run_dir, tmp_path):
    d, _, names = run_dir
    run = SimpleNamespace(path=d, names=names, task="pick_place")
    paths = plot_fields(run, tmp_path / "a")
    again = plot_fields(run, tmp_path / "b")
    assert [p.name for p in paths] == ["timeline_trial0.png", "timeline_trial0.svg"]
    for p, q in zip(paths, again, strict=True):
        assert p.read_bytes() == q.read_bytes()
    assert b"exploration" in paths[1].read_bytes()


def test_field_figures_for_1d_and_2d():
    frames = np.random.default_rng(0).standard_normal((20, 8, 12))
    assert space_time_figure(frames, np.arange(20), "f").axes
    assert field_snapshot_figure(frames[0], "snap").axes
    assert field_snapshot_figure(frames[0, 0], "line").axes


def test_timeline_titles_say_whether_the_sequence_was_performed():
    from dftseq.analysis.timeline import FieldData, timeline_figure

    n = 6
    tl = {"trial": np.zeros(n, int), "transition": np.arange(1, n + 1),
          "behaviour": np.array([0, 1, 0, 1, 0, 1]), "outcome": np.array([1, 1, 0, 0, 1, 1]),
          "start": np.arange(n) * 10, "end": np.arange(n) * 10 + 8}
    data = FieldData(time=np.zeros(0, int), trial=np.zeros(0, int), nodes={}, timeline=tl,
                     behaviours=["a", "b"])

    def titles(seq):
        return [ax.get_title() for ax in timeline_figure(data, 0, seq).axes[:2]]

    assert titles([0, 1])[1] == "learned sequence: transitions 3–4"
    assert titles([1, 0])[1] == "last attempts (sequence not performed): transitions 5–6"
