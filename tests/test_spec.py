"""Task specs: loading, defaults, overrides, resolved output, and clear errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dftseq.build import failure_tables, step_rewards, world_model
from dftseq.errors import SpecError
from dftseq.spec import dump_resolved, load_task, spec_from_text
from dftseq.worlds.abstract.model import FAIL_PRECONDITION, FAIL_TIMER

TASKS = Path(__file__).resolve().parents[1] / "tasks"

MINIMAL = """\
name: tiny
behaviours: [a, b, c]
sequence: [a, b, c]
"""


def error_of(text: str, overrides: list[str] | None = None) -> SpecError:
    with pytest.raises(SpecError) as info:
        spec_from_text(text, "task.yaml", overrides)
    return info.value


@pytest.mark.parametrize("path", sorted(TASKS.glob("*.yaml")), ids=lambda p: p.name)
def test_shipped_tasks_load(path: Path) -> None:
    loaded = load_task(path)
    assert loaded.spec.name == path.stem
    assert loaded.text == path.read_text()
    assert len(loaded.sha256) == 64


def test_pick_place_has_the_papers_parameters() -> None:
    spec = load_task(TASKS / "pick_place.yaml").spec
    assert (spec.learner.gamma, spec.learner.lambda_, spec.learner.alpha) == (0.5, 0.95, 0.05)
    assert (spec.exploration.epsilon0, spec.exploration.decay) == (0.999, 0.9999)
    assert spec.reward.final == 100 and spec.reward.shaping.step == 1
    assert len(spec.behaviours) == 7 and spec.sequence == spec.behaviours


def test_defaults_fill_in_and_scientific_notation_is_a_number() -> None:
    spec = spec_from_text(MINIMAL + "learner: {alpha: 1e-3}\n", "t.yaml")
    assert spec.learner.alpha == pytest.approx(0.001)
    assert spec.learner.kind == "tlearn" and spec.learner.ties == "random"
    assert spec.run.trials == 100 and spec.failure.timeout == 200


def test_yaml_12_keeps_on_and_no_as_strings() -> None:
    err = error_of(MINIMAL + "reward: {shaping: {enabled: on}}\n")
    assert err.key == "reward.shaping.enabled" and err.line == 4
    for key in ("bullet.randomise", "bullet.reward_requires_sequence", "neural.log.timeline"):
        assert error_of(MINIMAL, [f"{key}=yes"]).key == key  # no lax 'yes' -> True


def test_resolved_spec_round_trips() -> None:
    spec = load_task(TASKS / "pick_place_high_failure.yaml").spec
    text = dump_resolved(spec, header="resolved")
    assert text.startswith("# resolved")
    again = spec_from_text(text, "resolved.yaml")
    assert again == spec
    assert "lambda: 0.95" in text and "from:" in text


def test_overrides_are_applied_and_parsed_as_yaml() -> None:
    spec = spec_from_text(
        MINIMAL,
        "t.yaml",
        ["learner.alpha=1e-2", "reward.shaping.enabled=false", "learner.kind=sarsa"],
    )
    assert spec.learner.alpha == pytest.approx(0.01)
    assert spec.reward.shaping.enabled is False and spec.learner.kind == "sarsa"


def test_unknown_override_key_suggests_the_close_match() -> None:
    err = error_of(MINIMAL, ["learner.alpah=0.1"])
    assert err.key == "learner.alpah" and err.hint == "did you mean 'learner.alpha'?"
    assert str(err).startswith("--set learner.alpah=0.1: learner.alpah: unknown key")


def test_bad_override_value_names_the_override() -> None:
    err = error_of(MINIMAL, ["learner.alpha=2"])
    assert err.file == "--set learner.alpha=2" and "less than or equal to 1" in str(err)


def test_override_without_equals_sign() -> None:
    err = error_of(MINIMAL, ["learner.alpha"])
    assert "KEY.PATH=VALUE" in str(err)


def test_unknown_key_names_file_line_and_suggestion() -> None:
    err = error_of(MINIMAL + "learner:\n  alpha: 0.1\n  gama: 0.9\n")
    assert (err.file, err.line, err.col, err.key) == ("task.yaml", 6, 3, "learner.gama")
    assert err.message == "unknown key" and err.hint == "did you mean 'gamma'?"
    assert str(err) == "task.yaml:6:3: learner.gama: unknown key"


def test_probability_out_of_range() -> None:
    err = error_of(MINIMAL + "failure:\n  anywhere: {a: 1.5}\n")
    assert err.key == "failure.anywhere.a" and err.line == 5
    assert "less than or equal to 1" in err.message


def test_counts_must_be_positive() -> None:
    err = error_of(MINIMAL + "run: {trials: 0}\n")
    assert err.key == "run.trials" and "greater than or equal to 1" in err.message


def test_missing_required_key() -> None:
    err = error_of("name: x\nbehaviours: [a]\n")
    assert err.key == "sequence" and "missing" in err.message


def test_section_and_list_type_errors_speak_yaml() -> None:
    err = error_of(MINIMAL + "learner: 5\n")
    assert err.key == "learner" and err.message == "expected a mapping of keys to values (got 5)"
    err = error_of(MINIMAL + "durations: {a: fast}\n")
    assert err.key == "durations.a" and err.message == "expected a list (got 'fast')"
    err = error_of(MINIMAL + "durations: {a: [10]}\n")
    assert err.key == "durations.a" and err.line == 4 and "too few items" in err.message
    err = error_of("name: my task\nbehaviours: [a]\nsequence: [a]\n")
    assert err.key == "name" and "letters, digits" in err.hint


def test_override_that_creates_a_bad_name_is_blamed() -> None:
    err = error_of(MINIMAL, ["failure.from.nope.a=0.2"])
    assert err.file == "--set failure.from.nope.a=0.2" and err.key == "failure.from.nope"
    err = error_of(MINIMAL + "failure: {from: {nope: {a: 0.1}}}\n", ["failure.from.nope.b=0.2"])
    assert err.file == "task.yaml" and err.line == 4  # the file declared it first


def test_built_in_duration_must_fit_the_timeout() -> None:
    err = error_of(MINIMAL + "failure: {timeout: 100}\ndurations: {a: [10, 50]}\n")
    assert err.key == "durations" and "b, c" in err.message and "durations.default" in err.hint
    spec = spec_from_text(MINIMAL + "durations: {a: [10, 50]}\n", "t.yaml")
    assert [spec.duration(n) for n in "abc"] == [(10, 50), (20, 120), (20, 120)]


def test_sequence_names_must_be_declared() -> None:
    err = error_of("name: x\nbehaviours: [reach, grab]\nsequence: [reach, grap]\n")
    assert err.key == "sequence.1" and err.line == 3
    assert err.hint == "did you mean 'grab'?"


def test_failure_model_names_must_be_declared() -> None:
    err = error_of(MINIMAL + "failure:\n  from:\n    a: {bb: 0.1}\n")
    assert err.key == "failure.from.a.bb" and err.line == 6
    err = error_of(MINIMAL + "failure:\n  from:\n    zz: {b: 0.1}\n")
    assert err.key == "failure.from.zz"


def test_precondition_names_must_be_declared() -> None:
    err = error_of(MINIMAL + "preconditions: {b: [aa]}\n")
    assert err.key == "preconditions.b.0" and err.hint == "did you mean 'a'?"


def test_non_markov_sequence_is_rejected() -> None:
    err = error_of("name: x\nbehaviours: [a, b, c]\nsequence: [a, b, a, c]\n")
    assert err.key == "sequence.3" and "cannot learn" in err.message


def test_duplicate_keys_and_yaml_syntax_errors_have_lines() -> None:
    err = error_of(MINIMAL + "run: {trials: 3}\nrun: {trials: 4}\n")
    assert err.line is not None and "invalid YAML" in err.message
    err = error_of("name: x\nbehaviours: [a, b\n")
    assert err.line is not None and "invalid YAML" in err.message


def test_yaml_is_loaded_safely() -> None:
    err = error_of("!!python/object/apply:os.system ['echo pwned']\n")
    assert "mapping" in err.message or "invalid YAML" in err.message


def test_missing_task_file(tmp_path: Path) -> None:
    with pytest.raises(SpecError, match="not found"):
        load_task(tmp_path / "nope.yaml")


def test_failure_table_lookup_order_and_preconditions() -> None:
    spec = spec_from_text(
        MINIMAL
        + "failure:\n  default: 0.9\n  anywhere: {a: 0.2}\n  from: {a: {b: 0.1}, b: {a: 0.3}}\n"
        + "preconditions: {b: [a]}\n",
        "t.yaml",
    )
    prob, kind = failure_tables(spec)
    a, b, c, f = 0, 1, 2, 3
    assert prob[f, a] == 0.2 and prob[b, a] == 0.3  # anywhere, then explicit pair
    assert prob[a, b] == 0.1 and kind[a, b] == FAIL_TIMER
    assert prob[f, b] == 1.0 and kind[f, b] == FAIL_PRECONDITION  # precondition unmet
    assert prob[a, c] == 0.9  # default


def test_step_rewards_follow_the_shaping_settings() -> None:
    spec = spec_from_text(MINIMAL, "t.yaml")
    np.testing.assert_array_equal(step_rewards(spec), [0.0, 1.0, 100.0])
    off = spec_from_text(MINIMAL, "t.yaml", ["reward.shaping.enabled=false"])
    np.testing.assert_array_equal(step_rewards(off), [0.0, 0.0, 100.0])
    world = world_model(spec)
    assert world.n_states == 4 and world.failure_state == 3
    np.testing.assert_array_equal(world.decision_states, [3, 0, 1])


def test_committed_task_reference_is_current() -> None:
    from dftseq.spec.reference import markdown_reference

    page = Path(__file__).resolve().parents[1] / "docs" / "task-reference.md"
    assert page.read_text() == markdown_reference(), (
        "docs/task-reference.md is stale: python -m dftseq.spec.reference > docs/task-reference.md"
    )


def test_spec_error_is_an_ordinary_exception() -> None:
    import pickle

    err = error_of(MINIMAL + "learner: {gama: 1}\n")
    assert hash(err) == hash(err) and err != error_of(MINIMAL + "learner: {gama: 1}\n")
    again = pickle.loads(pickle.dumps(err))  # survives a worker process
    assert str(again) == str(err) and again.hint == err.hint
