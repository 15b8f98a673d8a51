"""Move times: one jerk-limited rest-to-rest profile for every move (every move ends FINE).

Joint moves are time-optimal and synchronised (ruckig): every joint within its velocity, acceleration
and jerk limit, all arriving together on the straight joint-space segment (the robot's joint-interpolated
move; with the ramp rule of :func:`limits_of` the slowest joint is limiting in velocity, acceleration and
jerk alike, so the phase-synchronised straight line takes the time-synchronised time).  Linear moves
follow the same rule along the TCP path: cruise at the commanded TCP speed (lowered where a joint would
exceed its velocity), ramped to it in ``ramp_s`` with the jerk that reaches that acceleration in
``jerk_s`` (:func:`linear_move_time`).  :func:`rest_to_rest` is the closed form of that profile; ruckig
gives the same times (tests/test_job.py) and the sampled profiles of the exported trajectory."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stiffpose.checks import check_positive
from stiffpose.errors import InputError

#: the shortest ramp and jerk times accepted [s] (1 ms: below, profiles are numerically step-like)
RAMP_MIN_S = 1e-3
#: :func:`move_times` works on blocks of at most this many (move, joint) elements: its ~6 temporaries of
#: a block stay ~12 MB (the 1001 × 1001 hole table of a 1000-hole job in one piece: ~300 MB of them)
BLOCK = 2 ** 18


@dataclass(frozen=True, eq=False)
class MotionLimits:
    """Joint limits of a move: ``velocity`` [rad/s], ``acceleration`` [rad/s²], ``jerk`` [rad/s³], each (n,);
    ``ramp_s`` and ``jerk_s`` [s]: the ramp rule of linear moves (their TCP acceleration reaches the
    commanded speed in ``ramp_s``, their jerk that acceleration in ``jerk_s``)."""

    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray
    ramp_s: float = 0.25
    jerk_s: float = 0.05

    def __post_init__(self):
        for k in ("velocity", "acceleration", "jerk"):
            object.__setattr__(self, k, check_positive(getattr(self, k), k))
        if not (self.velocity.shape == self.acceleration.shape == self.jerk.shape):
            raise InputError("motion limits: velocity, acceleration and jerk need one value per joint")
        if not (RAMP_MIN_S <= self.ramp_s <= 60 and RAMP_MIN_S <= self.jerk_s <= 60):
            raise InputError(f"motion limits: ramp_s and jerk_s must be {RAMP_MIN_S:g} … 60 s, got "
                             f"{self.ramp_s!r}, {self.jerk_s!r}")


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
    if not (0 < speed <= 1) or not (RAMP_MIN_S <= ramp_s <= 60) or not (RAMP_MIN_S <= jerk_s <= 60):
        raise InputError(f"motion limits: speed in (0, 1], ramp_s and jerk_s in {RAMP_MIN_S:g} … 60 s, got "
                         f"{speed}, {ramp_s}, {jerk_s}")
    v = np.asarray(robot.velocity, float) * speed
    return MotionLimits(v, v / ramp_s, v / ramp_s / jerk_s, ramp_s, jerk_s)


def move_time(limits: MotionLimits, q0, q1) -> float:
    """Duration [s] of the time-optimal synchronised move from rest at ``q0`` to rest at ``q1`` [rad]: the
    closed form :func:`move_times` (ruckig's time to round-off, tests/test_job.py).

    >>> lim = MotionLimits([1.0], [1.0], [1e9])
    >>> round(move_time(lim, [0.0], [2.0]), 6)        # trapezoid: 1 s ramp, 1 s cruise… = 3 s
    3.0
    """
    return float(move_times(limits, np.asarray(q0, float)[None], np.asarray(q1, float)[None])[0, 0])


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


def _profile_constants(limits: MotionLimits) -> tuple:
    """Per joint ``(n,)``: ``2 T_v``, ``D_v``, ``v``, ``(a/j)²``, ``a``, ``a/j``, ``D_a``, ``2 j`` — the
    constants of :func:`rest_to_rest`, computed with its expressions (the same values bit for bit)."""
    v, a, j = (np.asarray(x, float) for x in (limits.velocity, limits.acceleration, limits.jerk))
    full = v >= a * a / j
    Tv = np.where(full, v / a + a / j, 2.0 * np.sqrt(v / j))
    return 2.0 * Tv, v * Tv, v, (a / j) ** 2, a, a / j, 2.0 * a ** 3 / j ** 2, 2.0 * j


def _joint_time(K: tuple, k: int, D: np.ndarray) -> np.ndarray:
    """:func:`rest_to_rest` of joint ``k`` for the distances ``D`` (any shape; ``K``: its
    :func:`_profile_constants`), the square-root and cube-root branches only where a move is shorter
    than ``D_v`` / ``D_a`` (the same values bit for bit)."""
    Tv2, Dv, v, aj2, a, aj, Da, j2 = K
    T = Tv2[k] + (D - Dv[k]) / v[k]
    short = np.flatnonzero(D < Dv[k])
    if len(short):
        d = D.ravel()[short]
        t = np.sqrt(aj2[k] + 4.0 * d / a[k]) + aj[k]
        tiny = d < Da[k]
        if tiny.any():
            t[tiny] = 4.0 * np.cbrt(d[tiny] / j2[k])
        T.ravel()[short] = t
    return T


def kernel_constants(limits: MotionLimits) -> tuple:
    """``(K, K stacked (8, n), caps (n,))``: what the kernels of :func:`move_times` and :func:`least_cost`
    need of ``limits`` — computed once by a caller that asks for many tables (the move tables)."""
    K = _profile_constants(limits)
    return K, np.ascontiguousarray(np.stack(K)), _jerk_caps(K)


def _jerk_caps(K: tuple) -> np.ndarray:
    """``(n,)`` [s]: above each joint's every jerk-limited time — numpy's ``4 ∛(D_a / 2j)`` raised by
    1e-6 (``D / 2j`` rounds monotonically, the cube root is within an ulp)."""
    return 4.0 * np.cbrt(K[6] / K[7]) * (1.0 + 1e-6)


def _slowest_joint(K: tuple, Q0: np.ndarray, Q1: np.ndarray) -> np.ndarray:
    """``(A, B)``: per pair the largest over the joints of :func:`rest_to_rest` (``K``: its
    :func:`_profile_constants`), one joint at a time on ``(A, B)`` planes — every element the same
    operations as :func:`rest_to_rest` on it (the same values bit for bit).  The numpy reference of
    :func:`~stiffpose.job.kernels.slowest_joint`."""
    out = None
    for k in range(Q0.shape[1]):
        T = _joint_time(K, k, np.abs(Q1[None, :, k] - Q0[:, None, k]))
        out = T if out is None else np.maximum(out, T, out=out)
    return out


def move_times(limits: MotionLimits, Q0, Q1, constants=None) -> np.ndarray:
    """Durations ``(A, B)`` [s] of every time-optimal synchronised rest-to-rest move from ``Q0 (A, n)`` to
    ``Q1 (B, n)``: the slowest joint's :func:`rest_to_rest` time (the others are stretched to arrive
    with it, as ruckig does; equal to ruckig's to round-off, tests/test_job.py) —
    the compiled kernel :func:`~stiffpose.job.kernels.slowest_joint` for the order and ladder
    tables, ~100× faster than one ruckig call per pair; the pairs whose slowest joint may be in the
    jerk-limited branch get numpy's cube roots (:func:`~stiffpose.job.kernels.jerk_rows`) — the values of
    ``rest_to_rest(...).max(axis=-1)`` bit for bit (tests/test_job_memory.py).  ``constants``: the
    limits' :func:`kernel_constants`, when the caller keeps them.

    >>> lim = MotionLimits([1.0, 1.0], [1.0, 1.0], [1e9, 1e9])
    >>> move_times(lim, [[0.0, 0.0]], [[2.0, 0.5], [0.0, 0.0]]).round(6)
    array([[3., 0.]])
    """
    from stiffpose.job.kernels import jerk_rows, slowest_joint
    Q0 = np.ascontiguousarray(np.atleast_2d(np.asarray(Q0, float)))
    Q1 = np.ascontiguousarray(np.atleast_2d(np.asarray(Q1, float)))
    K, Ks, cap = kernel_constants(limits) if constants is None else constants
    out = np.empty((len(Q0), len(Q1)))
    if out.size and slowest_joint(Ks, cap, Q0, Q1, out):
        f = np.flatnonzero(out.ravel() < 0)
        ia, ib = np.divmod(f, len(Q1))
        for c in range(0, len(f), BLOCK):                # elementwise: the same values in any blocks
            s = slice(c, c + BLOCK)
            X = np.empty((len(f[s]), Q0.shape[1] + 1))
            jerk_rows(Ks, Q0, Q1, ia[s], ib[s], X)
            out.ravel()[f[s]] = np.maximum(X[:, 0], (4.0 * np.cbrt(X[:, 1:])).max(axis=1))
    return out


def least_cost(limits: MotionLimits, Q0, Q1, branch0, branch1, flip_cost: float = 0.0, constants=None) -> float:
    """``(move_times(limits, Q0, Q1) + flip_cost × (branch0[:, None] != branch1[None])).min()`` [s] (∞ for
    no pairs) without the table: the compiled :func:`~stiffpose.job.kernels.least` stops a pair at
    its first joint dearer than the least so far; the pairs it cannot settle without numpy's cube root
    get it here — the same value bit for bit.  ``constants``: as :func:`move_times`'.

    >>> lim = MotionLimits([1.0, 1.0], [1.0, 1.0], [1e9, 1e9])
    >>> round(least_cost(lim, [[0.0, 0.0]], [[2.0, 0.5], [0.0, 0.1]], [0], [1, 0], 5.0), 6)  # 3 s + a flip, or 0.1 rad
    0.632456
    """
    from stiffpose.job.kernels import least
    Q0 = np.ascontiguousarray(np.atleast_2d(np.asarray(Q0, float)))
    Q1 = np.ascontiguousarray(np.atleast_2d(np.asarray(Q1, float)))
    b0, b1 = np.ascontiguousarray(branch0, np.int64), np.ascontiguousarray(branch1, np.int64)
    if not (len(Q0) and len(Q1)):
        return np.inf
    _, Ks, cap = kernel_constants(limits) if constants is None else constants
    left, X = np.empty(len(Q0) * len(Q1), np.int64), np.empty((len(Q0) * len(Q1), Q0.shape[1] + 1))
    best, m, nan = least(Ks, cap, Q0, Q1, b0, b1, float(flip_cost), left, X)
    if nan or not (np.isfinite(Q0).all() and np.isfinite(Q1).all()):    # a NaN the kernel may not reach
        E = move_times(limits, Q0, Q1, constants)
        return float((E + flip_cost * (b0[:, None] != b1[None]) if flip_cost else E).min())
    if m:                                  # numpy's cube roots: 4 ∛(D / 2j), as rest_to_rest writes it
        t = np.maximum(X[:m, 0], (4.0 * np.cbrt(X[:m, 1:])).max(axis=1))
        ia, ib = np.divmod(left[:m], len(Q1))
        best = min(best, float((t + flip_cost * (b0[ia] != b1[ib]) if flip_cost else t).min()))
    return float(best)


def linear_speed(path, length, speed, velocity) -> float:
    """The TCP cruise speed [m/s] of a linear move of ``length`` [m] along the joint ``path (m, n)``:
    ``speed`` [m/s], lowered where a joint would exceed its ``velocity (n,)`` [rad/s] (near a singularity).

    >>> path = np.array([[0.0, 0.0], [0.1, 0.0], [0.2, 0.5]])         # 2 steps of 5 mm each
    >>> round(linear_speed(path, 0.01, 0.1, np.array([2.0, 2.0])), 9)  # 0.5 rad in 5 mm: 5× slower
    0.02
    """
    if length <= 0 or len(path) < 2:
        return float(speed)
    step = length / (len(path) - 1)                                   # TCP travel per segment [m]
    dq = np.abs(np.diff(path, axis=0)).max(axis=0)
    return float(min(speed, float(np.min(step * np.asarray(velocity, float) / np.maximum(dq, 1e-12)))))


def linear_move_time(limits: MotionLimits, length, speed) -> float:
    """Duration [s] of a linear move of ``length`` [m] from rest to rest, cruising at ``speed`` [m/s] (see
    :func:`linear_speed`), ramped by ``limits.ramp_s`` / ``limits.jerk_s`` (the module's rule).

    >>> lim = MotionLimits([1.0], [1.0], [1.0], ramp_s=0.25, jerk_s=0.05)
    >>> round(linear_move_time(lim, 0.01, 0.005), 6)                # 10 mm feed at 5 mm/s: 2 s + ramps
    2.3
    """
    if length <= 0:
        return 0.0
    a = speed / limits.ramp_s
    return float(rest_to_rest(length, speed, a, a / limits.jerk_s))
