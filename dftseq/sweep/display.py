"""What a sweep shows on the terminal: a progress bar over cells, a live table of the
cells finished so far, and the final table (rates and final policy correctness with
95 % intervals)."""

from __future__ import annotations

from typing import Any

from rich.console import Console, Group
from rich.live import Live
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from dftseq.sweep.grid import short_names

LIVE_ROWS = 12  # finished cells shown under the bar while the sweep runs


def _fmt(x: float | None, digits: int = 2) -> str:
    return "–" if x is None else f"{x:.{digits}f}"


def _ci(value: float | None, ci: list[float] | None) -> str:
    if value is None:
        return "–"
    if not ci or ci[0] is None:
        return _fmt(value)
    return f"{value:.2f} [{ci[0]:.2f}, {ci[1]:.2f}]"


def _int(x: float | None) -> str:
    return "–" if x is None else f"{x:,.0f}"


def results_table(results: list[dict[str, Any]], grid_keys: list[str], title: str = "") -> Table:
    """One row per cell: its grid values, status and summary with 95 % intervals."""
    short = short_names(grid_keys)
    table = Table(title=title or None, show_lines=False)
    table.add_column("cell", justify="right")
    for key in grid_keys:
        table.add_column(short[key])
    table.add_column("status")
    for name in ("discovery", "convergence", "final correctness"):
        table.add_column(f"{name} [95% CI]", justify="right")
    table.add_column("median conv.", justify="right")
    table.add_column("wall s", justify="right")
    for r in sorted(results, key=lambda r: r["index"]):
        s = r.get("summary") or {}
        status = r.get("status", "?")
        style = {"completed": "green", "failed": "red"}.get(status, "yellow")
        table.add_row(
            str(r["index"]),
            *[str(r.get("values", {}).get(k, "?")) for k in grid_keys],
            f"[{style}]{status}{' (reused)' if r.get('reused') else ''}[/]",
            _ci(s.get("discovery_rate"), s.get("discovery_rate_ci")),
            _ci(s.get("convergence_rate"), s.get("convergence_rate_ci")),
            _ci(s.get("final_policy_correctness_mean"), s.get("final_policy_correctness_ci")),
            _int(s.get("convergence_transition_median")),
            _fmt(r.get("wall_s"), 1),
        )
    return table


class SweepDisplay:
    """Progress bar plus live table, driven by the sweep's callbacks."""

    def __init__(self, console: Console, grid_keys: list[str], enabled: bool = True,
                 quiet: bool = False):
        self.console = console
        self.grid_keys = grid_keys
        self.enabled = enabled and not quiet  # live bar and table (terminals only)
        self.quiet = quiet  # not even one line per finished cell
        self.finished: list[dict[str, Any]] = []
        self.progress = Progress(
            TextColumn("cells"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
            TextColumn("{task.fields[note]}"), console=console,
        )
        self.task = self.progress.add_task("cells", total=None, note="")
        self.live: Live | None = None

    def _render(self) -> Group:
        recent = self.finished[-LIVE_ROWS:]
        return Group(self.progress, results_table(recent, self.grid_keys, "finished cells"))

    def on_plan(self, total: int, done: int) -> None:
        self.progress.update(self.task, total=total, completed=done,
                             note=f"({done} already done)" if done else "")
        if self.enabled and self.live is None:
            self.live = Live(self._render(), console=self.console, refresh_per_second=4)
            self.live.start()

    def on_result(self, result: dict[str, Any]) -> None:
        self.finished.append(result)
        self.progress.advance(self.task)
        failed = sum(r.get("status") != "completed" for r in self.finished)
        if failed:
            self.progress.update(self.task, note=f"[red]{failed} failed[/]")
        if self.live is not None:
            self.live.update(self._render())
        elif not self.quiet:
            self.console.print(f"cell {result['index']} {result.get('status')}", highlight=False)

    def close(self) -> None:
        if self.live is not None:
            self.live.stop()
            self.live = None
