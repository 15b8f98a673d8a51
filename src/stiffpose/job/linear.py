"""Linear tool moves along the drilling axis (approach, feed, retract): the TCP on a straight line at a
fixed orientation, the joints following in one IK branch — at each step the solution nearest the
previous one, with a bounded joint step, so the arm never jumps to another configuration."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stiffpose.frames import winding_key, wrap_angle
from stiffpose.kinematics.opw_solve import opw_branches

#: TCP step of the interpolation [m]
STEP = 0.002
#: the largest joint change allowed between two steps [rad] (a larger one is a branch jump)
MAX_JOINT_STEP = 0.05
#: a value this close outside a joint limit is on it (the IK's :func:`~stiffpose.kinematics.solutions.wind_rows`)
WIND_TOL = 1e-12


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
    return linear_paths(robot, np.asarray(q_start, float)[None], np.asarray(T_end, float)[None], step)[0]


def linear_paths(robot, Q_start, T_end, step: float = STEP) -> list[LinearPath]:
    """:func:`linear_path` for ``Q_start (K, n)`` [rad] and ``T_end (K, 4, 4)`` at once (one batched IK for
    every step of every move; the moves share the number of steps of the longest)."""
    Q0 = np.asarray(Q_start, float)
    T0 = robot.fk(Q0)                                                  # (K, 4, 4)
    d = T_end[:, :3, 3] - T0[:, :3, 3]
    L = np.linalg.norm(d, axis=1)
    m = max(2, int(np.ceil(L.max(initial=0.0) / step - 1e-9)) + 1)
    s = np.linspace(0.0, 1.0, m)
    T = np.repeat(np.asarray(T_end, float)[:, None], m, axis=1)        # (K, m, 4, 4)
    T[:, :, :3, 3] = T0[:, None, :3, 3] + s[None, :, None] * d[:, None]
    K = len(Q0)
    if robot.opw is None:                        # numerical IK: each step from the previous one's solution
        return _followed(robot, Q0, T, s, L)
    from stiffpose.job.kernels import follow
    # the 2π windings of one start with one end are one move of the same bodies: its poses' closed-form
    # branches are computed once (on the first one's poses), each winding follows them from its own start
    first, inv = twins(Q0, T_end)
    x, ok = opw_branches(robot.chain, robot.opw, robot.opw_frames, robot.lower, robot.upper, T[first])
    if len(first) < K:
        x, ok = x[inv], ok[inv]                                        # (K, m, 8, n), (K, m, 8)
    path, best, fail = np.empty((K, m, Q0.shape[1])), np.empty((K, m)), np.empty(K, np.int64)
    follow(x, ok, np.ascontiguousarray(Q0), np.ascontiguousarray(robot.lower, float),
           np.ascontiguousarray(robot.upper, float), WIND_TOL, MAX_JOINT_STEP, path, best, fail)
    why = [""] * K
    for c in np.flatnonzero(fail >= 0):
        i, b = fail[c], best[c, fail[c]]
        at = f"{s[i] * L[c] * 1e3:.1f} mm along the move"
        why[c] = (f"no IK solution {at}" if not np.isfinite(b) else
                  f"the arm would change configuration {at} (joint step {b:.3f} rad)")
    return [LinearPath(True, path[c], float(L[c])) if fail[c] < 0 else
            LinearPath(False, path[c, :fail[c]], float(L[c]), why[c]) for c in range(K)]


def twins(Q0, T_end) -> tuple[np.ndarray, np.ndarray]:
    """``(first (U,), inv (K,))``: the moves of ``Q0 (K, n)`` [rad] to ``T_end (K, 4, 4)`` that are one
    move — starts equal to 1e-9 rad after wrapping every joint into (−π, π] (2π windings of one posture),
    ends equal to 1e-9 — the first of each (``first``, in the order of the moves) and each move's
    (``inv``: ``first[inv[k]]`` is the move k's twin, itself when it has none).

    >>> q = np.array([[0.1, 0.2], [0.1, 0.2 - 2 * np.pi], [0.3, 0.2]])
    >>> T = np.repeat(np.eye(4)[None], 3, axis=0)
    >>> [a.tolist() for a in twins(q, T)]
    [[0, 2], [0, 0, 1]]
    """
    K = len(Q0)
    key = np.concatenate([winding_key(Q0), np.round(np.asarray(T_end)[:, :3, :].reshape(K, -1), 9) + 0.0], axis=1)
    key = np.ascontiguousarray(key)
    rows = key.view(np.dtype((np.void, key.itemsize * key.shape[1]))).ravel().tolist()     # a row's bytes
    seen: dict = {}
    inv = np.fromiter((seen.setdefault(r, len(seen)) for r in rows), np.int64, K)         # numbered as met
    first = np.unique(inv, return_index=True)[1]
    return first, inv


def _followed(robot, Q0, T, s, L) -> list[LinearPath]:
    """:func:`linear_paths` of a robot without closed-form IK: LM follows each move from its start
    (:func:`~stiffpose.kinematics.follow`), a step that does not converge or moves a joint by more than
    :data:`MAX_JOINT_STEP` ends it."""
    from stiffpose.kinematics import follow
    # windings of one solution (the same moves) are followed once: q moves by the same steps
    base = wrap_angle(Q0)
    first, inv = twins(Q0, T[:, -1])
    qf, okf = follow(robot.chain, base[first], T[first], max_step=MAX_JOINT_STEP)
    q, ok = qf[inv] + (Q0 - base)[:, None], okf[inv]
    out = []
    for c in range(len(Q0)):
        if ok[c].all():
            out.append(LinearPath(True, q[c], float(L[c])))
            continue
        i = int(np.argmin(ok[c]))
        at = f"{s[i] * L[c] * 1e3:.1f} mm along the move"
        step = np.abs(q[c, i] - (q[c, i - 1] if i else Q0[c])).max()
        why = (f"the arm would change configuration {at} (joint step {step:.3f} rad)" if np.isfinite(step)
               and step > MAX_JOINT_STEP else f"no IK solution {at}")
        out.append(LinearPath(False, q[c, :i], float(L[c]), why))
    return out
