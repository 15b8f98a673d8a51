"""Linear tool moves along the drilling axis (approach, feed, retract): the TCP on a straight line at a
fixed orientation, the joints following in one IK branch — at each step the solution nearest the
previous one, with a bounded joint step, so the arm never jumps to another configuration."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: TCP step of the interpolation [m]
STEP = 0.002
#: the largest joint change allowed between two steps [rad] (a larger one is a branch jump)
MAX_JOINT_STEP = 0.05


@dataclass(frozen=True, eq=False)
class LinearPath:
    """``ok``; ``q (m, n)`` the joint path [rad]; ``length`` [m]; ``reason`` when not ok."""

    ok: bool
    q: np.ndarray
    length: float
    reason: str = ""


def linear_path(robot, q_start, T_end, step: float = STEP) -> LinearPath:
    """The joint path of a straight TCP move from ``fk(q_start)`` to ``T_end`` (same orientation).

    >>> import stiffpose as sp
    >>> r = sp.load_robot("fanuc_m10ia")
    >>> q0 = np.array([0.1, 0.3, -0.2, 0.0, -1.1, 0.4])
    >>> T = r.fk(q0); T[2, 3] -= 0.05
    >>> p = linear_path(r, q0, T)
    >>> p.ok, len(p.q), bool(np.allclose(r.fk(p.q[-1]), T, atol=1e-9))
    (True, 26, True)
    """
    q0 = np.asarray(q_start, float)
    T0 = robot.fk(q0)
    d = T_end[:3, 3] - T0[:3, 3]
    L = float(np.linalg.norm(d))
    m = max(2, int(np.ceil(L / step - 1e-9)) + 1)
    s = np.linspace(0.0, 1.0, m)
    T = np.broadcast_to(T_end, (m, 4, 4)).copy()
    T[:, :3, 3] = T0[:3, 3] + s[:, None] * d
    sols = robot.ik(T)
    path = [q0]
    for i in range(1, m):
        cand = sols.q[i][sols.valid[i]]
        if not len(cand):
            return LinearPath(False, np.array(path), L, f"no IK solution {s[i] * L * 1e3:.1f} mm along the move")
        k = int(np.argmin(np.abs(cand - path[-1]).max(axis=1)))
        if np.abs(cand[k] - path[-1]).max() > MAX_JOINT_STEP:
            return LinearPath(False, np.array(path), L, f"the arm would change configuration "
                              f"{s[i] * L * 1e3:.1f} mm along the move (joint step "
                              f"{np.abs(cand[k] - path[-1]).max():.3f} rad)")
        path.append(cand[k])
    return LinearPath(True, np.array(path), L)
