"""`tools/mutmut_summary.py` on hand-made reports: newest report wins, partial runs named."""

import subprocess
import sys
from pathlib import Path

TOOL = Path(__file__).resolve().parents[1] / "tools" / "mutmut_summary.py"


def line(mod: str, n: int, other: int, eq: int, score: float) -> str:
    return (f"{mod}: {n} mutants, killed 0, timeout 0, survived 0, no tests 0, other {other}, "
            f"equivalent {eq}: score {score:.1f} %")


def test_summary_per_package(tmp_path):
    (tmp_path / "pyproject.toml").write_text(
        '[tool.mutmut]\ndo_not_mutate = [\n    "dftseq/pkg/compiled.py",\n]\n')
    pkg = tmp_path / "dftseq" / "pkg"
    pkg.mkdir(parents=True)
    for name in ("a", "b", "c", "compiled"):
        (pkg / f"{name}.py").write_text("def f(x):\n    return x + 1\n")
    (pkg / "jit.py").write_text("@njit\ndef f(x):\n    return x\n")  # decorated: no mutants
    (pkg / "static.py").write_text("class K:\n    @staticmethod\n    def f(x):\n        return x\n")
    (pkg / "__init__.py").write_text("X = 1\n")  # no function: no mutants
    docs = tmp_path / "docs" / "mutation"
    docs.mkdir(parents=True)
    head = "mutmut 3.10.0 report, 2026-12-{} UTC, commit {}\n"
    (docs / "old.txt").write_text(head.format("20 10:00", "aaa") +
                                  line("dftseq.pkg.a", 100, 0, 0, 50.0) + "\n")
    (docs / "new.txt").write_text(head.format("21 10:00", "bbb") +
                                  line("dftseq.pkg.a", 110, 0, 10, 90.0) + "\n" +
                                  line("dftseq.pkg.b", 100, 40, 0, 60.0) + "\n")
    (docs / "new-before.txt").write_text(head.format("22 10:00", "ccc") +
                                         line("dftseq.pkg.c", 100, 0, 0, 10.0) + "\n")
    out = subprocess.run([sys.executable, str(TOOL), "--root", str(tmp_path)],
                         capture_output=True, text=True, check=True).stdout.splitlines()
    row = next(r for r in out if r.startswith("| `dftseq.pkg`"))
    # a: 90 of 100, b: 60 of 100 -> 150 / 200; c only in a "before" report; static counts,
    # compiled (do_not_mutate), jit (decorated) and __init__ (no function) do not
    assert row == ("| `dftseq.pkg` | 2 of 4 | 210 | 75.0 % | b 60.0 % "
                   "| b (partly run), c, static |")
    assert "| `dftseq.pkg.a` | 110 | 10 | 90.0 % | new.txt | 2026-12-21 10:00 | bbb |" in out


def test_a_module_changed_since_its_report_is_not_complete(tmp_path):
    (tmp_path / "pyproject.toml").write_text("[tool.mutmut]\n")
    pkg = tmp_path / "dftseq" / "pkg"
    pkg.mkdir(parents=True)
    for name in ("a", "b"):
        (pkg / f"{name}.py").write_text("def f(x):\n    return x + 1\n")

    def git(*args: str) -> str:
        return subprocess.run(["git", "-C", str(tmp_path), "-c", "user.name=t", "-c",
                               "user.email=t@t", *args], capture_output=True, text=True,
                              check=True).stdout.strip()

    git("init", "-q")
    git("add", ".")
    git("commit", "-qm", "x")
    commit = git("rev-parse", "HEAD")
    docs = tmp_path / "docs" / "mutation"
    docs.mkdir(parents=True)
    (docs / "r.txt").write_text(f"mutmut 3.10.0 report, 2026-12-21 10:00 UTC, commit {commit}\n"
                                + line("dftseq.pkg.a", 10, 0, 0, 90.0) + "\n"
                                + line("dftseq.pkg.b", 10, 0, 0, 90.0) + "\n")

    def row() -> str:
        out = subprocess.run([sys.executable, str(TOOL), "--root", str(tmp_path)],
                             capture_output=True, text=True, check=True).stdout.splitlines()
        return next(r for r in out if r.startswith("| `dftseq.pkg`"))

    assert row() == "| `dftseq.pkg` | **complete**: 2 of 2 | 20 | 90.0 % | a 90.0 % | - |"
    (pkg / "b.py").write_text("def f(x):\n    return x - 1\n")
    assert row() == ("| `dftseq.pkg` | 2 of 2 | 20 | 90.0 % | a 90.0 % "
                     "| b (changed since its report) |")
