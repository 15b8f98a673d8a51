"""A 6-variable worktable placement for 20 holes on a Dask LocalCluster: 4 workers against 1
(docs/placement.md, "Scale").

    python benchmarks/placement_dask.py [--samples 32]

The problem: a 0.3 m cube on a fixture that tilts about both table axes, 20 holes in a 5 × 4 pattern on
its side face, the table's x, y, yaw, height, and both tilts searched. Each LocalCluster is started
before the clock runs (worker start-up is not placement work); the answers must be equal.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

import stiffpose as sp

ROOT = Path(__file__).resolve().parents[1]


def problem(samples: int = 32):
    holes = "".join(f'[[holes]]\nname = "H{i + 1}"\npoint = [0.15, {y:.3f}, {z:.3f}]\naxis = [-1.0, 0.0, 0.0]\n'
                    for i, (y, z) in enumerate((y, z) for z in np.linspace(0.05, 0.25, 5)
                                               for y in np.linspace(-0.09, 0.09, 4)))
    text = f'''kind = "placement"
scenario = "{ROOT / 'scenarios/cells/m10ia_open_cell.toml'}"
[worktable]
size = [0.5, 0.5, 0.6]
[part]
size = [0.3, 0.3, 0.3]
[defaults]
thrust = 300.0
torque = 3.0
{holes}
[search]
angle_unit = "deg"
x = [0.4, 1.2]
y = [-0.8, 0.8]
yaw = [-180.0, 180.0]
z = [0.3, 0.9]
tilt_x = [-20.0, 20.0]
tilt_y = [-30.0, 30.0]
samples = {samples}
refine_starts = 1
refine_steps = 2
map_steps = 0
'''
    p = Path(tempfile.mkdtemp()) / "dask20.toml"
    p.write_text(text)
    return sp.load_problem(p).spec


def run(spec, workers: int):
    from distributed import Client, LocalCluster
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            Client(cl) as client:
        client.run(lambda: None)                     # workers up before the clock
        t = time.perf_counter()
        r = sp.place_worktable(spec, executor=client.get_executor())
        return time.perf_counter() - t, r


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=32)
    a = ap.parse_args()
    spec = problem(a.samples)
    t1, r1 = run(spec, 1)
    t4, r4 = run(spec, 4)
    assert np.allclose(r1.variables, r4.variables)
    print(f"20 holes, 6 variables, {r1.evaluations} placements, {os.cpu_count()} cores: 1 worker {t1:.1f} s, "
          f"4 workers {t4:.1f} s, speed-up {t1 / t4:.2f}; answer {np.round(r4.variables, 3).tolist()}, "
          f"{r4.objective * 1e6:.2f} µm")


if __name__ == "__main__":
    main()
