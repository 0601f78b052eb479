"""Elementary behaviours (EBs) as neural dynamics: task, intention, CoS, CoD and precondition nodes.

Wiring (node units, h = -5, logistic beta 4; reference/dft.md 3.2, 3.3, 3.5, 6.6):

* ``task`` (tau = dt, a relay): the organiser's selection signal ("go"), drives
  intention +6, CoS +1 and CoD +2.
* ``intention``: self +2; inhibited by its CoS (-6), its CoD (-6) and every precondition node
  (-6.5). With go and nothing else it settles near +3 and drives the behaviour's motor system.
* ``cos``: self +5; intention +2.5, task +1, sensory CoS signal +2.5 (a value in [0, 1], or
  the max of the optional CoS field x2). It ignites only if intended and the sensory condition holds
  (-5+1+2.5+2.5 > 0), then stays on while go is present (a memory) and pushes the intention off:
  the behaviour switches itself off.
* ``cod``: self +5; task +2, timer +4 once the intention has been on for ``timeout`` steps,
  precondition nodes +4. Go alone keeps it off (-3); go plus timer or an unmet precondition
  ignites it (+1); it inhibits the intention and signals the failure state.
* ``precondition`` (tau 5): self +2.5; an external "unmet" signal x6 (the abstract world
  reports it), plus one node per prerequisite EB wired by :func:`add_precondition`: driven by
  this EB's task +6.5 and inhibited -6.5 by the prerequisite's CoS-memory node (on after the
  prerequisite's CoS, reset by the failure node). So it is on only while this EB is selected
  and its prerequisite has not been met.

A CoS or CoD node above threshold (u > 0) is the stable state the learner sees.

Optional fields: an intention field over the behaviour's own dimension (boosted by the
intention node, external input selects the peak; its output drives motors) and a CoS field
(sensory input plus a preshape by the intention node or field; max-projected onto the CoS
node). See docs/neural.md.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from dftseq.dft import Contract, Kernel, Pattern, Sigmoid, Simulator, Smooth

THRESHOLD = 0.0


@dataclass(frozen=True)
class EBParams:
    """Node constants of an elementary behaviour (time constants and ``timeout`` in units of
    simulated time, i.e. time steps when dt = 1)."""

    tau: float = 10.0
    h: float = -5.0
    beta: float = 4.0
    sigmoid: str = "logistic"
    noise: float = 0.0
    go: float = 10.0  # task-node stimulus when selected (task relay settles at h + go)
    task_to_intention: float = 6.0
    intention_self: float = 2.0
    cos_to_intention: float = -6.0
    cod_to_intention: float = -6.0
    precondition_to_intention: float = -6.5
    task_to_cos: float = 1.0
    intention_to_cos: float = 2.5
    cos_self: float = 5.0
    cos_signal: float = 2.5
    task_to_cod: float = 2.0
    cod_self: float = 5.0
    timer_to_cod: float = 4.0
    precondition_to_cod: float = 4.0
    timeout: int = 200
    precondition_tau: float = 5.0  # faster than the intention, so it blocks before onset
    precondition_self: float = 2.5
    precondition_signal: float = 6.0
    task_to_precondition: float = 6.5
    memory_to_precondition: float = -6.5
    memory_tau: float = 2.0  # fast, so a brief CoS is remembered
    memory_bias: float = 2.5
    memory_self: float = 4.5
    cos_to_memory: float = 6.0
    failure_to_memory: float = -6.0
    cod_to_failure: float = 6.0
    failure_self: float = 4.0

    @property
    def node_sigmoid(self) -> Sigmoid:
        return Sigmoid(self.sigmoid, self.beta)


@dataclass(frozen=True)
class FieldSpec:
    """An optional intention or CoS field of an EB."""

    shape: tuple[int, ...]
    tau: float = 10.0
    h: float = -5.0
    kernel: Kernel | None = None
    noise: float = 0.0
    boost: float = 3.0  # intention node -> field (homogeneous), or preshape amplitude
    preshape: np.ndarray | None = None  # CoS field: pattern x intention node (else smoothed
    preshape_sigma: float = 2.5  # intention field output, amplitude ``boost``)
    to_node: float = 2.0  # CoS field max -> CoS node


@dataclass
class ElementaryBehaviour:
    """Handles (element names) of one EB inside a :class:`~dftseq.dft.Simulator`."""

    name: str
    params: EBParams
    task: str
    intention: str
    cos: str
    cod: str
    precondition: str
    intention_field: str | None = None
    cos_field: str | None = None
    memory: str | None = None  # CoS-memory node, created when another EB depends on this one
    timer: float = 0.0
    prerequisites: list[str] = field(default_factory=list)
    # world coupling, evaluated by BehaviourSystem.step every tick (optional):
    cos_source: Callable[[Simulator], float | np.ndarray] | None = None  # sensory CoS signal
    motor: Callable[[ElementaryBehaviour, Simulator], None] | None = None  # after each step

    # -- signals from the world / organiser (persist until changed) --------------------------
    def set_go(self, sim: Simulator, on: bool) -> None:
        sim.set_input(self.task, self.params.go if on else 0.0)

    def set_cos_signal(self, sim: Simulator, value: float | np.ndarray) -> None:
        """The sensory CoS input: a value in [0, 1], or an array for the CoS field."""
        if self.cos_field is not None:
            sim.set_input(self.cos_field, value)
        else:
            sim.set_input(self.cos, self.params.cos_signal * float(value))

    def set_precondition_unmet(self, sim: Simulator, unmet: bool) -> None:
        sim.set_input(self.precondition, self.params.precondition_signal if unmet else 0.0)

    # -- the timer of the CoD (called once per step, before Simulator.step) ------------------
    def update_timer(self, sim: Simulator) -> None:
        """T accumulates dt per step while the intention output (as read in the last step) is
        >= 0.5 and resets when it is below; at T >= ``timeout`` the timer drives the CoD."""
        if sim.output(self.intention) >= 0.5:
            self.timer += sim.dt
        else:
            self.timer = 0.0
        on = self.timer >= self.params.timeout
        sim.set_input(self.cod, self.params.timer_to_cod if on else 0.0)

    # -- reading -----------------------------------------------------------------------------
    def active(self, sim: Simulator) -> bool:
        return sim.activation(self.intention) > THRESHOLD

    def satisfied(self, sim: Simulator) -> bool:
        return sim.activation(self.cos) > THRESHOLD

    def dissatisfied(self, sim: Simulator) -> bool:
        return sim.activation(self.cod) > THRESHOLD


def build_eb(sim: Simulator, name: str, params: EBParams = EBParams(), failure: str | None = None,
             intention_field: FieldSpec | None = None,
             cos_field: FieldSpec | None = None) -> ElementaryBehaviour:
    """Add the nodes (and optional fields) of one EB to ``sim``; CoD -> ``failure`` if given."""
    p, sig = params, params.node_sigmoid
    nm = {k: f"{name}.{k}" for k in ("task", "intention", "cos", "cod", "precondition")}
    sim.add_node(nm["task"], tau=sim.dt, h=p.h, sigmoid=sig)
    sim.add_node(nm["intention"], p.tau, p.h, sig, p.intention_self, p.noise)
    sim.add_node(nm["cos"], p.tau, p.h, sig, p.cos_self, p.noise)
    sim.add_node(nm["cod"], p.tau, p.h, sig, p.cod_self, p.noise)
    sim.add_node(nm["precondition"], p.precondition_tau, p.h, sig, p.precondition_self, p.noise)
    for src, dst, w in [
        ("task", "intention", p.task_to_intention), ("cos", "intention", p.cos_to_intention),
        ("cod", "intention", p.cod_to_intention),
        ("precondition", "intention", p.precondition_to_intention),
        ("task", "cos", p.task_to_cos), ("intention", "cos", p.intention_to_cos),
        ("task", "cod", p.task_to_cod), ("precondition", "cod", p.precondition_to_cod),
    ]:
        sim.connect(nm[src], nm[dst], w)
    if failure is not None:
        sim.connect(nm["cod"], failure, p.cod_to_failure)
    eb = ElementaryBehaviour(name, p, **nm)
    if intention_field is not None:
        eb.intention_field = _add_field(sim, f"{name}.intention_field", intention_field)
        sim.connect(nm["intention"], eb.intention_field, intention_field.boost)
    if cos_field is not None:
        eb.cos_field = _add_field(sim, f"{name}.cos_field", cos_field)
        if cos_field.preshape is not None:
            sim.connect(nm["intention"], eb.cos_field, cos_field.boost,
                        Pattern(cos_field.preshape))
        elif eb.intention_field is not None:
            sim.connect(eb.intention_field, eb.cos_field, cos_field.boost,
                        Smooth(cos_field.shape, cos_field.preshape_sigma))
        sim.connect(eb.cos_field, nm["cos"], cos_field.to_node, Contract(mode="max"))
    return eb


def _add_field(sim: Simulator, name: str, spec: FieldSpec) -> str:
    sim.add_field(name, spec.shape, spec.tau, spec.h, kernel=spec.kernel, noise=spec.noise)
    return name


def add_failure_node(sim: Simulator, params: EBParams = EBParams(),
                     name: str = "failure") -> str:
    """The shared failure-state node, driven by every CoD."""
    sim.add_node(name, params.tau, params.h, params.node_sigmoid, params.failure_self,
                 params.noise)
    return name


def add_precondition(sim: Simulator, eb: ElementaryBehaviour, prerequisite: ElementaryBehaviour,
                     failure: str | None = None) -> str:
    """``eb`` needs ``prerequisite``'s CoS first: a precondition node blocks ``eb`` until then.

    Creates the prerequisite's CoS-memory node (once): on after its CoS, reset by ``failure``.
    """
    p, sig = eb.params, eb.params.node_sigmoid
    if prerequisite.memory is None:
        q = prerequisite.params
        prerequisite.memory = f"{prerequisite.name}.memory"
        sim.add_node(prerequisite.memory, q.memory_tau, q.h, q.node_sigmoid, q.memory_self,
                     q.noise)
        sim.set_input(prerequisite.memory, q.memory_bias)
        sim.connect(prerequisite.cos, prerequisite.memory, q.cos_to_memory)
        if failure is not None:
            sim.connect(failure, prerequisite.memory, q.failure_to_memory)
    node = f"{eb.name}.needs.{prerequisite.name}"
    sim.add_node(node, p.precondition_tau, p.h, sig, p.precondition_self, p.noise)
    sim.connect(eb.task, node, p.task_to_precondition)
    sim.connect(prerequisite.memory, node, p.memory_to_precondition)
    sim.connect(node, eb.intention, p.precondition_to_intention)
    sim.connect(node, eb.cod, p.precondition_to_cod)
    eb.prerequisites.append(prerequisite.name)
    return node


@dataclass
class BehaviourSystem:
    """A set of EBs plus the shared failure node in one simulator (the neural architecture)."""

    sim: Simulator
    ebs: list[ElementaryBehaviour]
    failure: str

    @classmethod
    def build(cls, names: Sequence[str], params: EBParams = EBParams(), dt: float = 1.0,
              seed: int | np.random.SeedSequence | None = 0,
              sim: Simulator | None = None) -> BehaviourSystem:
        sim = sim if sim is not None else Simulator(dt=dt, seed=seed)
        failure = add_failure_node(sim, params)
        ebs = [build_eb(sim, n, params, failure) for n in names]
        return cls(sim, ebs, failure)

    def eb(self, name: str) -> ElementaryBehaviour:
        for e in self.ebs:
            if e.name == name:
                return e
        raise KeyError(f"no behaviour named {name!r}")

    def select(self, index: int | None) -> None:
        """Give the go signal to EB ``index`` only (None: release every EB)."""
        for i, e in enumerate(self.ebs):
            e.set_go(self.sim, i == index)

    def step(self) -> None:
        """Sensory callbacks and timers, one two-phase Euler step, then motor callbacks."""
        for e in self.ebs:
            if e.cos_source is not None:
                e.set_cos_signal(self.sim, e.cos_source(self.sim))
            e.update_timer(self.sim)
        self.sim.step()
        for e in self.ebs:
            if e.motor is not None:
                e.motor(e, self.sim)

    def stable_state(self, index: int) -> str | None:
        """'cos' or 'cod' if EB ``index`` has reached a stable end state, else None."""
        e = self.ebs[index]
        if e.satisfied(self.sim):
            return "cos"
        if e.dissatisfied(self.sim):
            return "cod"
        return None

    def settled(self, index: int) -> bool:
        """EB ``index``'s CoS and CoD are below threshold again (ready to be selected)."""
        return self.stable_state(index) is None
