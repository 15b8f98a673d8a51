"""One-pose kernels: the FK and Jacobian of a single joint vector, compiled with numba.

The batched numpy walk (:mod:`stiffpose.kinematics.chain`) costs ~150 µs for one pose — array
overhead, not arithmetic; these kernels do the same walk in a few µs (``benchmarks/kinematics.py
--single``). This module — numba with it — is imported at the first one-pose call (the kernels are
compiled once and cached on disk), so importing stiffpose does not pay for it. Results equal the batched walk to round-off
(``tests/test_kinematics.py``).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np


@nb.njit(cache=True, nogil=True)
def _walk(T_base, F, sign, offset, T_tip, q, J):
    """TCP pose (4, 4) of q; the Jacobian into J (6, n) when it has n columns (else J is untouched).
    A non-finite q[i] returns T with T[3, 3] = −(i + 1) (a valid pose has 1 there)."""
    n = q.shape[0]
    T = np.empty((4, 4))
    for i in range(n):
        if not math.isfinite(q[i]):
            T[3, 3] = -(i + 1.0)
            return T
    jac = J.shape[1] == n
    for r in range(4):
        for c in range(4):
            T[r, c] = T_base[r, c]
    A = np.empty((4, 4))
    Z = np.empty((n, 3))
    P = np.empty((n, 3))
    for i in range(n):
        if jac:
            for r in range(3):
                Z[i, r] = T[r, 2] * sign[i]
                P[i, r] = T[r, 3]
        th = sign[i] * q[i] + offset[i]
        c, s = math.cos(th), math.sin(th)
        for r in range(3):
            x, y = T[r, 0], T[r, 1]
            T[r, 0] = c * x + s * y
            T[r, 1] = c * y - s * x
        for r in range(4):
            for k in range(4):
                if i == n - 1:                       # the last frame carries the flange and tool
                    A[r, k] = F[i, r, 0] * T_tip[0, k] + F[i, r, 1] * T_tip[1, k] + F[i, r, 2] * T_tip[2, k] \
                        + F[i, r, 3] * T_tip[3, k]
                else:
                    A[r, k] = F[i, r, k]
        for r in range(3):
            t0, t1, t2, t3 = T[r, 0], T[r, 1], T[r, 2], T[r, 3]
            for k in range(4):
                T[r, k] = t0 * A[0, k] + t1 * A[1, k] + t2 * A[2, k] + t3 * A[3, k]
    T[3, 0] = T[3, 1] = T[3, 2] = 0.0
    T[3, 3] = 1.0
    if jac:
        for i in range(n):
            rx, ry, rz = T[0, 3] - P[i, 0], T[1, 3] - P[i, 1], T[2, 3] - P[i, 2]
            zx, zy, zz = Z[i, 0], Z[i, 1], Z[i, 2]
            J[0, i] = zy * rz - zz * ry
            J[1, i] = zz * rx - zx * rz
            J[2, i] = zx * ry - zy * rx
            J[3, i] = zx
            J[4, i] = zy
            J[5, i] = zz
    return T


_NO_J = np.empty((6, 0))          # "no Jacobian wanted" (zero columns: nothing can be written to it)


def _check(T, q):
    if T[3, 3] != 1.0:
        from stiffpose.errors import InputError
        i = int(-T[3, 3]) - 1
        raise InputError(f"q: expected finite numbers, found {q[i]} at index ({i},)")
    return T


def fk1(chain, q) -> np.ndarray:
    """TCP pose ``(4, 4)`` of one joint vector ``q (n,)`` (float64, contiguous)."""
    return _check(_walk(chain.T_base, chain.F, chain.sign, chain.offset, chain.T_tip, q, _NO_J), q)


def fk_jac1(chain, q):
    """``(T (4, 4), J (6, n))`` of one joint vector."""
    J = np.empty((6, q.shape[0]))
    return _check(_walk(chain.T_base, chain.F, chain.sign, chain.offset, chain.T_tip, q, J), q), J
