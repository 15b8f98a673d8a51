"""Per-pose times of batch FK, Jacobian and all-branch IK, against peers in the same run.

    python benchmarks/kinematics.py [--n 100000] [--repeats 5]
    python benchmarks/kinematics.py --single      # one pose per call, against peers called the same way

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


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--peer-n", type=int, default=2000, help="poses for the (per-pose looped) peers")
    ap.add_argument("--numeric", type=int, default=20, help="poses for the numerical IK (URDF robot, no OPW)")
    ap.add_argument("--single", action="store_true", help="one pose per call instead of batches")
    a = ap.parse_args()
    if a.single:
        return single(repeats=a.repeats)
    robot = sp.load_robot("fanuc_m10ia")
    rng = np.random.default_rng(0)
    q = rng.uniform(robot.lower, robot.upper, (a.n, 6))
    T = robot.fk(q)
    rows = []
    us = lambda t, n: t / n * 1e6
    t_fk = us(median_time(lambda: robot.fk(q), a.repeats), a.n)
    t_j = us(median_time(lambda: robot.jacobian(q), a.repeats), a.n)
    t_ik = us(median_time(lambda: robot.ik(T), a.repeats), a.n)
    sols = robot.ik(T)
    rows += [("stiffpose batch FK", t_fk), ("stiffpose batch Jacobian", t_j),
             (f"stiffpose all-branch IK (mean {sols.count.mean():.1f} sols/pose, M = {sols.q.shape[1]})", t_ik)]
    try:
        import roboticstoolbox as rtb
        r = rtb.Robot.URDF(str(URDF))
        ets = r.ets(end="tool0") if hasattr(r, "ets") else r
        qp = q[: a.peer_n]
        t = us(median_time(lambda: [ets.fkine(x) for x in qp], 3), len(qp))
        rows.append(("roboticstoolbox ETS fkine (per pose)", t))
        t = us(median_time(lambda: [ets.jacob0(x) for x in qp], 3), len(qp))
        rows.append(("roboticstoolbox ETS jacob0 (per pose)", t))
        Tp = T[: 200]
        t = us(median_time(lambda: [ets.ik_LM(x) for x in Tp], 3), len(Tp))
        rows.append(("roboticstoolbox C++ ik_LM, one branch (per pose)", t))
    except Exception as exc:  # pragma: no cover - optional peer
        rows.append((f"roboticstoolbox unavailable ({type(exc).__name__}: {exc})", float("nan")))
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

        def pin_fk():
            for x in qp:
                pin.framesForwardKinematics(model, data, x)

        rows.append(("pinocchio FK (per call)", us(median_time(pin_fk, 3), len(qp))))
        rows.append(("pinocchio FK + Jacobian (per call)", us(median_time(pin_fk_jac, 3), len(qp))))
    except Exception as exc:  # pragma: no cover
        rows.append((f"pinocchio unavailable ({type(exc).__name__})", float("nan")))
    if a.numeric:
        ru = sp.load_robot(URDF)                              # the same robot without its OPW parameters
        Tn = T[: a.numeric]
        t = median_time(lambda: ru.ik(Tn), 1) / len(Tn)
        print(f"numerical IK (Levenberg–Marquardt, {len(Tn)} poses, URDF without OPW): {t:.2f} s per pose")
    print(f"N = {a.n}, repeats = {a.repeats}, medians in µs per pose")
    ref = {"FK": t_fk, "Jacobian": t_j, "jacob0": t_j, "fkine": t_fk, "ik_LM": t_ik, "IK": t_ik}
    for name, t in rows:
        key = next((k for k in ("ik_LM", "jacob0", "fkine", "Jacobian", "IK", "FK") if k in name), None)
        ratio = "" if name.startswith("stiffpose") or key is None or not np.isfinite(t) else \
            f"   ({t / ref[key]:.1f}× stiffpose)"
        print(f"  {name:<72s} {t:9.3f}{ratio}")


if __name__ == "__main__":
    main()
