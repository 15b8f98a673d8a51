"""Compiled singularity measures: the wrist, shoulder and elbow measures of every posture from its
joint axes, with numba (:func:`stiffpose.analysis.singularity.arm_measures` in scalar code).

The numpy version pays ~0.25 ms of array overhead per call — the planners call it for a handful of
postures thousands of times — and ~0.1 µs per posture in bulk; this kernel costs ~1 µs per call and
~30 ns per posture. Equal to the numpy formulas to round-off (``tests/test_singularity.py``).
"""

from __future__ import annotations

import math

import numba as nb


@nb.njit(cache=True, nogil=True)
def measures(ZP, spherical, wrist, shoulder, elbow):
    """From joint axes and origins ``ZP (B, 6, 6)`` (z then p per joint, world; z with the joint's
    sign) write ``wrist (B,)`` = |z4 × z6|, and — when ``spherical`` — ``shoulder (B,)``: the wrist
    centre's distance from the J1 axis [m] and ``elbow (B,)``: the angle at J3 between J2 and the
    wrist centre in the plane ⟂ J2 [rad] (NaN where the J4 and J5 axes are parallel)."""
    for b in range(ZP.shape[0]):
        A = ZP[b]
        z4x, z4y, z4z = A[3, 0], A[3, 1], A[3, 2]
        z6x, z6y, z6z = A[5, 0], A[5, 1], A[5, 2]
        cx, cy, cz = z4y * z6z - z4z * z6y, z4z * z6x - z4x * z6z, z4x * z6y - z4y * z6x
        wrist[b] = math.sqrt(cx * cx + cy * cy + cz * cz)
        if not spherical:
            continue
        # wrist centre: the point of the J5 axis closest to the J4 axis
        z5x, z5y, z5z = A[4, 0], A[4, 1], A[4, 2]
        wx, wy, wz = A[4, 3] - A[3, 3], A[4, 4] - A[3, 4], A[4, 5] - A[3, 5]
        c = z5x * z4x + z5y * z4y + z5z * z4z
        den = 1.0 - c * c
        if not den > 1e-12:
            shoulder[b] = math.nan
            elbow[b] = math.nan
            continue
        t = (c * (z4x * wx + z4y * wy + z4z * wz) - (z5x * wx + z5y * wy + z5z * wz)) / den
        px, py, pz = A[4, 3] + t * z5x, A[4, 4] + t * z5y, A[4, 5] + t * z5z
        # shoulder: its distance from the J1 axis
        z1x, z1y, z1z = A[0, 0], A[0, 1], A[0, 2]
        dx, dy, dz = px - A[0, 3], py - A[0, 4], pz - A[0, 5]
        k = dx * z1x + dy * z1y + dz * z1z
        hx, hy, hz = dx - k * z1x, dy - k * z1y, dz - k * z1z
        shoulder[b] = math.sqrt(hx * hx + hy * hy + hz * hz)
        # elbow: in the plane perpendicular to the parallel J2 and J3 axes
        z2x, z2y, z2z = A[1, 0], A[1, 1], A[1, 2]
        ux, uy, uz = A[1, 3] - A[2, 3], A[1, 4] - A[2, 4], A[1, 5] - A[2, 5]
        vx, vy, vz = px - A[2, 3], py - A[2, 4], pz - A[2, 5]
        ku = ux * z2x + uy * z2y + uz * z2z
        kv = vx * z2x + vy * z2y + vz * z2z
        ux, uy, uz = ux - ku * z2x, uy - ku * z2y, uz - ku * z2z
        vx, vy, vz = vx - kv * z2x, vy - kv * z2y, vz - kv * z2z
        ex, ey, ez = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
        elbow[b] = math.atan2(math.sqrt(ex * ex + ey * ey + ez * ez), ux * vx + uy * vy + uz * vz)
