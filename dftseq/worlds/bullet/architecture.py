"""The neural-dynamic architecture of the youBot: perceptual field and seven EBs (no pybullet).

Built from :mod:`dftseq.dft` elements in one two-phase :class:`~dftseq.dft.Simulator` (dt = one
behaviour tick):

* ``percept`` (hue x image column, eq. (1)): colour-histogram input plus a Gaussian ridge at the
  target hue, local excitation and global inhibition, so only the target colour forms a peak;
* ``search_cos`` (image column): the percept's max over hue plus a preshape over the central
  columns from the visual-search intention, so it peaks only when the target is centred;
* per EB an intention, a CoS and a CoD node (reference dft.md sections 3.2, 3.5, 6.6: task -> int
  +6, int self +2, int -> CoS +3, CoS self +5, CoS/CoD -> int -6, CoD self +5, timer -> CoD +6);
* a ``target_found`` memory node set by the visual-search CoS, and precondition nodes for the
  EBs that need the target (on while the EB is tasked and the memory is off; they drive the CoD,
  so an unmet precondition is a failure, as in the paper).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dftseq.dft import Contract, Gauss, Kernel, Pattern, Simulator, gauss_pattern
from dftseq.spec.bullet_section import Perception
from dftseq.worlds.bullet.perception import hue_ridge

TASK = 6.0
INT_SELF = 2.0
INT_TO_COS = 3.0
COS_SELF = 5.0
COS_TO_INT = -6.0
COD_SELF = 5.0
COD_TO_INT = -6.0
TIMER_TO_COD = 6.0
SENSE_TO_COS = 3.0
PRE_TASK = 5.5
FOUND_TO_PRE = -5.5
PRE_TO_COD = 6.0
FOUND_SELF = 8.0  # memory: stable on-state near u = 3
NODE_TAU = 2.0
THRESHOLD = 0.5
HOLD_TICKS = 3  # ticks a reached CoS is held before the next intention (memories latch)

SEARCH = "visual_search"


@dataclass
class Event:
    """A stable state reached by the active EB: its CoS (success) or its CoD (failure)."""

    success: bool
    precondition: bool  # the CoD came from an unmet precondition


class Architecture:
    """Fields and nodes of all EBs; one behaviour is tasked at a time."""

    def __init__(self, behaviours: Sequence[str], needs_target: set[str], width: int,
                 target_hue: float, cfg: Perception, seed: np.random.SeedSequence) -> None:
        self.behaviours = tuple(behaviours)
        self.needs_target = set(needs_target)
        self.width = int(width)
        self.cfg = cfg
        sim = self.sim = Simulator(dt=1.0, seed=seed)
        hb = cfg.hue_bins
        kern = Kernel((Gauss(cfg.excitation, (cfg.excitation_sigma, cfg.excitation_sigma)),),
                      global_inhibition=cfg.global_inhibition)
        sim.add_field("percept", (hb, width), tau=cfg.tau, h=cfg.h, kernel=kern)
        sim.add_field("search_cos", width, tau=cfg.tau, h=cfg.h)
        self.ridge = hue_ridge(target_hue, hb, width, cfg.ridge_amplitude, cfg.ridge_sigma)
        self.preshape = gauss_pattern((width,), ((width - 1) / 2.0,), cfg.cos_sigma)
        sim.connect("percept", "search_cos", SENSE_TO_COS, Contract(axes=(0,), mode="max"))
        sim.add_node("target_found", tau=1.0, self_excitation=FOUND_SELF)
        for b in self.behaviours:
            sim.add_node(f"int_{b}", tau=NODE_TAU, self_excitation=INT_SELF)
            sim.add_node(f"cos_{b}", tau=NODE_TAU, self_excitation=COS_SELF)
            sim.add_node(f"cod_{b}", tau=NODE_TAU, self_excitation=COD_SELF)
            sim.connect(f"int_{b}", f"cos_{b}", INT_TO_COS)
            sim.connect(f"cos_{b}", f"int_{b}", COS_TO_INT)
            sim.connect(f"cod_{b}", f"int_{b}", COD_TO_INT)
            if b in self.needs_target:
                sim.add_node(f"pre_{b}", tau=NODE_TAU / 2)
                sim.connect("target_found", f"pre_{b}", FOUND_TO_PRE)
                sim.connect(f"pre_{b}", f"cod_{b}", PRE_TO_COD)
        if SEARCH in self.behaviours:
            sim.connect(f"int_{SEARCH}", "search_cos", 3.0, Pattern(self.preshape))
            sim.connect("search_cos", f"cos_{SEARCH}", SENSE_TO_COS, Contract(mode="max"))
            sim.connect(f"cos_{SEARCH}", "target_found", 6.0)
        self.active: str | None = None
        self.ticks = 0
        self.set_percept(np.zeros((hb, width)))

    # ----- control ------------------------------------------------------------------------
    def start(self, behaviour: str) -> None:
        """Task one EB: its intention gets the task input, its timer starts."""
        self.stop()
        self.active = behaviour
        self.ticks = 0
        self.sim.set_input(f"int_{behaviour}", TASK)
        if behaviour in self.needs_target:
            self.sim.set_input(f"pre_{behaviour}", PRE_TASK)

    def stop(self) -> None:
        """Remove the task input and relax the EB's nodes to rest (the memory stays)."""
        if self.active is None:
            return
        b = self.active
        names = [f"int_{b}", f"cos_{b}", f"cod_{b}"] + ([f"pre_{b}"] if b in self.needs_target
                                                         else [])
        for n in names:
            self.sim.set_input(n, 0.0)
            self._rest(n)
        self.sim.fields["search_cos"].u[:] = self.cfg.h
        self.active = None

    def hold(self) -> None:
        """After a CoS: the task input goes, the CoS stays on for a few ticks (memories latch)."""
        if self.active is not None:
            self.sim.set_input(f"int_{self.active}", 0.0)

    def forget(self) -> None:
        """Clear the target memory (scene reset after a failure)."""
        self._rest("target_found")

    def _rest(self, name: str) -> None:
        i = self.sim.element(name).index
        nodes = self.sim.nodes
        nodes.u[i] = nodes.h[i]
        nodes.output[i] = nodes.compute_output()[i]

    def set_percept(self, colour_input: np.ndarray) -> None:
        """The perceptual field's input: colour histogram input plus the target-hue ridge."""
        self.sim.set_input("percept", colour_input + self.ridge)

    def step(self, cos_signal: float, timeout: int) -> Event | None:
        """One tick: sensory CoS evidence (0..1) of the active EB, timer, Euler step."""
        b = self.active
        if b is None:
            self.sim.step()
            return None
        if b != SEARCH:
            self.sim.set_input(f"cos_{b}", SENSE_TO_COS * float(cos_signal))
        if self.output(f"int_{b}") > THRESHOLD:
            self.ticks += 1
        self.sim.set_input(f"cod_{b}", TIMER_TO_COD if self.ticks >= timeout else 0.0)
        self.sim.step()
        if self.output(f"cos_{b}") > THRESHOLD:
            return Event(True, False)
        if self.output(f"cod_{b}") > THRESHOLD:
            pre = b in self.needs_target and self.output(f"pre_{b}") > THRESHOLD
            return Event(False, pre)
        return None

    # ----- reading ------------------------------------------------------------------------
    def output(self, name: str) -> float:
        return float(self.sim.output(name))

    @property
    def found(self) -> bool:
        return self.output("target_found") > THRESHOLD

    def column_profile(self) -> np.ndarray:
        """The percept's output maximised over hue: where the target is in the image."""
        return self.sim.fields["percept"].output.max(axis=0)

    def node_outputs(self) -> np.ndarray:
        return self.sim.nodes.output.copy()

    @property
    def node_names(self) -> list[str]:
        return self.sim.node_names

