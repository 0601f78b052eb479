"""rich tables: a run's summary, a comparison, and the run listing of ``dftseq ls``."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from rich.table import Table
from rich.text import Text

if TYPE_CHECKING:  # keep matplotlib/scipy out of `dftseq train`'s start-up
    from dftseq.analysis.compare import Comparison

STATUS_STYLE = {"completed": "green", "running": "yellow", "interrupted": "magenta",
                "failed": "red", "dead": "red", "damaged": "red", "unreadable": "red",
                "skipped": "dim"}


def _num(x: float | None, fmt: str = ",.0f") -> str:
    return "-" if x is None else format(x, fmt)


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.0f} %"


def _iqr(q: Sequence[float] | None) -> str:
    return "" if not q else f" [{q[0]:,.0f}, {q[1]:,.0f}]"


def _rate(rate: float | None, trials: int) -> str:
    """A fraction of the trials with its Wilson 95 % interval: ``89 % [81, 94] (89/100)``."""
    if rate is None or trials <= 0:
        return _pct(rate)
    from dftseq.analysis.stats import wilson_interval  # scipy: only once a run has ended

    k = _count(rate, trials)
    lo, hi = wilson_interval(k, trials)
    return f"{100 * rate:.0f} % [{100 * lo:.0f}, {100 * hi:.0f}] ({k}/{trials})"


def _over(rate: float | None, trials: int) -> str:
    """Which trials a median covers: the others reached no event (censored at the end)."""
    if rate is None or trials <= 0:
        return ""
    k = _count(rate, trials)
    return "" if k in (0, trials) else f" ({k} trials)"


def _count(rate: float, trials: int) -> int:
    """The number of trials behind a recorded fraction of them."""
    return round(rate * trials)


def status_text(status: str) -> str:
    label = "dead?" if status == "dead" else status
    return f"[{STATUS_STYLE.get(status, 'white')}]{label}[/]"


def run_summary(run_id: str | None, status: str, result: dict[str, Any] | None,
                elapsed_s: float | None, digits: int = 1) -> Table:
    """The table ``dftseq train`` prints at the end (``show``: wall time to the ms, and no
    title: it prints the run id on its own line, which is never cut)."""
    table = Table(title=None if run_id is None else f"run {run_id}", show_header=False,
                  title_justify="left")
    table.add_column("", style="bold")
    table.add_column("")
    table.add_row("status", status_text(status))
    r = result or {}
    if r:
        table.add_row("trials × transitions",
                      f"{r['trials']} × {r['transitions_done']:,}")
        table.add_row("final policy correctness (mean)", _num(
            r["final_policy_correctness_mean"], ".3f"))
        n = int(r["trials"])
        table.add_row("trials with a fully correct policy (Wilson 95 %)",
                      _rate(r.get("final_policy_correctness_perfect_rate"), n))
        table.add_row("discovery rate (Wilson 95 %)", _rate(r["discovery_rate"], n))
        table.add_row("transitions to discovery (median [IQR])",
                      _num(r["discovery_transition_median"]) + _iqr(
                          r.get("discovery_transition_iqr")) + _over(r["discovery_rate"], n))
        table.add_row("convergence rate (Wilson 95 %)", _rate(r["convergence_rate"], n))
        table.add_row("transitions to convergence (median [IQR])",
                      _num(r["convergence_transition_median"]) + _iqr(
                          r.get("convergence_transition_iqr")) + _over(r["convergence_rate"], n))
    if elapsed_s is not None:
        table.add_row("wall time", f"{elapsed_s:,.{digits}f} s")
    return table


def comparison_tables(comparison: Comparison) -> list[Table]:
    """One row per learner, then the pairwise tests; learners named as in the figures
    (``T(λ)``, ``SARSA(λ)``; compare.json keeps ``tlearn``, ``sarsa``)."""
    from dftseq.analysis.compare import labels_for

    shown = dict(zip((r.label for r in comparison.rows), labels_for(comparison.runs, True),
                     strict=True))
    rows = Table(title="per learner", title_justify="left")
    for col in ("learner", "trials", "discovery rate", "transitions to discovery\nmedian [IQR]",
                "convergence rate", "final policy correctness\nmean [95 % CI]"):
        rows.add_column(col, justify="left" if col == "learner" else "right")
    for r in comparison.rows:
        disc = _num(r.discovery_median)
        if r.discovery_q1 is not None:
            disc += f" [{r.discovery_q1:,.0f}, {r.discovery_q3:,.0f}]"
        rows.add_row(shown[r.label], str(r.trials), _pct(r.discovery_rate), disc,
                     _pct(r.convergence_rate),
                     f"{r.final_pc_mean:.3f} [{r.final_pc_ci_low:.3f}, {r.final_pc_ci_high:.3f}]")
    tables = [rows]
    if comparison.pairs:
        pairs = Table(title="between learners", title_justify="left")
        for col in ("A vs B", "metric", "P(A better than B)", "Mann-Whitney U", "p"):
            pairs.add_column(col, justify="left" if col in ("A vs B", "metric") else "right")
        for p in comparison.pairs:
            pairs.add_row(f"{shown[p.a]} vs {shown[p.b]}", p.metric, f"{p.prob_a_better:.2f}",
                          _num(p.u, ".1f") if p.u == p.u else "-",
                          f"{p.p:.2g}" if p.p == p.p else "-")
        tables.append(pairs)
    return tables


def started_text(utc: str | None) -> str:
    """``2026-12-15T00:42:18Z`` -> ``2026-12-15 00:42`` (UTC, minutes)."""
    return "-" if not utc else utc.replace("T", " ")[:16]


def listing_row(row: dict[str, Any]) -> dict[str, Any]:
    """One run of ``dftseq ls`` as plain values (``--json`` prints these; ``id`` is set by
    :func:`with_short_ids`)."""
    m, result = row["manifest"], row["manifest"].get("result") or {}
    return {
        "id": row.get("id", row["name"]),
        "run": row["name"],
        "path": str(row.get("path", row["name"])),
        "status": row["status"],
        "problem": row.get("problem"),
        "started_utc": m.get("started_utc"),
        "task": m.get("task"),
        "learner": m.get("learner"),
        "trials": m.get("n_trials"),
        "transitions_done": (m.get("progress") or {}).get("transitions_done"),
        "transitions": m.get("transitions"),
        "final_policy_correctness_mean": result.get("final_policy_correctness_mean"),
        "discovery_rate": result.get("discovery_rate"),
    }


SHORT_ID = 6  # a run directory's name ends in 6 random hex digits


def short_ids(names: Sequence[str]) -> list[str]:
    """The shortest common length of name endings (at least :data:`SHORT_ID` characters)
    that tells every name apart: a short unique id per run."""
    if not names:
        return []
    k = SHORT_ID
    longest = max(len(n) for n in names)
    while k < longest and len({n[-k:] for n in names}) < len(set(names)):
        k += 1
    return [n[-k:] for n in names]


def with_short_ids(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """``rows`` with ``id`` set to a short unique id (:func:`short_ids`)."""
    return [{**r, "id": i} for r, i in zip(rows, short_ids([r["run"] for r in rows]),
                                            strict=True)]


# (header, justify); when a terminal is too narrow for the full run names a short unique
# id stands in for them, the task is shortened (to TASK_MIN), then columns are left out in
# DROP_ORDER (the run id begins with its UTC start time). Ids and statuses are never cut.
LISTING_COLUMNS = (("id", "left"), ("run", "left"), ("started (UTC)", "left"),
                   ("status", "left"), ("task", "left"), ("learner", "left"),
                   ("trials", "right"), ("transitions", "right"), ("final pc", "right"),
                   ("discovered", "right"))
DROP_ORDER = ("transitions", "trials", "started (UTC)", "discovered", "learner", "final pc")
FULL_RUN_NEEDS = ("status", "task", "final pc")  # the full run names only with these
TASK_MIN = 10
STATUS_LABEL = {"dead": "dead?"}


def _listing_cells(r: dict[str, Any]) -> list[str]:
    """Plain cell texts of one row (status unstyled)."""
    return [r.get("id") or r["run"], r["run"], started_text(r["started_utc"]),
            STATUS_LABEL.get(r["status"], r["status"]), str(r["task"] or "?"),
            str(r["learner"] or "?"), _num(r["trials"]),
            f"{_num(r['transitions_done'])}/{_num(r['transitions'])}",
            _num(r["final_policy_correctness_mean"], ".3f"), _pct(r["discovery_rate"])]


def _total(widths: dict[str, int], keep: Sequence[str], task: int) -> int:
    """Table width: columns, padding 1 inside, 1 separator, no outer edge."""
    return sum((task if c == "task" else widths[c]) + 3 for c in keep) - 3


def _fit(widths: dict[str, int], width: int) -> tuple[list[str], int]:
    """Columns kept and the task column's width so that the table fits ``width``."""
    keep = list(widths)
    task = widths["task"]
    for column in (None, *DROP_ORDER):
        if column is not None:
            keep.remove(column)
        task = min(widths["task"],
                   max(TASK_MIN, widths["task"] - (_total(widths, keep, widths["task"]) - width)))
        if _total(widths, keep, task) <= width:
            break
    return keep, task


def _layout(widths: dict[str, int], width: int | None) -> tuple[list[str], int]:
    """The full run names when they fit beside :data:`FULL_RUN_NEEDS`, else the short ids."""
    full = {c: w for c, w in widths.items() if c != "id"}
    if width is None:
        return list(full), widths["task"]
    keep, task = _fit(full, width)
    if set(FULL_RUN_NEEDS) <= set(keep) and _total(full, keep, task) <= width:
        return keep, task
    return _fit({c: w for c, w in widths.items() if c != "run"}, width)


def _clip(text: str, width: int) -> str:
    return text if len(text) <= width else text[:max(width - 1, 0)] + "…"


def _runs_grid(rows: Sequence[dict[str, Any]], width: int | None
               ) -> tuple[list[list[str]], int, int]:
    """The listing as padded cells (header row first), the rule's length and the index of
    the status column among the kept ones (see :func:`runs_table`)."""
    cells = [_listing_cells(r) for r in rows]
    headers = [h for h, _ in LISTING_COLUMNS]
    widths = {h: max([len(h), *(len(c[i]) for c in cells)]) for i, h in enumerate(headers)}
    keep, task = _layout(widths, width)
    shown = {**widths, "task": task}
    justify = dict(LISTING_COLUMNS)
    index = [headers.index(h) for h in keep]

    def pad(texts: Sequence[str]) -> list[str]:
        out = []
        for i in index:
            h, t = headers[i], _clip(texts[i], shown[headers[i]])
            out.append(t.rjust(shown[h]) if justify[h] == "right" else t.ljust(shown[h]))
        return out

    grid = [pad(headers), *(pad(c) for c in cells)]
    return grid, _total(shown, keep, task), keep.index("status")


def runs_lines(rows: Sequence[dict[str, Any]], width: int | None = None) -> list[str]:
    """:func:`runs_table` as plain lines (piped output: no styles, no trailing spaces)."""
    grid, rule, _ = _runs_grid(rows, width)
    lines = ["   ".join(r).rstrip() for r in grid]
    return [lines[0], "─" * rule, *lines[1:]]


def runs_table(rows: Sequence[dict[str, Any]], width: int | None = None) -> Text:
    """``dftseq ls``: one line per run (``rows`` from :func:`listing_row`).

    No id is ever wrapped or cut. When the table is wider than ``width`` (``None``: no
    limit), a short unique id replaces the full run names, the task is shortened with an
    ellipsis, then columns are left out (:data:`DROP_ORDER`). Laid out as text with styled
    statuses (a rich ``Table`` takes seconds for 10,000 rows): a header, a rule, one line
    per run, columns three spaces apart.
    """
    grid, rule, status = _runs_grid(rows, width)
    lines = [Text("   ".join(grid[0]).rstrip(), style="bold", end=""),
             Text("─" * rule, end="")]
    for r, row in zip(rows, grid[1:], strict=True):
        line = Text(end="")
        for n, cell in enumerate(row):
            if n:
                line.append("   ")
            line.append(cell.rstrip() if n == len(row) - 1 else cell,
                        style=STATUS_STYLE.get(r["status"]) if n == status else None)
        lines.append(line)
    return Text("\n", no_wrap=True, overflow="ignore").join(lines)


SORT_KEYS = ("time", "status", "task")
STATUS_ORDER = ("running", "dead", "interrupted", "failed", "damaged", "unreadable",
                "skipped", "completed")


def sort_listing(rows: list[dict[str, Any]], by: str) -> list[dict[str, Any]]:
    """Rows by start time (oldest first), or by status / task and then start time."""
    def time(r: dict[str, Any]) -> str:
        return str(r.get("started_utc") or "")

    if by == "status":
        order = {s: i for i, s in enumerate(STATUS_ORDER)}
        return sorted(rows, key=lambda r: (order.get(r["status"], len(order)), time(r)))
    if by == "task":
        return sorted(rows, key=lambda r: (str(r.get("task") or ""), time(r), r["run"]))
    return sorted(rows, key=lambda r: (time(r), r["run"]))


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
