"""The Gymnasium registration hook in this process (the subprocess tests in test_gym_env.py
check a fresh interpreter): register, the one-shot import finder and install's branches."""

from __future__ import annotations

import sys
import types

import gymnasium
import pytest

from dftseq.worlds.abstract import registration as reg


@pytest.fixture
def calls(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    """register() replaced by a recorder; sys.meta_path restored afterwards."""
    seen: list[str] = []
    monkeypatch.setattr(reg, "register", lambda: seen.append("register"))
    monkeypatch.setattr(sys, "meta_path", list(sys.meta_path))
    return seen


def test_register_adds_the_id_once_with_its_limits(monkeypatch: pytest.MonkeyPatch) -> None:
    registry = dict(gymnasium.registry)
    registry.pop(reg.ENV_ID, None)
    monkeypatch.setattr(gymnasium, "registry", registry)
    made: list[dict] = []
    monkeypatch.setattr(gymnasium, "register",
                        lambda **kw: (made.append(kw), registry.__setitem__(kw["id"], kw)))
    reg.register()
    reg.register()  # idempotent: the id is there now
    assert made == [{"id": "dftseq/BehaviourSequence-v0", "entry_point": reg.ENTRY_POINT,
                     "max_episode_steps": 200, "reward_threshold": 90.0}]


def test_the_real_registry_holds_the_id_with_its_limits() -> None:
    spec = gymnasium.registry[reg.ENV_ID]
    assert spec.entry_point == "dftseq.worlds.abstract.gym_env:BehaviourSequenceEnv"
    assert (spec.max_episode_steps, spec.reward_threshold) == (200, 90.0)


def test_install_registers_at_once_when_gymnasium_is_imported(calls: list[str]) -> None:
    before = list(sys.meta_path)
    reg.install()
    assert calls == ["register"] and sys.meta_path == before


def test_install_does_nothing_when_imports_of_gymnasium_are_blocked(
        calls: list[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "gymnasium", None)
    before = list(sys.meta_path)
    reg.install()
    assert calls == [] and sys.meta_path == before


def test_install_leaves_one_finder_first_when_gymnasium_is_not_imported_yet(
        calls: list[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delitem(sys.modules, "gymnasium")
    reg.install()
    reg.install()  # a second install adds no second finder
    finders = [f for f in sys.meta_path if isinstance(f, reg._RegisterAfterImport)]
    assert len(finders) == 1 and sys.meta_path[0] is finders[0] and calls == []


def test_install_does_nothing_where_gymnasium_is_not_installed(
        calls: list[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delitem(sys.modules, "gymnasium")
    monkeypatch.setattr(reg.importlib.util, "find_spec", lambda name: None)
    before = list(sys.meta_path)
    reg.install()
    assert calls == [] and sys.meta_path == before


class _Loader:
    def __init__(self) -> None:
        self.ran: list[str] = []

    def exec_module(self, module: types.ModuleType) -> None:
        self.ran.append(module.__name__)


def test_finder_wraps_gymnasiums_loader_once_and_registers_after_it(
        calls: list[str], monkeypatch: pytest.MonkeyPatch) -> None:
    loader = _Loader()
    spec = types.SimpleNamespace(loader=loader)
    monkeypatch.setattr(reg.importlib.util, "find_spec", lambda name: spec)
    finder = reg._RegisterAfterImport()
    sys.meta_path.insert(0, finder)
    assert finder.find_spec("numpy", None) is None and finder in sys.meta_path  # not ours
    assert finder.find_spec("gymnasium", None) is spec
    assert finder not in sys.meta_path                      # one shot
    spec.loader.exec_module(types.ModuleType("gymnasium"))
    assert loader.ran == ["gymnasium"] and calls == ["register"]  # the import, then register


@pytest.mark.parametrize("spec", [None, types.SimpleNamespace(loader=None),
                                  types.SimpleNamespace(loader=object())])
def test_finder_passes_through_a_spec_it_cannot_wrap(
        spec: object, calls: list[str], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(reg.importlib.util, "find_spec", lambda name: spec)
    finder = reg._RegisterAfterImport()
    sys.meta_path.insert(0, finder)
    assert finder.find_spec("gymnasium", None) is spec
    assert finder not in sys.meta_path and calls == []
