"""Time-optimal joint moves with ruckig: every joint within its velocity, acceleration and jerk limit,
the joints synchronised to arrive together (the robot's joint-interpolated move)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stiffpose.checks import check_positive
from stiffpose.errors import InputError, SolverError


@dataclass(frozen=True, eq=False)
class MotionLimits:
    """Joint limits of a move: ``velocity`` [rad/s], ``acceleration`` [rad/s²], ``jerk`` [rad/s³], each (n,)."""

    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray

    def __post_init__(self):
        for k in ("velocity", "acceleration", "jerk"):
            object.__setattr__(self, k, check_positive(getattr(self, k), k))
        if not (self.velocity.shape == self.acceleration.shape == self.jerk.shape):
            raise InputError("motion limits: velocity, acceleration and jerk need one value per joint")


def limits_of(robot, ramp_s: float = 0.25, jerk_s: float = 0.05, speed: float = 1.0) -> MotionLimits:
    """Limits from the robot's joint velocities (URDF): ``speed`` × velocity, the acceleration that
    reaches it in ``ramp_s`` [s], the jerk that reaches that in ``jerk_s`` [s] (stated defaults;
    controllers' real values are proprietary).

    >>> import stiffpose as sp
    >>> lim = limits_of(sp.load_robot("fanuc_m10ia"))
    >>> round(float(lim.acceleration[0]), 2)
    14.68
    """
    if robot.velocity is None:
        raise InputError(f"robot {robot.name!r} has no joint velocity limits; give them in its file")
    if not (0 < speed <= 1) or ramp_s <= 0 or jerk_s <= 0:
        raise InputError(f"motion limits: speed in (0, 1], ramp_s > 0 and jerk_s > 0, got {speed}, {ramp_s}, {jerk_s}")
    v = np.asarray(robot.velocity, float) * speed
    return MotionLimits(v, v / ramp_s, v / ramp_s / jerk_s)


def move_time(limits: MotionLimits, q0, q1) -> float:
    """Duration [s] of the time-optimal synchronised move from rest at ``q0`` to rest at ``q1`` [rad],
    from ruckig (the program's move times).

    >>> lim = MotionLimits([1.0], [1.0], [1e9])
    >>> round(move_time(lim, [0.0], [2.0]), 6)        # trapezoid: 1 s ramp, 1 s cruise… = 3 s
    3.0
    """
    return float(ruckig_move_times(limits, np.asarray(q0, float)[None], np.asarray(q1, float)[None])[0, 0])


def rest_to_rest(distance, velocity, acceleration, jerk) -> np.ndarray:
    """Shortest time [s] of a one-joint move of ``distance`` [rad] from rest to rest under the limits
    (broadcast): the symmetric jerk-limited profile.  With ``D_a = 2a³/j²`` (the shortest move that
    reaches the acceleration limit) and ``D_v`` (the shortest that reaches the velocity limit):

    * ``D ≥ D_v``: ``2 T_v + (D − D_v) / v``, ``T_v`` the ramp time to v (``v/a + a/j``, or ``2√(v/j)``
      when v < a²/j);
    * ``D_a ≤ D < D_v``: ``√((a/j)² + 4D/a) + a/j``;
    * ``D < D_a``: ``4 ∛(D / 2j)``.

    >>> float(rest_to_rest(2.0, 1.0, 1.0, 1e12).round(6))          # trapezoid: 1 + 1 + 1 s
    3.0
    >>> float(rest_to_rest(2.0, 9.0, 1e12, 1.0).round(6))          # jerk only: 4 (D / 2 j)^(1/3)
    4.0
    """
    D = np.abs(np.asarray(distance, float))
    v, a, j = (np.asarray(x, float) for x in (velocity, acceleration, jerk))
    full = v >= a * a / j                                            # the ramp to v reaches the acceleration limit
    Tv = np.where(full, v / a + a / j, 2.0 * np.sqrt(v / j))
    Dv = v * Tv
    Da = 2.0 * a ** 3 / j ** 2
    T = np.where(D >= Dv, 2.0 * Tv + (D - Dv) / v,
                 np.where(D >= Da, np.sqrt((a / j) ** 2 + 4.0 * D / a) + a / j, 4.0 * np.cbrt(D / (2.0 * j))))
    return T


def move_times(limits: MotionLimits, Q0, Q1) -> np.ndarray:
    """Durations ``(A, B)`` [s] of every time-optimal synchronised rest-to-rest move from ``Q0 (A, n)`` to
    ``Q1 (B, n)``: the slowest joint's :func:`rest_to_rest` time (the others are stretched to arrive
    with it, as ruckig does; equal to :func:`ruckig_move_times` to round-off, tests/test_job.py) —
    batched numpy for the order and ladder tables, ~10× faster than one ruckig call per pair.

    >>> lim = MotionLimits([1.0, 1.0], [1.0, 1.0], [1e9, 1e9])
    >>> move_times(lim, [[0.0, 0.0]], [[2.0, 0.5], [0.0, 0.0]]).round(6)
    array([[3., 0.]])
    """
    Q0, Q1 = np.atleast_2d(np.asarray(Q0, float)), np.atleast_2d(np.asarray(Q1, float))
    return rest_to_rest(Q1[None] - Q0[:, None], limits.velocity, limits.acceleration, limits.jerk).max(axis=-1)


def ruckig_move_times(limits: MotionLimits, Q0, Q1) -> np.ndarray:
    """Durations ``(A, B)`` [s] of every move from ``Q0 (A, n)`` to ``Q1 (B, n)``, one ruckig call each."""
    from ruckig import InputParameter, Result, Ruckig, Trajectory
    Q0, Q1 = np.atleast_2d(np.asarray(Q0, float)), np.atleast_2d(np.asarray(Q1, float))
    n = Q0.shape[1]
    inp = InputParameter(n)
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = (limits.velocity.tolist(), limits.acceleration.tolist(),
                                                             limits.jerk.tolist())
    otg, traj = Ruckig(n), Trajectory(n)
    out = np.empty((len(Q0), len(Q1)))
    for a, q0 in enumerate(Q0.tolist()):
        inp.current_position = q0
        for b, q1 in enumerate(Q1.tolist()):
            inp.target_position = q1
            r = otg.calculate(inp, traj)
            if r not in (Result.Working, Result.Finished):
                raise SolverError(f"ruckig: no trajectory from {q0} to {q1} ({r})")
            out[a, b] = traj.duration
    return out
