"""Speed of the workspace analyses (medians over repeats).

    python benchmarks/workspace.py [--repeats 3] [--voxel 0.05]

Targets (issue 4): cloud of 10^6 samples with singularity measures ≤ 2 s; one
dexterous zone at 5° (72 × 37 cells) ≤ 0.2 s, with a wrench ≤ 0.5 s; the
whole-workspace capability map at 5 cm ≤ 60 s.
"""

from __future__ import annotations

import argparse
import statistics
import time

import stiffpose as sp


def med(fn, repeats):
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--voxel", type=float, default=0.05)
    ap.add_argument("--directions", type=int, default=50)
    a = ap.parse_args()
    r = sp.load_robot("fanuc_m10ia")
    t, c = med(lambda: sp.workspace_cloud(r, 10 ** 6, rng=0), a.repeats)
    print(f"workspace cloud 1e6 samples + singularity measures: {t:.2f} s ({c.singular.mean():.1%} near-singular)")
    pts = sp.thesis_grid()[::10]
    t, _ = med(lambda: [sp.dexterous_zone(r, p) for p in pts], a.repeats)
    print(f"dexterous zone 72x37, bare flange: {t / len(pts) * 1e3:.1f} ms per point")
    w = [0, 0, -250.0, 0, 0, -3.0]
    t, _ = med(lambda: [sp.dexterous_zone(r, p, wrench=w) for p in pts], a.repeats)
    print(f"dexterous zone 72x37 with a wrench: {t / len(pts) * 1e3:.1f} ms per point")
    rt = r.with_tool(sp.frames.transform(p=[0.03, 0.0, 0.25]))
    t, _ = med(lambda: [sp.dexterous_zone(rt, p) for p in pts[:3]], 1)
    print(f"dexterous zone 72x37, off-axis tool (36 γ samples): {t / 3 * 1e3:.0f} ms per point")
    t0 = time.perf_counter()
    m = sp.capability_map(r, voxel=a.voxel, directions=a.directions, progress=True)
    print(f"capability map at {a.voxel * 100:.0f} cm, {a.directions} directions: {time.perf_counter() - t0:.1f} s, "
          f"{len(m.centres)} voxels, {(m.fraction > 0).sum()} reachable")


if __name__ == "__main__":
    main()
