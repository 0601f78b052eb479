"""rich tables: a run's summary, a comparison, and the run listing of ``dftseq ls``."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from rich.table import Table

if TYPE_CHECKING:  # keep matplotlib/scipy out of `dftseq train`'s start-up
    from dftseq.analysis.compare import Comparison

STATUS_STYLE = {"completed": "green", "running": "yellow", "interrupted": "magenta",
                "failed": "red", "dead": "red"}


def _num(x: float | None, fmt: str = ",.0f") -> str:
    return "-" if x is None else format(x, fmt)


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.0f} %"


def _iqr(q: Sequence[float] | None) -> str:
    return "" if not q else f" [{q[0]:,.0f}, {q[1]:,.0f}]"


def status_text(status: str) -> str:
    label = "dead?" if status == "dead" else status
    return f"[{STATUS_STYLE.get(status, 'white')}]{label}[/]"


def run_summary(run_id: str, status: str, result: dict[str, Any] | None,
                elapsed_s: float | None) -> Table:
    """The table ``dftseq train`` prints at the end."""
    table = Table(title=f"run {run_id}", show_header=False, title_justify="left")
    table.add_column("", style="bold")
    table.add_column("")
    table.add_row("status", status_text(status))
    r = result or {}
    if r:
        table.add_row("trials × transitions",
                      f"{r['trials']} × {r['transitions_done']:,}")
        table.add_row("final policy correctness (mean)", _num(
            r["final_policy_correctness_mean"], ".3f"))
        table.add_row("trials with a fully correct policy",
                      _pct(r.get("final_policy_correctness_perfect_rate")))
        table.add_row("discovery rate", _pct(r["discovery_rate"]))
        table.add_row("transitions to discovery (median [IQR])",
                      _num(r["discovery_transition_median"]) + _iqr(
                          r.get("discovery_transition_iqr")))
        table.add_row("convergence rate", _pct(r["convergence_rate"]))
        table.add_row("transitions to convergence (median [IQR])",
                      _num(r["convergence_transition_median"]) + _iqr(
                          r.get("convergence_transition_iqr")))
    if elapsed_s is not None:
        table.add_row("wall time", f"{elapsed_s:.1f} s")
    return table


def comparison_tables(comparison: Comparison) -> list[Table]:
    """One row per learner, then the pairwise tests."""
    rows = Table(title="per learner", title_justify="left")
    for col in ("learner", "trials", "discovery rate", "transitions to discovery\nmedian [IQR]",
                "convergence rate", "final policy correctness\nmean [95 % CI]"):
        rows.add_column(col, justify="left" if col == "learner" else "right")
    for r in comparison.rows:
        disc = _num(r.discovery_median)
        if r.discovery_q1 is not None:
            disc += f" [{r.discovery_q1:,.0f}, {r.discovery_q3:,.0f}]"
        rows.add_row(r.label, str(r.trials), _pct(r.discovery_rate), disc,
                     _pct(r.convergence_rate),
                     f"{r.final_pc_mean:.3f} [{r.final_pc_ci_low:.3f}, {r.final_pc_ci_high:.3f}]")
    tables = [rows]
    if comparison.pairs:
        pairs = Table(title="between learners", title_justify="left")
        for col in ("A vs B", "metric", "P(A better than B)", "Mann-Whitney U", "p"):
            pairs.add_column(col, justify="left" if col in ("A vs B", "metric") else "right")
        for p in comparison.pairs:
            pairs.add_row(f"{p.a} vs {p.b}", p.metric, f"{p.prob_a_better:.2f}",
                          _num(p.u, ".1f") if p.u == p.u else "-",
                          f"{p.p:.2g}" if p.p == p.p else "-")
        tables.append(pairs)
    return tables


def runs_table(rows: Sequence[dict[str, Any]]) -> Table:
    """``dftseq ls``: one row per run directory."""
    table = Table(title_justify="left")
    table.add_column("run", overflow="fold")
    table.add_column("status", no_wrap=True)
    table.add_column("task", overflow="fold")
    for col in ("learner", "trials", "transitions", "final pc", "discovered"):
        table.add_column(col, justify="left" if col == "learner" else "right", no_wrap=True)
    for row in rows:
        m, result = row["manifest"], row["manifest"].get("result") or {}
        done = (m.get("progress") or {}).get("transitions_done")
        total = m.get("transitions")
        table.add_row(
            row["name"], status_text(row["status"]), str(m.get("task", "?")),
            str(m.get("learner", "?")), str(m.get("n_trials", "?")),
            f"{_num(done)}/{_num(total)}",
            _num(result.get("final_policy_correctness_mean"), ".3f"),
            _pct(result.get("discovery_rate")),
        )
    return table


def run_details(m: dict[str, Any]) -> Table:
    """Provenance rows of a manifest (``dftseq show``)."""
    table = Table(show_header=False, box=None)
    table.add_column("", style="bold")
    table.add_column("", overflow="fold")
    git = m.get("git") or {}
    versions = m.get("versions") or {}
    rows = [
        ("task", f"{m.get('task')} ({m.get('agent')} agent, {m.get('world')} world)"),
        ("learner", str(m.get("learner"))),
        ("command", " ".join(m.get("command") or [])),
        ("spec", f"{(m.get('spec') or {}).get('path')} "
                 f"sha256 {(m.get('spec') or {}).get('sha256', '')[:12]}"),
        ("overrides", " ".join(m.get("overrides") or []) or "-"),
        ("seed", str((m.get("seed") or {}).get("root"))),
        ("started / stopped", f"{m.get('started_utc')} / {m.get('stopped_utc') or '-'}"),
        ("host", str((m.get("host") or {}).get("hostname"))),
        ("git", f"{git.get('commit', '-')[:12]}{' (dirty)' if git.get('dirty') else ''}"
         if git else "-"),
        ("versions", ", ".join(f"{k} {v}" for k, v in versions.items() if v)),
    ]
    if m.get("error"):
        rows.append(("error", f"{m['error'].get('type')}: {m['error'].get('message')}"))
    for key, value in rows:
        table.add_row(key, value)
    return table
