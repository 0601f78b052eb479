"""Working memory of the approaches (issue 19 item 3), without physics: the EB architecture
(fields and nodes, pure DFT) and the approach controller run on hand-made senses. The camera
is "blacked out" by giving the perceptual field no colour input."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

from dftseq.bullet import behaviours as bh
from dftseq.bullet.architecture import MEMORY_SPAN_TICKS, Architecture, EBWiring
from dftseq.bullet.attempt import CAUSES
from dftseq.bullet.perception import colour_input
from dftseq.bullet.scene import hue_of
from dftseq.spec.bullet_section import BulletSection

CFG = BulletSection()
BEHAVIOURS = tuple(bh.controllers())
TICK = 8 / 240  # s per behaviour tick (240 Hz, 8 substeps)


@dataclass
class Senses:
    """The approach's senses; profile and memory are read from the architecture each tick."""

    arch: Architecture
    cfg: BulletSection = field(default_factory=lambda: CFG)
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    tick_dt: float = TICK
    gate: float = 0.0
    pose: np.ndarray = field(default_factory=lambda: np.zeros(3))
    base_speed: float = 0.0
    arm_q: np.ndarray = field(default_factory=lambda: np.zeros(4))
    finger_q: np.ndarray = field(default_factory=lambda: np.zeros(2))
    grip_forces: np.ndarray = field(default_factory=lambda: np.zeros(2))
    bumper: float = 0.0
    profile: np.ndarray = field(default_factory=lambda: np.zeros(CFG.camera.width))
    # far ahead: the approach drives and has no CoS evidence during the test
    target_estimate: np.ndarray | None = field(
        default_factory=lambda: np.array([3.0, 0.0, 0.05]))
    container_estimate: np.ndarray | None = None

    def heading_output(self) -> np.ndarray:
        return self.arch.heading_output()

    def memory(self) -> float:
        return self.arch.memory("approach_target")

    def goal_peak(self) -> float:
        return self.arch.percept_peak("percept")

    def tcp_position(self) -> np.ndarray:
        return np.array([0.4, 0.0, 0.1])

    def shoulder_frame(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array([0.2, 0.0, 0.3]), np.array([1.0, 0.0, 0.0])

    def ir_scan(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return np.full(3, 10.0), np.linspace(-1, 1, 3), np.zeros((3, 2))


def architecture() -> Architecture:
    hue = hue_of(CFG.target_colour)
    search = ("visual_search",)
    wiring = [EBWiring(b, b, hue, search if b in bh.NEEDS_TARGET else ()) for b in BEHAVIOURS]
    arch = Architecture(wiring, CFG.camera.width, CFG.perception, 200,
                        np.random.SeedSequence(0))
    arch.remember_target()  # visual search has found the target
    return arch


def target_in_view() -> np.ndarray:
    """Colour input of the target block in the middle columns of the image."""
    p = CFG.perception
    counts = np.zeros((p.hue_bins, CFG.camera.width))
    counts[int(round(hue_of(CFG.target_colour) * p.hue_bins)) % p.hue_bins, 37:43] = 12.0
    return colour_input(counts, p.input_gain, p.saturation_count)


def approach(blackout: range, ticks: int = 150) -> tuple[list[float], int | None, str, bool]:
    """Run approach target on fake senses; the camera sees nothing during ``blackout``.

    Returns the memory output per tick, the tick of the CoD (None if none), the cause of the
    failure evidence then, and whether the loss node was above threshold."""
    arch = architecture()
    w = Senses(arch)
    ctrl = bh.Approach(deposit=False)
    arch.start("approach_target")
    ctrl.start(w)
    seen, dark = target_in_view(), np.zeros_like(target_in_view())
    memory = []
    for t in range(ticks):
        arch.set_percept(dark if t in blackout else seen)
        w.profile = arch.column_profile()
        w.gate = arch.motor_gate()
        cmd = ctrl.tick(w)
        event = arch.step(cmd.cos, cmd.failure)
        memory.append(arch.memory("approach_target"))
        if event is not None:
            assert not event.success
            return memory, t, cmd.cause, arch.loss_active()
    return memory, None, "", False


def test_memory_span_is_about_a_second():
    assert 0.9 < MEMORY_SPAN_TICKS * TICK < 1.2


def test_the_memory_switches_on_while_the_target_is_seen_and_intended():
    memory, cod, _, _ = approach(range(0))
    assert cod is None
    assert memory[15] > 0.99 and min(memory[15:]) > 0.99
    arch = architecture()  # not intended: the percept alone does not switch it on
    arch.set_percept(target_in_view())
    for _ in range(40):
        arch.step(0.0)
    assert arch.column_profile().max() > 0.9
    assert arch.memory("approach_target") < 0.01


def test_the_memory_bridges_a_0_4_s_blackout():
    """12 ticks (0.4 s) without the percept: the memory holds, no CoD; the percept returns."""
    memory, cod, _, _ = approach(range(30, 42))
    assert cod is None
    assert min(memory[30:]) > 0.95


def test_without_memory_the_same_blackout_would_end_the_approach():
    """The evidence the approach had before issue 19 (1 - percept peak) during that blackout
    is above the loss node's 0.75 for most of it; the memory's evidence stays 0."""
    arch = architecture()
    w = Senses(arch)
    ctrl = bh.Approach(deposit=False)
    arch.start("approach_target")
    ctrl.start(w)
    old, new = [], []
    for t in range(42):
        arch.set_percept(np.zeros((CFG.perception.hue_bins, CFG.camera.width)) if t >= 30
                         else target_in_view())
        w.profile = arch.column_profile()
        w.gate = arch.motor_gate()
        cmd = ctrl.tick(w)
        arch.step(cmd.cos, cmd.failure)
        if t >= 30:
            old.append(bh.target_lost(w))
            new.append(cmd.failure)
    assert sum(e > 0.75 for e in old) >= 8
    assert max(new) < 0.05


@pytest.mark.parametrize("start", [30, 60])
def test_a_loss_longer_than_the_memory_is_a_cod_named_target_memory_lost(start):
    memory, cod, cause, loss = approach(range(start, 10_000))
    assert cod is not None
    assert cause == "target memory lost" and cause in CAUSES
    assert loss  # the loss node drove the CoD (a sensory failure, not the timer)
    span = (cod - start) * TICK
    assert MEMORY_SPAN_TICKS * TICK <= span < 2.0  # after the memory, long before the timer
    assert memory[start + int(MEMORY_SPAN_TICKS) - 6] > 0.9  # held until near its span


def test_the_memory_is_only_consulted_once_it_has_held_the_target():
    """Started with the target out of view, the approach's cause is "target lost"."""
    arch = architecture()
    w = Senses(arch)
    ctrl = bh.Approach(deposit=False)
    arch.start("approach_target")
    ctrl.start(w)
    for _ in range(60):
        w.profile = arch.column_profile()
        w.gate = arch.motor_gate()
        cmd = ctrl.tick(w)
        if arch.step(cmd.cos, cmd.failure) is not None:
            break
    assert cmd.cause == "target lost" and arch.loss_active()


def container_in_view() -> np.ndarray:
    """Colour input of the container in the middle columns (the container field's input)."""
    p = CFG.perception
    counts = np.zeros(CFG.camera.width)
    counts[30:50] = 12.0
    return colour_input(counts, p.input_gain, p.saturation_count)


@dataclass
class CarrySenses(Senses):
    """Approach deposit's senses: both fingers press, the container field is its percept."""

    grip_forces: np.ndarray = field(default_factory=lambda: np.full(2, 10.0))
    container_estimate: np.ndarray | None = field(
        default_factory=lambda: np.array([3.0, 0.0, 0.1]))

    def memory(self) -> float:
        return self.arch.memory("approach_deposit")

    def goal_peak(self) -> float:
        return self.arch.percept_peak("deposit_percept")


def carry(blackout: range, ticks: int = 150) -> tuple[list[float], int | None, str]:
    """Approach deposit on fake senses; the container is out of sight during ``blackout``."""
    arch = architecture()
    w = CarrySenses(arch)
    ctrl = bh.Approach(deposit=True)
    arch.start("approach_deposit")
    ctrl.start(w)
    seen, dark = container_in_view(), np.zeros(CFG.camera.width)
    memory = []
    for t in range(ticks):
        arch.set_deposit_percept(dark if t in blackout else seen)
        w.gate = arch.motor_gate()
        cmd = ctrl.tick(w)
        event = arch.step(cmd.cos, cmd.failure)
        memory.append(arch.memory("approach_deposit"))
        if event is not None:
            assert not event.success
            return memory, t, cmd.cause
    return memory, None, ""


def test_the_container_memory_bridges_0_4_s_and_expires_after_a_long_loss():
    """The container field's resting boost keeps it below threshold without the container's
    colour, so a lost container is a lost percept; its memory bridges 12 ticks, and a loss
    that lasts ends approach deposit on "container memory lost", after the memory's span."""
    memory, cod, _ = carry(range(40, 52))
    assert cod is None and min(memory[40:]) > 0.95
    memory, cod, cause = carry(range(40, 10_000))
    assert cod is not None and cause == "container memory lost" and cause in CAUSES
    assert MEMORY_SPAN_TICKS * TICK <= (cod - 40) * TICK < 2.0
