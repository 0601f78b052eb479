"""Cross-field checks pydantic cannot express: every name refers to something declared.

Each check yields ``(key_path, message, hint)`` so the loader can point at the line.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterator

from dftseq.spec.binding import KINDS, entry_kind
from dftseq.spec.model import DEFAULT_DURATION, FAILURE_STATE, TaskSpec

Problem = tuple[tuple[str | int, ...], str, str | None]


def _unknown(kind: str, name: str, known: list[str]) -> tuple[str, str | None]:
    close = difflib.get_close_matches(name, known, n=1)
    hint = f"did you mean '{close[0]}'?" if close else f"declared {kind}s: {', '.join(known)}"
    return f"'{name}' is not a declared {kind}", hint


def problems(spec: TaskSpec) -> Iterator[Problem]:
    """All semantic problems of a structurally valid spec, in document order."""
    yield from _behaviour_names(spec)
    yield from _bindings(spec)
    yield from _deliveries(spec)
    yield from _sequence(spec)
    yield from _failure_names(spec)
    yield from _precondition_names(spec)
    yield from _bullet_preconditions(spec)
    yield from _duration_names(spec)
    yield from _precondition_contradictions(spec)
    yield from _event_log(spec)


def _behaviour_names(spec: TaskSpec) -> Iterator[Problem]:
    seen: set[str] = set()
    for i, name in enumerate(spec.behaviours):
        if name == FAILURE_STATE:
            yield ("behaviours", i), f"'{FAILURE_STATE}' is reserved for the failure state", None
        if name in seen:
            yield ("behaviours", i), f"behaviour '{name}' is declared twice", None
        seen.add(name)


def _bindings(spec: TaskSpec) -> Iterator[Problem]:
    """Bound entries name a known kind, arguments it takes and objects of the scene; in the
    physics world a plain name is a kind acting on the block of ``bullet.target_colour``."""
    scene = spec.bullet.resolved_scene()
    blocks, containers = scene.block_names, scene.container_names
    bullet = spec.world == "bullet"
    for i, entry in enumerate(spec.behaviour_entries):
        kind, args = entry_kind(entry)
        if isinstance(entry, str) and not bullet:
            continue
        if kind not in KINDS:
            msg, hint = _unknown("behaviour kind", kind, list(KINDS))
            yield ("behaviours", i) + (() if isinstance(entry, str) else (kind,)), msg, hint
            continue
        at = ("behaviours", i, kind)
        if args.container is not None and "container" not in KINDS[kind]:
            yield ((*at, "container"), f"'{kind}' takes no container",
                   f"{kind} takes: {', '.join(KINDS[kind])}")
        if args.target is not None and args.target not in blocks:
            msg, hint = _unknown("block", args.target, blocks)
            yield (*at, "target"), msg, hint
        elif args.target is None and spec.bullet.target_block is None:
            yield (at if isinstance(entry, dict) else ("behaviours", i),
                   f"'{kind}' acts on the block of bullet.target_colour "
                   f"'{spec.bullet.target_colour}', which the scene does not have",
                   f"bind it to a block: {kind}: {{target: {blocks[0] if blocks else '...'}}}")
        if args.container is not None and args.container not in containers:
            msg, hint = _unknown("container", args.container, containers)
            yield (*at, "container"), msg, hint
        elif (args.container is None and "container" in KINDS[kind] and len(containers) > 1
              and bullet):
            yield (at if isinstance(entry, dict) else ("behaviours", i),
                   f"'{kind}' does not say which container (the scene has "
                   f"{', '.join(containers)})",
                   f"bind it: {kind}: {{target: ..., container: {containers[0]}}}")


def _deliveries(spec: TaskSpec) -> Iterator[Problem]:
    """``bullet.deliver`` names blocks and containers of the scene, each block once."""
    scene = spec.bullet.resolved_scene()
    blocks, containers = scene.block_names, scene.container_names
    seen: set[str] = set()
    for i, d in enumerate(spec.bullet.deliver):
        if d.block not in blocks:
            msg, hint = _unknown("block", d.block, blocks)
            yield ("bullet", "deliver", i, "block"), msg, hint
        elif d.block in seen:
            yield ("bullet", "deliver", i, "block"), f"block '{d.block}' is delivered twice", None
        seen.add(d.block)
        if d.into not in containers:
            msg, hint = _unknown("container", d.into, containers)
            yield ("bullet", "deliver", i, "into"), msg, hint
    if spec.world == "bullet" and not spec.bullet.deliver and len(containers) > 1:
        yield (("bullet", "scene", "containers"),
               f"the scene has {len(containers)} containers, so the goal must say which block "
               "goes where", "add bullet.deliver: [{block: ..., into: ...}, ...]")
    if spec.world == "bullet" and not spec.bullet.deliver and spec.bullet.target_block is None:
        yield (("bullet", "target_colour"),
               f"no block has target_colour '{spec.bullet.target_colour}', so the goal is "
               "undefined", "add bullet.deliver: [{block: ..., into: ...}, ...]")


def _sequence(spec: TaskSpec) -> Iterator[Problem]:
    known = spec.behaviours
    successor: dict[str, tuple[str, int]] = {}
    previous = FAILURE_STATE
    for i, name in enumerate(spec.sequence):
        if name not in known:
            msg, hint = _unknown("behaviour", name, known)
            yield ("sequence", i), msg, hint
            return
        if previous in successor and successor[previous][0] != name:
            first, j = successor[previous]
            yield (
                ("sequence", i),
                f"state '{previous}' is followed by '{first}' (item {j}) and by '{name}' "
                f"(item {i}): a memoryless policy over stable states cannot learn this",
                "make each state of the sequence have one correct successor",
            )
            return
        successor[previous] = (name, i)
        previous = name


def _failure_names(spec: TaskSpec) -> Iterator[Problem]:
    known = spec.behaviours
    states = spec.states
    for name in spec.failure.anywhere:
        if name not in known:
            msg, hint = _unknown("behaviour", name, known)
            yield ("failure", "anywhere", name), msg, hint
    for state, row in spec.failure.from_.items():
        if state not in states:
            msg, hint = _unknown("state", state, states)
            yield ("failure", "from", state), msg, hint
            continue
        for name in row:
            if name not in known:
                msg, hint = _unknown("behaviour", name, known)
                yield ("failure", "from", state, name), msg, hint


def _precondition_names(spec: TaskSpec) -> Iterator[Problem]:
    known = spec.behaviours
    states = spec.states
    for name, required in spec.preconditions.items():
        if name not in known:
            msg, hint = _unknown("behaviour", name, known)
            yield ("preconditions", name), msg, hint
            continue
        if not required:
            yield ("preconditions", name), "needs at least one state to start from", None
        for i, state in enumerate(required):
            if state not in states:
                msg, hint = _unknown("state", state, states)
                yield ("preconditions", name, i), msg, hint


def _bullet_preconditions(spec: TaskSpec) -> Iterator[Problem]:
    """In the physics world a precondition lists the behaviours whose CoS memory an EB needs
    (all of them), not the states it may start from: it cannot name itself or the failure."""
    if spec.world != "bullet":
        return
    for name, required in spec.preconditions.items():
        for i, state in enumerate(required):
            if state in (name, FAILURE_STATE):
                yield (("preconditions", name, i),
                       f"in the physics world '{name}' needs the success of each behaviour "
                       f"listed; it cannot need '{state}'",
                       "list the behaviours whose CoS it needs since the last reset (the "
                       "abstract world's 'states it may start from' do not carry over)")


def _duration_names(spec: TaskSpec) -> Iterator[Problem]:
    known = spec.behaviours
    timeout = spec.failure.timeout
    for name, (lo, hi) in spec.durations.items():
        if name != "default" and name not in known:
            msg, hint = _unknown("behaviour", name, [*known, "default"])
            yield ("durations", name), msg, hint
        if lo > hi:
            yield ("durations", name), f"minimum {lo} is larger than maximum {hi}", None
        if hi >= timeout:
            yield (
                ("durations", name),
                f"maximum {hi} must be shorter than failure.timeout ({timeout})",
                None,
            )
    unlisted = [name for name in known if name not in spec.durations]
    if unlisted and "default" not in spec.durations and DEFAULT_DURATION[1] >= timeout:
        yield (
            ("durations",),
            f"{', '.join(unlisted)} take the built-in {list(DEFAULT_DURATION)}, which is not "
            f"shorter than failure.timeout ({timeout})",
            "add durations.default or a range for each behaviour",
        )


def _precondition_contradictions(spec: TaskSpec) -> Iterator[Problem]:
    for state, row in spec.failure.from_.items():
        for name, p in row.items():
            required = spec.preconditions.get(name)
            if required and state not in required and p < 1.0:
                yield (
                    ("failure", "from", state, name),
                    f"'{name}' has a precondition ({', '.join(required)}) that '{state}' does "
                    f"not meet, so it always fails from there",
                    "drop this pair or add the state to the precondition",
                )


def _event_log(spec: TaskSpec) -> Iterator[Problem]:
    """``log.events`` is written by the transition engine and the youBot, not the neural
    agent (which logs its trials' transitions in the field log instead)."""
    if spec.log.events and spec.agent == "neural" and spec.world == "abstract":
        yield (("log", "events"), "the neural agent writes no transition event log",
               "its logged trials' transitions are in fields/timeline (neural.log.trials, "
               "neural.log.timeline); use agent: transition for events/transitions")
