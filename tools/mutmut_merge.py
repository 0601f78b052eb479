"""Merge a mutmut 3 "before" run into an "after" run of the same mutants (docs/testing.md).

An "after" run adds tests to the "before" run's selection and reruns only the mutants the
"before" run did not kill (``mutmut run NAME ...``). mutmut resets the stored result of a
function whose covering tests changed, so the kills of the "before" run are taken from a
copy of its ``.meta`` files: a mutant counts as killed after if it was killed before (the
old tests are still in the selection) or in the rerun.

    python tools/mutmut_merge.py --before saved/ --after mutants/   # rewrites after's .meta
    python tools/mutmut_merge.py --before saved/ --after mutants/ --not-killed
                                        # prints the names to rerun, one per line
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

KILLED = {1, 3, 36, -24, 24, 152, 255, -11, -9}  # killed, timeout, segfault (mutmut_report)


def codes(root: Path) -> dict[Path, dict[str, int | None]]:
    """Relative .meta path -> mutant name -> exit code."""
    return {p.relative_to(root): json.loads(p.read_text())["exit_code_by_key"]
            for p in sorted(root.glob("dftseq/**/*.py.meta"))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", type=Path, required=True, help="copy of the before run's mutants/")
    ap.add_argument("--after", type=Path, required=True, help="the after run's mutants/")
    ap.add_argument("--not-killed", action="store_true",
                    help="print the mutants the before run did not kill, change nothing")
    args = ap.parse_args()
    before = codes(args.before)
    if args.not_killed:
        for by_name in before.values():
            for name, code in by_name.items():
                if code not in KILLED:
                    print(name)
        return
    for rel, by_name in before.items():
        path = args.after / rel
        data = json.loads(path.read_text())
        for name, code in by_name.items():
            if code in KILLED:
                data["exit_code_by_key"][name] = code
        path.write_text(json.dumps(data))


if __name__ == "__main__":
    main()
