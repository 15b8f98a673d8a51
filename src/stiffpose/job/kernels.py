"""The job's compiled kernels (numba): the slowest joint's rest-to-rest time of every pair of postures
(:func:`slowest_joint`, :func:`least`: the move tables, :func:`~stiffpose.job.timing.move_times`),
the IK followed along a linear move (:func:`follow`: :func:`~stiffpose.job.linear.linear_paths`) and the tour
polish's Or-opt search (:func:`or_opt`: :mod:`~stiffpose.job.tour`).

Move times.  Each element gets the operations of :func:`~stiffpose.job.timing.rest_to_rest` in the same order —
``D = |q_b − q_a|``, then the cruise ``2 T_v + (D − D_v) / v`` or the acceleration-limited
``√((a/j)² + 4D/a) + a/j`` branch (additions, divisions and square roots: IEEE-exact, the same
floats as numpy's) — and the maximum over the joints.  The jerk-limited branch ``4 ∛(D / 2j)``
(``D < D_a``) is numpy's alone: numba's cube root differs from it by an ulp at times.  Such a joint
is bounded here — by its time at ``D_a`` (from numpy, raised by 1e-6), else by numba's value raised or
lowered by 1e-9 relative — so where another joint is already slower than that bound the element is
done; the rest are left for numpy to compute whole (:func:`~stiffpose.job.timing.move_times`).  The table is the numpy one's bit for bit
(``tests/test_job_memory.py``), ~10× faster on the job's ~100 × 100 candidate tables."""

from __future__ import annotations

import math

import numba as nb
import numpy as np

#: 2π, as the IK's winding kernels write it
TWO_PI = 2.0 * math.pi


@nb.njit(cache=True, nogil=True)
def _joints(K, Q0, i, Q1, b, X, m, add, best):
    """Pair ``(Q0[i], Q1[b])``'s joints outside the jerk-limited branch: ``(slowest time (−1: none),
    nan)``; each jerk-limited joint's ``D / 2j`` into ``X[m, 1 + k]`` (−1 for the others).  Stops at the
    first joint whose time plus ``add`` is above ``best`` (then ``X[m]`` is partial)."""
    worst = -1.0
    nan = False
    for k in range(Q0.shape[1] - 1, -1, -1):          # the wrist first: it differs most between candidates
        D = abs(Q1[b, k] - Q0[i, k])
        X[m, k + 1] = -1.0
        if not D < K[1, k]:                           # cruise (a NaN too, as in numpy's test)
            T = K[0, k] + (D - K[1, k]) / K[2, k]
        elif D < K[6, k]:
            X[m, k + 1] = D / K[7, k]
            continue
        else:
            T = math.sqrt(K[3, k] + 4.0 * D / K[4, k]) + K[5, k]
        if T != T:
            nan = True
        elif T > worst:
            worst = T
            if worst + add > best:
                break
    return worst, nan


@nb.njit(cache=True, nogil=True)
def slowest_joint(K, cap, Q0, Q1, out):
    """``out (A, B)`` [s]: per pair the largest over the joints of the rest-to-rest time of
    ``|Q1[b] − Q0[a]|``, or −1 where a joint in the jerk-limited branch might be the slowest (see the
    module text); returns how many are −1.  ``K (8, n)``: the rows of
    :func:`~stiffpose.job.timing._profile_constants` (``2 T_v``, ``D_v``, ``v``, ``(a/j)²``, ``a``,
    ``a/j``, ``D_a``, ``2 j``); ``cap (n,)`` [s] each joint's time at ``D_a``, raised by 1e-6."""
    A, n = Q0.shape
    B = Q1.shape[0]
    left = 0
    for i in range(A):
        for b in range(B):
            worst = -1.0                              # the slowest joint outside the jerk-limited branch
            hi = -1.0                                 # above the jerk-limited ones that might be slower
            nan = False
            for k in range(n - 1, -1, -1):
                D = abs(Q1[b, k] - Q0[i, k])
                if not D < K[1, k]:                   # cruise (a NaN too, as in numpy's test)
                    T = K[0, k] + (D - K[1, k]) / K[2, k]
                elif D < K[6, k]:
                    if cap[k] > worst:                # else it is not the slowest: its time is below its cap
                        hi = max(hi, 4.0 * np.cbrt(D / K[7, k]) * (1.0 + 1e-9))
                    continue
                else:
                    T = math.sqrt(K[3, k] + 4.0 * D / K[4, k]) + K[5, k]
                if T != T:
                    nan = True
                elif T > worst:
                    worst = T
            if nan:
                out[i, b] = math.nan                  # numpy's maximum carries a NaN through
            elif hi > worst:
                out[i, b] = -1.0
                left += 1
            else:
                out[i, b] = worst
    return left


@nb.njit(cache=True, nogil=True)
def jerk_rows(K, Q0, Q1, ia, ib, X):
    """For the pairs ``(ia[m], ib[m])`` that :func:`slowest_joint` left: ``X[m, 0]`` the slowest time of
    the joints outside the jerk-limited branch (−1: none), ``X[m, 1:]`` each joint's ``D / 2j`` (−1: not
    jerk-limited) — numpy takes the cube roots."""
    for m in range(len(ia)):
        X[m, 0] = _joints(K, Q0, ia[m], Q1, ib[m], X, m, 0.0, math.inf)[0]


@nb.njit(cache=True, nogil=True)
def least(K, cap, Q0, Q1, add0, add1, flip_cost, left, X):
    """The least over the pairs ``(a, b)`` of ``slowest_joint + flip_cost`` where ``add0[a] != add1[b]``
    (the branches: a configuration change costs ``flip_cost``) — without the table: a pair dearer than
    the least so far is passed over (its time is at least its slowest joint's, and a rounded sum is
    monotone; a left pair counts with its upper bound).  A pair whose slowest joint may be a jerk-limited one is left to numpy: its flat index
    ``a·B + b`` into ``left``, its other joints' slowest time (−1: none) into ``X[m, 0]`` and each
    joint's ``D / 2j`` (−1: not jerk-limited) into ``X[m, 1:]``.  Returns ``(least of the others, how
    many left, nan)`` — ``nan`` True when a pair's time is NaN (numpy's table then)."""
    A, n = Q0.shape
    B = Q1.shape[0]
    best = math.inf                                   # the least exact value of the settled pairs
    bound = math.inf                                  # and of the left pairs' upper bounds: the least is below
    m = 0
    for i in range(A):
        for b in range(B):
            add = flip_cost if add0[i] != add1[b] else 0.0
            if add > bound:                           # every time is ≥ 0: the sum is ≥ add
                continue
            worst = -1.0                              # _joints written out: a call, even inline="always", ran 2–4× slower
            nan = False
            for k in range(n - 1, -1, -1):
                D = abs(Q1[b, k] - Q0[i, k])
                X[m, k + 1] = -1.0
                if not D < K[1, k]:
                    T = K[0, k] + (D - K[1, k]) / K[2, k]
                elif D < K[6, k]:
                    X[m, k + 1] = D / K[7, k]
                    continue
                else:
                    T = math.sqrt(K[3, k] + 4.0 * D / K[4, k]) + K[5, k]
                if T != T:
                    nan = True
                elif T > worst:
                    worst = T
                    if worst + add > bound:
                        break
            if nan:
                return best, m, True
            if worst + add > bound:
                continue
            lo, hi = -1.0, -1.0                       # bounds on the jerk-limited joints that might be slower
            for k in range(n):
                x = X[m, k + 1]
                if x >= 0.0 and cap[k] > worst:
                    t = 4.0 * np.cbrt(x)
                    lo = max(lo, t * (1.0 - 1e-9))
                    hi = max(hi, t * (1.0 + 1e-9))
            if lo + add > bound:
                continue
            if hi > worst:
                left[m] = i * B + b
                X[m, 0] = worst
                m += 1
                bound = min(bound, (hi + add) * (1.0 + 1e-12))     # above the pair's value and its rounding
            elif worst + add < best:
                best = worst + add
                bound = min(bound, best)
    return best, m, False


@nb.njit(cache=True, nogil=True)
def follow(x, ok, Q0, lower, upper, tol, max_step, path, best, fail):
    """Follow the IK along each linear move: ``x (K, m, 8, n)`` [rad] the closed-form candidates of its
    ``m`` poses (:func:`~stiffpose.kinematics.opw_solve.opw_branches`) and ``ok (K, m, 8)``; from
    ``Q0 (K, n)`` each step takes the in-limit winding of a branch whose largest joint change is least
    (the first branch on a tie), into ``path (K, m, n)``, its change into ``best (K, m)``; a move
    whose change exceeds ``max_step`` stops there (``fail[c]`` the step, else −1).

    The same rows and the same choice as ``robot.ik``'s every winding
    (:func:`~stiffpose.kinematics.opw_kernels.winding_rows`' expressions, ``lo + 2π w`` clipped onto the
    limits) with the least ``max |q − prev|`` taken over them: a winding is a choice per joint, so the
    largest change is least when each joint's is, and when that change is below π the joint's nearest
    winding is its only one within it (two windings are 2π apart); a change ≥ π fails the move."""
    K, m, S, n = x.shape
    for c in range(K):
        for j in range(n):
            path[c, 0, j] = Q0[c, j]
        best[c, 0] = 0.0
        fail[c] = -1
        for i in range(1, m):
            top = math.inf
            pick = -1
            for s in range(S):
                if not ok[c, i, s]:
                    continue
                jump = 0.0
                for j in range(n):
                    v = x[c, i, s, j]
                    lo = v + TWO_PI * math.ceil((lower[j] - tol - v) / TWO_PI)
                    cnt = math.floor((upper[j] + tol - lo) / TWO_PI) + 1.0
                    if not cnt >= 1.0:
                        jump = math.inf
                        break
                    d = math.inf
                    for w in range(int(cnt)):
                        y = min(max(lo + TWO_PI * w, lower[j]), upper[j])
                        e = abs(y - path[c, i - 1, j])
                        if e < d:
                            d = e
                    if d > jump:
                        jump = d
                if jump < top:
                    top = jump
                    pick = s
            best[c, i] = top
            if not top <= max_step:
                fail[c] = i
                break
            for j in range(n):
                v = x[c, i, pick, j]
                lo = v + TWO_PI * math.ceil((lower[j] - tol - v) / TWO_PI)
                cnt = math.floor((upper[j] + tol - lo) / TWO_PI) + 1.0
                d = math.inf
                for w in range(int(cnt)):
                    y = min(max(lo + TWO_PI * w, lower[j]), upper[j])
                    e = abs(y - path[c, i - 1, j])
                    if e < d:
                        d = e
                        path[c, i, j] = y


@nb.njit(cache=True, nogil=True)
def or_opt(M, t, pos, near, max_len):
    """The best Or-opt move of the cycle ``t (n,)`` over the integer costs ``M (n, n)``
    (:func:`~stiffpose.job.tour._best_or_opt`): ``(delta, i, L, j, reverse)``, ``delta`` 0 when none
    improves; ``pos`` each node's place in ``t``, ``near (n, K)`` each node's nearest nodes.

    The numpy search's blocks — segment length ``L``, then forward before reversed — each block's
    first least delta in its order (the segment's start ``i``, then the place ``j``: after the 2K near
    nodes of its two ends, then before them; a move touching the segment counts 0), kept only when
    strictly below the best so far: numpy's argmin per block then the strict comparison between blocks
    (``tests/test_job_tour.py``).  Each delta is the same integer sum; both directions of a move are
    evaluated together (one read of the edge and the place's ends)."""
    n = t.shape[0]
    K = near.shape[1]
    edge = np.empty(n, np.int64)                                    # edge[j] = M[t[j], t[j + 1]]
    for j in range(n):
        edge[j] = M[t[j], t[(j + 1) % n]]
    bd, bi, bL, bj, brev = 0, 0, 0, 0, False
    for L in range(1, min(max_len, n - 2) + 1):
        m0, i0, j0 = 0, -1, -1                                      # each block's first least (0: none)
        m1, i1, j1 = 0, -1, -1
        first0, first1 = True, True
        for i in range(1, n - L + 1):
            s0, s1 = t[i], t[i + L - 1]
            p, q = t[i - 1], t[(i + L) % n]
            gain = M[p, s0] + M[s1, q] - M[p, q]
            inner = 0
            for k in range(L - 1):
                inner += M[t[i + k + 1], t[i + k]] - M[t[i + k], t[i + k + 1]]
            for c in range(4 * K):
                e = s0 if c % (2 * K) < K else s1
                J = (pos[near[e, c % K]] - (1 if c >= 2 * K else 0) + n) % n
                if J >= i - 1 and J <= i + L - 1:                   # an edge touching the segment: 0
                    D0, D1 = 0, 0
                else:
                    aj, bjn = t[J], t[(J + 1) % n]
                    D0 = M[aj, s0] + M[s1, bjn] - edge[J] - gain
                    D1 = M[aj, s1] + M[s0, bjn] - edge[J] - gain + inner
                if first0 or D0 < m0:
                    m0, i0, j0, first0 = D0, i, J, False
                if first1 or D1 < m1:
                    m1, i1, j1, first1 = D1, i, J, False
        if m0 < bd:
            bd, bi, bL, bj, brev = m0, i0, L, j0, False
        if m1 < bd:
            bd, bi, bL, bj, brev = m1, i1, L, j1, True
    return bd, bi, bL, bj, brev
