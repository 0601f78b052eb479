"""Names as a paper writes them: learners (T(λ), SARSA(λ), Q(λ)) and task titles.

Figures and report text use these; files, tables for scripts and JSON keep the internal
names (``tlearn``, ``pick_place_high_failure``) that specs and ``--set`` use.
"""

from __future__ import annotations

LEARNERS = {"tlearn": "T(λ)", "sarsa": "SARSA(λ)", "qlambda": "Q(λ)"}
TASKS = {
    "pick_place": "Pick and place (7 behaviours)",
    "pick_place_high_failure": "Pick and place, high failure",
    "four_behaviors": "Four behaviours",
    "pick_place_neural": "Pick and place, neural agent",
    "pick_place_bullet": "Pick and place, youBot in physics",
    "pick_place_bullet_calibrated": "Pick and place, failure rates from physics",
}


def learner_name(kind: str, lam: float | None = None) -> str:
    """``tlearn`` -> ``T(λ)``, or ``T(0)`` without a trace (``lam`` 0); an unknown name is
    returned as it is."""
    name = LEARNERS.get(kind, kind)
    return name.replace("(λ)", "(0)") if lam == 0 else name


def task_title(name: str) -> str:
    """``pick_place_high_failure`` -> ``Pick and place, high failure``.

    A task that is not shipped keeps its name, with spaces for underscores.
    """
    if name in TASKS:
        return TASKS[name]
    text = name.replace("_", " ")
    return text[:1].upper() + text[1:]


def state_label(name: str) -> str:
    """A stable state's name for a node or an axis: ``close_gripper`` -> ``close gripper``."""
    return name.replace("_", " ")
