"""Planner time per hole in every mode — fixed axis, a 15° tilt cone, a free axis — on random holes of
the bundled cell, feasible and infeasible apart (an infeasible answer must come as fast as a feasible one).

    python benchmarks/modes.py [--holes 150] [--seed 5]

Holes: points uniform in the box x ∈ [0.2, 1.3], y ∈ [−0.8, 1.2], z ∈ [0, 1.2] m around the table and
the fixture, axes uniform on the sphere; about half cannot be drilled (out of reach, inside the table
or the fixture, colliding everywhere). Each hole is planned with the diagnosis (the reason an
infeasible hole gets), one core, after one warm-up call.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import stiffpose as sp

CELL = sp.data_root() / "scenarios/cells/m10ia_drilling_cell.toml"
MODES = (("fixed axis", 0.0, False), ("15° tilt cone", 15.0, False), ("free axis", 0.0, True))


def run(n: int = 150, seed: int = 5):
    cell = sp.load_scenario(CELL)
    sp.plan_posture(cell, sp.Hole([0.75, -0.2, 0.55], [0, 0, -1.0]))
    rng = np.random.default_rng(seed)
    holes = []
    for _ in range(n):
        p = rng.uniform([0.2, -0.8, 0.0], [1.3, 1.2, 1.2])
        a = rng.normal(size=3)
        holes.append((p, a / np.linalg.norm(a)))
    out = {}
    for name, tilt, free in MODES:
        t_ok, t_bad = [], []
        for p, a in holes:
            t = time.perf_counter()
            r = sp.plan_posture(cell, sp.Hole(p, None if free else a), tilt_deg=tilt)
            (t_ok if r.status.answered else t_bad).append(time.perf_counter() - t)
        out[name] = (np.array(t_ok), np.array(t_bad))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--holes", type=int, default=150)
    ap.add_argument("--seed", type=int, default=5)
    a = ap.parse_args()
    res = run(a.holes, a.seed)
    print(f"{a.holes} random holes of the bundled cell, s per hole (median / max)")
    print(f"  {'mode':<16s} {'feasible':>9s} {'median':>8s} {'max':>7s} {'infeasible':>11s} {'median':>8s} {'max':>7s}")
    for name, (ok, bad) in res.items():
        print(f"  {name:<16s} {len(ok):9d} {np.median(ok):8.3f} {ok.max():7.3f} {len(bad):11d} "
              f"{np.median(bad):8.3f} {bad.max():7.3f}")


if __name__ == "__main__":
    main()
