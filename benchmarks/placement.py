"""Worktable placement: quality against random placements, speed and scaling.

    python benchmarks/placement.py [--random 200] [--plot docs/figures/placement_floor.png]

Quality: the answer for problems/worktable_placement.toml against the naive
placement (table centred in front of the robot) and against --random uniform
random placements in the same search box, all evaluated with the same inner
posture planner. Speed: a 6-hole problem on 1 and 2 workers, and the time per
placement evaluation against the number of holes.
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

import numpy as np

import stiffpose as sp
from stiffpose.planning import placement as PL
from stiffpose.planning import place as PLS
from stiffpose.robot import data_root

PROBLEM = data_root() / "problems/worktable_placement.toml"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--random", type=int, default=200)
    ap.add_argument("--plot", default=None)
    a = ap.parse_args()
    p = sp.load_problem(PROBLEM).spec
    t = time.perf_counter()
    r = sp.place_worktable(p)
    t_full = time.perf_counter() - t
    print(f"{PROBLEM.name}: {len(p.holes)} holes, {r.evaluations} placements in {t_full:.1f} s on "
          f"{os.cpu_count()} workers; pose x = {r.pose[0]:.3f} m, y = {r.pose[1]:.3f} m, "
          f"yaw = {np.rad2deg(r.pose[2]):.1f}°, max deflection {r.objective * 1e6:.2f} µm")
    nv = r.naive["objective_m"]
    print(f"  naive placement: {nv * 1e6:.2f} µm  → {100 * (1 - r.objective / nv):.1f} % less")
    if a.plot:
        from stiffpose.output.plots import plot_placement
        plot_placement(p, r, a.plot, title="worktable placement (problems/worktable_placement.toml)")
    rng = np.random.default_rng(7)
    lo = np.array([p.x[0], p.y[0], p.yaw[0]])
    hi = np.array([p.x[1], p.y[1], p.yaw[1]])
    poses = lo + rng.random((a.random, 3)) * (hi - lo)
    t = time.perf_counter()
    with ProcessPoolExecutor() as ex:
        vals = np.array([o for _, o, _ in ex.map(PLS.work, [(p, q) for q in poses])])
    feas = np.isfinite(vals)
    best_rand = vals[feas].min() if feas.any() else np.inf
    print(f"  {a.random} random placements ({time.perf_counter() - t:.0f} s): {feas.sum()} feasible, best "
          f"{best_rand * 1e6:.2f} µm, median {np.median(vals[feas]) * 1e6:.2f} µm → ours is "
          f"{100 * (r.objective / best_rand - 1):+.2f} % against the best random one")
    # speed of a 6-hole problem and scaling
    p6 = replace(p, holes=p.holes[:6])
    for w in (1, 2):
        t = time.perf_counter()
        r6 = sp.place_worktable(p6, workers=w)
        print(f"6-hole problem, {w} worker(s): {time.perf_counter() - t:.1f} s ({r6.evaluations} placements)")
    pose = r.pose
    for k in (1, 3, 6, 10):
        pk = replace(p, holes=p.holes[:k])
        PL.evaluate_placement(pk, pose)
        t = time.perf_counter()
        for _ in range(3):
            PL.evaluate_placement(pk, pose)
        print(f"  one placement evaluation with {k:2d} holes: {(time.perf_counter() - t) / 3 * 1e3:.0f} ms")


if __name__ == "__main__":
    main()


def dense_grid(problem, levels=(3, 3, 8, 3, 3, 3), workers=None):
    """Every point of a grid over the problem's variables (x, y, yaw, z, tilt_x, tilt_y; a fixed one
    counts once), evaluated like the planner does: ``(best objective [m], best variables (6,), count,
    feasible count)``."""
    import itertools
    import os
    from stiffpose.pools import process_pool
    lo, hi = problem.bounds()
    axes = []
    for a, b, n in zip(lo, hi, levels):
        if b <= a or n <= 1:
            axes.append([a])
        elif np.isclose(b - a, 2 * np.pi):                      # a full turn: no duplicate end point
            axes.append(list(np.linspace(a, b, n, endpoint=False)))
        else:
            axes.append(list(np.linspace(a, b, n)))
    pts = [np.array(v) for v in itertools.product(*axes)]
    with process_pool(workers or os.cpu_count() or 1) as ex:
        res = list(ex.map(PLS.work, [(problem, p) for p in pts], chunksize=8))
    objs = np.array([o for _, o, _ in res])
    i = int(np.argmin(objs))
    return float(objs[i]), res[i][0], len(pts), int(np.isfinite(objs).sum())


def fixture_study():
    """docs/placement.md: the bundled fixture problem against its naive setup and a dense grid."""
    job = sp.load_problem(sp.data_root() / "problems/fixture_placement.toml")
    r = sp.place_worktable(job)
    g = dense_grid(job.spec)
    return r, g
