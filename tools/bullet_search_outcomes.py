"""When did a physics run's world stop letting the robot find the block?

For each trial of a ``world: bullet`` run, from the EB timeline in ``data.h5``
(``fields/timeline``): the visual-search attempts and their successes in the first 300
transitions and in the last 500, and the transition of the last successful visual search.
Under ``bullet.reset: none`` a trial whose block lies where the camera cannot see it never
finds it again (docs/bullet.md, "Learning in physics").

    python tools/bullet_search_outcomes.py runs/<id>/data.h5
"""

from __future__ import annotations

import argparse

import h5py

SUCCESS = 0  # index into the timeline's outcomes (dftseq.behavior.fieldlog.OUTCOMES)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", help="data.h5 of a world: bullet run")
    args = ap.parse_args()
    with h5py.File(args.data, "r") as f:
        names = [s.decode() if isinstance(s, bytes) else str(s) for s in f["state"][()]]
        t = f["fields/timeline"]
        outcome, trial, behaviour, x = (t[k][()] for k in
                                        ("outcome", "attempt_trial", "behaviour", "transition"))
        n = f["curves/policy_correctness"].shape[0]
    search = behaviour == names.index("visual_search")
    print("| trial | visual search found / tried, transitions < 300 | in the last 500 | "
          "last success at transition |")
    print("|---|---|---|---|")
    for k in range(n):
        mine = search & (trial == k)
        ok = mine & (outcome == SUCCESS)
        early, late = x < 300, x >= x[trial == k].max() - 499
        last = int(x[ok].max()) if ok.any() else -1
        print(f"| {k} | {(ok & early).sum()} / {(mine & early).sum()} | "
              f"{(ok & late).sum()} / {(mine & late).sum()} | "
              f"{last if last >= 0 else 'never'} |")


if __name__ == "__main__":
    main()
