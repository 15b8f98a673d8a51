"""The job as a ROS ``trajectory_msgs/JointTrajectory`` (JSON): what a joint-trajectory controller follows.

Every move is sampled along its own time profile (:mod:`stiffpose.job.timing`): joint moves with ruckig,
phase-synchronised (the joints on the straight joint-space segment the planner checked), linear moves
along their TCP line (position interpolated, orientation turned at a constant rate) with the 1-DoF
jerk-limited profile of the arc length, the joints by Newton tracking from the previous sample (the
planned branch).  Each point has positions [rad], velocities [rad/s] (``J⁻¹ ẋ``) and accelerations
[rad/s²] (``J⁻¹ (ẍ − J̇ q̇)``); linear moves are densified until a controller interpolating the joints
linearly between two points keeps the TCP within :data:`TOLERANCE_M` of the line.  Waits (spindle
run-up, dwell) hold the posture.  The first point is the start at ``t = 0``.
"""

from __future__ import annotations

import numpy as np

from stiffpose.errors import SolverError
from stiffpose.frames import pose_error, rotation_vector
from stiffpose.job.program import IOEvent

#: the largest TCP distance from the line between two points of a linear move [m] (joint interpolation)
TOLERANCE_M = 2e-6
#: the sampling interval of every move [s] (denser where a linear move needs it)
DT = 0.05


def _profile(n, p0, p1, v, a, j):
    from ruckig import InputParameter, Result, Ruckig, Synchronization, Trajectory
    inp = InputParameter(n)
    inp.current_position, inp.target_position = list(map(float, p0)), list(map(float, p1))
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = list(v), list(a), list(j)
    inp.synchronization = Synchronization.Phase
    tr = Trajectory(n)
    if Ruckig(n).calculate(inp, tr) not in (Result.Working, Result.Finished):
        raise SolverError(f"ruckig: no profile from {list(p0)} to {list(p1)}")
    return tr


def _rot(axis_angle):
    """Rotation matrices ``(..., 3, 3)`` of rotation vectors ``(..., 3)`` (Rodrigues)."""
    a = np.asarray(axis_angle, float)
    th = np.linalg.norm(a, axis=-1)[..., None, None]
    k = a / np.where(th[..., 0] > 1e-15, th[..., 0], 1.0)
    K = np.zeros(a.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -k[..., 2], k[..., 1], -k[..., 0]
    K[..., 1, 0], K[..., 2, 0], K[..., 2, 1] = k[..., 2], -k[..., 1], k[..., 0]
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


class _Line:
    """A linear move's TCP line: ``T(u)`` for ``u`` ∈ [0, 1] of the way, and its joints by Newton tracking
    (batched over samples, from an initial guess in the planned branch)."""

    def __init__(self, robot, q0, q1):
        self.robot = robot
        self.T0, T1 = robot.fk(q0), robot.fk(q1)
        self.d = T1[:3, 3] - self.T0[:3, 3]
        self.L = float(np.linalg.norm(self.d))
        self.w = self.T0[:3, :3] @ rotation_vector(self.T0[:3, :3].T @ T1[:3, :3])      # world rotation vector

    def pose(self, u):
        u = np.asarray(u, float)
        T = np.broadcast_to(self.T0, u.shape + (4, 4)).copy()
        T[..., :3, 3] = self.T0[:3, 3] + u[..., None] * self.d
        T[..., :3, :3] = _rot(u[..., None] * self.w) @ self.T0[:3, :3]
        return T

    def track(self, q, u):
        """Joints ``(K, n)`` on the line at ``u (K,)``, Newton from ``q (K, n)``."""
        T = self.pose(u)
        q = np.array(q, float)
        for _ in range(30):
            Tq, J = self.robot.fk_jacobian(q)
            e = pose_error(T, Tq)
            if np.abs(e).max(initial=0.0) < 1e-13:
                return q
            q = q + np.linalg.solve(J, e[..., None])[..., 0]
        raise SolverError("trajectory: the joints do not follow a linear move's line (a singularity?)")

    def deviation(self, qa, qb) -> np.ndarray:
        """``(K,)`` the TCP distances from the line at the joint-space midpoints of sample pairs [m]."""
        p = self.robot.fk(0.5 * (qa + qb))[..., :3, 3] - self.T0[:3, 3]
        if self.L == 0:
            return np.linalg.norm(p, axis=-1)
        t = self.d / self.L
        return np.linalg.norm(p - (p @ t)[..., None] * t, axis=-1)

    def derivatives(self, q, ds, dds):
        """Joint velocities and accelerations ``(K, n)`` for arc-length rates ``ds`` [m/s], ``dds`` [m/s²]."""
        u_dot = (ds / self.L if self.L else 0.0 * ds)[..., None]
        u_ddot = (dds / self.L if self.L else 0.0 * dds)[..., None]
        xd = np.concatenate([u_dot * self.d, u_dot * self.w], axis=-1)
        xdd = np.concatenate([u_ddot * self.d, u_ddot * self.w], axis=-1)
        J = self.robot.jacobian(q)
        qd = np.linalg.solve(J, xd[..., None])[..., 0]
        h = 1e-6
        dJ = (self.robot.jacobian(q + h * qd) - self.robot.jacobian(q - h * qd)) / (2 * h)
        qdd = np.linalg.solve(J, (xdd - (dJ @ qd[..., None])[..., 0])[..., None])[..., 0]
        return qd, qdd


def _linear(robot, q0, m, lim):
    line = _Line(robot, q0, m.q_target)
    v = m.speed
    a = v / lim.ramp_s
    tr = _profile(1, [0.0], [line.L], [v], [a], [a / lim.jerk_s]) if line.L > 0 else None
    dur = tr.duration if tr is not None else 0.0
    ts = np.linspace(0.0, dur, max(2, int(np.ceil(dur / DT)) + 1))
    state = lambda t: np.array(tr.at_time(float(t))).ravel() if tr is not None else np.zeros(3)    # noqa: E731
    S = np.array([state(t) for t in ts])                               # (K, 3): s, ṡ, s̈
    u = S[:, 0] / line.L if line.L else np.ones(len(ts))
    qs = np.asarray(q0, float) + u[:, None] * (np.asarray(m.q_target, float) - q0)   # the branch's neighbourhood
    qs = line.track(qs, u)
    for _ in range(40):                                  # bisect where joint interpolation leaves the line
        bad = np.flatnonzero((line.deviation(qs[:-1], qs[1:]) > TOLERANCE_M) & (np.diff(ts) > 1e-5))
        if not len(bad):
            break
        tm = 0.5 * (ts[bad] + ts[bad + 1])
        Sm = np.array([state(t) for t in tm])
        um = Sm[:, 0] / line.L if line.L else np.ones(len(tm))
        qm = line.track(0.5 * (qs[bad] + qs[bad + 1]), um)
        ts, S, qs = (np.insert(x, bad + 1, y, axis=0) for x, y in ((ts, tm), (S, Sm), (qs, qm)))
    if np.abs(np.diff(qs, axis=0)).max(initial=0.0) > 0.05:
        raise SolverError(f"trajectory: {m.label} leaves its branch (a joint step > 0.05 rad)")
    qs[0], qs[-1] = q0, m.q_target
    qd, qdd = line.derivatives(qs, S[:, 1], S[:, 2])
    return list(zip(ts, qs, qd, qdd)), dur


def _joint(q0, m, lim):
    tr = _profile(len(q0), q0, m.q_target, lim.velocity, lim.acceleration, lim.jerk)
    ts = np.linspace(0.0, tr.duration, max(2, int(np.ceil(tr.duration / DT)) + 1))
    return [(t, *(np.asarray(x, float) for x in tr.at_time(t))) for t in ts], tr.duration


def iter_samples(program, robot):
    """The samples of :func:`samples`, one at a time (a long program's samples are never all held)."""
    lim = program.limits
    if lim is None:
        raise SolverError("trajectory: the program carries no motion limits (plan it with stiffpose.job.plan)")
    q = np.asarray(program.moves[0].q_start, float)
    zero = np.zeros_like(q)
    yield 0.0, q, zero, zero
    t0 = 0.0
    for st in program.steps():
        if isinstance(st, IOEvent):
            if st.kind == "wait" and st.seconds > 0:
                t0 += st.seconds
                yield t0, q, zero, zero
            continue
        pts, dur = (_linear(robot, q, st, lim) if st.linear else _joint(q, st, lim))
        for t, a, b, c in pts[1:]:
            yield t0 + t, a, b, c
        t0 += dur
        q = np.asarray(pts[-1][1], float)


def samples(program, robot) -> list:
    """``[(t [s], q (n,), q̇ (n,), q̈ (n,)), …]`` of the whole program from its start (see the module text)."""
    return list(iter_samples(program, robot))


def _point(t, q, qd, qdd) -> dict:
    sec = int(np.floor(t))
    ns = int(round((t - sec) * 1e9))
    sec, ns = (sec + 1, 0) if ns >= 1_000_000_000 else (sec, ns)
    return {"positions": q.tolist(), "velocities": qd.tolist(), "accelerations": qdd.tolist(),
            "effort": [], "time_from_start": {"sec": sec, "nanosec": ns}}


def _head(robot) -> dict:
    return {"header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": ""}, "joint_names": list(robot.joint_names)}


def trajectory_msg(program, robot) -> dict:
    """The program as a ``trajectory_msgs/JointTrajectory`` dict (JSON-ready): ``header``, ``joint_names``
    (the URDF's) and ``points`` (positions [rad], velocities [rad/s], accelerations [rad/s²], effort,
    ``time_from_start`` {sec, nanosec})."""
    return {**_head(robot), "points": [_point(*s) for s in iter_samples(program, robot)]}


def trajectory_json(program, robot):
    """The text of ``json.dumps(trajectory_msg(program, robot), indent=1) + "\\n"`` in pieces, one point at a
    time (a 1000-hole job has ~90 000 points, ~70 MB of JSON: never held as one string or one dict);
    :func:`~stiffpose.io.files.write_atomic` writes them as they come."""
    import json
    head = json.dumps({**_head(robot), "points": []}, indent=1)
    yield head[:-len("[]\n}")] + "["
    sep = "\n"
    for s in iter_samples(program, robot):
        yield sep + _point_text(_point(*s))
        sep = ",\n"
    yield ("]" if sep == "\n" else "\n ]") + "\n}\n"


def _number(x) -> str:
    """A number as ``json.dumps`` writes it (``float.__repr__``; NaN, Infinity, -Infinity)."""
    if isinstance(x, float):
        return repr(x) if x == x and abs(x) != float("inf") else ("NaN" if x != x else "Infinity" if x > 0 else "-Infinity")
    return str(int(x))


def _point_text(p: dict) -> str:
    """``json.dumps(p, indent=1)`` of a :func:`_point`, every line indented by two more spaces — the same
    text, written out (json's indenting encoder is pure Python: 55 % of the trajectory's time)."""
    fields = []
    for k in ("positions", "velocities", "accelerations", "effort"):
        v = p[k]
        fields.append(f'   "{k}": []' if not v else f'   "{k}": [\n' + ",\n".join("    " + _number(x) for x in v) + "\n   ]")
    t = p["time_from_start"]
    fields.append(f'   "time_from_start": {{\n    "sec": {_number(t["sec"])},\n    "nanosec": {_number(t["nanosec"])}\n   }}')
    return "  {\n" + ",\n".join(fields) + "\n  }"
