"""Per-package status of the mutmut scores committed in ``docs/mutation/`` (docs/testing.md).

Each report (``tools/mutmut_report.py``) gives, per module, the mutants generated, the
equivalents and the score. This reads every report except the "before" ones, keeps for each
module the newest report that scored it (by the date in its header), and prints one
Markdown table: per package the modules mutmut may mutate (not in ``do_not_mutate`` of
``pyproject.toml``, and with an undecorated function: mutmut mutates only those), how many
were scored, their mutants, the score over the scored modules, the lowest module score,
and the modules never scored. A package's score counts
only when every one of its modules was scored, from the source it has now: in a git
checkout, a module whose file differs from the one at its report's commit is listed as
"changed since its report" and the package is not complete.

    python tools/mutmut_summary.py > docs/mutation/summary.md
"""

from __future__ import annotations

import argparse
import ast
import re
import subprocess
from dataclasses import dataclass
from pathlib import Path

from mutmut_report import package_of as report_package  # tools/: the script's folder

HEADER = re.compile(r"^mutmut (\S+) report, (\d{4}-\d\d-\d\d \d\d:\d\d) UTC, commit (\w+)")
MODULE = re.compile(r"^(dftseq[\w.]*): (\d+) mutants, .*other (\d+), equivalent (\d+): "
                    r"score ([\d.]+) %")
PARTLY = 0.02  # a module with more "other" (mostly never checked) than this was run only in part
DO_NOT_MUTATE = re.compile(r"^do_not_mutate = \[(.*?)\]", re.S | re.M)  # Python 3.10: no tomllib
# modules that moved since their report was written: old name -> new name
MOVED = {"dftseq.worlds.bullet.": "dftseq.bullet."}


@dataclass(frozen=True)
class Score:
    module: str
    mutants: int
    equivalent: int
    score: float  # percent, as the report prints it
    other: int  # neither killed, timed out, survived nor without a test: mostly not checked
    report: str
    date: str
    commit: str

    @property
    def complete(self) -> bool:
        return self.other <= PARTLY * self.mutants

    @property
    def caught(self) -> int:
        return round(self.score / 100 * (self.mutants - self.equivalent))


def package_of(module: str) -> str:
    """The report's package of ``module``; the modules of ``dftseq/*.py`` together."""
    return "dftseq (top level)" if module.count(".") == 1 else report_package(module)


def read_report(path: Path) -> list[Score]:
    lines = path.read_text(encoding="utf-8").splitlines()
    head = HEADER.match(lines[0]) if lines else None
    if head is None:
        return []
    out = []
    for line in lines:
        m = MODULE.match(line)
        if m is None or int(m[2]) == 0:
            continue
        name = m[1]
        for old, new in MOVED.items():
            name = name.replace(old, new)
        out.append(Score(name, int(m[2]), int(m[4]), float(m[5]), int(m[3]), path.name,
                         head[2], head[3]))
    return out


def newest_scores(reports: list[Path]) -> dict[str, Score]:
    best: dict[str, Score] = {}
    for path in reports:
        if "before" in path.stem:
            continue
        for s in read_report(path):
            if s.module not in best or s.date >= best[s.module].date:
                best[s.module] = s
    return best


def mutable(node: ast.AST) -> bool:
    """A function mutmut 3 mutates: no decorator, or only ``@staticmethod``/``@classmethod``."""
    if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
        return False
    names = [d.id for d in node.decorator_list if isinstance(d, ast.Name)]
    return not node.decorator_list or (len(names) == 1 == len(node.decorator_list)
                                       and names[0] in ("staticmethod", "classmethod"))


def mutable_modules(root: Path) -> list[str]:
    block = DO_NOT_MUTATE.search((root / "pyproject.toml").read_text(encoding="utf-8"))
    skip = set(re.findall(r'"([^"]+)"', block[1])) if block else set()
    mods = []
    for src in sorted((root / "dftseq").rglob("*.py")):
        rel = src.relative_to(root).as_posix()
        tree = ast.parse(src.read_text(encoding="utf-8"))
        protocol = {id(f) for c in ast.walk(tree) if isinstance(c, ast.ClassDef)
                    and any(getattr(b, "id", getattr(b, "attr", "")) == "Protocol"
                            for b in c.bases) for f in ast.walk(c)}
        if rel in skip or not any(mutable(n) and id(n) not in protocol for n in ast.walk(tree)):
            continue  # mutmut leaves Protocol classes alone
        mods.append(rel[:-3].replace("/", "."))
    return mods


def _git(root: Path, *args: str) -> subprocess.CompletedProcess[bytes]:
    return subprocess.run(["git", "-C", str(root), *args], capture_output=True, check=False)


def _source_at(root: Path, commit: str, path: str) -> bytes | None:
    """The module ``path`` (``dftseq/pkg/mod``, a file or a package) at ``commit``."""
    for rel in (f"{path}.py", f"{path}/__init__.py"):
        got = _git(root, "show", f"{commit}:{rel}")
        if got.returncode == 0:
            return got.stdout
    return None


def changed_modules(root: Path, scores: dict[str, Score]) -> set[str]:
    """Modules whose file differs from the one at their report's commit (under the name of
    that day, ``MOVED``); none outside a git checkout."""
    if _git(root, "rev-parse", "--git-dir").returncode != 0:
        return set()
    changed = set()
    for mod, s in scores.items():
        path = mod.replace(".", "/")
        now = root / f"{path}.py"
        now = now if now.is_file() else root / path / "__init__.py"
        names = [path] + [path.replace(new.replace(".", "/"), old.replace(".", "/"), 1)
                          for old, new in MOVED.items() if path.startswith(new.replace(".", "/"))]
        before = next((b for n in names if (b := _source_at(root, s.commit, n)) is not None),
                      None)
        if before is None or not now.is_file() or now.read_bytes() != before:
            changed.add(mod)
    return changed


def _why(mod: str, scores: dict[str, Score]) -> str:
    """Why ``mod`` (never scored, partly run or changed) keeps its package from complete."""
    if mod not in scores:
        return ""
    return " (partly run)" if not scores[mod].complete else " (changed since its report)"


def table(modules: list[str], scores: dict[str, Score], changed: set[str] = frozenset()
          ) -> str:
    rows = ["| package | modules in a report | mutants scored | score (scored modules) "
            "| lowest module | never scored, partly run or changed since |",
            "|---|---|---|---|---|---|"]
    by_pkg: dict[str, list[str]] = {}
    for mod in modules:
        by_pkg.setdefault(package_of(mod), []).append(mod)
    for pkg, mods in sorted(by_pkg.items()):
        got = [scores[m] for m in mods if m in scores]  # partly run: not checked = not caught
        missing = [m.rsplit(".", 1)[-1] + _why(m, scores) for m in mods
                   if m not in scores or not scores[m].complete or m in changed]
        n = sum(s.mutants - s.equivalent for s in got)
        caught = sum(s.caught for s in got)
        score = f"{100 * caught / n:.1f} %" if n else "-"
        low = min(got, key=lambda s: s.score) if got else None
        lowest = f"{low.module.rsplit('.', 1)[-1]} {low.score:.1f} %" if low else "-"
        done = "**complete**: " if not missing else ""
        rows.append(f"| `{pkg}` | {done}{len(got)} of {len(mods)} | "
                    f"{sum(s.mutants for s in got):,} | {score} | {lowest} | "
                    f"{', '.join(missing) or '-'} |")
    return "\n".join(rows)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", type=Path, default=Path("."))
    args = ap.parse_args()
    scores = newest_scores(sorted((args.root / "docs" / "mutation").glob("*.txt")))
    print("# mutmut scores per package\n")
    print("Generated by `python tools/mutmut_summary.py` from the reports in this folder (the "
          "newest report per module; \"before\" reports are not counted). Score = caught ÷ "
          "(mutants − equivalent) over the modules scored; a module never scored is not in "
          "the score, so a package's score holds for the whole package only where it says "
          "complete.\n")
    print(table(mutable_modules(args.root), scores, changed_modules(args.root, scores)))
    print("\n| module | mutants | equivalent | score | report | date (UTC) | commit |")
    print("|---|---|---|---|---|---|---|")
    for mod, s in sorted(scores.items()):
        print(f"| `{mod}` | {s.mutants} | {s.equivalent} | {s.score:.1f} % | {s.report} | "
              f"{s.date} | {s.commit} |")


if __name__ == "__main__":
    main()
