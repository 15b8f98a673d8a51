"""Singularity measures and margins (method.md §4), batched over leading axes.

For a 6R arm with a spherical wrist (the M-10iA):

* wrist    ``|sin q5|`` — the wrist axes J4 and J6 align at q5 ∈ {0, ±π};
* shoulder the distance [m] of the wrist centre (the point of the J5 axis
  the chain puts at the wrist) from the J1 axis;
* elbow    the angle [rad] at J3 between J2 and the wrist centre; 0 (folded)
  and π (stretched) are singular.

plus Yoshikawa's manipulability ``sqrt(det(J Jᵀ))`` and the inverse condition
number of J with its translational rows divided by a characteristic length.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kinematics as kin
from .checks import check_array
from .errors import InputError


@dataclass(frozen=True)
class SingularityLimits:
    """Minimum margins (defaults of method.md §4).

    wrist_deg : q5 at least this far from 0 and ±180° [deg]
    shoulder_m : wrist centre at least this far from the J1 axis [m]
    elbow_deg : elbow angle within [elbow_deg, 180 − elbow_deg] [deg]
    """

    wrist_deg: float = 10.0
    shoulder_m: float = 0.10
    elbow_deg: float = 5.0

    def __post_init__(self):
        for name in ("wrist_deg", "shoulder_m", "elbow_deg"):
            v = getattr(self, name)
            if not isinstance(v, (int, float)) or not np.isfinite(v) or v < 0:
                raise InputError(f"limits.{name}: expected a finite number ≥ 0, got {v!r}")
        if self.wrist_deg >= 90 or self.elbow_deg >= 90:
            raise InputError("limits: wrist_deg and elbow_deg must be below 90°")


@dataclass(frozen=True, eq=False)
class SingularityMargins:
    """Per-pose singularity measures, each an array of the batch shape.

    wrist : |sin q5| [-];  shoulder : [m];  elbow : [rad] in [0, π];
    manipulability : sqrt(det J Jᵀ) [m³];  inv_condition : σ_min/σ_max of the
    scaled Jacobian [-].
    """

    wrist: np.ndarray
    shoulder: np.ndarray
    elbow: np.ndarray
    manipulability: np.ndarray
    inv_condition: np.ndarray

    def ok(self, limits: SingularityLimits = SingularityLimits()) -> np.ndarray:
        """Bool array: every per-type margin respected."""
        return margins_ok(self.wrist, self.shoulder, self.elbow, limits)

    def violated(self, limits: SingularityLimits = SingularityLimits()) -> dict:
        """Which margins fail, as bool arrays by name."""
        e = np.deg2rad(limits.elbow_deg)
        return {"wrist": self.wrist < np.sin(np.deg2rad(limits.wrist_deg)),
                "shoulder": self.shoulder < limits.shoulder_m,
                "elbow": (self.elbow < e) | (self.elbow > np.pi - e)}

    def to_dict(self) -> dict:
        return {"wrist_sin_q5": self.wrist.tolist(), "shoulder_m": self.shoulder.tolist(),
                "elbow_rad": self.elbow.tolist(), "manipulability": self.manipulability.tolist(),
                "inv_condition": self.inv_condition.tolist()}


def arm_measures(robot, q):
    """TCP positions and the position-dependent measures in one blocked walk of the chain.

    ``q (..., 6)`` → ``tcp (..., 3)`` [m], ``shoulder (...)`` [m], ``elbow (...)`` [rad]
    (see :func:`singularity_margins`). The shared kernel of :func:`joint_margins`
    and :func:`stiffpose.workspace_cloud`.
    """
    if robot.n != 6:
        raise InputError(f"robot {robot.name!r}: singularity measures need 6 joints, it has {robot.n}")
    q = np.asarray(q, float)
    batch = q.shape[:-1]
    q2 = np.nan_to_num(q.reshape(-1, 6))
    N = len(q2)
    tcp = np.empty((N, 3))
    shoulder = np.empty(N)
    elbow = np.empty(N)
    sg = robot.chain.sign
    for a in range(0, N, kin.CHUNK):             # blocks keep the temporaries in cache
        qb = q2[a:a + kin.CHUNK]
        frame, (zs, ps) = kin._walk(robot.chain, qb, joints=True)
        tcp[a:a + len(qb)] = frame[3].T
        wc, p1, p2, p3 = ps[4], ps[0], ps[1], ps[2]   # ps[4]: a point of the J5 axis, the wrist centre
        z1 = zs[0] * sg[0]
        d = wc - p1
        h = d - (d[0] * z1[0] + d[1] * z1[1] + d[2] * z1[2]) * z1
        shoulder[a:a + len(qb)] = np.sqrt(h[0] ** 2 + h[1] ** 2 + h[2] ** 2)
        u, v = p2 - p3, wc - p3
        cx = u[1] * v[2] - u[2] * v[1]
        cy = u[2] * v[0] - u[0] * v[2]
        cz = u[0] * v[1] - u[1] * v[0]
        elbow[a:a + len(qb)] = np.arctan2(np.sqrt(cx * cx + cy * cy + cz * cz),
                                          u[0] * v[0] + u[1] * v[1] + u[2] * v[2])
    return tcp.reshape(batch + (3,)), shoulder.reshape(batch), elbow.reshape(batch)


def joint_margins(robot, q):
    """The per-type measures only (no Jacobian): ``(wrist, shoulder, elbow)``, each ``(...)``.

    The fast path for large searches; see :func:`singularity_margins`.
    """
    q = check_array(q, "q", (6,), finite=False)
    _, shoulder, elbow = arm_measures(robot, q)
    return np.abs(np.sin(q[..., 4])), shoulder, elbow


def margins_ok(wrist, shoulder, elbow, limits: "SingularityLimits" = None) -> np.ndarray:
    """Bool: every per-type margin respected (arrays from :func:`joint_margins`)."""
    limits = SingularityLimits() if limits is None else limits
    e = np.deg2rad(limits.elbow_deg)
    return ((wrist >= np.sin(np.deg2rad(limits.wrist_deg))) & (shoulder >= limits.shoulder_m)
            & (elbow >= e) & (elbow <= np.pi - e))


def singularity_margins(robot, q, length_scale: float = 1.0) -> SingularityMargins:
    """Singularity measures of ``q (..., 6) [rad]``.

    Parameters
    ----------
    robot : Robot
        A 6-joint arm with a spherical wrist (joints 4–6 axes meet).
    q : (..., 6) float [rad]
    length_scale : float [m]
        Characteristic length dividing the translational Jacobian rows for the
        inverse condition number.

    Examples
    --------
    >>> import stiffpose as sp
    >>> r = sp.load_robot("fanuc_m10ia")
    >>> m = sp.singularity_margins(r, [0.0, 0.0, 0.0, 0.0, 0.5, 0.0])
    >>> round(float(m.wrist), 4), round(float(m.shoulder), 3)
    (0.4794, 0.79)
    """
    q = check_array(q, "q", (6,))
    wrist, shoulder, elbow = joint_margins(robot, q)
    J = robot.jacobian(q)
    manip = np.sqrt(np.maximum(np.linalg.det(J @ np.swapaxes(J, -1, -2)), 0.0))
    Js = J.copy()
    Js[..., :3, :] /= length_scale
    sv = np.linalg.svd(Js, compute_uv=False)
    return SingularityMargins(wrist, shoulder, elbow, manip, sv[..., -1] / sv[..., 0])
