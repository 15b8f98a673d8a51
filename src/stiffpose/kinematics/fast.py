"""Compiled chain walk: FK, geometric Jacobian and joint axes of any number of poses, with numba.

One kernel serves one pose and a batch alike, so a pose gives bit-identical results whichever way it
is asked for. Per pose it costs ~0.3 µs (most of it the 2n sines and cosines), one call ~5 µs
(``benchmarks/kinematics.py`` and ``--single``). This module — numba with it — is imported at the
first kinematics call (the kernel is compiled once and cached on disk), so ``import stiffpose`` does
not pay for it. Results equal an FK written from the URDF to ~1e-15 (``tests/test_kinematics.py``).
"""

from __future__ import annotations

import math
from decimal import Decimal

import numba as nb
import numpy as np


#: LLVM may fuse and reorder floating-point operations (results move by ~1 ulp) but not assume finite
#: values — the kernel's own finiteness check must survive
FASTMATH = ("nsz", "arcp", "contract", "afn", "reassoc")


def _split(v: Decimal, bits: int) -> float:
    """``v`` rounded down to a float with ``bits`` significant bits (so k · it is exact for k < 2^(53 − bits))."""
    m, e = math.frexp(float(v))
    return math.ldexp(math.floor(m * 2 ** bits) / 2 ** bits, e)


_HALF_PI = Decimal("1.570796326794896619231321691639751442098584699687552910487472")
#: π/2 in three parts (Cody–Waite reduction): r = ((x − k·P1) − k·P2) − k·P3 keeps full precision
P1 = _split(_HALF_PI, 30)
P2 = _split(_HALF_PI - Decimal(P1), 30)
P3 = float(_HALF_PI - Decimal(P1) - Decimal(P2))
#: Taylor coefficients of sin (x³ … x¹⁹) and cos (x⁴ … x¹⁸) on |r| ≤ π/4: the truncation error
#: (≤ 1e-19) is below round-off, so the result is within 1 ulp of libm's
SIN = tuple((-1) ** ((k - 1) // 2) / math.factorial(k) for k in range(3, 20, 2))
COS = tuple((-1) ** (k // 2) / math.factorial(k) for k in range(4, 20, 2))
#: |angle| [rad] up to which the polynomial path is used (k · P1 is exact far beyond it)
TRIG_RANGE = 1e5


@nb.njit(cache=True, nogil=True, fastmath={"nsz", "arcp", "contract", "afn"}, inline="always")
def _sincos(x, s_out, c_out):
    """sin and cos of every element of ``x (m,)`` — branch-free, so LLVM vectorises it: ~3 ns per angle
    against ~26 ns for libm's pair (``tests/test_kinematics.py`` checks it to 1 ulp). |x| ≤ TRIG_RANGE."""
    for i in range(x.shape[0]):
        xi = x[i]
        k = math.floor(xi * 0.6366197723675814 + 0.5)          # nearest multiple of π/2
        r = ((xi - k * P1) - k * P2) - k * P3
        z = r * r
        ps = SIN[8]
        for j in range(7, -1, -1):
            ps = ps * z + SIN[j]
        pc = COS[7]
        for j in range(6, -1, -1):
            pc = pc * z + COS[j]
        sv = r + r * z * ps
        cv = 1.0 - 0.5 * z + z * z * pc
        quad = int(k) & 3
        a = cv if quad & 1 else sv
        b = sv if quad & 1 else cv
        s_out[i] = -a if quad & 2 else a
        c_out[i] = -b if (quad + 1) & 2 else b


#: poses whose angles are turned into sines and cosines together
BLOCK = 64


@nb.njit(cache=True, nogil=True, fastmath=set(FASTMATH))
def _walk(M, angles, q, T_out, J_out, ZP_out, F_out):
    """Walk the chain ``M (n + 1, 4, 4)`` (T_base, F_1 … F_n · T_tip), ``angles (2, n)`` (sign, offset)
    for every row of ``q (B, n)``.

    Writes the TCP pose into ``T_out (B, 4, 4)``; the Jacobian into ``J_out (B, 6, n)`` and the
    joint axes and origins into ``ZP_out (B, n, 6)`` and the frames just after each joint's rotation
    into ``F_out (B, n, 4, 4)`` when they have B rows (pass zero rows to skip them). Returns −1, or the flat index of the first non-finite entry of q (nothing is written then).
    """
    B, n = q.shape
    big = 0.0
    for b in range(B):
        for i in range(n):
            if not math.isfinite(q[b, i]):
                return b * n + i
            big = max(big, abs(angles[0, i] * q[b, i] + angles[1, i]))
    W = min(B, BLOCK)
    th = np.zeros(n * W)
    cs = np.empty(n * W)
    sn = np.empty(n * W)
    jac = J_out.shape[0] == B
    axes = ZP_out.shape[0] == B
    frames = F_out.shape[0] == B
    keep = jac or axes
    ZP = np.empty((n, 6))
    for b in range(B):
        u = b % W
        if u == 0:                                        # the next block's sines and cosines
            for v in range(min(W, B - b)):
                for i in range(n):
                    th[i * W + v] = angles[0, i] * q[b + v, i] + angles[1, i]
            if big <= TRIG_RANGE:
                _sincos(th, sn, cs)
            else:
                for v in range(n * W):
                    sn[v], cs[v] = math.sin(th[v]), math.cos(th[v])
        t00, t01, t02, t03 = M[0, 0, 0], M[0, 0, 1], M[0, 0, 2], M[0, 0, 3]
        t10, t11, t12, t13 = M[0, 1, 0], M[0, 1, 1], M[0, 1, 2], M[0, 1, 3]
        t20, t21, t22, t23 = M[0, 2, 0], M[0, 2, 1], M[0, 2, 2], M[0, 2, 3]
        for i in range(n):
            sg = angles[0, i]
            if keep:
                ZP[i, 0], ZP[i, 1], ZP[i, 2] = t02 * sg, t12 * sg, t22 * sg
                ZP[i, 3], ZP[i, 4], ZP[i, 5] = t03, t13, t23
            c, s = cs[i * W + u], sn[i * W + u]
            x0, y0 = c * t00 + s * t01, c * t01 - s * t00      # T · Rz(θ): columns x and y turn
            x1, y1 = c * t10 + s * t11, c * t11 - s * t10
            x2, y2 = c * t20 + s * t21, c * t21 - s * t20
            if frames:
                Fb = F_out[b, i]
                Fb[0, 0], Fb[0, 1], Fb[0, 2], Fb[0, 3] = x0, y0, t02, t03
                Fb[1, 0], Fb[1, 1], Fb[1, 2], Fb[1, 3] = x1, y1, t12, t13
                Fb[2, 0], Fb[2, 1], Fb[2, 2], Fb[2, 3] = x2, y2, t22, t23
                Fb[3, 0], Fb[3, 1], Fb[3, 2], Fb[3, 3] = 0.0, 0.0, 0.0, 1.0
            A = M[i + 1]
            a00, a01, a02, a03 = A[0, 0], A[0, 1], A[0, 2], A[0, 3]
            a10, a11, a12, a13 = A[1, 0], A[1, 1], A[1, 2], A[1, 3]
            a20, a21, a22, a23 = A[2, 0], A[2, 1], A[2, 2], A[2, 3]
            z0, z1, z2 = t02, t12, t22
            t00, t01, t02 = x0 * a00 + y0 * a10 + z0 * a20, x0 * a01 + y0 * a11 + z0 * a21, \
                x0 * a02 + y0 * a12 + z0 * a22
            t03 = x0 * a03 + y0 * a13 + z0 * a23 + t03
            t10, t11, t12 = x1 * a00 + y1 * a10 + z1 * a20, x1 * a01 + y1 * a11 + z1 * a21, \
                x1 * a02 + y1 * a12 + z1 * a22
            t13 = x1 * a03 + y1 * a13 + z1 * a23 + t13
            t20, t21, t22 = x2 * a00 + y2 * a10 + z2 * a20, x2 * a01 + y2 * a11 + z2 * a21, \
                x2 * a02 + y2 * a12 + z2 * a22
            t23 = x2 * a03 + y2 * a13 + z2 * a23 + t23
        o = T_out[b]
        o[0, 0], o[0, 1], o[0, 2], o[0, 3] = t00, t01, t02, t03
        o[1, 0], o[1, 1], o[1, 2], o[1, 3] = t10, t11, t12, t13
        o[2, 0], o[2, 1], o[2, 2], o[2, 3] = t20, t21, t22, t23
        o[3, 0], o[3, 1], o[3, 2], o[3, 3] = 0.0, 0.0, 0.0, 1.0
        if jac:
            Jb = J_out[b]
            for i in range(n):
                rx, ry, rz = t03 - ZP[i, 3], t13 - ZP[i, 4], t23 - ZP[i, 5]
                zx, zy, zz = ZP[i, 0], ZP[i, 1], ZP[i, 2]
                Jb[0, i] = zy * rz - zz * ry
                Jb[1, i] = zz * rx - zx * rz
                Jb[2, i] = zx * ry - zy * rx
                Jb[3, i], Jb[4, i], Jb[5, i] = zx, zy, zz
        if axes:
            ZP_out[b] = ZP
    return -1


_SKIP = np.empty((0, 0, 0))        # "not wanted": zero rows, nothing can be written to it
_SKIP4 = np.empty((0, 0, 0, 0))


def run(chain, q2: np.ndarray, J: bool = False, axes: bool = False, frames: bool = False):
    """Walk ``q2 (B, n)`` (float64, C-contiguous). Returns ``(T (B, 4, 4), J (B, 6, n), ZP (B, n, 6),
    F (B, n, 4, 4))`` — joint axes then origins in ZP, the frames after each joint's rotation in F —
    with empty arrays for what was not asked; ``None`` when q2 holds a non-finite number."""
    B, n = q2.shape
    To = np.empty((B, 4, 4))
    Jo = np.empty((B, 6, n)) if J else _SKIP
    ZPo = np.empty((B, n, 6)) if axes else _SKIP
    Fo = np.empty((B, n, 4, 4)) if frames else _SKIP4
    if _walk(chain.frames, chain.angles, q2, To, Jo, ZPo, Fo) >= 0:
        return None
    return To, Jo, ZPo, Fo
