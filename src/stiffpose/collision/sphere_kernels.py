"""The sphere bounds of :meth:`~stiffpose.collision.scene.CollisionScene.lower_bounds` compiled with
numba: the spheres' centres, each body's least sphere gap to each static box, each self pair's least gap,
for many postures in one pass and without the ``(N, spheres, obstacles)`` and ``(N, sphere pairs)``
temporaries of the numpy version.

Every value takes the numpy version's operations in its order — the centre in the box's frame (numpy's
``(x − t) @ R`` for a rotated box; for a box along the world's axes every sum is exact), the gap
``max(|·| − h, 0)``, ``√((g₀² + g₂²) + g₁²) − r`` (the order of numpy's einsum over 3 elements: its
SIMD lanes, the third added to the first); the sphere pairs' ``√((dx² + dy²) + dz²) − r_a − r_b`` —
and the least over a body's (a pair's) spheres as ``np.minimum.reduceat`` takes it: the same floats
(``tests/test_collision_exact.py``)."""

from __future__ import annotations

import math

import numba as nb
import numpy as np


@nb.njit(cache=True, nogil=True, inline="always")
def _run(seg, s, K):
    """``[start, end)`` of run ``s`` of a reduceat over ``K`` items (an empty run reads its start)."""
    a = seg[s]
    e = seg[s + 1] if s + 1 < len(seg) else K
    return a, max(e, a + 1)


def box_bounds(cs, C, out) -> None:
    """Each body's least sphere gap [m] to each static box of the scene ``cs`` into ``out[:, :, j]``
    (``out (N, B, S)``, ``C (N, K, 3)`` the spheres' centres): :func:`box_gaps`, numpy's ``(c − t) @ R``
    first for a box turned off the world's axes."""
    R, N, turned = cs._box_R, len(C), cs._box_turned
    Z = np.zeros((len(R), N, C.shape[1], 3) if turned.any() else (len(R), 1, 1, 3))
    for b in np.flatnonzero(turned):                                   # numpy's (c − t) @ R: BLAS's sums
        Z[b] = ((C.reshape(-1, 3) - cs._box_t[b]) @ R[b]).reshape(N, -1, 3)
    box_gaps(C, cs._rad, cs._seg, np.asarray(cs._boxes, np.int64), R, cs._box_t, cs._box_h, turned, Z, out)


@nb.njit(cache=True, nogil=True)
def box_gaps(C, rad, seg, boxes, R, t, h, turned, Z, out):
    """``out[n, b, boxes[m]]`` [m]: the least gap of body b's spheres (``seg``: where each body's run
    begins; radii ``rad (K,)``, centres ``C (N, K, 3)``) to the box ``m`` at rotation ``R[m]``,
    origin ``t[m]``, half sides ``h[m]``; for a box ``turned`` off the world's axes ``Z[m] (N, K, 3)``
    holds the centres in its frame (numpy's sums), for the others every product but one of
    ``(c − t) R`` is ±0, so this sum is exact (any order)."""
    N, K = C.shape[0], C.shape[1]
    for n in range(N):
        for m in range(len(boxes)):
            for b in range(len(seg)):
                a, e = _run(seg, b, K)
                best = 0.0
                for k in range(a, e):
                    y0, y1, y2 = C[n, k, 0] - t[m, 0], C[n, k, 1] - t[m, 1], C[n, k, 2] - t[m, 2]
                    if turned[m]:
                        z0, z1, z2 = Z[m, n, k, 0], Z[m, n, k, 1], Z[m, n, k, 2]
                    else:
                        z0 = (y0 * R[m, 0, 0] + y1 * R[m, 1, 0]) + y2 * R[m, 2, 0]
                        z1 = (y0 * R[m, 0, 1] + y1 * R[m, 1, 1]) + y2 * R[m, 2, 1]
                        z2 = (y0 * R[m, 0, 2] + y1 * R[m, 1, 2]) + y2 * R[m, 2, 2]
                    g0 = max(abs(z0) - h[m, 0], 0.0)
                    g1 = max(abs(z1) - h[m, 1], 0.0)
                    g2 = max(abs(z2) - h[m, 2], 0.0)
                    d = math.sqrt((g0 * g0 + g2 * g2) + g1 * g1) - rad[k]
                    if k == a or d < best or d != d:
                        best = d
                    if best != best:
                        break
                out[n, b, boxes[m]] = best


@nb.njit(cache=True, nogil=True)
def pair_gaps(C, rad, sa, sb, sseg, out):
    """``out (N, P)`` [m]: per self pair the least gap ``‖c_a − c_b‖ − r_a − r_b`` over its sphere pairs
    ``(sa[i], sb[i])`` (``sseg``: where each pair's run begins)."""
    N = C.shape[0]
    M = len(sa)
    for n in range(N):
        for p in range(len(sseg)):
            a, e = _run(sseg, p, M)
            best = 0.0
            for i in range(a, e):
                u, v = sa[i], sb[i]
                dx = C[n, u, 0] - C[n, v, 0]
                dy = C[n, u, 1] - C[n, v, 1]
                dz = C[n, u, 2] - C[n, v, 2]
                d = math.sqrt((dx * dx + dy * dy) + dz * dz) - rad[u] - rad[v]
                if i == a or d < best or d != d:
                    best = d
                if best != best:
                    break
            out[n, p] = best


@nb.njit(cache=True, nogil=True)
def centres(P, owner, loc, out):
    """``out (N, K, 3)`` [m]: the sphere centres at the body poses ``P (N, B, 4, 4)`` (sphere k on body
    ``owner[k]`` at ``loc[k]`` in its frame) — :meth:`~stiffpose.collision.scene.CollisionScene.spheres`'
    ``einsum("...kab,kb->...ka", R, loc) + t`` summed as numpy's einsum sums three products
    (``(p₀ + p₂) + p₁``, its SIMD lanes), then the origin added: the same floats."""
    N = P.shape[0]
    for n in range(N):
        for k in range(len(owner)):
            b = owner[k]
            for a in range(3):
                out[n, k, a] = ((P[n, b, a, 0] * loc[k, 0] + P[n, b, a, 2] * loc[k, 2]) + P[n, b, a, 1] * loc[k, 1]) \
                    + P[n, b, a, 3]
