"""The exact distance between two boxes, compiled with numba.

FCL computes box–box distances with GJK, which overestimates by millimetres when faces are coplanar
(FCL issue #508): a spindle housing ending flush with a table edge read 12.1 mm for a true 0.38 mm,
and a posture inside the cell's 10 mm clearance passed. Boxes are what cells are mostly made of, so
the scene measures every box–box pair here instead: the separating-axis test (15 axes) decides
overlap; two boxes apart are closest at a vertex of one against the other box, or at two edges — the
minimum over those 16 point–box and 144 segment–segment distances is exact
(``tests/test_collision_exact.py`` checks it against a convex QP).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np


@nb.njit(cache=True, nogil=True, inline="always")
def _point_box(px, py, pz, T, h):
    """Distance of a world point to the box of half sides ``h`` at ``T`` (0 inside)."""
    dx, dy, dz = px - T[0, 3], py - T[1, 3], pz - T[2, 3]
    s = 0.0
    for k in range(3):
        u = abs(dx * T[0, k] + dy * T[1, k] + dz * T[2, k]) - h[k]
        if u > 0.0:
            s += u * u
    return math.sqrt(s)


@nb.njit(cache=True, nogil=True, inline="always")
def _seg_seg(p, q, r, s):
    """Distance between segments p→q and r→s (3-vectors): Ericson's closest points, parallel cases included."""
    d1x, d1y, d1z = q[0] - p[0], q[1] - p[1], q[2] - p[2]
    d2x, d2y, d2z = s[0] - r[0], s[1] - r[1], s[2] - r[2]
    rx, ry, rz = p[0] - r[0], p[1] - r[1], p[2] - r[2]
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    c = d1x * rx + d1y * ry + d1z * rz
    b = d1x * d2x + d1y * d2y + d1z * d2z
    den = a * e - b * b
    t1 = min(max((b * f - c * e) / den, 0.0), 1.0) if den > 1e-18 * a * e else 0.0
    t2 = (b * t1 + f) / e
    if t2 < 0.0:
        t2 = 0.0
        t1 = min(max(-c / a, 0.0), 1.0)
    elif t2 > 1.0:
        t2 = 1.0
        t1 = min(max((b - c) / a, 0.0), 1.0)
    ux = rx + t1 * d1x - t2 * d2x
    uy = ry + t1 * d1y - t2 * d2y
    uz = rz + t1 * d1z - t2 * d2z
    return math.sqrt(ux * ux + uy * uy + uz * uz)


@nb.njit(cache=True, nogil=True, inline="always")
def _separated(Ta, ha, Tb, hb):
    """Separating-axis test of two boxes: True when some axis separates them."""
    t = np.empty(3)
    for k in range(3):
        t[k] = Tb[k, 3] - Ta[k, 3]
    L = np.empty(3)
    for case in range(15):
        if case < 3:
            for k in range(3):
                L[k] = Ta[k, case]
        elif case < 6:
            for k in range(3):
                L[k] = Tb[k, case - 3]
        else:
            i, j = (case - 6) // 3, (case - 6) % 3
            a0, a1, a2 = Ta[0, i], Ta[1, i], Ta[2, i]
            b0, b1, b2 = Tb[0, j], Tb[1, j], Tb[2, j]
            L[0], L[1], L[2] = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
            if L[0] * L[0] + L[1] * L[1] + L[2] * L[2] < 1e-20:
                continue                                # parallel edges: covered by the face axes
        ra, rb = 0.0, 0.0
        for k in range(3):
            ra += ha[k] * abs(L[0] * Ta[0, k] + L[1] * Ta[1, k] + L[2] * Ta[2, k])
            rb += hb[k] * abs(L[0] * Tb[0, k] + L[1] * Tb[1, k] + L[2] * Tb[2, k])
        if abs(L[0] * t[0] + L[1] * t[1] + L[2] * t[2]) > ra + rb:
            return True
    return False


@nb.njit(cache=True, nogil=True)
def box_box(Ta, ha, Tb, hb):
    """Distance [m] between the box of half sides ``ha (3,)`` at ``Ta (4, 4)`` and ``hb`` at ``Tb``; 0 when
    they touch or overlap."""
    if not _separated(Ta, ha, Tb, hb):
        return 0.0
    va = np.empty((8, 3))
    vb = np.empty((8, 3))
    for n in range(8):
        sx, sy, sz = (1.0 if n & 1 else -1.0), (1.0 if n & 2 else -1.0), (1.0 if n & 4 else -1.0)
        for r in range(3):
            va[n, r] = Ta[r, 3] + sx * ha[0] * Ta[r, 0] + sy * ha[1] * Ta[r, 1] + sz * ha[2] * Ta[r, 2]
            vb[n, r] = Tb[r, 3] + sx * hb[0] * Tb[r, 0] + sy * hb[1] * Tb[r, 1] + sz * hb[2] * Tb[r, 2]
    best = np.inf
    for n in range(8):
        best = min(best, _point_box(va[n, 0], va[n, 1], va[n, 2], Tb, hb),
                   _point_box(vb[n, 0], vb[n, 1], vb[n, 2], Ta, ha))
    # the 12 edges: vertex pairs differing in one bit
    for m in range(8):
        for bit in (1, 2, 4):
            if m & bit:
                continue
            for k in range(8):
                for bit2 in (1, 2, 4):
                    if k & bit2:
                        continue
                    best = min(best, _seg_seg(va[m], va[m | bit], vb[k], vb[k | bit2]))
    return best


@nb.njit(cache=True, nogil=True)
def points_box(V, Tv, Tb, hb, below):
    """The least distance [m] of the points ``V (m, 3)`` (in the frame ``Tv (4, 4)``) to the box of half
    sides ``hb`` at ``Tb``, or the first one found below ``below`` — the points of a mesh: an upper
    bound on the mesh's own distance to the box, so a value below a threshold proves the mesh is too."""
    best = np.inf
    for n in range(V.shape[0]):
        x, y, z = V[n, 0], V[n, 1], V[n, 2]
        px = Tv[0, 3] + Tv[0, 0] * x + Tv[0, 1] * y + Tv[0, 2] * z
        py = Tv[1, 3] + Tv[1, 0] * x + Tv[1, 1] * y + Tv[1, 2] * z
        pz = Tv[2, 3] + Tv[2, 0] * x + Tv[2, 1] * y + Tv[2, 2] * z
        best = min(best, _point_box(px, py, pz, Tb, hb))
        if best < below:
            break
    return best
