"""The youBot's neural-dynamic architecture: perceptual field plus its EBs (no pybullet).

Everything lives in one two-phase :class:`~dftseq.dft.Simulator` (dt = one behaviour tick):

* ``percept`` (hue x image column, eq. (1)): colour-histogram input plus a Gaussian ridge at the
  hue of the selected EB's block (the paper's colour ridge; it stays until another EB is
  selected), local excitation and global inhibition, so only that colour forms a peak
  (reference dft.md section 3.6);
* the EBs of :mod:`dftseq.behavior.eb` (task, intention, CoS, CoD, precondition nodes, shared
  failure node). Visual search has a CoS field over the image columns, fed by the percept's max
  over hue and preshaped by its intention over the central columns, so its CoS ignites only
  when the target is centred. The EBs that need the target (approach, orient, reach) have a
  precondition on the CoS memory of the visual search bound to the same block (or on the
  behaviours the task's ``preconditions`` name), which the failure node resets;
* visual search's **heading intention field** over the body-frame heading direction [-pi, pi):
  boosted by its intention node, fed by the percept's column output mapped onto the columns'
  bearings, so its peak (when the target is seen) sets the turning attractor;
* ``deposit_percept`` (1-D over the image columns): pixels of the container's colour, so
  approach deposit finds the container as approach target finds the block;
* one **loss node** per EB, driven by the EB's graded sensory failure evidence (object lost,
  target lost, collision) together with its intention; it drives the CoD like the timer does;
* a **working memory** for each approach EB (issue 19 item 3): a node with self-excitation,
  switched on by its percept's peak (the target field's, the container field's) gated by the
  EB's intention, and self-sustained while intended when the percept is gone (reference
  sequences-tests-clusters.md, "DFT working memory"). An **absence node** (slow, tau
  :data:`ABSENCE_TAU`) integrates memory-without-percept and inhibits the memory once above
  threshold, so the memory bridges a short loss of the percept and expires after about
  :data:`MEMORY_SPAN_TICKS`.

Motor gating: every motor command of the active EB is multiplied by :meth:`motor_gate`, the
intention node's sigmoid output rectified at threshold, ``max(0, 2 f(u) - 1)``: exactly zero
while the intention is below threshold, fading in and out with the node.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dftseq.behavior.eb import (
    BehaviourSystem,
    EBParams,
    FieldSpec,
    add_failure_node,
    add_precondition,
    build_eb,
)
from dftseq.bullet.perception import hue_ridge
from dftseq.dft import Contract, Gauss, Kernel, Simulator, gauss_pattern
from dftseq.spec.binding import SEARCH
from dftseq.spec.bullet_section import Perception

PERCEPT = "percept"
DEPOSIT = "approach_deposit"
DEPOSIT_PERCEPT = "deposit_percept"
PERCEPT_TO_COS_FIELD = 3.0
MAX_RELAX_TICKS = 50
DEPOSIT_BOOST = 2.0  # container field: -5 + 2 + colour input (<= 4) > 0 where it is seen
HEADING_SAMPLES = 72  # heading field resolution: 5 degrees
HEADING_INPUT = 5.0  # percept column output -> heading field
LOSS_INPUT = 4.0  # failure evidence (0..1) -> loss node; intention adds +2, threshold needs both
LOSS_TO_COD = 4.0
# working memory of the approaches (node units, h = -5): on while intended and once seen
MEMORY_OF = {"approach_target": PERCEPT, "approach_deposit": DEPOSIT_PERCEPT}
MEMORY_SELF = 4.0  # self-excitation: -5 + 2 (intention) + 4 > 0 sustains; -5 + 4 < 0 does not
MEMORY_INTENTION = 2.0
MEMORY_INPUT = 4.0  # percept peak (0..1) -> memory: -5 + 2 + 4 > 0 switches it on
ABSENCE_TAU = 25.0  # ticks: the absence node integrates slowly
ABSENCE_INPUT = 7.0  # memory output -> absence; the percept's peak cancels it (x -7)
ABSENCE_TO_MEMORY = -8.0  # an absence above threshold switches the memory off
# the memory's span: the absence node crosses 0 after tau ln(7 / (7 - 5)) = 31 ticks (1.04 s)
MEMORY_SPAN_TICKS = ABSENCE_TAU * float(np.log(ABSENCE_INPUT / (ABSENCE_INPUT - 5.0)))


def heading_angles(n: int = HEADING_SAMPLES) -> np.ndarray:
    """Body-frame headings (rad, counter-clockwise) of the heading field's samples."""
    return -np.pi + 2 * np.pi * (np.arange(n) + 0.5) / n


@dataclass(frozen=True)
class EBWiring:
    """What the architecture needs of one EB: name, kind (spec/binding.py), the hue of the
    block it acts on (the perceptual ridge while it is selected) and the EBs whose CoS
    memory its precondition needs."""

    name: str
    kind: str
    hue: float
    needs: tuple[str, ...] = ()


@dataclass
class Event:
    """A stable state reached by the active EB: its CoS (success) or its CoD (failure)."""

    success: bool
    precondition: bool  # the CoD came with an unmet precondition


def eb_params(timeout: int) -> EBParams:
    """Node constants for the robot: fast nodes (tau 2 ticks), the task's CoD timer."""
    return EBParams(tau=2.0, precondition_tau=1.0, memory_tau=1.0, timeout=int(timeout))


class Architecture:
    """Fields and EB nodes; the organiser gives the go signal to one EB at a time."""

    def __init__(self, wiring: Sequence[EBWiring], width: int, cfg: Perception, timeout: int,
                 seed: np.random.SeedSequence) -> None:
        self.wiring = tuple(wiring)
        self.behaviours = tuple(w.name for w in self.wiring)
        self.kinds = tuple(w.kind for w in self.wiring)
        self.cfg = cfg
        sim = self.sim = Simulator(dt=1.0, seed=seed)
        hb = cfg.hue_bins
        kern = Kernel((Gauss(cfg.excitation, (cfg.excitation_sigma, cfg.excitation_sigma)),),
                      global_inhibition=cfg.global_inhibition)
        sim.add_field(PERCEPT, (hb, width), tau=cfg.tau, h=cfg.h, kernel=kern)
        self.ridges = {w.hue: hue_ridge(w.hue, hb, width, cfg.ridge_amplitude, cfg.ridge_sigma)
                       for w in self.wiring}
        self.ridge = self.ridges[self.wiring[0].hue]  # the selected EB's target hue
        params = eb_params(timeout)
        failure = add_failure_node(sim, params)
        preshape = gauss_pattern((width,), ((width - 1) / 2.0,), cfg.cos_sigma)
        ebs = []
        for w in self.wiring:
            cos_field = heading = None
            if w.kind == SEARCH:
                cos_field = FieldSpec((width,), tau=cfg.tau, h=cfg.h, boost=3.0,
                                      preshape=preshape, to_node=2.0)
                heading = FieldSpec((HEADING_SAMPLES,), tau=cfg.tau, h=cfg.h, boost=3.0,
                                    kernel=Kernel((Gauss(4.0, 2.0),), global_inhibition=-0.3))
            eb = build_eb(sim, w.name, params, failure, intention_field=heading,
                          cos_field=cos_field)
            sim.add_node(f"{w.name}.loss", params.tau, params.h, params.node_sigmoid)
            sim.connect(eb.intention, f"{w.name}.loss", 2.0)
            sim.connect(f"{w.name}.loss", eb.cod, LOSS_TO_COD)
            ebs.append(eb)
        sim.add_field(DEPOSIT_PERCEPT, (width,), tau=cfg.tau, h=cfg.h,
                      kernel=Kernel((Gauss(4.0, 1.5),), global_inhibition=-0.05))
        self.system = BehaviourSystem(sim, ebs, failure)
        self.searches = [w.name for w in self.wiring if w.kind == SEARCH]
        self.memories = {w.name: MEMORY_OF[w.kind] for w in self.wiring if w.kind in MEMORY_OF}
        for name in self.memories:
            self._add_memory(name, params)
        for w in self.wiring:  # the container field is boosted more while intended
            if w.kind == DEPOSIT:
                sim.connect(self.system.eb(w.name).intention, DEPOSIT_PERCEPT, 1.5)
        for name in self.searches:
            sim.connect(PERCEPT, self.system.eb(name).cos_field, PERCEPT_TO_COS_FIELD,
                        Contract(axes=(0,), mode="max"))
        for w in sorted(self.wiring, key=lambda w: w.name):
            for needed in w.needs:
                add_precondition(sim, self.system.eb(w.name), self.system.eb(needed), failure)
        self.index = {n: i for i, n in enumerate(self.behaviours)}
        self._loss_nodes = [f"{eb.name}.loss" for eb in self.system.ebs]
        self._memory_nodes = [(field_name, self.system.eb(name).intention, f"{name}.memory",
                               f"{name}.absence") for name, field_name in self.memories.items()]
        self.active: int | None = None
        self.container_seen = 0.0
        self.set_percept(np.zeros((hb, width)))

    def _add_memory(self, name: str, params: EBParams) -> None:
        """Working memory and absence node of approach EB ``name``."""
        sim, sig = self.sim, params.node_sigmoid
        mem, gone = f"{name}.memory", f"{name}.absence"
        sim.add_node(mem, params.tau, params.h, sig, MEMORY_SELF)
        sim.add_node(gone, ABSENCE_TAU, params.h, sig)
        sim.connect(self.system.eb(name).intention, mem, MEMORY_INTENTION)
        sim.connect(mem, gone, ABSENCE_INPUT)
        sim.connect(gone, mem, ABSENCE_TO_MEMORY)

    # ----- control ------------------------------------------------------------------------
    def start(self, behaviour: str) -> None:
        """The go signal to one EB (its timer starts when its intention is on)."""
        self.active = self.index[behaviour]
        self.ridge = self.ridges[self.wiring[self.active].hue]  # bias to its target's colour
        self.system.select(self.active)

    def release(self) -> None:
        """Withdraw the go signal; the EB's CoS/CoD relax (memories stay)."""
        self.system.select(None)

    def settled(self) -> bool:
        return self.active is None or self.system.settled(self.active)

    def finish(self) -> None:
        self.active = None

    def forget(self) -> None:
        """All nodes and fields to rest (scene reset): no memory of the target."""
        self.system.select(None)
        self.sim.reset()  # clears stimuli too: restore the CoS-memory biases
        self.container_seen = 0.0
        for eb in self.system.ebs:
            eb.timer = 0.0
            if eb.memory is not None:
                self.sim.set_input(eb.memory, eb.params.memory_bias)
        self.active = None

    def remember_target(self, search_name: str | None = None) -> None:
        """Switch a visual search's CoS memory on (staging: as if the search had succeeded);
        default: the first visual search."""
        search = self.system.eb(search_name or self.searches[0])
        if search.memory is not None:
            i = self.sim.element(search.memory).index
            self.sim.nodes.u[i] = 3.0
            self.sim.nodes.output = self.sim.nodes.compute_output()

    def set_percept(self, colour_input: np.ndarray) -> None:
        """The perceptual field's input: colour-histogram input plus the target-hue ridge."""
        self.sim.set_input(PERCEPT, colour_input + self.ridge)

    def set_deposit_percept(self, colour_input: np.ndarray) -> None:
        """Input of the container field: the container colour's saturating column counts on
        a resting boost (so the container is noticed whenever it is in view)."""
        self.sim.set_input(DEPOSIT_PERCEPT, colour_input + DEPOSIT_BOOST)
        self.container_seen = min(1.0, float(colour_input.max()) / self.cfg.input_gain)

    def set_heading_input(self, bearings: np.ndarray) -> None:
        """Project the percept's column output onto the heading field (column -> bearing)."""
        if not self.searches:
            return
        prof = self.column_profile()
        ang = heading_angles()
        idx = np.clip(np.searchsorted(ang, bearings), 0, ang.size - 1)
        x = np.zeros(ang.size)
        np.maximum.at(x, idx, prof)
        for name in self.searches:
            self.sim.set_input(self.system.eb(name).intention_field, HEADING_INPUT * x)

    def heading_output(self) -> np.ndarray:
        """The heading field output over :func:`heading_angles` of the active visual search
        (else of the first)."""
        b = self.active
        name = self.behaviours[b] if b is not None and self.kinds[b] == SEARCH \
            else self.searches[0]
        return self.sim.fields[self.system.eb(name).intention_field].output

    def motor_gate(self) -> float:
        """The active EB's intention output rectified at threshold: max(0, 2 f(u) - 1)."""
        if self.active is None:
            return 0.0
        eb = self.system.ebs[self.active]
        f = float(eb.params.node_sigmoid(self.sim.activation(eb.intention)))
        return max(0.0, 2.0 * f - 1.0)

    def step(self, cos_signal: float, failure_signal: float = 0.0) -> Event | None:
        """One tick: the active EB's graded sensory CoS and failure evidence (0..1), timers,
        Euler step."""
        b, sim = self.active, self.sim
        for i, loss in enumerate(self._loss_nodes):
            sim.set_input(loss, LOSS_INPUT * failure_signal if i == b else 0.0)
        for field_name, intention, memory, absence in self._memory_nodes:
            peak = self.percept_peak(field_name)
            intended = float(sim.output(intention))
            sim.set_input(memory, MEMORY_INPUT * peak * intended)
            sim.set_input(absence, -ABSENCE_INPUT * peak)
        if b is not None and self.kinds[b] != SEARCH:
            self.system.ebs[b].set_cos_signal(self.sim, cos_signal)
        self.system.step()
        if b is None:
            return None
        state = self.system.stable_state(b)
        if state is None:
            return None
        eb = self.system.ebs[b]
        pre = any(self.sim.activation(f"{eb.name}.needs.{p}") > 0 for p in eb.prerequisites)
        return Event(state == "cos", pre and state == "cod")

    # ----- reading ------------------------------------------------------------------------
    def loss_active(self) -> bool:
        """The active EB's loss node is above threshold (sensory failure evidence drives its
        CoD)."""
        if self.active is None:
            return False
        return self.sim.activation(f"{self.behaviours[self.active]}.loss") > 0.0

    def percept_peak(self, field_name: str) -> float:
        """Whether the goal is in view (0..1): the target field's peak output, capped at 1;
        for the container field, its colour input's peak / ``input_gain`` - that field
        sustains its peak while approach deposit boosts it, so its output says where the
        container was seen last, not that it is in view."""
        if field_name == PERCEPT:
            return min(1.0, float(self.column_profile().max()))
        return self.container_seen

    def memory(self, behaviour: str) -> float:
        """The output of approach EB ``behaviour``'s working memory (0 without one)."""
        if behaviour not in self.memories:
            return 0.0
        return float(self.sim.output(f"{behaviour}.memory"))

    def column_profile(self) -> np.ndarray:
        """The percept's output maximised over hue: where the target is in the image."""
        return self.sim.fields[PERCEPT].output.max(axis=0)

    def deposit_profile(self) -> np.ndarray:
        """The container field's output: where the container is in the image."""
        return self.sim.fields[DEPOSIT_PERCEPT].output

    @property
    def found(self) -> bool:
        """The first visual search's CoS memory is on (its target was found)."""
        search = self.system.eb(self.searches[0]) if self.searches else None
        return bool(search and search.memory and self.sim.activation(search.memory) > 0)

    @property
    def node_names(self) -> list[str]:
        return self.sim.node_names

    def node_activations(self) -> np.ndarray:
        return self.sim.nodes.u.copy()
