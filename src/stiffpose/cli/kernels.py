"""The first run of a fresh install: numba compiles stiffpose's kernels (closed-form IK, the chain walk,
box distances, singularity measures, the job's move times, linear moves and tour polish) once and keeps
them in its cache (``cache=True``: ``__pycache__`` beside the sources, or ``$NUMBA_CACHE_DIR``); later runs
load them.  A command that finds them missing
from the cache says so before it starts; ``python -m stiffpose.cli.kernels`` compiles them at install
time (docs/file-formats.md, "The first run").
"""

from __future__ import annotations

import os

#: the kernels every planning command runs: (module, function)
#: (the OPW kernels are compiled by kinematics.opw_fast from their source in kinematics.opw_kernels, which names
#: their cache files)
CORE = (("stiffpose.kinematics.opw_kernels", "check_poses"), ("stiffpose.kinematics.opw_kernels", "candidates"),
        ("stiffpose.kinematics.opw_kernels", "winding_counts"), ("stiffpose.kinematics.opw_kernels", "winding_rows"),
        ("stiffpose.kinematics.fast", "_walk"), ("stiffpose.collision.boxes", "box_box"),
        ("stiffpose.collision.boxes", "points_box"), ("stiffpose.collision.sphere_kernels", "box_gaps"),
        ("stiffpose.collision.sphere_kernels", "pair_gaps"), ("stiffpose.analysis.measures_fast", "measures"),
        ("stiffpose.job.kernels", "slowest_joint"), ("stiffpose.job.kernels", "least"), ("stiffpose.job.kernels", "follow"),
        ("stiffpose.job.kernels", "or_opt"))
#: what the note says the compile takes (docs/file-formats.md: measured on the 2-core test machine)
COMPILE_S = "30–90 s, once"


def uncompiled() -> list[str]:
    """The :data:`CORE` kernels (``module.function``) with no entry in numba's cache yet — empty once they
    are compiled.  Read from the cache's index files (``<module>.<function>-<line>.py<ver>.nbi``) without
    importing numba or the kernels' modules, so a light command stays light."""
    import glob
    out = []
    root = os.environ.get("NUMBA_CACHE_DIR")
    pkg = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))      # stiffpose/, no subpackage imported
    for name, attr in CORE:
        parts = name.split(".")[1:]
        folder, stem = os.path.join(pkg, *parts[:-1]), parts[-1]
        pattern = f"{stem}.{attr}-*.nbi"
        where = (os.path.join(root, "**", pattern) if root else os.path.join(folder, "__pycache__", pattern))
        if not glob.glob(where, recursive=True):
            out.append(f"{name}.{attr}")
    return out


def first_run_note() -> str | None:
    """The note a command prints (stderr) when the kernels are not compiled yet, else None."""
    missing = uncompiled()
    if not missing:
        return None
    return (f"first run: numba compiles stiffpose's numerical kernels ({COMPILE_S}; later runs load them from its "
            f"cache — or compile them now with: python -m stiffpose.cli.kernels)")


def compile_all() -> list[str]:
    """Compile every kernel into numba's cache by planning one hole of the bundled cell (the IK, chain,
    collision and margin kernels) and the worst case of a lateral load set; returns what was compiled."""
    import numpy as np

    import stiffpose as sp
    from stiffpose.io.paths import data_root
    before = set(uncompiled())
    cell = sp.load_scenario(data_root() / "scenarios/cells/m10ia_drilling_cell.toml")
    r = sp.plan_posture(cell, sp.Hole([0.95, -0.15, 0.55], [0, 0, -1], thrust=250.0, lateral=0.1),
                        objective="worst_case")
    cell.robot.ik(cell.robot.fk(r.q))                # every winding: the job's candidates
    from stiffpose.job.linear import linear_path      # the job's kernels: a linear move, move times
    from stiffpose.job.timing import least_cost, limits_of, move_times
    T = cell.robot.fk(r.q)
    T[2, 3] += 0.01
    linear_path(cell.robot, r.q, T)
    lim = limits_of(cell.robot)
    move_times(lim, r.q[None], np.zeros((1, cell.robot.n)))
    least_cost(lim, r.q[None], np.zeros((1, cell.robot.n)), [0], [0], 1.0)
    return sorted(before - set(uncompiled()))


if __name__ == "__main__":  # pragma: no cover - the install-time step
    import time
    t = time.perf_counter()
    done = compile_all()
    print(f"compiled {len(done)} kernels in {time.perf_counter() - t:.1f} s" if done else "the kernels were compiled")
