"""The task schema: typed, validated pydantic models with every default in one place.

A task names the behaviours, the rewarding sequence, the world, the failure model,
rewards and shaping, the learner, exploration, the run length and the seed. Key paths
such as ``learner.alpha`` or ``reward.shaping.enabled`` are the names used by
``--set``, sweeps and the docs.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Discriminator, Field, StrictBool, Tag

from dftseq.spec.base import AsTuple, Probability, StrictModel
from dftseq.spec.binding import Binding, BoundEntry, entry_name, resolve_bindings
from dftseq.spec.bullet_section import BulletSection
from dftseq.spec.neural_section import NeuralSection

Name = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$")]
DurationRange = Annotated[tuple[Annotated[int, Field(ge=1)], Annotated[int, Field(ge=1)]],
                          AsTuple]
MAX_SEED = 2**63 - 1  # seeds are int64 in the engine and in HDF5 attributes
MAX_COUNT = 10**12  # transitions, checkpoint intervals: far beyond any run, within int64



def _entry_tag(value: object) -> str:
    return "bound" if isinstance(value, dict) else "plain"


#: a ``behaviours:`` entry: a plain name or ``{kind: {target: ..., ...}}`` (spec/binding.py)
BehaviourEntry = Annotated[Annotated[Name, Tag("plain")] | Annotated[BoundEntry, Tag("bound")],
                           Discriminator(_entry_tag)]
UNION_TAGS = ("plain", "bound")  # pydantic puts them into error locations; the loader drops them

FAILURE_STATE = "failure"
DEFAULT_DURATION = (20, 120)  # time steps of a success when ``durations`` has no entry


class Shaping(StrictModel):
    """Intermediate rewards for correct steps of the sequence (the paper's shaping)."""

    enabled: StrictBool = Field(True, description="Give rewards for correct intermediate steps.")
    step: float = Field(1.0, ge=0.0, description="Reward after each correct step after the first.")
    reward_first: StrictBool = Field(
        False, description="Also reward the first correct step (the paper does not)."
    )
    potential: float = Field(
        0.0, ge=0.0,
        description="Potential-based shaping (Ng, Harada & Russell 1999; not the paper, "
        "independent of `enabled`): the learner also receives gamma*Phi(s') - Phi(s) with "
        "Phi(s) = potential x the sequence progress the stable state s reveals (k at the "
        "CoS of the k-th behaviour of the sequence, 0 elsewhere and after the goal). 0 = off.",
    )


class Reward(StrictModel):
    """Rewards: the final reward for completing the sequence, plus optional shaping."""

    final: float = Field(100.0, gt=0.0, description="Reward when the whole sequence completes.")
    shaping: Shaping = Field(default_factory=Shaping)


class Learner(StrictModel):
    """The learner and its parameters (paper: alpha, gamma, lambda; eq. 2)."""

    kind: Literal["tlearn", "sarsa", "qlambda"] = Field(
        "tlearn",
        description="tlearn = T(lambda), sarsa = SARSA(lambda), qlambda = Watkins Q(lambda).",
    )
    alpha: float = Field(0.05, gt=0.0, le=1.0, description="Learning rate.")
    gamma: float = Field(0.5, ge=0.0, le=1.0, description="Discount factor.")
    lambda_: float = Field(
        0.95, alias="lambda", ge=0.0, le=1.0, description="Eligibility-trace decay (0 = no trace)."
    )
    trace: Literal["replacing", "accumulating", "replacing_clear"] = Field(
        "replacing", description="Eligibility-trace kind."
    )
    ties: Literal["random", "first"] = Field(
        "random",
        description="Greedy tie-breaking: uniformly among equal maxima, or the lowest index.",
    )
    bootstrap: Literal["realised", "max"] = Field(
        "realised",
        description="tlearn only: bootstrap on the realised next transition T(s',s'') "
        "(eq. 2) or on max T(s',.) (unconfirmed variant).",
    )
    initial_value: float = Field(0.0, description="Initial value of every table entry.")
    trace_cutoff: float = Field(
        1e-12, ge=0.0, lt=1.0, description="Traces below this are set to zero."
    )


class Exploration(StrictModel):
    """epsilon-greedy: epsilon starts at epsilon0, times decay after every transition."""

    epsilon0: Probability = Field(0.999, description="Initial random-choice probability.")
    decay: float = Field(0.9999, gt=0.0, le=1.0, description="Factor per behavioural transition.")
    epsilon_min: Probability = Field(0.0, description="Floor of epsilon.")
    per_state: StrictBool = Field(
        False,
        description="One epsilon per state (not the paper): each starts at epsilon0 and is "
        "multiplied by decay after each choice made in that state, so exploration decays "
        "with the state's visits and stays high where the learner has rarely been.",
    )


class Run(StrictModel):
    """How long and how many: trials are independent learners with their own streams."""

    trials: int = Field(100, ge=1, description="Independent learning trials.")
    transitions: int = Field(20_000, ge=1, le=MAX_COUNT,
                             description="Behavioural transitions per trial.")
    seed: int = Field(
        0, ge=0, le=MAX_SEED,
        description="Root seed; trial i uses SeedSequence(seed, spawn_key=(i,)).",
    )
    checkpoint_every: int = Field(
        200, ge=1, le=MAX_COUNT,
        description="Transitions between metric checkpoints (and resume points).",
    )


class Failure(StrictModel):
    """The (state x behaviour) failure model of the abstract world.

    ``p(s, b)`` is looked up in ``from[s][b]``, then ``anywhere[b]``, then ``default``.
    Failures end in the failure state through the timer CoD after ``timeout`` steps.
    """

    default: Probability = Field(1.0, description="Failure probability of unlisted pairs.")
    anywhere: dict[str, Probability] = Field(
        default_factory=dict,
        description="Behaviours possible from every state, with their failure probability.",
    )
    from_: dict[str, dict[str, Probability]] = Field(
        default_factory=dict,
        alias="from",
        description="Explicit pairs: from-state -> {behaviour: failure probability}.",
    )
    timeout: int = Field(200, ge=1, description="Time steps until the timer CoD fires.")
    ends_episode: StrictBool = Field(
        False, description="Whether a failure ends the learner's episode (paper: no)."
    )


class Log(StrictModel):
    """What the run records besides the curves."""

    events: StrictBool = Field(False, description=(
        "Write the transition event log to data.h5 (transition engine and youBot; the neural "
        "agent logs its trials' transitions in fields/timeline instead)."))
    values: StrictBool = Field(True, description="Write value tables at every checkpoint.")


class TaskSpec(StrictModel):
    """A dftseq task: behaviours, rewarding sequence, world, learner and run."""

    name: Name = Field(description="Task name (used in run-directory names).")
    description: str = Field("", description="Free text: which experiment this is.")
    world: Literal["abstract", "bullet"] = Field(
        "abstract", description="abstract transition simulator, or the pybullet youBot."
    )
    agent: Literal["transition", "neural"] = Field(
        "transition",
        description="transition = fast transition-level learner; neural = DFT "
        "elementary behaviours at the time-step level.",
    )
    behaviour_entries: list[BehaviourEntry] = Field(
        alias="behaviours", min_length=1,
        description="Elementary behaviours, in order: names, or (world bullet) EB kinds bound "
        "to objects, `{kind: {target: block, container: container, name: name}}` (each key "
        "optional), e.g. `approach_target: {target: red_block}`, named "
        "approach_target_red_block (docs/bullet.md).")
    sequence: list[Name] = Field(min_length=1, description="The rewarding sequence of behaviours.")
    failure: Failure = Field(default_factory=Failure)
    preconditions: dict[str, list[str]] = Field(
        default_factory=dict,
        description="behaviour -> states it needs to start from; attempted from any other "
        "state it fails at once (unmet precondition).",
    )
    durations: dict[str, DurationRange] = Field(
        default_factory=lambda: {"default": DEFAULT_DURATION},
        description="Time steps [min, max] a successful attempt takes; key 'default' or a "
        "behaviour name (unlisted behaviours: 'default', else [20, 120]).",
    )
    reward: Reward = Field(default_factory=Reward)
    learner: Learner = Field(default_factory=Learner)
    exploration: Exploration = Field(default_factory=Exploration)
    run: Run = Field(default_factory=Run)
    log: Log = Field(default_factory=Log)
    neural: NeuralSection = Field(default_factory=NeuralSection)
    bullet: BulletSection = Field(default_factory=BulletSection)

    @property
    def behaviours(self) -> list[str]:
        """The behaviours' names, in order (a bound entry's name: spec/binding.py)."""
        return [entry_name(e) for e in self.behaviour_entries]

    def bindings(self) -> tuple[Binding, ...]:
        """Kind and objects of every behaviour (the physics world's view)."""
        return resolve_bindings(self.behaviour_entries, self.bullet)

    @property
    def states(self) -> list[str]:
        """Stable states: the CoS of each behaviour plus the failure state (last)."""
        return [*self.behaviours, FAILURE_STATE]

    def duration(self, behaviour: str) -> tuple[int, int]:
        """[min, max] time steps of a success of ``behaviour`` (its entry, else 'default')."""
        default = self.durations.get("default", DEFAULT_DURATION)
        return self.durations.get(behaviour, default)
