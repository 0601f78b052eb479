"""The task's ``neural:`` section: the DFT elementary behaviours of ``agent: neural``.

Every value has a default (reference/dft.md sections 3 and 6, retuned for the logistic
sigmoid), so ``agent: neural`` with no section runs the standard node-only architecture.
Times are in time steps; the CoD timer defaults to the task's ``failure.timeout``.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, StrictBool

from dftseq.spec.base import Positive, StrictModel


class NodeWeights(StrictModel):
    """Couplings of one elementary behaviour's nodes (node units; h = resting level)."""

    go: float = Field(10.0, description="Stimulus of the task node while the EB is selected.")
    task_to_intention: float = Field(6.0, description="Task node -> intention node.")
    intention_self: float = Field(2.0, description="Intention node self-excitation.")
    cos_to_intention: float = Field(-6.0, description="CoS -> intention (self-termination).")
    cod_to_intention: float = Field(-6.0, description="CoD -> intention.")
    precondition_to_intention: float = Field(-6.5, description="Precondition node -> intention.")
    task_to_cos: float = Field(1.0, description="Task node -> CoS node.")
    intention_to_cos: float = Field(2.5, description="Intention -> CoS node (the preshape).")
    cos_self: float = Field(5.0, description="CoS self-excitation (a memory while selected).")
    cos_signal: float = Field(2.5, description="Sensory CoS signal (0..1) -> CoS node.")
    task_to_cod: float = Field(2.0, description="Task node -> CoD node.")
    cod_self: float = Field(5.0, description="CoD self-excitation.")
    timer_to_cod: float = Field(4.0, description="Timer past the timeout -> CoD node.")
    precondition_to_cod: float = Field(4.0, description="Precondition node -> CoD node.")
    precondition_tau: Positive = Field(5.0, description="Time constant of precondition nodes.")
    precondition_self: float = Field(2.5, description="Precondition node self-excitation.")
    precondition_signal: float = Field(6.0, description="World's 'unmet' signal -> precondition.")
    cod_to_failure: float = Field(6.0, description="Every CoD -> the failure node.")
    failure_self: float = Field(4.0, description="Failure node self-excitation.")


class CompetitionSection(StrictModel):
    """``selection: competitive``: selection nodes driven by the weights plus noise."""

    tau: Positive = Field(5.0, description="Time constant of the selection nodes.")
    bias: float = Field(5.5, description="Common input to every selection node.")
    gain: float = Field(2.0, description="Weight row scaled to [-1, 0] (best = 0) times this.")
    self_excitation: float = Field(2.0, description="Selection node self-excitation.")
    inhibition: float = Field(6.0, ge=0.0, description="Mutual inhibition between nodes.")
    noise: float = Field(8.0, ge=0.0, description="Noise amplitude per unit of epsilon.")
    noise_floor: float = Field(0.5, ge=0.0, description="Noise amplitude at epsilon = 0.")
    max_steps: int = Field(500, ge=1, description="Time steps before the leader is taken.")


class NeuralLog(StrictModel):
    """Which activity goes to data.h5 ``fields/``."""

    trials: list[Annotated[int, Field(ge=0)]] = Field(
        default_factory=lambda: [0], description="Global trial indices whose activity is logged."
    )
    window: int = Field(
        40, ge=0,
        description="Node activations are logged for the first and the last `window` "
        "transitions of the run (exploration and exploitation, the paper's Fig. 5).",
    )
    decimation: int = Field(1, ge=1, description="Keep every n-th time step of the activations.")
    timeline: StrictBool = Field(
        True, description="Log every attempt (behaviour, start, end, outcome)."
    )


class NeuralSection(StrictModel):
    """Neural dynamics of the elementary behaviours (``agent: neural``)."""

    dt: Positive = Field(1.0, description="Euler step, in time steps.")
    tau: Positive = Field(10.0, description="Time constant of intention, CoS and CoD nodes.")
    resting_level: float = Field(-5.0, lt=0.0, description="Resting level h of every node.")
    sigmoid: Literal["logistic", "abs"] = Field("logistic", description="Output non-linearity.")
    beta: Positive = Field(4.0, description="Sigmoid steepness.")
    noise: float = Field(0.1, ge=0.0, description="Noise amplitude q of every node (sqrt(dt)).")
    timer: int | None = Field(
        None, ge=1, description="CoD timer in time steps; null = the task's failure.timeout."
    )
    nodes: NodeWeights = Field(default_factory=NodeWeights)
    selection: Literal["egreedy", "competitive"] = Field(
        "egreedy",
        description="egreedy = the learner's epsilon-greedy choice (the paper); competitive = "
        "a neural competition driven by the weights plus epsilon-scaled noise.",
    )
    competition: CompetitionSection = Field(default_factory=CompetitionSection)
    max_attempt_steps: int = Field(
        20_000, ge=10, description="Safety limit on the time steps of one attempt."
    )
    log: NeuralLog = Field(default_factory=NeuralLog)
