"""The placement search at several Sobol scramblings against the stored dense references.

    python benchmarks/placement_seeds.py [--only fixture_placement] [--seeds 0-9] [--workers N]

For each problem of ``benchmarks/placement_reference.py`` (default: the fixture problem) and each seed,
``sp.place_worktable(job, seed=SEED)`` with the file's own settings, and its gap to the reference
stored in ``benchmarks/placement_reference.json``: the search should be within 0.1 % at every seed
(docs/placement.md; ``tests/test_placement_search.py`` checks seeds 0 and 3 of the fixture problem).
Prints one line per seed (objective, gap, placements, CPU seconds of the search) and the largest gap.
"""

from __future__ import annotations

import argparse
import json
import time

from placement_reference import PROBLEMS, STORE

import stiffpose as sp


def seeds(text: str) -> list[int]:
    """``"0-9"`` or ``"0,3,5"`` → the seeds."""
    if "-" in text:
        a, b = (int(v) for v in text.split("-"))
        return list(range(a, b + 1))
    return [int(v) for v in text.split(",")]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", default="fixture_placement", help="a problem name, or 'all'")
    ap.add_argument("--seeds", default="0-9")
    ap.add_argument("--workers", type=int, default=None)
    a = ap.parse_args()
    ref = json.loads(STORE.read_text())
    names = list(PROBLEMS) if a.only == "all" else [a.only]
    for name in names:
        job, worst = sp.load_problem(PROBLEMS[name]), -1.0
        for s in seeds(a.seeds):
            t = time.process_time()
            r = sp.place_worktable(job, seed=s, workers=a.workers)
            gap = r.objective / ref[name]["objective_m"] - 1
            worst = max(worst, gap)
            print(f"{name} seed {s}: {r.objective * 1e6:.4f} µm, {100 * gap:+.3f} %, {r.evaluations} placements, "
                  f"{time.process_time() - t:.1f} s CPU", flush=True)
        print(f"{name}: largest gap {100 * worst:+.3f} % (allowed +0.100 %)")


if __name__ == "__main__":
    main()
