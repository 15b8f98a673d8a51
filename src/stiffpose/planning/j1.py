"""Placement coordinates about the robot's J1 axis (docs/placement.md): away from the fixed obstacles the
objective of a setup is the same for any turn of the whole setup about a vertical J1 axis (the same
postures with J1 turned), so a placement's (x, y, yaw) matter only through the table centre's distance
``r`` from the axis and its heading ``psi`` relative to the direction from the axis to the centre.

A reduced vector ``u (6,)`` is ``(r [m], 0, psi [rad], z [m], tilt_x [rad], tilt_y [rad])`` (the second
slot, the turn about J1, fixed); :func:`to_pose` puts the centre at the angle about J1 inside the
search box's x and y ranges nearest to the box centre's (:func:`turn_in_box`), :func:`to_reduced` is
its inverse up to that turn.  Closed forms only: no search here."""

from __future__ import annotations

import numpy as np

#: J1's axis within this of vertical (|ω_z| ≥ 1 − VERTICAL) makes the turn about it a turn of the floor
VERTICAL = 1e-9
#: a point within this of the box [m] counts as inside (round-off of cos / sin at a crossing angle)
EDGE = 1e-12


def j1_centre(robot) -> np.ndarray | None:
    """Where the robot's first joint axis meets the floor plane, ``(2,)`` [m] in world x, y, or None when
    that axis is not vertical (then no turn of the floor leaves the setup's postures alike).  From the
    Jacobian's J1 column at q = 0: ``v = ω × (p_tcp − a)`` for a point ``a`` on the axis.

    >>> import stiffpose as sp
    >>> j1_centre(sp.load_robot("fanuc_m10ia")).round(12) + 0.0
    array([0., 0.])
    """
    q = np.zeros(robot.n)
    J, p = robot.jacobian(q)[:, 0], robot.fk(q)[:3, 3]
    w, v = J[3:], J[:3]
    if abs(abs(w[2]) - 1.0) > VERTICAL:
        return None
    a = p + np.cross(w, v) / float(w @ w)          # p − a = −ω × v for a unit ω ⟂ v
    return a[:2].copy()


def turn_in_box(r: float, box, ref: float) -> float | None:
    """The angle θ [rad] about the centre (the origin here) of the point ``r (cos θ, sin θ)`` inside
    ``box = (x0, x1, y0, y1)`` [m] nearest (around the turn) to ``ref`` [rad], or None when the circle of
    radius ``r`` misses the box.  The feasible angles form arcs whose ends are where the circle crosses
    a side; the nearest feasible angle is ``ref`` itself or one of those ends.

    >>> round(turn_in_box(1.0, (0.5, 2.0, -2.0, 2.0), np.pi), 6)     # x ≥ 0.5: |θ| ≤ 60°
    1.047198
    >>> turn_in_box(0.3, (0.5, 2.0, -2.0, 2.0), 0.0) is None
    True
    """
    x0, x1, y0, y1 = (float(b) for b in box)
    cand = [ref]
    for c in (x0, x1):                               # r cos θ = c
        if abs(c) <= r:
            a = np.arccos(np.clip(c / r, -1.0, 1.0))
            cand += [a, -a]
    for s in (y0, y1):                               # r sin θ = s
        if abs(s) <= r:
            a = np.arcsin(np.clip(s / r, -1.0, 1.0))
            cand += [a, np.pi - a]
    best = None
    for t in cand:
        x, y = r * np.cos(t), r * np.sin(t)
        tol = EDGE * max(1.0, r)
        if x0 - tol <= x <= x1 + tol and y0 - tol <= y <= y1 + tol:
            d = abs(np.angle(np.exp(1j * (t - ref))))
            if best is None or d < best[0] - 1e-15:
                best = (d, float(np.angle(np.exp(1j * t))))
    return None if best is None else best[1]


def reduced_box(problem, centre) -> tuple[np.ndarray, np.ndarray]:
    """``(lo, hi)`` (6,) of the reduced vector: r from the nearest to the farthest point of the x, y box
    from ``centre (2,)``, the turn slot 0, psi over the full turn [−π, π], z and the tilts as the
    problem's (x, y and yaw must vary, yaw over a full turn: :func:`applies`)."""
    lo, hi = problem.bounds()
    c = np.asarray(centre, float)
    xs, ys = np.array([lo[0], hi[0]]) - c[0], np.array([lo[1], hi[1]]) - c[1]
    near = np.hypot(0.0 if xs[0] <= 0 <= xs[1] else np.abs(xs).min(), 0.0 if ys[0] <= 0 <= ys[1] else np.abs(ys).min())
    far = np.hypot(np.abs(xs).max(), np.abs(ys).max())
    return np.r_[near, 0.0, -np.pi, lo[3:]], np.r_[far, 0.0, np.pi, hi[3:]]


def box_turn(problem, centre) -> float:
    """The reference angle [rad] of :func:`to_pose`: the direction from ``centre`` to the x, y box's
    centre (0 when they coincide)."""
    lo, hi = problem.bounds()
    d = (lo[:2] + hi[:2]) / 2 - np.asarray(centre, float)
    return float(np.arctan2(d[1], d[0])) if np.hypot(*d) > 1e-12 else 0.0


def to_pose(problem, centre, u) -> np.ndarray | None:
    """The full pose (6,) of the reduced vector ``u (6,)``: the table centre at distance ``u[0]`` from
    ``centre`` at the angle θ of :func:`turn_in_box` (nearest to :func:`box_turn`), yaw = θ + psi
    wrapped into [−π, π); z and tilts copied.  None when no angle puts the centre in the box."""
    lo, hi = problem.bounds()
    c = np.asarray(centre, float)
    r = float(u[0])
    t = turn_in_box(r, (lo[0] - c[0], hi[0] - c[0], lo[1] - c[1], hi[1] - c[1]), box_turn(problem, c))
    if t is None:
        return None
    xy = np.clip(c + r * np.array([np.cos(t), np.sin(t)]), lo[:2], hi[:2])
    yaw = float(np.angle(np.exp(1j * (t + float(u[2])))))
    return np.r_[xy, yaw, np.asarray(u, float)[3:]]


def to_reduced(centre, pose) -> np.ndarray:
    """The reduced vector (6,) of a full pose ``(6,)``: r, 0, psi = yaw − θ wrapped into (−π, π], and
    z and tilts copied.

    >>> np.round(to_reduced([0.0, 0.0], [0.0, 0.5, np.pi, 0.4, 0.0, 0.1]), 6)
    array([0.5     , 0.      , 1.570796, 0.4     , 0.      , 0.1     ])
    """
    v = np.asarray(pose, float)
    d = v[:2] - np.asarray(centre, float)
    t = np.arctan2(d[1], d[0])
    return np.r_[np.hypot(*d), 0.0, np.angle(np.exp(1j * (v[2] - t))), v[3:]]


def applies(problem) -> bool:
    """The reduced coordinates apply: x and y vary, yaw over a full turn (2π within 10⁻³ rad)."""
    lo, hi = problem.bounds()
    return bool(hi[0] > lo[0] and hi[1] > lo[1] and abs(hi[2] - lo[2] - 2 * np.pi) < 1e-3)
