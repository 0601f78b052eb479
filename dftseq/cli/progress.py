"""A rich progress bar for :class:`dftseq.run.events.ProgressEvent` callbacks.

Shows transitions done per trial (all trials advance in lock step), the rate in agent
transitions per second over all trials, the ETA and the current mean policy
correctness. Drawn on stderr, so stdout stays clean for scripts.
"""

from __future__ import annotations

from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    Task,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text

from dftseq.run.events import ProgressEvent


class AgentRateColumn(ProgressColumn):
    """Agent transitions per second: per-trial speed times the number of trials."""

    def render(self, task: Task) -> Text:
        speed = task.speed
        if speed is None:
            return Text("    -  tr/s", style="progress.data.speed")
        rate = speed * float(task.fields.get("trials", 1))
        for scale, unit in ((1e6, "M"), (1e3, "k"), (1.0, "")):
            if rate >= scale or scale == 1.0:
                return Text(f"{rate / scale:6.1f} {unit}tr/s", style="progress.data.speed")
        raise AssertionError("unreachable")


class RunProgress:
    """Context manager whose instance is a run's ``progress`` callback."""

    def __init__(self, console: Console, label: str, enabled: bool = True):
        self.label = label
        self.enabled = enabled
        self.bar = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(bar_width=24),
            MofNCompleteColumn(),
            AgentRateColumn(),
            TimeElapsedColumn(),
            TextColumn("eta"),
            TimeRemainingColumn(),
            TextColumn("pc [bold]{task.fields[pc]}"),
            console=console,
            disable=not (enabled and console.is_terminal),
        )
        self.task_id: int | None = None

    def __enter__(self) -> RunProgress:
        self.bar.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.bar.stop()

    def __call__(self, event: ProgressEvent) -> None:
        mean = event.policy_correctness_mean
        pc = "-" if mean is None else f"{mean:.2f}"
        if self.task_id is None:
            self.task_id = self.bar.add_task(self.label, total=event.transitions_total,
                                             completed=event.transitions_done, pc=pc,
                                             trials=event.n_trials)
        else:
            self.bar.update(self.task_id, completed=event.transitions_done, pc=pc)
