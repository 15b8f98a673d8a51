"""Per-pose times of batch FK, Jacobian and all-branch IK, against peers in the same run.

    python benchmarks/kinematics.py [--n 100000] [--repeats 5]
    python benchmarks/kinematics.py --single      # one pose per call, against peers called the same way
    python benchmarks/kinematics.py --memory      # all-branch IK of 10⁶ poses: time and peak memory

Peers (optional, ``pip install ".[bench]"``): Peter Corke's roboticstoolbox-python
(ETS ``fkine`` / ``jacob0`` / C++ ``ik_LM``) and pinocchio (FK + Jacobian), all
on the same URDF. Prints medians over repeats and ratios to stiffpose.
"""

from __future__ import annotations

import argparse
import gc
import statistics
import time
from pathlib import Path

import numpy as np

import stiffpose as sp

URDF = Path(__file__).resolve().parents[1] / "scenarios/robots/fanuc_m10ia/m10ia.urdf"


def median_time(fn, repeats):
    ts = []
    for _ in range(repeats):
        gc.collect()
        t = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t)
        del out
    return statistics.median(ts)


def single(n: int = 2000, repeats: int = 5):
    """One pose per call — stiffpose, roboticstoolbox ETS and pinocchio each called n times in a loop
    (like against like); medians over repeats, µs per call."""
    robot = sp.load_robot("fanuc_m10ia")
    q = np.random.default_rng(1).uniform(robot.lower, robot.upper, (n, 6))
    T = robot.fk(q)
    robot.fk(q[0]), robot.jacobian(q[0]), robot.ik(T[0])           # compile / warm up
    us = lambda t: t / n * 1e6                                      # noqa: E731
    rows = [("stiffpose fk (one pose per call)", us(median_time(lambda: [robot.fk(x) for x in q], repeats))),
            ("stiffpose jacobian (one pose per call)", us(median_time(lambda: [robot.jacobian(x) for x in q], repeats))),
            ("stiffpose all-branch IK (one pose per call)", us(median_time(lambda: [robot.ik(x) for x in T], repeats)))]
    try:
        import roboticstoolbox as rtb
        ets = rtb.Robot.URDF(str(URDF)).ets(end="tool0")
        rows += [("roboticstoolbox ETS fkine (per call)", us(median_time(lambda: [ets.fkine(x) for x in q], repeats))),
                 ("roboticstoolbox ETS jacob0 (per call)", us(median_time(lambda: [ets.jacob0(x) for x in q], repeats)))]
    except Exception as exc:  # pragma: no cover - optional peer
        rows.append((f"roboticstoolbox unavailable ({type(exc).__name__})", float("nan")))
    try:
        import pinocchio as pin
        model = pin.buildModelFromUrdf(str(URDF))
        data = model.createData()

        def pin_fk():
            for x in q:
                pin.framesForwardKinematics(model, data, x)
        rows.append(("pinocchio framesForwardKinematics (per call)", us(median_time(pin_fk, repeats))))
    except Exception as exc:  # pragma: no cover
        rows.append((f"pinocchio unavailable ({type(exc).__name__})", float("nan")))
    print(f"one pose per call, {n} calls, medians of {repeats}, µs per call")
    for name, t in rows:
        print(f"  {name:<56s} {t:9.2f}")


RTB_URDFS = ("abb_irb140_description/urdf/irb140.urdf", "kuka_description/kuka_kr16/urdf/kr16_2.urdf")


def _meshless(src: Path, folder: Path) -> Path:
    """A copy of a URDF without visual / collision elements (their package:// meshes are not shipped)."""
    import xml.etree.ElementTree as ET
    tree = ET.parse(src)
    for link in tree.getroot().iter("link"):
        for tag in ("visual", "collision"):
            for e in link.findall(tag):
                link.remove(e)
    out = folder / src.name
    tree.write(out)
    return out


def batch_peers(n: int, repeats: int):
    """Batched FK, like against like: stiffpose ``robot.fk(Q)`` and roboticstoolbox's own batched
    evaluations (``ETS.eval(Q)``, its fastest, and ``ETS.fkine(Q)``) of the same URDF, on the M-10iA
    and two URDFs that ship with roboticstoolbox (ABB IRB 140, KUKA KR 16). µs per pose."""
    import tempfile
    import warnings
    try:
        import rtbdata
        import roboticstoolbox as rtb
    except ImportError:                                        # pragma: no cover - optional peer
        print("roboticstoolbox unavailable: pip install '.[bench]'")
        return
    data = Path(rtbdata.__file__).parent / "xacro"
    print(f"batched FK, N = {n}, medians of {repeats}, µs per pose (like against like: one call per batch)")
    print(f"  {'robot':<16s} {'stiffpose fk':>13s} {'rtb ETS.eval':>13s} {'rtb ETS.fkine':>14s} {'eval / stiffpose':>17s}")
    with tempfile.TemporaryDirectory() as d:
        for src in (URDF, *(data / u for u in RTB_URDFS)):
            f = _meshless(Path(src), Path(d))
            robot = sp.load_robot(f, meshes=False)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ets = rtb.Robot.URDF(str(f)).ets(end="tool0")
            q = np.random.default_rng(0).uniform(robot.lower, robot.upper, (n, robot.n))
            err = np.abs(robot.fk(q[:1000]) - np.asarray(ets.eval(q[:1000]))).max()
            assert err < 1e-12, f"{robot.name}: stiffpose and roboticstoolbox disagree by {err:.1e}"
            t_sp = median_time(lambda: robot.fk(q), repeats) / n * 1e6
            t_ev = median_time(lambda: ets.eval(q), repeats) / n * 1e6
            t_fk = median_time(lambda: ets.fkine(q), repeats) / n * 1e6
            print(f"  {robot.name:<16s} {t_sp:13.3f} {t_ev:13.3f} {t_fk:14.3f} {t_ev / t_sp:16.1f}×")


def memory(n: int = 1_000_000):
    """All-branch IK of n poses: time, traced peak memory against the solutions returned and the padded
    (N, M, 6) array the old result held."""
    import tracemalloc
    robot = sp.load_robot("fanuc_m10ia")
    T = robot.fk(np.random.default_rng(0).uniform(robot.lower, robot.upper, (n, 6)))
    robot.ik(T[:10])
    tracemalloc.start()
    t = time.perf_counter()
    s = robot.ik(T)
    dt = time.perf_counter() - t
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    kept = s.rows.nbytes + s.row_branch.nbytes + s.counts.nbytes
    padded = int(s.count.max()) * n * 6 * 8
    print(f"all-branch IK of {n} poses: {dt:.2f} s ({dt / n * 1e6:.2f} µs per pose), {len(s)} solutions "
          f"(mean {s.count.mean():.1f}, max {int(s.count.max())})")
    print(f"  solutions returned {kept / 1e6:.0f} MB; peak traced {peak / 1e6:.0f} MB ({peak / kept:.2f}×); "
          f"a padded (N, M, 6) array would be {padded / 1e6:.0f} MB")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--peer-n", type=int, default=2000, help="poses for the (per-pose looped) peers")
    ap.add_argument("--numeric", type=int, default=20, help="poses for the numerical IK (URDF robot, no OPW)")
    ap.add_argument("--single", action="store_true", help="one pose per call instead of batches")
    ap.add_argument("--memory", action="store_true", help="time and memory of the all-branch IK of 10⁶ poses")
    a = ap.parse_args()
    if a.single:
        return single(repeats=a.repeats)
    if a.memory:
        return memory()
    robot = sp.load_robot("fanuc_m10ia")
    rng = np.random.default_rng(0)
    q = rng.uniform(robot.lower, robot.upper, (a.n, 6))
    T = robot.fk(q)
    robot.ik(T[:10])
    us = lambda t, n: t / n * 1e6                                   # noqa: E731
    t_fk = us(median_time(lambda: robot.fk(q), a.repeats), a.n)
    t_j = us(median_time(lambda: robot.jacobian(q), a.repeats), a.n)
    t_ik = us(median_time(lambda: robot.ik(T), a.repeats), a.n)
    sols = robot.ik(T)
    print(f"stiffpose batches, M-10iA, N = {a.n}, medians of {a.repeats}, µs per pose")
    print(f"  {'FK':<60s} {t_fk:9.3f}")
    print(f"  {'Jacobian':<60s} {t_j:9.3f}")
    print(f"  {f'all-branch IK (mean {sols.count.mean():.1f} solutions per pose)':<60s} {t_ik:9.3f}")
    batch_peers(a.n, a.repeats)
    rows = []
    try:
        import roboticstoolbox as rtb
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ets = rtb.Robot.URDF(str(URDF)).ets(end="tool0")
        qp = q[: a.peer_n]
        rows.append(("roboticstoolbox ETS jacob0 (no batch form: per pose)", us(median_time(lambda: [ets.jacob0(x) for x in qp], 3), len(qp)), t_j))
        Tp = T[: 200]
        rows.append(("roboticstoolbox C++ ik_LM, one branch (no batch form: per pose)", us(median_time(lambda: [ets.ik_LM(x) for x in Tp], 3), len(Tp)), t_ik))
    except Exception as exc:  # pragma: no cover - optional peer
        rows.append((f"roboticstoolbox unavailable ({type(exc).__name__}: {exc})", float("nan"), 1.0))
    try:
        import pinocchio as pin
        model = pin.buildModelFromUrdf(str(URDF))
        data = model.createData()
        fid = model.getFrameId("tool0")
        qp = q[: a.peer_n]

        def pin_fk_jac():
            for x in qp:
                pin.computeJointJacobians(model, data, x)
                pin.updateFramePlacements(model, data)
                pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        rows.append(("pinocchio FK + Jacobian (no batch form: per pose)", us(median_time(pin_fk_jac, 3), len(qp)), t_j))
    except Exception as exc:  # pragma: no cover
        rows.append((f"pinocchio unavailable ({type(exc).__name__})", float("nan"), 1.0))
    print("peers without a batch form (not like for like; for scale only), µs per pose")
    for name, t, ref in rows:
        print(f"  {name:<72s} {t:9.3f}   ({t / ref:.1f}× stiffpose batch)")
    if a.numeric:
        ru = sp.load_robot(URDF)                              # the same robot without its OPW parameters
        Tn = T[: a.numeric]
        t = median_time(lambda: ru.ik(Tn), 1) / len(Tn)
        print(f"numerical IK (Levenberg–Marquardt, {len(Tn)} poses, URDF without OPW): {t:.2f} s per pose")


if __name__ == "__main__":
    main()
