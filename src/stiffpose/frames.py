"""Rotations, homogeneous transforms and the (α, β, γ) tool-direction angles.

All functions are batched over leading axes and use SI units (m, rad).
Conventions are fixed once in ``docs/conventions.md``:

* ``rpy`` is the URDF convention: ``R = Rz(yaw) · Ry(pitch) · Rx(roll)``.
* ``(α, β, γ)``: tool z-axis ``d = (cos β cos α, cos β sin α, sin β)``;
  ``R(α, β, γ) = Rz(α) · Ry(π/2 − β) · Rz(γ)`` (docs/method.md §5, a ZYZ set).
"""

from __future__ import annotations

import numpy as np


def _rot(axis: int, angle) -> np.ndarray:
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    R = np.zeros(a.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R[..., axis, axis] = 1.0
    R[..., i, i] = c
    R[..., j, j] = c
    R[..., i, j] = -s
    R[..., j, i] = s
    return R


def rot_x(angle) -> np.ndarray:
    """Rotation about x. ``angle : (...) [rad] -> (..., 3, 3)``.

    >>> np.round(rot_x(np.pi / 2) @ [0, 1, 0], 12).tolist()
    [0.0, 0.0, 1.0]
    """
    return _rot(0, angle)


def rot_y(angle) -> np.ndarray:
    """Rotation about y. ``angle : (...) [rad] -> (..., 3, 3)``.

    >>> np.round(rot_y(np.pi / 2) @ [0, 0, 1], 12).tolist()
    [1.0, 0.0, 0.0]
    """
    return _rot(1, angle)


def rot_z(angle) -> np.ndarray:
    """Rotation about z. ``angle : (...) [rad] -> (..., 3, 3)``.

    >>> np.round(rot_z(np.pi / 2) @ [1, 0, 0], 12).tolist()
    [0.0, 1.0, 0.0]
    """
    return _rot(2, angle)


def rpy_to_matrix(rpy) -> np.ndarray:
    """URDF roll-pitch-yaw ``(..., 3) [rad] -> (..., 3, 3)``, ``Rz(y) Ry(p) Rx(r)``.

    >>> np.round(rpy_to_matrix([0, 0, np.pi / 2])[0], 12).tolist()
    [0.0, -1.0, 0.0]
    """
    rpy = np.asarray(rpy, dtype=float)
    return rot_z(rpy[..., 2]) @ rot_y(rpy[..., 1]) @ rot_x(rpy[..., 0])


def matrix_to_rpy(R) -> np.ndarray:
    """Inverse of :func:`rpy_to_matrix`. ``(..., 3, 3) -> (..., 3) [rad]``; pitch in [−π/2, π/2].

    At pitch ±π/2 (gimbal lock) only yaw ∓ roll is defined: roll is then 0 and yaw carries the whole
    turn, taken from the elements that stay well-conditioned there — so ``rpy_to_matrix`` of the result
    is the rotation to round-off, everywhere.

    >>> np.round(matrix_to_rpy(rpy_to_matrix([0.1, 0.2, 0.3])), 12).tolist()
    [0.1, 0.2, 0.3]
    >>> np.round(matrix_to_rpy(rpy_to_matrix([0.4, np.pi / 2, 0.1])), 12).tolist()   # yaw − roll = −0.3
    [0.0, 1.570796326795, -0.3]
    """
    R = np.asarray(R, dtype=float)
    c = np.hypot(R[..., 0, 0], R[..., 1, 0])
    pitch = np.arctan2(-R[..., 2, 0], c)
    lock = c < 1e-8                 # below, the general formulas lose more than the lock branch
    yaw = np.where(lock, np.arctan2(-R[..., 0, 1], R[..., 1, 1]), np.arctan2(R[..., 1, 0], R[..., 0, 0]))
    roll = np.where(lock, 0.0, np.arctan2(R[..., 2, 1], R[..., 2, 2]))
    return np.stack([roll, pitch, yaw], axis=-1)


def transform(R=None, p=None) -> np.ndarray:
    """Homogeneous transform from rotation ``(..., 3, 3)`` and translation ``(..., 3) [m]``.

    >>> transform(p=[1.0, 2.0, 3.0])[:3, 3].tolist()
    [1.0, 2.0, 3.0]
    """
    R = np.eye(3) if R is None else np.asarray(R, dtype=float)
    p = np.zeros(3) if p is None else np.asarray(p, dtype=float)
    shape = np.broadcast_shapes(R.shape[:-2], p.shape[:-1])
    T = np.zeros(shape + (4, 4))
    T[..., :3, :3] = R
    T[..., :3, 3] = p
    T[..., 3, 3] = 1.0
    return T


def xyz_rpy_to_transform(xyz, rpy) -> np.ndarray:
    """URDF ``<origin xyz rpy>`` to a 4×4 transform.

    >>> float(xyz_rpy_to_transform([0, 0, 0.45], [0, 0, 0])[2, 3])
    0.45
    """
    return transform(rpy_to_matrix(rpy), xyz)


def inv_transform(T) -> np.ndarray:
    """Inverse of rigid transforms ``(..., 4, 4)``.

    >>> T = xyz_rpy_to_transform([1, 2, 3], [0.1, 0.2, 0.3])
    >>> bool(np.allclose(inv_transform(T) @ T, np.eye(4)))
    True
    """
    T = np.asarray(T, dtype=float)
    Rt = np.swapaxes(T[..., :3, :3], -1, -2)
    return transform(Rt, -(Rt @ T[..., :3, 3:4])[..., 0])


def rotation_vector(R) -> np.ndarray:
    """Axis-angle vector ``(..., 3) [rad]`` of rotations ``(..., 3, 3)``, accurate near 0 and π.

    >>> np.round(rotation_vector(rot_z(0.3)), 12).tolist()
    [0.0, 0.0, 0.3]
    """
    R = np.asarray(R, dtype=float)
    v = 0.5 * np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0],
                        R[..., 1, 0] - R[..., 0, 1]], axis=-1)
    s = np.linalg.norm(v, axis=-1)
    c = 0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0)
    angle = np.arctan2(s, c)
    with np.errstate(invalid="ignore", divide="ignore"):
        scale = np.where(s > 1e-12, angle / np.where(s > 0, s, 1.0), 1.0)
    out = v * scale[..., None]
    # near π the antisymmetric part vanishes: take the axis from the symmetric part
    near_pi = c < -0.99
    if np.any(near_pi):
        Rp = R[near_pi]
        B = 0.5 * (Rp + np.swapaxes(Rp, -1, -2)) - np.eye(3) * c[near_pi][:, None, None]
        col = np.argmax(np.linalg.norm(B, axis=-2), axis=-1)
        axis = np.take_along_axis(B, col[:, None, None], axis=-1)[..., 0]
        axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
        sign = np.sign(np.einsum("...i,...i->...", axis, v[near_pi]))
        sign = np.where(sign == 0, 1.0, sign)
        out[near_pi] = axis * (sign * angle[near_pi])[:, None]
    return out


def pose_error(T_target, T) -> np.ndarray:
    """Twist ``(..., 6) = [dp; dr]`` taking ``T`` to ``T_target``, world axes [m, rad].

    ``dp = p_target − p``; ``dr`` = rotation vector of ``R_target · Rᵀ``.

    >>> float(pose_error(xyz_rpy_to_transform([0, 0, 1e-3], [0, 0, 0]), np.eye(4))[2])
    0.001
    """
    T_target = np.asarray(T_target, dtype=float)
    T = np.asarray(T, dtype=float)
    dp = T_target[..., :3, 3] - T[..., :3, 3]
    dr = rotation_vector(T_target[..., :3, :3] @ np.swapaxes(T[..., :3, :3], -1, -2))
    return np.concatenate([dp, dr], axis=-1)


def tool_direction(alpha, beta) -> np.ndarray:
    """Tool z-axis ``d(α, β) = (cos β cos α, cos β sin α, sin β)``, ``(...) -> (..., 3)``.

    >>> np.round(tool_direction(0.0, -np.pi / 2), 12).tolist()
    [0.0, 0.0, -1.0]
    """
    a = np.asarray(alpha, dtype=float)
    b = np.asarray(beta, dtype=float)
    return np.stack(np.broadcast_arrays(np.cos(b) * np.cos(a), np.cos(b) * np.sin(a), np.sin(b)), axis=-1)


def abg_to_matrix(alpha, beta, gamma=0.0) -> np.ndarray:
    """``R(α, β, γ) = Rz(α) · Ry(π/2 − β) · Rz(γ)``; its z column is :func:`tool_direction`.

    ``(...) [rad] -> (..., 3, 3)``.

    >>> R = abg_to_matrix(0.3, 0.2, 0.1)
    >>> bool(np.allclose(R[:, 2], tool_direction(0.3, 0.2)))
    True
    """
    a, b, g = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (alpha, beta, gamma)))
    return rot_z(a) @ rot_y(np.pi / 2 - b) @ rot_z(g)


def matrix_to_abg(R) -> np.ndarray:
    """Inverse of :func:`abg_to_matrix`: ``(..., 3, 3) -> (..., 3)`` as (α, β, γ) [rad].

    β ∈ [−π/2, π/2], α, γ ∈ (−π, π].  When the tool axis is vertical
    (β = ±π/2) α is undefined; α = 0 is returned and γ carries the rotation
    (the convention the posture planner uses for γ = 0 on vertical axes).

    >>> np.round(matrix_to_abg(abg_to_matrix(0.3, 0.2, 0.1)), 12).tolist()
    [0.3, 0.2, 0.1]
    """
    R = np.asarray(R, dtype=float)
    d = R[..., :, 2]
    beta = np.arctan2(d[..., 2], np.hypot(d[..., 0], d[..., 1]))
    horiz = np.hypot(d[..., 0], d[..., 1])
    vertical = horiz < 1e-12
    alpha = np.where(vertical, 0.0, np.arctan2(d[..., 1], d[..., 0]))
    # Rz(γ) = (Rz(α) Ry(π/2 − β))ᵀ R
    M = np.swapaxes(rot_z(alpha) @ rot_y(np.pi / 2 - beta), -1, -2) @ R
    gamma = np.arctan2(M[..., 1, 0], M[..., 0, 0])
    return np.stack([alpha, beta, gamma], axis=-1)


def wrap_angle(a) -> np.ndarray:
    """Wrap angles to (−π, π].

    >>> float(np.round(wrap_angle(3 * np.pi / 2), 12))
    -1.570796326795
    """
    a = np.asarray(a, dtype=float)
    return np.pi - np.mod(np.pi - a, 2 * np.pi)


def winding_key(a) -> np.ndarray:
    """Angles [rad] as a comparison key: wrapped into (−π, π] (:func:`wrap_angle`), rounded to 1e-9 rad,
    −0 read as 0 — equal for the 2π windings of one value.

    >>> bool(np.array_equal(winding_key([0.1, 3.0]), winding_key([0.1 + 2 * np.pi, 3.0 - 4 * np.pi])))
    True
    """
    return np.round(wrap_angle(a), 9) + 0.0
