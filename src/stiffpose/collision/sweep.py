"""How far a joint-space segment can move the robot's bodies: the sweep radii ρ (no point of any moving
body farther than ρ_j from joint j's axis, in any posture) and which joints move which body — so that a
segment of Δq moves no point more than ``Σ_j |Δq_j| ρ_j``, and a pair of bodies comes no closer than its
distance less ``Σ_j |Δq_j| ρ_j`` over the joints that move one of them and not the other
(:func:`~stiffpose.job.motion.check_path`'s conservative advancement)."""

from __future__ import annotations

import numpy as np


def sweep_radii(F, frame_of, place, bodies) -> np.ndarray:
    """``ρ (n,)`` [m] for the chain's rigid offsets ``F (n, 4, 4)`` (``F[j]``: from joint j + 1's frame to the next one's),
    the bodies' frames ``frame_of (B,)`` (0 the base, j the frame joint j turns), their placements in
    those frames ``place (B, 4, 4)`` and their covering spheres (``bodies[b].centres``, ``.radii``).

    Bound: a body moved by joint b has its frame origin on axis b, within Σ_{i=j}^{b−1} ‖t(F_i)‖ of
    axis j's origin, and its spheres within r_b of that origin.

    >>> F = np.repeat(np.eye(4)[None], 2, axis=0); F[0, 0, 3] = 0.5          # joint 2 half a metre out
    >>> class B: centres, radii = np.zeros((1, 3)), np.array([0.1])
    >>> sweep_radii(F, np.array([1, 2]), np.repeat(np.eye(4)[None], 2, axis=0), [B, B]).tolist()
    [0.6, 0.1]
    """
    step = np.linalg.norm(F[:, :3, 3], axis=1)                       # (n,) offset after each joint
    n = len(F)
    rad = np.zeros(n + 1)                                             # per body frame: reach of its geometry
    for b, body in enumerate(bodies):
        f = int(frame_of[b])
        c = place[b][:3, :3] @ body.centres.T + place[b][:3, 3:4]
        rad[f] = max(rad[f], float((np.linalg.norm(c, axis=0) + body.radii).max()))
    rho = np.zeros(n)
    for j in range(1, n + 1):                                         # joint j moves frames j … n
        for f in range(j, n + 1):
            rho[j - 1] = max(rho[j - 1], step[j - 1:f - 1].sum() + rad[f]) if rad[f] > 0 else rho[j - 1]
    return rho


def body_joints(frame_of, n: int) -> np.ndarray:
    """``(B, n)`` bool: the joints that move body b (in a serial chain joints 1 … its frame), read-only.
    The joints that move body a relative to body b are ``body_joints[a] ^ body_joints[b]``; those that
    move it relative to the cell, ``body_joints[a]``.

    >>> body_joints(np.array([0, 2, 3]), 3).astype(int).tolist()
    [[0, 0, 0], [1, 1, 0], [1, 1, 1]]
    """
    out = np.arange(1, n + 1)[None] <= np.asarray(frame_of, int)[:, None]
    out.setflags(write=False)
    return out
