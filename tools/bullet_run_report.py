"""Write the learning report of a physics run made with ``dftseq train``.

The same report as ``dftseq reproduce --level bullet`` (report.md, results.json and
figures/curves.png: first deposit, first correct policy with its Kaplan–Meier median, the
learned fraction with its Wilson interval, one row per trial), for any ``world: bullet``
task, e.g. ``sort_two_bullet``; the provenance is the run's manifest.

    python tools/bullet_run_report.py runs/<id> docs/reproduction/<name>
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from dftseq.analysis.report_levels import run_meta, write_bullet_report


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path, help="a completed run directory of a world: bullet task")
    ap.add_argument("out", type=Path, help="where report.md, results.json, figures/ go")
    args = ap.parse_args()
    manifest = json.loads((args.run / "manifest.json").read_text())
    if manifest.get("world") != "bullet":
        raise SystemExit(f"{args.run}: not a world: bullet run")
    args.out.mkdir(parents=True, exist_ok=True)
    write_bullet_report(args.run, args.out, run_meta(args.run),
                        list(manifest.get("overrides") or []))
    print(args.out / "report.md")


if __name__ == "__main__":
    main()
